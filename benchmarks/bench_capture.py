"""Accuracy of the camera setup on rendered photos (run with `make bench-capture`).

* Localisation: random tabletops of the example catalog (`datasets/capture/markers.yaml`, 5-7 objects,
  random yaw) photographed by a 1280x720 webcam-like camera (f = 920 px, k1 = -0.08) from random poses
  0.7-1.2 m from the objects, with blur and sensor noise. For every located object: the error of its centre
  (plane intersection, what `capture` does) next to the error of its marker's own PnP pose, and the yaw
  error of boxes; for world markers of 10, 16 and 20 cm.
* Calibration: chessboard (9x6 inner corners, 25 mm) and ChArUco (7x5, 40/30 mm) from 10 rendered views,
  over several seeds: the focal-length error.
* `--figure PATH`: only the detection picture of docs/camera.md (a fixed scene).
* `--examples DIR`: the docs' camera examples (`make capture-examples`): the fixed scene's photo, its
  camera's intrinsics, six chessboard views to calibrate from, and a two-photo recording for `collect`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CATALOG = REPO / "datasets" / "capture" / "markers.yaml"


def random_tabletop(catalog, base, rng, count):
    from sceneman_cli.capture.synthetic import Placement

    chosen = rng.choice(len(catalog.objects), size=count, replace=False)
    placed, circles = {}, []
    for index in chosen:
        obj = catalog.objects[int(index)]
        g = obj.geometry
        radius = g.radius if g.type == "cylinder" else 0.07 if g.type == "mesh" else np.hypot(*g.size[:2]) / 2
        for _ in range(200):
            x, y = rng.uniform(-0.4, 0.4), rng.uniform(0.16 + radius, 0.6)
            if all(np.hypot(x - cx, y - cy) > radius + r + 0.02 for cx, cy, r in circles):
                placed[obj.id] = Placement(float(x), float(y), float(rng.uniform(-np.pi, np.pi)))
                circles.append((x, y, radius))
                break
    return placed


def localisation(world_size: float, scenes: int, seed: int):
    from sceneman_cli.capture.detect import capture_scene, marker_pose
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.synthetic import camera_for, look_at, object_centre, render_tabletop

    catalog, base = load_catalog(CATALOG)
    catalog = catalog.model_copy(update={"world": catalog.world.model_copy(update={"size": world_size})})
    camera = camera_for(distortion=[-0.08, 0.02, 0, 0, 0])
    rng = np.random.default_rng(seed)
    plane, pnp, yaw, placed_total, located_total, failed = [], [], [], 0, 0, 0
    distances = []
    for _ in range(scenes):
        placements = random_tabletop(catalog, base, rng, int(rng.integers(5, 8)))
        eye = (rng.uniform(-0.35, 0.35), rng.uniform(-0.65, -0.45), rng.uniform(0.5, 0.75))
        rotation, translation = look_at(eye, (rng.uniform(-0.05, 0.05), rng.uniform(0.25, 0.35), 0.0))
        image = render_tabletop(camera, rotation, translation, catalog, base, placements, rng)
        try:
            result = capture_scene(image, camera, catalog, base, "bench")
        except Exception:
            failed += 1
            continue
        by_id = {o.id: o for o in catalog.objects}
        placed_total += len(placements)
        for located in result.located:
            entry = located.entry
            true = object_centre(entry, placements[entry.id], base)
            distances.append(np.linalg.norm(np.asarray(eye) - true))
            plane.append(located.position - true)
            detection = next(d for d in result.detections if d.marker == entry.marker)
            rot, trans = marker_pose(detection, entry.size, camera)
            marker_world = result.world.rotation.T @ (trans - result.world.translation)
            marker_rot = result.world.rotation.T @ rot
            pnp.append(marker_world + marker_rot @ np.asarray(entry.centre_offset(base)) - true)
            if by_id[entry.id].geometry.type == "box":
                difference = (located.yaw - placements[entry.id].yaw + np.pi) % (2 * np.pi) - np.pi
                yaw.append(abs(np.degrees(difference)))
            located_total += 1
    return {
        "plane": np.array(plane),
        "pnp": np.array(pnp),
        "yaw": np.array(yaw),
        "placed": placed_total,
        "located": located_total,
        "failed": failed,
        "distance": np.array(distances),
    }


def calibration(kind: str, seeds: int):
    from sceneman_cli.capture.calibration import calibrate, parse_board
    from sceneman_cli.capture.synthetic import (
        board_views,
        camera_for,
        chessboard_texture,
        circle_grid_texture,
    )

    truth = camera_for(960, 540, 700.0, distortion=[-0.12, 0.05, 0, 0, 0])
    if kind == "chessboard":
        spec = parse_board("chessboard:9x6:0.025")
        texture, extent = chessboard_texture(9, 6), (12 * 0.025, 9 * 0.025)
    elif kind in ("circles", "acircles"):
        spec = parse_board("circles:7x5:0.03" if kind == "circles" else "acircles:4x11:0.02")
        texture, extent = circle_grid_texture(spec)
    else:
        spec = parse_board("charuco:7x5:0.04:0.03:DICT_4X4_50")
        texture, extent = spec.charuco_board().generateImage((9 * 60, 7 * 60), marginSize=60), (0.36, 0.28)
    errors, rms = [], []
    for seed in range(seeds):
        views = board_views(truth, texture, extent, 10, np.random.default_rng(100 + seed))
        result = calibrate([(f"v{k}", v) for k, v in enumerate(views)], spec)
        errors.append(max(abs(f / 700.0 - 1) for f in result.camera.focal) * 100)
        rms.append(result.rms)
    return np.array(errors), np.array(rms)


FIGURE_EYE, FIGURE_TARGET = (0.1, -0.5, 0.6), (0.0, 0.33, 0.0)


def figure_photo(placements=None, seed: int = 0):
    """The fixed scene of docs/camera.md's picture as (image, camera, catalog, catalog folder)."""
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.synthetic import camera_for, look_at, render_tabletop

    catalog, base = load_catalog(CATALOG)
    camera = camera_for(distortion=[-0.08, 0.02, 0, 0, 0])
    rotation, translation = look_at(FIGURE_EYE, FIGURE_TARGET)
    image = render_tabletop(
        camera,
        rotation,
        translation,
        catalog,
        base,
        placements or FIGURE_PLACEMENTS(),
        np.random.default_rng(seed),
        noise=1.0,
        extra_markers=[(30, 0.05, (0.42, 0.05))],  # as write_poses says
    )
    return image, camera, catalog, base


