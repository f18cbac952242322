"""Camera intrinsics from photos of a chessboard, a ChArUco board or a circle grid (OpenCV's calibrateCamera).

Boards are given as ``chessboard:COLSxROWS:SQUARE`` (inner corners, square side in metres),
``charuco:SQUARES_XxSQUARES_Y:SQUARE:MARKER:DICTIONARY``, ``circles:COLSxROWS:SPACING`` (a symmetric grid of
COLS circles a row, centres SPACING apart) or ``acircles:COLSxROWS:SPACING`` (OpenCV's asymmetric grid, as its
printed ``acircles_pattern`` of 4x11: COLS circles a row, every other row shifted by half a row's spacing;
as in OpenCV's calibration sample, circle j of row i is at ((2j + i mod 2) SPACING, i SPACING), so SPACING is
the distance between rows and half the distance between neighbours in a row). Like ROS's
camera_calibration, two radial coefficients are estimated by default (k3 fixed at 0: a third one overfits
a few views).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.capture.camera import Camera
from sceneman_cli.errors import InputError

MIN_BOARD_PHOTO_SIDE = 32  # pixels: no board of 3 x 3 squares or more can be found in less
MIN_CORNERS = 6  # per ChArUco view; fewer leave the view's pose ill-determined


@dataclass(frozen=True)
class BoardSpec:
    kind: str  # "chessboard", "charuco", "circles" or "acircles"
    cols: int  # chessboard: inner corners across; charuco: squares across; circle grids: circles a row
    rows: int
    square: float  # circle grids: the spacing
    marker: float = 0.0
    dictionary: str = ""

    def charuco_board(self):
        import cv2

        from sceneman_cli.capture.markers import get_dictionary

        return cv2.aruco.CharucoBoard(
            (self.cols, self.rows), self.square, self.marker, get_dictionary(self.dictionary)
        )

    def object_points(self) -> np.ndarray:
        """Chessboard inner corners or circle centres in the board frame, row by row (as detected)."""
        grid = np.mgrid[0 : self.cols, 0 : self.rows].T.reshape(-1, 2).astype(float)
        if self.kind == "acircles":
            grid[:, 0] = 2 * grid[:, 0] + grid[:, 1] % 2
        grid *= self.square
        return np.hstack([grid, np.zeros((len(grid), 1))]).astype(np.float32)

    @property
    def label(self) -> str:
        """The board as ``--board`` takes it."""
        text = f"{self.kind}:{self.cols}x{self.rows}:{self.square:g}"
        return f"{text}:{self.marker:g}:{self.dictionary}" if self.kind == "charuco" else text

    def warnings(self) -> list[str]:
        """A square or spacing above LARGE_SQUARE is allowed but more likely a slip of units."""
        what = "spacing" if self.kind in CIRCLE_GRIDS else "square"
        if self.square <= LARGE_SQUARE:
            return []
        return [
            f"--board {self.label}: a {what} of {self.square:g} m ({self.square * 100:g} cm); metres? "
            f"sizes are in metres (25 mm is 0.025)"
        ]


BOARD_HELP = (
    "chessboard:COLSxROWS:SQUARE (inner corners), charuco:SQUARES_XxSQUARES_Y:SQUARE:MARKER:DICT, "
    "circles:COLSxROWS:SPACING or acircles:COLSxROWS:SPACING"
)
CIRCLE_GRIDS = ("circles", "acircles")
# A printed board's squares: from 2 mm (hardly printable) to 50 cm; sizes are in metres, so 25 means 25 m,
# which is millimetres meant as metres. More than 50 squares a side is not a board anyone prints.
MIN_SQUARE = 0.002
MAX_SQUARE = 0.5
MAX_BOARD_SIDE = 50
LARGE_SQUARE = 0.2  # larger squares are printable, but more often centimetres meant as metres


# Circle radius as a share of the spacing: the asymmetric grid's neighbours are 1.41 spacings apart.
CIRCLE_RADIUS = {"circles": 0.25, "acircles": 0.35}


def circle_grid_extent(spec: BoardSpec) -> tuple[float, float]:
    """Width and height (m) of the printed circle grid: its outer centres and a spacing around them."""
    width, height = spec.object_points()[:, :2].max(axis=0) + 2 * spec.square
    return float(width), float(height)


def circle_grid_image(spec: BoardSpec, pixels_per_metre: float) -> np.ndarray:
    """The circle grid as printed: black discs on white, one spacing of margin around the outer circles.

    The board frame's x runs to the right and its y down the image, as in ``object_points``.
    """
    import cv2

    centres = spec.object_points()[:, :2].astype(float)
    margin = spec.square
    width, height = circle_grid_extent(spec)
    image = np.full((round(height * pixels_per_metre), round(width * pixels_per_metre)), 255, np.uint8)
    shift = 4  # sub-pixel centres: cv2.circle takes fixed-point coordinates
    radius = round(CIRCLE_RADIUS[spec.kind] * spec.square * pixels_per_metre * (1 << shift))
    for x, y in (centres + margin) * pixels_per_metre - 0.5:
        centre = (round(x * (1 << shift)), round(y * (1 << shift)))
        cv2.circle(image, centre, radius, 0, -1, cv2.LINE_AA, shift)
    return image


def parse_board(text: str) -> BoardSpec:
    number = r"(\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
    chess = re.fullmatch(rf"chessboard:(\d+)x(\d+):({number})", text)
    charuco = re.fullmatch(rf"charuco:(\d+)x(\d+):({number}):({number}):(\w+)", text)
    circles = re.fullmatch(rf"(a?circles):(\d+)x(\d+):({number})", text)
    if chess:
        cols, rows = _grid(text, chess[1], chess[2], "inner corners")
        square = float(chess[3])
        _check_length(text, "the square size", square)
        return BoardSpec("chessboard", cols, rows, square)
    if charuco:
        cols, rows = _grid(text, charuco[1], charuco[2], "squares")
        square, marker, dictionary = float(charuco[3]), float(charuco[5]), charuco[7]
        _check_length(text, "the square size", square)
        _check_length(text, "the marker size", marker)
        if not marker < square:
            raise InputError(
                f"--board {text!r}: needs 0 < marker side < square side (got {marker:g} >= {square:g})"
            )
        _check_dictionary(text, cols, rows, dictionary)
        return BoardSpec("charuco", cols, rows, square, marker, dictionary)
    if circles:
        cols, rows = _grid(text, circles[2], circles[3], "circles")
        spacing = float(circles[4])
        _check_length(text, "the spacing", spacing)
        return BoardSpec(circles[1], cols, rows, spacing)
    raise InputError(f"--board {text!r}: expected {BOARD_HELP}, e.g. chessboard:9x6:0.025")


def _grid(text: str, cols: str, rows: str, counted: str) -> tuple[int, int]:
    """The board's columns and rows, within bounds (thousands of digits are refused unconverted)."""
    counts = [int(digits) if len(digits) <= 6 else 10**6 for digits in (cols, rows)]
    if not all(3 <= count <= MAX_BOARD_SIDE for count in counts):
        raise InputError(
            f"--board {text!r}: needs at least 3x3 {counted} and at most {MAX_BOARD_SIDE} a side "
            f"(got {cols}x{rows})"
        )
    return counts[0], counts[1]


