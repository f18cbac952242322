"""What ``sceneman qsr`` reads: a scene, a JSONL trace of scenes, or a QSRlib-style CSV trace."""

from __future__ import annotations

import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sceneman_cli.context.qsr.base import Trace
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import STDIN, display_name, parse_json, read_gzip_text, read_text

_OBJECT_COLUMN = re.compile(r"^o(\d+)$")


@dataclass
class LoadedInput:
    """A trace plus, for a single scene, the parsed scene (``--into-scene`` writes back into it)."""

    kind: str  # "scene", "jsonl" or "csv"
    trace: Trace
    scene_data: dict | None = None


def read_input_text(path: str | Path) -> str:
    """Text of a file (``.gz`` decompressed) or of stdin for ``-``."""
    if str(path) != STDIN and str(path).endswith(".gz"):
        return read_gzip_text(path)
    return read_text(path)


def load_input(path: str | Path) -> LoadedInput:
    """Detect the kind from the content: a JSON object, JSON lines, or a CSV with an ``o1,...`` header."""
    source = display_name(path)
    text = read_input_text(path)
    base_dir = Path.cwd() if str(path) == STDIN else Path(path).resolve().parent
    stripped = text.lstrip()
    if not stripped:
        raise InputError(f"{source}: empty input, expected a scene, a JSONL trace or a CSV trace")
    if stripped.startswith("{"):
        lines = [line for line in text.splitlines() if line.strip()]
        if len(lines) > 1 and all(line.lstrip().startswith("{") for line in lines):
            try:
                json.loads(lines[0])
                one_per_line = True
            except json.JSONDecodeError:
                one_per_line = False  # a pretty-printed scene
            if one_per_line:
                states = [parse_json(line, f"{source}: line {n}") for n, line in enumerate(lines, 1)]
                return LoadedInput("jsonl", trace_from_scenes(states, source, base_dir))
        data = parse_json(text, source)
        return LoadedInput("scene", trace_from_scenes([data], source, base_dir), scene_data=data)
    return LoadedInput("csv", trace_from_csv(text, source))


def extents(obj: Any, scene: Any) -> tuple[float, float, float]:
    """Axis-aligned x, y and z extents of an object's geometry at its orientation."""
    from sceneman_cli.scene.model import BoxGeometry, CylinderGeometry

    geometry = obj.geometry
    x, y, z, w = obj.orientation
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    if isinstance(geometry, BoxGeometry):
        size = np.abs(rotation) @ np.asarray(geometry.size)
    elif isinstance(geometry, CylinderGeometry):
        axis = rotation[:, 2]  # a cylinder's AABB: its caps' extents plus the axis' span
        caps = 2 * geometry.radius * np.sqrt(np.clip(1 - axis**2, 0, 1))
        size = caps + np.abs(axis) * geometry.height
    else:
        from sceneman_cli.scene.geometry import aabb_of

        size = aabb_of(scene, obj).size
    return float(size[0]), float(size[1]), float(size[2])


def trace_from_scenes(states: list[Any], source: str, base_dir: Path) -> Trace:
    """One state per scene; every scene must hold the same object ids (the first scene's order is kept)."""
    from sceneman_cli.scene.model import scene_from_data

    columns: list[list[list[float]]] = []
    names: tuple[str, ...] = ()
    for t, data in enumerate(states, 1):
        where = source if len(states) == 1 else f"{source}: line {t}"
        scene = scene_from_data(data, where, base_dir, check_meshes=False)
        ids = tuple(scene.ids())
        if t == 1:
            names = ids
        elif set(ids) != set(names):
            missing = sorted(set(names) - set(ids))
            extra = sorted(set(ids) - set(names))
            what = f"lacks object {missing[0]!r}" if missing else f"has object {extra[0]!r} not in line 1"
            raise InputError(f"{where}: {what}; every state of a trace must hold the same objects")
        row = []
        for oid in names:
            obj = scene.get(oid)
            row.append([*obj.position, *extents(obj, scene)[:2]])
        columns.append(row)
    values = np.asarray(columns, dtype=float)  # (T, n, 5)
    return Trace(names, values[..., 0], values[..., 1], values[..., 2], values[..., 3], values[..., 4])


