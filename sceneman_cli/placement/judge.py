"""A geometric judge of what people accept: the plain reading of each relation on a table.

It knows nothing of the relation models: a placement is judged only by where the target ends up, against
the readings below (all distances between bottom-projected footprint centres unless said otherwise).

* left / right / in front / behind: the target's footprint centre within 45 deg of that direction from
  the references' centre, at the same level (bottoms within 2 cm), and near: at most 40 cm away, or 3
  reference sizes for references larger than that;
* close to: a gap of at most 10 cm between the footprints (axis-aligned), at the same level;
* far from: at least 35 cm from every reference;
* on top: resting on a reference's top face (bottom within 1.5 cm of it), the footprint centre inside
  that reference's footprint;
* between: the projection onto the segment joining the two references' centres in its middle 70 %, and at
  most 30 % of its length (or 5 cm) off it;
* among: within the references' spread around their centroid (the largest centre-to-centroid distance);
* closer to / further from: at least 10 % nearer / farther from the references' centre than before;
* on the other side of: across the references' centre from where the target was (the two offsets point
  away from each other);
* in a request that also puts the target on top of something ("on the cake box, close to the pastry
  case"), the level every other relation is read at is that top, one level above its references;
* always: collision-free (1 mm clearance) and supported (centre of mass 5 mm inside the contact, half
  the footprint resting), checked by a fresh checker on the final position.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.placement.options import FeasibilityParams
from sceneman_cli.relation_catalog import DIRECTION_CONE, FAR_DISTANCE, directions
from sceneman_cli.scene.geometry import AABB, aabb_of
from sceneman_cli.scene.model import Scene

DIRECTIONS = directions()
# The relations this judge has a plain reading of (a user-declared relation has none).
READABLE = frozenset(
    [
        *DIRECTIONS,
        "on_top",
        "close_to",
        "far_from",
        "between",
        "among",
        "closer_to",
        "further_from",
        "other_side",
    ]
)
SAME_LEVEL = 0.02
NEAR, NEAR_SIZES = 0.40, 3.0
CLOSE_GAP = 0.10
ON_TOP_HEIGHT = 0.015
BETWEEN_MIDDLE, BETWEEN_OFF, BETWEEN_OFF_MIN = 0.70, 0.30, 0.05
CHANGE = 0.10
JUDGE_PARAMS = FeasibilityParams(clearance=0.001, stability_margin=0.005, min_support=0.5)


@dataclass
class Judgement:
    ok: bool
    problems: list[str] = field(default_factory=list)
    measures: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"ok": self.ok, "problems": self.problems, "measures": self.measures}


def _centre(box: AABB) -> np.ndarray:
    return (box.lower[:2] + box.upper[:2]) / 2


def _gap(a: AABB, b: AABB) -> float:
    """Distance between two axis-aligned footprints (0 when they overlap)."""
    separation = np.maximum(0.0, np.maximum(a.lower[:2] - b.upper[:2], b.lower[:2] - a.upper[:2]))
    return float(np.hypot(*separation))


def _angle_between(a: float, b: float) -> float:
    return float(abs((a - b + np.pi) % (2 * np.pi) - np.pi))


def judge(
    scene: Scene, relation: str, target: str, references: list[str], position, level: float | None = None
) -> Judgement:
    """Judge the target at ``position`` (its object position) in ``scene`` (the scene before the move);
    ``level``: the height the references are read at (None: their lowest bottom)."""
    verdict = reading(scene, relation, target, references, position, level)
    verdicts, _ = FeasibilityChecker(scene, target, JUDGE_PARAMS).check(np.asarray(position, float)[None, :])
    if verdicts[0] is not Verdict.FEASIBLE:
        verdict.problems.append(f"not a valid resting place ({verdicts[0].value})")
        verdict.ok = False
    return verdict


def has_room(scene: Scene, relation: str, target: str, references: list[str], spacing: float = 0.03) -> bool:
    """Whether any position at all on the table (or on a reference's top) would be judged valid.

    A grid of positions ``spacing`` apart over every furniture top (and over the references' tops for on
    top) is read first, and only those that fulfil the relation are checked for support and collisions.
    """
    obj = scene.get(target)
    offset = np.asarray(obj.position) - aabb_of(scene, obj).bottom_centroid
    surfaces = [aabb_of(scene, o) for o in scene.objects if not o.movable]
    if relation == "on_top":
        surfaces = [aabb_of(scene, scene.get(r)) for r in references]
    checker = FeasibilityChecker(scene, target, JUDGE_PARAMS)
    for surface in surfaces:
        xs = np.arange(surface.lower[0], surface.upper[0], spacing)
        ys = np.arange(surface.lower[1], surface.upper[1], spacing)
        grid = np.array([[x, y, surface.upper[2]] for x in xs for y in ys]).reshape(-1, 3) + offset
        fulfil = [p for p in grid if reading(scene, relation, target, references, p).ok]
        # spread over the region, so that a free corner of it is found in the first chunks
        fulfil = [fulfil[i] for i in np.random.default_rng(0).permutation(len(fulfil))]
        for start in range(0, len(fulfil), 64):
            verdicts, _ = checker.check(np.array(fulfil[start : start + 64]))
            if Verdict.FEASIBLE in verdicts:
                return True
    return False


def reading(
    scene: Scene, relation: str, target: str, references: list[str], position, level: float | None = None
) -> Judgement:
    """The relation's plain geometric reading alone (no support or collision check); ``level`` as in
    :func:`judge`."""
    if relation not in READABLE:
        raise InputError(
            f"no geometric reading for relation {relation!r}; readable: {', '.join(sorted(READABLE))}"
        )
    obj = scene.get(target)
    before = aabb_of(scene, obj)
    after = aabb_of(scene, obj, np.asarray(position, dtype=float))
    boxes = [aabb_of(scene, scene.get(r)) for r in references]
    merged = AABB.union(boxes)
    c_ref, c0, c1 = _centre(merged), _centre(before), _centre(after)
    offset = c1 - c_ref
    distance = float(np.linalg.norm(offset))
    level = abs(after.lower[2] - (min(b.lower[2] for b in boxes) if level is None else level))
    problems: list[str] = []
    measures = {"distance": distance, "level": float(level)}

    def need(condition: bool, message: str) -> None:
        if not condition:
            problems.append(message)

    if relation in DIRECTIONS:
        angle = _angle_between(np.arctan2(offset[1], offset[0]), DIRECTIONS[relation])
        cone = np.degrees(DIRECTION_CONE)
        near = max(NEAR, NEAR_SIZES * float(max(merged.size[:2])))
        measures["angle_deg"] = float(np.degrees(angle))
        need(
            angle <= DIRECTION_CONE,
            f"{np.degrees(angle):.0f} deg off the {relation} direction (at most {cone:.0f})",
        )
        need(level <= SAME_LEVEL, f"not at the references' level ({level * 100:.1f} cm off)")
        need(distance <= near, f"{distance * 100:.0f} cm away (near is at most {near * 100:.0f} cm)")
    elif relation == "close_to":
        gap = _gap(after, merged)
        measures["gap"] = gap
        need(gap <= CLOSE_GAP, f"gap {gap * 100:.1f} cm (close is at most {CLOSE_GAP * 100:.0f} cm)")
        need(level <= SAME_LEVEL, f"not at the references' level ({level * 100:.1f} cm off)")
    elif relation == "far_from":
        nearest = min(float(np.linalg.norm(c1 - _centre(b))) for b in boxes)
        measures["nearest"] = nearest
        need(
            nearest >= FAR_DISTANCE,
            f"{nearest * 100:.0f} cm from a reference (far is at least {FAR_DISTANCE * 100:.0f} cm)",
        )
    elif relation == "on_top":
        resting = [
            b for b in boxes if abs(after.lower[2] - b.upper[2]) <= ON_TOP_HEIGHT
            and np.all(c1 >= b.lower[:2]) and np.all(c1 <= b.upper[:2])
        ]  # fmt: skip
        need(bool(resting), "not resting on a reference's top, inside its footprint")
    elif relation == "between":
        a, b = _centre(boxes[0]), _centre(boxes[1])
        span = float(np.linalg.norm(b - a))
        along = float(np.dot(c1 - a, b - a) / span**2)
        d, e = b - a, c1 - a
        off = float(abs(d[0] * e[1] - d[1] * e[0]) / span)
        limit = max(BETWEEN_OFF * span, BETWEEN_OFF_MIN)
        low, high = (1 - BETWEEN_MIDDLE) / 2, (1 + BETWEEN_MIDDLE) / 2
        measures.update(along=along, off=off)
        need(
            low <= along <= high,
            f"at {along:.0%} of the way between them (middle 70 %: {low:.0%}-{high:.0%})",
        )
        need(off <= limit, f"{off * 100:.0f} cm off the line between them (at most {limit * 100:.0f} cm)")
    elif relation == "among":
        centres = np.array([_centre(b) for b in boxes])
        middle = centres.mean(axis=0)
        spread = float(np.max(np.linalg.norm(centres - middle, axis=1)))
        away = float(np.linalg.norm(c1 - middle))
        measures.update(spread=spread, from_centroid=away)
        need(away <= spread, f"{away * 100:.0f} cm from their centroid (their spread: {spread * 100:.0f} cm)")
        need(level <= SAME_LEVEL, f"not at the references' level ({level * 100:.1f} cm off)")
    elif relation in ("closer_to", "further_from"):
        d0 = float(np.linalg.norm(c0 - c_ref))
        measures["ratio"] = distance / d0 if d0 > 0 else float("inf")
        if relation == "closer_to":
            need(distance <= (1 - CHANGE) * d0, f"{distance / d0:.2f} of the initial distance (at most 0.90)")
        else:
            need(
                distance >= (1 + CHANGE) * d0, f"{distance / d0:.2f} of the initial distance (at least 1.10)"
            )
    elif relation == "other_side":
        across = float(np.dot(c1 - c_ref, c0 - c_ref))
        measures["across"] = across
        need(across < 0, "not across the references from where the target was")
    else:
        raise AssertionError(relation)  # unreachable: READABLE lists the readings above
    return Judgement(not problems, problems, measures)
