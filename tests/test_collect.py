"""`sceneman collect` driven by scripted keys over replayed photos and a scene file; `demos check`."""

import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from sceneman_cli.capture.synthetic import Placement
from sceneman_cli.collection.recording import DemoWriter, InstructionPicker, SceneFileSource, run_session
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
    from sceneman_cli.capture.detect import capture_scene
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.capture.photos import load_image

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
    options = ["-c", camera, "--markers", markers, "-r", "left", "-r", "right", "--seed", 4]
    preview = tmp_path / "live.png"
    result = cli("collect", "--source", photos, "-o", out, *options, "--preview", preview, input=keys)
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


class Session:
    """`sceneman collect` in a process of its own, fed keys one at a time; its stderr is read line by line.

    Nothing waits on the clock: a line is read when it comes. Only a hang is guarded against: after
    HANG_GUARD seconds the process is killed, which ends its stderr (and so the test, failing).
    """

    HANG_GUARD = 300

    def __init__(self, *args):
        import subprocess
        import sys
        import threading

        command = [sys.executable, "-m", "sceneman_cli", "collect", *map(str, args)]
        self.process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True
        )
        self.guard = threading.Timer(self.HANG_GUARD, self.process.kill)
        self.guard.start()
        self.seen: list[str] = []

    def press(self, key: str, until: str) -> None:
        """Send a key, then read stderr up to the line that contains ``until``."""
        self.process.stdin.write(key + "\n")
        self.process.stdin.flush()
        for line in self.process.stderr:
            self.seen.append(line)
            if until in line:
                return
        raise AssertionError(f"the session ended without {until!r}: {self.seen}")

    def stop(self, signum: int) -> str:
        """Send ``signum``; the rest of stderr once the process has ended."""
        import os

        os.kill(self.process.pid, signum)
        rest = self.process.stderr.read()
        self.process.wait()
        return rest

    def close(self) -> None:
        self.guard.cancel()
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")
def test_a_killed_session_keeps_everything_it_recorded(tmp_path):
    """A real process, stopped by SIGTERM while it waits for a key after an unfinished initial scene."""
    scene_file = write_json(tmp_path / "live.json", two_teas(-0.25))
    out = tmp_path / "demos"
    session = Session("--source", scene_file, "-o", out, "-r", "close_to")
    try:
        session.press("b", "initial scene recorded")
        moved = two_teas(-0.15)
        moved["objects"][2]["position"][0] += 0.1  # whichever tea is the target, it moved
        write_json(scene_file, moved)
        session.press("a", "after-scene recorded")
        session.press("n", "instruction:")
        session.press("b", "initial scene recorded")
        err = session.stop(signal.SIGTERM)
    finally:
        session.close()
    assert session.process.returncode == 130 and "interrupted" in err
    [folder] = [p for p in out.iterdir()]
    assert folder.name == "001_close_to"
    assert sorted(p.name for p in folder.iterdir()) == ["after_1.json", "before.json", "demo.json"]
    assert load_scene(folder / "after_1.json").get("mint_tea").position[0] == pytest.approx(0.15)
    assert json.loads((folder / "demo.json").read_text())["relation"] == "close_to"


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")
def test_a_staging_folder_left_by_kill_9_is_reported_and_kept(cli, tmp_path):
    scene_file = write_json(tmp_path / "live.json", two_teas(-0.25))
    out = tmp_path / "demos"
    session = Session("--source", scene_file, "-o", out, "-r", "close_to")
    try:
        session.press("b", "initial scene recorded")
        session.stop(signal.SIGKILL)  # no handler runs: the staging folder stays
    finally:
        session.close()
    [staging] = list(out.iterdir())
    assert staging.name == ".001_close_to.partial"
    check = cli("demos", "check", out)
    assert check.exit_code == 2
    assert (
        f"sceneman: warning: {staging}: an interrupted recording with no after-scene (an initial scene "
        "only); not a demonstration: delete it"
    ) in check.stderr.splitlines()
    again = cli("collect", "--source", scene_file, "-o", out, "-r", "close_to", input="q\n")
    lines = again.stderr.splitlines()
    assert lines[0] == (
        f"sceneman: warning: {staging}: left by an interrupted session before its first after-scene (an "
        "initial scene only); it is not a demonstration: delete it"
    )
    assert again.exit_code == 1 and lines[-1] == f"sceneman: error: {out}: nothing recorded (no after-scene)"
    assert (staging / "before.json").exists()  # reported, never deleted


def test_a_staging_folder_of_a_running_session_is_left_alone(cli, tmp_path):
    from sceneman_cli.collection.recording import _hold

    out = tmp_path / "demos"
    live = out / ".003_left.partial"  # complete, about to be renamed by the session that holds it
    write_json(live / "before.json", two_teas(-0.25))
    write_json(live / "after_1.json", two_teas(-0.10))
    write_json(live / "demo.json", {"relation": "left", "target": "apple_tea", "references": ["mint_tea"]})
    held = _hold(live)
    try:
        writer = DemoWriter(out)
        assert writer.recovered == [] and writer.abandoned == [] and writer.number == 3
        check = cli("demos", "check", out)
        assert f"{live}: being recorded by a running `sceneman collect`" in check.stderr
    finally:
        os.close(held)
    assert DemoWriter(out).recovered == [out / "003_left"]  # once nobody holds it


