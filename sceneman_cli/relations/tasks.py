"""Which target and references make sense for a relation in a scene: one rule for the simulated
demonstrator, the instructions of a recording session and the generated placement evaluation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sceneman_cli.scene.geometry import aabb_of, reference_aabb
from sceneman_cli.scene.model import Scene

ON_TOP_MAX_FOOTPRINT = 0.9  # the target's footprint must be smaller than this share of the reference top
ON_TOP_MAX_HEIGHT = 0.2  # m: taller things are not stood on other objects
BETWEEN_MAX_SPAN = 0.5  # m: two references further apart are not "either side" of one spot
BETWEEN_SLACK = 0.03  # m of room beyond the three objects' sizes
DYNAMIC_DISTANCES = (0.15, 0.45)  # m from the references: near enough to move closer, far enough to matter
AMONG_MAX_SPREAD = 0.45  # m: a larger group is not one place to put something among


@dataclass
class Task:
    relation: str
    target: str
    references: list[str]


def makes_sense(scene: Scene, relation: str, target: str, references: list[str]) -> bool:
    """Whether asking to put ``target`` ``relation`` ``references`` is a request a person would make here."""
    target_box = aabb_of(scene, scene.get(target))
    refs = reference_aabb(scene, references)
    if relation == "on_top":
        flat = scene.get(references[0]).geometry.type in ("box", "cylinder")
        fits = np.all(target_box.size[:2] <= ON_TOP_MAX_FOOTPRINT * refs.size[:2])
        return bool(flat and fits and target_box.size[2] <= ON_TOP_MAX_HEIGHT)
    if relation == "between":
        a, b = (aabb_of(scene, scene.get(r)) for r in references)
        span = np.linalg.norm(a.bottom_centroid[:2] - b.bottom_centroid[:2])
        needed = (max(a.size[:2]) + max(b.size[:2])) / 2 + max(target_box.size[:2]) + BETWEEN_SLACK
        return bool(needed <= span <= BETWEEN_MAX_SPAN)
    if relation in ("closer_to", "further_from", "other_side"):
        distance = np.linalg.norm(target_box.bottom_centroid[:2] - refs.bottom_centroid[:2])
        low, high = DYNAMIC_DISTANCES
        return bool(low <= distance <= high)
    if relation == "among":
        return bool(max(refs.size[:2]) <= AMONG_MAX_SPREAD)
    return True


def eligible_task(scene: Scene, relation: str, count: int, rng: np.random.Generator) -> Task | None:
    """A random target and ``count`` references that make sense for the relation (or None)."""
    movable = [o.id for o in scene.objects if o.movable]
    if len(movable) < count + 1:
        return None
    chosen = [str(x) for x in rng.choice(movable, size=count + 1, replace=False)]
    target, references = chosen[0], chosen[1:]
    if relation == "among":  # people say "among" of a group: the first reference and its nearest neighbours
        anchor = aabb_of(scene, scene.get(references[0])).bottom_centroid[:2]
        others = sorted(
            (o for o in movable if o not in (target, references[0])),
            key=lambda oid: np.linalg.norm(aabb_of(scene, scene.get(oid)).bottom_centroid[:2] - anchor),
        )
        references = [references[0], *others[: count - 1]]
    return Task(relation, target, references) if makes_sense(scene, relation, target, references) else None
