"""Fit one cylindrical distribution per relation from demonstrations (eq. 23-26), choosing its frame.

Frame choice goes beyond the paper (its future work asks for an automatic choice of the relation type):
every static relation is fitted in every candidate frame (``reference``, ``size_aware``, ``metric``; dynamic
relations keep the paper's ``dynamic`` frame) and keeps the frame with the best leave-one-out
log-likelihood per demonstration. The frames' densities live in different units, so each held-out
demonstration is scored in scene metres: the frame's log density plus log|det J| of the map from scene
coordinates to the frame's (see ``frames.py``). With fewer than ``MIN_DEMOS_FOR_CHOICE`` demonstrations the
scores are still recorded but the relation keeps its default frame (``RelationSpec.default_frame``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.estimator import Estimator, number_problem, raise_problems
from sceneman_cli.relation_catalog import RELATIONS, RelationType
from sceneman_cli.relations.cylindrical import (
    DEFAULT_KAPPA_MAX,
    DEFAULT_MIN_STD,
    MAX_KAPPA,
    MAX_MIN_STD,
    MIN_MIN_STD,
    CylindricalDistribution,
    leave_one_out_logpdf,
)
from sceneman_cli.relations.frames import FrameKind, RelationFrame, candidate_frames, paper_frame
from sceneman_cli.relations.modelfile import FrameChoice, RelationModels
from sceneman_cli.scene.geometry import AABB

# The covariance floor ``min_std`` is in relation units (2 % of a reference size by default); metres are
# no such unit, so in the metric frame it is taken in decimetres (0.02 -> 2 mm, what the reference frame
# gives a 10 cm object), lest the metric frame lose every comparison by a floor 10x coarser than the others.
METRIC_FLOOR_SCALE = 0.1


# The smallest ``min_std`` of a fit, in relation units: the metric frame's floor, a tenth of it, is then
# the smallest a CylindricalDistribution takes; smaller floors leave covariances singular.
MIN_RELATION_MIN_STD = MIN_MIN_STD / METRIC_FLOOR_SCALE


def floor_for(kind: FrameKind, min_std: float) -> float:
    return min_std * METRIC_FLOOR_SCALE if kind is FrameKind.METRIC else min_std


# Leave-one-out over fewer demonstrations than this is too noisy to choose a frame on.
MIN_DEMOS_FOR_CHOICE = 5


@dataclass
class _Demos:
    """One relation's demonstrations as arrays (one row each): what fitting needs of them."""

    lower: np.ndarray  # (n, 3) the references' box
    upper: np.ndarray
    before: np.ndarray  # (n, 3) target bottom centroids
    after: np.ndarray
    sizes: np.ndarray | None  # (n, 3) target extents, None when some demonstration lacks them
    labels: list[str]

    @property
    def sized(self) -> bool:
        return self.sizes is not None

    def __len__(self) -> int:
        return len(self.labels)


@dataclass
class _FrameData:
    coords: np.ndarray  # (n, 3) in the frame
    log_det: np.ndarray  # (n,) log|det J| at each demonstration
    problems: list[str] = field(default_factory=list)


def demonstration_coordinates(
    relation: str,
    reference_aabb,
    target_before,
    target_after,
    frame: FrameKind | None = None,
    target_size=None,
) -> np.ndarray:
    """The demonstrated target position in the relation's cylindrical coordinates (eq. 24)."""
    box = AABB(np.asarray(reference_aabb[0], dtype=float), np.asarray(reference_aabb[1], dtype=float))
    kind = frame or RELATIONS[relation].type
    frame_ = RelationFrame.build(kind, box, np.asarray(target_before, dtype=float), target_size)
    return frame_.to_cylindrical(np.asarray(target_after, dtype=float))[0]


