"""Every estimator of sceneman follows scikit-learn's conventions (one conformance suite over all five)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from sklearn.base import clone

from sceneman_cli.collection.dataset import read_dataset
from sceneman_cli.concepts.model import SpatialConcepts
from sceneman_cli.concepts.simulate import simulate_home
from sceneman_cli.concepts.steps import Step
from sceneman_cli.context.metric import MetricContextModel
from sceneman_cli.context.qualitative import QualitativeContextModel
from sceneman_cli.errors import InputError, ParameterError
from sceneman_cli.estimator import Estimator, NotFittedError
from sceneman_cli.relations.cylindrical import CylindricalDistribution
from sceneman_cli.relations.fitting import RelationFitter
from sceneman_cli.relations.frames import FrameKind

from .conftest import REPO
from .desk_fixtures import desk_scenes, desks_of


def cylindrical_coords():
    rng = np.random.default_rng(0)
    return np.column_stack([rng.normal(2.0, 0.2, 40), rng.vonmises(0.5, 8.0, 40), rng.normal(0.0, 0.05, 40)])


@dataclass
class Case:
    """An estimator class, hyperparameters other than its defaults, data to fit, a method that needs a
    fitted model, and hyperparameters out of range."""

    cls: type
    params: dict[str, Any]
    data: Callable[[], Any]
    use: Callable[[Any, Any], Any]
    bad: list[dict[str, Any]] = field(default_factory=list)

    def __repr__(self) -> str:
        return self.cls.__name__


_DESKS: list = []


def desks():
    if not _DESKS:
        _DESKS.extend(desks_of(desk_scenes(per_person=4, seed=2)))
    return _DESKS


def steps():
    records, _ = simulate_home(150, seed=3)
    return [Step.model_validate(r) for r in records]


CASES = [
    Case(
        CylindricalDistribution,
        {"min_std": 0.05, "kappa_max": 20.0},
        cylindrical_coords,
        lambda model, coords: model.logpdf(coords),
        [
            {"min_std": 0.0},
            {"min_std": 1e-6},
            {"min_std": 1e3},
            {"min_std": math.nan},
            {"kappa_max": 0.0},
            {"kappa_max": 1e5},
            {"kappa_max": math.inf},
            {"min_std": "0.02"},
        ],
    ),  # fmt: skip
    Case(
        RelationFitter,
        {"min_std": 0.03, "kappa_max": 50.0, "frames": {"left": FrameKind.METRIC}},
        lambda: read_dataset(REPO / "datasets" / "demos.jsonl"),
        lambda model, _: model.models({}),
        # 1e-5 is a CylindricalDistribution's smallest floor, but in relation units a tenth of it would be
        # the metric frame's
        [
            {"min_std": 1e-5},
            {"min_std": 101.0},
            {"kappa_max": -1.0},
            {"kappa_max": 2e4},
            {"frames": {"inside": FrameKind.METRIC}},
            {"frames": {"left": "metric"}},
            {"frames": ["left"]},
        ],
    ),  # fmt: skip
    Case(
        MetricContextModel,
        {"max_components": 2, "min_samples": 5, "reg_covar": 1e-3, "random_state": 3},
        desks,
        lambda model, data: model.log_tables(data[0]),
        [
            {"max_components": 0},
            {"max_components": 21},
            {"max_components": 2.5},
            {"min_samples": 0},
            {"reg_covar": 0.0},
            {"reg_covar": 2.0},
            {"reg_covar": math.nan},
            {"random_state": -1},
            {"random_state": 2**32},
            {"random_state": "seed"},
        ],
    ),  # fmt: skip
    Case(
        QualitativeContextModel,
        {"relations": "TD", "alpha": 0.5, "search": "local", "restarts": 3, "random_state": 3},
        desks,
        lambda model, data: model.pair_potentials(data[0]),
        [
            {"relations": "XYZ"},
            {"alpha": 0.0},
            {"alpha": 1e7},
            {"search": "greedy"},
            {"restarts": -1},
            {"restarts": 101},
            {"random_state": -1},
        ],
    ),  # fmt: skip
    Case(
        SpatialConcepts,
        {"n_concepts": 8, "n_iter": 4, "modalities": ["position", "words"], "n_chains": 2, "random_state": 3},
        steps,
        lambda model, data: model.predict(model.arrays(data)),
        [
            {"n_concepts": 0},
            {"alpha": -1.0},
            {"nu0": 3.0},
            {"modalities": ("smell",)},
            {"modalities": "position"},
            {"n_iter": 0},
            {"init": "kmeans"},
            {"random_state": -1},
        ],
    ),  # fmt: skip
]


def same(a: Any, b: Any) -> bool:
    """Equal learned values, looking into arrays, containers and the objects the models hold."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(same, a, b))
    if hasattr(a, "__dict__") and not isinstance(a, type):
        return type(a) is type(b) and same(vars(a), vars(b))
    return a == b


