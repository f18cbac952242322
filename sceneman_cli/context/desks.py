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
        confidences=[obj.labels for obj in objects],
    )


def scene_dicts(path: str | Path, warn: Callable[[str], None]) -> list[tuple[str, dict]]:
    """(source, scene data) for a KTH XML folder, a JSONL of scenes, or one scene JSON."""
    from sceneman_cli.context.kth import read_desk_folder

    if str(path) != STDIN and Path(path).is_dir():
        return [(s["context"]["source"], s) for s in read_desk_folder(Path(path), warn)]
    source = display_name(path)
    text = read_text(path)
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines:
        raise InputError(f"{source}: empty file, expected scenes (JSONL) or a KTH XML folder")
    if text.lstrip().startswith("{") and len(lines) > 1:
        try:
            return [
                (f"{source}: line {n}", parse_json(line, f"{source}: line {n}"))
                for n, line in enumerate(lines, 1)
            ]
        except InputError:
            pass  # a pretty-printed single scene
    return [(source, parse_json(text, source))]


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
