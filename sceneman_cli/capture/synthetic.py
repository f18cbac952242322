"""Synthetic photographs for tests, benchmarks and docs/camera.md: planes and objects through a known camera.

Textures (markers, boards) are warped onto planes with known poses by the homography of a pinhole camera,
objects are drawn as shaded convex solids, and the picture is rendered at ``supersample`` times the
resolution and averaged down (anti-aliased edges), then distorted by the camera's lens model, blurred and
given sensor noise. Everything random takes a seeded ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sceneman_cli.capture.camera import Camera

WHITE = (245, 245, 245)
TABLE_COLOUR = (150, 170, 190)  # BGR: a light wooden table


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """World-to-camera rotation and translation (OpenCV axes: x right, y down, z forward)."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rotation = np.stack([right, down, forward])
    return rotation, -rotation @ eye


def yaw_axes(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([np.cos(yaw), np.sin(yaw), 0.0]), np.array([-np.sin(yaw), np.cos(yaw), 0.0])


def square_corners(centre, x_axis, y_axis, half: float) -> np.ndarray:
    """Corners of a square in image order: top-left, top-right, bottom-right, bottom-left (+y is up)."""
    c, ex, ey = (np.asarray(v, dtype=float) for v in (centre, x_axis, y_axis))
    return np.array(
        [
            c - half * ex + half * ey,
            c + half * ex + half * ey,
            c + half * ex - half * ey,
            c - half * ex - half * ey,
        ]
    )


def marker_texture(dictionary, marker: int, module_px: int = 24, quiet_modules: int = 1) -> np.ndarray:
    """A marker with a white quiet zone, as printed; the black square is ``module_px * (bits + 2)`` wide."""
    import cv2

    side = module_px * (dictionary.markerSize + 2)
    image = cv2.aruco.generateImageMarker(dictionary, marker, side, borderBits=1)
    pad = module_px * quiet_modules
    return cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)


@dataclass
class Renderer:
    """Draws into a supersampled canvas seen by ``camera`` at pose (rotation, translation) world->camera."""

    camera: Camera
    rotation: np.ndarray
    translation: np.ndarray
    supersample: int = 2
    background: tuple[int, int, int] = (70, 70, 75)
    canvas: np.ndarray = field(init=False)

    def __post_init__(self):
        s = self.supersample
        self.canvas = np.empty((self.camera.height * s, self.camera.width * s, 3), np.uint8)
        self.canvas[:] = self.background
        k = self.camera.matrix.copy()
        k[0, 0] *= s
        k[1, 1] *= s
        k[0, 2] = s * (k[0, 2] + 0.5) - 0.5
        k[1, 2] = s * (k[1, 2] + 0.5) - 0.5
        self._k = k

    @property
    def eye(self) -> np.ndarray:
        return -self.rotation.T @ self.translation

    def project(self, points) -> np.ndarray:
        """Ideal (undistorted) supersampled pixel coordinates of world points."""
        cam = np.asarray(points, dtype=float) @ self.rotation.T + self.translation
        if np.any(cam[:, 2] <= 1e-6):
            raise ValueError("a drawn point is behind the camera")
        uv = cam @ self._k.T
        return uv[:, :2] / uv[:, 2:]

    def texture(self, image: np.ndarray, corners) -> None:
        """Warp ``image`` onto the world quad ``corners`` (top-left, top-right, bottom-right, bottom-left)."""
        import cv2

        h, w = image.shape[:2]
        source = np.float32([[0, 0], [w, 0], [w, h], [0, h]]) - 0.5
        target = self.project(corners)
        # warp only the quad's bounding box of the canvas
        low = np.maximum(np.floor(target.min(axis=0)).astype(int) - 1, 0)
        high = np.minimum(np.ceil(target.max(axis=0)).astype(int) + 2, self.canvas.shape[1::-1])
        if np.any(high <= low):
            return
        homography = cv2.getPerspectiveTransform(source, (target - low).astype(np.float32))
        size = (int(high[0] - low[0]), int(high[1] - low[1]))
        colour = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        warped = cv2.warpPerspective(colour, homography, size, flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.full((h, w), 255, np.uint8), homography, size, flags=cv2.INTER_LINEAR)
        alpha = mask.astype(np.float32) / 255.0
        region = self.canvas[low[1] : high[1], low[0] : high[0]]
        region[:] = cv2.blendLinear(warped, region, alpha, 1.0 - alpha)

    def polygon(self, points, colour) -> None:
        import cv2

        shift = 4
        pts = np.round(self.project(points) * (1 << shift)).astype(np.int32)
        cv2.fillConvexPoly(self.canvas, pts, tuple(int(c) for c in colour), cv2.LINE_AA, shift)

    def solid(self, faces: list[np.ndarray], colour) -> None:
        """A convex solid given by its outward-wound faces; only the faces that look at the camera."""
        light = np.array([0.3, -0.4, 0.87])
        for face in faces:
            normal = np.cross(face[1] - face[0], face[2] - face[0])
            normal /= np.linalg.norm(normal)
            if normal @ (self.eye - face.mean(axis=0)) <= 0:
                continue
            shade = 0.55 + 0.45 * max(0.0, float(normal @ light))
            self.polygon(face, np.clip(np.asarray(colour) * shade, 0, 255))

    def finish(self, rng: np.random.Generator, blur: float = 0.6, noise: float = 2.0) -> np.ndarray:
        """Average down, apply the lens distortion, blur (sigma in pixels) and add Gaussian noise."""
        import cv2

        image = cv2.resize(self.canvas, (self.camera.width, self.camera.height), interpolation=cv2.INTER_AREA)
        if np.any(self.camera.distortion):
            map_x, map_y = _distortion_maps(self.camera)
            image = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if blur > 0:
            image = cv2.GaussianBlur(image, (0, 0), blur)
        noisy = image.astype(np.float32) + rng.normal(0.0, noise, image.shape).astype(np.float32)
        return np.clip(noisy, 0, 255).astype(np.uint8)


