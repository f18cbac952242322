"""Stability with a margin and a supported share of the footprint; a big target beside a thin reference."""

from pathlib import Path

import numpy as np
import pytest

from sceneman_cli.errors import JobFailed
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.placement.options import FeasibilityParams
from sceneman_cli.placement.placer import place
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.model import scene_from_data

from .conftest import SHIPPED_MODEL, TABLE_TOP, box, table

SPONGE = (0.11, 0.07, 0.04)
TABLE_RIGHT_EDGE = 0.6  # the conftest table spans x in [-0.6, 0.6]


def sponge_scene():
    return scene_from_data(
        {"objects": [table(), box("sponge", 0.0, 0.5, size=SPONGE)]}, "scene.json", Path(".")
    )


def sponge_at(x: float) -> np.ndarray:
    return np.array([x, 0.5, TABLE_TOP + SPONGE[2] / 2])


def test_half_overhanging_sponge_is_over_the_edge_though_its_centre_of_mass_is_inside():
    checker = FeasibilityChecker(sponge_scene(), "sponge")
    centre_1mm_inside = sponge_at(TABLE_RIGHT_EDGE - 0.001)
    verdicts, _ = checker.check(np.array([centre_1mm_inside, sponge_at(TABLE_RIGHT_EDGE - 0.006)]))
    assert verdicts == [Verdict.OVER_EDGE, Verdict.OVER_EDGE]  # half over the edge; 45 % over it
    # without a margin or a support share, the old rule accepted the first one
    lax = FeasibilityChecker(sponge_scene(), "sponge", FeasibilityParams(stability_margin=0, min_support=0))
    assert lax.check(centre_1mm_inside[None])[0] == [Verdict.FEASIBLE]


def test_over_the_edge_and_centre_of_mass_outside_are_told_apart():
    # A 5 cm cube 55 % on the table: over the edge at the 60 % support share; asked for 30 % only, it has
    # enough support, but its centre of mass is 2.5 mm from the edge, inside the 1 cm margin.
    scene = scene_from_data({"objects": [table(), box("cube", 0.0, 0.5, size=(0.05, 0.05, 0.05))]}, "s.json",
                            Path("."))  # fmt: skip
    at = np.array([[TABLE_RIGHT_EDGE - 0.05 * 0.05, 0.5, TABLE_TOP + 0.025]])
    assert FeasibilityChecker(scene, "cube").check(at)[0] == [Verdict.OVER_EDGE]
    lenient = FeasibilityChecker(scene, "cube", FeasibilityParams(min_support=0.3))
    assert lenient.check(at)[0] == [Verdict.COM_OUTSIDE]
    assert lenient.check(at - [0.012, 0, 0])[0] == [Verdict.FEASIBLE]


def test_small_overhangs_and_full_support_are_stable():
    checker = FeasibilityChecker(sponge_scene(), "sponge")
    inside = sponge_at(TABLE_RIGHT_EDGE - SPONGE[0] / 2 - 0.002)
    slight = sponge_at(TABLE_RIGHT_EDGE - SPONGE[0] / 2 + 0.01)  # 1 cm of 11 over the edge
    assert checker.check(np.array([inside, slight]))[0] == [Verdict.FEASIBLE, Verdict.FEASIBLE]


def test_margin_never_exceeds_a_quarter_of_the_footprint():
    params = FeasibilityParams(stability_margin=0.01)
    assert params.margin_for(0.02) == pytest.approx(0.005) and params.margin_for(0.2) == pytest.approx(0.01)


def test_overhang_left_as_the_only_option_is_reported():
    # a sponge on a 5 cm cube overhangs on every side: no candidate is accepted, and the error says why
    cube = box("cube", 0.2, 0.5, size=(0.05, 0.05, 0.05))
    scene = scene_from_data(
        {"objects": [table(), box("sponge", 0.0, 0.5, size=SPONGE), cube]}, "s.json", Path(".")
    )
    models = RelationModels.load(SHIPPED_MODEL)
    with pytest.raises(JobFailed, match=r"rejected: 0 off furniture, \d+ unsupported, [1-9]\d* over edge"):
        place(scene, "on_top", "sponge", ["cube"], models, samples=200, seed=0)


def test_large_dish_beside_a_thin_utensil_finds_a_place():
    # the case: the paper's reference-scaled frame puts every candidate within centimetres of a
    # 2 cm fork, where a 24 cm dish cannot stand; the shipped models place it clear of the fork
    scene = scene_from_data(
        {"objects": [table(), box("fork", 0.0, 0.6, size=(0.02, 0.19, 0.015)),
                     box("dish", -0.35, 0.45, size=(0.24, 0.24, 0.03))]},
        "scene.json",
        Path("."),
    )  # fmt: skip
    models = RelationModels.load(SHIPPED_MODEL)
    result = place(scene, "right", "dish", ["fork"], models, samples=500, seed=0)
    gap = result.position[0] - 0.12 - 0.01  # dish's left edge minus the fork's right edge
    assert 0.0 < gap < 0.15 and abs(result.position[1] - 0.6) < 0.12
