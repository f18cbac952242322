"""Marker catalogs and camera files: validation errors, and `sceneman markers print|check`."""

import cv2
import numpy as np
import pytest

from sceneman_cli.capture.camera import load_camera

from .capture_setup import CATALOG, write_setup


def catalog_with(tmp_path, old: str, new: str):
    assert old in CATALOG
    path = tmp_path / "bad.yaml"
    path.write_text(CATALOG.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "{marker: 3, size: 0.05",
            "{marker: 7, size: 0.05",
            "objects[1].marker: duplicate marker id 7 (also objects[0].marker)",
        ),
        (
            "{marker: 4, size: 0.05",
            "{marker: 0, size: 0.05",
            "objects[2].marker: duplicate marker id 0 (also world.marker)",
        ),
        ("{marker: 7, size: 0.045", "{marker: 7, size: 0", "objects[0].size: must be > 0 (got 0)"),
        ("{marker: 7, size: 0.045", "{marker: 7, size: -0.045", "objects[0].size: must be > 0 (got -0.045)"),
        ("world: {marker: 0, size: 0.20}", "world: {marker: 0, size: 0}", "world.size: must be > 0 (got 0)"),
        (
            "dictionary: DICT_4X4_50",
            "dictionary: DICT_4X4_51",
            "dictionary: unknown ArUco dictionary 'DICT_4X4_51'",
        ),
        (
            "{marker: 9, size: 0.05",
            "{marker: 50, size: 0.05",
            "objects[4].marker: DICT_4X4_50 has markers 0..49 (got 50)",
        ),
        ("id: apple_tea,", "id: mug,", "objects[1].id: duplicate object id 'mug' (also objects[0].id)"),
        ("id: mug, name: mug,", "id: mug, name: mug, colour: red,", "objects[0].colour: unknown field"),
        (
            "id: mug,",
            "id: mug, rests_on: plate,",
            "objects[0].rests_on: no object 'plate' in objects (ids: mug, apple_tea, mint_tea",
        ),
        ("id: mug,", "id: mug, rests_on: mug,", "objects[0].rests_on: mug on mug: objects cannot rest on"),
    ],
)
def test_bad_catalogs_are_refused_with_the_field(cli, tmp_path, old, new, message):
    _, camera = write_setup(tmp_path)
    path = catalog_with(tmp_path, old, new)
    result = cli("markers", "check", path)
    assert result.exit_code == 2, result.stderr
    assert f"{path}: {message}" in result.stderr and "Traceback" not in result.stderr
    image = tmp_path / "x.png"
    cv2.imwrite(str(image), np.zeros((720, 1280, 3), np.uint8))
    result = cli("capture", image, "-c", camera, "--markers", path, "-o", tmp_path / "s.json")
    assert result.exit_code == 2 and message in result.stderr


def camera_text(
    matrix="[920, 0, 639.5, 0, 920, 359.5, 0, 0, 1]", dist="[-0.08, 0.02, 0, 0, 0]", cols=5
) -> str:
    return (
        "image_width: 1280\nimage_height: 720\ncamera_name: webcam\n"
        f"camera_matrix: {{rows: 3, cols: 3, data: {matrix}}}\ndistortion_model: plumb_bob\n"
        f"distortion_coefficients: {{rows: 1, cols: {cols}, data: {dist}}}\n"
    )


def test_a_ros_camera_file_round_trips_and_reads_yaml_1_1_numbers(tmp_path):
    from sceneman_cli.capture.camera import save_camera

    path = tmp_path / "camera.yaml"
    path.write_text(camera_text(dist="[-8e-2, 2.0e-2, 0, 0, 1e-3]"))  # PyYAML reads 1e-3 as a string
    camera = load_camera(path)
    assert camera.distortion.tolist() == [-0.08, 0.02, 0, 0, 0.001] and camera.name == "webcam"
    save_camera(camera, tmp_path / "copy.yaml")
    again = load_camera(tmp_path / "copy.yaml")
    assert np.array_equal(again.matrix, camera.matrix) and np.array_equal(again.distortion, camera.distortion)
    assert "projection_matrix" in (tmp_path / "copy.yaml").read_text()


