"""The context model file: both models in one JSON document (numbers and strings only, no pickle).

A loaded file is checked field by field before use: a zero or negative mixture weight, a covariance that is
not positive definite, a non-finite number or a count table of the wrong shape would otherwise make every
posterior uniform (and every object the first class) without a word.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from sceneman_cli.context.metric import MAX_COMPONENTS, MAX_MIN_SAMPLES, MAX_REG_COVAR, MetricContextModel
from sceneman_cli.context.qualitative import MAX_ALPHA, MAX_RESTARTS, SEARCHES, QualitativeContextModel
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import parse_json, read_text, write_atomic

MODEL_KIND = "sceneman.context"
MODEL_VERSION = 1

# What a fitted model holds: `fit` picks at most `max_components` (3) per mixture; features are metres,
# radians and log ratios of a desk (|value| <= 1e4); covariances have `reg_covar` (1e-4) on their diagonal.
# The hyperparameters' ranges are the estimators' own (MAX_COMPONENTS, MAX_ALPHA, ...).
MAX_FEATURE = 1e6
MIN_VARIANCE = 1e-12
MAX_VARIANCE = 1e12
MAX_COUNT = 1e15


def save_models(
    path: str | Path, metric: MetricContextModel, qualitative: QualitativeContextModel, provenance: dict,
    fusion: dict | None = None,
):  # fmt: skip
    """``fusion``: the calibrated fusion's ``detector_accuracy``, ``class_log_prior`` and per model
    ``weights`` (detector first, the final temperature included), as :func:`fusion_section` writes them."""
    document = {
        "kind": MODEL_KIND,
        "version": MODEL_VERSION,
        "classes": metric.classes_,
        "provenance": provenance,
        "metric": metric.to_dict(),
        "qualitative": qualitative.to_dict(),
    }
    if fusion is not None:
        document["fusion"] = fusion
    write_atomic(path, json.dumps(document, separators=(",", ":")) + "\n")


def fusion_section(calibration, detector_accuracy: float, least_likely_scene: float) -> dict:
    """The file's ``fusion`` field from an experiment :class:`Calibration` fitted at one PA, and the
    least likely training scene's :func:`fusion.scene_log_density`."""
    return {
        "detector_accuracy": detector_accuracy,
        "least_likely_scene": least_likely_scene,
        "class_log_prior": calibration.log_prior.tolist(),
        "weights": {model: w.tolist() for (model, _), w in calibration.weights.items()},
    }


def load_fusion(path: str | Path, n_classes: int) -> dict | None:
    """The calibrated fusion's weights of a model file (None: the file has none); numpy arrays."""
    from sceneman_cli.context.experiment import MODELS
    from sceneman_cli.context.features import COMBINATIONS

    data = parse_json(read_text(path), str(path))
    section = data.get("fusion") if isinstance(data, dict) else None
    if section is None:
        return None
    try:
        if not isinstance(section, dict):
            raise Damaged("fusion: must be an object")
        prior = _array(section.get("class_log_prior"), "fusion.class_log_prior", (n_classes,), -1e3, 0)
        weights = _field(section, "weights", dict, "fusion")
        loaded = {}
        for model in MODELS:
            size = 3 + 1 if model == "SM" else 2 + len(COMBINATIONS[model])
            vector = _field(weights, model, list, "fusion.weights")
            loaded[model] = _array(vector, f"fusion.weights.{model}", (size,), 0, 1e6)
        accuracy = _number(section, "detector_accuracy", "fusion", 0, 1)
        least_likely = _number(section, "least_likely_scene", "fusion", -1e12, 1e12)
    except Damaged as exc:
        raise InputError(f"{path}: damaged context model: {exc}") from None
    return {
        "detector_accuracy": accuracy,
        "least_likely_scene": least_likely,
        "class_log_prior": prior,
        "weights": loaded,
    }


def load_models(path: str | Path, random_state=None) -> tuple[MetricContextModel, QualitativeContextModel]:
    data = parse_json(read_text(path), str(path))
    if not isinstance(data, dict) or data.get("kind") != MODEL_KIND:
        raise InputError(f"{path}: not a sceneman context model (expected kind {MODEL_KIND!r})")
    if data.get("version") != MODEL_VERSION:
        raise InputError(f"{path}: context model version {data.get('version')!r}, expected {MODEL_VERSION}")
    try:
        classes = check_classes(data.get("classes"))
        check_metric(_field(data, "metric", dict), classes)
        check_qualitative(_field(data, "qualitative", dict), len(classes))
        metric = MetricContextModel.from_dict(data["metric"], classes)
        qualitative = QualitativeContextModel.from_dict(data["qualitative"], classes, random_state)
    except Damaged as exc:
        raise InputError(f"{path}: damaged context model: {exc}") from None
    except (KeyError, TypeError, ValueError, IndexError, np.linalg.LinAlgError) as exc:
        raise InputError(f"{path}: damaged context model ({type(exc).__name__}: {exc})") from None
    return metric, qualitative


