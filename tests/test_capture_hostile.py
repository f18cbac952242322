"""Hostile inputs of the camera commands (`markers`, `capture`, `calibrate`, `collect`): each is refused in
one line naming it, with exit status 2, before anything blocks, fills the memory or reaches the terminal."""

import json
import os
import struct
import subprocess
import sys
import zlib

import cv2
import numpy as np
import pytest

from .capture_setup import CATALOG, write_setup
from .conftest import REPO
from .hostile import fifo_that_cannot_hang, one_error_line

EXAMPLES = REPO / "examples" / "capture"


def png_header(width: int, height: int) -> bytes:
    """A PNG that declares width x height pixels and holds none (a small file that decodes to gigabytes)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", b"") + chunk(b"IEND", b"")


def bmp_header(width: int, height: int) -> bytes:
    info = struct.pack("<IiiHHIIiiII", 40, width, height, 1, 24, 0, 0, 2835, 2835, 0, 0)
    return b"BM" + struct.pack("<IHHI", 54, 0, 0, 54) + info + bytes(1000)


def hostile_photo(folder, kind: str):
    """``folder/photos/shot.png`` made hostile; returns it and what its refusal says."""
    photos = folder / "photos"
    photos.mkdir()
    path = photos / "shot.png"
    if kind == "fifo":
        os.mkfifo(path)
        return path, "is a FIFO, expected a regular file"
    if kind == "device":
        path.symlink_to("/dev/zero")
        return path, "is a character device, expected a regular file"
    if kind == "huge file":
        with open(path, "wb") as handle:
            handle.truncate(300 * 2**20)  # sparse: nothing is written
        return path, "300 MiB is more than the 128 MiB cap"
    if kind == "bmp 60000x60000":
        path.write_bytes(bmp_header(60000, 60000))
        return path, "the image declares 3600 megapixels; photos of at most 40 megapixels are read"
    if kind == "png 20000x20000":
        path.write_bytes(png_header(20000, 20000))
        return path, "the image declares 400 megapixels; photos of at most 40 megapixels are read"
    if kind == "png 8000x6000":
        path.write_bytes(png_header(8000, 6000))
        return path, "the image is 8000x6000 (48 megapixels); photos of at most 40 megapixels are read"
    raise AssertionError(kind)


def photo_command(command: str, path, markers, camera, out):
    if command == "capture":
        return ["capture", path, "-c", camera, "--markers", markers, "-o", out / "scene.json"]
    if command == "calibrate":
        return ["calibrate", path, "--board", "chessboard:9x6:0.025", "-o", out / "camera.yaml"]
    return ["collect", "--source", path.parent, "-c", camera, "--markers", markers, "-o", out / "demos"]


KINDS = ["fifo", "device", "huge file", "bmp 60000x60000", "png 20000x20000", "png 8000x6000"]


@pytest.mark.parametrize("command", ["capture", "calibrate", "collect"])
@pytest.mark.parametrize("kind", KINDS)
def test_photos_are_checked_before_they_are_read(cli, tmp_path, command, kind):
    markers, camera = write_setup(tmp_path)
    path, message = hostile_photo(tmp_path, kind)
    out = tmp_path / "out"
    out.mkdir()
    args = photo_command(command, path, markers, camera, out)
    if kind == "fifo":
        with fifo_that_cannot_hang(path):
            line = one_error_line(cli(*args, input="b\nq\n"))
    else:
        line = one_error_line(cli(*args, input="b\nq\n"))
    assert line == f"sceneman: error: {path}: {message}"
    assert not any(out.iterdir())  # nothing written


def run_cli(*args, stdin=""):
    """The command in a process of its own: what the C libraries print on its stderr is seen too."""
    return subprocess.run(
        [sys.executable, "-m", "sceneman_cli", *map(str, args)],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=300,  # a hang guard only
    )


def test_opencv_and_libpng_print_nothing_of_their_own(tmp_path):
    markers, camera = write_setup(tmp_path)
    broken = tmp_path / "broken.png"
    broken.write_bytes(png_header(1280, 720))  # a valid header, no pixel data: libpng complains
    for args in (
        ["capture", broken, "-c", camera, "--markers", markers, "-o", tmp_path / "s.json"],
        ["calibrate", broken, "--board", "chessboard:9x6:0.025", "-o", tmp_path / "c.yaml"],
    ):
        done = run_cli(*args)
        assert done.returncode == 2
        expected = "not an image that can be read (expected PNG, JPEG, TIFF, BMP or WebP)"
        assert done.stderr == f"sceneman: error: {broken}: {expected}\n"
    # no camera at index 150: OpenCV's own "[ WARN:0@...] can't open camera by index" lines stay silent
    done = run_cli("collect", "--device", 150, "-c", camera, "--markers", markers, "-o", tmp_path / "demos")
    assert done.returncode == 2 and done.stderr == "sceneman: error: --device 150: cannot open the camera\n"


def test_a_camera_index_that_overflows_a_c_int_is_refused(cli, tmp_path):
    markers, camera = write_setup(tmp_path)
    result = cli(
        "collect", "--device", "99999999999", "-c", camera, "--markers", markers, "-o", tmp_path / "d"
    )
    line = one_error_line(result)
    assert line == "sceneman: error: --device: a camera index from 0 to 199 (got 99999999999)"
    assert not (tmp_path / "d").exists()


def catalog_with(tmp_path, old: str, new: str):
    assert old in CATALOG
    path = tmp_path / "markers.yaml"
    path.write_text(CATALOG.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("{marker: 3,", "{marker: " + "9" * 5000 + ",", "invalid YAML: Exceeds the limit (4300 digits)"),
        (
            "{marker: 7, size: 0.045",
            "{marker: 7, size: 45",
            "objects[0].size: a marker's side is in metres, at most 2 (got 45; did you mean 0.045?)",
        ),
        (
            "world: {marker: 0, size: 0.20}",
            "world: {marker: 0, size: 1e-9}",
            "world.size: a marker's side is in metres, at least 0.005 (5 mm) (got 1e-09)",
        ),
        (
            "{marker: 3, size: 0.05, id: apple_tea, name: apple tea, geometry: {type: box, size: [0.07,",
            "{marker: 3, size: 0.2, id: apple_tea, name: apple tea, geometry: {type: box, size: [0.075,",
            "objects[1].size: a 200 mm marker does not fit on the 75 x 65 mm top of apple_tea",
        ),
        (
            "radius: 0.043",
            "radius: 0.02",
            "objects[4].size: a 50 mm marker does not fit on the 40 mm round top of tuna_can",
        ),
        (
            "offset: [0.10, 0.06, -0.015]",
            "offset: [0.30, 0.06, -0.015]",
            "objects[5].size: a 50 mm marker does not fit on the 320 x 200 mm top of tray where its offset",
        ),
    ],
)
def test_catalog_numbers_are_bounded_with_their_unit(cli, tmp_path, old, new, message):
    path = catalog_with(tmp_path, old, new)
    assert one_error_line(cli("markers", "check", path)).startswith(f"sceneman: error: {path}: {message}")
    line = one_error_line(cli("markers", "print", path, "-o", tmp_path / "sheet.png", "--dpi", 72))
    assert message in line and not (tmp_path / "sheet.png").exists()


def test_names_from_a_catalog_reach_the_terminal_escaped(cli, tmp_path):
    name = "\x1b[31mmug\x1b[2J\u202e [bold]x[/bold]"
    path = catalog_with(
        tmp_path, "id: mug, name: mug,", 'id: "mug\\e[0m", name: "' + name.replace("\x1b", "\\e") + '",'
    )
    result = cli("markers", "check", path)
    assert result.exit_code == 0, result.stderr
    err = result.stderr
    assert "\x1b" not in err and "\u202e" not in err
    assert (
        "\\x1b[31mmug\\x1b[2J\\u202e [bold]x[/bold]" in err and "mug\\x1b[0m" in err
    )  # markup shown, not applied


@pytest.mark.parametrize(
    "board, message",
    [
        ("chessboard:9x6:1e-300", "the square size is in metres, at least 0.002 (2 mm) (got 1e-300)"),
        ("chessboard:9x6:25", "the square size is in metres, at most 0.5 (got 25; did you mean 0.025?)"),
        ("chessboard:9x6:1e999", "the square size is in metres, at most 0.5 (got inf)"),
        ("chessboard:" + "9" * 5000 + "x6:0.025", "at most 50 a side"),
        (
            "charuco:5x7:0.04:30:DICT_4X4_50",
            "the marker size is in metres, at most 0.5 (got 30; did you mean 0.03?)",
        ),
        (
            "charuco:11x10:0.015:0.01:DICT_4X4_50",
            "a 11x10 ChArUco board needs 55 markers but DICT_4X4_50 holds 50; take DICT_4X4_100 or fewer",
        ),
    ],
)
def test_board_sizes_are_bounded_with_their_unit(cli, tmp_path, board, message):
    photo = EXAMPLES / "calib" / "view_0.jpg"
    for args in (
        ["calibrate", photo, "-o", tmp_path / "c.yaml", "--board"],
        ["markers", "board", "-o", tmp_path / "b.png"],
    ):
        line = one_error_line(cli(*args, board))
        assert line.startswith("sceneman: error: --board '") and message in line
    assert not (tmp_path / "c.yaml").exists() and not (tmp_path / "b.png").exists()


def test_a_photo_is_not_a_collect_source(cli, tmp_path):
    markers, camera = write_setup(tmp_path)
    photo = tmp_path / "shot.jpg"
    cv2.imwrite(str(photo), np.zeros((8, 8, 3), np.uint8))
    result = cli(
        "collect", "--source", photo, "-c", camera, "--markers", markers, "-o", tmp_path / "d", input="b\nq\n"
    )
    assert one_error_line(result) == (
        f"sceneman: error: {photo}: is a photo; --source takes a folder of photos (replayed in name order) "
        "or a scene JSON"
    )
    renamed = tmp_path / "shot.json"  # a photo by its content, whatever its name
    photo.rename(renamed)
    assert "is a photo" in one_error_line(cli("collect", "--source", renamed, "-o", tmp_path / "d"))
    fifo = tmp_path / "live.json"
    os.mkfifo(fifo)
    with fifo_that_cannot_hang(fifo):
        line = one_error_line(cli("collect", "--source", fifo, "-o", tmp_path / "d"))
    assert line == f"sceneman: error: {fifo}: is a FIFO, expected a regular file"


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "data: [-0.08, 0.02, 0.0, 0.0, 0.0]",
            "data: [0, 0, 1.0e+5, 1.0e+5, 0]",
            "no pose of the world marker 0 fits its corners through this camera; check the camera file",
        ),
        (
            "data: [920.0, 0.0, 639.5, 0.0, 920.0, 359.5, 0.0, 0.0, 1.0]",
            "data: [920.0, 0.0, 639.5, 0.0, 920.0, 359.5, 0.0, 0.0, 1.0e+300]",
            "camera_matrix: last row must be [0, 0, 1]",
        ),
    ],
)
def test_a_wild_camera_file_is_one_line(cli, tmp_path, old, new, message):
    camera = tmp_path / "camera.yaml"
    text = (EXAMPLES / "camera.yaml").read_text()
    assert old in text
    camera.write_text(text.replace(old, new))
    markers = REPO / "datasets" / "capture" / "markers.yaml"
    result = cli(
        "capture", EXAMPLES / "photo.jpg", "-c", camera, "--markers", markers, "-o", tmp_path / "s.json"
    )
    assert message in one_error_line(result) and not (tmp_path / "s.json").exists()


def test_objects_a_wild_camera_puts_far_away_are_left_out(cli, tmp_path):
    camera = tmp_path / "camera.yaml"
    text = (EXAMPLES / "camera.yaml").read_text()
    camera.write_text(text.replace("[920.0, 0.0, 639.5, 0.0, 920.0,", "[9.2, 0.0, 639.5, 0.0, 9.2,"))
    markers = REPO / "datasets" / "capture" / "markers.yaml"
    out = tmp_path / "s.json"
    result = cli("capture", EXAMPLES / "photo.jpg", "-c", camera, "--markers", markers, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "(mug): located at no plausible place" in result.stderr and "internal error" not in result.stderr
    assert [o["id"] for o in json.loads(out.read_text())["objects"]] == ["table"]


def test_a_page_too_large_for_memory_is_refused_with_the_resolution_that_fits(cli, tmp_path):
    catalog = tmp_path / "markers.yaml"
    catalog.write_text("dictionary: DICT_4X4_50\nworld: {marker: 0, size: 0.3}\n")  # an A2 page
    line = one_error_line(
        cli("markers", "print", catalog, "-o", tmp_path / "sheet.png", "--dpi", 1200, "--paper", "a2")
    )
    assert line == (
        "sceneman: error: --dpi 1200: the A2 page would have 557 megapixels, more than the 150 a page may "
        "have; give --dpi 622 or less"
    )
    line = one_error_line(
        cli("markers", "board", "chessboard:9x12:0.04", "-o", tmp_path / "b.png", "--dpi", 1200)
    )
    assert "the A2 page would have 557 megapixels" in line and not any(tmp_path.glob("*.png"))


def test_a_scene_to_a_closed_stdout_is_an_error(tmp_path):
    markers = REPO / "datasets" / "capture" / "markers.yaml"
    done = subprocess.run(
        [sys.executable, "-m", "sceneman_cli", "capture", str(EXAMPLES / "photo.jpg"), "-c"]
        + [str(EXAMPLES / "camera.yaml"), "--markers", str(markers), "-o", "-", "-q"],
        preexec_fn=lambda: os.close(1),  # `>&-`
        stderr=subprocess.PIPE,
        text=True,
        timeout=300,  # a hang guard only
    )
    assert done.returncode == 2
    reason = "cannot write the output (Bad file descriptor); redirect it or use -o FILE"
    assert done.stderr == f"sceneman: error: <stdout>: {reason}\n"
