import re

import numpy as np
import pytest
import trimesh

from sceneman_cli.errors import InputError, JobFailed
from sceneman_cli.placement import placer
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.placement.judge import judge
from sceneman_cli.placement.placer import place
from sceneman_cli.relations.cylindrical import CylindricalDistribution
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene import load_scene
from sceneman_cli.scene.geometry import AABB, aabb_of, local_mesh, pose_matrix

from .conftest import SHIPPED_MODEL, SHIPPED_SCENE, TABLE_TOP, box, cylinder, table, write_json


@pytest.fixture(scope="module")
def shipped():
    return RelationModels.load(SHIPPED_MODEL)


def assert_resting_and_free(scene, target_id, position, clearance=0.005):
    """Independent check with trimesh: no penetration, and the bottom touches something below."""
    moved = scene.moved(target_id, position)
    target = moved.get(target_id)
    manager = trimesh.collision.CollisionManager()
    for obj in moved.objects:
        if obj.id != target_id:
            manager.add_object(obj.id, local_mesh(moved, obj), pose_matrix(obj))
    lifted = pose_matrix(target)
    lifted[2, 3] += clearance
    assert not manager.in_collision_single(local_mesh(moved, target), lifted)
    assert manager.min_distance_single(local_mesh(moved, target), lifted) == pytest.approx(
        clearance, abs=2e-4
    )


@pytest.mark.parametrize(
    "relation, refs, check",
    [
        ("left", ["mint_tea"], lambda p, s: p[0] < aabb_of(s, s.get("mint_tea")).lower[0]),
        ("right", ["mint_tea"], lambda p, s: p[0] > aabb_of(s, s.get("mint_tea")).upper[0]),
        ("behind", ["mint_tea"], lambda p, s: p[1] > aabb_of(s, s.get("mint_tea")).upper[1]),
        ("in_front", ["mint_tea"], lambda p, s: p[1] < aabb_of(s, s.get("mint_tea")).lower[1]),
        ("on_top", ["mint_tea"], lambda p, s: abs(p[2] - (TABLE_TOP + 0.125 + 0.0625)) < 1e-6),
        ("between", ["orange_juice", "milk"], lambda p, s: -0.065 < p[0] < 0.215 and abs(p[1] - 0.75) < 0.06),
    ],
)
def test_placements_fulfil_the_relation_and_are_feasible(scene_file, shipped, relation, refs, check):
    scene = load_scene(scene_file)
    result = place(scene, relation, "apple_tea", refs, shipped, samples=500, seed=1)
    assert check(result.position, scene), result.position
    assert result.orientation == scene.get("apple_tea").orientation
    assert_resting_and_free(scene, "apple_tea", result.position)


def test_early_stopping_selects_exactly_what_checking_everything_selects(shipped):
    scene = load_scene(SHIPPED_SCENE)
    for relation, refs in [
        ("left", ["mint_tea"]),
        ("far_from", ["milk"]),
        ("among", ["milk", "orange_juice", "rusk"]),
    ]:
        for seed in range(3):
            fast = place(scene, relation, "apple_tea", refs, shipped, samples=400, seed=seed)
            full = place(scene, relation, "apple_tea", refs, shipped, samples=400, seed=seed, check_all=True)
            assert fast.chosen == full.chosen and sorted(fast.best) == sorted(full.best)
            assert fast.counts()["checked"] <= full.counts()["checked"] == 400


def test_same_seed_same_result(scene_file, shipped):
    scene = load_scene(scene_file)
    a = place(scene, "close_to", "apple_tea", ["milk"], shipped, seed=5)
    b = place(scene, "close_to", "apple_tea", ["milk"], shipped, seed=5)
    c = place(scene, "close_to", "apple_tea", ["milk"], shipped, seed=6)
    assert np.array_equal(a.position, b.position) and not np.array_equal(a.position, c.position)


def test_selection_prefers_the_closest_of_the_best(scene_file, shipped):
    scene = load_scene(scene_file)
    result = place(scene, "left", "apple_tea", ["mint_tea"], shipped, check_all=True, seed=2)
    cands = result.candidates
    feasible = cands.status == Verdict.FEASIBLE.value
    best_density = cands.log_density[feasible].max()
    assert cands.log_density[result.chosen] >= best_density + np.log(0.9) - 1e-12
    distances = np.linalg.norm(cands.settled[result.best] - scene.get("apple_tea").position, axis=1)
    assert np.linalg.norm(result.position - scene.get("apple_tea").position) == pytest.approx(distances.min())


def test_no_feasible_placement_reports_counts(tmp_path, shipped):
    # The reference fills the table's right edge: nothing fits to its right.
    data = {"objects": [table(), box("apple_tea", -0.3, 0.5), box("wall", 0.55, 0.6, size=(0.1, 0.8, 0.1))]}
    scene = load_scene(write_json(tmp_path / "s.json", data))
    with pytest.raises(
        JobFailed,
        match=r"no feasible placement among 1200 sampled candidates in 4 draws \(rejected: (\d+) off furn",
    ):
        place(scene, "right", "apple_tea", ["wall"], shipped, samples=300)