def _distortion_maps(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """For every distorted pixel, where the ideal image is sampled (its undistorted position)."""
    import cv2

    ys, xs = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float32)
    points = np.stack([xs.ravel(), ys.ravel()], axis=1)[:, None, :]
    ideal = cv2.undistortPoints(points, camera.matrix, camera.distortion, P=camera.matrix)
    ideal = ideal.reshape(camera.height, camera.width, 2)
    return ideal[..., 0].copy(), ideal[..., 1].copy()


def box_faces(centre, yaw: float, size) -> list[np.ndarray]:
    ex, ey = yaw_axes(yaw)
    ez = np.array([0.0, 0.0, 1.0])
    hx, hy, hz = (np.asarray(size) / 2) * np.ones(3)
    c = np.asarray(centre, dtype=float)

    def corner(i, j, k):
        return c + i * hx * ex + j * hy * ey + k * hz * ez

    quads = [
        [(1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1)],
        [(-1, 1, -1), (-1, -1, -1), (-1, -1, 1), (-1, 1, 1)],
        [(1, 1, -1), (-1, 1, -1), (-1, 1, 1), (1, 1, 1)],
        [(-1, -1, -1), (1, -1, -1), (1, -1, 1), (-1, -1, 1)],
        [(-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)],
    ]  # the bottom face never shows from above the table
    return [np.array([corner(*v) for v in quad]) for quad in quads]


def cylinder_faces(centre, radius: float, height: float, sections: int = 48) -> list[np.ndarray]:
    c = np.asarray(centre, dtype=float)
    angles = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1) * radius
    low, high = c + ring - [0, 0, height / 2], c + ring + [0, 0, height / 2]
    sides = [
        np.array([low[i], low[(i + 1) % sections], high[(i + 1) % sections], high[i]])
        for i in range(sections)
    ]
    return [*sides, high]


@dataclass(frozen=True)
class Placement:
    """Where a catalogued object stands: its centre's x, y, its yaw and the height of its support."""

    x: float
    y: float
    yaw: float = 0.0
    support: float = 0.0


OBJECT_COLOURS = [(60, 80, 200), (70, 160, 90), (180, 120, 60), (60, 170, 200), (150, 80, 160), (90, 90, 90)]


def object_centre(obj, placement: Placement, base_dir) -> np.ndarray:
    return np.array([placement.x, placement.y, placement.support + obj.bottom_below_centre(base_dir)])