def FIGURE_PLACEMENTS():  # noqa: N802  (a constant that needs the library imported first)
    from sceneman_cli.capture.synthetic import Placement

    return {
        "apple_tea": Placement(-0.28, 0.30, 0.3),
        "mint_tea": Placement(0.26, 0.42, -0.4),
        "orange_juice": Placement(-0.05, 0.55, 0.1),
        "rusk": Placement(0.05, 0.28, -0.2),
        "tuna_can": Placement(0.084, 0.273, 0.0, support=0.1),
        "coffee_can": Placement(-0.3, 0.55),
        "mug": Placement(0.3, 0.2, 2.0),
        "sponge": Placement(0.12, 0.7, 0.6),
    }


def write_poses(path: Path) -> None:
    """The figure's scene as a poses file for `sceneman markers render`, one object a line."""
    import json

    objects = [f"    {json.dumps(oid)}: {json.dumps(vars(p))}" for oid, p in FIGURE_PLACEMENTS().items()]
    markers = [{"id": 30, "size": 0.05, "x": 0.42, "y": 0.05}]
    camera = f'  "eye": {json.dumps(list(FIGURE_EYE))}, "look_at": {json.dumps(list(FIGURE_TARGET))},'
    lines = [
        "{",
        camera,
        '  "objects": {',
        ",\n".join(objects),
        "  },",
        f'  "markers": {json.dumps(markers)}',
        "}",
    ]
    path.write_text("\n".join(lines) + "\n")


