"""The shipped models read "close to" and "far from" the same way whatever the reference's size."""

from pathlib import Path

import numpy as np
import pytest

from sceneman_cli.placement.judge import judge
from sceneman_cli.placement.placer import place
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.geometry import aabb_of
from sceneman_cli.scene.model import scene_from_data

from .conftest import SHIPPED_MODEL, box, table


@pytest.fixture(scope="module")
def shipped():
    return RelationModels.load(SHIPPED_MODEL)


@pytest.mark.parametrize("ref_size", [(0.17, 0.17, 0.12), (0.06, 0.06, 0.1), (0.02, 0.18, 0.015)])
def test_close_to_and_far_from_whatever_the_reference_size(shipped, ref_size):
    scene = scene_from_data(
        {
            "objects": [
                table(),
                box("ref", 0.0, 0.6, size=ref_size),
                box("cup", -0.3, 0.35, size=(0.07, 0.07, 0.1)),
            ]
        },
        "s.json",
        Path("."),
    )
    ref = aabb_of(scene, scene.get("ref"))
    for relation in ("close_to", "far_from"):
        result = place(scene, relation, "cup", ["ref"], shipped, samples=400, seed=2)
        verdict = judge(scene, relation, "cup", ["ref"], result.position)
        assert verdict.ok, (relation, ref_size, verdict.problems)
        centre = np.hypot(*(result.position[:2] - (ref.lower[:2] + ref.upper[:2]) / 2))
        if relation == "far_from":
            assert centre >= 0.35
