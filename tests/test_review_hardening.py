"""Inputs found by review that once crashed, hung or overwrote files."""

import json
import os
import re

import pytest

from sceneman_cli.scene import load_scene

from .conftest import REPO, SHIPPED_SCENE, box, table, write_json


@pytest.mark.parametrize(
    "command, message",
    [("put the mug left of the milk " + "very " * 300, "command too long"),
     ("put the mug left of the \udcff", "command is not valid text")],
)  # fmt: skip
def test_unreasonable_commands(cli, command, message):
    result = cli("place", SHIPPED_SCENE, command)
    assert result.exit_code == 2 and message in result.stderr


def test_scene_values_that_overflow_or_cannot_be_paths(tmp_path):
    from sceneman_cli.errors import InputError

    cases = [
        (
            {"geometry": {"type": "cylinder", "radius": 1e308, "height": 0.1}},
            "radius: must be at most 1000 m",
        ),
        ({"position": [1e9, 0, 0]}, "position[0]: must be within ±10000 m"),
        ({"geometry": {"type": "mesh", "path": "a\x00b.obj"}}, "geometry.path: string should match pattern"),
    ]
    for change, message in cases:
        obj = {**box("a", 0, 0.5), **change}
        with pytest.raises(InputError, match=re.escape(message)):
            load_scene(write_json(tmp_path / "s.json", {"objects": [obj]}))
    huge = {**box("a", 0, 0.5), "orientation": [1e308, 1e308, 0, 0]}
    q = load_scene(write_json(tmp_path / "q.json", {"objects": [huge]})).get("a").orientation
    assert q == pytest.approx((2**-0.5, 2**-0.5, 0, 0))


def test_unwritable_outputs_and_stdin_datasets_are_bad_input(cli, tmp_path):
    dataset = REPO / "datasets" / "demos.jsonl"
    result = cli("fit", dataset, "-o", "/proc/sceneman-test.yaml", "-q")
    assert (
        result.exit_code == 2
        and "/proc/sceneman-test.yaml" in result.stderr
        and "internal" not in result.stderr
    )
    assert cli("fit", "-", "-o", tmp_path / "m.yaml").exit_code == 2
    result = cli("fit", dataset, "-o", tmp_path / "m.yaml", "--min-std", "1e-5")
    assert result.exit_code == 2 and "--min-std: must be >= 0.0001" in result.stderr
    result = cli("fit", dataset, "-o", tmp_path / "m.yaml", "--plot", dataset)
    assert result.exit_code == 2 and "is also an input" in result.stderr
    result = cli("fit", dataset, "-o", tmp_path / "m.yaml", "--plot", tmp_path / "m.txt")
    assert result.exit_code == 2 and "ending in .png" in result.stderr


def test_writing_through_a_symlink_updates_its_target(cli, tmp_path):
    real = tmp_path / "real.yaml"
    real.write_text("old\n")
    link = tmp_path / "link.yaml"
    os.symlink(real, link)
    assert cli("fit", REPO / "datasets" / "demos.jsonl", "-o", link, "-q").exit_code == 0
    assert link.is_symlink() and "schema_version: 2" in real.read_text()


def test_gen_scenes_keeps_edited_scenes_without_force(cli, tmp_path):
    assert cli("gen-scenes", "-o", tmp_path, "-q").exit_code == 0
    scene = tmp_path / "scenes" / "kitchen_01.json"
    scene.write_text(scene.read_text().replace('"milk"', '"my milk"'))
    edited = scene.read_text()
    result = cli("gen-scenes", "-o", tmp_path, "-q")
    assert result.exit_code == 2 and "pass --force" in result.stderr and scene.read_text() == edited
    assert cli("gen-scenes", "-o", tmp_path, "-q", "--force").exit_code == 0 and scene.read_text() != edited


def test_simulator_gives_up_on_scenes_that_cannot_show_a_relation(tmp_path):
    from sceneman_cli.collection.simulator import simulate
    from sceneman_cli.errors import JobFailed

    tall = [table(), *(box(f"b{i}", -0.45 + 0.15 * i, 0.5, size=(0.06, 0.06, 0.3)) for i in range(6))]
    scene = load_scene(write_json(tmp_path / "tall.json", {"objects": tall}))
    with pytest.raises(JobFailed, match="could not demonstrate 'on_top'"):
        simulate([("tall", scene)], tmp_path / "demos", seed=0, counts={"on_top": 1})
    assert not any(p.name.endswith(".staging") for p in tmp_path.iterdir())


def test_training_data_with_overlapping_spans(cli, tmp_path):
    bad = tmp_path / "t.jsonl"
    bad.write_text(json.dumps({"text": "put mug", "entities": [[4, 7, "TRG"], [4, 7, "REF"]]}) + "\n")
    result = cli("train-ner", bad, "--dev", bad, "-o", tmp_path / "m")
    assert result.exit_code == 2 and "overlap" in result.stderr
