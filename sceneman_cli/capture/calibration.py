"""Camera intrinsics from photos of a chessboard or a ChArUco board (OpenCV's calibrateCamera).

Boards are given as ``chessboard:COLSxROWS:SQUARE`` (inner corners, square side in metres) or
``charuco:SQUARES_XxSQUARES_Y:SQUARE:MARKER:DICTIONARY``. Like ROS's camera_calibration, two radial
coefficients are estimated by default (k3 fixed at 0: a third one overfits a few views).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.capture.camera import Camera
from sceneman_cli.errors import InputError

MIN_CORNERS = 6  # per ChArUco view; fewer leave the view's pose ill-determined


@dataclass(frozen=True)
class BoardSpec:
    kind: str  # "chessboard" or "charuco"
    cols: int  # chessboard: inner corners across; charuco: squares across
    rows: int
    square: float
    marker: float = 0.0
    dictionary: str = ""

    def charuco_board(self):
        import cv2

        from sceneman_cli.capture.markers import get_dictionary

        return cv2.aruco.CharucoBoard(
            (self.cols, self.rows), self.square, self.marker, get_dictionary(self.dictionary)
        )

    def object_points(self) -> np.ndarray:
        """Chessboard inner corners in the board frame, row by row (findChessboardCornersSB's order)."""
        grid = np.mgrid[0 : self.cols, 0 : self.rows].T.reshape(-1, 2) * self.square
        return np.hstack([grid, np.zeros((len(grid), 1))]).astype(np.float32)


BOARD_HELP = "chessboard:COLSxROWS:SQUARE (inner corners) or charuco:SQUARES_XxSQUARES_Y:SQUARE:MARKER:DICT"


def parse_board(text: str) -> BoardSpec:
    from sceneman_cli.capture.markers import get_dictionary

    number = r"(\d+(?:\.\d*)?|\.\d+)(?:e-?\d+)?"
    chess = re.fullmatch(rf"chessboard:(\d+)x(\d+):({number})", text)
    charuco = re.fullmatch(rf"charuco:(\d+)x(\d+):({number}):({number}):(\w+)", text)
    if chess:
        cols, rows, square = int(chess[1]), int(chess[2]), float(chess[3])
        if cols < 3 or rows < 3 or square <= 0:
            raise InputError(f"--board {text!r}: needs at least 3x3 inner corners and a square side > 0")
        return BoardSpec("chessboard", cols, rows, square)
    if charuco:
        cols, rows = int(charuco[1]), int(charuco[2])
        square, marker, dictionary = float(charuco[3]), float(charuco[5]), charuco[7]
        if cols < 3 or rows < 3 or not 0 < marker < square:
            raise InputError(
                f"--board {text!r}: needs at least 3x3 squares and 0 < marker side < square side"
            )
        try:
            get_dictionary(dictionary)
        except ValueError as exc:
            raise InputError(f"--board {text!r}: {exc}") from None
        return BoardSpec("charuco", cols, rows, square, marker, dictionary)
    raise InputError(f"--board {text!r}: expected {BOARD_HELP}, e.g. chessboard:9x6:0.025")


def find_board(gray: np.ndarray, spec: BoardSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """(object points, image points) of the board in one view, or None when it is not found."""
    import cv2

    if spec.kind == "chessboard":
        corners = _chessboard_corners(gray, (spec.cols, spec.rows))
        return None if corners is None else (spec.object_points(), corners)
    board = spec.charuco_board()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    objects, pixels = board.matchImagePoints(corners, ids)
    return objects.reshape(-1, 3).astype(np.float32), pixels.reshape(-1, 2).astype(np.float32)


def _chessboard_corners(gray: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Inner corners: the classic detector refined by cornerSubPix, else the sector-based detector.

    On rendered views the classic corners give focal lengths within 0.1 %, the sector-based ones (more
    robust to blur) within 0.7 % (`make bench-capture`); so the latter is only the fallback.
    """
    import cv2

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


def calibrate(
    views: list[tuple[str, np.ndarray]],
    spec: BoardSpec,
    min_views: int = 5,
    k_coefficients: int = 2,
    name: str = "camera",
    on_view=None,
) -> Calibration:
    import cv2

    if not views:
        raise InputError("no images given")
    height, width = views[0][1].shape[:2]
    objects, pixels, used, rejected = [], [], [], []
    for source, image in views:
        if image.shape[:2] != (height, width):
            raise InputError(
                f"{source}: image is {image.shape[1]}x{image.shape[0]}, the first is {width}x{height}; "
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
    if len(used) < min_views:
        raise InputError(
            f"the board was found in {len(used)} of {len(views)} images; calibration needs at least "
            f"{min_views} (not found in: {', '.join(rejected) or 'none'}). Check --board (a chessboard is "
            "counted in inner corners) and take more views with the whole board in the picture"
        )
    flags = cv2.CALIB_FIX_K3 if k_coefficients == 2 else 0
    rms, matrix, distortion, rvecs, tvecs = cv2.calibrateCamera(
        objects, pixels, (width, height), None, None, flags=flags
    )
    errors = {}
    for source, obj, pix, rvec, tvec in zip(used, objects, pixels, rvecs, tvecs, strict=True):
        projected, _ = cv2.projectPoints(obj, rvec, tvec, matrix, distortion)
        errors[source] = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - pix) ** 2, axis=1))))
    camera = Camera(np.asarray(matrix, float), np.asarray(distortion, float).ravel()[:5], width, height, name)
    return Calibration(camera, float(rms), errors, rejected)
