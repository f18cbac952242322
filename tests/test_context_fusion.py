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


def _draw_labels(scores, rng):
    p = np.exp(scores - scores.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    return np.array([rng.choice(scores.shape[1], p=row) for row in p])


def _mean_nll(scores, truth):
    log_p = scores - fusion._logsumexp(scores, axis=1)[:, None]
    return -np.mean(log_p[np.arange(len(truth)), truth])


def test_fitted_temperature_lowers_the_held_out_nll_and_keeps_every_label():
    rng = np.random.default_rng(3)
    n, m = 3000, 6
    fit_scores, test_scores = rng.normal(size=(n, m)), rng.normal(size=(n, m))
    # The scores are three times too timid: the labels follow softmax(3 * scores).
    fit_truth, test_truth = _draw_labels(3 * fit_scores, rng), _draw_labels(3 * test_scores, rng)
    temperature = fusion.fit_temperature(fit_scores, fit_truth)
    assert temperature == pytest.approx(3.0, rel=0.15)
    assert _mean_nll(temperature * test_scores, test_truth) < _mean_nll(test_scores, test_truth) - 0.05
    assert np.array_equal((temperature * test_scores).argmax(axis=1), test_scores.argmax(axis=1))


def test_the_temperature_is_fitted_on_scores_of_weights_that_never_saw_them():
    rng = np.random.default_rng(4)
    m = 5
    groups = []
    for _ in range(4):  # 4 held-out groups of 15 objects; the 12 context features are pure noise
        truth = rng.integers(m, size=15)
        reported = np.where(rng.random(15) < 0.6, truth, rng.integers(m, size=15))  # a 68 % detector
        detector = np.log(np.where(np.eye(m)[reported] > 0, 0.68, 0.08))
        groups.append((rng.normal(size=(15, m, 12)), detector, truth))
    weights, temperature = fusion.fit_calibrated(groups)
    features, detector, truth = (np.concatenate(part) for part in zip(*groups, strict=True))
    untempered = weights / temperature
    assert np.allclose(untempered, fusion.fit_weights(features, detector, truth))
    scores = np.concatenate([detector[:, :, None], features], axis=2) @ untempered
    # In-sample, the fit's spurious noise weights look trustworthy; held out they do not, so the
    # cross-fitted temperature is the cooler one.
    assert temperature < fusion.fit_temperature(scores, truth) - 0.05
    assert np.array_equal(fusion.fuse(features, detector, weights).argmax(axis=1), scores.argmax(axis=1))
    assert fusion.fit_calibrated(groups[:1])[1] == 1.0  # one group: nothing held out of the weights


def test_the_calibration_never_sees_the_test_desk(monkeypatch):
    from sceneman_cli.context import experiment
    from tests.desk_fixtures import LAYOUT, desk_scenes, desks_of

    desks = desks_of(desk_scenes(per_person=3, seed=5))
    train = [d for d in desks if d.person != "Carl"]
    test = [d for d in desks if d.person == "Carl"]
    seen, temperatures = [], []
    inner_splits, fit_temperature = fusion.inner_splits, fusion.fit_temperature
    monkeypatch.setattr(fusion, "inner_splits", lambda t: seen.extend(t) or inner_splits(t))
    monkeypatch.setattr(fusion, "fit_temperature", lambda *a: temperatures.append(fit_temperature(*a)) or 1.0)
    split = experiment.Split("0", train, test)
    rows = experiment.evaluate("loof", split, 100, [50], sorted(LAYOUT), 0, "local", 0, ("calibrated",))
    assert len(rows) == len(experiment.MODELS)
    assert seen and all(any(d is t for t in train) for d in seen)
    assert len(temperatures) == len(experiment.MODELS)  # one per model at the one PA
