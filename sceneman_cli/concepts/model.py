"""The multimodal spatial-concept estimator (scikit-learn shape) and its npz model file."""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from sceneman_cli.concepts import gibbs
from sceneman_cli.concepts.limits import (
    MAX_CELLS,
    MAX_CHAINS,
    MAX_CONCEPTS,
    MAX_COORDINATE,
    MAX_ITERATIONS,
    MAX_MODEL_ELEMENTS,
    MAX_NU0,
    MAX_OBJECT_WEIGHT,
    MAX_SPLIT_MERGE,
    MAX_VARIANCE,
    MAX_WEIGHT,
    MIN_VARIANCE,
    PRIOR_RANGE,
)
from sceneman_cli.concepts.steps import (
    DEPTH_DAMPING,
    DEPTH_HORIZON,
    Step,
    StepArrays,
    phrase_key,
    to_arrays,
    tokens,
)
from sceneman_cli.errors import InputError
from sceneman_cli.estimator import (
    Estimator,
    choice_problem,
    integer_problem,
    number_problem,
    raise_problems,
)

MODEL_FORMAT = "sceneman-spatial-concepts"
MODEL_VERSION = 1
MODALITIES = ("position", "objects", "words")
INITS = ("positions", "random")
WORD_MODELS = ("background", "concept")
# `--variant paper`: the paper's eq. 1-15 with its hyperparameters (sec. 3.1); other defaults are the same.
PAPER = {
    "gamma": 10.0,
    "kappa0": 1.0,
    "word_model": "concept",
    "place_spread": 0.0,
    "heading_spread": 0.0,
    "max_bag_weight": 0.0,
    "n_chains": 1,
    "split_merge": 0,
}
MAX_PLACE_SPREAD = 10.0
_INTEGERS = (("n_concepts", "L, --concepts", 1, MAX_CONCEPTS), ("n_iter", "--iterations", 1, MAX_ITERATIONS),
             ("n_chains", "--chains", 1, MAX_CHAINS),
             ("split_merge", "--split-merge", 0, MAX_SPLIT_MERGE))  # fmt: skip
_REALS = (*((name, f"--{name}", *PRIOR_RANGE) for name in ("alpha", "beta", "gamma", "kappa0", "psi0")),
          ("object_weight", "--object-weight", 0.0, MAX_OBJECT_WEIGHT),
          ("max_bag_weight", "--max-bag-weight", 0.0, MAX_WEIGHT))  # fmt: skip
NUMERICAL_ADVICE = "try a larger --psi0 or --nu0, or positions in a closer frame"
ARRAYS = ("weights", "means", "covariances", "object_probs", "word_probs", "counts", "concept_ids",
          "object_totals", "word_totals", "phrase_counts", "log_joint", "assignments", "steps_t",
          "mu0")  # fmt: skip


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _is_real(value) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and (math.isfinite(value))
    )


HEADING_NEIGHBOURS = 5


def local_heading_variance(position: np.ndarray) -> float:
    """How much the heading varies where the robot stands: the median over the steps of the variance of
    (sin, cos) (mean of the two) among the step and its HEADING_NEIGHBOURS nearest steps in (x, y).

    Unlike the spread of all headings (a robot faces every way somewhere), this is the spread one place
    is visited with, found without knowing the places: steps facing a 20-degree fan give about 0.05."""
    from scipy.spatial import cKDTree

    k = min(HEADING_NEIGHBOURS + 1, len(position))
    _, nearest = cKDTree(position[:, gibbs.PLANE]).query(position[:, gibbs.PLANE], k=k)
    headings = position[:, gibbs.HEADING][nearest.reshape(len(position), k)]
    return float(np.median(np.var(headings, axis=1).mean(axis=1)))


