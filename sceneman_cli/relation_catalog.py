"""The spatial relations: the twelve of the paper's Table I, and any the user declares.

A user-defined relation (an id, static or dynamic, and its reference arity) is declared in a dataset
(``sceneman ingest --new-relation``) and carried into the model file by ``fit``; loading either registers
it here, after which it is learned, placed and grounded like the built-in ones.

The catalogue knows nothing of scenes, so that the scene format can check the relations it names against it;
the relation models (frames, distributions, fitting) are in :mod:`sceneman_cli.relations`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import Enum

from sceneman_cli.errors import InputError


class RelationType(str, Enum):
    # Static relations depend on the references only; dynamic ones on the target's initial position too.
    STATIC = "static"
    DYNAMIC = "dynamic"


@dataclass(frozen=True)
class RelationSpec:
    """Everything sceneman knows of a relation apart from what it learns: how it is said, how many
    references it takes, the frame it is fitted in when there are too few demonstrations to choose one, and
    the plain reading the simulated demonstrator, the recording session and the geometric judge share."""

    id: str
    type: RelationType
    phrase: str
    min_references: int = 1
    max_references: int | None = None
    phrases: tuple[str, ...] = ()  # further ways to say it (user-defined relations; built-ins use templates/)
    user_defined: bool = False
    default_frame: str | None = None  # a FrameKind value; None: the paper's frame for the relation's type
    direction: float | None = None  # radians about +z from +x (the agent's right), for directional relations
    min_distance: float | None = None  # metres from every reference ("far" starts here)
    paper_count: int | None = None  # demonstrations in the paper's Table I
    # Where the relation holds beyond its model's likely spots, searched when those are all taken:
    # "segment" (the middle of the line between two references), "hull" (inside the references' hull).
    region: str | None = None
    # Whether a spot nearer or further than demonstrated still fulfils it, its direction deciding ("in
    # front", "on the other side of"): searched with its model loosened in distance and height when every
    # likely spot is taken.
    loosens: bool = False

    def declaration(self) -> dict:
        """What a dataset line or a model file records to declare this relation again elsewhere."""
        return {
            "id": self.id,
            "type": self.type.value,
            "min_references": self.min_references,
            "max_references": self.max_references,
            "phrases": [self.phrase, *self.phrases],
        }

    def reference_count_problem(self, count: int) -> str | None:
        """A message when ``count`` references do not fit this relation, else None."""
        low, high = self.min_references, self.max_references
        if low <= count and (high is None or count <= high):
            return None
        if high == low:
            need = f"exactly {low}"
        elif high is None:
            need = f"{low} or more"
        else:
            need = f"{low} to {high}"
        plural = "" if low == high == 1 else "s"
        return f"relation {self.id!r} needs {need} reference object{plural} (got {count})"


_S, _D = RelationType.STATIC, RelationType.DYNAMIC
# Default frames (see relations/frames.py): a gap between the two objects for the directional and proximity
# relations, the references' box for on top / between / among, metres for far from.
_GAP, _BOX, _METRES, _DYN = "size_aware", "reference", "metric", "dynamic"
FAR_DISTANCE = 0.35  # m: nobody calls nearer than this "far"
# A direction holds within this angle of it (the cone-based cardinal directions: beyond 45 deg, "left"
# is more "behind" than left), whatever spread the demonstrations gave its model.
DIRECTION_CONE = math.pi / 4
HALF_PI = math.pi / 2

RELATIONS: dict[str, RelationSpec] = {
    spec.id: spec
    for spec in [
        RelationSpec(
            "left", _S, "left of", default_frame=_GAP, direction=math.pi, paper_count=9, loosens=True
        ),
        RelationSpec(
            "right", _S, "right of", default_frame=_GAP, direction=0.0, paper_count=10, loosens=True
        ),
        RelationSpec(
            "in_front", _S, "in front of", default_frame=_GAP, direction=-HALF_PI, paper_count=9, loosens=True
        ),
        RelationSpec(
            "behind", _S, "behind", default_frame=_GAP, direction=HALF_PI, paper_count=9, loosens=True
        ),
        RelationSpec("on_top", _S, "on top of", default_frame=_BOX, paper_count=13),
        RelationSpec("close_to", _S, "close to", default_frame=_GAP, paper_count=3),
        RelationSpec(
            "far_from", _S, "far from", default_frame=_METRES, min_distance=FAR_DISTANCE, paper_count=6
        ),
        RelationSpec("between", _S, "between", 2, 2, default_frame=_BOX, paper_count=10, region="segment"),
        RelationSpec("among", _S, "among", 2, default_frame=_BOX, paper_count=8, region="hull"),
        RelationSpec("closer_to", _D, "closer to", default_frame=_DYN, paper_count=19),
        RelationSpec("further_from", _D, "further from", default_frame=_DYN, paper_count=10),
        RelationSpec(
            "other_side", _D, "on the other side of", default_frame=_DYN, paper_count=15, loosens=True
        ),
    ]
}


BUILTIN = frozenset(RELATIONS)


def directions() -> dict[str, float]:
    """The directional relations and their angles (radians about +z from +x)."""
    return {rid: spec.direction for rid, spec in RELATIONS.items() if spec.direction is not None}


def paper_counts() -> dict[str, int]:
    """The paper's demonstration counts (Table I) of the built-in relations."""
    return {rid: spec.paper_count for rid, spec in RELATIONS.items() if spec.paper_count is not None}


