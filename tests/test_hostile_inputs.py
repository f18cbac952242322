"""Hostile inputs of the core commands (scenes, models, datasets, commands, placement), found by the fuzz
campaign and by review: each once hung, crashed, leaked or destroyed something."""

import json
import os
import re
import stat

import pytest
import yaml

from sceneman_cli.scene import load_scene

from .conftest import REPO, SHIPPED_MODEL, SHIPPED_SCENE, box, table, write_json
from .hostile import character_device, one_error_line

DATASET = REPO / "datasets" / "demos.jsonl"
STRUCTURED = ["-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "--samples", "50"]


def test_outputs_never_replace_devices_or_fifos(cli, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert "is a FIFO" in one_error_line(cli("fit", DATASET, "-o", fifo, "-q"))
    device = character_device()
    assert "is a character device" in one_error_line(cli("gen-commands", "-n", "5", "-o", device))
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and stat.S_ISCHR(os.stat(device).st_mode)


@pytest.mark.parametrize("source", ["/dev/zero", "/dev/urandom", "fifo"])
def test_scene_inputs_must_be_regular_files(cli, tmp_path, source):
    if source == "fifo":
        source = tmp_path / "scene.fifo"
        os.mkfifo(source)  # reading it would block forever: nobody writes
    assert "expected a regular file" in one_error_line(cli("validate", source))


def test_a_bad_batch_line_does_not_stop_the_later_ones(cli, tmp_path, tabletop):
    os.mkfifo(tmp_path / "hang.json")
    write_json(tmp_path / "scene.json", tabletop)
    query = {"relation": "left", "target": "apple_tea", "references": ["mint_tea"]}
    batch = tmp_path / "queries.jsonl"
    lines = [
        {"scene": "/dev/zero", **query},
        {"scene": "hang.json", **query},
        {"scene": "scene.json", **query},
    ]
    batch.write_text("".join(json.dumps(line) + "\n" for line in lines))
    result = cli("place", "--batch", batch, "--samples", "50")
    out = [json.loads(line) for line in result.stdout.splitlines()]
    assert result.exit_code == 2 and [o.get("status", 0) for o in out] == [2, 2, 0]
    assert (
        "regular file" in out[0]["error"] and "a FIFO" in out[1]["error"] and out[2]["target"] == "apple_tea"
    )


def test_oversized_inputs_are_refused_before_reading(cli, tmp_path):
    from sceneman_cli.fileio import MAX_SCENE_BYTES

    big = tmp_path / "big.json"
    with open(big, "wb") as handle:
        handle.truncate(MAX_SCENE_BYTES + 1)  # sparse: costs no disk
    assert "MiB cap" in one_error_line(cli("validate", big))


@pytest.mark.parametrize(
    "option, value", [("--clearance", "1e300"), ("--settle-tolerance", "1e308"), ("--clearance", "-1")]
)
def test_numeric_options_are_bounded(cli, scene_file, option, value):
    line = one_error_line(cli("place", scene_file, *STRUCTURED, option, value))
    assert option in line and "<= 1 m" in line


def test_counts_that_would_run_for_ever_are_bounded(cli, tmp_path):
    line = one_error_line(
        cli("simulate-demos", "--scenes", tmp_path, "-o", tmp_path / "d", "--scale", "10000000")
    )
    assert "--scale: must be from 1 to 1000" in line
    train = tmp_path / "t.jsonl"
    train.write_text('{"text": "put the mug on the box", "entities": []}\n')
    line = one_error_line(
        cli("train-ner", train, "--dev", train, "-o", tmp_path / "m", "--max-epochs", "1000000")
    )
    assert "must be from 1 to 1000" in line


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("kappa_phi", 1e300, "kappa_phi: input should be less than or equal to 10000"),
        ("samples", 1e100, "samples"),
        ("regularisation.min_std", float("inf"), "min_std"),
        ("mu_rh", [1e9, 0.0], "means must be within"),
    ],
)
def test_model_parameters_are_bounded(cli, tmp_path, scene_file, field, value, message):
    document = yaml.safe_load(SHIPPED_MODEL.read_text())
    entry = document["relations"]["left"]
    *parents, leaf = field.split(".")
    for key in parents:
        entry = entry[key]
    entry[leaf] = value
    model = tmp_path / "model.yaml"
    model.write_text(yaml.safe_dump(document))
    line = one_error_line(cli("place", scene_file, *STRUCTURED, "--model", model))
    assert message in line.lower() and "relations.left" in line


