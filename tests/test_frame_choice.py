"""Size-aware and metric frames, their Jacobians, and the leave-one-out frame choice of `fit`."""

from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from sceneman_cli.errors import InputError
from sceneman_cli.relations.fitting import MIN_DEMOS_FOR_CHOICE, fit_relations
from sceneman_cli.relations.frames import FrameKind, RelationFrame
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.geometry import AABB

from .conftest import SHIPPED_MODEL

PROVENANCE = {"dataset": "x.jsonl", "sha256": "0" * 64, "demonstrations": 0, "sceneman": "test"}


def box(centre, size) -> AABB:
    centre, half = np.asarray(centre, float), np.asarray(size, float) / 2
    return AABB(centre - half, centre + half)


@pytest.mark.parametrize("ref_width, target_width", [(0.02, 0.24), (0.24, 0.02), (0.07, 0.07)])
def test_size_aware_r_is_one_when_the_boxes_touch_whatever_their_sizes(ref_width, target_width):
    reference = box([0, 0, 0.05], [ref_width, ref_width, 0.1])
    frame = RelationFrame.build(
        FrameKind.SIZE_AWARE, reference, np.zeros(3), [target_width, target_width, 0.05]
    )
    touching_right = [(ref_width + target_width) / 2, 0.0, 0.0]
    touching_diagonal = np.array([1.0, 1.0, 0.0]) * (ref_width + target_width) / 2
    r_right, r_diagonal = frame.to_cylindrical([touching_right, touching_diagonal])[:, 0]
    assert r_right == pytest.approx(1.0) and r_diagonal == pytest.approx(1.0)
    # a 24 cm dish beside a 2 cm fork: "one touching distance and a bit" clears the fork, which the
    # reference-scaled frame (units of the fork's half width) cannot express for both sizes at once
    metric = RelationFrame.build(FrameKind.METRIC, reference, np.zeros(3))
    assert metric.to_cylindrical([touching_right])[0, 0] == pytest.approx((ref_width + target_width) / 2)


@settings(max_examples=150, deadline=None)
@given(
    st.tuples(*[st.floats(0.01, 0.5)] * 3),
    st.tuples(*[st.floats(0.01, 0.5)] * 3),
    st.lists(st.tuples(*[st.floats(-1.0, 1.0)] * 3), min_size=1, max_size=5),
    st.sampled_from([FrameKind.SIZE_AWARE, FrameKind.METRIC, FrameKind.REFERENCE]),
)
def test_every_static_frame_round_trips(ref_size, target_size, points, kind):
    frame = RelationFrame.build(kind, box([0.1, 0.2, 0.3], ref_size), np.zeros(3), target_size)
    points = np.array(points)
    assert frame.to_cartesian(frame.to_cylindrical(points)) == pytest.approx(points, abs=1e-9)


@pytest.mark.parametrize("kind", list(FrameKind))
def test_log_det_jacobian_matches_finite_differences(kind):
    frame = RelationFrame.build(
        kind, box([0, 0, 0.05], [0.08, 0.03, 0.1]), np.array([0.3, 0.1, 0.0]), [0.2, 0.1, 0.05]
    )
    point = np.array([0.17, -0.09, 0.02])
    eps = 1e-6
    jacobian = np.column_stack(
        [
            (frame.to_cylindrical(point + e) - frame.to_cylindrical(point - e))[0] / (2 * eps)
            for e in np.eye(3) * eps
        ]
    )
    assert frame.log_det_jacobian(point)[0] == pytest.approx(np.log(abs(np.linalg.det(jacobian))), abs=1e-5)


def demos(relation, n, distance, seed=0, sizes=(0.02, 0.06, 0.12, 0.24)):
    """Demonstrations of ``relation`` to the right of references of varied sizes."""
    rng = np.random.default_rng(seed)
    records = []
    for k in range(n):
        ref_w, tgt_w = sizes[k % len(sizes)], sizes[(k + 1) % len(sizes)]
        reference = box([0, 0.5, 0.77], [ref_w, ref_w, 0.1])
        x = distance(ref_w, tgt_w) + rng.normal(0, 0.003)
        geometry = SimpleNamespace(
            reference_aabb=reference.to_list(),
            target_bottom_before=[-0.3, 0.3, 0.72],
            target_bottom_after=[x, 0.5 + rng.normal(0, 0.003), 0.72 + rng.normal(0, 0.002)],
            target_size=[tgt_w, tgt_w, 0.05],
        )
        records.append(SimpleNamespace(id=f"d{k}", relation=relation, geometry=geometry, source={}))
    return records


