"""`sceneman calibrate` on rendered board photos: the focal length within 1 %, refusals, the YAML."""

import json

import cv2
import numpy as np
import pytest

from sceneman_cli.capture.camera import load_camera
from sceneman_cli.capture.synthetic import board_views, camera_for, chessboard_texture

TRUE = camera_for(960, 540, 700.0, distortion=[-0.12, 0.05, 0.0, 0.0, 0.0])


def write_views(folder, images):
    paths = []
    for k, image in enumerate(images):
        path = folder / f"view_{k:02d}.png"
        cv2.imwrite(str(path), image)
        paths.append(path)
    return paths


@pytest.fixture(scope="module")
def chessboard_views(tmp_path_factory):
    images = board_views(TRUE, chessboard_texture(9, 6), (12 * 0.025, 9 * 0.025), 8, np.random.default_rng(0))
    return write_views(tmp_path_factory.mktemp("chess"), images)


def test_chessboard_calibration_recovers_the_focal_length_within_1_percent(cli, tmp_path, chessboard_views):
    out = tmp_path / "camera.yaml"
    result = cli(
        "calibrate", *chessboard_views, "--board", "chessboard:9x6:0.025", "-o", out, "--name", "cam"
    )
    assert result.exit_code == 0, result.stderr
    assert "RMS reprojection error" in result.stderr and "over 8 views" in result.stderr
    camera = load_camera(out)
    assert (camera.width, camera.height, camera.name) == (960, 540, "cam")
    for got, want in zip(camera.focal, TRUE.focal, strict=True):
        assert abs(got / want - 1) < 0.01
    assert camera.distortion[0] == pytest.approx(-0.12, abs=0.03)
    rms = float(result.stderr.split("RMS reprojection error ")[1].split(" px")[0])
    assert 0 < rms < 0.5


def test_charuco_calibration_recovers_the_focal_length_within_1_percent(cli, tmp_path):
    from sceneman_cli.capture.calibration import parse_board

    spec = parse_board("charuco:7x5:0.04:0.03:DICT_4X4_50")
    texture = spec.charuco_board().generateImage((9 * 60, 7 * 60), marginSize=60)
    images = board_views(TRUE, texture, (9 * 0.04, 7 * 0.04), 6, np.random.default_rng(1))
    out = tmp_path / "camera.yaml"
    views = write_views(tmp_path, images)
    result = cli("calibrate", *views, "--board", "charuco:7x5:0.04:0.03:DICT_4X4_50", "-o", out)
    assert result.exit_code == 0, result.stderr
    for got, want in zip(load_camera(out).focal, TRUE.focal, strict=True):
        assert abs(got / want - 1) < 0.01


def test_too_few_views_with_the_board_are_refused(cli, tmp_path, chessboard_views):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((540, 960, 3), 128, np.uint8))
    out = tmp_path / "camera.yaml"
    result = cli("calibrate", *chessboard_views[:3], blank, "--board", "chessboard:9x6:0.025", "-o", out)
    assert result.exit_code == 2 and not out.exists()
    assert "the board was found in 3 of 4 distinct images; calibration needs at least 5" in result.stderr
    assert "blank.png" in result.stderr
    # a board counted in squares instead of inner corners is never found
    result = cli("calibrate", *chessboard_views[:3], "--board", "chessboard:10x7:0.025", "-o", out)
    assert result.exit_code == 2 and "found in 0 of 3" in result.stderr


@pytest.mark.parametrize(
    "board, message",
    [
        ("chessboard:9x6", "expected chessboard:COLSxROWS:SQUARE"),
        ("chessboard:2x6:0.025", "at least 3x3 inner corners"),
        ("charuco:5x7:0.03:0.04:DICT_4X4_50", "0 < marker side < square side"),
        ("charuco:5x7:0.04:0.03:DICT_9X9_1", "unknown ArUco dictionary 'DICT_9X9_1'"),
    ],
)
def test_bad_board_specifications(cli, tmp_path, chessboard_views, board, message):
    result = cli("calibrate", chessboard_views[0], "--board", board, "-o", tmp_path / "c.yaml")
    assert result.exit_code == 2 and message in result.stderr