def test_deeply_nested_yaml_and_symlink_loops_are_bad_input(cli, tmp_path, scene_file):
    model = tmp_path / "nested.yaml"
    model.write_text("a: " + "[" * 2000 + "]" * 2000 + "\n")
    assert "nested too deeply" in one_error_line(cli("place", scene_file, *STRUCTURED, "--model", model))
    os.symlink("loop_b.obj", tmp_path / "loop_a.obj")
    os.symlink("loop_a.obj", tmp_path / "loop_b.obj")
    data = {"objects": [table(), {**box("mug", 0, 0.5), "geometry": {"type": "mesh", "path": "loop_a.obj"}}]}
    assert "not found" in one_error_line(cli("validate", write_json(tmp_path / "s.json", data)))


def test_control_characters_are_escaped_in_error_lines(cli, tmp_path):
    forged = "tea\x1b[2J\nsceneman: error: forged\u202e"
    data = {"objects": [table(), box("apple_tea", 0, 0.5, name=forged), box("milk", 0.2, 0.5)]}
    scene = write_json(tmp_path / "s.json", data)
    line = one_error_line(cli("place", scene, "-r", "left", "-t", "nothing", "--ref", "milk"))
    assert "\x1b" not in line and "\u202e" not in line
    result = cli("place", scene, "-r", "left", "-t", "apple_tea\x1b[31m", "--ref", "milk")
    assert "\\x1b[31m" in one_error_line(result)


def test_caps_on_counts_names_objects_and_meshes(cli, tmp_path, mesh_file):
    assert "-n: must be from 1 to 1,000,000" in one_error_line(
        cli("gen-commands", "-n", "10000000", "-o", "-")
    )
    long_name = {"objects": [table(), box("mug", 0, 0.5, name="mug " * 25_000)]}
    assert "at most 200 characters" in one_error_line(
        cli("validate", write_json(tmp_path / "n.json", long_name))
    )
    crowd = {"objects": [box(f"o{i}", 0, 0) for i in range(2001)]}
    assert "at most 2000 items" in one_error_line(cli("validate", write_json(tmp_path / "c.json", crowd)))

    import trimesh

    far = tmp_path / "far.obj"
    trimesh.creation.box(extents=[0.06, 0.06, 0.06]).apply_translation([5000, 0, 0]).export(far)
    big = tmp_path / "big.stl"
    with open(big, "wb") as handle:
        handle.truncate(65 * 2**20)
    for mesh, message in ((far, "beyond 1000 m"), (big, "at most 64 MiB")):
        data = {"objects": [table(), {**box("m", 0, 0.5), "geometry": {"type": "mesh", "path": str(mesh)}}]}
        assert message in one_error_line(cli("validate", write_json(tmp_path / "m.json", data)))


def test_mesh_face_count_is_capped(tmp_path, mesh_file, monkeypatch):
    from sceneman_cli.errors import InputError
    from sceneman_cli.scene import meshfile

    monkeypatch.setattr(meshfile, "MAX_MESH_FACES", 11)  # the cube has 12
    meshfile._load_mesh_cached.cache_clear()
    with pytest.raises(InputError, match="12 faces; at most 11"):
        meshfile.load_mesh_file(mesh_file)
    meshfile._load_mesh_cached.cache_clear()


def test_ingest_refuses_implausible_moves(cli, tmp_path, tabletop):
    before = write_json(tmp_path / "before.json", tabletop)
    moved = json.loads(json.dumps(tabletop))
    moved["objects"][1]["position"] = [9999, -9999, 9999]
    after = write_json(tmp_path / "after.json", moved)
    dataset = tmp_path / "demos.jsonl"
    result = cli("ingest", before, after, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "-o", dataset)
    assert "moved 17318.7 m" in one_error_line(result) and not dataset.exists()


def test_outputs_are_checked_before_the_work(cli, tmp_path):
    picture = tmp_path / "p.png"
    assert "--plot and --output name the same file" in one_error_line(
        cli("fit", DATASET, "-o", picture, "--plot", picture)
    )
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    line = one_error_line(cli("fit", DATASET, "-o", tmp_path / "m.yaml", "--plot", blocker / "p.png", "-q"))
    assert "cannot write" in line and not (tmp_path / "m.yaml").exists()


def test_place_on_the_largest_scene_finishes(cli, tmp_path):
    """2,000 objects (the cap) on a large table: `among` answers (it once ran past 120 s at 20,000)."""
    objects = [{**table(), "geometry": {"type": "box", "size": [20.0, 20.0, 0.04]}}]
    objects += [box(f"o{i}", -9 + (i % 45) * 0.4, -9 + (i // 45) * 0.4) for i in range(1999)]
    scene = write_json(tmp_path / "crowd.json", {"objects": objects})
    result = cli(
        "place", scene, "-r", "among", "-t", "o0", "--ref", "o500", "--ref", "o501", "--samples", "50"
    )
    assert result.exit_code in (0, 1) and "internal" not in result.stderr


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
    assert result.exit_code == 2 and "(--min-std) must be a number from 0.0001" in result.stderr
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