@pytest.fixture(params=CASES, ids=repr)
def case(request) -> Case:
    return request.param


def learned(model: Estimator) -> dict[str, Any]:
    return {name: getattr(model, name) for name in model.learned_attributes()}


def test_init_stores_the_hyperparameters_as_given(case):
    model = case.cls(**case.params)
    assert isinstance(model, Estimator)
    assert model.get_params() == model.get_params(deep=False)
    assert {k: model.get_params()[k] for k in case.params} == case.params
    assert all(model.get_params()[k] is v for k, v in case.params.items())
    assert vars(model).keys() == model.get_params().keys()  # nothing else before fit
    assert repr(model) == f"{case.cls.__name__}({', '.join(f'{k}={v!r}' for k, v in case.params.items())})"


def test_clone_gives_an_equal_unfitted_estimator(case):
    data = case.data()
    fitted = case.cls(**case.params).fit(data)
    for copy in (clone(fitted), type(fitted)(**fitted.get_params())):
        assert type(copy) is case.cls and copy is not fitted
        assert copy.get_params() == fitted.get_params() and repr(copy) == repr(fitted)
        assert copy.learned_attributes() == []


def test_set_params_returns_self_and_refuses_unknown_names(case):
    model = case.cls()
    name, value = next(iter(case.params.items()))
    assert model.set_params(**{name: value}) is model and getattr(model, name) is value
    with pytest.raises(ValueError, match="invalid parameter 'no_such_parameter'") as error:
        model.set_params(no_such_parameter=1)
    assert isinstance(error.value, ParameterError) and name in str(error.value)  # the valid names listed


def test_fit_returns_self_and_learns_only_attributes_ending_in_underscore(case):
    data = case.data()
    model = case.cls(**case.params)
    assert model.learned_attributes() == []
    with pytest.raises(NotFittedError, match=f"this {case.cls.__name__} is not fitted yet"):
        case.use(model, data)
    before = set(vars(model))
    assert model.fit(data) is model
    added = set(vars(model)) - before
    assert added and all(name.endswith("_") and not name.startswith("_") for name in added)
    assert sorted(model.learned_attributes()) == sorted(added)
    case.use(model, data)  # fitted now
    assert model.get_params() == case.cls(**case.params).get_params()  # fit leaves the hyperparameters


def test_out_of_range_hyperparameters_are_refused_by_fit(case):
    data = case.data()
    for bad in case.bad:
        model = case.cls(**{**case.params, **bad})  # __init__ only stores
        with pytest.raises(ValueError) as error:
            model.fit(data)
        assert isinstance(error.value, InputError) and len(error.value.problems) == 1, bad
        assert next(iter(bad)) in error.value.problems[0]
        assert model.learned_attributes() == []


def test_the_same_random_state_learns_the_same_model(case):
    data = case.data()
    first = learned(case.cls(**case.params).fit(data))
    second = learned(case.cls(**case.params).fit(data))
    assert same(first, second)


def test_score_is_the_mean_log_density():
    coords = cylindrical_coords()
    dist = CylindricalDistribution().fit(coords, y=None)
    assert dist.score(coords) == pytest.approx(float(np.mean(dist.logpdf(coords))))
    far = coords + [5.0, 0.0, 0.0]
    assert dist.score(far) < dist.score(coords)


def test_a_new_cap_applies_at_the_next_fit():
    dist = CylindricalDistribution().fit(cylindrical_coords())
    assert dist.kappa_ > 5.0
    assert dist.set_params(kappa_max=5.0).kappa_ > 5.0  # set_params does not refit
    assert dist.fit(cylindrical_coords()).kappa_ == 5.0
