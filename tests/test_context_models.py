"""The metric (SM) and qualitative (QSR) context models, the predicates and the simulated perception."""

from __future__ import annotations

import numpy as np
import pytest

from sceneman_cli.context.features import FAMILIES, predicate_values
from sceneman_cli.context.metric import MetricContextModel
from sceneman_cli.context.perception import log_confidences, simulate
from sceneman_cli.context.qualitative import QualitativeContextModel, _objective
from sceneman_cli.errors import InputError
from tests.desk_fixtures import LAYOUT, desk_scenes, desks_of

CLASSES = sorted(LAYOUT)


@pytest.fixture(scope="module")
def split():
    desks = desks_of(desk_scenes(per_person=8, seed=1))
    return [d for d in desks if d.person != "Carl"], [d for d in desks if d.person == "Carl"]


@pytest.fixture(scope="module")
def fitted(split):
    train, _ = split
    return (
        MetricContextModel(min_samples=5, random_state=0).fit(train, CLASSES),
        QualitativeContextModel(random_state=0).fit(train, CLASSES),
    )


def accuracy(model, desks, pa, seed=0, **kwargs):
    rng = np.random.default_rng(seed)
    right = total = raw = 0
    for desk in desks:
        truth = np.array([CLASSES.index(c) for c in desk.classes])
        reported, confidences = simulate(truth, len(CLASSES), pa, rng)
        labels = model.label(desk, log_confidences(confidences), **kwargs)[0]
        right += (labels == truth).sum()
        raw += (reported == truth).sum()
        total += len(truth)
    return right / total, raw / total


def test_estimators_follow_the_scikit_learn_shape(split):
    train, test = split
    for model in (MetricContextModel(random_state=0), QualitativeContextModel(random_state=0)):
        with pytest.raises(RuntimeError, match="not fitted"):
            model.label(test[0], np.zeros((test[0].n_objects, len(CLASSES))))
        assert model.fit(train, CLASSES) is model
        learned = [name for name in vars(model) if name.endswith("_")]
        assert "classes_" in learned and model.classes_ == CLASSES


def test_context_alone_recovers_a_regular_desk(fitted, split):
    _, test = split
    metric, qualitative = fitted
    for model in fitted:
        at_zero, raw = accuracy(model, test, 0.0)
        assert raw == 0.0 and at_zero > 0.6  # chance among the 4 other classes is 0.25
        assert accuracy(model, test, 1.0)[0] == 1.0  # a certain perception is never overruled
    assert accuracy(metric, test, 0.5)[0] > accuracy(metric, test, 0.5)[1]


def test_same_seed_same_labels_and_restarts_never_score_lower(fitted, split):
    _, test = split
    _, qualitative = fitted
    desk = test[0]
    rng = np.random.default_rng(3)
    truth = np.array([CLASSES.index(c) for c in desk.classes])
    log_conf = log_confidences(simulate(truth, len(CLASSES), 0.25, rng)[1])
    phi = qualitative.pair_potentials(desk)
    prior = np.where(np.isfinite(log_conf), log_conf, -1e9)
    local = QualitativeContextModel(search="local")
    local.__dict__.update({k: v for k, v in vars(qualitative).items() if k.endswith("_")})
    restarts = QualitativeContextModel(search="restarts", restarts=8, random_state=5)
    restarts.__dict__.update({k: v for k, v in vars(qualitative).items() if k.endswith("_")})
    a = restarts.label(desk, log_conf, phi)[0]
    assert (a == restarts.label(desk, log_conf, phi)[0]).all()
    assert _objective(prior, phi, a) >= _objective(prior, phi, local.label(desk, log_conf, phi)[0])


def test_smoothing_gives_unseen_pairs_the_uniform_distribution(split):
    train, _ = split
    model = QualitativeContextModel(alpha=1.0).fit(train, [*CLASSES, "Lamp"])
    lamp = model.classes_.index("Lamp")
    for family, values in FAMILIES.items():
        p = np.exp(model.log_probabilities(family))
        assert np.allclose(p.sum(axis=2), 1.0)
        assert np.allclose(p[lamp, 0], 1 / len(values))


def test_directional_predicates_seen_from_the_front_edge(split):
    desk = split[0][0]  # keyboard in front of the monitor, mouse right of the keyboard, mug left
    values = predicate_values(desk, np.array([0.2, 0.5]))
    names = {family: FAMILIES[family] for family in FAMILIES}
    ids = desk.ids
    direction = lambda a, b: names["direction"][values["direction"][ids.index(a), ids.index(b)]]  # noqa: E731
    assert direction("keyboard", "monitor") == "in_front"
    assert direction("monitor", "keyboard") == "behind"
    assert direction("mouse", "keyboard") == "right"
    assert direction("mug", "keyboard") == "left"
    assert names["shorter"][values["shorter"][ids.index("keyboard"), ids.index("monitor")]] == "yes"


def test_model_round_trips_through_its_file(tmp_path, fitted, split):
    from sceneman_cli.context.modelfile import load_models, save_models

    _, test = split
    metric, qualitative = fitted
    save_models(tmp_path / "m.json", metric, qualitative, {"test": True})
    metric2, qualitative2 = load_models(tmp_path / "m.json", random_state=0)
    for desk in test[:3]:
        log_conf = np.log(np.full((desk.n_objects, len(CLASSES)), 1 / len(CLASSES)))
        assert (metric.label(desk, log_conf)[0] == metric2.label(desk, log_conf)[0]).all()
        np.testing.assert_allclose(metric.log_tables(desk)[0], metric2.log_tables(desk)[0])
        assert (qualitative.label(desk, log_conf)[0] == qualitative2.label(desk, log_conf)[0]).all()


def test_simulated_perception_is_calibrated():
    rng = np.random.default_rng(0)
    truth = rng.integers(0, 10, 20000)
    reported, confidences = simulate(truth, 10, 0.75, rng)
    assert abs((reported == truth).mean() - 0.75) < 0.01
    assert np.allclose(confidences.sum(axis=1), 1.0)
    assert set(np.unique(confidences)) == {0.75, 0.25 / 9}
    wrong = reported != truth
    assert np.bincount(reported[wrong] - truth[wrong] + 10, minlength=20)[10] == 0  # never the truth
    with pytest.raises(InputError, match=r"within \[0, 100\]"):
        simulate(truth, 10, 1.5, rng)


def test_scenes_of_single_objects_fit_and_label_without_pairs():
    scenes = desk_scenes(per_person=2)
    for k, scene in enumerate(scenes):
        scene["objects"] = scene["objects"][k % 2 : k % 2 + 1]  # Keyboard or Monitor alone
    desks = desks_of(scenes)
    metric = MetricContextModel(random_state=0).fit(desks)
    qualitative = QualitativeContextModel(random_state=0).fit(desks)
    assert metric.background_pair_ is None and metric.classes_ == ["Keyboard", "Monitor"]
    for model in (metric, qualitative):
        labels, posterior = model.label(desks[0], np.log(np.array([[0.2, 0.8]])))
        assert posterior.shape == (1, 2) and np.isclose(posterior.sum(), 1.0)
