"""Shipped tabletop assets: KIT/YCB-style household objects (boxes, cylinders, meshes) and table layouts.

Everything is generated from a seed, so ``make models`` reproduces the shipped files byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sceneman_cli.fileio import pretty_json, write_atomic
from sceneman_cli.scene.model import Scene, scene_from_data

TABLE_SIZE = (1.2, 0.8, 0.04)
TABLE_CENTRE = (0.0, 0.6, 0.70)  # the agent stands at the origin looking along +y
TABLE_TOP = TABLE_CENTRE[2] + TABLE_SIZE[2] / 2
EDGE_MARGIN = 0.04
LAYOUT_GAP = 0.03  # minimum free space between objects in a generated layout (m)


@dataclass(frozen=True)
class ObjectKind:
    id: str
    name: str
    geometry: dict
    height: float
    yaw_range_deg: float = 20.0


def _box(oid: str, name: str, sx: float, sy: float, sz: float) -> ObjectKind:
    return ObjectKind(oid, name, {"type": "box", "size": [sx, sy, sz]}, sz)


def _cylinder(oid: str, name: str, radius: float, height: float) -> ObjectKind:
    return ObjectKind(oid, name, {"type": "cylinder", "radius": radius, "height": height}, height, 0.0)


def _mesh(oid: str, name: str, height: float) -> ObjectKind:
    return ObjectKind(oid, name, {"type": "mesh", "path": f"meshes/{oid}.obj"}, height, 180.0)


# Sizes in metres, after the KIT and YCB object databases.
CATALOGUE: list[ObjectKind] = [
    _box("apple_tea", "apple tea", 0.07, 0.065, 0.125),
    _box("mint_tea", "mint tea", 0.07, 0.065, 0.125),
    _box("peppermint_tea", "peppermint tea", 0.07, 0.065, 0.125),
    _box("orange_juice", "orange juice", 0.07, 0.07, 0.20),
    _box("milk", "milk", 0.07, 0.07, 0.195),
    _box("rusk", "rusk", 0.16, 0.065, 0.10),
    _box("potato_starch", "potato starch", 0.09, 0.055, 0.15),
    _box("coffee_filters", "coffee filters", 0.13, 0.07, 0.09),
    _box("cracker_box", "cracker box", 0.16, 0.06, 0.21),
    _box("sugar_box", "sugar box", 0.09, 0.04, 0.175),
    _box("pudding_box", "pudding box", 0.09, 0.035, 0.11),
    _box("gelatin_box", "gelatin box", 0.085, 0.03, 0.07),
    _box("sponge", "sponge", 0.11, 0.07, 0.04),
    _cylinder("tomato_soup", "tomato soup can", 0.033, 0.10),
    _cylinder("tuna_can", "tuna fish can", 0.043, 0.033),
    _cylinder("coffee_can", "coffee can", 0.051, 0.14),
    _cylinder("chips_can", "chips can", 0.038, 0.25),
    _cylinder("mustard", "mustard bottle", 0.03, 0.19),
    _mesh("mug", "mug", 0.10),
    _mesh("bowl", "bowl", 0.06),
    _mesh("plate", "plate", 0.02),
    _mesh("wine_glass", "wine glass", 0.20),
]
KINDS = {kind.id: kind for kind in CATALOGUE}

# Layouts: a core every layout shares (so commands like the paper's make sense everywhere) plus extras.
CORE = ["apple_tea", "mint_tea", "orange_juice", "milk"]
LAYOUTS = {
    "kitchen_01": CORE
    + ["rusk", "coffee_can", "tomato_soup", "mug", "bowl", "sugar_box", "sponge", "tuna_can"],
    "kitchen_02": CORE + ["peppermint_tea", "potato_starch", "mustard", "plate", "mug", "gelatin_box"],
    "kitchen_03": CORE + ["coffee_filters", "chips_can", "wine_glass", "bowl", "pudding_box", "tuna_can"],
    "breakfast_01": CORE + ["rusk", "plate", "mug", "sugar_box", "coffee_can", "wine_glass", "gelatin_box"],
    "breakfast_02": CORE + ["cracker_box", "bowl", "mustard", "tomato_soup", "sponge", "peppermint_tea"],
    "pantry_01": CORE
    + [
        "potato_starch",
        "coffee_filters",
        "pudding_box",
        "chips_can",
        "tuna_can",
        "mug",
        "cracker_box",
        "plate",
    ],
}


def _revolved(profile: list[tuple[float, float]], sections: int = 48):
    import trimesh

    return trimesh.creation.revolve(np.array(profile), sections=sections)


def _mug():
    import trimesh

    body = _revolved([(0, -0.05), (0.04, -0.05), (0.04, 0.05), (0.035, 0.05), (0.035, -0.043), (0, -0.043)])
    handle = trimesh.creation.box(extents=[0.014, 0.014, 0.065])
    handle.apply_translation([0.046, 0.0, 0.0])
    return trimesh.util.concatenate([body, handle])


MESH_BUILDERS: dict[str, Callable] = {
    "mug": _mug,
    "bowl": lambda: _revolved(
        [(0, -0.03), (0.04, -0.03), (0.08, 0.03), (0.074, 0.03), (0.036, -0.024), (0, -0.024)]
    ),
    "plate": lambda: _revolved(
        [(0, -0.01), (0.07, -0.01), (0.10, 0.01), (0.095, 0.01), (0.066, -0.005), (0, -0.005)]
    ),
    "wine_glass": lambda: _revolved(
        [
            (0, -0.1),
            (0.035, -0.1),
            (0.035, -0.095),
            (0.005, -0.088),
            (0.005, -0.02),
            (0.034, 0.015),
            (0.04, 0.1),
            (0.036, 0.1),
            (0.03, 0.02),
            (0, 0.0),
        ]
    ),
}


def mesh_files(folder: Path) -> dict[Path, str]:
    """The catalogue's meshes as OBJ text, centred on their bounding box like the primitives."""
    files = {}
    for oid, build in MESH_BUILDERS.items():
        mesh = build()
        mesh.apply_translation(-(mesh.bounds[0] + mesh.bounds[1]) / 2.0)
        text = mesh.export(file_type="obj", digits=6, include_normals=False, include_texture=False)
        files[folder / "meshes" / f"{oid}.obj"] = text
    return files