def _check_length(text: str, what: str, value: float) -> None:
    """A side of the board in metres; a value far too large is millimetres meant as metres."""
    if value > MAX_SQUARE:
        millimetres = value / 1000 <= MAX_SQUARE
        advice = f"; did you mean {value / 1000:g}?" if millimetres else ""
        raise InputError(
            f"--board {text!r}: {what} is in metres, at most {MAX_SQUARE:g} (got {value:g}{advice})"
        )
    if not value >= MIN_SQUARE:
        raise InputError(
            f"--board {text!r}: {what} is in metres, at least {MIN_SQUARE:g} ({MIN_SQUARE * 1000:g} mm) "
            f"(got {value:g})"
        )


def _check_dictionary(text: str, cols: int, rows: int, name: str) -> None:
    """The dictionary exists and holds a marker for every white square of the board."""
    from sceneman_cli.capture.markers import dictionary_names, get_dictionary

    try:
        held = len(get_dictionary(name).bytesList)
    except ValueError as exc:
        raise InputError(f"--board {text!r}: {exc}") from None
    needed = cols * rows // 2
    if needed > held:
        family = name.rsplit("_", 1)[0]
        larger = [f"{family}_{n}" for n in (100, 250, 1000) if n >= needed] if family[-1].isdigit() else []
        larger = [d for d in larger if d in dictionary_names()]
        advice = f"take {larger[0]} or fewer squares" if larger else "take fewer squares"
        raise InputError(
            f"--board {text!r}: a {cols}x{rows} ChArUco board needs {needed} markers but {name} holds "
            f"{held}; {advice}"
        )