@pytest.mark.parametrize(
    "target, refs, relation, message",
    [
        ("teapot", ["mint_tea"], "left", "unknown object id 'teapot'; objects are: table, apple_tea"),
        ("table", ["mint_tea"], "left", "target 'table' is not movable"),
        ("apple_tea", ["apple_tea"], "left", "cannot also be a reference"),
        ("apple_tea", ["milk"], "between", "needs exactly 2 reference objects (got 1)"),
        ("apple_tea", ["milk", "milk"], "among", "references repeat an object"),
        ("apple_tea", ["milk"], "inside", "unknown relation 'inside'"),
    ],
)
def test_bad_requests(scene_file, shipped, target, refs, relation, message):
    with pytest.raises(InputError, match=re.escape(message)):
        place(load_scene(scene_file), relation, target, refs, shipped)


def test_feasibility_verdicts(tmp_path):
    data = {"objects": [table(), box("tea", -0.3, 0.5), box("milk", 0.0, 0.5, size=(0.07, 0.07, 0.2)),
                        box("plank", 0.3, 0.5, size=(0.3, 0.02, 0.01), z=TABLE_TOP + 0.005)]}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", data))
    checker = FeasibilityChecker(scene, "tea")
    z = scene.get("tea").position[2]
    positions = np.array([
        [-0.3, 0.3, z],  # free table space
        [-0.3, 0.3, z + 0.02],  # 2 cm too high: settles down
        [-0.3, 0.3, z + 0.2],  # far above the table: nothing within tolerance
        [2.0, 0.3, z],  # beyond the table
        [0.0, 0.5, z],  # inside the milk
        [0.0, 0.5, z + 0.2],  # on top of the milk
        [0.62, 0.3, z],  # over the table's edge with its centre of mass
        [0.0, 0.5 + 0.0675, z],  # touching the milk: closer than the clearance
        [0.3, 0.5, z + 0.01],  # straddling a thin plank: tilts, centre of mass off its contact line
    ])  # fmt: skip
    verdicts, settled = checker.check(positions)
    assert verdicts == [
        Verdict.FEASIBLE, Verdict.FEASIBLE, Verdict.UNSUPPORTED, Verdict.OFF_FURNITURE, Verdict.COLLISION,
        Verdict.FEASIBLE, Verdict.OVER_EDGE, Verdict.COLLISION, Verdict.OVER_EDGE,
    ]  # fmt: skip
    assert settled[1, 2] == pytest.approx(z) and settled[5, 2] == pytest.approx(TABLE_TOP + 0.2 + 0.0625)


def test_placement_on_a_mesh_reference(tmp_path, mesh_file):
    cube = {
        "id": "cube",
        "name": "cube",
        "position": [0.1, 0.5, TABLE_TOP + 0.03],
        "geometry": {"type": "mesh", "path": "meshes/cube.obj"},
    }
    data = {"objects": [table(), box("tea", -0.3, 0.5, size=(0.04, 0.04, 0.05)), cube]}
    scene = load_scene(write_json(tmp_path / "s.json", data))
    dist = CylindricalDistribution().fit([[0.1, 0.0, 1.0], [0.2, 1.0, 1.0], [0.1, 2.0, 1.0], [0.15, -2, 1.0]])
    models = RelationModels({"on_top": dist}, {})
    result = place(scene, "on_top", "tea", ["cube"], models, seed=0)
    assert result.position[2] == pytest.approx(TABLE_TOP + 0.06 + 0.025)
    assert_resting_and_free(scene, "tea", result.position)