def render_tabletop(
    camera: Camera,
    rotation: np.ndarray,
    translation: np.ndarray,
    catalog,
    base_dir,
    placements: dict[str, Placement],
    rng: np.random.Generator,
    blur: float = 0.6,
    noise: float = 2.0,
    extra_markers: list[tuple[int, float, tuple[float, float]]] = (),
    world: bool = True,
) -> np.ndarray:
    """A photo of the table with the world marker (unless not ``world``), placed objects and stray markers.

    ``placements`` maps object ids to where they stand; objects are drawn as their boxes or cylinders
    (meshes as their bounding boxes) with their marker on the top face.
    """
    from sceneman_cli.capture.markers import get_dictionary

    dictionary = get_dictionary(catalog.dictionary)
    renderer = Renderer(camera, rotation, translation)
    grain = rng.normal(0, 6, (64, 256)).astype(np.float32)
    table = np.clip(np.asarray(TABLE_COLOUR, np.float32) + grain[..., None], 0, 255).astype(np.uint8)
    renderer.texture(table, [(-0.9, 1.2, 0), (0.9, 1.2, 0), (0.9, -0.35, 0), (-0.9, -0.35, 0)])
    if world:
        _marker(renderer, dictionary, catalog.world.marker, catalog.world.size, np.zeros(3), *yaw_axes(0.0))
    for marker, size, (x, y) in extra_markers:
        _marker(renderer, dictionary, marker, size, np.array([x, y, 0.0]), *yaw_axes(0.3))
    by_id = {obj.id: obj for obj in catalog.objects}
    eye = renderer.eye
    # painter's order: supports before what stands on them, then far before near
    order = sorted(
        placements,
        key=lambda oid: (
            placements[oid].support,
            -np.linalg.norm(object_centre(by_id[oid], placements[oid], base_dir) - eye),
        ),
    )
    for oid in order:
        obj, placement = by_id[oid], placements[oid]
        centre = object_centre(obj, placement, base_dir)
        colour = OBJECT_COLOURS[sorted(by_id).index(oid) % len(OBJECT_COLOURS)]
        geometry = obj.geometry
        if geometry.type == "cylinder":
            renderer.solid(cylinder_faces(centre, geometry.radius, geometry.height), colour)
        else:
            size = geometry.size if geometry.type == "box" else _mesh_size(obj, base_dir)
            renderer.solid(box_faces(centre, placement.yaw, size), colour)
        mx, my = yaw_axes(placement.yaw)
        offset = np.asarray(obj.centre_offset(base_dir))
        marker_centre = centre - (offset[0] * mx + offset[1] * my + offset[2] * np.array([0, 0, 1.0]))
        _marker(renderer, dictionary, obj.marker, obj.size, marker_centre, mx, my)
    return renderer.finish(rng, blur, noise)


def _mesh_size(obj, base_dir) -> np.ndarray:
    from sceneman_cli.scene.meshfile import load_mesh_file

    bounds = load_mesh_file((base_dir / obj.geometry.path).resolve()).bounds
    return bounds[1] - bounds[0]


def _marker(renderer, dictionary, marker, size, centre, ex, ey) -> None:
    texture = marker_texture(dictionary, marker)
    module = size / (dictionary.markerSize + 2)
    corners = square_corners(centre, ex, ey, size / 2 + module)
    renderer.texture(texture, corners)


def camera_for(width: int = 1280, height: int = 720, focal: float = 920.0, distortion=None) -> Camera:
    """A webcam-like camera (about 70 degrees horizontal field of view at the defaults)."""
    matrix = np.array([[focal, 0, width / 2 - 0.5], [0, focal, height / 2 - 0.5], [0, 0, 1]])
    dist = np.zeros(5) if distortion is None else np.asarray(distortion, dtype=float)
    return Camera(matrix, dist, width, height, "synthetic")


def chessboard_texture(cols: int, rows: int, square_px: int = 40) -> np.ndarray:
    """A chessboard of (cols + 1) x (rows + 1) squares (cols x rows inner corners) on a one-square margin."""
    squares = (np.add.outer(np.arange(rows + 1), np.arange(cols + 1)) % 2 == 0).astype(np.uint8)
    board = np.kron(1 - squares, np.ones((square_px, square_px), np.uint8)) * 255
    return np.pad(board, square_px, constant_values=255)


def circle_grid_texture(spec, pixels_per_spacing: int = 40) -> tuple[np.ndarray, tuple[float, float]]:
    """A circle grid (``calibration.BoardSpec`` of kind circles or acircles) as printed, and its extent in
    metres (width, height) for ``board_views``."""
    from sceneman_cli.capture.calibration import circle_grid_image

    image = circle_grid_image(spec, pixels_per_spacing / spec.square)
    return image, (
        image.shape[1] * spec.square / pixels_per_spacing,
        image.shape[0] * spec.square / pixels_per_spacing,
    )


def board_views(
    camera: Camera,
    texture: np.ndarray,
    extent: tuple[float, float],
    count: int,
    rng: np.random.Generator,
    blur: float = 0.6,
    noise: float = 2.0,
) -> list[np.ndarray]:
    """``count`` photos of a planar board (``extent`` its width and height in metres) in random poses
    (tilted up to 40 degrees, 0.35-0.7 m away, anywhere in the picture), each wholly in view."""
    from scipy.spatial.transform import Rotation

    w, h = extent
    local = np.array([[-w / 2, -h / 2, 0], [w / 2, -h / 2, 0], [w / 2, h / 2, 0], [-w / 2, h / 2, 0]])
    views = []
    while len(views) < count:
        tilt = Rotation.from_euler("xyz", [*rng.uniform(-40, 40, 2), rng.uniform(-30, 30)], degrees=True)
        depth = rng.uniform(0.35, 0.7)
        centre = np.array([*rng.uniform(-0.25, 0.25, 2) * depth, depth])
        corners = local @ tilt.as_matrix().T + centre
        renderer = Renderer(camera, np.eye(3), np.zeros(3), background=(110, 110, 110))
        pixels = renderer.project(corners) / renderer.supersample
        if pixels.min() < 10 or np.any(pixels.max(axis=0) > [camera.width - 10, camera.height - 10]):
            continue
        renderer.texture(texture, corners)
        views.append(renderer.finish(rng, blur, noise))
    return views


