import json

import pytest

from sceneman_cli.collection.dataset import read_dataset
from sceneman_cli.scene import load_scene

from .conftest import write_json


def moved(scene: dict, oid: str, dx: float, dy: float) -> dict:
    data = json.loads(json.dumps(scene))
    for obj in data["objects"]:
        if obj["id"] == oid:
            obj["position"][0] += dx
            obj["position"][1] += dy
    return data


@pytest.fixture
def pair(tmp_path, tabletop):
    before = write_json(tmp_path / "before.json", tabletop)
    after = write_json(tmp_path / "after.json", moved(tabletop, "apple_tea", 0.18, 0.12))
    return before, after


def test_pair_is_appended_with_frame_geometry(cli, tmp_path, pair):
    dataset = tmp_path / "d.jsonl"
    result = cli(
        "ingest", *pair, "--relation", "left", "--target", "apple_tea", "--ref", "mint_tea", "-o", dataset
    )
    assert result.exit_code == 0, result.stderr
    assert "appended 1 demonstration(s)" in result.stderr
    [record] = read_dataset(dataset)
    assert record.relation == "left" and record.target == "apple_tea" and record.references == ["mint_tea"]
    assert [o.id for o in record.before] == ["apple_tea", "mint_tea"]
    assert record.geometry.target_bottom_after == pytest.approx((-0.07, 0.57, 0.72))
    assert record.geometry.reference_aabb[0] == pytest.approx((0.015, 0.5675, 0.72))


def test_appending_never_truncates_and_skips_duplicates(cli, tmp_path, pair, tabletop):
    dataset = tmp_path / "d.jsonl"
    dataset.write_text('{"kept": "a line that is not ours"}')  # no final newline
    args = ["--relation", "left", "--target", "apple_tea", "--ref", "mint_tea", "-o", dataset]
    result = cli("ingest", *pair, *args)
    assert result.exit_code == 2  # the foreign line is reported, nothing is appended
    assert dataset.read_text() == '{"kept": "a line that is not ours"}'
    dataset.unlink()
    assert cli("ingest", *pair, *args).exit_code == 0
    other = write_json(tmp_path / "after2.json", moved(tabletop, "apple_tea", 0.1, 0.2))
    assert cli("ingest", pair[0], other, *args).exit_code == 0
    again = cli("ingest", *pair, *args)
    assert again.exit_code == 0 and "1 already present, skipped" in again.stderr
    lines = dataset.read_text().splitlines()
    assert len(lines) == 2 and dataset.read_text().endswith("\n")


def test_existing_lines_are_kept_when_the_file_lacks_a_final_newline(tmp_path, pair):
    from sceneman_cli.collection.dataset import ingest

    dataset = tmp_path / "d.jsonl"
    ingest([(pair[0], pair[1], "left", "apple_tea", ["mint_tea"])], dataset)
    first = dataset.read_text().rstrip("\n")
    dataset.write_text(first)  # as if an editor stripped the newline
    other = write_json(tmp_path / "after3.json", json.loads(pair[1].read_text()))
    data = json.loads(other.read_text())
    data["objects"][1]["position"][0] -= 0.05
    write_json(other, data)
    ingest([(pair[0], other, "left", "apple_tea", ["mint_tea"])], dataset)
    lines = dataset.read_text().splitlines()
    assert lines[0] == first and len(lines) == 2 and len(read_dataset(dataset)) == 2


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--relation", "left", "--target", "apple_tea", "--ref", "teapot"],
            "unknown object id 'teapot'; objects are: table, apple_tea",
        ),
        (
            ["--relation", "between", "--target", "apple_tea", "--ref", "mint_tea"],
            "relation 'between' needs exactly 2 reference objects (got 1)",
        ),
        (
            ["--relation", "among", "--target", "apple_tea", "--ref", "milk"],
            "relation 'among' needs 2 or more reference objects (got 1)",
        ),
        (
            ["--relation", "inside", "--target", "apple_tea", "--ref", "milk"],
            "unknown relation 'inside'; known relations: left, right",
        ),
        (
            ["--relation", "left", "--target", "mint_tea", "--ref", "milk"],
            "target 'mint_tea' did not move (0.00 mm)",
        ),
        (
            ["--relation", "left", "--target", "apple_tea", "--ref", "apple_tea"],
            "target 'apple_tea' is also a reference",
        ),
        (["--relation", "left", "--target", "apple_tea"], "a scene pair needs --ref"),
    ],
)
def test_bad_pairs_are_rejected_with_one_line(cli, tmp_path, pair, args, message):
    dataset = tmp_path / "d.jsonl"
    result = cli("ingest", *pair, *args, "-o", dataset)
    assert result.exit_code == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr and result.stderr.startswith("sceneman: error: ")
    assert not dataset.exists()


def test_other_objects_moving_is_a_warning(cli, tmp_path, tabletop):
    before = write_json(tmp_path / "b.json", tabletop)
    after = write_json(tmp_path / "a.json", moved(moved(tabletop, "apple_tea", 0.2, 0.1), "milk", 0.0, 0.03))
    result = cli(
        "ingest",
        before,
        after,
        "-r",
        "left",
        "-t",
        "apple_tea",
        "--ref",
        "mint_tea",
        "-o",
        tmp_path / "d.jsonl",
    )
    assert result.exit_code == 0
    assert "warning:" in result.stderr and "'milk' also moved by 3.0 cm" in result.stderr