def find_board(gray: np.ndarray, spec: BoardSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """(object points, image points) of the board in one view, or None when it is not found."""
    import cv2

    if spec.kind in ("chessboard", *CIRCLE_GRIDS):
        find = _chessboard_corners if spec.kind == "chessboard" else _circle_centres
        corners = find(gray, spec)
        return None if corners is None else (spec.object_points(), corners)
    board = spec.charuco_board()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    objects, pixels = board.matchImagePoints(corners, ids)
    return objects.reshape(-1, 3).astype(np.float32), pixels.reshape(-1, 2).astype(np.float32)


def _circle_centres(gray: np.ndarray, spec: BoardSpec) -> np.ndarray | None:
    """Circle centres by findCirclesGrid: OpenCV's defaults first, then its clustering grid finder (more
    robust to perspective), then both with a blob detector sized to the image.

    The default blob detector takes blobs of 25 to 5,000 pixels, too small for circles in a close-up
    photo of a few megapixels; the last tries take blobs up to the image's area shared among the circles.
    """
    import cv2

    if min(gray.shape[:2]) < MIN_BOARD_PHOTO_SIDE:
        return None
    pattern = (spec.cols, spec.rows)
    grid = cv2.CALIB_CB_SYMMETRIC_GRID if spec.kind == "circles" else cv2.CALIB_CB_ASYMMETRIC_GRID
    parameters = cv2.SimpleBlobDetector_Params()
    parameters.minArea = 10
    parameters.maxArea = max(5000.0, gray.size / (spec.cols * spec.rows))
    for detector in (cv2.SimpleBlobDetector_create(), cv2.SimpleBlobDetector_create(parameters)):
        for flags in (grid, grid | cv2.CALIB_CB_CLUSTERING):
            found, centres = cv2.findCirclesGrid(gray, pattern, flags=flags, blobDetector=detector)
            if found:
                return centres.reshape(-1, 2).astype(np.float32)
    return None


def _chessboard_corners(gray: np.ndarray, spec: BoardSpec) -> np.ndarray | None:
    """Inner corners: the classic detector refined by cornerSubPix, else the sector-based detector.

    On rendered views the classic corners give focal lengths within 0.1 %, the sector-based ones (more
    robust to blur) within 0.7 % (`make bench-capture`); so the latter is only the fallback.
    """
    import cv2

    if min(gray.shape[:2]) < MIN_BOARD_PHOTO_SIDE:  # OpenCV's detectors assert on tiny images
        return None
    pattern = (spec.cols, spec.rows)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, pattern, flags)
    if found:
        grid = corners.reshape(pattern[1], pattern[0], 2)
        spacing = min(
            np.linalg.norm(np.diff(grid, axis=0), axis=2).min(),
            np.linalg.norm(np.diff(grid, axis=1), axis=2).min(),
        )
        half = int(np.clip(spacing / 4, 2, 5))  # the window must stay well inside the two squares
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.001)
        corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), criteria)
        return corners.reshape(-1, 2).astype(np.float32)
    found, corners = cv2.findChessboardCornersSB(gray, pattern, cv2.CALIB_CB_NORMALIZE_IMAGE)
    return corners.reshape(-1, 2).astype(np.float32) if found else None


@dataclass
class Calibration:
    camera: Camera
    rms: float  # pixels, over every corner of every used view
    view_errors: dict[str, float]  # per used view, rms pixels
    rejected: list[str] = field(default_factory=list)  # views where the board was not found
    view_points: dict[str, np.ndarray] = field(default_factory=dict)  # per used view, the board's pixels

    def coverage(self, cells: int = 64) -> float:
        """The share of the image inside the outline (convex hull) of the board in at least one view."""
        import cv2

        scale = cells / max(self.camera.width, self.camera.height)
        mask = np.zeros((round(self.camera.height * scale), round(self.camera.width * scale)), np.uint8)
        for pixels in self.view_points.values():
            hull = cv2.convexHull(np.round(pixels * scale).astype(np.int32))
            cv2.fillConvexPoly(mask, hull, 1)
        return float(mask.mean())