class SpatialConcepts(Estimator):
    """Spatial concepts tying positions, bags of objects and place words (the paper's eq. 1-15).

    Departures from the paper by default (``**PAPER`` restores it): each token of an utterance is said
    either by a background distribution shared by all concepts (probability lambda, Beta(1, 1) prior) or
    by its step's concept (``word_model="background"``), so that words said at every place ("ここ", "です")
    stop deciding the concept; and the NIW prior's plane scale follows the steps' spread
    (``place_spread``, see :meth:`_psi0`), with gamma = 1 rather than 10 and kappa0 = 0.1 rather than 1,
    so that a place is metres wide rather than centimetres, an empty concept's centre is drawn anywhere on
    the map (not only near mu0, where it could never take over a far place) and the number of concepts
    stays near the number of places; the heading block of that scale follows the local heading spread
    (``heading_spread``), so that a place visited facing a fan of headings is not cut by heading; a
    step's bag of objects counts as at most one observation (``max_bag_weight``, see
    :meth:`_object_counts`), so that a frame of many detections does not outweigh its position; and
    ``n_chains`` = 4 chains from seeds derived from ``random_state``, keeping the one with the highest log
    joint (a single chain can settle in a mode that splits places by the phrasing of their utterances).
    ``split_merge`` proposals per sweep (:class:`gibbs.SplitMerge`) stay off by default (and in the
    paper's model).

    ``__init__`` stores the hyperparameters (the paper's values by default); :meth:`fit` runs ``n_iter``
    blocked Gibbs sweeps (:mod:`sceneman_cli.concepts.gibbs`) and learns, for the concepts that hold at
    least one step after the last sweep (``n_concepts`` is only the truncation level L of the stick):

    ``weights_`` (pi), ``means_`` / ``covariances_`` over (x, y, sin, cos), ``object_probs_`` (phi),
    ``word_probs_`` (eta; with background words p(w | k) = lambda eta0[w] + (1 - lambda) eta_k[w], the
    switch summed out), ``counts_``, ``concept_ids_`` (their index among the L), ``labels_`` (object
    vocabulary), ``vocabulary_`` (word tokens), ``phrases_`` / ``phrase_counts_`` (the utterances heard),
    ``object_totals_`` / ``word_totals_`` (the counts behind phi and eta), ``log_joint_`` (one value per
    sweep), ``assignments_`` (each step's concept, index into the learned
    ones) and ``mu0_``.

    Point estimates are posterior means given the last sweep's assignments (Rao-Blackwellised: the
    Dirichlet means, the NIW mean mu_n and E[Sigma] = psi_n / (nu_n - 5), the stick means), which are
    smoother than the last draw itself. ``modalities`` switches parts of the model off (the baselines);
    ``init`` chooses the sampler's starting assignments (:meth:`_initial_assignments`).
    """

    _fitted_by = "fit() or load_model()"

    def __init__(
        self,
        n_concepts: int = 50,
        alpha: float = 0.1,
        beta: float = 0.1,
        gamma: float = 1.0,
        kappa0: float = 0.1,
        nu0: float = 15.0,
        psi0: float = 0.05,
        mu0: Sequence[float] | None = None,
        n_iter: int = 100,
        depth_weighting: bool = True,
        depth_horizon: float = DEPTH_HORIZON,
        depth_damping: float = DEPTH_DAMPING,
        object_weight: float = 1.0,
        max_bag_weight: float = 1.0,
        modalities: Sequence[str] = MODALITIES,
        init: str = "positions",
        word_model: str = "background",
        place_spread: float = 0.25,
        heading_spread: float = 1.4,
        n_chains: int = 4,
        split_merge: int = 0,
        random_state: int | None = 0,
    ):
        self.n_concepts = n_concepts
        self.alpha = alpha
        self.beta = beta
        self.gamma = gamma
        self.kappa0 = kappa0
        self.nu0 = nu0
        self.psi0 = psi0
        self.mu0 = mu0
        self.n_iter = n_iter
        self.depth_weighting = depth_weighting
        self.depth_horizon = depth_horizon
        self.depth_damping = depth_damping
        self.object_weight = object_weight
        self.max_bag_weight = max_bag_weight
        self.modalities = modalities
        self.init = init
        self.word_model = word_model
        self.place_spread = place_spread
        self.heading_spread = heading_spread
        self.n_chains = n_chains
        self.split_merge = split_merge
        self.random_state = random_state

    # ------------------------------------------------------------------ fitting
    def check_params(self) -> None:
        """Every hyperparameter in the range where the sampler's numbers stay finite (one line each)."""
        problems = [integer_problem(name, getattr(self, name), low, high, option)
                    for name, option, low, high in _INTEGERS]  # fmt: skip
        problems += [number_problem(name, getattr(self, name), low, high, option)
                     for name, option, low, high in _REALS]  # fmt: skip
        problems.append(number_problem("nu0", self.nu0, gibbs.DIM - 1, MAX_NU0, "--nu0", low_open=True))
        if not (_is_real(self.depth_horizon) and self.depth_horizon > 0):
            problems.append(f"depth_horizon must be a finite number > 0 (got {self.depth_horizon!r})")
        if not (_is_real(self.depth_damping) and self.depth_damping >= 0):
            problems.append(f"depth_damping must be a finite number >= 0 (got {self.depth_damping!r})")
        if not isinstance(self.depth_weighting, bool):
            problems.append(f"depth_weighting must be true or false (got {self.depth_weighting!r})")
        modalities = self.modalities if isinstance(self.modalities, (list, tuple)) else ()  # not a string
        names = all(isinstance(m, str) for m in modalities)
        if not names or set(modalities) - set(MODALITIES) or not modalities:
            problems.append(f"modalities must be a non-empty subset of {MODALITIES} (got {self.modalities})")
        problems.append(choice_problem("word_model", self.word_model, WORD_MODELS))
        problems.append(number_problem("place_spread", self.place_spread, 0, MAX_PLACE_SPREAD))
        problems.append(number_problem("heading_spread", self.heading_spread, 0, MAX_PLACE_SPREAD))
        problems.append(choice_problem("init", self.init, INITS))
        if self.mu0 is not None and not (
            isinstance(self.mu0, (list, tuple, np.ndarray)) and len(self.mu0) == gibbs.DIM
            and all(_is_real(v) and abs(v) <= MAX_COORDINATE for v in self.mu0)
        ):  # fmt: skip
            problems.append(f"mu0 must be 4 finite numbers (x, y, sin, cos) (got {self.mu0})")
        if self.random_state is not None and not (_is_integer(self.random_state) and self.random_state >= 0):
            problems.append(f"random_state (--seed) must be an integer >= 0 (got {self.random_state!r})")
        raise_problems(*problems)

    def _check_sizes(self, data: StepArrays) -> None:
        """Refuse data whose dense matrices (steps x concepts, concepts x labels or words) would exhaust
        memory, and positions so far apart that their squares overflow."""
        for rows, what in ((data.n, "steps"), (len(data.labels), "object labels"),
                           (len(data.vocabulary), "word tokens")):  # fmt: skip
            if rows * self.n_concepts > MAX_CELLS:
                raise InputError(
                    f"{rows} {what} x L = {self.n_concepts} concepts is more than the sampler's cap of "
                    f"{MAX_CELLS:,} cells in one matrix; lower --concepts (-L) or learn from fewer {what}"
                )
        if not np.all(np.isfinite(data.position)):
            raise InputError("positions must be finite")
        far = np.abs(data.position[:, :2]).max(initial=0.0)
        if far > MAX_COORDINATE:
            raise InputError(f"positions must be within ±{MAX_COORDINATE:g} m (got {far:g})")
        if data.objects.nnz and data.objects.data.max() * self.object_weight > MAX_WEIGHT * MAX_OBJECT_WEIGHT:
            raise InputError(
                f"object weights times object_weight must stay below {MAX_WEIGHT * MAX_OBJECT_WEIGHT:g}"
            )

    def arrays(self, steps: list[Step]) -> StepArrays:
        """Steps as arrays in this estimator's object weighting (the fitted vocabulary once fitted)."""
        fitted = hasattr(self, "labels_")
        return to_arrays(
            steps,
            labels=self.labels_ if fitted else None,
            vocabulary=self.vocabulary_ if fitted else None,
            depth_weighting=self.depth_weighting,
            depth_horizon=self.depth_horizon,
            depth_damping=self.depth_damping,
        )

    def _object_counts(self, data: StepArrays):
        """The steps' object bags as the sampler counts them: a bag weighing more than ``max_bag_weight``
        is scaled down to it, then every count is multiplied by ``object_weight``.

        The detections of one camera frame are not independent draws from the place (they are one view:
        turn a little and several change at once), so a frame of 20 detections is not 20 times the
        evidence of a frame of one. Bags of class probabilities (a classifier's output, summing to 1) are
        left as they are."""
        import scipy.sparse as sparse

        objects = data.objects
        if self.max_bag_weight > 0 and objects.nnz:
            totals = np.asarray(objects.sum(axis=1)).ravel()
            over = totals > self.max_bag_weight * (1 + 1e-9)  # a probability vector's rounding is no excess
            if over.any():
                factor = np.where(over, self.max_bag_weight / np.where(over, totals, 1.0), 1.0)
                objects = sparse.csr_matrix(sparse.diags(factor) @ objects)
        return objects * self.object_weight

    def fit(self, steps: list[Step] | StepArrays, on_sweep: Callable[[int, float], None] | None = None):
        """Run the Gibbs sampler on ``steps``; ``on_sweep(sweep, log_joint)`` is called after each sweep."""
        self.check_params()
        for attribute in self.learned_attributes():
            delattr(self, attribute)
        data = steps if isinstance(steps, StepArrays) else self.arrays(steps)
        if data.n == 0:
            raise InputError("no steps to learn from")
        self._check_sizes(data)
        # Within the checked ranges nothing over- or underflows; should a combination of extremes still
        # do it (a spread of 2,000 km against psi0 = 1e-6), it is a one-line error, never a NaN model.
        done, best, best_score = 0, None, -math.inf
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                for chain in range(self.n_chains):
                    for sweep, log_joint in self._sample(data, chain):
                        if not math.isfinite(log_joint):
                            raise FloatingPointError(f"the log joint is {log_joint}")
                        if on_sweep is not None:
                            on_sweep(chain * self.n_iter + sweep, log_joint)
                        done = sweep
                    # the chain that ends highest in log joint (mean of its last 10 sweeps) is kept
                    score = float(self.log_joint_[-10:].mean())
                    if score > best_score:
                        best, best_score = {a: v for a, v in vars(self).items() if a.endswith("_")}, score
        except (np.linalg.LinAlgError, FloatingPointError) as exc:
            raise self._numerical_failure(data, done + 1, exc) from None
        vars(self).update(best)
        self._check_estimates()
        return self

    def _numerical_failure(self, data: StepArrays, sweep: int, exc: Exception) -> InputError:
        spread = float(np.ptp(data.position[:, :2], axis=0).max())
        return InputError(
            f"the Gibbs sampler failed numerically at sweep {sweep} ({exc}): positions spread over "
            f"{spread:g} m against psi0 = {self.psi0:g} m^2 and nu0 = {self.nu0:.8g}; {NUMERICAL_ADVICE}"
        )

    def _check_estimates(self) -> None:
        """Never keep (or save) a model that :func:`load_model` would refuse, e.g. a non-finite number."""
        _check_values(self, "the learned model", f" ({NUMERICAL_ADVICE})")

    def _sample(self, data: StepArrays, chain: int = 0):
        """Yields (sweep, log joint) after each sweep; the estimates are set after the last one. Chain 0
        draws from ``random_state`` itself, chain c > 0 from the seed (random_state, c)."""
        seed = self.random_state if chain == 0 or self.random_state is None else [self.random_state, chain]
        rng = np.random.default_rng(seed)
        use = set(self.modalities)
        mu0 = np.asarray(self.mu0, dtype=float) if self.mu0 is not None else data.position.mean(axis=0)
        if self.mu0 is None and (~data.has_heading).any() and data.has_heading.any():
            mu0[2:] = data.position[data.has_heading, 2:].mean(axis=0)
        objects = self._object_counts(data) if "objects" in use and data.objects.nnz else None
        words = data.words if "words" in use and data.words.nnz else None
        work = gibbs.Data(
            position=data.position - mu0,
            missing=~data.has_heading,
            objects=objects,
            words=words,
            use_position="position" in use,
        )
        work.constant = gibbs.multinomial_constant(objects) + gibbs.multinomial_constant(words)
        # missing headings start uniformly on the circle, in the centred frame
        angles = rng.uniform(-np.pi, np.pi, size=int(work.missing.sum()))
        work.position[work.missing, 2:] = np.column_stack([np.sin(angles), np.cos(angles)]) - mu0[2:]
        priors = gibbs.Priors(
            alpha=self.alpha, beta=self.beta, gamma=self.gamma, kappa0=self.kappa0, nu0=self.nu0,
            psi0=self._psi0(data), mu0=np.zeros(gibbs.DIM), background=self.word_model == "background",
        )  # fmt: skip
        n_concepts = self.n_concepts
        state = gibbs.State(
            assign=self._initial_assignments(rng, work, priors),
            log_sticks=np.zeros(n_concepts),
            log_pi=np.full(n_concepts, -np.log(n_concepts)),
            mean=np.zeros((n_concepts, gibbs.DIM)),
            cov=np.broadcast_to(np.eye(gibbs.DIM), (n_concepts, gibbs.DIM, gibbs.DIM)).copy(),
            log_phi=None,
            log_eta=None,
        )
        moves = gibbs.SplitMerge(work, priors, n_concepts) if self.split_merge and work.n > 2 else None
        trace = []
        for sweep in range(self.n_iter):
            trace.append(gibbs.sweep(rng, work, state, priors, moves, self.split_merge))
            yield sweep + 1, trace[-1]
        self._learn_estimates(data, work, state, priors, mu0)
        self.log_joint_ = np.asarray(trace)

    def _psi0(self, data: StepArrays) -> np.ndarray:
        """The NIW scale: psi0 I (the paper's), or with ``place_spread`` > 0 a plane block that gives a
        concept a prior mean spread of ``place_spread`` times the steps' own spread in (x, y), so that the
        prior suits a flat of 5 m and a building of 100 m alike; likewise ``heading_spread`` > 0 for the
        (sin, cos) block against the local heading spread (:func:`local_heading_variance`; never below
        psi0). With psi0 = 0.05 alone a concept expects headings within about 4 degrees: a place visited
        facing a 20-degree fan then splits into concepts by heading, its (sin, cos) lying on an arc that
        thin pieces fit better."""
        psi0 = np.eye(gibbs.DIM) * self.psi0
        scale = max(self.nu0 - gibbs.DIM - 1, 1.0)
        if self.place_spread > 0 and data.n > 1:
            spread = float(np.mean(np.var(data.position[:, gibbs.PLANE], axis=0)))
            psi0[gibbs.PLANE, gibbs.PLANE] = np.eye(2) * max(scale * self.place_spread**2 * spread, 1e-6)
        if self.heading_spread > 0 and data.has_heading.sum() > 1:
            local = local_heading_variance(data.position[data.has_heading])
            wide = scale * self.heading_spread**2 * local
            psi0[gibbs.HEADING, gibbs.HEADING] = np.eye(2) * max(wide, self.psi0)
        return psi0

    def _initial_assignments(self, rng: np.random.Generator, work: gibbs.Data, priors) -> np.ndarray:
        """``random``: uniform over the L concepts (the reference code). ``positions``: L steps drawn at
        random become centres with the prior's mean covariance, and each step goes to one by its position
        (a seeded Voronoi start), so the sampler does not have to shrink L map-wide Gaussians first."""
        if self.init == "random" or not work.use_position:
            return rng.integers(0, self.n_concepts, size=work.n)
        centres = rng.choice(work.n, size=self.n_concepts, replace=work.n < self.n_concepts)
        cov = np.broadcast_to(gibbs.inverse_wishart_point(priors.psi0, priors.nu0), (self.n_concepts, 4, 4))
        return gibbs.sample_categorical(rng, gibbs.position_log_density(work, work.position[centres], cov))

    def _learn_estimates(self, data: StepArrays, work: gibbs.Data, state: gibbs.State, priors, mu0) -> None:
        counts = np.bincount(state.assign, minlength=self.n_concepts).astype(float)
        tail = counts[::-1].cumsum()[::-1] - counts
        stick_mean = (1.0 + counts) / (1.0 + self.gamma + counts + tail)
        stick_mean[-1] = 1.0
        pi = stick_mean * np.concatenate([[1.0], np.cumprod(1.0 - stick_mean[:-1])])
        used = np.flatnonzero(counts > 0)
        members = gibbs.one_hot(state.assign, self.n_concepts)
        stats_x = members @ work.position
        stats_xx = (members @ gibbs.outer_features(work.position)).reshape(self.n_concepts, 4, 4)
        _, nu_n, mu_n, psi_n = gibbs.niw_posterior(counts, stats_x, stats_xx, priors)
        covariances = gibbs.inverse_wishart_point(psi_n, nu_n)
        object_counts = (members @ self._object_counts(data)).toarray()
        word_counts = (members @ data.words).toarray()
        object_probs = (self.alpha + object_counts) / (self.alpha + object_counts).sum(axis=1, keepdims=True)
        if state.concept_words is not None:
            said = (members @ state.concept_words).toarray()
            heard = word_counts.sum(axis=0) - said.sum(axis=0)
            share = (1.0 + heard.sum()) / (2.0 + word_counts.sum())
            background = (self.beta + heard) / (self.beta + heard).sum()
            own = (self.beta + said) / (self.beta + said).sum(axis=1, keepdims=True)
            word_probs = share * background + (1.0 - share) * own  # p(token | concept), the switch summed out
        else:
            word_probs = (self.beta + word_counts) / (self.beta + word_counts).sum(axis=1, keepdims=True)
        relabel = np.full(self.n_concepts, -1)
        relabel[used] = np.arange(len(used))
        phrases = Counter(p for p in data.phrases if p)
        self.concept_ids_ = used
        self.counts_ = counts[used].astype(np.int64)
        self.weights_ = pi[used] / pi[used].sum()
        self.means_ = mu_n[used] + mu0
        self.covariances_ = covariances[used]
        self.object_probs_ = object_probs[used] if object_probs.shape[1] else np.zeros((len(used), 0))
        self.word_probs_ = word_probs[used] if word_probs.shape[1] else np.zeros((len(used), 0))
        self.object_totals_ = object_counts[used].sum(axis=1)
        self.word_totals_ = word_counts[used].sum(axis=1)
        self.labels_ = list(data.labels)
        self.vocabulary_ = list(data.vocabulary)
        self.phrases_ = sorted(phrases)
        self.phrase_counts_ = np.array([phrases[p] for p in self.phrases_], dtype=np.int64)
        self.assignments_ = relabel[state.assign]
        self.steps_t_ = data.t.copy()
        self.mu0_ = mu0

    # ------------------------------------------------------------------ inference
    def concept_log_posterior(self, data: StepArrays, use: Sequence[str] = MODALITIES) -> np.ndarray:
        """(N, K) log p(C_t = k | whatever of position, objects, words the steps carry and ``use`` names)."""
        from scipy.special import logsumexp

        self._check_fitted()
        log_p = np.broadcast_to(np.log(self.weights_), (data.n, len(self.weights_))).copy()
        if "position" in use and "position" in self.modalities:
            work = gibbs.Data(position=data.position, missing=~data.has_heading, objects=None, words=None)
            log_p += gibbs.position_log_density(work, self.means_, self.covariances_)
        if "objects" in use and "objects" in self.modalities and data.objects.shape[1]:
            log_p += self._object_counts(data) @ np.log(self.object_probs_).T
        if "words" in use and "words" in self.modalities and data.words.shape[1]:
            log_p += data.words @ np.log(self.word_probs_).T
        return log_p - logsumexp(log_p, axis=1, keepdims=True)

    def predict(self, data: StepArrays, use: Sequence[str] = MODALITIES) -> np.ndarray:
        """Each step's most probable concept (index into the learned concepts)."""
        return self.concept_log_posterior(data, use).argmax(axis=1)

    def phrase_log_likelihood(self) -> np.ndarray:
        """(P, K) log p(phrase | eta_k): each known utterance as a bag of its tokens."""
        index = {w: i for i, w in enumerate(self.vocabulary_)}
        log_eta = np.log(self.word_probs_)
        return np.array([[sum(log_eta[k, index[w]] for w in p.split()) for k in range(len(self.weights_))]
                         for p in self.phrases_]).reshape(len(self.phrases_), len(self.weights_))  # fmt: skip

    def phrase_posterior(self, concept_log_post: np.ndarray) -> np.ndarray:
        """(N, P) p(phrase | query) for queries given as (N, K) log p(C | query).

        Eq. 16 with the whole utterance as the unit: p(phrase | q) ∝ p(phrase) sum_k p(k | phrase)
        p(q | k), p(k | phrase) ∝ pi_k p(phrase | eta_k), p(q | k) ∝ p(k | q) / pi_k. Scoring the bag
        p(phrase | eta_k) directly, as eq. 16 reads, would favour the shortest names.
        """
        from scipy.special import logsumexp

        if not self.phrases_:
            raise InputError("the model has no place words: none of its training steps had `words`")
        by_phrase = self.phrase_log_likelihood() + np.log(self.weights_)
        by_phrase -= logsumexp(by_phrase, axis=1, keepdims=True)  # log p(k | phrase)
        prior = np.log(self.phrase_counts_ / self.phrase_counts_.sum())
        scores = logsumexp(by_phrase[None] + (concept_log_post - np.log(self.weights_))[:, None, :], axis=2)
        scores += prior
        return np.exp(scores - logsumexp(scores, axis=1, keepdims=True))

    def phrases_by_concept(self) -> np.ndarray:
        """(K, P) p(phrase | concept k), inverted as in :meth:`phrase_posterior` (no length bias)."""
        with np.errstate(divide="ignore"):
            return self.phrase_posterior(np.log(np.eye(len(self.weights_))))

    def token_distribution(self, concept_log_post: np.ndarray) -> np.ndarray:
        """(N, V) eq. 16 per token: p(w | q) = sum_k eta_k[w] p(k | q)."""
        return np.exp(concept_log_post) @ self.word_probs_

    def word_bag(self, text: str) -> tuple[np.ndarray, list[str]]:
        """Counts of ``text``'s place words over the vocabulary, and the tokens left out: those never heard
        and those that point to no concept (said about as often everywhere, e.g. "the", "ここ").

        No place word left is a :class:`JobFailed` (exit 1) with a did-you-mean, never a confident answer
        drawn from the prior."""
        import difflib

        from sceneman_cli.errors import JobFailed

        if not self.vocabulary_:
            raise InputError("the model has no place words: none of its training steps had `words`")
        index = {w: i for i, w in enumerate(self.vocabulary_)}
        informative = self.informative_tokens()
        bag, left_out = np.zeros(len(self.vocabulary_)), []
        for token in tokens(text):
            if token in index and informative[index[token]]:
                bag[index[token]] += 1
            else:
                left_out.append(token)
        if not bag.any():
            close = difflib.get_close_matches(phrase_key(text), self.phrases_, n=3, cutoff=0.4)
            hint = f"did you mean: {', '.join(close)}?" if close else f"known: {', '.join(self.phrases_[:8])}"
            raise JobFailed(f"no known place word in {text!r}; {hint}")
        return bag, left_out

    def informative_tokens(self, min_ratio: float = 2.0) -> np.ndarray:
        """(V,) bool: the tokens that some concept says at least ``min_ratio`` times as often as the
        concepts do on average, max_k p(w | k) / mean_j p(w | j) >= min_ratio (the plain mean: the stick
        weights favour the first concepts whatever their counts). With one concept every token counts."""
        if len(self.weights_) == 1:
            return np.ones(len(self.vocabulary_), dtype=bool)
        return (self.word_probs_ / self.word_probs_.mean(axis=0)).max(axis=0) >= min_ratio

    def concepts_given_words(self, text: str) -> tuple[np.ndarray, list[str]]:
        """p(k | words) ∝ pi_k prod_w eta_k[w] over the place words (:meth:`word_bag`); the tokens left out
        are returned."""
        from scipy.special import logsumexp

        bag, left_out = self.word_bag(text)
        log_p = np.log(self.weights_) + np.log(self.word_probs_) @ bag
        return np.exp(log_p - logsumexp(log_p)), left_out

    def label_index(self, label: str) -> int:
        try:
            return self.labels_.index(label)
        except ValueError:
            close = [k for k in self.labels_ if label.casefold() in k.casefold()][:8]
            hint = f"; similar: {', '.join(close)}" if close else f"; {len(self.labels_)} labels are known"
            raise InputError(f"unknown object label {label!r}{hint}") from None

    def concepts_given_object(self, label: str) -> np.ndarray:
        """p(k | object seen) ∝ pi_k phi_k[object]."""
        from scipy.special import softmax

        # in log space: the product of two small probabilities may underflow to 0 for every concept
        return softmax(np.log(self.weights_) + np.log(self.object_probs_[:, self.label_index(label)]))

    def objects_given_concepts(self, concept_probs: np.ndarray) -> np.ndarray:
        """Eq. 17: p(o | ...) = sum_k phi_k[o] p(k | ...)."""
        return concept_probs @ self.object_probs_

    # ------------------------------------------------------------------ model file
    def metadata(self) -> dict:
        return {
            "format": MODEL_FORMAT,
            "version": MODEL_VERSION,
            "hyperparameters": {
                "n_concepts": self.n_concepts, "alpha": self.alpha, "beta": self.beta, "gamma": self.gamma,
                "kappa0": self.kappa0, "nu0": self.nu0, "psi0": self.psi0,
                "mu0": None if self.mu0 is None else [float(v) for v in self.mu0], "n_iter": self.n_iter,
                "depth_weighting": self.depth_weighting, "depth_horizon": self.depth_horizon,
                "depth_damping": self.depth_damping, "object_weight": self.object_weight,
                "max_bag_weight": self.max_bag_weight,
                "modalities": list(self.modalities), "init": self.init, "word_model": self.word_model,
                "place_spread": self.place_spread, "heading_spread": self.heading_spread,
                "n_chains": self.n_chains, "split_merge": self.split_merge,
                "random_state": self.random_state,
            },
            "labels": self.labels_,
            "vocabulary": self.vocabulary_,
            "phrases": self.phrases_,
        }  # fmt: skip

    def save(self, path: str | Path, provenance: dict | None = None) -> None:
        """Write an npz of plain arrays (metadata as a JSON string inside); loads without pickle."""
        import io

        from sceneman_cli.fileio import write_atomic_bytes

        self._check_fitted()
        meta = {**self.metadata(), "provenance": provenance or {}}
        buffer = io.BytesIO()
        np.savez_compressed(
            buffer,
            metadata=np.array(json.dumps(meta)),
            **{key: getattr(self, key + "_") for key in ARRAYS},
        )
        write_atomic_bytes(path, buffer.getvalue())


