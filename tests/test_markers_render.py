"""`sceneman markers render`: a catalog's objects photographed where a poses file puts them, which
`sceneman capture` then finds there; bad poses files are one line, exit 2."""

import json

import numpy as np
import pytest

from .conftest import REPO
from .hostile import one_error_line

CATALOG = REPO / "datasets" / "capture" / "markers.yaml"
CAMERA = REPO / "examples" / "capture" / "camera.yaml"
POSES = REPO / "examples" / "capture" / "poses.json"


def test_the_rendered_photo_is_captured_where_the_poses_put_the_objects(cli, tmp_path):
    photo = tmp_path / "photo.png"
    result = cli("markers", "render", CATALOG, "-c", CAMERA, "--poses", POSES, "-o", photo)
    assert result.exit_code == 0, result.stderr
    assert photo.read_bytes().startswith(b"\x89PNG") and "1280 x 720" in result.stderr
    scene = tmp_path / "scene.json"
    found = cli("capture", photo, "-c", CAMERA, "--markers", CATALOG, "-o", scene, "--json")
    assert found.exit_code == 0, found.stderr
    poses = json.loads(POSES.read_text())["objects"]
    located = {o["id"]: o["position"] for o in json.loads(scene.read_text())["objects"] if o["id"] in poses}
    assert set(located) == set(poses)
    for oid, (x, y, _) in located.items():
        assert (x, y) == pytest.approx((poses[oid]["x"], poses[oid]["y"]), abs=0.004), oid

    # the camera's pose in the scene (a ROS transform of its optical frame): at the eye, looking at look_at
    camera = json.loads(scene.read_text())["camera"]
    document = json.loads(POSES.read_text())
    assert (camera["frame_id"], camera["child_frame_id"]) == ("world", "camera_optical")
    assert camera["translation"] == pytest.approx(document["eye"], abs=0.005)
    x, y, z, w = camera["rotation"]
    forward = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])  # R @ (0, 0, 1)
    sight = np.subtract(document["look_at"], document["eye"])
    assert np.degrees(np.arccos(forward @ sight / np.linalg.norm(sight))) < 1.0

    again = tmp_path / "again.png"
    assert cli("markers", "render", CATALOG, "-c", CAMERA, "--poses", POSES, "-o", again, "-q").stderr == ""
    assert again.read_bytes() == photo.read_bytes()  # the same seed draws the same noise


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["objects"].update(teapot={"x": 0, "y": 0.3}), "objects: teapot not in the catalog"),
        (lambda d: d.update(look_at=d["eye"]), "eye and look_at are the same point"),
        (lambda d: d.update(eye=[0.0, 0.3, 1.0], look_at=[0.0, 0.3, 0.0]), "looks straight up or down"),
        (lambda d: d["objects"]["mug"].update(x=1e9), "objects.mug.x"),
        (lambda d: d.update(eye=[0.0, 1.5, 0.3], look_at=[0.0, 2.5, 0.0]), "behind the camera"),
        (lambda d: d.update(colour="red"), "colour"),
    ],
)
def test_bad_poses_are_one_line_exit_2(cli, tmp_path, change, message):
    document = json.loads(POSES.read_text())
    change(document)
    poses = tmp_path / "poses.json"
    poses.write_text(json.dumps(document))
    photo = tmp_path / "photo.png"
    line = one_error_line(cli("markers", "render", CATALOG, "-c", CAMERA, "--poses", poses, "-o", photo))
    assert message in line and not photo.exists()


def test_a_huge_camera_and_a_photo_named_for_another_format_are_refused(cli, tmp_path):
    camera = tmp_path / "camera.yaml"
    camera.write_text(
        CAMERA.read_text()
        .replace("image_width: 1280", "image_width: 9000")
        .replace("image_height: 720", "image_height: 2000")
    )
    line = one_error_line(
        cli("markers", "render", CATALOG, "-c", camera, "--poses", POSES, "-o", tmp_path / "a.png")
    )
    assert "larger than the renderer draws" in line
    line = one_error_line(
        cli("markers", "render", CATALOG, "-c", CAMERA, "--poses", POSES, "-o", tmp_path / "a.jpg")
    )
    assert ".png" in line and not (tmp_path / "a.jpg").exists()