def trace_from_csv(text: str, source: str) -> Trace:
    """A trace in the layout of QSRlib's test data: header ``o1,x1,y1[,w1,l1],o2,...``, one state a row."""
    lines = [line for line in text.splitlines() if line.strip()]
    header = [h.strip() for h in lines[0].split(",")]
    starts = [k for k, h in enumerate(header) if _OBJECT_COLUMN.match(h)]
    if not starts or starts[0] != 0:
        raise InputError(
            f"{source}: line 1: expected a CSV header 'o1,x1,y1[,w1,l1],o2,...' (got {lines[0][:60]!r})"
        )
    width = len(header) // len(starts)
    for number, k in enumerate(starts):
        suffix = _OBJECT_COLUMN.match(header[k]).group(1)  # type: ignore[union-attr]
        expected = [f"{c}{suffix}" for c in ("o", "x", "y", "w", "l")[:width]]
        if width not in (3, 5) or header[k : k + width] != expected or k != number * width:
            raise InputError(
                f"{source}: line 1: columns of object {header[k]!r} must be {','.join(expected[:3])} "
                f"or {','.join(f'{c}{suffix}' for c in 'oxywl')}, the same layout for every object"
            )
    if len(lines) < 2:
        raise InputError(f"{source}: the trace has a header but no states")
    body = lines[1:]
    if sum(line.count(",") for line in body) != len(body) * (len(header) - 1):
        for t, line in enumerate(body, 2):
            if line.count(",") != len(header) - 1:
                raise InputError(
                    f"{source}: line {t}: {line.count(',') + 1} fields, the header has {len(header)} "
                    "(every state of a trace must hold the same objects)"
                )
    n_rows, n = len(body), len(starts)
    flat = ",".join(body).split(",")
    names = tuple(flat[k * width].strip() for k in range(n))
    if len(set(names)) != n or not all(names):
        raise InputError(f"{source}: line 2: object names must be distinct and non-empty (got {list(names)})")
    for k, name in enumerate(names):
        column = flat[k * width :: len(header)]
        if column.count(name) != n_rows and any(cell.strip() != name for cell in column):
            t = next(t for t, cell in enumerate(column) if cell.strip() != name)
            got = [flat[t * len(header) + j * width].strip() for j in range(n)]
            missing = [m for m in names if m not in got]
            what = f"lacks object {missing[0]!r}" if missing else f"holds objects {got}, not {list(names)}"
            raise InputError(f"{source}: line {t + 2}: {what}; every state must hold the same objects")
    value_columns = [k * width + c for k in range(n) for c in range(1, width)]
    try:
        values = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", usecols=value_columns, ndmin=2)
    except ValueError:
        values = None
    if values is None or not np.isfinite(values).all():
        for t in range(n_rows):
            for column in value_columns:
                cell = flat[t * len(header) + column].strip()
                try:
                    ok = math.isfinite(float(cell))
                except ValueError:
                    ok = False
                if not ok:
                    raise InputError(
                        f"{source}: line {t + 2}: {header[column]} must be a finite number (got {cell!r})"
                    )
    values = values.reshape(n_rows, n, width - 1)  # type: ignore[union-attr]
    if width == 5:
        negative = np.argwhere(values[..., 2:] < 0)
        if len(negative):
            t, k, c = negative[0]
            raise InputError(
                f"{source}: line {t + 2}: {'wl'[c]}{k + 1} must be >= 0 (got {values[t, k, 2 + c]:g})"
            )
        return Trace(names, values[..., 0], values[..., 1], None, values[..., 2], values[..., 3])
    return Trace(names, values[..., 0], values[..., 1])


def parse_thresholds(text: str) -> dict[str, float]:
    """``close=10,near=20`` as {label: distance}; labels unique, distances finite and >= 0."""
    thresholds: dict[str, float] = {}
    for item in text.split(","):
        label, sep, value = item.partition("=")
        label = label.strip()
        try:
            number = float(value) if sep else math.nan
        except ValueError:
            number = math.nan
        if not label or not math.isfinite(number) or number < 0:
            raise InputError(
                f"--argd-thresholds: {item.strip()!r} must be LABEL=DISTANCE with a distance >= 0 "
                "(e.g. close=10,near=20,far=30,veryfar=40)"
            )
        if label in thresholds:
            raise InputError(f"--argd-thresholds: label {label!r} given twice")
        thresholds[label] = number
    return thresholds