def test_fit_chooses_the_frame_the_demonstrations_keep_constant():
    touching = demos("right", 12, lambda r, t: 1.3 * (r + t) / 2)  # a gap in units of both sizes
    metric = demos("close_to", 12, lambda r, t: 0.25)  # 25 cm whatever the sizes
    models = fit_relations(touching + metric, PROVENANCE)
    assert models.frame("right") is FrameKind.SIZE_AWARE
    assert models.frame("close_to") is FrameKind.METRIC
    scores = models.frames["right"].scores
    assert set(scores) == {"reference", "size_aware", "metric"}
    assert scores["size_aware"] == max(scores.values())
    assert models.frames["right"].method == "leave-one-out"


def test_scores_are_in_scene_metres_so_a_rescaled_frame_cannot_win_by_its_units():
    # one reference size only: the three static frames differ by a constant scale, so in scene metres
    # their held-out scores agree (up to the regularisation floors), instead of the smallest unit winning
    same = demos("right", 10, lambda r, t: 0.2, sizes=(0.06,))
    scores = fit_relations(same, PROVENANCE).frames["right"].scores
    assert max(scores.values()) - min(scores.values()) < 0.3, scores


def test_few_demonstrations_fall_back_to_the_documented_default_and_overrides_win():
    few = demos("far_from", MIN_DEMOS_FOR_CHOICE - 1, lambda r, t: 1.3 * (r + t) / 2)
    models = fit_relations(few, PROVENANCE)
    assert models.frame("far_from") is FrameKind.METRIC
    assert models.frames["far_from"].method.startswith("default")
    forced = fit_relations(few, PROVENANCE, frames={"far_from": FrameKind.REFERENCE})
    assert forced.frame("far_from") is FrameKind.REFERENCE and forced.frames["far_from"].method == "override"
    with pytest.raises(InputError, match="not a frame for static relation 'far_from'"):
        fit_relations(few, PROVENANCE, frames={"far_from": FrameKind.DYNAMIC})


def test_yaml_records_frame_scores_and_choice_and_round_trips(tmp_path):
    models = fit_relations(demos("right", 12, lambda r, t: 1.3 * (r + t) / 2), PROVENANCE)
    path = tmp_path / "m.yaml"
    models.save(path)
    entry = yaml.safe_load(path.read_text())["relations"]["right"]
    assert entry["frame"] == "size_aware"
    assert entry["frame_selection"]["method"] == "leave-one-out"
    assert set(entry["frame_selection"]["scores"]) == {"reference", "size_aware", "metric"}
    loaded = RelationModels.load(path)
    assert loaded.frame("right") is FrameKind.SIZE_AWARE and loaded.to_yaml() == models.to_yaml()


def test_schema_1_files_load_in_the_paper_frames_and_mixed_files_are_refused(tmp_path):
    document = yaml.safe_load(SHIPPED_MODEL.read_text())
    document["schema_version"] = 1
    for entry in document["relations"].values():
        del entry["frame"], entry["frame_selection"]
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(document))
    models = RelationModels.load(old)
    assert models.frame("left") is FrameKind.REFERENCE and models.frame("closer_to") is FrameKind.DYNAMIC
    document["relations"]["left"]["frame"] = "metric"
    old.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError, match="schema version 1 files have no frame"):
        RelationModels.load(old)
    document["schema_version"] = 2
    old.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError, match=r"relations\.\w+\.frame: required from schema version 2 on"):
        RelationModels.load(old)


def test_fit_cli_frame_override_and_errors(cli, tmp_path):
    from sceneman_cli.cli.fit import frame_overrides

    assert frame_overrides(["metric"])["left"] is FrameKind.METRIC and "closer_to" not in frame_overrides(
        ["metric"]
    )
    assert frame_overrides(["left=reference"]) == {"left": FrameKind.REFERENCE}
    for bad, message in [("sideways", "unknown frame 'sideways'"), ("up=metric", "unknown relation 'up'")]:
        with pytest.raises(InputError, match=message):
            frame_overrides([bad])