def test_a_photo_given_many_times_is_one_view(cli, tmp_path, chessboard_views):
    import shutil

    first = chessboard_views[0]
    copy = shutil.copy(first, tmp_path / "copy.png")  # the same bytes under another name
    link = tmp_path / "link.png"
    link.symlink_to(first)
    out = tmp_path / "camera.yaml"
    photos = [first, first, link, copy, chessboard_views[1]]
    result = cli("calibrate", *photos, "--board", "chessboard:9x6:0.025", "-o", out, "--min-views", 3)
    assert result.exit_code == 2 and not out.exists()
    lines = result.stderr.splitlines()
    assert lines[:3] == [
        f"sceneman: warning: {first}: given more than once; counted once",
        f"sceneman: warning: {link}: the same photo as {first}; counted once",
        f"sceneman: warning: {copy}: the same photo as {first}; counted once",
    ]
    assert len(lines) == 4 and lines[3].startswith(
        "sceneman: error: the board was found in 2 of 2 distinct images; calibration needs at least 3"
    )


def opencv_asymmetric_points(cols, rows, spacing):
    """OpenCV's calibration sample: circle j of row i of an asymmetric grid at ((2j + i % 2) s, i s)."""
    return np.array(
        [[(2 * j + i % 2) * spacing, i * spacing, 0] for i in range(rows) for j in range(cols)], np.float32
    )


def opencv_symmetric_points(cols, rows, spacing):
    return np.array([[j * spacing, i * spacing, 0] for i in range(rows) for j in range(cols)], np.float32)


@pytest.mark.parametrize(
    "board, grid_flag, points",
    [
        ("acircles:4x11:0.02", cv2.CALIB_CB_ASYMMETRIC_GRID, opencv_asymmetric_points),
        ("circles:7x5:0.03", cv2.CALIB_CB_SYMMETRIC_GRID, opencv_symmetric_points),
    ],
)
def test_circle_grid_calibration_agrees_with_opencv_on_the_same_detections(
    cli, tmp_path, board, grid_flag, points
):
    from sceneman_cli.capture.calibration import parse_board
    from sceneman_cli.capture.synthetic import circle_grid_texture

    texture, extent = circle_grid_texture(parse_board(board))
    views = write_views(tmp_path, board_views(TRUE, texture, extent, 5, np.random.default_rng(2)))
    out = tmp_path / "camera.yaml"
    result = cli("calibrate", *views, "--board", board, "-o", out, "--json")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    # the oracle: OpenCV's own detector and calibrateCamera, with the object points of its sample
    _, size, spacing = board.split(":")
    cols, rows = map(int, size.split("x"))
    objects, pixels = [], []
    for path in views:
        gray = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2GRAY)
        found, centres = cv2.findCirclesGrid(gray, (cols, rows), flags=grid_flag)
        if not found:
            found, centres = cv2.findCirclesGrid(
                gray, (cols, rows), flags=grid_flag | cv2.CALIB_CB_CLUSTERING
            )
        if found:
            objects.append(points(cols, rows, float(spacing)))
            pixels.append(centres)
    assert len(objects) == len(report["views"]) >= 5
    rms, matrix, _, _, _ = cv2.calibrateCamera(
        objects, pixels, (960, 540), None, None, flags=cv2.CALIB_FIX_K3
    )
    camera = load_camera(out)
    for got, want in zip(camera.focal, (matrix[0, 0], matrix[1, 1]), strict=True):
        assert abs(got / want - 1) < 0.001
    assert report["rms"] == pytest.approx(rms, rel=1e-3)
    for got, want in zip(camera.focal, TRUE.focal, strict=True):  # and both near the truth
        assert abs(got / want - 1) < 0.01