@pytest.mark.parametrize(
    "text, message",
    [
        (
            camera_text(matrix="[920, 0, 639.5, 0, 0, 359.5, 0, 0, 1]"),
            "camera_matrix: focal lengths must be > 0 and at most 1e+06 pixels (got fx=920, fy=0)",
        ),
        (camera_text(matrix="[0, 0, 0, 0, 0, 0, 0, 0, 0]"), "camera_matrix: focal lengths must be > 0"),
        (
            camera_text(matrix="[1e300, 0, 639.5, 0, 1e300, 359.5, 0, 0, 1]"),
            "camera_matrix: focal lengths must be > 0 and at most 1e+06 pixels (got fx=1e+300, fy=1e+300)",
        ),
        (
            camera_text(matrix="[920, 0, -1e9, 0, 920, 359.5, 0, 0, 1]"),
            "camera_matrix: the principal point (-1e+09, 359.5) is outside the 1280x720 image",
        ),
        (
            camera_text().replace("image_width: 1280", "image_width: 1000000000000"),
            "image_width x image_height: 1000000000000x720 is more than the 40 megapixels a photo may have",
        ),
        (
            camera_text(matrix="[920, 0, 639.5, 0, 920, 359.5]"),
            "camera_matrix: data has 6 numbers, rows x cols is 9",
        ),
        (camera_text(dist="[0, 0, 0]", cols=3), "plumb_bob needs 1 row of 4 or 5 numbers"),
        (camera_text().replace("image_width: 1280", "image_width: -5"), "image_width: must be > 0"),
        (camera_text(matrix="[920, 0, 639.5, 0, .nan, 359.5, 0, 0, 1]"), "must be a finite number"),
    ],
)
def test_bad_camera_files_are_refused(cli, tmp_path, text, message):
    markers, _ = write_setup(tmp_path)
    camera = tmp_path / "bad_camera.yaml"
    camera.write_text(text)
    image = tmp_path / "x.png"
    cv2.imwrite(str(image), np.zeros((720, 1280, 3), np.uint8))
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", tmp_path / "s.json")
    assert result.exit_code == 2, result.stderr
    assert message in result.stderr and str(camera) in result.stderr and "Traceback" not in result.stderr


def test_printed_sheets_hold_every_marker_at_its_true_size(cli, tmp_path):
    from PIL import Image

    from sceneman_cli.capture.markers import get_dictionary, load_catalog

    markers, _ = write_setup(tmp_path)
    out = tmp_path / "sheet.png"
    dpi = 150
    refused = cli("markers", "print", markers, "-o", out, "--dpi", dpi)  # A4: the 20 cm world marker
    assert refused.exit_code == 2 and "does not fit on A4: give --paper a3" in refused.stderr
    assert not any(tmp_path.glob("sheet*.png"))
    result = cli("markers", "print", markers, "-o", out, "--dpi", dpi, "--paper", "a3")
    assert result.exit_code == 0, result.stderr
    pages = sorted(tmp_path.glob("sheet*.png"))
    assert len(pages) >= 1 and "(A3, 150 dpi)" in result.stderr and "A4" not in result.stderr
    catalog, _ = load_catalog(markers)
    sizes = {catalog.world.marker: catalog.world.size} | {o.marker: o.size for o in catalog.objects}
    detector = cv2.aruco.ArucoDetector(get_dictionary(catalog.dictionary), cv2.aruco.DetectorParameters())
    seen = {}
    for page in pages:
        assert Image.open(page).info["dpi"] == pytest.approx((dpi, dpi), abs=0.1)
        corners, ids, _ = detector.detectMarkers(cv2.imread(str(page), cv2.IMREAD_GRAYSCALE))
        for marker, quad in zip(ids.ravel(), corners, strict=True):
            seen[int(marker)] = np.linalg.norm(np.diff(quad.reshape(4, 2), axis=0), axis=1).mean()
    assert set(seen) == set(sizes)
    for marker, side_px in seen.items():
        assert side_px == pytest.approx(sizes[marker] * 1000 / 25.4 * dpi, abs=2.0), marker


