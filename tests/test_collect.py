"""`sceneman collect` driven by scripted keys over replayed photos and a scene file; `demos check`."""

import json

import numpy as np
import pytest

from sceneman_cli.capture.collect import DemoWriter, InstructionPicker, SceneFileSource, run_session
from sceneman_cli.capture.synthetic import Placement
from sceneman_cli.language.templates import load_templates
from sceneman_cli.scene import load_scene

from .capture_setup import photo, write_setup
from .conftest import box, table, write_json

START = {
    "apple_tea": Placement(-0.2, 0.35),
    "mint_tea": Placement(0.2, 0.35, 0.3),
    "mug": Placement(0.0, 0.5),
}
SIDE = {"left": -0.14, "right": 0.14}


def scene_of(folder, image):
    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.detect import capture_scene, load_image
    from sceneman_cli.capture.markers import load_catalog

    catalog, base = load_catalog(folder / "markers.yaml")
    return capture_scene(
        load_image(image), load_camera(folder / "camera.yaml"), catalog, base, str(image)
    ).scene


def demonstrate(placements, task, dy):
    """Where a person following ``task`` puts the target: beside its reference, dy further away, or
    further along the side when another object stands there."""
    ref = placements[task.references[0]]
    moved = dict(placements)
    for shift in (dy, dy + 0.12, dy - 0.12, dy + 0.24):
        spot = (ref.x + SIDE[task.relation], ref.y + shift)
        others = [p for oid, p in placements.items() if oid != task.target]
        if all(np.hypot(spot[0] - p.x, spot[1] - p.y) > 0.1 for p in others):
            moved[task.target] = Placement(*spot, placements[task.target].yaw)
            return moved
    raise AssertionError(f"no free spot for {task}")


@pytest.mark.slow
def test_collect_replays_photos_with_scripted_keys_then_ingest_and_fit(cli, tmp_path):
    markers, camera = write_setup(tmp_path)
    photos = tmp_path / "photos"
    photos.mkdir()
    # collect draws its instructions with this picker and seed from the scene in view: so do we
    picker = InstructionPicker(load_templates(), seed=4, relations=["left", "right"])
    state = dict(START)
    first = photo(tmp_path, "photos/000.png", state)
    task1 = picker.pick(scene_of(tmp_path, first), {})
    after_a = demonstrate(state, task1, 0.0)
    after_b = demonstrate(state, task1, 0.05)
    photo(tmp_path, "photos/001.png", after_a, seed=1)
    photo(tmp_path, "photos/002.png", after_b, seed=2)
    second = photo(tmp_path, "photos/003.png", after_b, seed=3)  # the table as the first task left it
    task2 = picker.pick(scene_of(tmp_path, second), {task1.relation: 2})
    photo(tmp_path, "photos/004.png", after_b, seed=4)  # nothing moved yet
    photo(tmp_path, "photos/005.png", demonstrate(after_b, task2, -0.03), seed=5)
    out = tmp_path / "demos"
    keys = "b\na\na\nn\nb\nx\na\na\nq\n"
    options = ["-c", camera, "-m", markers, "--relations", "left,right", "--seed", 4]
    preview = tmp_path / "live.png"
    result = cli("collect", "--source", photos, "--out", out, *options, "--preview", preview, input=keys)
    assert result.exit_code == 0, result.stderr
    assert f"instruction: {task1.text}" in result.stderr and f"instruction: {task2.text}" in result.stderr
    assert "unknown key 'x'" in result.stderr and f"{task2.target} did not move" in result.stderr
    assert "recorded 3 after-scene(s) in 2 new demonstration(s)" in result.stderr
    assert preview.read_bytes()[:4] == b"\x89PNG"
    folders = sorted(p.name for p in out.iterdir())
    assert folders == [f"001_{task1.relation}", f"002_{task2.relation}"]
    spec = json.loads((out / folders[0] / "demo.json").read_text())
    assert spec == {
        "relation": task1.relation,
        "target": task1.target,
        "references": task1.references,
        "instruction": task1.text,
    }
    assert sorted(p.name for p in (out / folders[0]).iterdir()) == [
        "after_1.json",
        "after_2.json",
        "before.json",
        "demo.json",
    ]
    assert sorted(p.name for p in (out / folders[1]).iterdir()) == [
        "after_1.json",
        "before.json",
        "demo.json",
    ]
    moved = load_scene(out / folders[0] / "after_2.json").get(task1.target).position
    assert moved[0] == pytest.approx(after_b[task1.target].x, abs=0.005)

    check = cli("demos", "check", out)
    assert check.exit_code == 0, check.stderr
    assert "ok (3 samples)" in check.stderr
    dataset, model = tmp_path / "demos.jsonl", tmp_path / "relations.yaml"
    assert cli("ingest", out, "-o", dataset).exit_code == 0
    assert len(dataset.read_text().splitlines()) == 3
    fitted = cli("fit", dataset, "-o", model)
    assert fitted.exit_code == 0, fitted.stderr
    import yaml

    fitted_relations = yaml.safe_load(model.read_text())["relations"]
    assert set(fitted_relations) == {task1.relation, task2.relation}
    assert fitted_relations[task1.relation]["samples"] == 2


