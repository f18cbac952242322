"""One blocked Gibbs sweep of the spatial-concept model (eq. 12-15), vectorised over all steps.

The sampler works on positions centred on the prior mean mu0 (so the quadratic forms below stay well
conditioned) and on sparse bags of objects and words. A sweep draws, in this order:

1. the parameters given the assignments C: the truncated stick-breaking weights pi, each concept's
   (mu, Sigma) from its normal-inverse-Wishart posterior (eq. 13), phi and eta from their Dirichlet
   posteriors (eq. 14, 15);
2. the assignments given the parameters (eq. 12), with the position term marginalised over the heading
   for steps that have none; then those steps' headings given their concept (data augmentation), so that
   step 1 always sees complete 4-d positions.

With ``n_moves`` > 0 a sweep starts with that many split-merge proposals on the assignments
(:class:`SplitMerge`), the parameters integrated out.

Truncated stick-breaking (GEM(gamma) cut at L): V_l ~ Beta(1 + n_l, gamma + sum_{j>l} n_j) for l < L,
V_L = 1, pi_l = V_l prod_{j<l} (1 - V_j) (Ishwaran & James 2001). This is not a finite Dirichlet(gamma/L):
that prior treats the concepts exchangeably and shrinks the weights differently.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import lgamma, log, log1p, pi

import numpy as np

DIM = 4  # x, y, sin(theta), cos(theta)
HEADING = slice(2, 4)
PLANE = slice(0, 2)
MIN_CHI_SQUARE = 1e-4


@dataclass
class Priors:
    alpha: float  # Dirichlet over objects
    beta: float  # Dirichlet over words
    gamma: float  # stick-breaking concentration
    kappa0: float
    nu0: float
    psi0: np.ndarray  # (4, 4)
    mu0: np.ndarray  # (4,) (zero in the centred frame the sampler uses)
    background: bool = False  # words: a background distribution shared by all concepts, token by token


@dataclass
class Data:
    """What the sampler needs, prepared once: centred positions, bags, and which modality is used."""

    position: np.ndarray  # (N, 4), centred; headings of ``missing`` rows are imputed in place
    missing: np.ndarray  # (N,) bool: no heading observed
    objects: object  # CSR (N, I), scaled by the object weight; None when objects are not used
    words: object  # CSR (N, V); None when words are not used
    use_position: bool = True
    constant: float = 0.0  # multinomial coefficients of the real-valued counts (the same every sweep)

    @property
    def n(self) -> int:
        return len(self.position)


@dataclass
class State:
    assign: np.ndarray  # (N,) int
    log_sticks: np.ndarray  # (L,) log V_l
    log_pi: np.ndarray  # (L,)
    mean: np.ndarray  # (L, 4)
    cov: np.ndarray  # (L, 4, 4)
    log_phi: np.ndarray  # (L, I)
    log_eta: np.ndarray  # (L, V)
    # the background variant: log eta_0 (V,), log (lambda, 1 - lambda), and the tokens that the concepts
    # (not the background) said, a CSR (N, V) with the pattern of the words
    log_eta0: np.ndarray | None = None
    log_share: np.ndarray | None = None
    concept_words: object = None


def multinomial_constant(bags) -> float:
    """sum_t log(n_t! / prod_i o_ti!) with Gamma functions, defined for real-valued (weighted) counts."""
    from scipy.special import gammaln

    if bags is None or bags.nnz == 0:
        return 0.0
    totals = np.asarray(bags.sum(axis=1)).ravel()
    return float(gammaln(totals + 1).sum() - gammaln(bags.data + 1).sum())


def one_hot(assign: np.ndarray, n_concepts: int):
    import scipy.sparse as sp

    n = len(assign)
    return sp.csr_matrix((np.ones(n), (assign, np.arange(n))), shape=(n_concepts, n))


def log_dirichlet_sample(rng: np.random.Generator, shape_params: np.ndarray) -> np.ndarray:
    """Rows of log Dirichlet(shape_params) draws, computed in log space.

    Row-wise shapes need Gamma draws (numpy's dirichlet takes one shape vector); Gamma(a) underflows to 0
    for small a (half the draws at a = 0.001), and log 0 = -inf would forbid that label forever, so
    Gamma(a) is drawn as Gamma(a + 1) * U^(1/a), whose logarithm is always finite.
    """
    from scipy.special import logsumexp

    log_gamma = (
        np.log(rng.standard_gamma(shape_params + 1.0)) + np.log(rng.random(shape_params.shape)) / shape_params
    )
    return log_gamma - logsumexp(log_gamma, axis=-1, keepdims=True)


def sample_sticks(
    rng: np.random.Generator, counts: np.ndarray, gamma: float
) -> tuple[np.ndarray, np.ndarray]:
    """Log stick proportions and log weights from the truncated stick-breaking posterior."""
    tail = counts[::-1].cumsum()[::-1] - counts  # sum_{j>l} n_j
    sticks = rng.beta(1.0 + counts, gamma + tail)
    sticks[-1] = 1.0
    sticks = np.clip(sticks, 1e-300, 1.0)
    log_sticks = np.log(sticks)
    log_rest = np.log1p(-np.minimum(sticks[:-1], 1.0 - 1e-16))
    log_pi = log_sticks + np.concatenate([[0.0], np.cumsum(log_rest)])
    return log_sticks, log_pi


def niw_posterior(stats_n, stats_x, stats_xx, priors: Priors):
    """(kappa_n, nu_n, mu_n, psi_n) for every concept from counts, sums and sums of outer products."""
    kappa_n = priors.kappa0 + stats_n
    nu_n = priors.nu0 + stats_n
    mu_n = (priors.kappa0 * priors.mu0 + stats_x) / kappa_n[:, None]
    psi_n = (
        priors.psi0
        + stats_xx
        + priors.kappa0 * np.outer(priors.mu0, priors.mu0)
        - kappa_n[:, None, None] * np.einsum("li,lj->lij", mu_n, mu_n)
    )
    return kappa_n, nu_n, mu_n, (psi_n + np.swapaxes(psi_n, 1, 2)) / 2


def inverse_wishart_point(psi: np.ndarray, nu) -> np.ndarray:
    """A point estimate of Sigma ~ IW(psi, nu): its mean psi / (nu - 5) for nu >= 6 (always, from the
    default nu0 = 15); below, where the mean is undefined (nu <= 5) or blown up by the tail, psi / 1, the
    value the mean reaches at nu = 6 (nu0 may be anywhere above 3, where the distribution is proper)."""
    scale = np.maximum(np.asarray(nu, dtype=float) - DIM - 1, 1.0)
    return psi / (scale[..., None, None] if scale.ndim else scale)


def sample_inverse_wishart(rng: np.random.Generator, psi: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Batched draws Sigma_l ~ IW(psi_l, nu_l) by Bartlett's decomposition of W = Sigma^-1 ~ W(psi^-1, nu)."""
    n_batch, p, _ = psi.shape
    chol = np.linalg.cholesky(np.linalg.inv(psi))
    bartlett = np.zeros((n_batch, p, p))
    rows, cols = np.tril_indices(p, -1)
    bartlett[:, rows, cols] = rng.standard_normal((n_batch, len(rows)))
    diag = np.arange(p)
    # A chi-square of nearly 0 degrees of freedom (nu0 a hair above 3) is all but 0, which would make W
    # singular and Sigma too ill-conditioned to factor. The draws are floored at MIN_CHI_SQUARE: a direction
    # of Sigma then has at most 10^4 times the variance psi gives it (a concept that wide holds no step);
    # with the default nu0 = 15 a draw that small never happens (p < 1e-20).
    chi2 = rng.chisquare(nu[:, None] - diag[None, :])
    bartlett[:, diag, diag] = np.sqrt(np.maximum(chi2, MIN_CHI_SQUARE))
    factor = chol @ bartlett
    cov = np.linalg.inv(factor @ np.swapaxes(factor, 1, 2))
    return (cov + np.swapaxes(cov, 1, 2)) / 2


def outer_features(x: np.ndarray) -> np.ndarray:
    """Rows vec(x x^T), so that x^T P x = outer_features(x) @ vec(P)."""
    return np.einsum("ni,nj->nij", x, x).reshape(len(x), -1)


def gaussian_log_density(x: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """(N, L) log N(x_n | mean_l, cov_l), as matrix products over the quadratic form's terms."""
    d = x.shape[1]
    chol = np.linalg.cholesky(cov)
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
    precision = np.linalg.inv(cov)
    p_mean = np.einsum("lij,lj->li", precision, mean)
    # one product over [vec(x x^T), x, 1] gives x^T P x - 2 x^T P mu + mu^T P mu + log|Sigma| + d log 2 pi
    features = np.hstack([outer_features(x), x, np.ones((len(x), 1))])
    coefficients = np.vstack([
        precision.reshape(len(mean), -1).T,
        -2.0 * p_mean.T,
        (np.einsum("li,li->l", mean, p_mean) + log_det + d * np.log(2 * np.pi))[None],
    ])  # fmt: skip
    out = features @ coefficients
    out *= -0.5
    return out


def position_log_density(data: Data, mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """(N, L) position term; steps without a heading use the (x, y) marginal."""
    if not data.missing.any():
        return gaussian_log_density(data.position, mean, cov)
    marginal = gaussian_log_density(data.position[:, PLANE], mean[:, PLANE], cov[:, PLANE, PLANE])
    if data.missing.all():
        return marginal
    full = gaussian_log_density(data.position, mean, cov)
    return np.where(data.missing[:, None], marginal, full)


def impute_headings(rng: np.random.Generator, data: Data, state: State) -> None:
    """Draw (sin, cos) | (x, y), C for steps without a heading, from each concept's conditional Gaussian."""
    rows = np.flatnonzero(data.missing)
    if len(rows) == 0:
        return
    c = state.assign[rows]
    # From the blocks of Sigma's Cholesky factor [[L11, 0], [L21, L22]] (plane, heading): the gain
    # Sigma_hp Sigma_pp^-1 = L21 L11^-1 and the conditional covariance's factor is L22 itself. Forming
    # Sigma_hh - gain Sigma_ph instead loses its positive definiteness to rounding when Sigma is ill
    # conditioned (an empty concept's draw with nu0 near 3).
    chol = np.linalg.cholesky(state.cov)
    gain = chol[:, HEADING, PLANE] @ np.linalg.inv(chol[:, PLANE, PLANE])  # (L, 2, 2)
    cond_chol = chol[:, HEADING, HEADING]
    offset = data.position[rows][:, PLANE] - state.mean[c][:, PLANE]
    mean = state.mean[c][:, HEADING] + np.einsum("nij,nj->ni", gain[c], offset)
    data.position[rows, HEADING] = mean + np.einsum(
        "nij,nj->ni", cond_chol[c], rng.standard_normal((len(rows), 2))
    )


def sample_categorical(rng: np.random.Generator, log_p: np.ndarray) -> np.ndarray:
    """One draw per row of an (N, L) matrix of unnormalised log probabilities (inverse CDF)."""
    cdf = log_p - log_p.max(axis=1, keepdims=True)
    np.exp(cdf, out=cdf)
    np.cumsum(cdf, axis=1, out=cdf)
    u = rng.random(len(cdf)) * cdf[:, -1]
    return np.minimum((cdf < u[:, None]).sum(axis=1), cdf.shape[1] - 1)


def sample_parameters(rng: np.random.Generator, data: Data, state: State, priors: Priors) -> None:
    """Step 1 of a sweep: every parameter given the assignments (eq. 13-15 and the sticks)."""
    n_concepts = len(state.log_pi)
    counts = np.bincount(state.assign, minlength=n_concepts).astype(float)
    state.log_sticks, state.log_pi = sample_sticks(rng, counts, priors.gamma)
    members = one_hot(state.assign, n_concepts)
    if data.use_position:
        stats_x = members @ data.position
        stats_xx = (members @ outer_features(data.position)).reshape(n_concepts, DIM, DIM)
        kappa_n, nu_n, mu_n, psi_n = niw_posterior(counts, stats_x, stats_xx, priors)
        state.cov = sample_inverse_wishart(rng, psi_n, nu_n)
        chol = np.linalg.cholesky(state.cov)
        noise = np.einsum("lij,lj->li", chol, rng.standard_normal((n_concepts, DIM)))
        state.mean = mu_n + noise / np.sqrt(kappa_n)[:, None]
    if data.objects is not None:
        state.log_phi = log_dirichlet_sample(rng, priors.alpha + (members @ data.objects).toarray())
    if data.words is not None and priors.background:
        said = data.words * 0.5 if state.concept_words is None else state.concept_words  # start half and half
        by_background = np.asarray((data.words - said).sum(axis=0)).ravel()
        state.log_eta = log_dirichlet_sample(rng, priors.beta + (members @ said).toarray())
        state.log_eta0 = log_dirichlet_sample(rng, priors.beta + by_background[None])[0]
        n_background = by_background.sum()
        share = rng.beta(1.0 + n_background, 1.0 + said.sum())
        state.log_share = np.log(np.clip([share, 1.0 - share], 1e-300, 1.0))
    elif data.words is not None:
        state.log_eta = log_dirichlet_sample(rng, priors.beta + (members @ data.words).toarray())


def background_word_terms(words, log_eta: np.ndarray, log_eta0: np.ndarray, log_share: np.ndarray):
    """Per nonzero (step, token) of ``words``: (nnz, L) log p(token | concept l), each token said by the
    background (probability lambda) or by the concept; and the background's own log term (nnz,)."""
    by_background = log_share[0] + log_eta0[words.indices]
    by_concept = log_share[1] + log_eta[:, words.indices].T
    return np.logaddexp(by_background[:, None], by_concept), by_background


def background_word_log_likelihood(words, log_eta, log_eta0, log_share) -> np.ndarray:
    """(N, L) sum over a step's tokens of log p(token | concept), the switch summed out."""
    import scipy.sparse as sp

    mixed, _ = background_word_terms(words, log_eta, log_eta0, log_share)
    rows = np.repeat(np.arange(words.shape[0]), np.diff(words.indptr))
    weights = sp.csr_matrix((words.data, (rows, np.arange(words.nnz))), shape=(words.shape[0], words.nnz))
    return np.asarray(weights @ mixed)


def sample_switches(rng: np.random.Generator, data: Data, state: State) -> None:
    """Which of each step's tokens its concept said (the rest the background), given the assignments."""
    words = data.words
    mixed, by_background = background_word_terms(words, state.log_eta, state.log_eta0, state.log_share)
    rows = np.repeat(np.arange(words.shape[0]), np.diff(words.indptr))
    p_concept = 1.0 - np.exp(by_background - mixed[np.arange(words.nnz), state.assign[rows]])
    said = words.copy()
    said.data = rng.binomial(np.rint(words.data).astype(np.int64), np.clip(p_concept, 0.0, 1.0)).astype(float)
    state.concept_words = said


def assignment_log_probs(data: Data, state: State) -> np.ndarray:
    """(N, L) unnormalised log p(C_t = l | everything else) (eq. 12)."""
    if data.use_position:
        log_p = position_log_density(data, state.mean, state.cov)
        log_p += state.log_pi
    else:
        log_p = np.broadcast_to(state.log_pi, (data.n, len(state.log_pi))).copy()
    if data.objects is not None:
        log_p += data.objects @ state.log_phi.T
    if data.words is not None and state.log_eta0 is not None:
        log_p += background_word_log_likelihood(data.words, state.log_eta, state.log_eta0, state.log_share)
    elif data.words is not None:
        log_p += data.words @ state.log_eta.T
    return log_p


def sweep(
    rng: np.random.Generator,
    data: Data,
    state: State,
    priors: Priors,
    moves: SplitMerge | None = None,
    n_moves: int = 0,
) -> float:
    """One blocked Gibbs sweep, after ``n_moves`` split-merge proposals (from the second sweep on, when
    the headings and token switches have been drawn); returns the log joint density of the new state."""
    drawn = data.words is None or not priors.background or state.concept_words is not None
    if moves is not None and n_moves and drawn:
        if priors.background and data.words is not None:
            moves.words = state.concept_words
        for _ in range(n_moves):
            moves.move(rng, state.assign, priors.gamma)
    sample_parameters(rng, data, state, priors)
    log_p = assignment_log_probs(data, state)
    state.assign = sample_categorical(rng, log_p)
    chosen = log_p[np.arange(data.n), state.assign]
    if data.use_position:
        impute_headings(rng, data, state)
    if data.words is not None and priors.background:
        sample_switches(rng, data, state)
    return log_joint(data, state, priors, chosen)


def log_joint(data: Data, state: State, priors: Priors, chosen: np.ndarray) -> float:
    """log p(data, C, V, mu, Sigma, phi, eta); ``chosen`` holds each step's log pi + likelihood terms."""
    from scipy.special import gammaln, multigammaln

    # sticks: Beta(1, gamma) for the L - 1 free ones
    log_rest = np.log1p(-np.minimum(np.exp(state.log_sticks[:-1]), 1.0 - 1e-16))
    total = float(chosen.sum()) + data.constant
    total += len(log_rest) * np.log(priors.gamma) + (priors.gamma - 1.0) * float(log_rest.sum())
    if data.use_position:
        n_concepts = len(state.mean)
        total += float(gaussian_log_density(priors.mu0[None], state.mean, state.cov / priors.kappa0).sum())
        _, log_det_psi0 = np.linalg.slogdet(priors.psi0)
        _, log_det = np.linalg.slogdet(state.cov)
        trace = np.einsum("ij,lji->l", priors.psi0, np.linalg.inv(state.cov))
        nu, p = priors.nu0, DIM
        total += n_concepts * (nu / 2 * log_det_psi0 - nu * p / 2 * np.log(2) - multigammaln(nu / 2, p))
        total += float((-(nu + p + 1) / 2 * log_det - trace / 2).sum())
    background = None if state.log_eta0 is None else state.log_eta0[None]
    for log_probs, conc in (
        (state.log_phi, priors.alpha),
        (state.log_eta, priors.beta),
        (background, priors.beta),
    ):
        if log_probs is None or log_probs.shape[1] == 0:
            continue
        k = log_probs.shape[1]
        total += float((gammaln(conc * k) - k * gammaln(conc) + (conc - 1.0) * log_probs.sum(axis=1)).sum())
    return total


# ------------------------------------------------------------------ split-merge moves
# Sequentially allocated merge-split moves (Dahl 2003, after Jain & Neal 2004): Metropolis-Hastings on the
# assignments with every parameter integrated out (NIW for positions, Dirichlet-multinomial for objects and
# the words the concepts said), so that a place that blocked Gibbs split in two (or two places it merged)
# can be joined (or parted) in one move rather than step by step through states of low probability. The
# parameters are then drawn from their posterior given the new assignments (the next sweep's step 1), so
# the chain keeps the model's posterior. The headings and the token switches stay as last drawn.


class _Group:
    """A growing group of steps under the collapsed priors: the NIW posterior (kappa, nu, mean, psi with
    its inverse and log determinant, updated by rank one as steps join) and the object and word counts."""

    def __init__(self, priors: Priors, n_objects: int | None, n_words: int | None):
        self.n, self.kappa, self.nu = 0, priors.kappa0, priors.nu0
        self.mean = np.zeros(DIM)
        self.psi_inv = np.linalg.inv(priors.psi0)
        self.log_det = float(np.linalg.slogdet(priors.psi0)[1])
        self.objects = None if n_objects is None else np.zeros(n_objects)
        self.words = None if n_words is None else np.zeros(n_words)


class SplitMerge:
    """The split-merge moves of one chain (the partners of every step are found once).

    A move picks a step i uniformly and a partner j uniformly among i's ``neighbours`` nearest steps in
    (x, y) (a choice that depends on the data only, so it cancels in the acceptance ratio): pieces of one
    place lie side by side, and two random steps of a large map would almost never share a place.
    """

    def __init__(self, data: Data, priors: Priors, n_labels: int, neighbours: int = 30):
        from scipy.spatial import cKDTree

        self.data, self.priors, self.n_labels = data, priors, n_labels
        self.objects = data.objects
        self.words = data.words  # set to the concepts' own tokens before each move with background words
        k = int(min(data.n - 1, neighbours))
        self.partners = cKDTree(data.position[:, PLANE]).query(data.position[:, PLANE], k=k + 1)[1][:, 1:]

    def _new_group(self) -> _Group:
        size = lambda bags: None if bags is None else bags.shape[1]  # noqa: E731
        return _Group(self.priors, size(self.objects), size(self.words))

    def predictive(self, g: _Group, row: int) -> float:
        """log p(step row | the group's steps), the parameters integrated out (multinomial coefficients
        left out: they do not depend on the grouping). The position term is the NIW's Student-t:
        log ML(S + x) - log ML(S) with |psi'| = |psi| (1 + c d^T psi^-1 d), c = kappa / (kappa + 1)."""
        total = 0.0
        if self.data.use_position:
            offset = self.data.position[row] - g.mean
            c = g.kappa / (g.kappa + 1.0)
            q = float(offset @ g.psi_inv @ offset)
            total += (lgamma((g.nu + 1) / 2) - lgamma((g.nu + 1 - DIM) / 2) - DIM / 2 * log(pi)
                      - g.log_det / 2 - (g.nu + 1) / 2 * log1p(c * q) + DIM / 2 * log(c))  # fmt: skip
        for counts, bags, conc in ((g.objects, self.objects, self.priors.alpha),
                                   (g.words, self.words, self.priors.beta)):  # fmt: skip
            if counts is not None:
                total += _dirichlet_predictive(counts, bags, row, conc)
        return total

    def add(self, g: _Group, row: int) -> None:
        if self.data.use_position:
            x = self.data.position[row]
            offset = x - g.mean
            c = g.kappa / (g.kappa + 1.0)
            u = g.psi_inv @ offset
            q = float(offset @ u)
            g.psi_inv = g.psi_inv - np.outer(u, u) * (c / (1.0 + c * q))  # Sherman-Morrison
            g.log_det += log1p(c * q)
            g.mean = (g.kappa * g.mean + x) / (g.kappa + 1.0)
            g.kappa += 1.0
            g.nu += 1.0
        g.n += 1
        for counts, bags in ((g.objects, self.objects), (g.words, self.words)):
            if counts is not None:
                start, end = bags.indptr[row], bags.indptr[row + 1]
                counts[bags.indices[start:end]] += bags.data[start:end]

    def allocate(self, rng, i: int, j: int, rest: np.ndarray, forced: np.ndarray | None = None):
        """Sequential allocation of ``rest`` (in the order given) to i's group or j's, each step by the
        groups' sizes times their predictive densities. Returns the two groups' log marginal likelihoods
        (the sums of their steps' predictive terms), the log probability of the allocation and each
        step's side (True: j's); ``forced`` sides are not drawn but scored (the reverse of a merge)."""
        groups, log_ml = [self._new_group(), self._new_group()], [0.0, 0.0]
        for side, row in ((0, i), (1, j)):
            log_ml[side] += self.predictive(groups[side], row)
            self.add(groups[side], row)
        log_q, sides = 0.0, np.zeros(len(rest), dtype=bool)
        for position, row in enumerate(rest):
            terms = [self.predictive(g, row) for g in groups]
            score = [np.log(groups[s].n) + terms[s] for s in (0, 1)]
            log_p = np.array(score) - np.logaddexp(*score)
            side = int(forced[position]) if forced is not None else int(rng.random() < np.exp(log_p[1]))
            log_q += log_p[side]
            sides[position] = side
            log_ml[side] += terms[side]
            self.add(groups[side], row)
        return log_ml, log_q, sides

    def log_ml(self, rows: np.ndarray) -> float:
        """The log marginal likelihood of one group of steps (the chain rule over its predictive terms)."""
        group, total = self._new_group(), 0.0
        for row in rows:
            total += self.predictive(group, row)
            self.add(group, row)
        return total

    def move(self, rng: np.random.Generator, assign: np.ndarray, gamma: float) -> bool:
        """One split or merge proposal, accepted by Metropolis-Hastings; ``assign`` changes in place."""
        i = int(rng.integers(self.data.n))
        j = int(self.partners[i, rng.integers(self.partners.shape[1])])
        move = self._split if assign[i] == assign[j] else self._merge
        return move(rng, assign, i, j, gamma)

    def _split(self, rng, assign, i, j, gamma) -> bool:
        counts = np.bincount(assign, minlength=self.n_labels)
        empty = np.flatnonzero(counts == 0)
        if len(empty) == 0:
            return False
        c = assign[i]
        members = np.flatnonzero(assign == c)
        rest = rng.permutation(members[(members != i) & (members != j)])
        log_ml, log_q, sides = self.allocate(rng, i, j, rest)
        new = int(empty[rng.integers(len(empty))])
        proposed = counts.copy()
        proposed[new] = 1 + sides.sum()
        proposed[c] -= proposed[new]
        log_accept = (
            log_partition_prior(proposed, gamma) - log_partition_prior(counts, gamma)
            + log_ml[0] + log_ml[1] - self.log_ml(members) - log_q + np.log(len(empty))
        )  # fmt: skip
        if np.log(rng.random()) < log_accept:
            assign[j] = new
            assign[rest[sides]] = new
            return True
        return False

    def _merge(self, rng, assign, i, j, gamma) -> bool:
        counts = np.bincount(assign, minlength=self.n_labels)
        a, b = assign[i], assign[j]
        members = np.flatnonzero((assign == a) | (assign == b))
        rest = rng.permutation(members[(members != i) & (members != j)])
        log_ml, log_q, _ = self.allocate(rng, i, j, rest, forced=assign[rest] == b)
        proposed = counts.copy()
        proposed[a], proposed[b] = counts[a] + counts[b], 0
        empty_after = int((proposed == 0).sum())
        log_accept = (
            log_partition_prior(proposed, gamma) - log_partition_prior(counts, gamma)
            + self.log_ml(members) - log_ml[0] - log_ml[1] + log_q - np.log(empty_after)
        )  # fmt: skip
        if np.log(rng.random()) < log_accept:
            assign[members] = a
            return True
        return False


def log_partition_prior(counts: np.ndarray, gamma: float) -> float:
    """log p(C) under the truncated stick-breaking prior, the sticks integrated out:
    sum_{l<L} log B(1 + n_l, gamma + sum_{j>l} n_j) - log B(1, gamma)."""
    from scipy.special import betaln

    counts = np.asarray(counts, dtype=float)
    tail = counts[::-1].cumsum()[::-1] - counts
    return float((betaln(1.0 + counts[:-1], gamma + tail[:-1]) - betaln(1.0, gamma)).sum())


def _dirichlet_predictive(counts: np.ndarray, bags, row: int, conc: float) -> float:
    """log p(bag of step row | a group's counts) under Dir(conc) integrated out; counts may be real."""
    from scipy.special import gammaln

    start, end = bags.indptr[row], bags.indptr[row + 1]
    if start == end:
        return 0.0
    index, values = bags.indices[start:end], bags.data[start:end]
    total, prior = float(counts.sum()), conc * len(counts)
    before = counts[index] + conc
    return (lgamma(prior + total) - lgamma(prior + total + float(values.sum()))
            + float((gammaln(before + values) - gammaln(before)).sum()))  # fmt: skip
