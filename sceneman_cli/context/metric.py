"""The metric spatial model SM (Sec. 5.1): Gaussian mixtures over object and object-pair features, and the
voting scheme of eq. 1-4."""

from __future__ import annotations

from typing import Any

import numpy as np

from sceneman_cli.context.desks import Desk
from sceneman_cli.context.features import object_features, pair_features
from sceneman_cli.estimator import (
    Estimator,
    integer_problem,
    integer_seed,
    number_problem,
    raise_problems,
    random_state_problem,
)

# Ranges of the hyperparameters (also what a model file may hold): BIC picks among 1 .. max_components
# mixtures, and reg_covar is in squared feature units, beyond 1 it would swamp a desk's metres.
MAX_COMPONENTS = 20
MAX_MIN_SAMPLES = 10**9
MAX_REG_COVAR = 1.0


class FittedMixture:
    """A Gaussian mixture's parameters with a numpy log-density (reloaded from JSON without pickle)."""

    def __init__(self, weights: np.ndarray, means: np.ndarray, covariances: np.ndarray):
        self.weights = np.asarray(weights, dtype=float)
        self.means = np.asarray(means, dtype=float)
        self.covariances = np.asarray(covariances, dtype=float)
        chol = np.linalg.cholesky(self.covariances)
        self._inv_chol = np.linalg.inv(chol)
        dim = self.means.shape[1]
        log_det = 2 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
        self._log_norm = np.log(self.weights) - 0.5 * (dim * np.log(2 * np.pi) + log_det)

    @classmethod
    def from_sklearn(cls, gmm) -> FittedMixture:
        return cls(gmm.weights_, gmm.means_, gmm.covariances_)

    def logpdf(self, x: np.ndarray) -> np.ndarray:
        """log p(x) for rows of ``x`` (..., d)."""
        shape = x.shape[:-1]
        flat = x.reshape(-1, x.shape[-1])
        centred = flat[None, :, :] - self.means[:, None, :]  # (k, N, d)
        z = np.einsum("kij,knj->kni", self._inv_chol, centred)
        log_components = self._log_norm[:, None] - 0.5 * np.sum(z * z, axis=2)
        top = log_components.max(axis=0)
        return (top + np.log(np.exp(log_components - top).sum(axis=0))).reshape(shape)

    def to_dict(self) -> dict:
        return {
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
        }


