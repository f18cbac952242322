"""A relation's facts live on its spec: frames, directions, the "far" distance and the paper's counts."""

import math

from sceneman_cli.placement import judge
from sceneman_cli.relation_catalog import BUILTIN, FAR_DISTANCE, RELATIONS, directions, paper_counts
from sceneman_cli.relations.frames import FrameKind, candidate_frames


def test_every_built_in_relation_has_a_default_frame_of_its_type_and_a_paper_count():
    for relation in BUILTIN:
        spec = RELATIONS[relation]
        assert FrameKind(spec.default_frame) in candidate_frames(spec.type), relation
    assert (
        set(paper_counts()) == BUILTIN and sum(paper_counts().values()) == 121
    )  # Table I (the shipped 363 are three times it)


def test_directions_are_the_four_sides_and_the_judge_reads_the_same_ones():
    angles = directions()
    assert set(angles) == {"left", "right", "in_front", "behind"}
    assert math.isclose(angles["left"] - angles["right"], math.pi)
    assert math.isclose(angles["behind"] - angles["in_front"], math.pi)
    assert judge.DIRECTIONS == angles
    assert RELATIONS["far_from"].min_distance == FAR_DISTANCE