def test_markers_check_lists_the_face_heights(cli, tmp_path):
    markers, _ = write_setup(tmp_path)
    result = cli("markers", "check", markers)
    assert result.exit_code == 0, result.stderr
    assert "tray" in result.stderr and "30.0" in result.stderr  # the tray's marker lies on its 3 cm top
    assert "ok (6 objects, 1 furniture)" in result.stderr


def test_the_shipped_example_catalog_is_valid_and_prints_on_a4(cli, tmp_path):
    from .conftest import REPO

    example = REPO / "datasets" / "capture" / "markers.yaml"
    result = cli("markers", "check", example)
    assert result.exit_code == 0, result.stderr
    assert "ok (10 objects, 1 furniture)" in result.stderr and "mug" in result.stderr
    printed = cli("markers", "print", example, "-o", tmp_path / "sheet.png", "--dpi", 72)
    assert printed.exit_code == 0, printed.stderr
    assert "A3" not in printed.stderr and "(A4, 72 dpi)" in printed.stderr


@pytest.mark.parametrize("board", ["chessboard:9x6:0.025", "charuco:5x7:0.035:0.026:DICT_4X4_50"])
def test_printed_calibration_boards_are_found_at_their_true_size(cli, tmp_path, board):
    from sceneman_cli.capture.calibration import find_board, parse_board

    out, dpi = tmp_path / "board.png", 100
    result = cli("markers", "board", board, "-o", out, "--dpi", dpi)
    assert result.exit_code == 0, result.stderr
    assert "(A4, 100 dpi)" in result.stderr
    page = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    spec = parse_board(board)
    objects, pixels = find_board(page, spec)
    assert len(pixels) == (54 if spec.kind == "chessboard" else 24)
    # pixels per metre on the page, from corner to corner, against the print resolution
    scale = np.linalg.norm(pixels[-1] - pixels[0]) / np.linalg.norm(objects[-1] - objects[0])
    assert scale == pytest.approx(dpi / 0.0254, rel=0.01)


POINTS_PER_MM = 72 / 25.4  # PDF units are points


def pdf_pages(path):
    """Each page of a PDF as (media box, filled paths): every path is the list of its closed polygons in
    points. Reads the page objects and their content streams itself (zlib), knowing only the path
    operators m, l, h, f and n."""
    import re
    import zlib

    data = path.read_bytes()

    def body(number: bytes) -> bytes:
        return re.search(rb"(?<![0-9])" + number + rb" 0 obj(.*?)endobj", data, re.S)[1]

    pages = []
    kids = re.search(rb"/Type /Pages.*?/Kids \[([^\]]*)\]", data, re.S)[1]
    for page in re.findall(rb"(\d+) 0 R", kids):
        header = body(page)
        box = [float(v) for v in re.search(rb"/MediaBox \[([^\]]*)\]", header)[1].split()]
        contents = body(re.search(rb"/Contents (\d+) 0 R", header)[1])
        stream = re.search(rb"stream\r?\n(.*?)\r?\nendstream", contents, re.S)[1]
        text = zlib.decompress(stream).decode("latin-1")
        numbers, polygons, current, filled = [], [], [], []
        for token in text.split():
            if re.fullmatch(r"-?\d+(\.\d*)?", token):
                numbers.append(float(token))
                continue
            if token == "m":
                current = [numbers[-2:]]
            elif token == "l":
                current.append(numbers[-2:])
            elif token == "h":
                polygons.append(current)
            elif token == "f":
                filled.append(polygons)
                polygons = []
            elif token == "n":
                polygons = []
            numbers = []
        pages.append((box, filled))
    return pages


def drawn_markers(box, filled, dictionary, pixels_per_point=2.0):
    """The ArUco markers on a page drawn from its filled paths of more than one polygon (id -> side in mm)."""
    width, height = box[2] - box[0], box[3] - box[1]
    page = np.full((round(height * pixels_per_point), round(width * pixels_per_point)), 255, np.uint8)
    for polygons in filled:
        if len(polygons) > 1:
            for polygon in polygons:
                points = np.array(polygon) * [1, -1] + [0, height]  # PDF's y runs upwards
                cv2.fillPoly(
                    page, [np.round(points * pixels_per_point * 16).astype(np.int32)], 0, cv2.LINE_8, 4
                )
    detector = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(page)
    sides = {}
    for marker, quad in zip(() if ids is None else ids.ravel(), corners, strict=True):
        side_px = np.linalg.norm(np.diff(quad.reshape(4, 2), axis=0), axis=1).mean()
        sides[int(marker)] = side_px / pixels_per_point / POINTS_PER_MM
    return sides