def load_model(path: str | Path) -> SpatialConcepts:
    """Read a model written by :meth:`SpatialConcepts.save`; a clear error for anything else.

    Every array's .npy header is checked (type, size) before the array is read, and its values after."""
    from sceneman_cli.fileio import parse_json, regular_file

    source = str(path)
    if Path(path).is_dir():
        raise InputError(f"{source}: is a directory, expected a model file (.npz from `concepts fit`)")
    if not Path(path).exists():
        raise InputError(f"{source}: model file not found")
    arrays = _read_arrays(regular_file(path), source)
    meta = parse_json(str(arrays.pop("metadata")), f"{source}: metadata")
    if not isinstance(meta, dict) or meta.get("format") != MODEL_FORMAT:
        raise InputError(f"{source}: not a sceneman concepts model (.npz from `concepts fit`)")
    if meta.get("version") != MODEL_VERSION:
        raise InputError(
            f"{source}: model version {_shown(meta.get('version'))} is not supported "
            f"(expected {MODEL_VERSION})"
        )
    try:
        # Files written before bags were capped counted every detection.
        model = SpatialConcepts(**{"max_bag_weight": 0.0, **meta["hyperparameters"]})
        labels, vocabulary, phrases = meta["labels"], meta["vocabulary"], meta["phrases"]
    except (TypeError, KeyError) as exc:
        raise InputError(f"{source}: model metadata is incomplete or unknown ({exc})") from None
    try:
        model.check_params()
    except InputError as exc:
        raise InputError(f"{source}: model hyperparameters: {'; '.join(exc.problems)}") from None
    for key in ARRAYS:
        if key not in arrays:
            raise InputError(f"{source}: model is missing the array {key!r}")
        setattr(model, key + "_", arrays[key])
    model.labels_, model.vocabulary_, model.phrases_ = labels, vocabulary, phrases
    provenance = meta.get("provenance", {})
    model.provenance_ = provenance if isinstance(provenance, dict) else {}
    _check_shapes(model, source)
    _check_values(model, source)
    return model


