"""From a photo to a scene: detect the ArUco markers, find the world frame, localise every marked object.

The world marker's pose comes from PnP (``SOLVEPNP_IPPE_SQUARE``, refined by Levenberg-Marquardt): a large
marker gives a good tilt (about 0.2 deg for 20 cm at 1 m). A small object marker's own PnP pose is poor in
depth (centimetres at 1 m), so objects are localised on a plane instead: the marker lies parallel to the
table at a height known from the catalog, and its four corner rays are intersected with that plane. A 2D
rigid fit (Kabsch) of the marker's square to the four points gives the position and yaw. The marker's own
PnP depth only orders the objects, lowest first, so that a support is located before what it carries;
the support (the table, a located object's top, or the catalogued top of an object whose marker is
covered) is the plane on which the square has its catalogued side, nearest the height its size gives.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sceneman_cli.capture.camera import Camera
from sceneman_cli.capture.markers import MarkedObject, MarkerCatalog, get_dictionary
from sceneman_cli.errors import InputError
from sceneman_cli.scene.model import CameraTransform, Scene, SceneObject

# A marker square on its plane whose side differs from the catalog's by more than this share (or by more
# than SIDE_PIXEL_NOISE pixels of its shortest side in the image, for small or foreshortened markers) does
# not stand on that plane: a wrong support, or a wrong size or geometry in the catalog.
SIDE_TOLERANCE = 0.08
SIDE_PIXEL_NOISE = 1.5
# Markers whose shortest side in the image is below this many pixels are localised poorly.
SMALL_MARKER_PX = 12
# A stacked object's xy must fall within the supporting object's footprint grown by this margin (m).
SUPPORT_MARGIN = 0.02
# A marker whose side on the chosen plane exceeds the catalog's by more than this share of the tolerance
# above is localised with a warning: on rendered photos a marker on its true plane is within 2.5 % (5 %
# for a small one at a grazing angle; SIDE_TOLERANCE is 8 %), one 4-5 cm above the plane tried 5-8 %
# larger.
DOUBT_SHARE = 0.5
# Objects on the table needed to measure a photo's scale of marker sides.
MIN_SCALE_MARKERS = 2
# The share of the camera's height above a marker by which the height its side gives may be off: twice
# the 1 % scatter of the sides of markers on their true plane in rendered photos.
SIZE_HEIGHT_NOISE = 0.02


@dataclass(frozen=True)
class Detection:
    marker: int
    corners: np.ndarray  # (4, 2) pixels: top-left, top-right, bottom-right, bottom-left of the black square


@dataclass(frozen=True)
class WorldPose:
    """World (scene) to camera: ``x_cam = rotation @ x_world + translation``."""

    rotation: np.ndarray
    translation: np.ndarray

    @property
    def camera_centre(self) -> np.ndarray:
        return -self.rotation.T @ self.translation

    def camera_transform(self) -> CameraTransform | None:
        """The camera's optical frame in the world (scene) frame, as a ROS transform (None where a wild
        camera file puts it beyond the coordinates a scene may have)."""
        from scipy.spatial.transform import Rotation

        from sceneman_cli.scene.model import MAX_COORDINATE

        if not np.all(np.abs(self.camera_centre) <= MAX_COORDINATE):  # also False for NaN
            return None

        x, y, z, w = Rotation.from_matrix(self.rotation.T).as_quat()  # scalar last, as ROS
        centre = tuple(float(c) for c in self.camera_centre)
        return CameraTransform(translation=centre, rotation=(float(x), float(y), float(z), float(w)))

    def rvec_tvec(self, rotation_world: np.ndarray, origin_world: np.ndarray):
        """OpenCV rvec/tvec of a frame given in world coordinates (for drawing its axes)."""
        import cv2

        rvec, _ = cv2.Rodrigues(self.rotation @ rotation_world)
        return rvec, self.rotation @ origin_world + self.translation


@dataclass(frozen=True)
class Located:
    entry: MarkedObject
    position: np.ndarray  # the object's centre in the scene frame
    yaw: float  # radians about +z
    support: str  # "table", the id of the object it stands on, or "unknown"
    fit_error: float  # rms distance (m) between the fitted square and the intersected corners
    side_ratio: float  # measured side / catalogued side
    doubt: str = ""  # why its height is not known from a visible support


@dataclass
class CaptureResult:
    scene: Scene
    world: WorldPose
    detections: list[Detection]
    located: list[Located]
    missing: list[str] = field(default_factory=list)  # catalogued objects whose marker is not visible
    unknown: list[int] = field(default_factory=list)  # detected marker ids that are not in the catalog
    warnings: list[str] = field(default_factory=list)
    world_marker: int = 0


# Detector passes, in order of preference; a later pass only adds markers the earlier ones missed. The
# contour detector with sub-pixel corners is the most accurate (~0.25 px on rendered photos), but on this
# OpenCV it can miss a large marker whose white border is about one module wide; AprilTag's quad fitting
# finds it (its corners sit half a pixel off, so they are refined with cornerSubPix as well). The last
# passes recover markers whose contour has five corners or whose thin white border merges with the
# background at the default threshold.
DETECTOR_PASSES = (
    ("CORNER_REFINE_SUBPIX", {}),
    ("CORNER_REFINE_APRILTAG", {}),
    ("CORNER_REFINE_SUBPIX", {"adaptiveThreshConstant": 3}),
    ("CORNER_REFINE_SUBPIX", {"polygonalApproxAccuracyRate": 0.02}),
)


def detect_markers(image: np.ndarray, dictionary_name: str) -> list[Detection]:
    """Every marker of the dictionary in the image, corners refined to sub-pixel accuracy."""
    import cv2

    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    dictionary = get_dictionary(dictionary_name)
    found: list[Detection] = []
    for method, overrides in DETECTOR_PASSES:
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = getattr(cv2.aruco, method)
        for name, value in overrides.items():
            setattr(parameters, name, value)
        corners, ids, _ = cv2.aruco.ArucoDetector(dictionary, parameters).detectMarkers(gray)
        for marker, quad in zip(() if ids is None else ids.ravel(), corners, strict=True):
            detection = Detection(int(marker), quad.reshape(4, 2).astype(float))
            if method == "CORNER_REFINE_APRILTAG":
                detection = Detection(detection.marker, _subpixel(gray, detection.corners))
            same = [k for k, other in enumerate(found) if _same_marker(detection, other)]
            if not same:
                found.append(detection)
            elif _area(detection) > 1.02 * max(_area(found[k]) for k in same):
                found = [d for k, d in enumerate(found) if k not in same] + [detection]
    return found


def _area(detection: Detection) -> float:
    x, y = detection.corners[:, 0], detection.corners[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _subpixel(gray: np.ndarray, corners: np.ndarray) -> np.ndarray:
    import cv2

    side = float(np.min(np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1)))
    window = int(np.clip(side / 10, 2, 5))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.01)
    refined = cv2.cornerSubPix(
        gray, corners.reshape(-1, 1, 2).astype(np.float32), (window, window), (-1, -1), criteria
    )
    return refined.reshape(4, 2).astype(float)


def _same_marker(a: Detection, b: Detection) -> bool:
    side = max(np.linalg.norm(a.corners[0] - a.corners[1]), np.linalg.norm(b.corners[0] - b.corners[1]))
    return a.marker == b.marker and np.linalg.norm(a.corners.mean(0) - b.corners.mean(0)) < side / 2


def square_points(size: float) -> np.ndarray:
    """The black square's corners in the marker frame, in detection order (OpenCV's IPPE_SQUARE order)."""
    half = size / 2
    return np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], dtype=float)


def marker_pose(detection: Detection, size: float, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Marker-to-camera rotation and translation from PnP (IPPE_SQUARE, then LM refinement)."""
    import cv2

    points = square_points(size)
    pixels = detection.corners.reshape(4, 1, 2)
    ok, rvec, tvec = cv2.solvePnP(
        points, pixels, camera.matrix, camera.distortion, flags=cv2.SOLVEPNP_IPPE_SQUARE
    )
    if not ok:
        raise InputError(f"marker {detection.marker}: no pose fits its corners")
    rvec, tvec = cv2.solvePnPRefineLM(points, pixels, camera.matrix, camera.distortion, rvec, tvec)
    rotation, _ = cv2.Rodrigues(rvec)
    return rotation, tvec.ravel()


