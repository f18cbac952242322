"""Sample, filter and select a placing position (Sec. V-C, eq. 27-30)."""

from __future__ import annotations

import math
import weakref
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.errors import InputError, JobFailed
from sceneman_cli.placement.feasibility import (
    EXACT,
    HIT,
    REJECTIONS,
    FeasibilityChecker,
    FeasibilityParams,
    Verdict,
    scene_geometry,
)
from sceneman_cli.placement.options import DEFAULT_SAMPLES, check_samples
from sceneman_cli.relation_catalog import DIRECTION_CONE, RelationSpec, get_relation
from sceneman_cli.relations.frames import RelationFrame, wrap_angle
from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene.geometry import aabb_of, reference_aabb
from sceneman_cli.scene.model import Scene

BEST_FRACTION = 0.9  # eq. (29): keep hypotheses with pdf >= 0.9 * max feasible pdf
FIRST_CHUNK = 8  # candidates settled per batch of ray casts; the batch doubles each round
UNCHECKED = "unchecked"
# A settled candidate whose height coordinate lies further than this many standard deviations from the
# model's mean height is not where the relation was demonstrated (settling lifted it onto something).
LEVEL_SIGMAS = 4.0
LEVEL_SLACK = 0.025  # m: settling onto something thinner (a plate, a mat, a book) is never off level
ON_TOP_TOLERANCE = 0.005  # m: a bottom this close to a reference's top rests on it
# A candidate less likely than this share of the model's own samples lies outside the relation: "right of
# the knife" never returns a free spot on the knife's left. The floor is a property of the model, so it is
# estimated from a fixed number of the model's own samples with a fixed seed.
FLOOR_QUANTILE = 0.05
FLOOR_SAMPLES = 4096
# When every likely spot is taken, up to this many further batches of candidates are drawn (same seed).
EXTRA_DRAWS = 3
# Then turns of an upright target about the vertical, nearest first: 15, -15, 30, -30, ..., 180 degrees.
TURNS = tuple(sign * step for step in range(15, 180, 15) for sign in (1, -1)) + (180,)
# A compound request's relations, each learned alone, seldom share their likely regions ("left of the plate"
# and "close to the bowl"), while the spots people accept for all of them do. Its candidates must lie above
# every relation's density floor; when none of those is feasible (however drawn or turned), they are drawn
# from the models loosened by the next pair of factors here, the first relation's and the further ones', and
# must lie above the loosened models' floors: the further relations (what the request adds to its first)
# are loosened first, the first only when that is not enough. Loosening widens a model's radius and height
# spread but keeps its direction (CylindricalDistribution.widened): the demonstrations show how far from
# its references a person puts a thing when nothing else is asked, while "left" stays left whatever else
# is asked. Candidates are always ranked by the product of the models' own densities.
COMPOUND_LOOSENING = ((1.0, 1.0), (1.0, 2.0), (1.0, 4.0), (1.0, 8.0), (2.0, 8.0), (4.0, 8.0), (8.0, 8.0))
# A single relation that holds at other distances than demonstrated (RelationSpec.loosens: a fork in front
# of a plate that leaves 3 cm before the table's edge is still in front) is loosened the same way, by these
# factors in turn, when its likely spots are all taken however drawn or turned. Every candidate of a
# directional relation also lies within DIRECTION_CONE of its direction, loosened or not.
SINGLE_LOOSENING = (2.0, 4.0, 8.0)
_floors: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_loosened: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def density_floor(distribution) -> float:
    """The FLOOR_QUANTILE quantile of the log density of the distribution's own samples."""
    if distribution not in _floors:
        own = distribution.sample(FLOOR_SAMPLES, np.random.default_rng(0))
        _floors[distribution] = float(np.quantile(distribution.logpdf(own), FLOOR_QUANTILE))
    return _floors[distribution]


def loosened(distribution, factor: float):
    """The model with its radius and height spread ``factor`` times wider (itself at 1), cached with its
    floor."""
    if factor == 1:
        return distribution
    by_factor = _loosened.setdefault(distribution, {})
    if factor not in by_factor:
        by_factor[factor] = distribution.widened(factor)
    return by_factor[factor]