def test_a_circle_grid_is_printed_at_true_size(cli, tmp_path):
    out = tmp_path / "board.png"
    result = cli("markers", "board", "acircles:4x11:0.02", "-o", out, "--dpi", "72")
    assert result.exit_code == 0, result.stderr
    page = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    found, centres = cv2.findCirclesGrid(page, (4, 11), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
    assert found
    centres = centres.reshape(11, 4, 2)
    in_row = np.linalg.norm(np.diff(centres, axis=1), axis=2).mean() / (72 / 25.4)
    between_rows = np.linalg.norm(centres[2:] - centres[:-2], axis=2).mean() / 2 / (72 / 25.4)
    assert in_row == pytest.approx(40.0, abs=0.1) and between_rows == pytest.approx(20.0, abs=0.1)


@pytest.mark.parametrize("board", ["chessboard:9x6:0.3", "circles:4x3:0.25", "acircles:4x5:0.21"])
def test_a_square_or_spacing_over_20_cm_is_asked_about(cli, tmp_path, board):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((64, 64), 128, np.uint8))
    result = cli("calibrate", blank, "--board", board, "-o", tmp_path / "c.yaml", "--min-views", 3)
    assert result.exit_code == 2  # no board in the photo; the warning came first
    assert result.stderr.startswith(f"sceneman: warning: --board {board}: a ")
    assert "metres?" in result.stderr.splitlines()[0]
    result = cli(
        "calibrate", blank, "--board", "circles:4x3:0.2", "-o", tmp_path / "c.yaml", "--min-views", 3
    )
    assert "metres?" not in result.stderr


def test_the_report_has_each_views_error_the_coverage_and_what_was_held_fixed(
    cli, tmp_path, chessboard_views
):
    from matplotlib.path import Path as Outline

    plot = tmp_path / "coverage.png"
    result = cli(
        "calibrate", *chessboard_views, "--board", "chessboard:9x6:0.025", "-o", tmp_path / "c.yaml",
        "--json", "--plot", plot,
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    errors = np.array(list(report["views"].values()))
    assert sorted(report["views"]) == sorted(map(str, chessboard_views)) and np.all(errors > 0)
    # every view has the same 54 corners, so the overall RMS is the root mean square of the views' RMS
    assert report["rms"] == pytest.approx(np.sqrt(np.mean(errors**2)), rel=1e-4)
    # the share of the image inside some view's board outline, counted here on a grid of pixels
    ys, xs = np.mgrid[0:540:4, 0:960:4]
    grid = np.stack([xs.ravel(), ys.ravel()], axis=1)
    inside = np.zeros(len(grid), bool)
    for path in chessboard_views:
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        found, corners = cv2.findChessboardCorners(gray, (9, 6))
        hull = cv2.convexHull(corners).reshape(-1, 2)
        inside |= Outline(hull).contains_points(grid)
    assert report["coverage"] == pytest.approx(inside.mean(), abs=0.03)
    picture = cv2.imread(str(plot))
    assert picture.shape[1] > 600 and len(np.unique(picture.reshape(-1, 3), axis=0)) > 20
    # OpenCV's flags hold what they say
    held = cli(
        "calibrate", *chessboard_views, "--board", "chessboard:9x6:0.025", "-o", tmp_path / "held.yaml",
        "--json", "--fix-aspect-ratio", "--fix-principal-point", "--zero-tangent",
    )  # fmt: skip
    assert held.exit_code == 0, held.stderr
    held = json.loads(held.stdout)
    assert held["fixed"] == {"aspect_ratio": True, "principal_point": True, "tangent": True}
    assert not any(report["fixed"].values())
    f, h = report["camera"], held["camera"]
    assert f["fx"] != f["fy"] and h["fx"] == h["fy"]
    assert (f["cx"], f["cy"]) != ((960 - 1) / 2, (540 - 1) / 2) and (h["cx"], h["cy"]) == (479.5, 269.5)
    assert all(f["distortion"][2:4]) and h["distortion"][2:4] == [0.0, 0.0]
    assert held["rms"] >= report["rms"]  # fewer free parameters fit no better
    assert abs(h["fx"] / TRUE.focal[0] - 1) < 0.01