def figure(path: Path) -> None:
    import cv2

    from sceneman_cli.capture.detect import capture_scene
    from sceneman_cli.capture.drawing import draw_capture, write_png

    image, camera, catalog, base = figure_photo()
    result = capture_scene(image, camera, catalog, base, "figure")
    drawn = draw_capture(image, camera, result, base)
    write_png(cv2.resize(drawn, (960, 540), interpolation=cv2.INTER_AREA), path)
    print(f"wrote {path}: {len(result.located)} objects located, unknown markers {result.unknown}")


def examples(folder: Path) -> None:
    import cv2

    from sceneman_cli.capture.camera import save_camera
    from sceneman_cli.capture.synthetic import Placement, board_views, chessboard_texture

    folder.mkdir(parents=True, exist_ok=True)
    write_poses(folder / "poses.json")
    image, camera, _, _ = figure_photo()
    quality = [cv2.IMWRITE_JPEG_QUALITY, 92]
    cv2.imwrite(str(folder / "photo.jpg"), image, quality)
    save_camera(camera, folder / "camera.yaml")
    board = chessboard_texture(9, 6), (12 * 0.025, 9 * 0.025)
    views = board_views(camera, *board, 6, np.random.default_rng(7))
    (folder / "calib").mkdir(exist_ok=True)
    for k, view in enumerate(views):
        cv2.imwrite(str(folder / "calib" / f"view_{k}.jpg"), view, quality)
    # A recording to replay: collect's first instruction with --seed 0 (the orange juice behind the mint
    # tea), carried out.
    (folder / "session").mkdir(exist_ok=True)
    after = FIGURE_PLACEMENTS() | {"orange_juice": Placement(0.27, 0.57, 0.1)}
    for k, placements in enumerate((FIGURE_PLACEMENTS(), after)):
        photo, *_ = figure_photo(placements, seed=k)
        cv2.imwrite(str(folder / "session" / f"shot_{k}.jpg"), photo, quality)
    print(f"wrote the camera examples to {folder}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=Path, help="only write the detection picture of docs/camera.md here")
    parser.add_argument("--examples", type=Path, help="only write the camera examples of the docs here")
    parser.add_argument("--scenes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.figure:
        figure(args.figure)
        return
    if args.examples:
        examples(args.examples)
        return
    print(
        "| world marker | photos | objects located | centre error, plane: median / p95 / max (mm) "
        "| marker's own PnP: median / p95 (mm) | box yaw error: median / p95 / max (deg) |"
    )
    print("|---|---|---|---|---|---|")
    for size in (0.10, 0.16, 0.20):
        r = localisation(size, args.scenes, args.seed)
        plane, pnp = np.linalg.norm(r["plane"], axis=1) * 1000, np.linalg.norm(r["pnp"], axis=1) * 1000
        print(
            f"| {size * 100:.0f} cm | {args.scenes - r['failed']} of {args.scenes} | {r['located']} of "
            f"{r['placed']} | {np.median(plane):.1f} / {np.percentile(plane, 95):.1f} / {plane.max():.1f} | "
            f"{np.median(pnp):.1f} / {np.percentile(pnp, 95):.1f} | {np.median(r['yaw']):.2f} / "
            f"{np.percentile(r['yaw'], 95):.2f} / {r['yaw'].max():.2f} |"
        )
        sys.stdout.flush()
    print(f"(objects {r['distance'].min():.2f}-{r['distance'].max():.2f} m from the camera)")
    print()
    print("| board | seeds | focal error: median / max (%) | RMS reprojection: median (px) |")
    print("|---|---|---|---|")
    for kind in ("chessboard", "charuco", "circles", "acircles"):
        errors, rms = calibration(kind, 5)
        print(f"| {kind} | 5 | {np.median(errors):.2f} / {errors.max():.2f} | {np.median(rms):.3f} |")


if __name__ == "__main__":
    main()