class Damaged(Exception):
    """A field of the model file that a fitted model cannot hold: ``field: what is wrong``."""


def _field(data: dict, key: str, kind: type | tuple[type, ...], where: str = ""):
    name = f"{where}.{key}" if where else key
    if key not in data:
        raise Damaged(f"{name}: missing")
    value = data[key]
    if not isinstance(value, kind) or isinstance(value, bool):  # JSON's true is no number
        raise Damaged(
            f"{name}: must be {_KINDS[kind]} (got {_JSON_KINDS.get(type(value), 'something else')})"
        )
    return value


_KINDS = {
    dict: "an object", list: "a list", int: "an integer", (int, float): "a number",
    (dict, type(None)): "an object or null",
}  # fmt: skip
_JSON_KINDS = {
    dict: "an object", list: "a list", str: "a string", int: "an integer", float: "a number",
    bool: "a boolean", type(None): "null",
}  # fmt: skip


def _integer(data: dict, key: str, where: str, low: int, high: int) -> int:
    value = _field(data, key, int, where)
    if not low <= value <= high:
        raise Damaged(f"{where}.{key}: must be within {low} to {high:,} (got {value})")
    return value


def _number(data: dict, key: str, where: str, low: float, high: float, low_open: bool = False) -> float:
    value = _field(data, key, (int, float), where)
    if not (math.isfinite(value) and (value > low if low_open else value >= low) and value <= high):
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}]"
        raise Damaged(f"{where}.{key}: must be a number within {interval} (got {value!r})")
    return float(value)


