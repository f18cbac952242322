"""CylindricalDistribution follows scikit-learn's estimator conventions."""

import numpy as np
import pytest

from sceneman_cli.relations.cylindrical import CylindricalDistribution


@pytest.fixture
def coords():
    rng = np.random.default_rng(0)
    return np.column_stack([rng.normal(2.0, 0.2, 40), rng.vonmises(0.5, 8.0, 40), rng.normal(0.0, 0.05, 40)])


def test_params_round_trip_like_sklearn_clone(coords):
    dist = CylindricalDistribution(min_std=0.05, kappa_max=20.0)
    assert dist.get_params() == {"min_std": 0.05, "kappa_max": 20.0} == dist.get_params(deep=False)
    clone = type(dist)(**dist.get_params())
    assert clone.get_params() == dist.get_params() and not hasattr(clone, "mean_rh_")
    assert repr(dist) == "CylindricalDistribution(min_std=0.05, kappa_max=20.0)"
    assert dist.set_params(kappa_max=5.0) is dist and dist.kappa_max == 5.0
    assert dist.fit(coords) is dist and dist.kappa_ == 5.0  # the new cap applies at the next fit
    with pytest.raises(ValueError, match="invalid parameter 'kappa'"):
        dist.set_params(kappa=1.0)


def test_score_is_the_mean_log_density(coords):
    dist = CylindricalDistribution().fit(coords, y=None)
    assert dist.score(coords) == pytest.approx(float(np.mean(dist.logpdf(coords))))
    far = coords + [5.0, 0.0, 0.0]
    assert dist.score(far) < dist.score(coords)
    with pytest.raises(RuntimeError, match="not fitted"):
        CylindricalDistribution().score(coords)