def two_teas(x: float) -> dict:
    return {"objects": [table(), box("apple_tea", x, 0.45), box("mint_tea", 0.05, 0.60)]}


def test_a_scene_file_source_rewritten_between_key_presses(tmp_path):
    scene_file = write_json(tmp_path / "live.json", two_teas(-0.25))
    picker = InstructionPicker(load_templates(), seed=0, relations=["close_to"])
    messages = []

    def keys():
        yield "a"  # before any initial scene: refused
        yield "b"
        instruction = writer.instruction
        target = instruction.target
        data = two_teas(-0.25)
        for obj in data["objects"]:
            if obj["id"] == target:
                obj["position"][0] += 0.1
        write_json(scene_file, data)  # the perception system saw the move
        yield "a"
        yield "n"
        yield "b"  # an initial scene with no after-scene is discarded on quitting

    writer = DemoWriter(tmp_path / "demos")
    report = run_session(
        SceneFileSource(scene_file), writer, picker, keys(), lambda k, t: messages.append((k, t))
    )
    assert (report.demonstrations, report.samples) == (1, 1)
    assert ("warn", "record the initial scene first: [b]") in messages
    assert ("warn", "no after-scene was recorded: the initial scene is discarded") in messages
    assert sorted(p.name for p in (tmp_path / "demos").iterdir()) == ["001_close_to"]


def test_an_interrupted_demonstration_is_completed_and_numbering_continues(tmp_path):
    out = tmp_path / "demos"
    partial = out / ".004_left.partial"
    write_json(partial / "before.json", two_teas(-0.25))
    write_json(partial / "after_1.json", two_teas(-0.10))
    write_json(partial / "demo.json", {"relation": "left", "target": "apple_tea", "references": ["mint_tea"]})
    write_json(out / ".005_right.partial" / "before.json", two_teas(-0.25))  # killed before any after-scene
    writer = DemoWriter(out)
    assert writer.recovered == [out / "004_left"] and (out / "004_left" / "after_1.json").exists()
    assert writer.number == 5  # the next demonstration is 006


def test_demos_check_reports_broken_demonstrations(cli, tmp_path):
    out = tmp_path / "demos"
    spec = {"relation": "left", "target": "apple_tea", "references": ["mint_tea"]}
    write_json(out / "001_left" / "before.json", two_teas(-0.25))
    write_json(out / "001_left" / "after_1.json", two_teas(-0.25))  # the target did not move
    write_json(out / "001_left" / "demo.json", spec)
    write_json(out / "002_left" / "before.json", two_teas(-0.25))  # no after-scene
    write_json(out / "002_left" / "demo.json", spec)
    write_json(out / "003_between" / "before.json", two_teas(-0.25))
    write_json(out / "003_between" / "after_1.json", two_teas(-0.1))
    write_json(out / "003_between" / "demo.json", spec | {"relation": "between"})
    write_json(out / "004_left" / "before.json", two_teas(-0.25))  # no demo.json
    moved_both = two_teas(-0.1)
    moved_both["objects"][2]["position"][0] += 0.05
    write_json(out / "005_left" / "before.json", two_teas(-0.25))
    write_json(out / "005_left" / "after_1.json", moved_both)
    write_json(out / "005_left" / "demo.json", spec)
    write_json(out / ".006_left.partial" / "before.json", two_teas(-0.25))
    write_json(out / "007_left" / "before.json", two_teas(-0.25))
    write_json(out / "007_left" / "after_1.json", two_teas(-0.1))
    write_json(out / "007_left" / "after_2.json", two_teas(-0.05))
    write_json(out / "007_left" / "demo.json", spec | {"relation": "levitating"})
    result = cli("demos", "check", out)
    assert result.exit_code == 2
    err = result.stderr
    assert "target 'apple_tea' did not move" in err
    assert "002_left: no after*.json target scene" in err
    assert "relation 'between' needs exactly 2 reference objects (got 1)" in err
    assert "004_left: missing demo.json" in err
    assert "'mint_tea' also moved by 5.0 cm" in err
    assert ".006_left.partial: an interrupted recording" in err
    assert err.count("007_left: unknown relation 'levitating'") == 1  # named, and said once
    assert "Traceback" not in err


