import numpy as np
import pytest
import scipy.stats

from sceneman_cli.relations.cylindrical import MAX_KAPPA, CylindricalDistribution, best_fisher_correction


def true_distribution():
    return CylindricalDistribution.from_parameters([2.0, 0.1], [[0.09, 0.02], [0.02, 0.04]], 1.2, 8.0)


def test_logpdf_is_gaussian_times_von_mises():
    dist = true_distribution()
    coords = np.array([[2.1, 1.0, 0.2], [1.5, -2.0, 0.0]])
    expected = scipy.stats.multivariate_normal([2.0, 0.1], [[0.09, 0.02], [0.02, 0.04]]).logpdf(
        coords[:, [0, 2]]
    )
    expected += scipy.stats.vonmises.logpdf(coords[:, 1], 8.0, loc=1.2)
    assert dist.logpdf(coords) == pytest.approx(expected)
    assert dist.pdf(coords) == pytest.approx(np.exp(expected))


def test_density_integrates_to_one_over_r_phi_h():
    dist = CylindricalDistribution.from_parameters([3.0, 0.0], [[0.04, 0.0], [0.0, 0.01]], 0.0, 4.0)
    r, phi, h = np.meshgrid(
        np.linspace(1.5, 4.5, 61), np.linspace(-np.pi, np.pi, 121), np.linspace(-0.6, 0.6, 61)
    )
    density = dist.pdf(np.column_stack([r.ravel(), phi.ravel(), h.ravel()]))
    volume = (3.0 / 60) * (2 * np.pi / 120) * (1.2 / 60)
    assert density.sum() * volume == pytest.approx(1.0, rel=0.03)


def test_sampling_is_seeded_and_keeps_radius_non_negative():
    dist = CylindricalDistribution.from_parameters([0.05, 1.0], [[0.01, 0.0], [0.0, 0.01]], 0.0, 0.0)
    a, b = dist.sample(500, 7), dist.sample(500, 7)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, dist.sample(500, 8))
    assert a.shape == (500, 3) and a[:, 0].min() >= 0.0


def test_fit_recovers_parameters_from_many_samples():
    samples = true_distribution().sample(20000, np.random.default_rng(0))
    fitted = CylindricalDistribution().fit(samples)
    assert fitted is not None and fitted.n_samples_ == 20000
    assert fitted.mean_rh_ == pytest.approx([2.0, 0.1], abs=0.01)
    assert fitted.cov_rh_ == pytest.approx(np.array([[0.09, 0.02], [0.02, 0.04]]), abs=0.004)
    assert fitted.mu_phi_ == pytest.approx(1.2, abs=0.02)
    assert fitted.kappa_ == pytest.approx(8.0, rel=0.05)
    assert not fitted.regularisation_["covariance_floored"] and not fitted.regularisation_["kappa_capped"]


def test_fit_returns_self_and_requires_fitting_before_use():
    dist = CylindricalDistribution()
    with pytest.raises(RuntimeError, match="not fitted"):
        dist.logpdf([[1, 0, 0]])
    assert dist.fit([[1.0, 0.0, 0.0], [1.2, 0.1, 0.1]]) is dist


def test_identical_angles_are_capped_not_infinite():
    coords = np.array([[1.0, 0.5, 0.0]] * 5)
    dist = CylindricalDistribution(kappa_max=50).fit(coords)
    assert dist.kappa_ == 50 and dist.regularisation_["kappa_capped"]
    assert dist.regularisation_["kappa_mle"] > 1e10  # what scipy's plain MLE says
    assert (
        np.all(np.linalg.eigvalsh(dist.cov_rh_) >= 0.02**2 - 1e-15)
        and dist.regularisation_["covariance_floored"]
    )
    assert np.isfinite(dist.logpdf(coords)).all()


def test_one_and_two_samples_give_a_proper_density():
    one = CylindricalDistribution().fit([[2.0, 0.3, 0.0]])
    assert one.mean_rh_ == pytest.approx([2.0, 0.0]) and np.allclose(one.cov_rh_, np.eye(2) * 0.02**2)
    two = CylindricalDistribution().fit([[2.0, 0.3, 0.0], [2.5, 0.4, 0.0]])
    assert np.linalg.eigvalsh(two.cov_rh_).min() == pytest.approx(0.02**2)
    assert two.cov_rh_[0, 0] == pytest.approx(0.0625)


def test_small_sample_kappa_is_bias_corrected():
    rng = np.random.default_rng(3)
    true = CylindricalDistribution.from_parameters([1, 0], np.eye(2) * 0.01, 0.0, 10.0)
    raw, corrected = [], []
    for _ in range(300):
        fitted = CylindricalDistribution(kappa_max=MAX_KAPPA).fit(true.sample(5, rng))
        raw.append(fitted.regularisation_["kappa_mle"])
        corrected.append(fitted.kappa_)
    assert abs(np.median(corrected) - 10) < abs(np.median(raw) - 10)
    assert best_fisher_correction(10.0, 5) == pytest.approx(64 * 10 / 130)


def test_a_widened_model_keeps_its_mode_and_direction_and_widens_radius_and_height():
    rng = np.random.default_rng(0)
    coords = np.column_stack(
        [rng.normal(1.4, 0.1, 300), rng.vonmises(-1.5, 40, 300), rng.normal(0.2, 0.05, 300)]
    )
    model = CylindricalDistribution().fit(coords)
    wide = model.widened(3.0)
    assert wide.mu_phi_ == model.mu_phi_ and wide.mean_rh_ == pytest.approx(model.mean_rh_)
    assert wide.cov_rh_ == pytest.approx(9 * model.cov_rh_) and wide.kappa_ == model.kappa_
    drawn = wide.sample(4000, 1)
    assert np.std(drawn[:, 0]) == pytest.approx(3 * np.sqrt(model.cov_rh_[0, 0]), rel=0.1)
    assert np.std(drawn[:, 2]) == pytest.approx(3 * np.sqrt(model.cov_rh_[1, 1]), rel=0.1)
    assert np.std(drawn[:, 1]) == pytest.approx(np.std(model.sample(4000, 1)[:, 1]), rel=0.1)
    mode = np.array([[*model.mean_rh_[:1], model.mu_phi_, model.mean_rh_[1]]])
    assert wide.logpdf(mode)[0] == pytest.approx(model.logpdf(mode)[0] - 2 * np.log(3))  # spread wider
