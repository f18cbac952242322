import numpy as np
import pytest

from sceneman_cli.concepts.model import SpatialConcepts, load_model
from sceneman_cli.concepts.scores import evaluate, word_accuracy
from sceneman_cli.concepts.simulate import simulate_home
from sceneman_cli.concepts.steps import Step
from sceneman_cli.errors import InputError, JobFailed


@pytest.fixture(scope="module")
def home():
    records, truth = simulate_home(700, seed=3)
    return [Step.model_validate(r) for r in records], truth


@pytest.fixture(scope="module")
def fitted(home):
    return SpatialConcepts(n_iter=30, random_state=0).fit(home[0])


def test_fit_learns_the_places(home, fitted):
    steps, truth = home
    assert np.isfinite(fitted.log_joint_).all() and len(fitted.log_joint_) == 30
    assert fitted.log_joint_[-5:].mean() > fitted.log_joint_[0] + 1000  # it climbs out of the random start
    report = evaluate(fitted, steps, truth)
    assert report["clustering"]["ari"] > 0.5
    assert report["word_accuracy"]["position+objects"]["accuracy"] > 0.8
    assert report["objects_from_words"]["accuracy"] > 0.45  # chance: about 0.04
    assert np.isclose(fitted.weights_.sum(), 1.0) and (fitted.counts_ > 0).all()
    assert fitted.counts_.sum() == len(steps)
    assert np.allclose(fitted.object_probs_.sum(axis=1), 1) and np.allclose(fitted.word_probs_.sum(axis=1), 1)
    assert set(fitted.assignments_) == set(range(len(fitted.weights_)))


def test_same_seed_same_model_other_seed_other_chain(home, fitted):
    again = SpatialConcepts(n_iter=30, random_state=0).fit(home[0])
    assert np.array_equal(again.assignments_, fitted.assignments_)
    assert np.array_equal(again.log_joint_, fitted.log_joint_)
    other = SpatialConcepts(n_iter=30, random_state=1).fit(home[0])
    assert not np.array_equal(other.log_joint_, fitted.log_joint_)


def test_save_and_load_without_pickle(tmp_path, home, fitted):
    path = tmp_path / "m.npz"
    fitted.save(path, provenance={"steps": 700})
    with np.load(path, allow_pickle=False) as archive:
        assert "metadata" in archive.files
    model = load_model(path)
    data = model.arrays(home[0][:50])
    assert np.allclose(model.concept_log_posterior(data), fitted.concept_log_posterior(data))
    assert model.phrases_ == fitted.phrases_ and model.provenance_ == {"steps": 700}
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a sceneman concepts model"):
        load_model(bad)
    np.savez(tmp_path / "other.npz", x=np.zeros(2))
    with pytest.raises(InputError, match="not a sceneman concepts model"):
        load_model(tmp_path / "other.npz")


def test_missing_modalities(home):
    steps = home[0][:300]
    bare = [Step(t=s.t, x=s.x, y=s.y, words=s.words, place=s.place) for s in steps]  # no heading, no camera
    model = SpatialConcepts(n_iter=15, random_state=0).fit(bare)
    assert np.isfinite(model.log_joint_).all() and model.object_probs_.shape[1] == 0
    assert np.isfinite(model.means_).all()  # headings were imputed, never NaN
    data = model.arrays(bare)
    assert word_accuracy(model, data, ("position",))["accuracy"] > 0.7
    silent = [Step(t=s.t, x=s.x, y=s.y, theta=s.theta, objects=s.objects) for s in steps]
    model = SpatialConcepts(n_iter=10, random_state=0).fit(silent)
    assert model.phrases_ == [] and model.word_probs_.shape[1] == 0
    with pytest.raises(InputError, match="no place words"):
        model.concepts_given_words("the sink")


def test_unknown_words_and_labels(fitted):
    with pytest.raises(JobFailed, match="no known place word in 'zzz qqq'"):
        fitted.concepts_given_words("zzz qqq")
    name = fitted.phrases_[0].split()
    probs, unknown = fitted.concepts_given_words(" ".join(name[:-1] + ["shiny"] + name[-1:]))
    assert "shiny" in unknown and np.isclose(probs.sum(), 1)
    with pytest.raises(InputError, match="unknown object label 'cupboard'"):
        fitted.concepts_given_object("cupboard")


def test_hyperparameters_are_checked(home):
    for bad in ({"n_concepts": 0}, {"alpha": -1.0}, {"nu0": 3.0}, {"modalities": ("smell",)}, {"n_iter": 0}):
        with pytest.raises(InputError):
            SpatialConcepts(**bad).fit(home[0][:20])
    with pytest.raises(RuntimeError, match="not fitted"):
        SpatialConcepts().predict(None)


def test_fewer_concepts_than_places_still_fits(home):
    model = SpatialConcepts(n_concepts=3, n_iter=10, random_state=0).fit(home[0][:300])
    assert len(model.weights_) <= 3