USER_ID = re.compile(r"^[a-z][a-z0-9_]{0,39}$")


def declare_relation(
    relation_id: str,
    relation_type: str | RelationType,
    min_references: int = 1,
    max_references: int | None = None,
    phrases: list[str] | tuple[str, ...] = (),
) -> RelationSpec:
    """Register a user-defined relation (idempotent for the same declaration); InputError on a conflict."""
    if relation_id in BUILTIN:
        raise InputError(f"relation {relation_id!r} is built in; a new relation needs a new id")
    if not USER_ID.match(relation_id):
        raise InputError(
            f"relation id {relation_id!r}: use 1-40 lower-case letters, digits and _ (a letter first)"
        )
    try:
        kind = RelationType(relation_type)
    except ValueError:
        raise InputError(
            f"relation {relation_id!r}: type must be static or dynamic (got {relation_type!r})"
        ) from None
    if min_references < 1 or (max_references is not None and max_references < min_references):
        raise InputError(
            f"relation {relation_id!r}: needs 1 <= min_references <= max_references "
            f"(got {min_references}, {max_references})"
        )
    said = [" ".join(p.lower().split()) for p in phrases if p.strip()] or [relation_id.replace("_", " ")]
    spec = RelationSpec(relation_id, kind, said[0], min_references, max_references, tuple(said[1:]), True)
    known = RELATIONS.get(relation_id)
    if known is not None and known != spec:
        raise InputError(
            f"relation {relation_id!r} is declared twice differently: "
            f"{known.declaration()} and {spec.declaration()}"
        )
    RELATIONS[relation_id] = spec
    return spec


def parse_declaration(text: str, phrases: list[str] | tuple[str, ...] = ()) -> RelationSpec:
    """Declare a relation from ``ID:TYPE:REFERENCES``, e.g. ``diagonal_to:static:1`` or ``amid:static:2+``.

    REFERENCES is a count (``1``), a range (``1-3``) or a minimum (``2+``).
    """
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"--new-relation {text!r}: expected ID:TYPE:REFERENCES, e.g. diagonal_to:static:1")
    relation_id, kind, arity = parts
    match = re.fullmatch(r"(\d+)(?:(\+)|-(\d+))?", arity)
    if not match:
        raise InputError(f"--new-relation {text!r}: REFERENCES must be N, N-M or N+ (got {arity!r})")
    low = int(match.group(1))
    high = None if match.group(2) else int(match.group(3) or low)
    return declare_relation(relation_id, kind, low, high, phrases)


def forget_user_relations() -> None:
    """Drop every user-defined relation (for tests and long-lived processes that switch datasets)."""
    for rid in [rid for rid in RELATIONS if rid not in BUILTIN]:
        del RELATIONS[rid]


def known_relation_id(value: str) -> str:
    """Validator for relation ids in files (scenes, datasets, demo folders)."""
    if value not in RELATIONS:
        raise ValueError(f"unknown relation {value!r}; known: {', '.join(RELATIONS)}")
    return value


def get_relation(relation_id: str) -> RelationSpec:
    try:
        return RELATIONS[relation_id]
    except KeyError:
        raise InputError(
            f"unknown relation {relation_id!r}; known relations: {', '.join(RELATIONS)}"
        ) from None