class NoFeasiblePlacement(JobFailed):
    """Every candidate was rejected; ``placement`` holds them (its ``position`` is None) for a picture."""

    def __init__(self, message: str, placement: Placement):
        super().__init__(message)
        self.placement = placement


@dataclass
class Candidates:
    coordinates: np.ndarray  # (K, 3) sampled (r, phi, h)
    log_density: np.ndarray  # (K,)
    positions: np.ndarray  # (K, 3) target positions before settling
    settled: np.ndarray  # (K, 3) positions after settling (equal to ``positions`` where unchecked)
    status: np.ndarray  # (K,) Verdict values or "unchecked"
    # (1 + extra relations, K): each relation's own log density; ``log_density`` is their sum
    relation_log_density: np.ndarray | None = None


@dataclass
class Placement:
    relation: str
    target: str
    references: list[str]
    position: np.ndarray | None  # None: no candidate was feasible (the candidates say why)
    orientation: tuple[float, float, float, float]
    chosen: int
    candidates: Candidates
    best: list[int] = field(default_factory=list)
    draws: int = 1  # batches of candidates drawn: more than 1 when every likely spot of the first was taken
    yaw: float = 0  # degrees the target was turned about the vertical (0: as it stood)
    widened: bool = False  # found in the relation's region (RelationSpec.region) beyond the model's spots
    also: list[tuple[str, list[str]]] = field(default_factory=list)  # further relations it must fulfil
    # how many times the first relation's and the further ones' models were loosened (1: not at all)
    loosened: tuple[float, float] = (1.0, 1.0)

    @property
    def log_density(self) -> float:
        return float(self.candidates.log_density[self.chosen])

    def counts(self) -> dict:
        status = self.candidates.status
        return {
            "sampled": int(len(status)),
            "checked": int(np.sum(status != UNCHECKED)),
            "feasible": int(np.sum(status == Verdict.FEASIBLE.value)),
            "best": len(self.best),
            "draws": self.draws,
            "yaw": self.yaw,
            "widened": self.widened,
            "loosened": list(self.loosened),
            "rejected": {v.value: int(np.sum(status == v.value)) for v in REJECTIONS},
        }

    def to_dict(self) -> dict:
        r, phi, h = (float(v) for v in self.candidates.coordinates[self.chosen])
        return {
            "relation": self.relation,
            "target": self.target,
            "references": list(self.references),
            "position": [float(v) for v in self.position],
            "orientation": [float(v) for v in self.orientation],
            "density": math.exp(self.log_density),
            "log_density": self.log_density,
            "coordinates": {"r": r, "phi": phi, "h": h},
            **({"relations": self.relations()} if self.also else {}),
            "counts": self.counts(),
        }

    def relations(self) -> list[dict]:
        """Every relation of a compound request with its own density at the chosen spot."""
        per = self.candidates.relation_log_density[:, self.chosen]
        pairs = [(self.relation, list(self.references)), *self.also]
        return [{"relation": rid, "references": refs, "density": math.exp(float(v)), "log_density": float(v)}
                for (rid, refs), v in zip(pairs, per, strict=True)]  # fmt: skip


def validate_request(scene: Scene, relation: str, target: str, references: list[str]) -> RelationSpec:
    """Check ids, movability and the reference count; raise InputError naming the problem."""
    spec = get_relation(relation)
    ids = scene.ids()
    problems = [
        f"unknown object id {oid!r}; objects are: {', '.join(ids)}"
        for oid in [target, *references]
        if oid not in ids
    ]
    if problems:
        raise InputError(*problems)
    if not scene.get(target).movable:
        raise InputError(f"target {target!r} is not movable (movable: false); it can only be a reference")
    if target in references:
        raise InputError(f"target {target!r} cannot also be a reference")
    if len(set(references)) != len(references):
        raise InputError(f"references repeat an object: {', '.join(references)}")
    problem = spec.reference_count_problem(len(references))
    if problem:
        raise InputError(problem)
    return spec


