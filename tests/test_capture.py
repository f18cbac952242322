"""`sceneman capture` on rendered photos: accuracy, stacking, reports and the detection picture."""

import json

import cv2
import numpy as np
import pytest

from sceneman_cli.capture.synthetic import Placement
from sceneman_cli.scene import load_scene

from .capture_setup import CATALOG, angle_difference, photo, truth, write_setup, yaw_of

TABLETOP = {
    "mug": Placement(-0.30, 0.30, 0.4),
    "apple_tea": Placement(0.22, 0.42, -0.3),
    "mint_tea": Placement(0.30, 0.12, 1.2),
    "cracker_box": Placement(-0.08, 0.58, 0.2),
    "tray": Placement(-0.02, 0.33, 0.1),
    # on the tray's top (3 cm), on the side away from the tray's marker
    "tuna_can": Placement(0.04, 0.35, 0.0, support=0.03),
}


@pytest.fixture
def setup(tmp_path):
    markers, camera = write_setup(tmp_path)
    return tmp_path, markers, camera


@pytest.mark.parametrize("view", [0, 1])
def test_objects_are_localised_within_5_mm_and_2_5_degrees(cli, setup, view):
    folder, markers, camera = setup
    image = photo(folder, f"view{view}.png", TABLETOP, view=view, seed=view)
    out = folder / "scene.json"
    result = cli("capture", image, "--camera", camera, "--markers", markers, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "located 6 of 6 objects" in result.stderr and "tuna_can (on tray)" in result.stderr
    scene = load_scene(out)
    expected = truth(folder, TABLETOP)
    assert scene.get("table").movable is False and not scene.get("table").position[2] != -0.36
    for oid, centre in expected.items():
        obj = scene.get(oid)
        error = np.linalg.norm(np.subtract(obj.position, centre))
        assert error < 0.005, f"{oid}: {error * 1000:.1f} mm"
        if oid not in ("mug", "tuna_can"):  # a cylinder's yaw is the marker's, any value is right
            assert abs(np.degrees(angle_difference(yaw_of(obj.orientation), TABLETOP[oid].yaw))) < 2.5, oid


def test_plane_intersection_beats_the_markers_own_pnp_depth(setup):
    """The reason for intersecting rays with the marker's plane: PnP of a 4.5 cm marker is off in depth."""
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.detect import capture_scene, marker_pose
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.photos import load_image

    folder, markers, camera_file = setup
    image = load_image(photo(folder, "a.png", TABLETOP, seed=3))
    camera = load_camera(camera_file)
    catalog, base = load_catalog(markers)
    result = capture_scene(image, camera, catalog, base, "a.png")
    expected = truth(folder, TABLETOP)
    plane, pnp = [], []
    for located in result.located:
        detection = next(d for d in result.detections if d.marker == located.entry.marker)
        rotation, translation = marker_pose(detection, located.entry.size, camera)
        marker_world = result.world.rotation.T @ (translation - result.world.translation)
        offset = np.asarray(located.entry.centre_offset(base))
        true_marker = expected[located.entry.id] - _yawed(offset, TABLETOP[located.entry.id].yaw)
        pnp.append(np.linalg.norm(marker_world - true_marker))
        plane.append(np.linalg.norm(located.position - expected[located.entry.id]))
    assert max(plane) < 0.005 and np.mean(plane) < np.mean(pnp) / 2


def _yawed(offset, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1], offset[2]])


