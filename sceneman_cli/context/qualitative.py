"""The qualitative model (Sec. 5.2): predicate counts per class pair (eq. 8), joint labelling (eq. 9-11)."""

from __future__ import annotations

from typing import Any

import numpy as np

from sceneman_cli.context.desks import Desk
from sceneman_cli.context.features import (
    COMBINATIONS,
    FAMILIES,
    learn_distance_boundaries,
    predicate_values,
    xy_distances,
)
from sceneman_cli.estimator import (
    Estimator,
    choice_problem,
    integer_problem,
    integer_seed,
    number_problem,
    raise_problems,
    random_state_problem,
)

SEARCHES = ("local", "restarts")
# Ranges of the hyperparameters (also what a model file may hold).
MAX_ALPHA = 1e6
MAX_RESTARTS = 100


class QualitativeContextModel(Estimator):
    """p(R | L_A, L_B) from counts, and the labelling of all objects of a scene at once.

    Hyperparameters: ``relations`` (T, TD, TDR or TDRC: which predicate families are used), ``alpha``
    (additive smoothing of eq. 8, > 0 and at most 1e6: p(r | a, b) = (N_{r,a,b} + alpha) /
    (N_{a,b} + alpha K) over the K values of r's family, so class pairs never seen together get the
    uniform 1/K instead of 0/0), ``search`` (``local``: the paper's local search, coordinate ascent from
    perception's best labels until no single change improves eq. 11; ``restarts``: the same ascent also
    from ``restarts`` (at most 100) starts drawn from the perception prior, keeping the best labelling)
    and ``random_state`` (the k-means of the distance boundaries and the restarts' draws: a seed, a
    numpy Generator or None).

    Learned: ``classes_``, ``distance_boundaries_`` (very-close | close | distant, metres, from k-means on
    the training pairs' xy distances) and ``counts_`` (family -> (m, m, K) counts of A's class, B's class,
    value).
    """

    def __init__(
        self, relations: str = "TDRC", alpha: float = 1.0, search: str = "restarts", restarts: int = 8,
        random_state=None,
    ):  # fmt: skip
        self.relations = relations
        self.alpha = alpha
        self.search = search
        self.restarts = restarts
        self.random_state = random_state

    def check_params(self) -> None:
        raise_problems(
            choice_problem("relations", self.relations, tuple(COMBINATIONS), "--relations"),
            number_problem("alpha", self.alpha, 0, MAX_ALPHA, low_open=True),
            choice_problem("search", self.search, SEARCHES, "--search"),
            integer_problem("restarts", self.restarts, 0, MAX_RESTARTS),
            random_state_problem(self.random_state),
        )

    def fit(self, desks: list[Desk], classes: list[str] | None = None) -> QualitativeContextModel:
        """Learn the distance boundaries and the predicate counts from labelled desks (``classes``: the
        class list, by default every class the desks hold); returns ``self``."""
        self.check_params()
        classes = sorted(classes if classes is not None else {c for d in desks for c in d.classes})
        index = {c: i for i, c in enumerate(classes)}
        m = len(classes)
        off_diagonal = [~np.eye(d.n_objects, dtype=bool) for d in desks]
        distances = np.concatenate(
            [xy_distances(d)[mask] for d, mask in zip(desks, off_diagonal, strict=True)]
        )
        self.distance_boundaries_ = learn_distance_boundaries(distances, integer_seed(self.random_state))
        self.counts_ = {f: np.zeros((m, m, len(v))) for f, v in FAMILIES.items()}
        for desk, mask in zip(desks, off_diagonal, strict=True):
            labels = np.array([index[c] for c in desk.classes], dtype=np.intp)
            a, b = np.nonzero(mask)
            for family, values in predicate_values(desk, self.distance_boundaries_).items():
                np.add.at(self.counts_[family], (labels[a], labels[b], values[a, b]), 1)
        self.classes_ = classes
        return self

    def log_probabilities(self, family: str) -> np.ndarray:
        """log p(value | L_A, L_B) with additive smoothing (eq. 8), (m, m, K)."""
        counts = self.counts_[family]
        k = counts.shape[2]
        return np.log((counts + self.alpha) / (counts.sum(axis=2, keepdims=True) + self.alpha * k))

    def pair_potentials(self, desk: Desk, relations: str | None = None) -> np.ndarray:
        """phi[a, b, L_a, L_b] = sum over the used families of log p(R_ab | L_a, L_b), (n, n, m, m)."""
        self._check_fitted()
        n, m = desk.n_objects, len(self.classes_)
        values = predicate_values(desk, self.distance_boundaries_)
        phi = np.zeros((n, n, m, m))
        for family in COMBINATIONS[relations or self.relations]:
            table = self.log_probabilities(family)  # (m, m, K)
            phi += np.moveaxis(table[:, :, values[family]], (0, 1), (2, 3))
        phi[np.arange(n), np.arange(n)] = 0.0
        return phi

    def label(
        self, desk: Desk, log_confidence: np.ndarray, potentials: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Labels maximising eq. 11 (sum of log p(R_i | L) plus the log perception prior), and per object
        the distribution over its class given the others' labels at that optimum (n, m)."""
        self.check_params()
        phi = self.pair_potentials(desk) if potentials is None else potentials
        rng = np.random.default_rng(self.random_state)
        prior = np.where(np.isfinite(log_confidence), log_confidence, -1e9)  # impossible, yet comparable
        starts = [np.argmax(prior, axis=1)]
        if self.search == "restarts":
            cumulative = np.cumsum(np.exp(prior - prior.max(axis=1, keepdims=True)), axis=1)
            cumulative /= cumulative[:, -1:]
            for _ in range(self.restarts):  # labels drawn from the perception prior (inverse CDF)
                draw = (cumulative < rng.random((len(prior), 1))).sum(axis=1)
                starts.append(np.minimum(draw, prior.shape[1] - 1))
        best, best_score = None, -np.inf
        for start in {tuple(s): s for s in starts}.values():  # each distinct start once
            labels = _coordinate_ascent(prior, phi, start)
            score = _objective(prior, phi, labels)
            if score > best_score:
                best, best_score = labels, score
        gains = np.array([_gains(prior, phi, best, i) for i in range(desk.n_objects)]).reshape(
            -1, prior.shape[1]
        )
        gains -= gains.max(axis=1, keepdims=True)
        posterior = np.exp(gains)
        return best, posterior / posterior.sum(axis=1, keepdims=True)

    def to_dict(self) -> dict[str, Any]:
        self._check_fitted()
        return {
            "hyperparameters": {
                "relations": self.relations,
                "alpha": self.alpha,
                "search": self.search,
                "restarts": self.restarts,
            },
            "distance_boundaries": self.distance_boundaries_.tolist(),
            "counts": {f: c.astype(int).tolist() for f, c in self.counts_.items()},
        }

    @classmethod
    def from_dict(cls, data: dict, classes: list[str], random_state=None) -> QualitativeContextModel:
        model = cls(**data["hyperparameters"], random_state=random_state)
        model.classes_ = list(classes)
        model.distance_boundaries_ = np.asarray(data["distance_boundaries"], dtype=float)
        model.counts_ = {f: np.asarray(data["counts"][f], dtype=float) for f in FAMILIES}
        m = len(classes)
        for family, values in FAMILIES.items():
            if model.counts_[family].shape != (m, m, len(values)):
                raise ValueError(f"counts of {family!r} must have shape {(m, m, len(values))}")
        return model


def _gains(prior: np.ndarray, phi: np.ndarray, labels: np.ndarray, i: int) -> np.ndarray:
    """The objective's terms that involve object i, for each class it could take (others fixed)."""
    others = np.arange(len(labels)) != i
    outgoing = phi[i, others, :, labels[others]].sum(axis=0)  # phi[i, b, c, L_b]
    incoming = phi[others, i, labels[others], :].sum(axis=0)  # phi[b, i, L_b, c]
    return prior[i] + outgoing + incoming


def _coordinate_ascent(
    prior: np.ndarray, phi: np.ndarray, labels: np.ndarray, max_sweeps: int = 50
) -> np.ndarray:
    labels = labels.copy()
    for _ in range(max_sweeps):
        changed = False
        for i in range(len(labels)):
            gains = _gains(prior, phi, labels, i)
            best = int(np.argmax(gains))
            if gains[best] > gains[labels[i]] + 1e-12:
                labels[i] = best
                changed = True
        if not changed:
            break
    return labels


def _objective(prior: np.ndarray, phi: np.ndarray, labels: np.ndarray) -> float:
    n = len(labels)
    pairwise = phi[np.arange(n)[:, None], np.arange(n)[None, :], labels[:, None], labels[None, :]].sum()
    return float(prior[np.arange(n), labels].sum() + pairwise)
