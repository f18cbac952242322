import json

import numpy as np
import pytest

from sceneman_cli.collection.dataset import pairs_from_folders
from sceneman_cli.collection.simulator import simulate
from sceneman_cli.errors import InputError
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.relation_catalog import paper_counts
from sceneman_cli.scene import load_scene

from .conftest import REPO
from .same_numbers import assert_same_numbers


@pytest.fixture(scope="module")
def shipped_scenes():
    return [(p.stem, load_scene(p)) for p in sorted((REPO / "datasets" / "scenes").glob("*.json"))]


def test_simulated_demonstrations_are_feasible_and_counted(tmp_path, shipped_scenes):
    counts = {"left": 3, "on_top": 3, "between": 2, "among": 2, "other_side": 3}
    out = tmp_path / "demos"
    folders = simulate(shipped_scenes, out, seed=4, counts=counts, recording_noise=False)
    pairs = pairs_from_folders([out])
    assert sorted(relation for _, _, relation, _, _ in pairs) == sorted(
        r for r, n in counts.items() for _ in range(n)
    )
    assert len(folders) <= len(pairs)
    for before_path, after_path, relation, target, refs in pairs:
        before, after = load_scene(before_path), load_scene(after_path)
        moved = [o.id for o in before.objects if o.position != after.get(o.id).position]
        assert moved == [target]
        # the recorded position is settled, stable and collision-free by an independent checker instance
        verdicts, settled = FeasibilityChecker(before, target).check(np.array([after.get(target).position]))
        assert verdicts == [Verdict.FEASIBLE]
        assert settled[0] == pytest.approx(after.get(target).position, abs=1e-6)
        if relation == "between":
            assert len(refs) == 2
        if relation == "among":
            assert len(refs) in (2, 3)


def test_simulation_is_reproducible_and_replaces_only_its_own_folder(tmp_path, shipped_scenes):
    counts = {"left": 2, "closer_to": 2}
    a, b = tmp_path / "a", tmp_path / "b"
    simulate(shipped_scenes, a, seed=9, counts=counts)
    simulate(shipped_scenes, b, seed=9, counts=counts)
    files_a = sorted(p.relative_to(a) for p in a.rglob("*.json"))
    assert files_a == sorted(p.relative_to(b) for p in b.rglob("*.json"))
    for f in files_a:
        assert_same_numbers(json.loads((a / f).read_text()), json.loads((b / f).read_text()), where=str(f))
    simulate(shipped_scenes, a, seed=10, counts={"left": 1})  # a rerun replaces the whole folder
    assert len(pairs_from_folders([a])) == 1
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="was not made by simulate-demos"):
        simulate(shipped_scenes, foreign, seed=0, counts=counts)
    assert (foreign / "notes.txt").read_text() == "keep me"


def test_shipped_demonstrations_have_three_times_the_paper_counts():
    pairs = pairs_from_folders([REPO / "datasets" / "demos"])
    found = {}
    for _, _, relation, _, _ in pairs:
        found[relation] = found.get(relation, 0) + 1
    assert found == {relation: 3 * n for relation, n in paper_counts().items()}  # `make relation-models`
    specs = [json.loads(p.read_text()) for p in (REPO / "datasets" / "demos").glob("*/demo.json")]
    assert {len(s["references"]) for s in specs if s["relation"] == "among"} == {2, 3}


def test_simulate_and_gen_scenes_cli(cli, tmp_path):
    assert cli("gen-scenes", "-o", tmp_path / "assets", "--seed", "3", "-q").exit_code == 0
    scenes = sorted((tmp_path / "assets" / "scenes").glob("*.json"))
    assert len(scenes) == 6 and all(load_scene(p) for p in scenes)
    result = cli("simulate-demos", "--scenes", tmp_path / "nowhere", "-o", tmp_path / "demos")
    assert result.exit_code == 2 and "not a folder of scene files" in result.stderr
    result = cli(
        "simulate-demos", "--scenes", tmp_path / "assets" / "scenes", "-o", tmp_path / "d", "--scale", "0"
    )
    assert result.exit_code == 2 and "--scale: must be from 1 to 1000 (got 0)" in result.stderr