def test_missing_and_unknown_markers_are_reported_and_plotted(cli, setup):
    folder, markers, camera = setup
    some = {k: TABLETOP[k] for k in ("mug", "mint_tea")}
    image = photo(folder, "b.png", some, extra_markers=[(21, 0.05, (0.35, 0.55))])
    out, plot = folder / "scene.json", folder / "detections.png"
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", out, "--plot", plot)
    assert result.exit_code == 0, result.stderr
    assert "not visible: apple_tea (marker 3), cracker_box (marker 5)" in result.stderr
    assert "markers not in" in result.stderr and ": 21" in result.stderr
    assert [o["id"] for o in json.loads(out.read_text())["objects"]] == ["table", "mug", "mint_tea"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_stacked_object_whose_support_is_out_of_the_catalog_gets_its_height_from_its_marker_size(
    cli, setup
):
    folder, markers, camera = setup
    # the tuna can stands on the apple tea, whose marker it covers; then the catalog forgets the teas and
    # the mug (as tall or nearly: each would be taken for the hidden support)
    placements = {"apple_tea": Placement(0.2, 0.4), "tuna_can": Placement(0.2, 0.4, support=0.125)}
    image = photo(folder, "c.png", placements)
    expected = truth(folder, placements)["tuna_can"]
    lines = markers.read_text().splitlines()
    markers.write_text("\n".join(line for line in lines if "_tea" not in line and "mug" not in line))
    out = folder / "scene.json"
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "tuna_can: neither the table nor a detected object explains" in result.stderr
    assert load_scene(out).get("tuna_can").position[2] == pytest.approx(expected[2], abs=0.015)


BOOK_AND_TAPE = """\
  - {marker: 14, size: 0.04, id: tape, name: tape roll,
     geometry: {type: cylinder, radius: 0.035, height: 0.05}}
  - {marker: 15, size: 0.05, id: book, name: book, geometry: {type: box, size: [0.21, 0.15, BOOK]}}
"""


def on_the_book(book: float) -> dict:
    """The tape roll on the book's marker, the mug and the apple tea on the table."""
    return {
        "book": Placement(0.15, 0.35, 0.2),
        "tape": Placement(0.15, 0.35, support=book),
        "mug": Placement(0.4, 0.3),
        "apple_tea": Placement(-0.05, 0.35),
    }


@pytest.fixture(scope="module")
def book_photos(tmp_path_factory):
    """A photo of the tape roll on a book of each height, with where the tape roll truly is."""
    photos = {}
    for book in (0.05, 0.04, 0.025):
        folder = tmp_path_factory.mktemp(f"book{book}")
        markers, _ = write_setup(folder)
        markers.write_text(
            CATALOG.replace("furniture:", BOOK_AND_TAPE.replace("BOOK", str(book)) + "furniture:")
        )
        image = cv2.imread(str(photo(folder, "book.png", on_the_book(book))))
        photos[book] = (folder, image, truth(folder, on_the_book(book))["tape"])
    return photos


ALL = None


@pytest.mark.parametrize(
    "book, kept, rests_on, message",
    [
        # the book in the catalog: on its catalogued top, from the tape roll's marker size or its rests_on
        (
            0.05,
            ALL,
            False,
            ": tape: stands on book (its marker's apparent size), whose marker is not visible",
        ),
        (0.05, ALL, True, ": tape: stands on book (its rests_on), whose marker is not visible"),
        # not: taken for another hidden object of about the book's height, and said so
        (0.05, ("mug", "apple_tea", "tuna_can", "tray", "tape"), False, ": tape: stands on "),
        # not, nor anything as tall: no plane explains its marker, its height comes from the marker's size
        (
            0.05,
            ("mug", "apple_tea", "tape"),
            False,
            ": tape: neither the table nor a detected object explains",
        ),
        # a book of 4 cm, not in the catalog: the table explains its marker, barely
        (0.04, ("mug", "apple_tea", "tape"), False, ": tape: its marker looks +"),
        # a thin book: its marker's size cannot tell the book from the table
        (
            0.025,
            ("mug", "apple_tea", "tape", "book"),
            False,
            ": tape: placed on the table, but it may stand on book",
        ),
    ],
)
def test_an_object_on_a_hidden_support_is_within_1_cm_or_named(book_photos, book, kept, rests_on, message):
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.detect import capture_scene
    from sceneman_cli.capture.markers import load_catalog

    folder, image, expected = book_photos[book]
    full = (folder / "markers.yaml").read_text()
    entries = full.split("\nfurniture:")[0].split("\n  - ")  # the header, then one entry each
    kept_entries = [e for e in entries[1:] if kept is ALL or any(f"id: {o}," in e for o in kept)]
    text = "\n  - ".join([entries[0], *kept_entries])
    if rests_on:
        text = text.replace("id: tape,", "id: tape, rests_on: book,")
    variant = folder / "variant.yaml"
    variant.write_text(text)
    catalog, base = load_catalog(variant)
    result = capture_scene(image, load_camera(folder / "camera.yaml"), catalog, base, "book.png")
    named = [w for w in result.warnings if message in w]
    assert len(named) == 1, result.warnings
    tape = next(r for r in result.located if r.entry.id == "tape")
    error = np.linalg.norm(tape.position - expected)
    if kept is ALL or "neither" in message:
        assert error < 0.01
    if kept is ALL:
        assert tape.support == "book" and len(result.warnings) == 1  # nothing said of the mug or the tea


def test_missing_world_marker_is_an_error(cli, setup):
    folder, markers, camera = setup
    image = photo(folder, "d.png", {"mug": TABLETOP["mug"]}, world=False)
    out = folder / "scene.json"
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", out)
    assert result.exit_code == 2
    assert "world marker 0 not visible (markers seen: 7)" in result.stderr
    assert not out.exists() and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "make, message",
    [
        (
            lambda p: cv2.imwrite(str(p), np.full((720, 1280, 3), 200, np.uint8)),
            "no DICT_4X4_50 markers detected",
        ),
        (lambda p: p.write_text("not a picture"), "not an image that can be read (expected PNG, JPEG"),
        (lambda p: p.write_bytes(b""), "empty file, expected an image"),
        (
            lambda p: cv2.imwrite(str(p), np.zeros((480, 640, 3), np.uint8)),
            "image is 640x480 but the camera was calibrated at 1280x720",
        ),
    ],
)
def test_bad_images_are_refused_in_one_line(cli, setup, make, message):
    folder, markers, camera = setup
    image = folder / "photo.png"
    make(image)
    out = folder / "scene.json"
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", out)
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and message in result.stderr and str(image) in result.stderr
    assert not out.exists()


