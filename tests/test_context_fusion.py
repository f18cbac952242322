"""Calibrated fusion of a detector with the scene context (context/fusion.py)."""

import numpy as np
import pytest

from sceneman_cli.context import fusion


def test_ece_of_an_overconfident_and_of_a_calibrated_classifier():
    confidence = np.full(1000, 0.9)
    correct = np.arange(1000) < 600  # right 60 % of the time, claims 90 %
    assert fusion.expected_calibration_error(confidence, correct) == pytest.approx(0.3)
    rng = np.random.default_rng(0)
    confidence = rng.uniform(0, 1, 20000)
    correct = rng.random(20000) < confidence  # right exactly as often as it claims
    assert fusion.expected_calibration_error(confidence, correct) < 0.02


def test_fitted_weights_recover_the_temperature_of_the_evidence():
    rng = np.random.default_rng(1)
    n, m = 4000, 5
    features = rng.normal(size=(n, m, 1))
    detector = np.log(np.full((n, m), 1 / m))  # says nothing
    score = 2.0 * features[:, :, 0]
    p = np.exp(score - score.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    truth = np.array([rng.choice(m, p=row) for row in p])
    weights = fusion.fit_weights(features, detector, truth)
    assert weights[1] == pytest.approx(2.0, abs=0.2)
    posterior = fusion.fuse(features, detector, weights)
    assert np.allclose(posterior.sum(axis=1), 1)


def test_pair_evidence_does_not_grow_with_the_number_of_objects():
    m = 3
    log_prior = np.log(np.full(m, 1 / m))
    favour_class_0 = np.array([0.0, -2.0, -2.0])  # every partner says "class 0", whatever its own class

    def features(n):
        tables = {f: np.broadcast_to(favour_class_0[None, None, :, None], (n, n, m, m)).copy()
                  for f in fusion.COMBINATIONS["TDRC"]}  # fmt: skip
        return fusion.qualitative_features(tables, "TD", np.zeros((n, m)), log_prior)

    few, many = features(3), features(30)
    assert few.shape == (3, m, 3) and many.shape == (30, m, 3)
    assert np.allclose(few[0], many[0])
    assert few[0, 0, 1] - few[0, 1, 1] == pytest.approx(2.0)


def test_learned_confusion_is_a_distribution_near_the_detector_accuracy():
    rng = np.random.default_rng(2)
    m = 6
    truth = rng.integers(m, size=3000)
    right = rng.random(3000) < 0.8
    reported = np.where(right, truth, (truth + rng.integers(1, m, size=3000)) % m)
    table = np.exp(fusion.learn_confusion(truth, reported, m))
    assert np.allclose(table.sum(axis=1), 1)
    assert np.allclose(np.diag(table), 0.8, atol=0.05)
    # A class never seen in training falls back to the pooled accuracy rather than to uniform.
    table = np.exp(fusion.learn_confusion(truth[truth > 0], reported[truth > 0], m))
    assert table[0, 0] == pytest.approx(0.8, abs=0.03)


def test_inner_splits_hold_out_desks_or_blocks_of_one_desk_in_time_order():
    class Scene:
        def __init__(self, person, k):
            self.person, self.k = person, k

    many = [Scene(p, k) for p in "ABCDEF" for k in range(2)]
    splits = fusion.inner_splits(many)
    assert len(splits) == fusion.INNER_FOLDS
    assert sorted(id(s) for _, held_out in splits for s in held_out) == sorted(id(s) for s in many)
    for fit_on, held_out in splits:  # a desk is either fitted on or held out, never both
        assert len(fit_on) + len(held_out) == len(many)
        assert not {s.person for s in fit_on} & {s.person for s in held_out}
    one = [Scene("A", k) for k in range(7)]
    blocks = [[s.k for s in held_out] for _, held_out in fusion.inner_splits(one)]
    assert blocks == [[0, 1], [2, 3], [4, 5], [6]]
    assert [s.k for s in fusion.inner_splits(one)[1][0]] == [0, 1, 4, 5, 6]
    assert fusion.inner_splits([Scene("A", 0)]) == []
