"""The vectorised leave-one-out scores equal refitting the distribution without each demonstration."""

import numpy as np
import pytest

from sceneman_cli.relations.cylindrical import CylindricalDistribution, leave_one_out_logpdf


def loop_leave_one_out(coords, min_std, kappa_max):
    return np.array([
        CylindricalDistribution(min_std=min_std, kappa_max=kappa_max)
        .fit(np.delete(coords, i, axis=0))
        .logpdf(coords[i : i + 1])[0]
        for i in range(len(coords))
    ])  # fmt: skip


@pytest.mark.parametrize(
    "n, kappa, spread", [(2, 5.0, 0.1), (3, 50.0, 0.001), (8, 0.3, 0.05), (40, 20.0, 0.2)]
)
def test_vectorised_leave_one_out_equals_refitting(n, kappa, spread):
    rng = np.random.default_rng(n)
    coords = np.column_stack([
        rng.normal(0.5, spread, n), rng.vonmises(1.0, kappa, n), rng.normal(0.1, spread / 2, n)
    ])  # fmt: skip
    expected = loop_leave_one_out(coords, 0.02, 100.0)
    assert np.allclose(leave_one_out_logpdf(coords, 0.02, 100.0), expected, rtol=1e-9, atol=1e-9)


def test_identical_angles_and_heights_are_capped_and_floored_alike():
    coords = np.array([[0.3, 0.5, 0.0]] * 4 + [[0.4, 0.5, 0.0]])
    assert np.allclose(leave_one_out_logpdf(coords, 0.02, 100.0), loop_leave_one_out(coords, 0.02, 100.0))
