"""A marker catalog, a camera and rendered photos of the table for the capture tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

CATALOG = """\
dictionary: DICT_4X4_50
world: {marker: 0, size: 0.20}
objects:
  - {marker: 7, size: 0.045, id: mug, name: mug, geometry: {type: cylinder, radius: 0.04, height: 0.10}}
  - {marker: 3, size: 0.05, id: apple_tea, name: apple tea, geometry: {type: box, size: [0.07, 0.065, 0.125]}}
  - {marker: 4, size: 0.05, id: mint_tea, name: mint tea, geometry: {type: box, size: [0.07, 0.065, 0.125]}}
  - {marker: 5, size: 0.06, id: cracker_box, name: cracker box,
     geometry: {type: box, size: [0.16, 0.06, 0.21]}}
  - {marker: 9, size: 0.05, id: tuna_can, name: tuna fish can,
     geometry: {type: cylinder, radius: 0.043, height: 0.033}}
  # the marker sits in a corner of the tray's top: the tray's centre is 10 cm right, 6 cm forward of it
  - {marker: 12, size: 0.05, id: tray, name: tray, offset: [0.10, 0.06, -0.015],
     geometry: {type: box, size: [0.32, 0.20, 0.03]}}
furniture:
  - {id: table, name: table, position: [0, 0.2, -0.36], geometry: {type: box, size: [1.2, 0.8, 0.72]},
     movable: false}
"""

# camera poses (eye, look-at) of a webcam on a tripod in front of the table, ~0.9 m from the objects
VIEWS = [((0.05, -0.55, 0.62), (0.0, 0.25, 0.0)), ((-0.4, -0.5, 0.7), (0.05, 0.22, 0.0))]


def write_setup(folder: Path, distortion=(-0.08, 0.02, 0.0, 0.0, 0.0)) -> tuple[Path, Path]:
    """markers.yaml and camera.yaml in ``folder``."""
    from sceneman_cli.capture.camera import save_camera
    from sceneman_cli.capture.synthetic import camera_for

    folder.mkdir(parents=True, exist_ok=True)
    markers = folder / "markers.yaml"
    markers.write_text(CATALOG)
    camera = folder / "camera.yaml"
    save_camera(camera_for(distortion=distortion), camera)
    return markers, camera


def photo(folder: Path, name: str, placements: dict, view: int = 0, seed: int = 0, **options) -> Path:
    """Render the table with ``placements`` (id -> Placement) from VIEWS[view] and save it as PNG."""
    import cv2

    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.synthetic import look_at, render_tabletop

    catalog, base = load_catalog(folder / "markers.yaml")
    camera = load_camera(folder / "camera.yaml")
    rotation, translation = look_at(*VIEWS[view])
    image = render_tabletop(
        camera, rotation, translation, catalog, base, placements, np.random.default_rng(seed), **options
    )
    path = folder / name
    cv2.imwrite(str(path), image)
    return path


def truth(folder: Path, placements: dict) -> dict[str, np.ndarray]:
    """Each placed object's true centre in the scene frame."""
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.synthetic import object_centre

    catalog, base = load_catalog(folder / "markers.yaml")
    by_id = {obj.id: obj for obj in catalog.objects}
    return {oid: object_centre(by_id[oid], p, base) for oid, p in placements.items()}


def yaw_of(quaternion) -> float:
    x, y, z, w = quaternion
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def angle_difference(a: float, b: float) -> float:
    return float((a - b + np.pi) % (2 * np.pi) - np.pi)