def _frame_data(demos: _Demos, kind: FrameKind) -> _FrameData | None:
    """Coordinates and Jacobians of every demonstration in one frame, or None if the frame is unavailable."""
    if kind is FrameKind.SIZE_AWARE and not demos.sized:
        return None
    frame, first_bad = RelationFrame.build_many(kind, demos.lower, demos.upper, demos.before, demos.sizes)
    if first_bad is not None:  # the per-demonstration build names the problem
        box = AABB(demos.lower[first_bad], demos.upper[first_bad])
        size = None if demos.sizes is None else demos.sizes[first_bad]
        try:
            RelationFrame.build(kind, box, demos.before[first_bad], size)
        except InputError as exc:
            raise InputError(f"{demos.labels[first_bad]}: {exc.problems[0]}") from None
    return _FrameData(frame.to_cylindrical(demos.after), frame.log_det_jacobian(demos.after))


def leave_one_out_score(data: _FrameData, min_std: float, kappa_max: float) -> float | None:
    # ``min_std`` here is the floor in this frame's units (see ``floor_for``)
    """Mean held-out log density per demonstration, in scene metres (log m^-3); None for n < 2."""
    n = len(data.coords)
    if n < 2:
        return None
    held_out = leave_one_out_logpdf(data.coords, min_std, kappa_max)
    return float(np.mean(held_out + data.log_det))


def choose_frame(
    relation: str,
    demos: _Demos,
    min_std: float,
    kappa_max: float,
    override: FrameKind | None = None,
) -> tuple[FrameChoice, _FrameData]:
    """Score every candidate frame by leave-one-out and pick one (or take ``override``)."""
    spec = RELATIONS[relation]
    candidates = candidate_frames(spec.type)
    data = {kind: _frame_data(demos, kind) for kind in candidates}
    scores = {
        kind.value: (None if d is None else leave_one_out_score(d, floor_for(kind, min_std), kappa_max))
        for kind, d in data.items()
    }
    if override is not None:
        if override not in candidates:
            allowed = ", ".join(k.value for k in candidates)
            raise InputError(
                f"--frame {override.value}: not a frame for {spec.type.value} relation {relation!r} "
                f"(allowed: {allowed})"
            )
        if data[override] is None:
            raise InputError(
                f"--frame {override.value}: relation {relation!r} has demonstrations without the target's "
                "size (ingested by an older sceneman); re-ingest them"
            )
        return FrameChoice(override, scores, "override"), data[override]
    usable = {k: v for k, v in scores.items() if v is not None}
    if len(demos) < MIN_DEMOS_FOR_CHOICE or not usable or spec.type is RelationType.DYNAMIC:
        kind = FrameKind(spec.default_frame) if spec.default_frame else paper_frame(spec.type)
        if data[kind] is None:  # the default needs target sizes the dataset lacks
            kind = FrameKind.REFERENCE
        method = (
            "only frame"
            if spec.type is RelationType.DYNAMIC
            else f"default (fewer than {MIN_DEMOS_FOR_CHOICE} demonstrations)"
        )
        return FrameChoice(kind, scores, method), data[kind]
    best = max(usable, key=lambda k: usable[k])
    kind = FrameKind(best)
    return FrameChoice(kind, scores, "leave-one-out"), data[kind]


