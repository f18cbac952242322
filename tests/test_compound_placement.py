"""Compound requests: candidates in every relation's likely region, loosened step by step (distance, never
direction) when those regions barely meet, and relations beside their references read on a support's top."""

import json
from pathlib import Path

import numpy as np
import pytest

from sceneman_cli.placement import placer
from sceneman_cli.placement.judge import judge
from sceneman_cli.placement.judged_cases import PlacementCase, evaluate_placements
from sceneman_cli.placement.placer import density_floor, place
from sceneman_cli.relations.frames import RelationFrame
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.geometry import aabb_of, reference_aabb
from sceneman_cli.scene.model import scene_from_data

from .conftest import SHIPPED_MODEL, TABLE_TOP, box, table

CUP = box("cup", -0.3, 0.3, size=(0.05, 0.05, 0.08))


@pytest.fixture(scope="module")
def shipped():
    return RelationModels.load(SHIPPED_MODEL)


def scene_of(*objects):
    return scene_from_data({"objects": [table(), CUP, *objects]}, "s.json", Path("."))


def own_log_density(scene, models, relation, references, result, lift=0.0, model=None):
    """A relation's log density at the drawn candidate ``result`` chose (before settling, with the target
    turned as it was placed), computed from the relation's frame, ``lift`` m lower (``model``: instead of
    the relation's own)."""
    turned = scene.moved(result.target, scene.get(result.target).position, orientation=result.orientation)
    obj = turned.get(result.target)
    before = aabb_of(turned, obj)
    position = result.candidates.positions[result.chosen]
    frame = RelationFrame.build(models.frame(relation), reference_aabb(scene, references),
                                before.bottom_centroid, before.size)  # fmt: skip
    bottom = np.asarray(position) + before.bottom_centroid - np.asarray(obj.position) - [0, 0, lift]
    model = models.get(relation) if model is None else model
    return float(model.logpdf(frame.to_cylindrical(bottom[None, :]))[0])


@pytest.mark.parametrize(
    "beside, further",
    [
        (box("b", 0.0, 0.46), ("behind", ["b"])),  # left of a and behind b meet in a corner
        (box("b", 0.0, 0.5), ("close_to", ["b"])),  # left of a, close to b 20 cm to its left
    ],
)
def test_a_placement_lands_where_both_likely_regions_meet_and_reports_each_density(shipped, beside, further):
    scene = scene_of(box("a", 0.2, 0.5), beside)
    result = place(scene, "left", "cup", ["a"], shipped, samples=300, seed=0, also=[further])
    out = result.to_dict()
    for entry in out["relations"]:
        own = own_log_density(scene, shipped, entry["relation"], entry["references"], result)
        assert entry["log_density"] == pytest.approx(own, rel=1e-9)
        assert own >= density_floor(shipped.get(entry["relation"]))  # inside both regions, not between
        assert judge(scene, entry["relation"], "cup", entry["references"], result.position).ok
    assert out["log_density"] == pytest.approx(sum(e["log_density"] for e in out["relations"]))
    assert out["counts"]["loosened"] == [1.0, 1.0]


def test_regions_that_do_not_meet_are_loosened_in_distance_and_keep_their_directions(shipped):
    # left of a (24 cm right of b) and behind b: no spot lies in both models' likely regions
    scene = scene_of(box("a", 0.24, 0.5), box("b", 0.0, 0.42))
    result = place(scene, "left", "cup", ["a"], shipped, samples=300, seed=0, also=[("behind", ["b"])])
    for relation, refs in [("left", ["a"]), ("behind", ["b"])]:
        verdict = judge(scene, relation, "cup", refs, result.position)
        assert verdict.ok, (relation, verdict.problems)
    loosened = result.to_dict()["counts"]["loosened"]
    assert loosened in [list(pair) for pair in placer.COMPOUND_LOOSENING[1:]]
    # the loosened models keep the directions: the same spread in distance with any direction is wider
    behind = shipped.get("behind")
    assert placer.loosened(behind, 8.0).kappa_ == behind.kappa_


def test_a_pair_that_cannot_hold_together_still_fails_improbable(shipped):
    scene = scene_of(box("a", 0.45, 0.5), box("b", -0.45, 0.8))
    with pytest.raises(placer.NoFeasiblePlacement) as failed:
        place(scene, "left", "cup", ["a"], shipped, samples=200, seed=0, also=[("close_to", ["b"])])
    assert "improbable)" in str(failed.value) and "loosened 8 times" in str(failed.value)


CRATE = box("crate", 0.0, 0.5, size=(0.2, 0.2, 0.1))
JAR = box("jar", 0.17, 0.5, size=(0.08, 0.08, 0.12))


@pytest.mark.parametrize("first_on_top", [True, False])
def test_beside_something_while_on_top_of_another_is_read_in_the_plane_of_that_top(shipped, first_on_top):
    scene = scene_of(CRATE, JAR)
    asked = [("on_top", ["crate"]), ("close_to", ["jar"])]
    (relation, refs), *also = asked if first_on_top else asked[::-1]
    result = place(scene, relation, "cup", refs, shipped, samples=300, seed=0, also=also)
    crate_top = TABLE_TOP + 0.1
    bottom = aabb_of(scene, scene.get("cup"), result.position)
    assert bottom.lower[2] == pytest.approx(crate_top, abs=1e-6)  # resting on the crate
    jar = aabb_of(scene, scene.get("jar"))
    gap = max(0.0, jar.lower[0] - bottom.upper[0], bottom.lower[0] - jar.upper[0])
    centre = (bottom.lower + bottom.upper) / 2
    assert gap <= 0.10 and 0.0 < centre[0] <= 0.1 and abs(centre[1] - 0.5) <= 0.1  # on the jar's side
    close = next(e for e in result.relations() if e["relation"] == "close_to")
    lowered = own_log_density(scene, shipped, "close_to", ["jar"], result, lift=0.1)
    assert close["log_density"] == pytest.approx(lowered, rel=1e-9)
    first, further = result.loosened
    loosening = further if first_on_top else first
    loose = placer.loosened(shipped.get("close_to"), loosening)
    assert own_log_density(scene, shipped, "close_to", ["jar"], result, 0.1, loose) >= density_floor(loose)
    # the judge reads "close to" at the crate's top when the request puts the cup on it
    assert judge(scene, "close_to", "cup", ["jar"], result.position, level=crate_top).ok
    assert not judge(scene, "close_to", "cup", ["jar"], result.position).ok


def test_evaluation_judges_the_other_relations_of_an_on_top_request_at_its_top(shipped, tmp_path):
    scene = scene_of(CRATE, JAR)
    case = PlacementCase(scene="s.json", relation="on_top", target="cup", references=["crate"],
                         also=[{"relation": "close_to", "references": ["jar"]}])  # fmt: skip
    report = evaluate_placements([case], lambda name: scene, shipped, samples=300).to_dict()
    assert report["modes"]["structured"]["all"]["valid"] == 1, json.dumps(report["failures"])