def test_a_pdf_sheet_is_vector_and_true_size(cli, tmp_path):
    paper, size_mm = "letter", (215.9, 279.4)  # not the default A4
    from sceneman_cli.capture.markers import get_dictionary, load_catalog

    from .conftest import REPO

    example = REPO / "datasets" / "capture" / "markers.yaml"
    out = tmp_path / "sheet.pdf"
    result = cli("markers", "print", example, "-o", out, "--paper", paper)
    assert result.exit_code == 0, result.stderr
    catalog, _ = load_catalog(example)
    sizes = {catalog.world.marker: catalog.world.size} | {o.marker: o.size for o in catalog.objects}
    pages = pdf_pages(out)
    assert f"wrote {out} ({len(pages)} {paper.upper()} page" in result.stderr
    seen = {}
    for box, filled in pages:
        assert box[2:] == pytest.approx([s * POINTS_PER_MM for s in size_mm], abs=1e-6)
        found = drawn_markers(box, filled, get_dictionary(catalog.dictionary))
        assert not set(found) & set(seen)  # each marker on one page
        seen |= found
    assert set(seen) == set(sizes)
    for marker, side_mm in seen.items():
        assert side_mm == pytest.approx(sizes[marker] * 1000, abs=0.3), marker
    # the black square's outline, read exactly from the path: the 50 mm marker 1 is 50 mm
    outlines = [
        np.ptp(np.vstack([np.array(p) for p in polygons]), axis=0) / POINTS_PER_MM
        for _, filled in pages
        for polygons in filled
        if len(polygons) > 1
    ]
    assert sum(np.allclose(extent, [50.0, 50.0], atol=1e-4) for extent in outlines) == sum(
        1 for size in sizes.values() if size == 0.05
    )


def test_markers_are_packed_onto_as_few_pages_as_their_area_allows(cli, tmp_path):
    """Markers of 5 and 3 cm in turn: laid out in catalog order, rows break early and pages run short."""
    import math

    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.sheet import MARGIN_MM, SCALE_BAR_SPACE_MM, _footprint, _Pen, sheet_items

    objects = "\n".join(
        f"  - {{marker: {k}, size: {0.03 if k % 2 else 0.05}, id: o{k}, name: o{k}, "
        "geometry: {type: box, size: [0.1, 0.1, 0.05]}}"
        for k in range(1, 19)
    )
    path = tmp_path / "many.yaml"
    path.write_text(f"dictionary: DICT_4X4_50\nworld: {{marker: 0, size: 0.05}}\nobjects:\n{objects}\n")
    out = tmp_path / "sheet.pdf"
    result = cli("markers", "print", path, "-o", out)
    assert result.exit_code == 0, result.stderr
    catalog, _ = load_catalog(path)
    pen = _Pen(300)
    area = sum(np.prod(_footprint(item, 4, pen)) for item in sheet_items(catalog))
    usable = (210 - 2 * MARGIN_MM) * (297 - 2 * MARGIN_MM - SCALE_BAR_SPACE_MM)
    assert len(pdf_pages(out)) == math.ceil(area / usable)


def test_objects_resting_on_each_other_in_a_circle_are_refused(cli, tmp_path):
    path = tmp_path / "circle.yaml"
    text = CATALOG.replace("id: mug,", "id: mug, rests_on: tray,").replace(
        "id: tray,", "id: tray, rests_on: mug,"
    )
    path.write_text(text)
    result = cli("markers", "check", path)
    assert result.exit_code == 2
    assert (
        f"{path}: objects[0].rests_on: mug on tray on mug: objects cannot rest on each other" in result.stderr
    )
    assert f"{path}: objects[5].rests_on: tray on mug on tray:" in result.stderr
