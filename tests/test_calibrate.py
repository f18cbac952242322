"""`sceneman calibrate` on rendered board photos: the focal length within 1 %, refusals, the YAML."""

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
