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
COLUMNS = ("protocol", "model", "pa", "tp", "fold", "accuracy", "raw_accuracy", "n_objects")
PROTOCOLS = ("loof", "stf")
# Caps on the work a dataset asks for. The 210 KTH scenes used by the paper hold 25 classes and 19,116
# ordered object pairs (a fit: 6 s); every class pair with enough samples gets its own mixture.
MAX_CLASSES = 100
MAX_TRAINING_PAIRS = 500_000
MAX_FOLDS = 100
LEAVE_OUT = 0.3  # LOOF: share of the desks left out per fold
STF_TRAIN = 0.6  # STF: share of each desk's scenes, in time order, used for training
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
    fold_index: int,
) -> list[dict]:  # fmt: skip
    """Fit SM and the QSR model on the training share, label every test scene at every PA."""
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
    prepared = []
    for desk in split.test:
        truth = np.array([index[c] for c in desk.classes], dtype=np.intp)
        potentials = {v: qualitative.pair_potentials(desk, v) for v in COMBINATIONS}
        prepared.append((desk, truth, metric.log_tables(desk), potentials))
    rows = []
    for pa_index, pa in enumerate(pas):
        # The same perception draws for every model and every TP of this fold: paired comparisons.
        rng = np.random.default_rng(np.random.SeedSequence([seed, protocol_index, fold_index, pa_index, 7]))
        correct = dict.fromkeys(MODELS, 0)
        raw = total = 0
        for desk, truth, tables, potentials in prepared:
            reported, confidences = simulate(truth, len(classes), pa / 100, rng)
            log_conf = log_confidences(confidences)
            raw += int((reported == truth).sum())
            total += len(truth)
            correct["SM"] += int((metric.label(desk, log_conf, tables)[0] == truth).sum())
            for variant in COMBINATIONS:
                labels = qualitative.label(desk, log_conf, potentials[variant])[0]
                correct[variant] += int((labels == truth).sum())
        for model in MODELS:
            rows.append(
                {
                    "protocol": protocol,
                    "model": model,
                    "pa": _number(pa),
                    "tp": _number(tp),
                    "fold": split.fold,
                    "accuracy": correct[model] / total,
                    "raw_accuracy": raw / total,
                    "n_objects": total,
                }  # fmt: skip
            )
    return rows


def evaluate_collecting_warnings(*args) -> tuple[list[dict], list[str]]:
    """:func:`evaluate`, and the library warnings it raised as ``Category: message`` lines.

    A joblib worker is another process: its warnings would be printed there in Python's multi-line
    format, once per worker; they go back to the command with the rows instead.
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
    search: str = "restarts",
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
                tasks.append(task(protocol, split, tp, pas, classes, seed, search, fold_index))
    return tasks


def run_experiment(
    tasks: list, n_jobs: int = 2, on_task: Callable[[], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> list[dict]:  # fmt: skip
    """Run the tasks in parallel (joblib); the rows sorted by protocol, model, PA, TP and fold.

    ``on_warning`` gets each distinct warning the tasks raised, once.
    """
    from joblib import Parallel

    rows: list[dict] = []
    seen: set[str] = set()
    for result, warned in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(tasks):
        rows.extend(result)
        for text in warned:
            if text not in seen and on_warning is not None:
                on_warning(text)
            seen.add(text)
        if on_task is not None:
            on_task()
    order = {m: i for i, m in enumerate(MODELS)}
    rows.sort(
        key=lambda r: (PROTOCOLS.index(r["protocol"]), order[r["model"]], r["pa"], r["tp"], str(r["fold"]))
    )
    return rows


def results_csv(rows: list[dict]) -> str:
    lines = [",".join(COLUMNS)]
    for row in rows:
        cells = [f"{row[c]:.6f}" if c in ("accuracy", "raw_accuracy") else str(row[c]) for c in COLUMNS]
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"