# What `sceneman markers render` reads: where the camera stands and where each catalogued object stands.
MAX_RENDER_PIXELS = 4096 * 4096  # the supersampled canvas is 4x this many pixels of 3 bytes
MAX_POSE_COORDINATE = 100.0  # m


_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
_COORDINATE = Field(ge=-MAX_POSE_COORDINATE, le=MAX_POSE_COORDINATE)


class _Stand(BaseModel):
    model_config = _STRICT
    x: float = _COORDINATE
    y: float = _COORDINATE
    yaw: float = Field(0.0, ge=-10.0, le=10.0)  # rad
    support: float = Field(0.0, ge=0.0, le=MAX_POSE_COORDINATE)  # height of what it stands on (m)


class _StrayMarker(BaseModel):
    model_config = _STRICT
    id: int = Field(ge=0)
    size: float = Field(gt=0.0, le=1.0)
    x: float = _COORDINATE
    y: float = _COORDINATE


class _Poses(BaseModel):
    model_config = _STRICT
    eye: tuple[float, float, float]
    look_at: tuple[float, float, float] = (0.0, 0.3, 0.0)
    objects: dict[str, _Stand]
    markers: list[_StrayMarker] = Field(default_factory=list, max_length=1000)


def load_poses(path, catalog) -> tuple[np.ndarray, np.ndarray, dict[str, Placement], list]:
    """A poses file (JSON or YAML): the camera's ``eye`` and ``look_at`` points (m, world frame) and, per
    catalogued object id, ``x``, ``y``, ``yaw`` (rad) and ``support`` (the height it stands on); optional
    stray ``markers`` (``id``, ``size``, ``x``, ``y``). Returns the camera pose and the placements."""
    from pydantic import ValidationError

    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import display_name, load_yaml
    from sceneman_cli.validation import raise_for

    source = display_name(path)
    try:
        poses = _Poses.model_validate(load_yaml(path))
    except ValidationError as exc:
        raise_for(exc, source)
    eye, target = np.asarray(poses.eye, dtype=float), np.asarray(poses.look_at, dtype=float)
    if not np.all(np.abs(np.concatenate([eye, target])) <= MAX_POSE_COORDINATE):
        raise InputError(f"{source}: eye and look_at must lie within ±{MAX_POSE_COORDINATE:g} m")
    if np.linalg.norm(target - eye) < 1e-6:
        raise InputError(f"{source}: eye and look_at are the same point")
    if np.linalg.norm(np.cross(target - eye, (0.0, 0.0, 1.0))) < 1e-9:
        raise InputError(f"{source}: the camera looks straight up or down; tilt it (move look_at sideways)")
    known = {obj.id for obj in catalog.objects}
    unknown = sorted(set(poses.objects) - known)
    if unknown:
        raise InputError(f"{source}: objects: {', '.join(unknown)} not in the catalog (it has "
                         f"{', '.join(sorted(known))})")  # fmt: skip
    placements = {oid: Placement(s.x, s.y, s.yaw, s.support) for oid, s in poses.objects.items()}
    strays = [(m.id, m.size, (m.x, m.y)) for m in poses.markers]
    rotation, translation = look_at(eye, target)
    return rotation, translation, placements, strays


def render_photo(camera: Camera, catalog, base_dir, poses_path, seed: int = 0) -> np.ndarray:
    """The photo a camera at the poses file's eye would take of the catalog's objects standing as it says."""
    from sceneman_cli.errors import InputError

    if camera.width * camera.height > MAX_RENDER_PIXELS:
        raise InputError(f"camera: {camera.width} x {camera.height} pixels is larger than the renderer draws "
                         f"(at most {MAX_RENDER_PIXELS:,} pixels)")  # fmt: skip
    rotation, translation, placements, strays = load_poses(poses_path, catalog)
    try:
        return render_tabletop(camera, rotation, translation, catalog, base_dir, placements,
                               np.random.default_rng(seed), extra_markers=strays)  # fmt: skip
    except ValueError as exc:  # a drawn point behind the camera
        raise InputError(f"{poses_path}: {exc} (move the eye back or the objects into view)") from None
