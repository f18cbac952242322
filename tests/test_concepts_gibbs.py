import numpy as np
import pytest
import scipy.sparse as sp
import scipy.stats

from sceneman_cli.concepts import gibbs


def test_inverse_wishart_draws_have_scipys_mean():
    rng = np.random.default_rng(0)
    psi = np.array([[0.5, 0.1, 0, 0], [0.1, 0.3, 0, 0], [0, 0, 0.2, 0.05], [0, 0, 0.05, 0.2]])
    draws = gibbs.sample_inverse_wishart(rng, np.broadcast_to(psi, (20000, 4, 4)), np.full(20000, 12.0))
    expected = scipy.stats.invwishart(df=12.0, scale=psi).mean()
    assert np.allclose(draws.mean(axis=0), expected, atol=0.004)
    assert np.all(np.linalg.eigvalsh(draws) > 0)


def test_truncated_stick_breaking_posterior_means():
    rng = np.random.default_rng(1)
    counts = np.array([30.0, 0.0, 10.0, 0.0])
    gamma = 2.0
    draws = np.array([np.exp(gibbs.sample_sticks(rng, counts, gamma)[1]) for _ in range(20000)])
    assert np.allclose(draws.sum(axis=1), 1.0)
    # E[V_l] = (1 + n_l) / (1 + n_l + gamma + sum_{j>l} n_j), independent across l
    tail = np.array([10.0, 10.0, 0.0, 0.0])
    stick = (1 + counts) / (1 + counts + gamma + tail)
    stick[-1] = 1.0
    expected = stick * np.concatenate([[1.0], np.cumprod(1 - stick[:-1])])
    assert np.allclose(draws.mean(axis=0), expected, atol=0.005)


def test_log_dirichlet_draws_are_finite_and_unbiased_for_small_alpha():
    rng = np.random.default_rng(2)
    shape = np.tile(np.array([0.1, 0.1, 0.001, 2.0]), (40000, 1))
    log_p = gibbs.log_dirichlet_sample(rng, shape)
    assert np.all(np.isfinite(log_p))
    assert np.allclose(np.exp(log_p).mean(axis=0), shape[0] / shape[0].sum(), atol=0.005)
    assert (rng.standard_gamma(shape[:, 2]) == 0).mean() > 0.3  # why the log-space path exists


def test_gaussian_log_density_matches_scipy():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(50, 4))
    mean = rng.normal(size=(3, 4))
    a = rng.normal(size=(3, 4, 4))
    cov = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(4)
    ours = gibbs.gaussian_log_density(x, mean, cov)
    for k in range(3):
        assert np.allclose(ours[:, k], scipy.stats.multivariate_normal(mean[k], cov[k]).logpdf(x))


def test_fractional_multinomial_likelihood_agrees_with_scipy_on_integers():
    p = np.array([0.2, 0.5, 0.3])
    counts = np.array([[2.0, 0.0, 1.0], [0.0, 3.0, 4.0]])
    ours = gibbs.multinomial_constant(sp.csr_matrix(counts)) + float((counts @ np.log(p)).sum())
    assert ours == pytest.approx(scipy.stats.multinomial.logpmf(counts, counts.sum(axis=1), p).sum())
    fractional = sp.csr_matrix(np.array([[0.5, 1.25, 0.0]]))
    assert np.isinf(scipy.stats.multinomial.logpmf([0.5, 1.25, 0.0], 1.75, p))
    assert np.isfinite(gibbs.multinomial_constant(fractional))


def test_missing_headings_are_imputed_from_the_concepts_conditional():
    rng = np.random.default_rng(4)
    cov = np.array([[1.0, 0, 0.8, 0], [0, 1.0, 0, 0], [0.8, 0, 1.0, 0], [0, 0, 0, 1.0]])
    n = 20000
    data = gibbs.Data(position=np.zeros((n, 4)), missing=np.ones(n, bool), objects=None, words=None)
    data.position[:, 0] = 1.0
    state = gibbs.State(assign=np.zeros(n, int), log_sticks=np.zeros(1), log_pi=np.zeros(1),
                        mean=np.zeros((1, 4)), cov=cov[None], log_phi=None, log_eta=None)  # fmt: skip
    gibbs.impute_headings(rng, data, state)
    assert data.position[:, 2].mean() == pytest.approx(0.8, abs=0.02)  # E[s | x = 1] = 0.8
    assert data.position[:, 2].var() == pytest.approx(1 - 0.64, abs=0.02)


def test_background_word_likelihood_sums_each_token_over_its_two_sources():
    rng = np.random.default_rng(3)
    words = sp.csr_matrix(rng.poisson(0.7, size=(6, 5)).astype(float))
    log_eta = np.log(rng.dirichlet(np.ones(5), size=3))
    log_eta0 = np.log(rng.dirichlet(np.ones(5)))
    log_share = np.log([0.7, 0.3])
    got = gibbs.background_word_log_likelihood(words, log_eta, log_eta0, log_share)
    dense = words.toarray()
    mixed = np.log(0.7 * np.exp(log_eta0)[None] + 0.3 * np.exp(log_eta))  # (L, V)
    assert np.allclose(got, dense @ mixed.T, rtol=0, atol=1e-12)


