import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sceneman_cli.errors import InputError
from sceneman_cli.relation_catalog import RelationType
from sceneman_cli.relations.frames import RelationFrame, cartesian, cylindrical, wrap_angle
from sceneman_cli.scene.geometry import AABB

coordinate = st.floats(-2.0, 2.0, allow_nan=False)
extent = st.floats(0.01, 1.0)
point = st.tuples(coordinate, coordinate, coordinate)


def reference_box(centre, size) -> AABB:
    centre, half = np.asarray(centre, float), np.asarray(size, float) / 2
    return AABB(centre - half, centre + half)


@settings(max_examples=200, deadline=None)
@given(point, st.tuples(extent, extent, extent), st.lists(point, min_size=1, max_size=5))
def test_static_transform_round_trips(centre, size, targets):
    frame = RelationFrame.build(RelationType.STATIC, reference_box(centre, size), np.zeros(3))
    targets = np.array(targets)
    assert frame.to_cartesian(frame.to_cylindrical(targets)) == pytest.approx(targets, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(point, st.tuples(extent, extent, extent), point, st.lists(point, min_size=1, max_size=5))
def test_dynamic_transform_round_trips(centre, size, start, targets):
    box = reference_box(centre, size)
    start = np.array(start)
    if np.hypot(*(start - box.bottom_centroid)[:2]) < 1e-3:
        start = start + [0.5, 0.0, 0.0]
    frame = RelationFrame.build(RelationType.DYNAMIC, box, start)
    targets = np.array(targets)
    assert frame.to_cartesian(frame.to_cylindrical(targets)) == pytest.approx(targets, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.floats(0, 5), st.floats(-np.pi + 1e-6, np.pi - 1e-6), st.floats(-3, 3))
def test_cylindrical_inverts_cartesian(r, phi, h):
    back = cylindrical(cartesian(np.array([[r, phi, h]])))[0]
    assert back[0] == pytest.approx(r, abs=1e-9) and back[2] == pytest.approx(h)
    if r > 1e-6:
        assert wrap_angle(back[1] - phi) == pytest.approx(0.0, abs=1e-6)


def test_static_coordinates_scale_by_reference_size():
    # reference 0.2 x 0.1 x 0.3 standing on z = 0.7, centred at (0, 0.5)
    frame = RelationFrame.build(
        RelationType.STATIC, reference_box([0, 0.5, 0.85], [0.2, 0.1, 0.3]), np.zeros(3)
    )
    left, on_top, behind = frame.to_cylindrical([[-0.2, 0.5, 0.7], [0.0, 0.5, 1.0], [0.0, 0.6, 0.7]])
    assert left == pytest.approx([2.0, np.pi, 0.0])  # two half-widths to the left, on the same surface
    assert on_top[2] == pytest.approx(1.0)  # standing on its top: h = 1 whatever its size (eq. 16)
    assert behind == pytest.approx([2.0, np.pi / 2, 0.0])  # +y is away from the agent


def test_dynamic_coordinates_normalise_by_initial_configuration():
    box = reference_box([0, 0, 0.05], [0.1, 0.1, 0.1])
    frame = RelationFrame.build(RelationType.DYNAMIC, box, np.array([0.4, 0.0, 0.0]))
    same, halfway, opposite = frame.to_cylindrical([[0.4, 0.0, 0.0], [0.2, 0.0, 0.0], [-0.4, 0.0, 0.1]])
    assert same == pytest.approx([1.0, 0.0, 0.0])
    assert halfway == pytest.approx([0.5, 0.0, 0.0])
    assert opposite[0] == pytest.approx(1.0) and abs(opposite[1]) == pytest.approx(np.pi)
    assert opposite[2] == pytest.approx(1.0)  # 0.1 m higher = one reference height


def test_dynamic_frame_needs_a_horizontal_offset():
    box = reference_box([0, 0, 0.05], [0.1, 0.1, 0.1])
    with pytest.raises(InputError, match="dynamic relation undefined"):
        RelationFrame.build(RelationType.DYNAMIC, box, np.array([0.0, 0.0, 0.1]))


def test_merged_references_form_one_abstract_object():
    merged = AABB.union(
        [reference_box([-0.2, 0, 0.05], [0.1, 0.1, 0.1]), reference_box([0.2, 0, 0.1], [0.1, 0.1, 0.2])]
    )
    assert merged.bottom_centroid == pytest.approx([0.0, 0.0, 0.0])
    assert merged.size == pytest.approx([0.5, 0.1, 0.2])


def test_every_frame_name_has_one_registered_map_and_each_relation_type_one_paper_frame():
    from sceneman_cli.relations.frames import FRAMES, FrameKind, paper_frame

    assert set(FRAMES) == set(FrameKind)
    assert all(FRAMES[kind].kind is kind for kind in FrameKind)
    assert paper_frame(RelationType.STATIC) is FrameKind.REFERENCE
    assert paper_frame(RelationType.DYNAMIC) is FrameKind.DYNAMIC


def test_the_frames_a_relation_may_be_fitted_in_come_from_the_registry(monkeypatch):
    from sceneman_cli.relations import frames

    assert frames.candidate_frames(RelationType.STATIC) == (
        frames.FrameKind.REFERENCE,
        frames.FrameKind.SIZE_AWARE,
        frames.FrameKind.METRIC,
    )
    monkeypatch.delitem(frames.FRAMES, frames.FrameKind.METRIC)
    assert frames.FrameKind.METRIC not in frames.candidate_frames(RelationType.STATIC)


@pytest.mark.parametrize("kind", ["reference", "size_aware", "metric", "dynamic"])
def test_every_registered_frame_inverts_itself(kind):
    from sceneman_cli.relations.frames import FrameKind

    box = reference_box([0.1, -0.2, 0.0], [0.2, 0.1, 0.3])
    frame = RelationFrame.build(FrameKind(kind), box, np.array([0.6, 0.1, 0.0]), np.array([0.05, 0.08, 0.1]))
    targets = np.random.default_rng(0).uniform(-1, 1, (20, 3))
    assert frame.to_cartesian(frame.to_cylindrical(targets)) == pytest.approx(targets, abs=1e-9)