def record_demonstrations(out: str, count: int, barrier, results) -> None:
    """A session (in a process of its own) recording ``count`` demonstrations into ``out``."""
    try:
        from sceneman_cli.collection.recording import Frame
        from sceneman_cli.scene.model import Scene

        writer = DemoWriter(Path(out))  # all sessions start at once: recovery and numbering race
        picker = InstructionPicker(load_templates(), seed=0, relations=["close_to"])

        class MovingTarget:
            """The table as it is: the instruction's target has moved once an initial scene is recorded."""

            def take(self):
                data = two_teas(-0.25)
                if writer.instruction is not None:
                    for obj in data["objects"]:
                        if obj["id"] == writer.instruction.target:
                            obj["position"][0] += 0.1
                return Frame(Scene.model_validate(data), "scripted")

            peek = take

        barrier.wait()
        keys = iter(["b", "a", "n"] * count + ["q"])
        report = run_session(MovingTarget(), writer, picker, keys, lambda kind, text: None)
        results.put([str(folder) for folder in report.folders])
    except BaseException as exc:  # noqa: B036 (the parent must hear of any failure, not wait for it)
        results.put(f"{type(exc).__name__}: {exc}")


@pytest.mark.slow
def test_concurrent_sessions_into_one_folder_each_claim_their_own_demonstrations(cli, tmp_path):
    import multiprocessing

    out = tmp_path / "demos"
    sessions, count = 4, 3
    context = multiprocessing.get_context("spawn")  # no fork of a process that may run OpenCV threads
    barrier, results = context.Barrier(sessions), context.Queue()
    workers = [
        context.Process(target=record_demonstrations, args=(str(out), count, barrier, results))
        for _ in range(sessions)
    ]
    for worker in workers:
        worker.start()
    try:
        reports = [results.get(timeout=Session.HANG_GUARD) for _ in workers]  # a hang guard only
    finally:
        for worker in workers:
            worker.join(Session.HANG_GUARD)
    failures = [r for r in reports if isinstance(r, str)]
    assert not failures, failures
    reported = [Path(folder) for report in reports for folder in report]
    assert len(reported) == sessions * count and len(set(reported)) == len(reported)
    on_disk = sorted(out.iterdir())
    assert sorted(reported) == on_disk  # every demonstration reported is there, nothing else is
    numbers = [int(p.name.split("_")[0]) for p in on_disk]
    assert numbers == list(range(1, sessions * count + 1))
    for folder in on_disk:
        assert sorted(p.name for p in folder.iterdir()) == ["after_1.json", "before.json", "demo.json"]
    check = cli("demos", "check", out)
    assert check.exit_code == 0, check.stderr
    assert f"ok ({sessions * count} samples)" in check.stderr


def test_a_session_that_records_nothing_fails_and_says_which_keys_did_nothing(cli, tmp_path):
    scene_file = write_json(tmp_path / "live.json", two_teas(-0.25))
    out = tmp_path / "demos"
    result = cli("collect", "--source", scene_file, "-o", out, input="q\n")
    assert result.exit_code == 1
    assert result.stderr.splitlines()[-1] == f"sceneman: error: {out}: nothing recorded (no after-scene)"
    alone = write_json(tmp_path / "alone.json", {"objects": [table(), box("apple_tea", 0.0, 0.5)]})
    result = cli("collect", "--source", alone, "-o", out, input="b\na\nq\n")
    assert result.exit_code == 1 and "no instruction fits the objects in view" in result.stderr
    assert result.stderr.splitlines()[-1] == (
        f"sceneman: error: {out}: nothing recorded (no after-scene); keys pressed while no instruction was "
        "shown did nothing: b, a"
    )


def test_a_live_camera_source_reads_fresh_frames(tmp_path):
    """OpenCV's VideoCapture also opens an image sequence: a stand-in for a webcam here."""
    import shutil

    from sceneman_cli.capture.camera import load_camera
    from sceneman_cli.capture.markers import load_catalog
    from sceneman_cli.collection.recording import FLUSH_FRAMES, CameraSource, ImageCapture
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


def test_instructions_follow_the_simulators_rule_of_what_fits_on_top():
    """A 9 cm mug is never asked onto a 4 cm stapler; a tea box onto a wide book is (one rule for both)."""
    from sceneman_cli.relations.tasks import makes_sense
    from sceneman_cli.scene.model import Scene

    scene = Scene.model_validate(
        {
            "objects": [
                table(),
                box("mug", -0.3, 0.5, size=(0.09, 0.09, 0.10)),
                box("stapler", 0.0, 0.5, size=(0.04, 0.15, 0.05)),
                box("book", 0.3, 0.5, size=(0.20, 0.28, 0.03)),
                box("apple_tea", 0.3, 0.8),
            ]
        }
    )
    assert not makes_sense(scene, "on_top", "mug", ["stapler"])
    assert makes_sense(scene, "on_top", "apple_tea", ["book"])
    picker = InstructionPicker(load_templates(), seed=0, relations=["on_top"])
    asked = {(task.target, task.references[0]) for task in (picker.pick(scene, {}) for _ in range(40))}
    assert ("mug", "stapler") not in asked and ("apple_tea", "book") in asked
    assert all(makes_sense(scene, "on_top", target, [reference]) for target, reference in asked)