def test_switches_give_the_concept_the_tokens_the_background_rarely_says():
    words = sp.csr_matrix(np.array([[50.0, 50.0]]))
    state = gibbs.State(
        assign=np.array([0]), log_sticks=np.zeros(1), log_pi=np.zeros(1), mean=np.zeros((1, 4)),
        cov=np.eye(4)[None], log_phi=None, log_eta=np.log([[0.5, 0.5]]),
        log_eta0=np.log([0.999, 0.001]), log_share=np.log([0.5, 0.5]),
    )  # fmt: skip
    data = gibbs.Data(position=np.zeros((1, 4)), missing=np.zeros(1, bool), objects=None, words=words)
    gibbs.sample_switches(np.random.default_rng(0), data, state)
    said = state.concept_words.toarray()[0]
    # p(concept | token 0) = 0.25 / (0.25 + 0.4995) = 1/3; p(concept | token 1) = 0.25 / 0.2505
    assert 5 <= said[0] <= 30 and said[1] >= 47 and said.sum() <= 100


def _priors(**kw):
    values = {"alpha": 0.3, "beta": 0.1, "gamma": 1.0, "kappa0": 0.5, "nu0": 6.0,
              "psi0": np.diag([1.0, 2.0, 0.5, 0.3]), "mu0": np.zeros(4)}  # fmt: skip
    return gibbs.Priors(**{**values, **kw})


def test_collapsed_marginal_likelihood_of_a_group_matches_the_closed_form():
    from scipy.special import gammaln, multigammaln

    rng = np.random.default_rng(0)
    x = rng.normal(size=(7, 4))
    counts = rng.poisson(1.0, size=(7, 5)).astype(float) * 0.7  # weighted (real) counts
    priors = _priors()
    data = gibbs.Data(position=x, missing=np.zeros(7, bool), objects=sp.csr_matrix(counts), words=None)
    got = gibbs.SplitMerge(data, priors, n_labels=5, neighbours=3).log_ml(np.arange(7))
    n, kappa, nu = 7, priors.kappa0 + 7, priors.nu0 + 7
    mean = x.sum(axis=0) / kappa
    psi_n = priors.psi0 + x.T @ x - kappa * np.outer(mean, mean)
    position = (-n * 2 * np.log(np.pi) + multigammaln(nu / 2, 4) - multigammaln(priors.nu0 / 2, 4)
                + priors.nu0 / 2 * np.linalg.slogdet(priors.psi0)[1] - nu / 2 * np.linalg.slogdet(psi_n)[1]
                + 2 * (np.log(priors.kappa0) - np.log(kappa)))  # fmt: skip
    totals, a = counts.sum(axis=0), priors.alpha
    objects = gammaln(5 * a) - gammaln(5 * a + totals.sum()) + (gammaln(a + totals) - gammaln(a)).sum()
    assert np.isclose(got, position + objects, rtol=1e-10)


def test_partition_prior_is_the_stick_breaking_prior_with_the_sticks_integrated_out():
    from scipy.integrate import quad

    counts, gamma = np.array([4.0, 2.0, 0.0]), 1.5
    # p(C) = prod_{l < L} E[V_l^n_l (1 - V_l)^(sum_{j>l} n_j)], V_l ~ Beta(1, gamma)
    density = scipy.stats.beta(1, gamma).pdf
    first = quad(lambda v: v**4 * (1 - v) ** 2 * density(v), 0, 1)[0]
    second = quad(lambda v: v**2 * density(v), 0, 1)[0]
    assert np.isclose(gibbs.log_partition_prior(counts, gamma), np.log(first * second), rtol=1e-8)


def _blobs(centres, per_blob=15, seed=0):
    rng = np.random.default_rng(seed)
    x = np.vstack([rng.normal([cx, cy, 0.0, 1.0], [0.2, 0.2, 0.1, 0.1], size=(per_blob, 4))
                   for cx, cy in centres])  # fmt: skip
    return gibbs.Data(position=x, missing=np.zeros(len(x), bool), objects=None, words=None)


def test_split_merge_parts_two_places_in_one_concept_and_joins_one_place_in_two():
    priors = _priors(psi0=np.eye(4) * 0.05 * 10, nu0=15.0, kappa0=0.1)
    rng = np.random.default_rng(3)
    apart = _blobs([(0, 0), (4, 0)], per_blob=40)
    moves = gibbs.SplitMerge(apart, priors, n_labels=6, neighbours=79)  # every step a possible partner
    assign = np.zeros(apart.n, dtype=int)  # both places in concept 0
    for _ in range(60):
        moves.move(rng, assign, priors.gamma)
    # (a stray step may sit alone: a one-step concept is cheap under the stick-breaking prior)
    first, second = np.bincount(assign[:40]).argmax(), np.bincount(assign[40:]).argmax()
    assert first != second and (assign[:40] == first).mean() > 0.9 and (assign[40:] == second).mean() > 0.9
    one = _blobs([(0, 0)], per_blob=80)
    moves = gibbs.SplitMerge(one, priors, n_labels=6, neighbours=79)
    assign = np.repeat([2, 4], 40)  # one place cut in two
    for _ in range(60):
        moves.move(rng, assign, priors.gamma)
    assert np.bincount(assign).max() > 0.9 * one.n