def fit_mixture(samples: np.ndarray, max_components: int, reg_covar: float, random_state) -> tuple:
    """A full-covariance GaussianMixture with the component count of lowest BIC (1 .. max_components,
    at most one component per ``10 * dim`` samples so every component has data to estimate it)."""
    from sklearn.mixture import GaussianMixture

    dim = samples.shape[1]
    limit = max(1, min(max_components, len(samples) // (10 * dim)))
    best, best_bic = None, np.inf
    for k in range(1, limit + 1):
        gmm = GaussianMixture(k, covariance_type="full", reg_covar=reg_covar, random_state=random_state)
        gmm.fit(samples)
        bic = gmm.bic(samples)
        if bic < best_bic:
            best, best_bic = gmm, bic
    return FittedMixture.from_sklearn(best), best.n_components


class MetricContextModel(Estimator):
    """SM: GMMs of single-object features per class and of object-pair features per ordered class pair.

    Hyperparameters: ``max_components`` (BIC picks 1..this, at most 20), ``min_samples`` (a class or pair
    with fewer training samples gets no mixture of its own and falls back to the class-agnostic background
    mixture fitted on all objects or all pairs), ``reg_covar`` (added to covariance diagonals, in squared
    feature units: metres, radians, log ratio; > 0 and at most 1) and ``random_state`` (the mixtures'
    initialisation: a seed, a numpy Generator or None). Learned: ``classes_``, ``object_models_``,
    ``pair_models_``, ``background_object_``, ``background_pair_``, ``class_scene_counts_`` (N_c),
    ``pair_scene_counts_`` (N_{c,c'}) and ``n_scenes_`` (N_tot).
    """

    def __init__(
        self, max_components: int = 3, min_samples: int = 15, reg_covar: float = 1e-4, random_state=None
    ):
        self.max_components = max_components
        self.min_samples = min_samples
        self.reg_covar = reg_covar
        self.random_state = random_state

    def check_params(self) -> None:
        raise_problems(
            integer_problem("max_components", self.max_components, 1, MAX_COMPONENTS),
            integer_problem("min_samples", self.min_samples, 1, MAX_MIN_SAMPLES),
            number_problem("reg_covar", self.reg_covar, 0, MAX_REG_COVAR, low_open=True),
            random_state_problem(self.random_state),
        )

    def fit(self, desks: list[Desk], classes: list[str] | None = None) -> MetricContextModel:
        """Learn the mixtures and scene counts from labelled desks (``classes``: the class list, by
        default every class the desks hold); returns ``self``."""
        self.check_params()
        import sklearn.mixture  # noqa: F401  (loads the BLAS and OpenMP libraries the limit applies to)
        from threadpoolctl import threadpool_limits

        # Hundreds of small mixtures: BLAS threads only contend (30x slower on 2 busy cores than one thread).
        with threadpool_limits(1):
            return self._fit(desks, classes)

    def _fit(self, desks: list[Desk], classes: list[str] | None) -> MetricContextModel:
        classes = sorted(classes if classes is not None else {c for d in desks for c in d.classes})
        index = {c: i for i, c in enumerate(classes)}
        m = len(classes)
        seed = integer_seed(self.random_state)
        object_samples: dict[int, list] = {}
        pair_samples: dict[tuple[int, int], list] = {}
        class_counts = np.zeros(m)
        pair_counts = np.zeros((m, m))
        all_objects, all_pairs = [], []
        for desk in desks:
            labels = np.array([index[c] for c in desk.classes], dtype=np.intp)
            sof, opf = object_features(desk), pair_features(desk)
            present = np.zeros(m, dtype=bool)
            present[labels] = True
            class_counts += present
            pair_counts += np.outer(present, present)
            for i, label in enumerate(labels):
                object_samples.setdefault(int(label), []).append(sof[i])
                for j, other in enumerate(labels):
                    if i != j:
                        pair_samples.setdefault((int(label), int(other)), []).append(opf[i, j])
            all_objects.append(sof)
            all_pairs.append(opf[~np.eye(len(labels), dtype=bool)])
        self.classes_ = classes
        self.n_scenes_ = len(desks)
        self.class_scene_counts_ = class_counts
        self.pair_scene_counts_ = pair_counts
        objects = np.concatenate(all_objects)
        pairs = np.concatenate(all_pairs)
        self.background_object_, _ = fit_mixture(objects, 1, self.reg_covar, seed)
        # Scenes of single objects have no pairs: then pairs carry no information (log-density 0).
        self.background_pair_ = fit_mixture(pairs, 1, self.reg_covar, seed)[0] if len(pairs) >= 2 else None
        self.object_models_ = {
            c: fit_mixture(np.array(s), self.max_components, self.reg_covar, seed)[0]
            for c, s in object_samples.items()
            if len(s) >= self.min_samples
        }
        self.pair_models_ = {
            p: fit_mixture(np.array(s), self.max_components, self.reg_covar, seed)[0]
            for p, s in pair_samples.items()
            if len(s) >= self.min_samples
        }
        return self

    def log_tables(self, desk: Desk) -> tuple[np.ndarray, np.ndarray]:
        """log of eq. 3 without the perception term, (n, m), and log of eq. 4, (n, n, m, m)."""
        self._check_fitted()
        m, n = len(self.classes_), desk.n_objects
        log_total = np.log(1 + self.n_scenes_)
        sof, opf = object_features(desk), pair_features(desk)
        background = self.background_object_.logpdf(sof)
        so = np.repeat(background[:, None], m, axis=1)
        for c, model in self.object_models_.items():
            so[:, c] = model.logpdf(sof)
        so += np.log(np.maximum(1, self.class_scene_counts_)) - log_total
        background = self.background_pair_.logpdf(opf) if self.background_pair_ else np.zeros((n, n))
        op = np.repeat(background[:, :, None, None], m, axis=2).repeat(m, axis=3)
        for (p, q), model in self.pair_models_.items():
            op[:, :, p, q] = model.logpdf(opf)
        op += (np.log(np.maximum(1, self.pair_scene_counts_)) - log_total)[None, None]
        op[np.arange(n), np.arange(n)] = -np.inf  # an object is not paired with itself
        return so, op

    def label(self, desk: Desk, log_confidence: np.ndarray, tables=None) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 1-4: labels (n,) maximising Score_A, and Score_A normalised over classes per object (n, m).

        Score_P((i, p), (j, q)) = Score_SO(i, p) Score_SO(j, q) Score_OP((i, j), (p, q)) (eq. 2, with the
        second factor on o_j: the printed o_i is a typo), summed over j != i and q != p (eq. 1).
        """
        so, op = tables if tables is not None else self.log_tables(desk)
        so = so + log_confidence
        n, m = so.shape
        if n == 1:
            score = so  # no pair to vote: the object's own score
        else:
            pair = so[:, None, :, None] + so[None, :, None, :] + op  # (i, j, p, q)
            pair[:, :, np.arange(m), np.arange(m)] = -np.inf  # q != p
            flat = pair.transpose(0, 2, 1, 3).reshape(n, m, -1)
            top = flat.max(axis=2)
            safe = np.where(np.isfinite(top), top, 0)
            with np.errstate(divide="ignore"):
                score = safe + np.log(np.exp(flat - safe[..., None]).sum(axis=2))
            lost = ~np.isfinite(score).any(axis=1)
            score[lost] = so[lost]  # nothing to vote with (e.g. every other object impossible): own score
        return np.argmax(score, axis=1), _normalise(score)

    def to_dict(self) -> dict[str, Any]:
        self._check_fitted()
        return {
            "hyperparameters": {
                "max_components": self.max_components,
                "min_samples": self.min_samples,
                "reg_covar": self.reg_covar,
            },
            "n_scenes": self.n_scenes_,
            "class_scene_counts": self.class_scene_counts_.tolist(),
            "pair_scene_counts": self.pair_scene_counts_.tolist(),
            "background_object": self.background_object_.to_dict(),
            "background_pair": self.background_pair_.to_dict() if self.background_pair_ else None,
            "object_models": {self.classes_[c]: g.to_dict() for c, g in self.object_models_.items()},
            "pair_models": [
                {"classes": [self.classes_[p], self.classes_[q]], **g.to_dict()}
                for (p, q), g in self.pair_models_.items()
            ],
        }

    @classmethod
    def from_dict(cls, data: dict, classes: list[str]) -> MetricContextModel:
        model = cls(**data["hyperparameters"])
        index = {c: i for i, c in enumerate(classes)}
        model.classes_ = list(classes)
        model.n_scenes_ = int(data["n_scenes"])
        model.class_scene_counts_ = np.asarray(data["class_scene_counts"], dtype=float)
        model.pair_scene_counts_ = np.asarray(data["pair_scene_counts"], dtype=float)
        model.background_object_ = FittedMixture(**data["background_object"])
        pair = data["background_pair"]
        model.background_pair_ = FittedMixture(**pair) if pair is not None else None
        model.object_models_ = {index[c]: FittedMixture(**g) for c, g in data["object_models"].items()}
        model.pair_models_ = {
            (index[g["classes"][0]], index[g["classes"][1]]): FittedMixture(
                g["weights"], g["means"], g["covariances"]
            )
            for g in data["pair_models"]
        }
        return model


def _normalise(log_scores: np.ndarray) -> np.ndarray:
    top = log_scores.max(axis=1, keepdims=True)
    top = np.where(np.isfinite(top), top, 0)
    weights = np.exp(log_scores - top)
    total = weights.sum(axis=1, keepdims=True)
    return np.where(total > 0, weights / np.where(total > 0, total, 1), 1 / log_scores.shape[1])
