"""Synthetic desk scenes for the context-model tests: a layout per class, jittered per scene."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

# class: (x, y, length, width, height) on a 1.6 x 0.8 m desk
LAYOUT = {
    "Monitor": (0.8, 0.6, 0.5, 0.2, 0.4),
    "Keyboard": (0.8, 0.2, 0.45, 0.15, 0.03),
    "Mouse": (1.15, 0.2, 0.06, 0.1, 0.04),
    "Mug": (0.3, 0.3, 0.08, 0.08, 0.12),
    "Papers": (0.35, 0.6, 0.3, 0.21, 0.01),
}
_TIMES = ("morning", "afternoon", "evening")


def desk_scene(person: str, k: int, rng: np.random.Generator, classes=tuple(LAYOUT)) -> dict:
    objects = []
    for name in classes:
        x, y, length, width, height = LAYOUT[name]
        size = [v * rng.uniform(0.9, 1.1) for v in (length, width, height)]
        objects.append(
            {
                "id": name.lower(),
                "name": name,
                "position": [x + rng.normal(0, 0.03), y + rng.normal(0, 0.03), size[2] / 2],
                "geometry": {"type": "box", "size": size},
            }  # fmt: skip
        )
    day = 1 + k // 3
    context = {"source": f"{person}_{k}", "person": person, "date": f"2013-11-{day:02d}",
               "time_of_day": _TIMES[k % 3], "table_size": [1.6, 0.8]}  # fmt: skip
    return {"version": 1, "objects": objects, "context": context}


def desk_scenes(persons=("Anna", "Bob", "Carl"), per_person: int = 8, seed: int = 0, classes=tuple(LAYOUT)):
    rng = np.random.default_rng(seed)
    return [desk_scene(p, k, rng, classes) for p in persons for k in range(per_person)]


def write_jsonl(path: Path, scenes: list[dict]) -> Path:
    path.write_text("".join(json.dumps(s) + "\n" for s in scenes))
    return path


def desks_of(scenes: list[dict]):
    from sceneman_cli.context.desks import desk_from_scene
    from sceneman_cli.scene import scene_from_data

    return [
        desk_from_scene(scene_from_data(s, "test", Path.cwd(), check_meshes=False), "test") for s in scenes
    ]