def test_instructions_only_ask_for_what_moving_one_object_achieves():
    from sceneman_cli.scene.model import Scene

    # the tuna can stands on the rusk: the rusk cannot be moved alone, nor can anything go on top of it
    data = {
        "objects": [
            table(),
            box("rusk", 0.0, 0.5, size=(0.16, 0.065, 0.10)),
            box("tuna_can", 0.0, 0.5, size=(0.08, 0.08, 0.033), z=0.72 + 0.10 + 0.0165),
            box("apple_tea", -0.3, 0.4),
            box("mint_tea", 0.3, 0.4),
        ]
    }
    scene = Scene.model_validate(data)
    picker = InstructionPicker(load_templates(), seed=1)
    counts: dict[str, int] = {}
    seen = set()
    for _ in range(60):
        task = picker.pick(scene, counts)
        counts[task.relation] = counts.get(task.relation, 0) + 1
        seen.add(task.relation)
        assert task.target != "rusk" and "table" not in task.references
        if task.relation == "on_top":
            assert task.references != ["rusk"]
        names = {"rusk", "tuna can", "apple tea", "mint tea"}
        assert any(name in task.text.lower() for name in names) and task.text[0].isupper()
    assert seen == set(counts) and len(seen) == 12  # the fewest-samples-first order visits every relation
    assert max(counts.values()) - min(counts.values()) <= 1


def test_a_killed_session_keeps_everything_it_recorded(tmp_path):
    """A real process, stopped by SIGTERM while it waits for a key after an unfinished initial scene."""
    import os
    import select
    import signal
    import subprocess
    import sys
    import time

    scene_file = write_json(tmp_path / "live.json", two_teas(-0.25))
    out = tmp_path / "demos"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sceneman_cli",
            "collect",
            "--source",
            str(scene_file),
            "--out",
            str(out),
            "--relations",
            "close_to",
        ],
        stdin=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    seen = []

    def send_and_wait(key: str, text: str) -> None:
        process.stdin.write(key + "\n")
        process.stdin.flush()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            ready, _, _ = select.select([process.stderr], [], [], 0.5)
            if ready:
                line = process.stderr.readline()
                seen.append(line)
                if text in line:
                    return
        process.kill()
        raise AssertionError(f"no {text!r} in {seen}")

    try:
        send_and_wait("b", "initial scene recorded")
        moved = two_teas(-0.15)
        moved["objects"][2]["position"][0] += 0.1  # whichever tea is the target, it moved
        write_json(scene_file, moved)
        send_and_wait("a", "after-scene recorded")
        send_and_wait("n", "instruction:")
        send_and_wait("b", "initial scene recorded")
        os.kill(process.pid, signal.SIGTERM)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130 and "interrupted" in err
    [folder] = [p for p in out.iterdir()]
    assert folder.name == "001_close_to"
    assert sorted(p.name for p in folder.iterdir()) == ["after_1.json", "before.json", "demo.json"]
    assert load_scene(folder / "after_1.json").get("mint_tea").position[0] == pytest.approx(0.15)
    assert json.loads((folder / "demo.json").read_text())["relation"] == "close_to"


def test_a_live_camera_source_reads_fresh_frames(tmp_path):
    """OpenCV's VideoCapture also opens an image sequence: a stand-in for a webcam here."""
    import shutil

    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.collect import FLUSH_FRAMES, CameraSource, ImageCapture
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.errors import InputError

    markers, camera = write_setup(tmp_path)
    (tmp_path / "frames").mkdir()
    first = photo(tmp_path, "frames/000.png", START)
    for k in range(1, 2 * (FLUSH_FRAMES + 1) + 1):
        shutil.copy(first, tmp_path / "frames" / f"{k:03d}.png")
    catalog, base = load_catalog(markers)
    capture = ImageCapture(load_camera(camera), catalog, base)
    source = CameraSource(str(tmp_path / "frames" / "%03d.png"), capture)
    try:
        frame = source.take()
        assert set(START) <= set(frame.scene.ids()) and frame.label.endswith("frame 1")
        source.take()
        with pytest.raises(InputError, match="delivered no frame"):
            source.take()  # the sequence is used up
    finally:
        source.close()
    with pytest.raises(InputError, match="cannot open the camera"):
        CameraSource(str(tmp_path / "nothing" / "%03d.png"), capture)