def camera_rays(camera: Camera, pixels: np.ndarray) -> np.ndarray:
    """Unit-depth rays (camera frame) through pixels, with the lens distortion removed."""
    import cv2

    normalised = cv2.undistortPoints(
        pixels.reshape(-1, 1, 2).astype(np.float64), camera.matrix, camera.distortion
    )
    rays = np.ones((len(pixels), 3))
    rays[:, :2] = normalised.reshape(-1, 2)
    return rays


def intersect_plane(world: WorldPose, rays_camera: np.ndarray, height: float) -> np.ndarray | None:
    """Where rays (camera frame) meet the horizontal plane z = height of the world; None if they miss."""
    origin = world.camera_centre
    directions = rays_camera @ world.rotation  # R^T applied to each ray
    if np.any(np.abs(directions[:, 2]) < 1e-9):
        return None
    scale = (height - origin[2]) / directions[:, 2]
    if np.any(scale <= 0):
        return None
    return origin + scale[:, None] * directions


def _rigid_fit(points: np.ndarray, model: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Centre, yaw and rms residual of the rigid 2D map of ``model`` corners onto ``points``."""
    point_mean, model_mean = points.mean(axis=0), model.mean(axis=0)
    p, m = points - point_mean, model - model_mean
    yaw = float(np.arctan2(np.sum(m[:, 0] * p[:, 1] - m[:, 1] * p[:, 0]), np.sum(m * p)))
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    residual = p - m @ rot.T
    return point_mean - rot @ model_mean, yaw, float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


def fit_square(points_xy: np.ndarray, size: float) -> tuple[np.ndarray, float, float, float]:
    """Rigid 2D fit of the marker's square to its four corners: centre, yaw, rms error, side ratio."""
    centre, yaw, error = _rigid_fit(points_xy, square_points(size)[:, :2])
    sides = np.linalg.norm(points_xy - np.roll(points_xy, -1, axis=0), axis=1)
    return centre, yaw, error, float(sides.mean() / size)


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))


def yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def world_pose(detections: list[Detection], catalog: MarkerCatalog, camera: Camera, source: str) -> WorldPose:
    seen = [d for d in detections if d.marker == catalog.world.marker]
    if not seen:
        found = ", ".join(str(d.marker) for d in detections) or "none"
        raise InputError(
            f"{source}: world marker {catalog.world.marker} not visible (markers seen: {found}); "
            "the scene frame needs it"
        )
    if len(seen) > 1:
        raise InputError(
            f"{source}: world marker {catalog.world.marker} seen {len(seen)} times; show it once"
        )
    rotation, translation = marker_pose(seen[0], catalog.world.size, camera)
    if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(translation))):
        raise InputError(
            f"{source}: no pose of the world marker {catalog.world.marker} fits its corners through this "
            "camera; check the camera file (camera_matrix, distortion_coefficients)"
        )
    pose = WorldPose(rotation, translation)
    if pose.camera_centre[2] <= 0:
        raise InputError(f"{source}: the camera is below the world marker's face; is the marker upside down?")
    return pose


def capture_scene(
    image: np.ndarray, camera: Camera, catalog: MarkerCatalog, base_dir: Path, source: str
) -> CaptureResult:
    """Localise the catalogued objects in one photo; raises InputError without markers or world marker."""
    camera.check_image(image.shape, source)
    detections = detect_markers(image, catalog.dictionary)
    if not detections:
        raise InputError(f"{source}: no {catalog.dictionary} markers detected in the image")
    world = world_pose(detections, catalog, camera, source)
    entries = catalog.by_marker()
    warnings: list[str] = []
    unknown = sorted(
        {d.marker for d in detections if d.marker not in entries and d.marker != catalog.world.marker}
    )
    counts: dict[int, int] = {}
    for d in detections:
        counts[d.marker] = counts.get(d.marker, 0) + 1
    candidates = []
    for d in detections:
        if d.marker not in entries:
            continue
        entry = entries[d.marker]
        if counts[d.marker] > 1:
            warnings.append(
                f"{source}: marker {d.marker} ({entry.id}) seen {counts[d.marker]} times; skipped"
            )
            continue
        rotation, translation = marker_pose(d, entry.size, camera)
        centre_world = world.rotation.T @ (translation - world.translation)
        candidates.append((float(centre_world[2]), d, entry))
    candidates.sort(key=lambda c: c[0])  # lowest first, so that supports are known before what they carry
    seen_ids = {entries[d.marker].id for d in detections if d.marker in entries}
    hidden = [obj for obj in catalog.objects if obj.id not in seen_ids]
    located, placed, notes = _locate_all(candidates, catalog, hidden, world, camera, base_dir, source, 1.0)
    # The markers of objects standing on the table measure this photo's scale of marker sides (the
    # detector's corners sit a little inside the squares: 1-2 % on rendered photos); with it, the size
    # of a marker tells a 3 cm support from a 5 cm one.
    on_table = [r.side_ratio for r in located if r.support == "table" and not r.doubt]
    if len(on_table) >= MIN_SCALE_MARKERS:
        scale = float(np.median(on_table))
        located, placed, notes = _locate_all(
            candidates, catalog, hidden, world, camera, base_dir, source, scale
        )
    warnings += notes
    missing = [obj.id for obj in catalog.objects if obj.id not in placed]
    objects = [obj.model_copy(deep=True) for obj in catalog.furniture]
    objects += [placed[obj.id] for obj in catalog.objects if obj.id in placed]  # in catalog order
    if not objects:
        raise InputError(
            f"{source}: no catalogued object visible and no furniture in the catalog; nothing to write"
        )
    camera_pose = world.camera_transform()
    if camera_pose is None:
        warnings.append(f"{source}: the camera is placed at no plausible place; its pose is not written")
    scene = Scene(objects=objects, camera=camera_pose).with_base_dir(base_dir)
    return CaptureResult(scene, world, detections, located, missing, unknown, warnings, catalog.world.marker)