def _array(value, where: str, shape: tuple[int, ...], low: float = -math.inf, high: float = math.inf):
    """``value`` as a finite float array of ``shape`` (-1: any length) within [low, high]."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise Damaged(f"{where}: must be an array of numbers of shape {_shape(shape)}") from None
    if array.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, array.shape, strict=True)):
        raise Damaged(f"{where}: must have shape {_shape(shape)} (got {_shape(array.shape)})")
    bad = np.argwhere(~(np.isfinite(array) & (array >= low) & (array <= high)))
    if len(bad):
        index = tuple(int(i) for i in bad[0])
        raise Damaged(
            f"{where}{list(index)}: must be a finite number within [{low:g}, {high:g}] (got {array[index]!r})"
        )
    return array


def _shape(shape) -> str:
    return "(" + ", ".join("k" if s == -1 else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def check_classes(classes) -> list[str]:
    from sceneman_cli.context.experiment import MAX_CLASSES

    if not isinstance(classes, list) or not all(isinstance(c, str) and c for c in classes):
        raise Damaged("classes: must be a list of class names")
    if not 2 <= len(classes) <= MAX_CLASSES:
        raise Damaged(f"classes: must hold 2 to {MAX_CLASSES} classes (got {len(classes)})")
    if len(set(classes)) != len(classes):
        twice = next(c for c in classes if classes.count(c) > 1)
        raise Damaged(f"classes: {twice!r} is named twice")
    return classes


def check_mixture(data, where: str, dim: int) -> None:
    """Weights > 0 summing to 1, finite means, symmetric positive definite covariances of ``dim``."""
    if not isinstance(data, dict):
        raise Damaged(f"{where}: must be an object with weights, means and covariances")
    weights = _array(_field(data, "weights", list, where), f"{where}.weights", (-1,))
    k = len(weights)
    if not 1 <= k <= MAX_COMPONENTS:
        raise Damaged(f"{where}.weights: a mixture has 1 to {MAX_COMPONENTS} components (got {k})")
    if (weights <= 0).any():
        c = int(np.argmax(weights <= 0))
        raise Damaged(f"{where}.weights[{c}]: a component's weight must be > 0 (got {weights[c]:g})")
    if abs(weights.sum() - 1) > 1e-6:
        raise Damaged(f"{where}.weights: must sum to 1 (got {weights.sum():.6g})")
    _array(_field(data, "means", list, where), f"{where}.means", (k, dim), -MAX_FEATURE, MAX_FEATURE)
    covariances = _array(
        _field(data, "covariances", list, where),
        f"{where}.covariances",
        (k, dim, dim),
        -MAX_VARIANCE,
        MAX_VARIANCE,
    )
    for c, matrix in enumerate(covariances):
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise Damaged(f"{where}.covariances[{c}]: must be symmetric")
        low, high = np.linalg.eigvalsh(matrix)[[0, -1]]
        if not (low >= MIN_VARIANCE and high <= MAX_VARIANCE):
            raise Damaged(
                f"{where}.covariances[{c}]: must be positive definite with eigenvalues within "
                f"[{MIN_VARIANCE:g}, {MAX_VARIANCE:g}] (got {low:.3g} to {high:.3g})"
            )


def check_metric(data: dict, classes: list[str]) -> None:
    from sceneman_cli.context.features import OPF_NAMES, SOF_NAMES

    m = len(classes)
    hyper = _field(data, "hyperparameters", dict, "metric")
    if set(hyper) != {"max_components", "min_samples", "reg_covar"}:
        raise Damaged("metric.hyperparameters: must hold max_components, min_samples and reg_covar")
    _integer(hyper, "max_components", "metric.hyperparameters", 1, MAX_COMPONENTS)
    _integer(hyper, "min_samples", "metric.hyperparameters", 1, MAX_MIN_SAMPLES)
    _number(hyper, "reg_covar", "metric.hyperparameters", 0, MAX_REG_COVAR)
    _integer(data, "n_scenes", "metric", 0, int(MAX_COUNT))
    _array(
        _field(data, "class_scene_counts", list, "metric"), "metric.class_scene_counts", (m,), 0, MAX_COUNT
    )
    _array(
        _field(data, "pair_scene_counts", list, "metric"), "metric.pair_scene_counts", (m, m), 0, MAX_COUNT
    )
    check_mixture(
        _field(data, "background_object", dict, "metric"), "metric.background_object", len(SOF_NAMES)
    )
    if _field(data, "background_pair", (dict, type(None)), "metric") is not None:
        check_mixture(data["background_pair"], "metric.background_pair", len(OPF_NAMES))
    for name, mixture in _field(data, "object_models", dict, "metric").items():
        if name not in classes:
            raise Damaged(f"metric.object_models: {name!r} is not one of the model's classes")
        check_mixture(mixture, f"metric.object_models.{name}", len(SOF_NAMES))
    seen = set()
    for k, mixture in enumerate(_field(data, "pair_models", list, "metric")):
        where = f"metric.pair_models[{k}]"
        pair = mixture.get("classes") if isinstance(mixture, dict) else None
        if not (
            isinstance(pair, list)
            and len(pair) == 2
            and all(isinstance(c, str) and c in classes for c in pair)
        ):
            raise Damaged(f"{where}.classes: must be two of the model's classes (got {pair!r})")
        if tuple(pair) in seen:
            raise Damaged(f"{where}.classes: the pair {pair} has two mixtures")
        seen.add(tuple(pair))
        check_mixture(mixture, where, len(OPF_NAMES))


def check_qualitative(data: dict, m: int) -> None:
    from sceneman_cli.context.features import COMBINATIONS, FAMILIES

    hyper = _field(data, "hyperparameters", dict, "qualitative")
    where = "qualitative.hyperparameters"
    if set(hyper) != {"relations", "alpha", "search", "restarts"}:
        raise Damaged(f"{where}: must hold relations, alpha, search and restarts")
    if hyper["relations"] not in COMBINATIONS:
        raise Damaged(
            f"{where}.relations: must be one of {', '.join(COMBINATIONS)} (got {hyper['relations']!r})"
        )
    if hyper["search"] not in SEARCHES:
        raise Damaged(f"{where}.search: must be one of {', '.join(SEARCHES)} (got {hyper['search']!r})")
    _number(hyper, "alpha", where, 0, MAX_ALPHA, low_open=True)
    _integer(hyper, "restarts", where, 0, MAX_RESTARTS)
    boundaries = _array(
        _field(data, "distance_boundaries", list, "qualitative"),
        "qualitative.distance_boundaries",
        (2,),
        0,
        MAX_FEATURE,
    )
    if boundaries[0] > boundaries[1]:
        raise Damaged(f"qualitative.distance_boundaries: must be ascending (got {boundaries.tolist()})")
    counts = _field(data, "counts", dict, "qualitative")
    for family, values in FAMILIES.items():
        if family not in counts:
            raise Damaged(f"qualitative.counts.{family}: missing")
        _array(counts[family], f"qualitative.counts.{family}", (m, m, len(values)), 0, MAX_COUNT)