def test_a_free_spot_outside_the_relation_is_never_returned(tmp_path, shipped):
    # A wall of mug right of the knife, as far as the table's edge; the table is free on its left, where
    # "right" does not hold.
    data = {"objects": [table(), box("knife", 0.1, 0.6, size=(0.02, 0.18, 0.01)),
                        box("plate", -0.4, 0.5, size=(0.2, 0.2, 0.02)),
                        box("mug", 0.4, 0.6, size=(0.45, 0.7, 0.1))]}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", data))
    with pytest.raises(
        JobFailed,
        match=r"in 4 draws .*; the space right of the knife is taken by the mug \(mug\); its model loosened "
        r"8 times in distance and height$",
    ):
        place(scene, "right", "plate", ["knife"], shipped, samples=500, seed=0)

    # a narrower mug: the plate goes right of the knife beyond it, further than any demonstration
    data["objects"][3] = box("mug", 0.29, 0.6, size=(0.25, 0.5, 0.1))
    scene = load_scene(write_json(tmp_path / "t.json", data))
    result = place(scene, "right", "plate", ["knife"], shipped, samples=500, seed=0)
    assert aabb_of(scene, scene.get("plate"), result.position).lower[0] > 0.29 + 0.125
    assert result.counts()["loosened"][0] in placer.SINGLE_LOOSENING
    assert result.log_density < placer.density_floor(shipped.get("right"))
    assert judge(scene, "right", "plate", ["knife"], result.position).ok

    data["objects"][3]["position"][0] = 0.45  # the mug moved away: a spot right of the knife, in one draw
    result = place(
        load_scene(write_json(tmp_path / "u.json", data)), "right", "plate", ["knife"], shipped, seed=0
    )
    assert result.draws == 1 and result.counts()["draws"] == 1 and result.position[0] > 0.1
    assert result.counts()["loosened"] == [1.0, 1.0]
    floor = placer.density_floor(shipped.get("right"))
    assert result.log_density >= floor
    # improbable: below the model's floor, or more than 45 deg off "right" (phi: the azimuth from the knife)
    candidates = result.candidates
    outside = (candidates.log_density < floor) | (np.abs(candidates.coordinates[:, 1]) > np.pi / 4)
    assert outside.any() and np.array_equal(candidates.status == "improbable", outside)


def test_an_upright_target_is_turned_when_every_spot_is_taken_as_it_stands(tmp_path, shipped, monkeypatch):
    # Two bars leave a slot right of the knife, far too narrow for a stick standing along y.
    data = {"objects": [table(), box("knife", 0.0, 0.6, size=(0.02, 0.18, 0.01)),
                        box("stick", -0.4, 0.4, size=(0.03, 0.25, 0.02)),
                        box("bar_a", 0.27, 0.685, size=(0.5, 0.04, 0.05)),
                        box("bar_b", 0.27, 0.515, size=(0.5, 0.04, 0.05))]}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", data))
    result = place(scene, "right", "stick", ["knife"], shipped, samples=500, seed=0)
    assert result.yaw != 0 and result.yaw in placer.TURNS and result.counts()["yaw"] == result.yaw
    half = np.radians(result.yaw) / 2
    assert result.orientation == pytest.approx((0, 0, np.sin(half), np.cos(half)))
    assert result.log_density >= placer.density_floor(shipped.get("right"))
    turned = scene.moved("stick", result.position, orientation=result.orientation)
    assert not FeasibilityChecker(turned, "stick").collides(result.position)

    monkeypatch.setattr(placer, "TURNS", ())  # as it stands, no draw finds room
    with pytest.raises(JobFailed, match="in 4 draws"):
        place(scene, "right", "stick", ["knife"], shipped, samples=500, seed=0)


def _angle_off(scene, relation, target, references, position) -> float:
    """Degrees between the target's footprint centre, seen from the references' box centre, and the
    relation's direction (computed here from the boxes, not from the placer's frames)."""
    ref = AABB.union([aabb_of(scene, scene.get(r)) for r in references])
    at = aabb_of(scene, scene.get(target), np.asarray(position))
    dx, dy = ((at.lower + at.upper) / 2 - (ref.lower + ref.upper) / 2)[:2]
    want = {"left": 180.0, "right": 0.0, "in_front": -90.0, "behind": 90.0}[relation]
    return abs((np.degrees(np.arctan2(dy, dx)) - want + 180) % 360 - 180)


def test_a_fork_is_turned_and_set_nearer_than_demonstrated_when_3_cm_are_left_before_the_edge(
    tmp_path, shipped, monkeypatch
):
    # The plate's front is 3 cm from the table's edge: the fork fits there only crosswise, 1 cm from the
    # plate, nearer than any demonstration of "in front" put anything.
    data = {"objects": [table(), box("plate", 0.0, 0.35, size=(0.24, 0.24, 0.02)),
                        box("fork", -0.4, 0.7, size=(0.02, 0.18, 0.01))]}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", data))
    result = place(scene, "in_front", "fork", ["plate"], shipped, seed=0)
    assert abs(result.yaw) >= 60 and result.counts()["yaw"] == result.yaw
    first, further = result.counts()["loosened"]
    assert first in placer.SINGLE_LOOSENING and further == 1
    assert result.log_density < placer.density_floor(shipped.get("in_front"))  # nearer than demonstrated
    assert result.log_density >= placer.density_floor(placer.loosened(shipped.get("in_front"), first))
    assert 0.2 < result.position[1] < 0.23 and _angle_off(scene, "in_front", "fork", ["plate"],
                                                          result.position) <= 45  # fmt: skip
    turned = scene.moved("fork", scene.get("fork").position, orientation=result.orientation)
    verdict = judge(turned, "in_front", "fork", ["plate"], result.position)
    assert verdict.ok, verdict.problems

    monkeypatch.setattr(placer, "SINGLE_LOOSENING", ())
    with pytest.raises(JobFailed, match="in 4 draws"):
        place(scene, "in_front", "fork", ["plate"], shipped, seed=0)