def test_a_photo_is_never_read_from_stdin(cli, setup):
    folder, markers, camera = setup
    result = cli("capture", "-", "-c", camera, "--markers", markers, "-o", folder / "scene.json", input="")
    assert result.exit_code == 2
    assert result.stderr == "sceneman: error: -: photos are read from files, not stdin; name the image file\n"


def test_capture_never_overwrites_its_inputs(cli, setup):
    folder, markers, camera = setup
    image = photo(folder, "e.png", {"mug": TABLETOP["mug"]})
    before = markers.read_bytes()
    result = cli("capture", image, "-c", camera, "--markers", markers, "-o", markers)
    assert result.exit_code == 2 and "is also an input" in result.stderr and markers.read_bytes() == before
    result = cli(
        "capture", image, "-c", camera, "--markers", markers, "-o", folder / "s.json", "--plot", image
    )
    assert result.exit_code == 2 and "is also an input" in result.stderr


def test_the_plot_draws_the_world_axes_where_the_true_camera_sees_them(cli, setup):
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.synthetic import look_at

    from .capture_setup import VIEWS

    folder, markers, camera = setup
    image = photo(folder, "axes.png", {"mug": Placement(0.3, 0.45)})
    plot = folder / "detections.png"
    result = cli(
        "capture", image, "-c", camera, "--markers", markers, "-o", folder / "s.json", "--plot", plot
    )
    assert result.exit_code == 0, result.stderr
    drawn = cv2.imread(str(plot)).astype(int)
    intrinsics = load_camera(camera)
    rotation, translation = look_at(*VIEWS[0])
    rvec, _ = cv2.Rodrigues(rotation)
    for axis, colour in enumerate(([0, 0, 255], [0, 200, 0], [255, 0, 0])):  # x red, y green, z blue (BGR)
        points = np.zeros((4, 3))
        points[:, axis] = [0.05, 0.1, 0.15, 0.18]  # along the 20 cm axis, clear of its arrow head
        pixels, _ = cv2.projectPoints(points, rvec, translation, intrinsics.matrix, intrinsics.distortion)
        for u, v in np.round(pixels.reshape(-1, 2)).astype(int):
            near = drawn[v - 2 : v + 3, u - 2 : u + 3].reshape(-1, 3)
            assert np.min(np.abs(near - colour).sum(axis=1)) < 40, (axis, u, v)