def _shown(value) -> str:
    """A value from a file, cut short for a one-line message."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


_FLOAT_ARRAYS = ("weights", "means", "covariances", "object_probs", "word_probs", "object_totals",
                 "word_totals", "log_joint", "mu0")  # fmt: skip
_NPY_MAGIC = b"\x93NUMPY"


def _read_arrays(path: Path, source: str) -> dict[str, np.ndarray]:
    """The model's arrays by name, each member's .npy header checked before its data is read."""
    import zipfile
    import zlib

    not_a_model = f"{source}: not a sceneman concepts model (.npz from `concepts fit`)"
    with open(path, "rb") as handle:
        if handle.read(len(_NPY_MAGIC)) == _NPY_MAGIC:
            raise InputError(f"{not_a_model}: it holds a single array")
    member = None
    try:
        with zipfile.ZipFile(path) as archive:
            wanted, total = {}, 0
            for info in archive.infolist():
                member = info.filename
                key = member.removesuffix(".npy")
                if not member.endswith(".npy"):
                    raise InputError(f"{source}: member {member!r} is not a .npy array: a damaged model")
                if key not in (*ARRAYS, "metadata"):
                    continue  # not ours: never read
                with archive.open(info) as stream:
                    shape, dtype = _npy_header(stream, source, key)
                total += math.prod(shape)
                if total > MAX_MODEL_ELEMENTS:
                    raise InputError(
                        f"{source}: array {key!r} declares shape {shape}, more than the cap of "
                        f"{MAX_MODEL_ELEMENTS:,} numbers in a model: a damaged model"
                    )
                _check_dtype(key, shape, dtype, source)
                wanted[key] = info
            if "metadata" not in wanted:
                raise InputError(f"{not_a_model}: it has no metadata")
            arrays = {}
            for key, info in wanted.items():
                member = info.filename
                with archive.open(info) as stream:
                    arrays[key] = np.lib.format.read_array(stream, allow_pickle=False)
    except InputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile):
        raise InputError(f"{not_a_model}: it is empty, truncated or of another format") from None
    except (OSError, EOFError, ValueError, zlib.error, NotImplementedError, RuntimeError) as exc:
        where = f"array {member.removesuffix('.npy')!r}" if member else "the archive"
        raise InputError(f"{not_a_model}: {where} cannot be read ({exc})") from None
    return {k: (v.astype(float) if k in _FLOAT_ARRAYS else v) for k, v in arrays.items()}


def _npy_header(stream, source: str, key: str) -> tuple[tuple[int, ...], np.dtype]:
    fmt = np.lib.format
    try:
        version = fmt.read_magic(stream)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, _, dtype = fmt.read_array_header_2_0(stream)
        else:
            raise ValueError(f".npy format version {version} is not one numpy writes for plain arrays")
    except ValueError as exc:
        raise InputError(
            f"{source}: array {key!r} is not a readable .npy array ({exc}): a damaged model"
        ) from None
    return tuple(int(n) for n in shape), dtype


def _check_dtype(key: str, shape: tuple[int, ...], dtype: np.dtype, source: str) -> None:
    if dtype.hasobject:
        raise InputError(
            f"{source}: not a sceneman concepts model (.npz from `concepts fit`): it holds pickled objects"
        )
    if key == "metadata":
        ok, expected = dtype.kind == "U" and shape == (), "one text"
    elif key in _FLOAT_ARRAYS:
        ok, expected = dtype.kind in "fiu", "numbers"
    else:
        ok, expected = dtype.kind in "iu", "integers"
    if not ok:
        raise InputError(
            f"{source}: array {key!r} holds {dtype} {shape}, expected {expected}: a damaged model"
        )


def _check_shapes(model: SpatialConcepts, source: str) -> None:
    """Refuse a model whose arrays do not fit together (a damaged or hand-edited file)."""
    lists = (model.labels_, model.vocabulary_, model.phrases_)
    if not all(isinstance(v, list) and all(isinstance(item, str) for item in v) for v in lists):
        raise InputError(f"{source}: model metadata is incomplete or unknown (labels, vocabulary, phrases)")
    for key in ("weights", "assignments", "log_joint"):
        if getattr(model, key + "_").ndim != 1:
            shape = np.shape(getattr(model, key + "_"))
            raise InputError(f"{source}: array {key!r} has shape {shape}, expected one row: a damaged model")
    k, steps = len(model.weights_), len(model.assignments_)
    if k == 0:
        raise InputError(f"{source}: array 'weights' holds no concept: a damaged model")
    expected = {
        "means": (k, 4),
        "covariances": (k, 4, 4),
        "object_probs": (k, len(model.labels_)),
        "word_probs": (k, len(model.vocabulary_)),
        "counts": (k,),
        "concept_ids": (k,),
        "object_totals": (k,),
        "word_totals": (k,),
        "phrase_counts": (len(model.phrases_),),
        "steps_t": (steps,),
        "mu0": (4,),
    }
    for key, shape in expected.items():
        actual = np.shape(getattr(model, key + "_"))
        if actual != shape:
            raise InputError(f"{source}: array {key!r} has shape {actual}, expected {shape}: a damaged model")


DAMAGED = ": a damaged model"


def _check_values(model: SpatialConcepts, source: str, cause: str = DAMAGED) -> None:
    """Refuse values no fit produces: they would make a query's answer NaN, or divide by zero.

    ``cause`` ends each message (a damaged file, or the advice to a fit that produced such values)."""
    with np.errstate(all="ignore"):  # a damaged value may overflow a sum; the comparisons still refuse it
        _check_value_ranges(model, source, cause)


def _check_value_ranges(model: SpatialConcepts, source: str, cause: str) -> None:
    def damaged(key: str, what: str) -> InputError:
        return InputError(f"{source}: array {key!r} {what}{cause}")

    for key in _FLOAT_ARRAYS:
        if not np.all(np.isfinite(getattr(model, key + "_"))):
            raise damaged(key, "has non-finite values")
    if not (np.all(model.weights_ > 0) and abs(model.weights_.sum() - 1) < 1e-6):
        raise damaged("weights", "must be positive mixture weights that sum to 1")
    for key in ("object_probs", "word_probs"):
        probs = getattr(model, key + "_")
        if probs.shape[1] and not (np.all(probs > 0) and np.allclose(probs.sum(axis=1), 1, atol=1e-6)):
            raise damaged(key, "must hold positive probabilities, each row summing to 1")
    if np.abs(model.means_).max() > MAX_COORDINATE or np.abs(model.mu0_).max() > MAX_COORDINATE:
        raise damaged("means", f"must lie within ±{MAX_COORDINATE:g} m")
    covariances = model.covariances_
    if np.abs(covariances).max() > MAX_VARIANCE:
        raise damaged("covariances", f"must hold variances of at most {MAX_VARIANCE:g}")
    if not np.allclose(covariances, np.swapaxes(covariances, 1, 2), rtol=1e-9, atol=0):
        raise damaged("covariances", "must be symmetric matrices")
    spreads = np.linalg.eigvalsh(covariances)
    if not (spreads.min() >= MIN_VARIANCE and spreads.max() <= MAX_VARIANCE):
        bounds = f"from {MIN_VARIANCE:g} to {MAX_VARIANCE:g} (got {spreads.min():g} to {spreads.max():g})"
        raise damaged("covariances", f"must be positive definite with variances {bounds}")
    for key in ("counts", "phrase_counts"):
        if np.any(getattr(model, key + "_") < 1):
            raise damaged(key, "must be counts >= 1")
    if np.any(model.object_totals_ < 0) or np.any(model.word_totals_ < 0):
        raise damaged("object_totals" if np.any(model.object_totals_ < 0) else "word_totals", "must be >= 0")
    if len(model.assignments_) and not (
        0 <= model.assignments_.min() and model.assignments_.max() < len(model.weights_)
    ):
        raise damaged("assignments", f"must be concept indices from 0 to {len(model.weights_) - 1}")
    known = set(model.vocabulary_)
    unknown = [p for p in model.phrases_ if not set(p.split()) <= known or not p.split()]
    if unknown:
        raise InputError(f"{source}: place name {_shown(unknown[0])} has words outside the model's "
                         f"vocabulary{cause}")  # fmt: skip