def test_demo_folders_share_one_initial_scene(cli, tmp_path, tabletop):
    root = tmp_path / "demos"
    for name, relation, shifts in (
        ("001", "left", [(0.2, 0.1), (0.22, 0.16)]),
        ("002", "behind", [(0.3, 0.25)]),
    ):
        folder = root / name
        write_json(folder / "before.json", tabletop)
        for k, (dx, dy) in enumerate(shifts, start=1):
            write_json(folder / f"after_{k}.json", moved(tabletop, "apple_tea", dx, dy))
        write_json(
            folder / "demo.json", {"relation": relation, "target": "apple_tea", "references": ["mint_tea"]}
        )
    dataset = tmp_path / "d.jsonl"
    result = cli("ingest", root, "-o", dataset)
    assert result.exit_code == 0, result.stderr
    records = read_dataset(dataset)
    assert [r.relation for r in records] == ["left", "left", "behind"]
    assert records[0].source["before"] == records[1].source["before"]
    # a broken folder anywhere means nothing is appended
    write_json(root / "003" / "demo.json", {"relation": "left", "target": "apple_tea"})
    write_json(root / "003" / "before.json", tabletop)
    result = cli("ingest", root, "-o", dataset)
    assert result.exit_code == 2 and "demo.json: references: is required" in result.stderr
    assert len(read_dataset(dataset)) == 3


def test_folder_mode_rejects_pair_options_and_empty_folders(cli, tmp_path):
    (tmp_path / "empty").mkdir()
    result = cli("ingest", tmp_path / "empty", "-o", tmp_path / "d.jsonl")
    assert result.exit_code == 2 and "no demo.json here or in its subfolders" in result.stderr
    result = cli("ingest", tmp_path / "empty", "-r", "left", "-o", tmp_path / "d.jsonl")
    assert result.exit_code == 2 and "read from demo.json in folder mode" in result.stderr


def test_mesh_paths_in_records_are_relative_to_the_dataset(cli, tmp_path, mesh_file, tabletop):
    data = json.loads(json.dumps(tabletop))
    data["objects"].append({"id": "cube", "name": "cube", "position": [0.4, 0.9, 0.75],
                            "geometry": {"type": "mesh", "path": "../meshes/cube.obj"}})  # fmt: skip
    before = write_json(tmp_path / "scenes" / "b.json", data)
    after = write_json(tmp_path / "scenes" / "a.json", moved(data, "cube", -0.2, 0.0))
    dataset = tmp_path / "data" / "d.jsonl"
    assert (
        cli("ingest", before, after, "-r", "left", "-t", "cube", "--ref", "milk", "-o", dataset).exit_code
        == 0
    )
    [record] = read_dataset(dataset)
    assert record.before[0].geometry.path == "../meshes/cube.obj"
    assert load_scene(before).get("cube")


def test_reference_order_does_not_make_a_new_demonstration(cli, tmp_path, tabletop):
    before = write_json(tmp_path / "b.json", tabletop)
    after = write_json(tmp_path / "a.json", moved(tabletop, "apple_tea", 0.3, 0.3))
    dataset = tmp_path / "d.jsonl"
    args = ["-r", "between", "-t", "apple_tea", "-o", dataset]
    assert cli("ingest", before, after, *args, "--ref", "orange_juice", "--ref", "milk").exit_code == 0
    again = cli("ingest", before, after, *args, "--ref", "milk", "--ref", "orange_juice")
    assert "1 already present, skipped" in again.stderr and len(read_dataset(dataset)) == 1


def test_flat_references_and_scene_outputs_are_refused(cli, tmp_path, tabletop):
    import trimesh

    mesh_dir = tmp_path / "meshes"
    mesh_dir.mkdir()
    trimesh.Trimesh([[0, 0, 0], [0.2, 0, 0], [0, 0.2, 0]], [[0, 1, 2]]).export(mesh_dir / "mat.obj")
    data = json.loads(json.dumps(tabletop))
    data["objects"].append({"id": "mat", "name": "mat", "position": [0.3, 0.9, 0.72], "movable": False,
                            "geometry": {"type": "mesh", "path": "meshes/mat.obj"}})  # fmt: skip
    before = write_json(tmp_path / "b.json", data)
    after = write_json(tmp_path / "a.json", moved(data, "apple_tea", 0.4, 0.3))
    result = cli(
        "ingest", before, after, "-r", "left", "-t", "apple_tea", "--ref", "mat", "-o", tmp_path / "d.jsonl"
    )
    assert result.exit_code == 2 and "bounding box has no extent along z" in result.stderr
    dataset = tmp_path / "d2.jsonl"
    dataset.symlink_to(before)  # a dataset name for a scene input
    result = cli("ingest", before, after, "-r", "left", "-t", "apple_tea", "--ref", "milk", "-o", dataset)
    assert result.exit_code == 2 and "is also an input of this command" in result.stderr
    assert json.loads(before.read_text()) == data


@pytest.mark.slow
def test_concurrent_ingests_of_the_same_demonstrations_add_each_once(tmp_path):
    """Deciding what is new and appending it is one step under a lock: four writers, six folders."""
    import subprocess
    import sys

    from .conftest import REPO

    folders = sorted(p for p in (REPO / "datasets" / "demos").iterdir() if p.is_dir())[:6]
    dataset = tmp_path / "demos.jsonl"
    command = [sys.executable, "-m", "sceneman_cli", "ingest", *map(str, folders), "-o", str(dataset), "-q"]
    writers = [subprocess.Popen(command, stderr=subprocess.PIPE, text=True) for _ in range(4)]
    for writer in writers:
        _, err = writer.communicate(timeout=600)  # a hang guard only
        assert writer.returncode == 0, err
    ids = [record.id for record in read_dataset(dataset)]
    afters = [p for folder in folders for p in folder.glob("after*.json")]
    assert len(ids) == len(set(ids)) == len(afters)