def _locate_all(candidates, catalog, hidden, world, camera, base_dir, source, side_scale):
    """Locate the detected objects, lowest marker first; the located objects, their scene objects and
    the warnings."""
    located: list[Located] = []
    placed: dict[str, SceneObject] = {}
    warnings: list[str] = []
    for _, detection, entry in candidates:
        tops = _hidden_tops(catalog, hidden, placed, base_dir)
        result = _locate(detection, entry, world, camera, base_dir, placed, tops, side_scale)
        if result is None:
            warnings.append(
                f"{source}: marker {detection.marker} ({entry.id}): its corner rays miss its plane"
            )
            continue
        if not _plausible(result):
            warnings.append(
                f"{source}: marker {detection.marker} ({entry.id}): located at no plausible place "
                f"({np.round(result.position, 3).tolist()}); not written: check the camera file"
            )
            continue
        if shortest_side(detection) < SMALL_MARKER_PX:
            warnings.append(
                f"{source}: {entry.id}: its marker spans only {shortest_side(detection):.0f} px in the image "
                "(seen small or at a grazing angle); a higher or closer camera localises it better"
            )
        if result.support == "unknown":
            warnings.append(
                f"{source}: {entry.id}: neither the table nor a detected object explains its marker's "
                f"apparent size; its height ({result.position[2]:.3f} m) comes from that size (less "
                "accurate). Is it standing on something out of view, or are its size or geometry wrong?"
            )
        elif result.doubt:
            warnings.append(f"{source}: {entry.id}: {result.doubt}")
        located.append(result)
        placed[entry.id] = _scene_object(result)
    return located, placed, warnings


def _hidden_tops(catalog, hidden, placed, base_dir) -> dict[str, float]:
    """The top height of each catalogued object whose marker is not seen, were it standing where the
    catalog's ``rests_on`` says (on a located object's top, on another hidden object, else on the table)."""
    from sceneman_cli.scene.geometry import aabb_of

    def surface(obj) -> float:
        below = catalog.resting_chain(obj.id)
        if not below:
            return 0.0
        support = below[0]
        if support.id in placed:
            scene_object = placed[support.id]
            return float(
                aabb_of(Scene(objects=[scene_object]).with_base_dir(base_dir), scene_object).upper[2]
            )
        return surface(support) + support.height(base_dir)

    return {obj.id: surface(obj) + obj.height(base_dir) for obj in hidden}