def _yaw_quaternion(yaw: float) -> list[float]:
    return [0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2))]


def table_object() -> dict:
    return {
        "id": "table",
        "name": "table",
        "position": list(TABLE_CENTRE),
        "orientation": [0.0, 0.0, 0.0, 1.0],
        "geometry": {"type": "box", "size": list(TABLE_SIZE)},
        "movable": False,
    }


def _footprint(kind: ObjectKind) -> float:
    geometry = kind.geometry
    if geometry["type"] == "box":
        return geometry["size"][0] * geometry["size"][1]
    if geometry["type"] == "cylinder":
        return 4 * geometry["radius"] ** 2
    return {"plate": 0.04, "bowl": 0.0256}.get(kind.id, 0.01)


def random_layout(
    object_ids: list[str], rng: np.random.Generator, scene_dir: Path, mesh_prefix: str
) -> Scene:
    """Place the objects upright on the table at random, ``LAYOUT_GAP`` apart (rejection sampling)."""
    from sceneman_cli.scene.geometry import aabb_of

    objects = [table_object()]
    placed_boxes: list[tuple[np.ndarray, np.ndarray]] = []
    half_table = np.array(TABLE_SIZE[:2]) / 2 - EDGE_MARGIN
    # The largest footprints go first, while the table is still empty.
    for oid in sorted(object_ids, key=lambda k: -_footprint(KINDS[k])):
        kind = KINDS[oid]
        geometry = dict(kind.geometry)
        if geometry["type"] == "mesh":
            geometry["path"] = f"{mesh_prefix}{geometry['path']}"
        for _ in range(2000):
            yaw = np.deg2rad(rng.uniform(-kind.yaw_range_deg, kind.yaw_range_deg))
            xy = np.array(TABLE_CENTRE[:2]) + rng.uniform(-half_table, half_table)
            entry = {
                "id": oid,
                "name": kind.name,
                "position": [round(float(xy[0]), 4), round(float(xy[1]), 4), 0.0],
                "orientation": _yaw_quaternion(yaw),
                "geometry": geometry,
                "movable": True,
            }
            probe = scene_from_data({"objects": [entry]}, oid, scene_dir)
            box = aabb_of(probe, probe.objects[0])
            entry["position"][2] = round(TABLE_TOP - float(box.lower[2]), 6)
            lower, upper = box.lower[:2], box.upper[:2]
            inside = np.all(lower >= np.array(TABLE_CENTRE[:2]) - half_table - EDGE_MARGIN / 2) and np.all(
                upper <= np.array(TABLE_CENTRE[:2]) + half_table + EDGE_MARGIN / 2
            )
            free = all(
                np.any(upper + LAYOUT_GAP <= lo) or np.any(up + LAYOUT_GAP <= lower)
                for lo, up in placed_boxes
            )
            if inside and free:
                placed_boxes.append((lower, upper))
                objects.append(entry)
                break
        else:
            raise RuntimeError(f"could not fit {oid!r} on the table")
    return scene_from_data({"version": 1, "objects": objects}, "layout", scene_dir)


def write_scenes(folder: Path, seed: int, force: bool = False) -> list[Path]:
    """Write the meshes and one scene file per layout under ``folder``; returns the scene paths.

    Existing files with other contents are only replaced with ``force`` (they may be edited scenes).
    """
    from sceneman_cli.errors import InputError

    files = mesh_files(folder)
    for path, text in files.items():  # the layouts load the meshes, so they must exist first
        if force or not path.exists():
            write_atomic(path, text)
    rng = np.random.default_rng(seed)
    scene_paths = []
    for name, object_ids in LAYOUTS.items():
        scene_dir = folder / "scenes"
        scene = random_layout(object_ids, rng, scene_dir, mesh_prefix="../")
        path = scene_dir / f"{name}.json"
        files[path] = pretty_json(scene.model_dump(mode="json"))
        scene_paths.append(path)
    changed = [p for p, text in files.items() if p.exists() and p.read_text(encoding="utf-8") != text]
    if changed and not force:
        raise InputError(
            f"{changed[0]}: exists with other contents ({len(changed)} file(s) would change); pass --force"
        )
    for path, text in files.items():
        write_atomic(path, text)
    return scene_paths
