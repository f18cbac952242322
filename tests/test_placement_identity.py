"""The fast feasibility checks (screening, footprint tests, cached geometry, early stopping) select the
same candidate as checking every candidate exactly with the original checker, for every shipped scene
and relation, and on a crowded scene of rotated boxes."""

import math

import numpy as np
import pytest

from sceneman_cli.errors import JobFailed
from sceneman_cli.placement import placer
from sceneman_cli.placement.placer import place
from sceneman_cli.relation_catalog import BUILTIN
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene import load_scene
from sceneman_cli.scene.model import scene_from_data

from .conftest import SHIPPED_MODEL
from .exact_feasibility import ExactChecker

SCENES = sorted((SHIPPED_MODEL.parent / "scenes").glob("*.json"))


class ExactGeometry:
    def __init__(self, scene):
        self.scene = scene

    def checker(self, target, params=None, orientation=None):
        scene = self.scene
        if orientation is not None:  # the target turned where it stands
            scene = scene.moved(target, scene.get(target).position, orientation=orientation)
        return ExactChecker(scene, target, params)


def exact_place(monkeypatch, *args, **kwargs):
    with monkeypatch.context() as patch:
        patch.setattr(placer, "scene_geometry", ExactGeometry)
        return place(*args, check_all=True, **kwargs)


def crowded_scene(n=49, seed=0):
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(n))
    top = 0.25 * side + 0.3
    objects = [{"id": "table", "name": "table", "position": [0, 0, 0.35], "movable": False,
                "geometry": {"type": "box", "size": [top, top, 0.7]}}]  # fmt: skip
    for i in range(n):
        row, col = divmod(i, side)
        size = [float(v) for v in rng.uniform(0.04, 0.12, 3)]
        yaw = float(rng.uniform(-np.pi, np.pi))
        position = [0.25 * (col - side / 2) + 0.125, 0.25 * (row - side / 2) + 0.125, 0.7 + size[2] / 2]
        geometry = {"type": "cylinder", "radius": size[0] / 2, "height": size[2]} if i % 3 == 0 else {
            "type": "box", "size": size}  # fmt: skip
        turn = [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)]
        objects.append({"id": f"o{i}", "name": f"object {i}", "position": position, "orientation": turn,
                        "geometry": geometry})  # fmt: skip
    return scene_from_data({"version": 1, "objects": objects}, "crowded", SHIPPED_MODEL.parent, False)


def requests(scene):
    movable = [o.id for o in scene.objects if o.movable]
    for k, relation in enumerate(sorted(BUILTIN)):
        count = {"between": 2, "among": 3}.get(relation, 1)
        chosen = [movable[(k + i) % len(movable)] for i in range(1 + count)]
        yield relation, chosen[0], chosen[1:]


def assert_same(monkeypatch, scene, relation, target, refs, models, seed, samples):
    try:
        exact = exact_place(monkeypatch, scene, relation, target, refs, models, samples=samples, seed=seed)
    except JobFailed as exc:
        with pytest.raises(JobFailed) as fast_exc:
            place(scene, relation, target, refs, models, samples=samples, seed=seed)
        assert fast_exc.value.problems == exc.problems
        return
    fast = place(scene, relation, target, refs, models, samples=samples, seed=seed)
    assert fast.chosen == exact.chosen, (relation, target, refs)
    assert sorted(fast.best) == sorted(exact.best)
    assert np.allclose(fast.position, exact.position, atol=1e-6)
    checked = fast.candidates.status != placer.UNCHECKED
    assert np.array_equal(fast.candidates.status[checked], exact.candidates.status[checked])
    full = place(scene, relation, target, refs, models, samples=samples, seed=seed, check_all=True)
    assert np.array_equal(full.candidates.status, exact.candidates.status)


@pytest.mark.parametrize("scene_path", SCENES, ids=lambda p: p.stem)
def test_fast_checks_select_what_exact_checks_of_every_candidate_select(monkeypatch, scene_path):
    models = RelationModels.load(SHIPPED_MODEL)
    scene = load_scene(scene_path)
    for relation, target, refs in requests(scene):
        assert_same(monkeypatch, scene, relation, target, refs, models, seed=7, samples=400)


def test_fast_checks_agree_on_a_crowded_scene_of_rotated_boxes_and_cylinders(monkeypatch):
    models = RelationModels.load(SHIPPED_MODEL)
    scene = crowded_scene()
    for relation, target, refs in requests(scene):
        assert_same(monkeypatch, scene, relation, target, refs, models, seed=3, samples=400)
