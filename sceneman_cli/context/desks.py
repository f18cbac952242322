"""Desk scenes as arrays for the context models, read from a KTH XML folder, a JSONL of scenes or a scene."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import STDIN, display_name, parse_json, read_text

# Objects that are the support, not something on it: never labelled, never context.
SUPPORT_NAMES = {"table", "desk"}


@dataclass
class Desk:
    """One scene of one desk: per object its class, centre and axis-aligned extents (metres)."""

    source: str
    person: str
    date: str
    time_of_day: str
    ids: list[str]
    classes: list[str]
    centre: np.ndarray  # (n, 3)
    extent: np.ndarray  # (n, 3): projected lengths along x, y, z
    table_size: tuple[float, float] | None = None
    confidences: list[dict[str, float] | None] = field(default_factory=list)
    meshes: tuple[Path, ...] = ()  # mesh files the extents were measured from: inputs of the command too

    @property
    def n_objects(self) -> int:
        return len(self.ids)


def desk_from_scene(scene, source: str) -> Desk:
    from sceneman_cli.context.traces import extents

    objects = [obj for obj in scene.objects if obj.name.lower() not in SUPPORT_NAMES]
    ctx = scene.context
    centre = np.array([obj.position for obj in objects], dtype=float).reshape(-1, 3)
    extent = np.array([extents(obj, scene) for obj in objects], dtype=float).reshape(-1, 3)
    return Desk(
        source=(ctx.source if ctx and ctx.source else source),
        person=(ctx.person if ctx and ctx.person else "unknown"),
        date=(ctx.date if ctx and ctx.date else ""),
        time_of_day=(ctx.time_of_day if ctx and ctx.time_of_day else ""),
        ids=[obj.id for obj in objects],
        classes=[obj.name for obj in objects],
        centre=centre,
        extent=extent,
        table_size=tuple(ctx.table_size) if ctx and ctx.table_size else None,
        confidences=[obj.classes for obj in objects],
        meshes=tuple(scene.mesh_path(obj) for obj in scene.objects if obj.geometry.type == "mesh"),
    )


def scene_dicts(path: str | Path, warn: Callable[[str], None]) -> list[tuple[str, dict]]:
    """(source, scene data) for a KTH XML folder, a JSONL of scenes, or one scene JSON."""
    from sceneman_cli.context.kth import read_desk_folder
    from sceneman_cli.context.traces import parse_json_line

    if str(path) != STDIN and Path(path).is_dir():
        return [(s["context"]["source"], s) for s in read_desk_folder(Path(path), warn)]
    source = display_name(path)
    text = read_text(path)
    # Lines end at "\n" only (a JSON string may hold U+2028); numbered as in the file, blank ones too.
    lines = [(n, line) for n, line in enumerate(text.split("\n"), 1) if line.strip()]
    if not lines:
        raise InputError(f"{source}: empty file, expected scenes (JSONL) or a KTH XML folder")
    if len(lines) > 1 and _is_json(lines[0][1]):  # JSONL; else a pretty-printed single scene
        return [(f"{source}: line {n}", parse_json_line(line, source, n)) for n, line in lines]
    return [(source, parse_json(text, source))]


def _is_json(text: str) -> bool:
    import json

    try:
        json.loads(text)
    except (ValueError, RecursionError):  # JSONDecodeError is a ValueError
        return False
    return True


def load_desks(path: str | Path, warn: Callable[[str], None]) -> list[Desk]:
    """Validated desks from a KTH XML folder, a JSONL of scenes or one scene (every object but the table)."""
    from sceneman_cli.scene.model import scene_from_data

    # Mesh paths are relative to the file that names them (stdin and XML: the working directory).
    base_dir = Path.cwd() if str(path) == STDIN or Path(path).is_dir() else Path(path).resolve().parent
    desks = []
    for source, data in scene_dicts(path, warn):
        scene = scene_from_data(data, source, base_dir, check_meshes=False)
        desks.append(desk_from_scene(scene, source))
    return desks


# Labelling a desk scores every pair of objects under every pair of classes: (n, n, m, m) floats, a few
# copies of them. 8 million scores (about 250 MB at peak) is 100 objects under 28 classes.
MAX_PAIR_SCORES = 8_000_000


def check_label_size(desk: Desk, n_classes: int, source: str) -> None:
    scores = desk.n_objects**2 * n_classes**2
    if scores > MAX_PAIR_SCORES:
        raise InputError(
            f"{source}: {desk.n_objects:,} objects under {n_classes} classes need {scores:,} pair scores, "
            f"more than the {MAX_PAIR_SCORES:,} a labelling computes; label fewer objects at once"
        )