def place(
    scene: Scene,
    relation: str,
    target: str,
    references: list[str],
    models: RelationModels,
    samples: int = DEFAULT_SAMPLES,
    seed: int | None = 0,
    params: FeasibilityParams | None = None,
    check_all: bool = False,
    model_source: str = "model",
    also: list[tuple[str, list[str]]] = (),
) -> Placement:
    """Find a feasible position for ``target`` fulfilling ``relation`` to ``references`` (and every
    (relation, references) of ``also``: candidates are drawn from every relation's model in its own frame,
    must lie above every relation's density floor, and are ranked by the product of the densities; when no
    such candidate is feasible, the models are loosened by the next pair of COMPOUND_LOOSENING and the
    search repeated. With an *on top* relation, the others are read in the plane of that top (:func:`_lift`)).

    A candidate below the relation's density floor, or (left, right, in front, behind) more than
    DIRECTION_CONE off its direction, is never chosen. When no likely spot is free, more batches are
    drawn, then an upright target is turned about the vertical, then (``between``, ``among``) spots are
    drawn over the whole region where the relation holds, or (a relation that ``loosens``) the search is
    repeated with the model loosened by SINGLE_LOOSENING.

    Candidates are checked in decreasing density; once the first feasible one fixes the maximum feasible
    density, checking stops at the first candidate below 0.9 of it. This selects exactly what checking
    every candidate would (eq. 29-30) with far fewer collision queries; ``check_all`` checks them all
    anyway (for counts and plots).
    """
    check_samples(samples)
    if seed is not None and seed < 0:
        raise InputError(f"seed: must be >= 0 (got {seed})")
    spec = validate_request(scene, relation, target, references)
    also = [(rid, list(refs)) for rid, refs in also]
    for rid, refs in also:
        validate_request(scene, rid, target, refs)
    if len({(rid, tuple(sorted(refs))) for rid, refs in [(relation, references), *also]}) < 1 + len(also):
        raise InputError("a relation is asked twice with the same references")
    distribution = models.get(relation, model_source)
    extras = [(models.get(rid, model_source), rid, refs) for rid, refs in also]
    target_obj = scene.get(target)
    current = np.asarray(target_obj.position, dtype=float)
    target_box = aabb_of(scene, target_obj)
    bottom_now = target_box.bottom_centroid
    frame = RelationFrame.build(
        models.frame(relation), reference_aabb(scene, references), bottom_now, target_box.size
    )
    support = _support_top(scene, [(relation, references), *also])
    lift = _lift(frame, relation, support)

    rng = np.random.default_rng(seed)
    checker = scene_geometry(scene).checker(target, params)
    # the tops a relation beside its references must not end up on ("behind the cold pack" is not on it)
    beside = [aabb_of(scene, scene.get(r)) for rid, refs in [(relation, references), *also] if rid != "on_top"
              for r in refs]  # fmt: skip
    level = _LevelCheck(frame, bottom_now - current - lift, distribution, beside, lift)

    def frames_for(box) -> list[tuple[RelationFrame, np.ndarray]]:
        """The further relations' frames, each with its lift, for the target with bounding box ``box``."""
        built = [RelationFrame.build(models.frame(rid), reference_aabb(scene, refs), box.bottom_centroid,
                                     box.size) for _, rid, refs in extras]  # fmt: skip
        return [(f, _lift(f, rid, support)) for f, (_, rid, _) in zip(built, extras, strict=True)]

    def scored(coordinates, log_density, bottoms, extra_frames, loosening, below_floor_ok=False):
        """(sum of the log densities, within every floor of the models loosened by ``loosening`` (the
        first's, the further ones'), per relation) of candidates at ``bottoms`` (``coordinates`` and
        ``log_density``: the first relation's)."""
        per = [log_density]
        inside = (
            np.ones(len(log_density), bool)
            if below_floor_ok
            else _within(distribution, loosening[0], coordinates, log_density)
        )
        inside &= _in_direction(spec, bottoms, frame.origin)
        for (extra, rid, _), (extra_frame, extra_lift) in zip(extras, extra_frames, strict=True):
            coords = extra_frame.to_cylindrical(bottoms - extra_lift)
            per.append(extra.logpdf(coords))
            inside &= _within(extra, loosening[1], coords, per[-1])
            inside &= _in_direction(get_relation(rid), bottoms, extra_frame.origin)
        per = np.array(per)
        return per.sum(axis=0), inside, per

    def search(loosening: tuple[float, float]):
        """Draws, then turns, then the relation's region, with the models loosened by ``loosening``:
        (batches, threshold, orientation, yaw, found in the region)."""
        proposal = loosened(distribution, loosening[0])
        further = [loosened(extra, loosening[1]) for extra, _, _ in extras]
        batches = []
        threshold = -np.inf
        extra_frames = frames_for(target_box)
        for _ in range(1 + EXTRA_DRAWS):
            coordinates = proposal.sample(samples, rng)
            if extras:  # a compound request draws from every relation, so that their overlap is found
                drawn = [frame.to_cartesian(coordinates) + lift]
                drawn += [f.to_cartesian(model.sample(samples, rng)) + f_lift
                          for model, (f, f_lift) in zip(further, extra_frames, strict=True)]  # fmt: skip
                coordinates = frame.to_cylindrical(np.vstack(drawn) - lift)
            log_density = distribution.logpdf(coordinates)
            bottoms = frame.to_cartesian(coordinates) + lift
            positions = bottoms - (bottom_now - current)  # bottom centroid -> position
            scores = scored(coordinates, log_density, bottoms, extra_frames, loosening)
            batch, threshold = _check(checker, coordinates, *scores, positions, level, check_all)
            batches.append(batch)
            if threshold > -np.inf:
                break
        orientation, yaw = target_obj.orientation, 0
        if threshold == -np.inf and _upright(target_obj.orientation):
            # Every likely spot is taken for the target as it stands: turn it about the vertical (a fork that
            # fits in front of a plate only crosswise), checking the first draw's candidates again.
            first = batches[0]
            for yaw in TURNS:
                orientation = _turned(target_obj.orientation, yaw)
                turned_box = aabb_of(scene, target_obj.model_copy(update={"orientation": orientation}))
                offset = turned_box.bottom_centroid - current
                # a size-aware frame measures the gap with the target's extent, which the turn changes
                turned_frame = RelationFrame.build(
                    models.frame(relation), reference_aabb(scene, references), turned_box.bottom_centroid,
                    turned_box.size,
                )  # fmt: skip
                turned_level = _LevelCheck(turned_frame, offset - lift, distribution, beside, lift)
                bottoms = turned_frame.to_cartesian(first.coordinates) + lift
                turned_checker = scene_geometry(scene).checker(target, params, orientation)
                primary = first.relation_log_density[0]  # the first relation's: the turn changes the others'
                batch, threshold = _check(turned_checker, first.coordinates,
                                          *scored(first.coordinates, primary, bottoms, frames_for(turned_box),
                                                  loosening),
                                          bottoms - offset, turned_level, check_all)  # fmt: skip
                if threshold > -np.inf:
                    batches.append(batch)
                    break
            else:
                orientation, yaw = target_obj.orientation, 0

        in_region = False
        if threshold == -np.inf and spec.region is not None:
            # Every likely spot is taken, but the relation holds further out: anywhere in the middle of the
            # line between two references, anywhere inside the hull of several. Draw spots there, ranked by
            # the model's density (they lie below its floor, within the relation by construction).
            centres = np.array([aabb_of(scene, scene.get(r)).bottom_centroid for r in references])
            bottoms = region_spots(spec.region, centres, samples, rng) + lift
            coordinates = frame.to_cylindrical(bottoms - lift)
            log_density = distribution.logpdf(coordinates)
            positions = bottoms - (bottom_now - current)
            batch, threshold = _check(checker, coordinates,
                                      *scored(coordinates, log_density, bottoms, extra_frames, loosening,
                                              below_floor_ok=True),
                                      positions, level, check_all)  # fmt: skip
            if threshold > -np.inf:
                batches, yaw, orientation, in_region = [*batches, batch], 0, target_obj.orientation, True
        return batches, threshold, orientation, yaw, in_region

    steps = COMPOUND_LOOSENING if extras else ((1.0, 1.0),)
    if not extras and spec.loosens:
        steps += tuple((factor, 1.0) for factor in SINGLE_LOOSENING)
    for loosening in steps:
        batches, threshold, orientation, yaw, widened = search(loosening)
        if threshold > -np.inf:
            break

    candidates = batches[-1] if yaw or widened else _joined(batches)
    draws = len(batches) - (1 if yaw or widened else 0)
    log_density, settled = candidates.log_density, candidates.settled
    feasible = np.flatnonzero(candidates.status == Verdict.FEASIBLE.value)
    if len(feasible) == 0:
        message = _failure(candidates, draws, scene, target, params, references, spec)
        first, further = loosening
        if extras:
            message += f"; the first relation's model loosened {first:g} times, the further ones' {further:g}"
        elif first > 1:
            message += f"; its model loosened {first:g} times in distance and height"
        failed = Placement(relation, target, list(references), None, orientation, -1, candidates, draws=draws,
                           also=also, loosened=loosening)  # fmt: skip
        raise NoFeasiblePlacement(message, failed)
    best = feasible[log_density[feasible] >= threshold]
    chosen = int(best[np.argmin(np.linalg.norm(settled[best] - current, axis=1))])  # eq. (30)
    return Placement(
        relation,
        target,
        list(references),
        settled[chosen],
        orientation,
        chosen,
        candidates,
        best.tolist(),
        draws=draws,
        yaw=yaw,
        widened=widened,
        also=also,
        loosened=loosening,
    )


