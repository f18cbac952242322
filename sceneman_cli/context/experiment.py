"""The paper's experiments (Sec. 6.1): LOOF and STF foldings, PA x TP grids, SM and the QSR combinations."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sceneman_cli.context.desks import Desk
from sceneman_cli.context.features import COMBINATIONS
from sceneman_cli.errors import InputError

MODELS = ("SM", *COMBINATIONS)
COLUMNS = ("protocol", "fusion", "model", "pa", "tp", "fold", "accuracy", "raw_accuracy", "ece", "n_objects")
FUSIONS = ("calibrated", "paper")
CONFUSION_DRAWS = 5  # simulated detections per training object when learning the detector's confusion
PROTOCOLS = ("loof", "stf")
# Caps on the work a dataset asks for. The 210 KTH scenes used by the paper hold 25 classes and 19,116
# ordered object pairs (a fit: 6 s); every class pair with enough samples gets its own mixture.
MAX_CLASSES = 100
MAX_TRAINING_PAIRS = 500_000
MAX_FOLDS = 100
LEAVE_OUT = 0.3  # LOOF: share of the desks left out per fold
STF_TRAIN = 0.6  # STF: share of each desk's scenes, in time order, used for training
_FRACTIONS = ("accuracy", "raw_accuracy", "ece")
_TIME_ORDER = {"morning": 0, "afternoon": 1, "evening": 2}


@dataclass
class Split:
    fold: str
    train: list[Desk]
    test: list[Desk]


def chronological(desks: list[Desk]) -> list[Desk]:
    return sorted(desks, key=lambda d: (d.person, d.date, _TIME_ORDER.get(d.time_of_day, 3), d.source))


def check_dataset(desks: list[Desk], protocols: list[str]) -> list[str]:
    """The classes of the dataset; one-line errors for data the experiments cannot run on."""
    if not desks:
        raise InputError("the dataset holds no scene")
    classes = sorted({c for d in desks for c in d.classes})
    if len(classes) > MAX_CLASSES:
        raise InputError(
            f"the dataset has {len(classes):,} classes, more than the {MAX_CLASSES} a context model learns "
            f"(first ones: {', '.join(classes[:5])})"
        )
    pairs = sum(d.n_objects * (d.n_objects - 1) for d in desks)
    if pairs > MAX_TRAINING_PAIRS:
        raise InputError(
            f"the dataset's {len(desks):,} scenes hold {pairs:,} ordered object pairs, more than the "
            f"{MAX_TRAINING_PAIRS:,} a fit uses; use fewer scenes"
        )
    if len(classes) < 2:
        raise InputError(
            f"the dataset has {len(classes)} class ({', '.join(classes) or 'none'}); "
            "relabelling needs at least 2"
        )
    persons = sorted({d.person for d in desks})
    if "loof" in protocols and len(persons) < 2:
        raise InputError(f"LOOF needs scenes of at least 2 desks (persons); the dataset has {len(persons)}")
    if "stf" in protocols and not any(sum(d.person == p for d in desks) >= 2 for p in persons):
        raise InputError("STF needs a desk with at least 2 scenes (one to train on, one to test)")
    return classes


def loof_splits(desks: list[Desk], folds: int, seed: int) -> list[Split]:
    """Each fold leaves out a random 30 % of the desks (at least one), trains on the rest; folds leave out
    different sets of desks while there are enough sets to choose from."""
    persons = sorted({d.person for d in desks})
    n_out = min(len(persons) - 1, max(1, round(LEAVE_OUT * len(persons))))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0]))
    splits, used = [], set()
    for k in range(folds):
        for _ in range(1000):
            out = frozenset(rng.choice(persons, size=n_out, replace=False).tolist())
            if out not in used:
                break
        used.add(out)
        splits.append(
            Split(str(k), [d for d in desks if d.person not in out], [d for d in desks if d.person in out])
        )
    return splits


def stf_splits(desks: list[Desk]) -> list[Split]:
    """One fold per desk: its first 60 % of scenes in time order train, the last 40 % test."""
    splits = []
    for person in sorted({d.person for d in desks}):
        own = chronological([d for d in desks if d.person == person])
        if len(own) < 2:
            continue
        cut = min(len(own) - 1, max(1, round(STF_TRAIN * len(own))))
        splits.append(Split(person, own[:cut], own[cut:]))
    return splits


def training_share(train: list[Desk], tp: float) -> list[Desk]:
    """The first ``tp`` % of each desk's training scenes in time order (at least one): what a robot has
    seen after that share of its patrols."""
    share = []
    for person in sorted({d.person for d in train}):
        own = chronological([d for d in train if d.person == person])
        share.extend(own[: max(1, math.ceil(tp / 100 * len(own)))])
    return share


def evaluate(
    protocol: str, split: Split, tp: float, pas: list[float], classes: list[str], seed: int, search: str,
    fold_index: int, fusions: tuple[str, ...] = FUSIONS,
) -> list[dict]:  # fmt: skip
    """Fit SM and the QSR model on the training share, label every test scene at every PA with each fusion.

    Rows carry ``_confidence`` and ``_correct`` (the fused posterior's top probability per object and
    whether that label is right) for reliability diagrams; they are not written to the CSV.
    """
    from sceneman_cli.context.fusion import expected_calibration_error
    from sceneman_cli.context.metric import MetricContextModel
    from sceneman_cli.context.perception import log_confidences, simulate
    from sceneman_cli.context.qualitative import QualitativeContextModel

    protocol_index = PROTOCOLS.index(protocol)
    model_seed = int(
        np.random.SeedSequence([seed, protocol_index, fold_index, int(tp * 1000)]).generate_state(1)[0]
    )
    train = training_share(split.train, tp)
    metric = MetricContextModel(random_state=model_seed).fit(train, classes)
    qualitative = QualitativeContextModel(search=search, random_state=model_seed).fit(train, classes)
    index = {c: i for i, c in enumerate(classes)}
    truths = [np.array([index[c] for c in desk.classes], dtype=np.intp) for desk in split.test]
    # The same perception draws for every model, fusion and TP of this fold: paired comparisons.
    draws = []
    for pa_index, pa in enumerate(pas):
        rng = np.random.default_rng(np.random.SeedSequence([seed, protocol_index, fold_index, pa_index, 7]))
        draws.append([simulate(truth, len(classes), pa / 100, rng) for truth in truths])
    outcomes: dict[tuple, list] = {(f, m, k): [] for f in fusions for m in MODELS for k in range(len(pas))}
    calibrated = None
    if "calibrated" in fusions:
        calibrated = Calibration(train, classes, pas, model_seed, search)
    for t, (desk, truth) in enumerate(zip(split.test, truths, strict=True)):
        if "paper" in fusions:
            tables = metric.log_tables(desk)
            potentials = {v: qualitative.pair_potentials(desk, v) for v in COMBINATIONS}
            for k in range(len(pas)):
                log_conf = log_confidences(draws[k][t][1])
                outcomes["paper", "SM", k].append((*metric.label(desk, log_conf, tables), truth))
                for variant in COMBINATIONS:
                    labelled = qualitative.label(desk, log_conf, potentials[variant])
                    outcomes["paper", variant, k].append((*labelled, truth))
            del tables, potentials
        if calibrated is not None:
            for k, posteriors in enumerate(calibrated.posteriors(metric, qualitative, desk, draws, t)):
                for model, posterior in posteriors.items():
                    outcomes["calibrated", model, k].append((posterior.argmax(axis=1), posterior, truth))
    rows = []
    for (fusion, model, k), labelled in outcomes.items():
        predicted, posterior, truth = (np.concatenate(parts) for parts in zip(*labelled, strict=True))
        reported = np.concatenate([d[0] for d in draws[k]])
        confidence = posterior[np.arange(len(predicted)), predicted]
        correct = predicted == truth
        rows.append(
            {
                "protocol": protocol,
                "fusion": fusion,
                "model": model,
                "pa": _number(pas[k]),
                "tp": _number(tp),
                "fold": split.fold,
                "accuracy": float(correct.mean()),
                "raw_accuracy": float((reported == truth).mean()),
                "ece": expected_calibration_error(confidence, correct),
                "n_objects": len(truth),
                "_confidence": confidence,
                "_correct": correct,
            }  # fmt: skip
        )
    return rows


class Calibration:
    """The calibrated fusion's weights for each PA and model, fitted on held-out groups of the training
    scenes (:func:`fusion.inner_splits`), and the detector's confusion learned on the training scenes.

    ``weights[model, k]`` include the final temperature (:func:`fusion.fit_calibrated`), which
    ``temperatures[model, k]`` records."""

    def __init__(self, train: list[Desk], classes: list[str], pas: list[float], seed: int, search: str):
        from sceneman_cli.context.fusion import (
            class_log_prior,
            fit_calibrated,
            inner_splits,
            learn_confusion,
        )
        from sceneman_cli.context.metric import MetricContextModel
        from sceneman_cli.context.perception import simulate
        from sceneman_cli.context.qualitative import QualitativeContextModel

        m = len(classes)
        index = {c: i for i, c in enumerate(classes)}
        self.log_prior = class_log_prior(train, classes)
        truth_all = np.concatenate([[index[c] for c in d.classes] for d in train]).astype(np.intp)
        self.confusions = []
        for k, pa in enumerate(pas):
            rng = np.random.default_rng(np.random.SeedSequence([seed, k, 11]))
            truth = np.tile(truth_all, CONFUSION_DRAWS)
            self.confusions.append(learn_confusion(truth, simulate(truth, m, pa / 100, rng)[0], m))
        # (model, PA) -> per held-out group: its objects' features, detector evidence and true labels.
        collected = {(model, k): [] for model in MODELS for k in range(len(pas))}
        for g, (rest, held_out) in enumerate(inner_splits(train)):
            for groups in collected.values():
                groups.append(([], [], []))
            inner_seed = int(np.random.SeedSequence([seed, g, 13]).generate_state(1)[0])
            metric = MetricContextModel(random_state=inner_seed).fit(rest, classes)
            qualitative = QualitativeContextModel(search=search, random_state=inner_seed).fit(rest, classes)
            prior = class_log_prior(rest, classes)
            for h, desk in enumerate(held_out):
                truth = np.array([index[c] for c in desk.classes], dtype=np.intp)
                detectors = []
                for k, pa in enumerate(pas):
                    rng = np.random.default_rng(np.random.SeedSequence([seed, g, h, k, 17]))
                    detectors.append(self.confusions[k][:, simulate(truth, m, pa / 100, rng)[0]].T)
                for k, features in enumerate(self._features(metric, qualitative, prior, desk, detectors)):
                    for model, x in features.items():
                        xs, detectors_seen, truths = collected[model, k][g]
                        xs.append(x)
                        detectors_seen.append(detectors[k])
                        truths.append(truth)
        self.weights, self.temperatures = {}, {}
        for key, groups in collected.items():
            filled = [tuple(np.concatenate(part) for part in group) for group in groups if group[0]]
            if filled:
                self.weights[key], self.temperatures[key] = fit_calibrated(filled)

    @staticmethod
    def _features(metric, qualitative, log_prior, desk, detectors) -> list[dict[str, np.ndarray]]:
        """Per detector (one per PA): model -> features (n, m, F)."""
        from sceneman_cli.context.fusion import metric_features, qualitative_features, qualitative_tables

        tables = metric.log_tables(desk)
        families = qualitative_tables(qualitative, desk)
        out = []
        for detector in detectors:
            features = {"SM": metric_features(tables, detector, log_prior)}
            tdrc = qualitative_features(families, "TDRC", detector, log_prior)
            for variant, used in COMBINATIONS.items():
                columns = [0] + [1 + COMBINATIONS["TDRC"].index(f) for f in used]
                features[variant] = tdrc[:, :, columns]
            out.append(features)
        return out

    def posteriors(self, metric, qualitative, desk, draws, t) -> list[dict[str, np.ndarray]]:
        """Per PA: model -> fused posterior (n, m) of test scene ``t`` given the perception draws."""
        from sceneman_cli.context.fusion import fuse

        detectors = [self.confusions[k][:, draws[k][t][0]].T for k in range(len(draws))]
        out = []
        for k, features in enumerate(self._features(metric, qualitative, self.log_prior, desk, detectors)):
            fused = {}
            for model, x in features.items():
                # No held-out scene to fit on (one training scene): the detector alone.
                weights = self.weights.get((model, k), np.eye(1 + x.shape[2])[0])
                fused[model] = fuse(x, detectors[k], weights)
            out.append(fused)
        return out


def evaluate_collecting_warnings(*args) -> tuple[list[dict], list[str]]:
    """:func:`evaluate`, and the library warnings it raised as ``Category: message`` lines.

    A worker is another process (joblib's, or a dask cluster's): its warnings would be printed there in
    Python's multi-line format, once per worker; they go back to the command with the rows instead.
    """
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        rows = evaluate(*args)
    return rows, [f"{w.category.__name__}: {w.message}" for w in caught]


def _number(value: float) -> int | float:
    return int(value) if float(value).is_integer() else value


def plan_experiment(
    desks: list[Desk], protocols: list[str], pas: list[float], tps: list[float], folds: int, seed: int,
    search: str = "restarts", fusions: tuple[str, ...] = FUSIONS,
) -> list:  # fmt: skip
    """One joblib task per (protocol, fold, TP), after checking the grid and the dataset."""
    from joblib import delayed

    for pa in pas:
        if not (math.isfinite(pa) and 0 <= pa <= 100):
            raise InputError(f"--pa: perception accuracy must be within [0, 100] (got {pa:g})")
    for tp in tps:
        if not (math.isfinite(tp) and 0 < tp <= 100):
            raise InputError(f"--tp: training share must be within (0, 100] (got {tp:g})")
    if not 1 <= folds <= MAX_FOLDS:
        raise InputError(f"--folds: must be within 1 to {MAX_FOLDS} (got {folds})")
    classes = check_dataset(desks, protocols)
    desks = chronological(desks)
    tasks = []
    for protocol in protocols:
        splits = loof_splits(desks, folds, seed) if protocol == "loof" else stf_splits(desks)
        for fold_index, split in enumerate(splits):
            for tp in tps:
                task = delayed(evaluate_collecting_warnings)
                tasks.append(task(protocol, split, tp, pas, classes, seed, search, fold_index, fusions))
    return tasks


def run_experiment(
    tasks: list, n_jobs: int = 2, on_task: Callable[[], None] | None = None,
    on_warning: Callable[[str], None] | None = None, scheduler: str | None = None,
) -> list[dict]:  # fmt: skip
    """Run the tasks in ``n_jobs`` processes, or on the dask cluster at ``scheduler``; the rows sorted by
    protocol, model, PA, TP and fold.

    ``on_warning`` gets each distinct warning the tasks raised, once.
    """
    from sceneman_cli.parallel import run_tasks

    rows: list[dict] = []
    seen: set[str] = set()
    for result, warned in run_tasks(tasks, n_jobs, scheduler, ordered=False):
        rows.extend(result)
        for text in warned:
            if text not in seen and on_warning is not None:
                on_warning(text)
            seen.add(text)
        if on_task is not None:
            on_task()
    order = {m: i for i, m in enumerate(MODELS)}
    rows.sort(
        key=lambda r: (
            PROTOCOLS.index(r["protocol"]),
            FUSIONS.index(r["fusion"]),
            order[r["model"]],
            r["pa"],
            r["tp"],
            str(r["fold"]),
        )  # fmt: skip
    )
    return rows


def results_csv(rows: list[dict]) -> str:
    lines = [",".join(COLUMNS)]
    for row in rows:
        cells = [f"{row[c]:.6f}" if c in _FRACTIONS else str(row[c]) for c in COLUMNS]
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def summary(rows: list[dict]) -> list[dict]:
    """Mean accuracy over folds per protocol x fusion x TP x PA, raw perception's and each model's, with the
    ECE of each model's posterior pooled over the folds' objects: one record per group, in table order."""
    from sceneman_cli.context.fusion import expected_calibration_error

    groups: dict[tuple, dict[str, list[dict]]] = {}
    for row in rows:
        key = (row["protocol"], row["fusion"], row["tp"], row["pa"])
        groups.setdefault(key, {}).setdefault(row["model"], []).append(row)
    models = [m for m in MODELS if any(r["model"] == m for r in rows)]
    records = []
    for key in sorted(groups, key=lambda k: (PROTOCOLS.index(k[0]), FUSIONS.index(k[1]), k[2], k[3])):
        by_model = groups[key]
        first = next(iter(by_model.values()))
        scores = {}
        for model in models:
            chosen = by_model.get(model)
            if not chosen:  # a model not run on this group: no figures (JSON has no NaN)
                scores[model] = {"accuracy": None, "ece": None}
                continue
            confidence = np.concatenate([r["_confidence"] for r in chosen])
            correct = np.concatenate([r["_correct"] for r in chosen])
            scores[model] = {
                "accuracy": float(np.mean([r["accuracy"] for r in chosen])),
                "ece": expected_calibration_error(confidence, correct),
            }
        protocol, fusion, tp, pa = key
        raw = float(np.mean([r["raw_accuracy"] for r in first]))
        records.append(
            {
                "protocol": protocol,
                "fusion": fusion,
                "tp": tp,
                "pa": pa,
                "raw_accuracy": raw,
                "models": scores,
            }
        )
    return records


def summary_table(records: list[dict]) -> str:
    """:func:`summary` as text: a row per group, a column per model (raw perception first)."""
    models = list(records[0]["models"]) if records else []
    header = f"{'protocol':8} {'fusion':10} {'TP':>5} {'PA':>5} {'raw':>5} " + " ".join(
        f"{m:>5} {'ECE':>5}" for m in models
    )
    lines = [header]
    for record in records:
        cells = []
        for model in models:
            score = {k: float("nan") if v is None else v for k, v in record["models"][model].items()}
            cells.append(f"{score['accuracy']:5.2f} {score['ece']:5.3f}")
        lines.append(
            f"{record['protocol']:8} {record['fusion']:10} {record['tp']:>5g} {record['pa']:>5g} "
            f"{record['raw_accuracy']:5.2f} " + " ".join(cells)
        )
    return "\n".join(lines)
