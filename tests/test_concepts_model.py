import numpy as np
import pytest

from sceneman_cli.concepts.model import PAPER, SpatialConcepts, load_model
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
    for bad in ({"n_concepts": 0}, {"alpha": -1.0}, {"nu0": 3.0}, {"modalities": ("smell",)}, {"n_iter": 0},
                {"heading_spread": -0.5}, {"split_merge": -1}, {"split_merge": 2.5}):  # fmt: skip
        with pytest.raises(InputError):
            SpatialConcepts(**bad).fit(home[0][:20])
    with pytest.raises(RuntimeError, match="not fitted"):
        SpatialConcepts().predict(None)


def test_fewer_concepts_than_places_still_fits(home):
    model = SpatialConcepts(n_concepts=3, n_iter=10, random_state=0).fit(home[0][:300])
    assert len(model.weights_) <= 3


def test_heading_prior_follows_the_spread_one_place_is_visited_with_not_all_headings():
    # Four places 5 m apart, each visited facing its own way within a 40-degree fan.
    rng = np.random.default_rng(0)
    steps, within = [], []
    for k in range(4):
        theta = k * np.pi / 2 + rng.uniform(-0.35, 0.35, size=40)
        xy = np.array([5.0 * k, 0.0]) + rng.normal(0, 0.2, size=(40, 2))
        steps += [Step(t=40 * k + i, x=xy[i, 0], y=xy[i, 1], theta=theta[i]) for i in range(40)]
        within.append(np.var(np.c_[np.sin(theta), np.cos(theta)], axis=0).mean())
    data = SpatialConcepts().arrays(steps)
    everywhere = np.var(data.position[:, 2:], axis=0).mean()
    plain = SpatialConcepts(heading_spread=0.0)._psi0(data)
    spread = SpatialConcepts(heading_spread=1.0)._psi0(data)
    assert np.allclose(plain[2:, 2:], np.eye(2) * 0.05) and np.allclose(spread[:2, :2], plain[:2, :2])
    expected = spread[2, 2] / (15 - 5)  # E[Sigma] of the heading block
    assert 0.5 * np.mean(within) < expected < 2 * np.mean(within) and expected < everywhere / 10
    wider = SpatialConcepts(heading_spread=2.0)._psi0(data)
    assert np.isclose(wider[2, 2], 4 * spread[2, 2])
    facing_one_way = [s.model_copy(update={"theta": 0.3}) for s in steps]
    floor = SpatialConcepts(heading_spread=1.0)._psi0(SpatialConcepts().arrays(facing_one_way))
    assert np.allclose(floor[2:, 2:], np.eye(2) * 0.05)  # never below psi0
    assert SpatialConcepts().heading_spread > 0 and SpatialConcepts(**PAPER).heading_spread == 0


def test_split_merge_moves_are_seeded_and_saved(tmp_path, home):
    steps = home[0][:150]
    options = {"n_iter": 5, "n_chains": 1, "split_merge": 3, "heading_spread": 0.5}
    first = SpatialConcepts(random_state=4, **options).fit(steps)
    again = SpatialConcepts(random_state=4, **options).fit(steps)
    assert np.array_equal(first.assignments_, again.assignments_)
    without = SpatialConcepts(random_state=4, **{**options, "split_merge": 0}).fit(steps)
    assert not np.array_equal(without.log_joint_, first.log_joint_)  # the moves did run
    first.save(tmp_path / "m.npz")
    loaded = load_model(tmp_path / "m.npz")
    assert (loaded.split_merge, loaded.heading_spread) == (3, 0.5)


def test_several_chains_keep_the_one_with_the_highest_log_joint(home):
    steps = home[0][:150]
    kept = SpatialConcepts(n_iter=6, n_chains=3, random_state=2).fit(steps)
    traces = []
    for chain in range(3):
        single = SpatialConcepts(n_iter=6, n_chains=1, random_state=2)
        for _ in single._sample(single.arrays(steps), chain):
            pass
        traces.append(single.log_joint_)
    assert len({float(t[-1]) for t in traces}) == 3  # the chains differ
    best = max(traces, key=lambda t: t[-10:].mean())
    assert np.array_equal(kept.log_joint_, best)


def test_a_frame_of_many_detections_counts_as_one_observation_unless_asked_otherwise(home):
    steps = home[0][:200]
    bags = np.array([sum(1 for _ in (s.objects or [])) for s in steps], dtype=float)
    assert bags.max() > 3  # the simulated camera reports several detections a frame
    options = {"n_iter": 3, "n_chains": 1, "depth_weighting": False, "random_state": 0}
    capped = SpatialConcepts(**options).fit(steps)
    assert np.isclose(capped.object_totals_.sum(), np.minimum(bags, 1.0).sum())
    counted = SpatialConcepts(**options, max_bag_weight=0.0).fit(steps)
    assert np.isclose(counted.object_totals_.sum(), bags.sum())
    doubled = SpatialConcepts(**options, object_weight=2.0).fit(steps)
    assert np.isclose(doubled.object_totals_.sum(), 2 * np.minimum(bags, 1.0).sum())
    assert SpatialConcepts(**PAPER).max_bag_weight == 0  # the paper counts every detection


def test_bags_of_class_probabilities_are_not_rescaled():
    # A classifier's probabilities sum to 1 up to rounding (0.1 + 0.34 + 0.56 is a little above 1): capped or
    # not, the fit is the same.
    steps = [Step(t=t, x=float(t % 3), y=0.0, objects={"a": 0.1, "b": 0.34, "c": 0.56}) for t in range(30)]
    steps += [Step(t=30 + t, x=float(t % 3), y=1.0, objects={"c": 0.2, "d": 0.8}) for t in range(30)]
    assert SpatialConcepts().arrays(steps).objects.sum(axis=1).max() > 1.0
    options = {"n_iter": 5, "n_chains": 1, "random_state": 0}
    capped = SpatialConcepts(**options).fit(steps)
    counted = SpatialConcepts(**options, max_bag_weight=0.0).fit(steps)
    assert np.array_equal(capped.object_probs_, counted.object_probs_)
    assert np.array_equal(capped.log_joint_, counted.log_joint_)


def test_stray_concepts_of_a_few_steps_are_counted_apart_from_the_main_ones():
    from sceneman_cli.concepts.scores import clustering_scores

    truth = ["a"] * 100 + ["b"] * 100
    found = [0] * 99 + [2] + [1] * 100  # one edge step taken by a third concept
    scores = clustering_scores(truth, found)
    assert (scores["clusters"], scores["main_clusters"], scores["places"]) == (3, 2, 2)