def test_the_other_side_is_loosened_too_when_the_table_ends_sooner_than_the_demonstrations_went(
    tmp_path, shipped, monkeypatch
):
    # The book is 15 cm from the table's right edge and the cup 35 cm left of it: its mirror spot is off
    # the table, a nearer one across the book is not.
    data = {"objects": [table(), box("book", 0.45, 0.6, size=(0.1, 0.15, 0.03)), cylinder("cup", 0.1, 0.6)]}
    scene = load_scene(write_json(tmp_path / "s.json", data))
    result = place(scene, "other_side", "cup", ["book"], shipped, seed=0)
    assert result.counts()["loosened"][0] in placer.SINGLE_LOOSENING
    assert result.position[0] > 0.5 and judge(scene, "other_side", "cup", ["book"], result.position).ok

    monkeypatch.setattr(placer, "SINGLE_LOOSENING", ())
    with pytest.raises(JobFailed, match="off furniture"):
        place(scene, "other_side", "cup", ["book"], shipped, seed=0)


def test_a_direction_is_never_more_than_45_degrees_off(tmp_path, shipped, monkeypatch):
    # The plate stands at the table's left edge: left of it a knife fits only turned and beside the edge,
    # where the model's spread in direction alone would accept a spot 50 deg round towards "behind".
    data = {"objects": [table(), box("plate", -0.45, 0.6, size=(0.24, 0.24, 0.02)),
                        box("knife", 0.3, 0.5, size=(0.18, 0.02, 0.01))]}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", data))
    result = place(scene, "left", "knife", ["plate"], shipped, seed=0)
    assert _angle_off(scene, "left", "knife", ["plate"], result.position) <= 45

    monkeypatch.setattr(placer, "DIRECTION_CONE", np.pi)  # the model's floor alone
    unbounded = place(scene, "left", "knife", ["plate"], shipped, seed=0)
    assert _angle_off(scene, "left", "knife", ["plate"], unbounded.position) > 45


@pytest.mark.parametrize("relation", ["between", "among"])
def test_between_and_among_find_room_beside_what_fills_their_middle(tmp_path, shipped, relation):
    # A bowl fills the middle of the line between the cups (and of the three cups' triangle); the salt
    # shaker is round, so turning it cannot help.
    if relation == "between":
        cups = [cylinder("red_cup", -0.25, 0.6), cylinder("green_cup", 0.25, 0.6)]
        bowl = cylinder("bowl", 0.0, 0.6, radius=0.08, height=0.06)
    else:
        cups = [
            cylinder("red_cup", -0.4, 0.45),
            cylinder("green_cup", 0.4, 0.45),
            cylinder("blue_cup", 0, 0.95),
        ]
        bowl = cylinder("bowl", 0.0, 0.7, radius=0.13, height=0.06)
    data = {"objects": [table(), *cups, bowl, cylinder("salt", -0.45, 0.3, radius=0.03, height=0.08)]}
    scene = load_scene(write_json(tmp_path / "s.json", data))
    references = [c["id"] for c in cups]
    result = place(scene, relation, "salt", references, shipped, samples=500, seed=0)
    assert (
        result.widened
        and result.counts()["widened"]
        and result.log_density < placer.density_floor(shipped.get(relation))
    )  # beyond the model's likely spots, inside the relation's region
    verdict = judge(scene, relation, "salt", references, result.position)
    assert verdict.ok, verdict.problems
    x, y, _ = result.position
    assert (abs(x) < 0.25 and abs(y - 0.6) < 0.05) if relation == "between" else 0.45 < y < 0.95


def test_a_target_never_ends_up_on_top_of_what_it_should_stand_beside(tmp_path, shipped, monkeypatch):
    # The tray reaches the table's back edge: behind it there is no table, only the tray's own top.
    data = {"objects": [table(), box("tray", 0.0, 0.85, size=(0.3, 0.3, 0.02)), cylinder("cup", -0.4, 0.4)]}
    scene = load_scene(write_json(tmp_path / "s.json", data))
    with pytest.raises(JobFailed, match=r"[1-9]\d* off level\b") as failed:
        place(scene, "behind", "cup", ["tray"], shipped, seed=0)
    assert "taken by the tray" not in str(failed.value)  # a reference is what the space is beside

    monkeypatch.setattr(placer, "ON_TOP_TOLERANCE", -1.0)  # 2 cm up is within the level slack
    on_the_tray = place(scene, "behind", "cup", ["tray"], shipped, seed=0)
    assert aabb_of(scene, scene.get("cup"), on_the_tray.position).lower[2] == pytest.approx(TABLE_TOP + 0.02)