def _support_top(scene: Scene, relations: list[tuple[str, list[str]]]) -> float | None:
    """The height of the top a compound request puts the target on (its *on top* references'), if any."""
    tops = [reference_aabb(scene, refs).upper[2] for rid, refs in relations if rid == "on_top"]
    return float(tops[0]) if tops and len(relations) > 1 else None


def _lift(frame: RelationFrame, relation: str, support: float | None) -> np.ndarray:
    """How far up a relation beside its references is read when the target rests on ``support``.

    Such a relation was demonstrated on the table its references stand on (height coordinate 0 there), so
    on top of something else ("on the cake box, close to the pastry case") it is read in the plane of that
    top: candidates are lowered by this much before its density is evaluated, and its draws raised by it.
    """
    if support is None or relation == "on_top":
        return np.zeros(3)
    demonstrated_level = frame.to_cartesian(np.zeros((1, 3)))[0, 2]
    return np.array([0.0, 0.0, support - demonstrated_level])


def _within(distribution, factor: float, coordinates: np.ndarray, log_density: np.ndarray) -> np.ndarray:
    """Whether each candidate lies above the floor of ``distribution`` loosened ``factor`` times
    (``log_density``: its own model's, reused at 1)."""
    model = loosened(distribution, factor)
    own = log_density if model is distribution else model.logpdf(coordinates)
    return own >= density_floor(model)


