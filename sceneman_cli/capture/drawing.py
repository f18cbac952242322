"""Pictures of what the camera saw: detected markers, the world frame and each located object."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sceneman_cli.capture.camera import Camera
from sceneman_cli.capture.detect import CaptureResult, yaw_matrix

GREEN, RED, YELLOW, WHITE, BLACK = (60, 200, 60), (40, 40, 230), (0, 210, 255), (255, 255, 255), (0, 0, 0)


def draw_capture(image: np.ndarray, camera: Camera, result: CaptureResult, base_dir: Path) -> np.ndarray:
    """The photo with marker outlines (catalogued green, unknown red), the world axes (20 cm, projected
    with the camera pose the scene records) and, per object, its axes (5 cm), its bounding box as located
    and its name."""
    import cv2

    from sceneman_cli.scene.geometry import local_mesh

    canvas = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    scale = max(1, round(canvas.shape[1] / 900))
    known = {r.entry.marker for r in result.located}
    for detection in result.detections:
        colour = (
            GREEN if detection.marker in known else YELLOW if detection.marker == result.world_marker else RED
        )
        cv2.polylines(
            canvas, [np.round(detection.corners).astype(np.int32)], True, colour, scale, cv2.LINE_AA
        )
    world = result.world
    rvec, tvec = world.rvec_tvec(np.eye(3), np.zeros(3))
    if result.scene.camera is not None:
        _draw_world_axes(canvas, camera, result.scene.camera, scale)
    for located in result.located:
        rotation = yaw_matrix(located.yaw)
        obj = result.scene.get(located.entry.id)
        vertices = np.asarray(local_mesh(result.scene, obj).vertices)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        corners = np.array(
            [[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
        )
        points = corners @ rotation.T + located.position
        pixels, _ = cv2.projectPoints(points, rvec, tvec, camera.matrix, camera.distortion)
        pixels = np.round(pixels.reshape(-1, 2)).astype(np.int32)
        for a in range(8):
            for b in range(a + 1, 8):
                if bin(a ^ b).count("1") == 1:  # corners differing in one coordinate share an edge
                    cv2.line(canvas, tuple(pixels[a]), tuple(pixels[b]), WHITE, scale, cv2.LINE_AA)
        rvec_obj, tvec_obj = world.rvec_tvec(rotation, located.position)
        cv2.drawFrameAxes(canvas, camera.matrix, camera.distortion, rvec_obj, tvec_obj, 0.05, 2 * scale)
        support = {"table": "", "unknown": " (height from marker size)"}.get(
            located.support, f" (on {located.support})"
        )
        label = located.entry.name + support
        anchor = tuple(int(v) for v in pixels.min(axis=0) - [0, 6 * scale])
        for colour, thickness in ((BLACK, 4 * scale), (WHITE, scale)):
            cv2.putText(
                canvas, label, anchor, cv2.FONT_HERSHEY_SIMPLEX, 0.65 * scale, colour, thickness, cv2.LINE_AA
            )
    return canvas


WORLD_AXES = 0.2  # m: longer than the world marker's half side, so the axes stand out of it
AXIS_COLOURS = ((0, 0, 255), (0, 200, 0), (255, 0, 0))  # BGR: x red, y green, z blue


def world_axes_pixels(camera: Camera, pose, length: float = WORLD_AXES) -> np.ndarray:
    """Where the scene's origin and the tips of its x, y and z axes (``length`` m) appear in the photo,
    projected with the camera pose the scene records (its optical frame in the world, a ROS transform)."""
    import cv2
    from scipy.spatial.transform import Rotation

    camera_in_world = Rotation.from_quat(pose.rotation).as_matrix()
    rotation = camera_in_world.T  # world to camera
    translation = -rotation @ np.asarray(pose.translation, dtype=float)
    rvec, _ = cv2.Rodrigues(rotation)
    points = np.vstack([np.zeros(3), length * np.eye(3)])
    pixels, _ = cv2.projectPoints(points, rvec, translation, camera.matrix, camera.distortion)
    return pixels.reshape(4, 2)


def _draw_world_axes(canvas: np.ndarray, camera: Camera, pose, scale: int) -> None:
    import cv2

    origin, *tips = np.round(world_axes_pixels(camera, pose)).astype(int)
    for tip, colour, name in zip(tips, AXIS_COLOURS, "xyz", strict=True):
        cv2.arrowedLine(canvas, tuple(origin), tuple(tip), colour, 2 * scale, cv2.LINE_AA, tipLength=0.08)
        anchor = tuple(
            int(v) for v in tip + (tip - origin) / max(np.linalg.norm(tip - origin), 1) * 12 * scale
        )
        cv2.putText(
            canvas, name, anchor, cv2.FONT_HERSHEY_SIMPLEX, 0.7 * scale, colour, 2 * scale, cv2.LINE_AA
        )


def write_png(image: np.ndarray, path: Path) -> None:
    import cv2

    from sceneman_cli.fileio import write_atomic_bytes

    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("PNG encoding failed")
    write_atomic_bytes(path, data.tobytes())