@dataclass(frozen=True)
class Fixed:
    """What calibrateCamera holds fixed (OpenCV's CALIB_FIX_ASPECT_RATIO, CALIB_FIX_PRINCIPAL_POINT,
    CALIB_ZERO_TANGENT_DIST): square pixels, the principal point at the image centre, no tangential
    distortion. Each removes parameters a few views determine poorly."""

    aspect_ratio: bool = False
    principal_point: bool = False
    tangent: bool = False

    def flags(self, k_coefficients: int) -> int:
        import cv2

        chosen = (
            (k_coefficients == 2, cv2.CALIB_FIX_K3),
            (self.aspect_ratio, cv2.CALIB_FIX_ASPECT_RATIO),
            (self.principal_point, cv2.CALIB_FIX_PRINCIPAL_POINT),
            (self.tangent, cv2.CALIB_ZERO_TANGENT_DIST),
        )
        return sum(flag for wanted, flag in chosen if wanted)


def distinct_views(paths, on_duplicate=None) -> Iterator[tuple[str, np.ndarray]]:
    """(source, image) of each photo, read one at a time; a photo named twice (the same file, or a copy
    with the same bytes) is yielded once: five copies of one view do not calibrate a camera.

    ``on_duplicate(source, first)`` is told of each photo left out.
    """
    import hashlib
    import os

    from sceneman_cli.capture.photos import decode_photo, read_photo

    seen: dict[str, str] = {}  # resolved path or content digest -> the source first seen with it
    for path in paths:
        source = str(path)
        keys = [os.path.realpath(path)]
        if keys[0] not in seen:
            data = read_photo(path)
            keys.append(hashlib.sha256(data).hexdigest())
        first = next((seen[k] for k in keys if k in seen), None)
        if first is not None:
            if on_duplicate:
                on_duplicate(source, first)
            continue
        seen.update(dict.fromkeys(keys, source))
        yield source, decode_photo(data, source)


def calibrate(
    views: Iterable[tuple[str, np.ndarray]],
    spec: BoardSpec,
    min_views: int = 5,
    k_coefficients: int = 2,
    name: str = "camera",
    on_view=None,
    fixed: Fixed = Fixed(),
) -> Calibration:
    """Intrinsics from views of the board; ``views`` is iterated once (photos can be read one at a time)."""
    from sceneman_cli.capture import opencv

    cv2 = opencv()
    size = None
    objects, pixels, used, rejected = [], [], [], []
    for source, image in views:
        if size is None:
            size = image.shape[:2]
        if image.shape[:2] != size:
            raise InputError(
                f"{source}: image is {image.shape[1]}x{image.shape[0]}, the first is {size[1]}x{size[0]}; "
                "calibrate one camera mode at a time"
            )
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        found = find_board(gray, spec)
        if on_view:
            on_view()
        if found is None:
            rejected.append(source)
            continue
        objects.append(found[0])
        pixels.append(found[1])
        used.append(source)
    if size is None:
        raise InputError("no images given")
    if len(used) < min_views:
        raise InputError(
            f"the board was found in {len(used)} of {len(used) + len(rejected)} distinct images; calibration "
            f"needs at least {min_views} (not found in: {', '.join(rejected) or 'none'}). Check --board (a "
            "chessboard is counted in inner corners) and take more views with the whole board in the picture"
        )
    height, width = size
    # the initial matrix only matters for a fixed aspect ratio, which OpenCV takes from it: square pixels
    initial = np.eye(3)
    try:
        rms, matrix, distortion, rvecs, tvecs = cv2.calibrateCamera(
            objects, pixels, (width, height), initial, None, flags=fixed.flags(k_coefficients)
        )
    except cv2.error:
        raise InputError(
            f"the {len(used)} views do not determine the camera; take views of the board from more angles "
            "and distances"
        ) from None
    errors = {}
    for source, obj, pix, rvec, tvec in zip(used, objects, pixels, rvecs, tvecs, strict=True):
        projected, _ = cv2.projectPoints(obj, rvec, tvec, matrix, distortion)
        errors[source] = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - pix) ** 2, axis=1))))
    camera = Camera(np.asarray(matrix, float), np.asarray(distortion, float).ravel()[:5], width, height, name)
    if not (
        np.all(np.isfinite(camera.matrix)) and np.all(np.isfinite(camera.distortion)) and np.isfinite(rms)
    ):
        raise InputError(f"the {len(used)} views do not determine the camera; take views from more angles")
    return Calibration(camera, float(rms), errors, rejected, dict(zip(used, pixels, strict=True)))