def _in_direction(spec: RelationSpec, bottoms: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Whether each candidate lies within DIRECTION_CONE of a directional relation's direction, seen from
    the references' centre ``origin`` (all, for a relation without a direction)."""
    if spec.direction is None:
        return np.ones(len(bottoms), bool)
    offset = bottoms[:, :2] - origin[:2]
    return np.abs(wrap_angle(np.arctan2(offset[:, 1], offset[:, 0]) - spec.direction)) <= DIRECTION_CONE


class _LevelCheck:
    """Off level: a settled candidate whose height coordinate lies further than LEVEL_SIGMAS from the
    model's mean height and more than LEVEL_SLACK above or below where that height puts it, or that rests
    on the top of a reference it should stand beside (``beside``: their boxes)."""

    def __init__(self, frame: RelationFrame, bottom_offset: np.ndarray, distribution, beside, lift):
        self.frame, self.offset, self.beside, self.lift = frame, bottom_offset, beside, lift
        self.mean_h, self.sd_h = distribution.mean_rh_[1], math.sqrt(distribution.cov_rh_[1, 1])

    def __call__(self, settled_positions: np.ndarray) -> np.ndarray:
        bottoms = settled_positions + self.offset
        h = self.frame.to_cylindrical(bottoms)[:, 2]
        zeros = np.zeros(len(h))
        expected = self.frame.to_cartesian(np.column_stack([zeros, zeros, np.full(len(h), self.mean_h)]))
        lifted = np.abs(bottoms[:, 2] - expected[:, 2]) > LEVEL_SLACK
        off = (np.abs(h - self.mean_h) > LEVEL_SIGMAS * self.sd_h) & lifted
        resting = bottoms + self.lift  # where the bottoms really are
        for box in self.beside:
            off |= np.all((resting[:, :2] >= box.lower[:2]) & (resting[:, :2] <= box.upper[:2]), axis=1) & (
                np.abs(resting[:, 2] - box.upper[2]) <= ON_TOP_TOLERANCE
            )
        return off


def _check(checker, coordinates, log_density, inside, per_relation, positions, off_level, check_all):
    """Verdicts of one batch in decreasing density (outside a relation's floor, ``~inside``: improbable,
    unchecked); checking stops below BEST_FRACTION of the first feasible density unless ``check_all``.
    Returns the batch and that threshold (-inf: nothing feasible)."""
    n = len(log_density)
    status = np.full(n, UNCHECKED, dtype=object)
    status[~inside] = Verdict.IMPROBABLE.value
    settled = positions.copy()
    order = np.argsort(-log_density, kind="stable")
    order = order[inside[order]]
    threshold = -np.inf
    start, size = 0, FIRST_CHUNK
    while start < len(order):
        chunk = order[start : start + size]
        start, size = start + size, size * 2
        if not check_all and log_density[chunk[0]] < threshold:
            break
        verdicts, chunk_settled = checker.settle(positions[chunk])
        settled[chunk] = chunk_settled
        lifted = off_level(chunk_settled)
        undecided = np.array([v is None and not off for v, off in zip(verdicts, lifted, strict=True)])
        screened, neighbours = checker.screen(chunk_settled, only=undecided)
        for k, (index, verdict, off) in enumerate(zip(chunk, verdicts, lifted, strict=True)):
            if not check_all and log_density[index] < threshold:
                break
            if verdict is None and off:
                verdict = Verdict.OFF_LEVEL
            if verdict is None:
                hit = screened[k] == HIT or (
                    screened[k] == EXACT and checker.collides_exactly(settled[index], neighbours[k])
                )
                verdict = Verdict.COLLISION if hit else Verdict.FEASIBLE
            status[index] = verdict.value
            if verdict is Verdict.FEASIBLE and threshold == -np.inf:
                threshold = log_density[index] + math.log(BEST_FRACTION)
    batch = Candidates(coordinates, log_density, positions, settled, status.astype(str), per_relation)
    return batch, threshold


SEGMENT_MIDDLE = 0.7  # the share of the line between two references that is "between" them
SEGMENT_OFF = 0.02  # m: how far off that line a spot may lie
HULL_SHRINK = 0.7  # "among": the references' hull shrunk towards their centroid
HULL_ROUNDS = 20  # rejection rounds drawing spots inside it


def region_spots(region: str, centres: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Up to ``n`` bottom-centre spots spread uniformly over a relation's region, at the references' level."""
    level = centres[:, 2].mean()
    if region == "segment" or len(centres) < 3:
        a, b = centres[0, :2], centres[-1, :2]
        along = rng.uniform((1 - SEGMENT_MIDDLE) / 2, (1 + SEGMENT_MIDDLE) / 2, n)
        normal = np.array([a[1] - b[1], b[0] - a[0]]) / max(np.linalg.norm(b - a), 1e-9)
        xy = a + along[:, None] * (b - a) + rng.uniform(-SEGMENT_OFF, SEGMENT_OFF, n)[:, None] * normal
    else:
        from scipy.spatial import Delaunay, QhullError

        middle = centres[:, :2].mean(axis=0)
        corners = middle + HULL_SHRINK * (centres[:, :2] - middle)
        try:
            hull = Delaunay(corners)
        except QhullError:  # references in a line: between the outermost two
            ends = centres[np.argsort(np.linalg.norm(centres[:, :2] - corners[0], axis=1))[[0, -1]]]
            return region_spots("segment", ends, n, rng)
        low, high = corners.min(axis=0), corners.max(axis=0)
        xy = np.empty((0, 2))
        for _ in range(HULL_ROUNDS):  # rejection from the bounding box; a sliver of a hull keeps fewer
            draws = rng.uniform(low, high, (2 * n, 2))
            xy = np.vstack([xy, draws[hull.find_simplex(draws) >= 0]])
            if len(xy) >= n:
                break
        xy = xy[:n]
    return np.column_stack([xy, np.full(len(xy), level)])


def _upright(quaternion) -> bool:
    """Turned about the vertical only (so that turning it further about the vertical keeps it standing)."""
    x, y, z, w = quaternion
    return abs(x) < 1e-9 and abs(y) < 1e-9


def _turned(quaternion, degrees: float) -> tuple[float, float, float, float]:
    """``quaternion`` [x, y, z, w] followed by a turn of ``degrees`` about the vertical."""
    half = math.radians(degrees) / 2
    _, _, z, w = quaternion
    c, s = math.cos(half), math.sin(half)
    turned = (0.0, 0.0, s * w + c * z, c * w - s * z)
    norm = math.hypot(turned[2], turned[3])
    return (0.0, 0.0, turned[2] / norm, turned[3] / norm)


MAX_BLOCKER_CHECKS = 100  # the likeliest colliding candidates whose obstacle the failure message names


def _joined(batches: list[Candidates]) -> Candidates:
    if len(batches) == 1:
        return batches[0]
    fields = ("coordinates", "log_density", "positions", "settled", "status")
    joined = [np.concatenate([getattr(b, f) for b in batches]) for f in fields]
    per = [b.relation_log_density for b in batches]
    return Candidates(*joined, None if per[0] is None else np.concatenate(per, axis=1))


def _failure(
    candidates: Candidates,
    n_draws: int,
    scene: Scene,
    target: str,
    params: FeasibilityParams | None,
    references: list[str],
    spec: RelationSpec,
) -> str:
    """What blocked every spot: the count of each rejection and the object most often in the way."""
    status = candidates.status
    rejected = ", ".join(f"{int(np.sum(status == v.value))} {v.value.replace('_', ' ')}" for v in REJECTIONS)
    draws = "" if n_draws == 1 else f" in {n_draws} draws"
    message = f"no feasible placement among {len(status)} sampled candidates{draws} (rejected: {rejected})"
    colliding = np.flatnonzero(status == Verdict.COLLISION.value)
    colliding = colliding[np.argsort(-candidates.log_density[colliding], kind="stable")][:MAX_BLOCKER_CHECKS]
    if len(colliding):
        checker = FeasibilityChecker(scene, target, params)
        ids = list(checker.geometry.index)
        _, neighbours = checker.screen(candidates.settled[colliding])
        found = Counter(
            checker.blocker(candidates.settled[i], near)
            for i, near in zip(colliding, neighbours, strict=True)
        )
        found.pop(None, None)
        for reference in references:  # a reference is what the space is beside, not what takes it
            found.pop(checker.geometry.index[reference], None)
        if found:
            blocker = scene.get(ids[found.most_common(1)[0][0]])
            where = f"{spec.phrase} the {' and the '.join(scene.get(r).name for r in references)}"
            message += f"; the space {where} is taken by the {blocker.name} ({blocker.id})"
    return message
