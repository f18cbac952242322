"""The twelve spatial relations of the paper's Table I, with their type and allowed reference counts."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from sceneman_cli.errors import InputError


class RelationType(str, Enum):
    # Static relations depend on the references only; dynamic ones on the target's initial position too.
    STATIC = "static"
    DYNAMIC = "dynamic"


@dataclass(frozen=True)
class RelationSpec:
    id: str
    type: RelationType
    phrase: str
    min_references: int = 1
    max_references: int | None = None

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

RELATIONS: dict[str, RelationSpec] = {
    spec.id: spec
    for spec in [
        RelationSpec("left", _S, "left of"),
        RelationSpec("right", _S, "right of"),
        RelationSpec("in_front", _S, "in front of"),
        RelationSpec("behind", _S, "behind"),
        RelationSpec("on_top", _S, "on top of"),
        RelationSpec("close_to", _S, "close to"),
        RelationSpec("far_from", _S, "far from"),
        RelationSpec("between", _S, "between", min_references=2, max_references=2),
        RelationSpec("among", _S, "among", min_references=2),
        RelationSpec("closer_to", _D, "closer to"),
        RelationSpec("further_from", _D, "further from"),
        RelationSpec("other_side", _D, "on the other side of"),
    ]
}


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
