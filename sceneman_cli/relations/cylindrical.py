"""Cylindrical distribution: joint Gaussian over (r, h) times a von Mises over phi (eq. 10-12, 25-26)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sceneman_cli.estimator import Estimator, number_problem, raise_problems

# Hyperparameters of the small-sample regularisation (coordinates are in reference-size units for static
# relations and in units of the initial configuration for dynamic ones, so one floor serves all relations).
DEFAULT_MIN_STD = 0.02
DEFAULT_KAPPA_MAX = 100.0  # about 5.7 degrees of angular spread: no human repeats a direction more precisely
# Upper bounds on those hyperparameters (and on a stored kappa): 10^4 is a spread of 0.6 degrees, and a
# floor of 100 relation units is wider than any scene.
MAX_KAPPA = 1e4
MAX_MIN_STD = 100.0
# The smallest floor: its square, 1e-10, keeps a covariance of identical samples well conditioned (the
# relation fitter's smallest, 1e-4, becomes this in the metric frame).
MIN_MIN_STD = 1e-5


def log_i0(kappa):
    """log of the modified Bessel function I0 (scalar or array): ``np.i0`` below 700 (where it would
    overflow), else the asymptotic series, exact to double precision there."""
    k = np.asarray(kappa, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        large = k - 0.5 * np.log(2 * np.pi * k) + np.log1p(1 / (8 * k) + 9 / (128 * k**2))
    out = np.where(k < 700, np.log(np.i0(np.minimum(k, 700.0))), large)
    return float(out) if out.ndim == 0 else out


def best_fisher_correction(kappa: float, n: int) -> float:
    """Best & Fisher (1981) small-sample bias correction of the von Mises concentration MLE.

    The plain MLE overestimates kappa by roughly 1.5-2x with 3-5 samples.
    """
    if n < 2:
        return kappa
    if kappa < 2.0:
        return max(kappa - 2.0 / (n * kappa), 0.0) if kappa > 0 else 0.0
    return (n - 1) ** 3 * kappa / (n**3 + n)


class CylindricalDistribution(Estimator):
    """p(r, phi, h) = N((r, h); mu_rh, Sigma_rh) * M(phi; mu_phi, kappa_phi).

    scikit-learn style (:class:`~sceneman_cli.estimator.Estimator`): ``__init__`` stores the regularisation
    hyperparameters (``min_std`` from 1e-5 to 100, ``kappa_max`` > 0 and at most 1e4, checked by
    :meth:`fit`), :meth:`fit` learns the attributes ``mean_rh_``, ``cov_rh_``, ``mu_phi_``, ``kappa_``,
    ``n_samples_`` and ``regularisation_`` and returns ``self``; :meth:`score` is the mean log density;
    :meth:`from_parameters` rebuilds a fitted distribution from stored parameters.

    Regularisation (documented in the YAML under ``regularisation``):

    * covariance floor: eigenvalues of the MLE covariance below ``min_std**2`` are raised to it, so that
      n <= 2 samples, or samples with identical height, still give a proper density;
    * kappa: the MLE is bias-corrected (Best & Fisher 1981) and capped at ``kappa_max`` (scipy returns
      1e16 for identical angles).
    """

    def __init__(self, min_std: float = DEFAULT_MIN_STD, kappa_max: float = DEFAULT_KAPPA_MAX):
        self.min_std = min_std
        self.kappa_max = kappa_max

    _fitted_by = "fit() or from_parameters()"

    def check_params(self) -> None:
        raise_problems(
            number_problem("min_std", self.min_std, MIN_MIN_STD, MAX_MIN_STD),
            number_problem("kappa_max", self.kappa_max, 0, MAX_KAPPA, low_open=True),
        )

    def score(self, coords: Any, y: Any = None) -> float:
        """Mean log density of rows (r, phi, h), as scikit-learn's density estimators' ``score``."""
        return float(np.mean(self.logpdf(coords)))

    @classmethod
    def from_parameters(
        cls,
        mean_rh: Any,
        cov_rh: Any,
        mu_phi: float,
        kappa: float,
        n_samples: int = 0,
        regularisation: dict | None = None,
        **hyperparameters: float,
    ) -> CylindricalDistribution:
        dist = cls(**hyperparameters)
        dist.mean_rh_ = np.asarray(mean_rh, dtype=float).reshape(2)
        dist.cov_rh_ = np.asarray(cov_rh, dtype=float).reshape(2, 2)
        dist.mu_phi_ = float(mu_phi)
        dist.kappa_ = float(kappa)
        dist.n_samples_ = int(n_samples)
        dist.regularisation_ = dict(regularisation or {})
        return dist

    def fit(self, coords: Any, y: Any = None) -> CylindricalDistribution:
        """Maximum-likelihood fit to rows (r, phi, h), regularised for small samples; returns ``self``.

        ``y`` is ignored (scikit-learn's signature for unsupervised estimators).
        """
        self.check_params()
        coords = np.atleast_2d(np.asarray(coords, dtype=float))
        if coords.ndim != 2 or coords.shape[1] != 3 or len(coords) == 0:
            raise ValueError(f"expected an (n, 3) array of (r, phi, h) with n >= 1, got shape {coords.shape}")
        if not np.all(np.isfinite(coords)):
            raise ValueError("coordinates must be finite")
        n = len(coords)
        rh = coords[:, [0, 2]]
        mean = rh.mean(axis=0)
        cov_mle = np.cov(rh, rowvar=False, bias=True) if n > 1 else np.zeros((2, 2))
        eigenvalues, eigenvectors = np.linalg.eigh(cov_mle)
        floor = self.min_std**2
        floored = bool(np.any(eigenvalues < floor))
        cov = eigenvectors @ np.diag(np.maximum(eigenvalues, floor)) @ eigenvectors.T

        # von Mises MLE as scipy.stats.vonmises.fit(fscale=1), without importing scipy.stats
        resultant = np.exp(1j * coords[:, 1]).sum()
        mu_phi = float(np.angle(resultant))
        kappa_mle = float(_mle_kappa(np.array([np.sum(np.cos(mu_phi - coords[:, 1])) / n]))[0])
        kappa = best_fisher_correction(float(kappa_mle), n)
        capped = kappa > self.kappa_max
        self.mean_rh_ = mean
        self.cov_rh_ = (cov + cov.T) / 2.0
        self.mu_phi_ = float(np.angle(np.exp(1j * mu_phi)))
        self.kappa_ = float(min(kappa, self.kappa_max))
        self.n_samples_ = n
        self.regularisation_ = {
            "min_std": float(self.min_std),
            "kappa_max": float(self.kappa_max),
            "kappa_mle": float(kappa_mle),
            "kappa_bias_correction": "best-fisher-1981" if n >= 2 else "none (single sample)",
            "covariance_floored": floored,
            "kappa_capped": bool(capped),
        }
        return self

    def logpdf(self, coords: Any) -> np.ndarray:
        """Log density at rows (r, phi, h) (eq. 12), in plain numpy (Cholesky factor, ``np.i0``).

        scipy.stats' distributions carry a per-call overhead larger than the whole computation here.
        """
        self._check_fitted()
        coords = np.atleast_2d(np.asarray(coords, dtype=float))
        chol = np.linalg.cholesky(self.cov_rh_)
        z = np.linalg.solve(chol, (coords[:, [0, 2]] - self.mean_rh_).T)
        log_rh = (
            -0.5 * np.einsum("ij,ij->j", z, z) - math.log(2 * math.pi) - float(np.log(np.diag(chol)).sum())
        )
        log_phi = (
            self.kappa_ * np.cos(coords[:, 1] - self.mu_phi_) - math.log(2 * math.pi) - log_i0(self.kappa_)
        )
        return np.atleast_1d(log_rh + log_phi)

    def pdf(self, coords: Any) -> np.ndarray:
        return np.exp(self.logpdf(coords))

    def widened(self, factor: float) -> CylindricalDistribution:
        """The same relation with its radius and height spread ``factor`` times wider (covariance times its
        square) and its direction kept: further from or nearer to the references than demonstrated, never
        on another side of them."""
        self._check_fitted()
        return type(self).from_parameters(
            self.mean_rh_,
            self.cov_rh_ * factor**2,
            self.mu_phi_,
            self.kappa_,
            self.n_samples_,
            self.regularisation_,
            **self.get_params(),
        )

    def sample(self, n: int, random_state: int | np.random.Generator | None = None) -> np.ndarray:
        """Draw ``n`` rows (r, phi, h) with a seeded generator (eq. 27).

        r is a distance, so draws with r < 0 are rejected and redrawn (the fitted mean is never negative,
        so at least half of the draws are kept).
        """
        self._check_fitted()
        if self.mean_rh_[0] < 0:
            raise ValueError(f"mean radius must be >= 0 (got {self.mean_rh_[0]})")
        rng = np.random.default_rng(random_state)
        rh = np.empty((0, 2))
        while len(rh) < n:
            batch = rng.multivariate_normal(self.mean_rh_, self.cov_rh_, size=max(2 * (n - len(rh)), 16))
            rh = np.vstack([rh, batch[batch[:, 0] >= 0.0]])
        phi = rng.vonmises(self.mu_phi_, self.kappa_, size=n)  # kappa = 0 draws uniformly
        return np.column_stack([rh[:n, 0], phi, rh[:n, 1]])


def _mle_kappa(r: np.ndarray) -> np.ndarray:
    """The von Mises concentration solving I1(k) / I0(k) = r, vectorised (as scipy's ``vonmises.fit``:
    its bracket, 1e16 for r = 1, the smallest float for r <= 0), by bisection to double precision."""
    from scipy.special import i0e, i1e

    r = np.asarray(r, dtype=float)
    kappa = np.full(r.shape, np.finfo(float).tiny)
    solve = (r > 0) & ~np.isclose(r, 1.0)
    kappa[np.isclose(r, 1.0)] = 1e16
    rs = r[solve]
    low = rs / (1 - rs) / (1 + rs)
    high = 2 * low
    for _ in range(200):
        mid = (low + high) / 2
        below = i1e(mid) / i0e(mid) < rs
        low, high = np.where(below, mid, low), np.where(below, high, mid)
        if np.all(high - low <= 4 * np.finfo(float).eps * high):
            break
    kappa[solve] = (low + high) / 2
    return kappa


def leave_one_out_logpdf(coords: Any, min_std: float, kappa_max: float) -> np.ndarray:
    """log p(x_i) under the distribution fitted (as :meth:`CylindricalDistribution.fit`) to all rows but
    x_i, for every i at once: sums minus the held-out row, so n folds cost O(n), not O(n^2)."""
    coords = np.asarray(coords, dtype=float)
    n = len(coords)
    m = n - 1
    rh = coords[:, [0, 2]]
    mean = (rh.sum(axis=0) - rh) / m
    second = (np.einsum("ni,nj->ij", rh, rh)[None] - np.einsum("ni,nj->nij", rh, rh)) / m
    cov = second - np.einsum("ni,nj->nij", mean, mean) if m > 1 else np.zeros((n, 2, 2))
    values, vectors = np.linalg.eigh(cov)
    cov = np.einsum("nij,nj,nkj->nik", vectors, np.maximum(values, min_std**2), vectors)
    cov = (cov + np.swapaxes(cov, 1, 2)) / 2
    d = rh - mean
    det = cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] ** 2
    maha = (
        cov[:, 1, 1] * d[:, 0] ** 2 - 2 * cov[:, 0, 1] * d[:, 0] * d[:, 1] + cov[:, 0, 0] * d[:, 1] ** 2
    ) / det
    log_rh = -0.5 * maha - math.log(2 * math.pi) - 0.5 * np.log(det)

    phi = coords[:, 1]
    c, s = np.cos(phi).sum() - np.cos(phi), np.sin(phi).sum() - np.sin(phi)
    mu = np.angle(np.exp(1j * np.arctan2(s, c)))
    kappa = _mle_kappa(np.hypot(c, s) / m)
    if m >= 2:  # best_fisher_correction, vectorised
        with np.errstate(over="ignore", divide="ignore"):
            small = np.maximum(kappa - 2.0 / (m * kappa), 0.0)
        kappa = np.where(kappa < 2.0, small, (m - 1) ** 3 * kappa / (m**3 + m))
    kappa = np.minimum(kappa, kappa_max)
    log_norm = log_i0(kappa)
    log_phi = kappa * np.cos(phi - mu) - math.log(2 * math.pi) - log_norm
    return log_rh + log_phi