class RelationFitter(Estimator):
    """One cylindrical distribution per relation of a set of demonstrations, each in its chosen frame.

    Hyperparameters: ``min_std`` (the covariance floor in relation units, from 1e-4 to 100; a tenth of it
    in the metric frame, see ``floor_for``), ``kappa_max`` (the cap on the von Mises concentration, > 0
    and at most 1e4) and ``frames`` (relation id -> the frame to fit it in instead of choosing by
    leave-one-out, ``fit --frame``). Learned: ``distributions_`` (relation id ->
    :class:`CylindricalDistribution`), ``frames_`` (relation id -> :class:`FrameChoice`) and
    ``n_demonstrations_``; :meth:`models` wraps them with their provenance for saving.
    """

    def __init__(
        self,
        min_std: float = DEFAULT_MIN_STD,
        kappa_max: float = DEFAULT_KAPPA_MAX,
        frames: dict[str, FrameKind] | None = None,
    ):
        self.min_std = min_std
        self.kappa_max = kappa_max
        self.frames = frames

    def check_params(self) -> None:
        frames = self.frames if self.frames is not None else {}
        valid_frames = isinstance(frames, dict) and all(
            relation in RELATIONS and isinstance(kind, FrameKind) for relation, kind in frames.items()
        )
        raise_problems(
            number_problem("min_std", self.min_std, MIN_RELATION_MIN_STD, MAX_MIN_STD, "--min-std"),
            number_problem("kappa_max", self.kappa_max, 0, MAX_KAPPA, "--kappa-max", low_open=True),
            None if valid_frames else f"frames must map relation ids to frames (got {self.frames!r})",
        )

    def fit(
        self,
        demonstrations: Iterable | dict[str, _Demos],
        y: None = None,
        on_relation: Callable[[str], None] | None = None,
    ) -> RelationFitter:
        """Group the demonstrations by relation (records with ``id``, ``relation``, ``geometry`` and
        ``source``, or what :func:`group_demonstrations` made of them), choose each relation's frame and
        fit it; ``on_relation(relation)`` reports progress. Returns ``self``."""
        self.check_params()
        grouped = demonstrations if isinstance(demonstrations, dict) else group_demonstrations(demonstrations)
        distributions, choices = {}, {}
        for relation in [rid for rid in RELATIONS if rid in grouped]:
            override = (self.frames or {}).get(relation)
            choice, data = choose_frame(relation, grouped[relation], self.min_std, self.kappa_max, override)
            floor = floor_for(choice.frame, self.min_std)
            distributions[relation] = CylindricalDistribution(floor, self.kappa_max).fit(data.coords)
            choices[relation] = choice
            if on_relation:
                on_relation(relation)
        self.distributions_ = distributions
        self.frames_ = choices
        self.n_demonstrations_ = sum(len(demos) for demos in grouped.values())
        return self

    def models(self, provenance: dict) -> RelationModels:
        """The fitted distributions as a model file's contents (``provenance``: the dataset fitted)."""
        self._check_fitted()
        return RelationModels(self.distributions_, provenance, self.frames_)


def fit_relations(
    records: Sequence,
    provenance: dict,
    min_std: float = DEFAULT_MIN_STD,
    kappa_max: float = DEFAULT_KAPPA_MAX,
    frames: dict[str, FrameKind] | None = None,
) -> RelationModels:
    """:class:`RelationFitter` in one call: the relation models of ``records``, with their provenance."""
    return RelationFitter(min_std, kappa_max, frames).fit(records).models(provenance)


def group_demonstrations(records: Iterable) -> dict[str, _Demos]:
    """Demonstrations (any objects with ``id``, ``relation``, ``geometry`` and ``source``) as arrays per
    relation, consumed one at a time: a stream of records is never held in memory."""
    from array import array

    # compact float arrays per relation (a tuple per demonstration took 0.5 KB)
    values: dict[str, array] = {}
    sizes: dict[str, array | None] = {}
    labels: dict[str, list[str]] = {}
    for record in records:
        g = record.geometry
        relation = record.relation
        if relation not in values:
            values[relation], sizes[relation], labels[relation] = array("d"), array("d"), []
        values[relation].extend(
            (*g.reference_aabb[0], *g.reference_aabb[1], *g.target_bottom_before, *g.target_bottom_after)
        )
        if g.target_size is None:
            sizes[relation] = None
        elif sizes[relation] is not None:
            sizes[relation].extend(g.target_size)
        labels[relation].append(f"demonstration {record.id} ({record.source.get('after', record.id)})")
    grouped = {}
    for relation, flat in values.items():
        rows = np.frombuffer(flat, dtype=float).reshape(-1, 12)
        size = None if sizes[relation] is None else np.frombuffer(sizes[relation], dtype=float).reshape(-1, 3)
        grouped[relation] = _Demos(
            rows[:, 0:3], rows[:, 3:6], rows[:, 6:9], rows[:, 9:12], size, labels[relation]
        )
    return grouped