def _locate(detection, entry, world, camera, base_dir, placed, hidden_tops, side_scale) -> Located | None:
    """The object on the support plane that explains its marker best.

    A plane explains the marker when the marker's square, intersected with it, has the catalogued side
    (and, for a located object's top, the centre falls on its footprint). The candidates are the table,
    the tops of the objects located so far and the tops of catalogued objects whose marker is not seen
    (``hidden_tops``: covered, typically by this very object). Of those that explain it, the object's
    ``rests_on`` is taken if it is among them, else the one nearest the height the square's size gives:
    all intersections scale about the camera centre, so the side ~ (camera height - plane height). When
    none explains it (it stands on something not in view), that height is used (``support`` is
    ``"unknown"``). A height not known from a visible support is explained in ``doubt``. ``side_scale``
    is the side ratio that markers on their true plane show in this photo (1 when not measured).
    """
    from sceneman_cli.scene.geometry import aabb_of

    above = entry.marker_height(base_dir)
    rays = camera_rays(camera, detection.corners)
    tolerance = max(SIDE_TOLERANCE, SIDE_PIXEL_NOISE / shortest_side(detection))
    on_table = _fit_on_plane(world, rays, above, entry)
    if on_table is None:
        return None
    camera_height = world.camera_centre[2]
    sized_height = camera_height - (camera_height - above) * side_scale / on_table[3]  # the marker's face
    supports = [("table", 0.0, None)]
    for oid, obj in placed.items():
        box = aabb_of(Scene(objects=[obj]).with_base_dir(base_dir), obj)
        supports.append((oid, float(box.upper[2]), box))
    supports += [(oid, top, None) for oid, top in hidden_tops.items() if oid != entry.id]
    explaining = []
    for support, top, box in supports:
        fitted = _fit_on_plane(world, rays, top + above, entry)
        if fitted is None or abs(fitted[3] / side_scale - 1) > tolerance:
            continue
        centre = fitted[0]
        if box is not None and not np.all(
            (box.lower[:2] - SUPPORT_MARGIN <= centre) & (centre <= box.upper[:2] + SUPPORT_MARGIN)
        ):
            continue
        explaining.append((support, top, fitted))
    if not explaining:
        fitted = _fit_on_plane(world, rays, sized_height, entry)
        if fitted is None:
            return None
        centre, yaw, error, ratio = fitted
        return _located(entry, centre, sized_height, yaw, "unknown", error, ratio, base_dir)
    declared = [e for e in explaining if e[0] == entry.rests_on]
    ranked = sorted(explaining, key=lambda e: abs(e[1] + above - sized_height))
    support, top, (centre, yaw, error, ratio) = (declared or ranked)[0]
    # hidden objects whose tops the marker's size cannot tell from the chosen plane
    band = abs(top + above - sized_height) + SIZE_HEIGHT_NOISE * (camera_height - sized_height)
    rivals = [
        e
        for e in ranked
        if e[0] in hidden_tops and e[0] != support and abs(e[1] + above - sized_height) < band
    ]
    doubt = ""
    if support not in hidden_tops and rivals:
        names = ", ".join(f"{oid} (top at {rival_top:.3f} m)" for oid, rival_top, _ in rivals)
        doubt = (
            f"placed on {'the table' if support == 'table' else support}, but it may stand on {names}, whose "
            "marker is not visible: its marker's size cannot tell them apart. Give it rests_on in the "
            "catalog if it does"
        )
    elif support in hidden_tops:
        reason = "its rests_on" if declared else "its marker's apparent size"
        doubt = (
            f"stands on {support} ({reason}), whose marker is not visible (covered?); its height comes "
            f"from {support}'s catalogued top at {top:.3f} m, and {support} is not in the scene"
        )
    elif ratio / side_scale - 1 > DOUBT_SHARE * tolerance:  # larger: nearer the camera, on something
        doubt = (
            f"its marker looks {100 * (ratio / side_scale - 1):+.0f} % the catalogued size on "
            f"{'the table' if support == 'table' else support}, which puts what it stands on at about "
            f"{sized_height - above:.3f} m, not {top:.3f} m; placed on {support} anyway. Is it standing on "
            "something not in the catalog (give it a marker or rests_on), or are its size or geometry wrong?"
        )
    return _located(entry, centre, top + above, yaw, support, error, ratio, base_dir, doubt)


def _plausible(located: Located) -> bool:
    """A finite pose within the coordinates a scene may have (a wild camera file puts objects anywhere)."""
    from sceneman_cli.scene.model import MAX_COORDINATE

    position = np.asarray(located.position)
    return bool(np.all(np.isfinite(position)) and np.isfinite(located.yaw)) and bool(
        np.all(np.abs(position) <= MAX_COORDINATE)
    )


def shortest_side(detection: Detection) -> float:
    return float(np.min(np.linalg.norm(detection.corners - np.roll(detection.corners, -1, axis=0), axis=1)))


def _fit_on_plane(world, rays, height, entry):
    points = intersect_plane(world, rays, height)
    return None if points is None else fit_square(points[:, :2], entry.size)


def _located(entry, centre, marker_height, yaw, support, error, ratio, base_dir, doubt="") -> Located:
    marker_centre = np.array([*centre, marker_height])
    position = marker_centre + yaw_matrix(yaw) @ np.asarray(entry.centre_offset(base_dir))
    return Located(entry, position, yaw, support, error, ratio, doubt)


def _scene_object(located: Located) -> SceneObject:
    entry = located.entry
    return SceneObject(
        id=entry.id,
        name=entry.name,
        position=tuple(float(round(v, 5)) for v in located.position),
        orientation=yaw_quaternion(located.yaw),
        geometry=entry.geometry,
        movable=entry.movable,
    )
