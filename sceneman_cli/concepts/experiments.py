"""docs/concepts.md's tables (the paper's Tables 2 and 3, with baselines) and maps: ``make concepts-tables``.

``python -m sceneman_cli.concepts.experiments sim|emlab [--seeds 3] [--json out.json]`` prints markdown.

* ``sim``: per seed, a simulated home of 2,000 steps; 60 word steps are held out entirely (the test set),
  the models learn from the rest. Scores: the place word of each held-out step from its objects alone
  (Table 2) and from position + objects; the top-3 objects of each place word against the simulator's
  truth (Table 3); ARI / NMI of the training steps' concepts against their true places.
* ``emlab``: the real office run; its 43 word steps are split into 4 folds; each fold's words are hidden
  (the steps stay, with their positions and objects) and predicted by a model learned from the rest.
  Repeated for several seeds (fold split and sampler); mean and spread over the seeds.

Models: the proposed one (plain and depth-weighted bag of objects), "words + position" (objects off),
"objects + words" (positions off: a mixture of multinomials over both bags, the topic-model baseline's
role), the default with the paper's heading prior (``heading_spread=0``), and the nearest
labelled step in (x, y); on the simulated home's clustering also k-means on (x, y) told the true number of
places and the words-only mixture.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from joblib import delayed

from sceneman_cli.concepts.model import PAPER, SpatialConcepts
from sceneman_cli.concepts.scores import (
    _subset,
    clustering_scores,
    model_top_objects,
    nearest_labelled_objects,
    nearest_labelled_phrases,
    top_k_accuracy,
    word_accuracy,
)
from sceneman_cli.concepts.steps import Step, split_steps, to_arrays
from sceneman_cli.errors import SceneManError
from sceneman_cli.parallel import SCHEDULER_HELP, check_workers, run_tasks

MODELS = {
    "default": {"depth_weighting": False},
    "default, words + position only": {"modalities": ("position", "words")},
    "default, heading prior psi0": {"depth_weighting": False, "heading_spread": 0.0},
    "paper, BoO": {**PAPER, "depth_weighting": False},
    "paper, weighted BoO": {**PAPER, "depth_weighting": True},
    "paper, words + position only": {**PAPER, "modalities": ("position", "words")},
    "paper, objects + words, no position": {
        **PAPER,
        "modalities": ("objects", "words"),
        "depth_weighting": False,
    },
}
# On SpCoDataset logs: the concept models against k-means (told the true number of places) and two
# words-only baselines: the default model with its word modality alone (a mixture of multinomials with
# the background word distribution) and grouping the steps by the longest word they said.
SPCO_MODELS = {
    "default": {},
    "paper": dict(PAPER),
    "words-only mixture": {"modalities": ("words",)},
}
KMEANS = "k-means on positions, true K"
LONGEST_WORD = "longest word"
NEAREST = "nearest labelled step"
CLUSTERING = ("ari", "nmi", "clusters", "main_clusters")
SIM_WORD_SCORES = ("word_from_objects", "word_from_position_objects", "top3_objects", "top3_predicted")


def _nearest_accuracy(train_arrays, test_arrays) -> float:
    rows = [i for i, p in enumerate(test_arrays.phrases) if p]
    predicted = nearest_labelled_phrases(train_arrays, _subset(test_arrays, rows))
    return float(np.mean([p == test_arrays.phrases[i] for p, i in zip(predicted, rows, strict=True)]))


def simulated_run(seed: int, n_steps: int = 2000, n_test: int = 60, n_iter: int = 100) -> dict:
    from sklearn.cluster import KMeans

    from sceneman_cli.concepts.simulate import simulate_home, true_objects

    records, facts = simulate_home(n_steps, seed)
    steps = [Step.model_validate(r) for r in records]
    named = [i for i, s in enumerate(steps) if s.words]
    rng = np.random.default_rng(seed)
    test_rows = set(rng.choice(named, size=min(n_test, len(named) // 2), replace=False).tolist())
    train = [s for i, s in enumerate(steps) if i not in test_rows]
    test = [steps[i] for i in sorted(test_rows)]
    truth = {f"the front of {place}": true_objects(place) for place in facts["places"]}
    placed = [i for i, s in enumerate(train) if s.place]
    places = [train[i].place for i in placed]
    out = {}
    for name, options in MODELS.items():
        model = SpatialConcepts(random_state=seed, n_iter=n_iter, **options).fit(train)
        test_arrays = model.arrays(test)
        cues = tuple(m for m in model.modalities if m != "words")
        seen = "objects" in cues
        scores = clustering_scores(places, model.assignments_[placed])
        top3 = top_k_accuracy(model_top_objects(model, list(truth)), truth) if seen else None
        out[name] = {
            "word_from_objects": word_accuracy(model, test_arrays, ("objects",))["accuracy"]
            if seen
            else None,
            "word_from_position_objects": word_accuracy(model, test_arrays, cues)["accuracy"],
            "top3_objects": top3["accuracy"] if seen else None,
            "top3_predicted": top3["predicted"] if seen else None,
            **{k: scores[k] for k in CLUSTERING},
        }
    train_arrays = to_arrays(train, depth_weighting=False)
    test_arrays = to_arrays(test, labels=train_arrays.labels, vocabulary=train_arrays.vocabulary)
    scores = clustering_scores(places, nearest_labelled_phrases(train_arrays, _subset(train_arrays, placed)))
    top3 = top_k_accuracy(nearest_labelled_objects(train_arrays), truth)
    out[NEAREST] = {
        "word_from_objects": None,
        "word_from_position_objects": _nearest_accuracy(train_arrays, test_arrays),
        "top3_objects": top3["accuracy"],
        "top3_predicted": top3["predicted"],
        **{k: scores[k] for k in CLUSTERING},
    }
    # the clustering baselines, on the same training steps (transit included, as the models see them)
    xy = np.array([[s.x, s.y] for s in train])
    kmeans = KMeans(n_clusters=len(set(places)), n_init=10, random_state=seed).fit(xy)
    words_only = SpatialConcepts(random_state=seed, n_iter=n_iter, modalities=("words",)).fit(train)
    for name, labels in ((KMEANS, kmeans.labels_), ("words-only mixture", words_only.assignments_)):
        scores = clustering_scores(places, np.asarray(labels)[placed])
        out[name] = {**dict.fromkeys(SIM_WORD_SCORES), **{k: scores[k] for k in CLUSTERING}}
    out["_truth"] = truth
    out["_sizes"] = {"train": len(train), "test": len(test), "train_word_steps": len(named) - len(test)}
    return out


EMLAB_FOLDS = 4


def emlab_fold(steps: list[Step], seed: int, fold_index: int, folds: int = EMLAB_FOLDS, n_iter: int = 100):
    """One fold of :func:`emlab_run`: every model's hits on the fold's hidden words, and whether each
    hidden name was said in training. The fold split is drawn from ``seed`` alone, so the folds of one
    seed can run anywhere, in any order."""
    named = [i for i, s in enumerate(steps) if s.words]
    rng = np.random.default_rng(seed)
    hidden = set(np.array_split(rng.permutation(named), folds)[fold_index].tolist())
    hits: dict[str, list[bool]] = {}
    train = [s.model_copy(update={"words": None}) if i in hidden else s for i, s in enumerate(steps)]
    test = [steps[i] for i in sorted(hidden)]
    train_phrases = {" ".join(s.words[0].casefold().split()) for s in train if s.words}
    learnable = [" ".join(s.words[0].casefold().split()) in train_phrases for s in test]
    for name, options in MODELS.items():
        if name == "paper, weighted BoO":
            continue  # the EMLab objects have no depth
        model = SpatialConcepts(random_state=seed, n_iter=n_iter, **options).fit(train)
        use = tuple(m for m in model.modalities if m != "words")
        cues = {name: use}
        if "objects" in use and len(use) > 1:
            cues[f"{name} (objects only)"] = ("objects",)
        data = model.arrays(test)
        for label, cue in cues.items():
            result = word_accuracy(model, data, cue)
            hits.setdefault(label, []).extend(p["true"] == p["predicted"] for p in result["predictions"])
    train_arrays = to_arrays(train)
    test_arrays = to_arrays(test, labels=train_arrays.labels, vocabulary=train_arrays.vocabulary)
    rows = list(range(test_arrays.n))
    predicted = nearest_labelled_phrases(train_arrays, test_arrays)
    hits[NEAREST] = [p == test_arrays.phrases[i] for p, i in zip(predicted, rows, strict=True)]
    return hits, learnable


def emlab_run(steps: list[Step], seed: int, folds: int = EMLAB_FOLDS, n_iter: int = 100) -> dict:
    return emlab_result([emlab_fold(steps, seed, k, folds, n_iter) for k in range(folds)])


def emlab_result(fold_results: list) -> dict:
    """One seed's figures from its folds' :func:`emlab_fold` results, in fold order."""
    hits: dict[str, list[bool]] = {}
    learnable: list[bool] = []
    for fold_hits, fold_learnable in fold_results:
        for name, fold_hit in fold_hits.items():
            hits.setdefault(name, []).extend(fold_hit)
        learnable += fold_learnable
    result = {name: float(np.mean(v)) for name, v in hits.items()}
    result["_learnable"] = float(np.mean(learnable))
    return result


def spco_run(steps: list[Step], seed: int, hidden_share: float = 0.25, n_iter: int = 100) -> dict:
    """One seed on a labelled log: ARI / NMI / number of concepts of every model against the true
    places, and the held-out name accuracy (a seeded ``hidden_share`` of the steps lose their words; a
    predicted utterance is right when the training steps that said it were mostly at the step's true
    place, so that "ここ が げんかん" and "げんかん です" both name the entrance)."""
    from sklearn.cluster import KMeans

    places = [s.place for s in steps]
    out: dict[str, dict] = {}
    for name, options in SPCO_MODELS.items():
        model = SpatialConcepts(random_state=seed, n_iter=n_iter, **options).fit(steps)
        out[name] = clustering_scores(places, model.assignments_)
    xy = np.array([[s.x, s.y] for s in steps])
    kmeans = KMeans(n_clusters=len(set(places)), n_init=10, random_state=seed).fit(xy)
    out[KMEANS] = clustering_scores(places, kmeans.labels_)
    out[LONGEST_WORD] = clustering_scores(places, [_longest_word(s) for s in steps])
    records = [s.model_dump() for s in steps]
    train_records, test_records = split_steps(records, hidden_share, seed, keep_steps=True)
    train = [Step.model_validate(r) for r in train_records]
    test = [Step.model_validate(r) for r in test_records]
    place_of = _majority_place(train)
    truth = [s.place for s in test]
    for name in ("default", "paper"):
        model = SpatialConcepts(random_state=seed, n_iter=n_iter, **SPCO_MODELS[name]).fit(train)
        result = word_accuracy(model, model.arrays(test), ("position", "objects"))
        out[name]["name_accuracy"] = _place_hits(result["predictions"], place_of, truth)
    train_arrays = to_arrays(train)
    test_arrays = to_arrays(test, labels=train_arrays.labels, vocabulary=train_arrays.vocabulary)
    predicted = nearest_labelled_phrases(train_arrays, test_arrays)
    out[NEAREST] = {
        "name_accuracy": float(np.mean([place_of.get(p) == t for p, t in zip(predicted, truth, strict=True)]))
    }
    return out


def _longest_word(step: Step) -> str:
    """The step's longest word (the first of equal length); a step without words is its own group."""
    words = " ".join(step.words or ()).split()
    return max(words, key=len) if words else f"<silent {step.t}>"


def _majority_place(steps: list[Step]) -> dict[str, str]:
    from collections import Counter

    from sceneman_cli.concepts.steps import phrase_key

    said: dict[str, Counter] = {}
    for s in steps:
        if s.words:
            said.setdefault(phrase_key(s.words[0]), Counter())[s.place] += 1
    return {phrase: counts.most_common(1)[0][0] for phrase, counts in said.items()}


def _place_hits(predictions: list[dict], place_of: dict[str, str], truth: list) -> float:
    return float(
        np.mean([place_of.get(p["predicted"]) == t for p, t in zip(predictions, truth, strict=True)])
    )


def _median(values: list, digits: int = 2) -> str:
    """median [min, max]"""
    values = [v for v in values if v is not None]
    if not values:
        return "—"
    low, mid, high = np.percentile(values, [0, 50, 100])
    return f"{mid:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


SPCO_COLUMNS = (
    ("ari", "default"), ("ari", "paper"), ("ari", "words-only mixture"), ("ari", LONGEST_WORD),
    ("ari", KMEANS),
    ("nmi", "default"), ("nmi", "paper"), ("nmi", KMEANS),
    ("clusters", "default"), ("clusters", "paper"),
    ("name_accuracy", "default"), ("name_accuracy", "paper"), ("name_accuracy", NEAREST),
)  # fmt: skip
SPCO_HEADERS = ("ARI default", "ARI paper", "ARI words-only", "ARI longest word", "ARI k-means (true K)",
                "NMI default", "NMI paper", "NMI k-means", "concepts default", "concepts paper",
                "names default", "names paper", "names nearest step")  # fmt: skip


def spco_table(
    logs: dict[str, list[Step]], seeds: int, n_iter: int = 100, jobs: int = 1, scheduler: str | None = None
) -> tuple[str, dict]:
    """Markdown, one row per log: median [min, max] over the seeds of every model's figures. The
    (log, seed) runs go to ``jobs`` processes or the dask cluster at ``scheduler``."""
    lines = [
        "| log (true places) | " + " | ".join(SPCO_HEADERS) + " |",
        "|---" * (len(SPCO_HEADERS) + 1) + "|",
    ]
    tasks = [
        delayed(spco_run)(steps, seed, n_iter=n_iter) for steps in logs.values() for seed in range(seeds)
    ]
    done = iter(run_tasks(tasks, jobs, scheduler))
    results = {}
    for log, steps in logs.items():
        runs = [next(done) for _ in range(seeds)]
        results[log] = runs
        cells = [_median([r[name].get(key) for r in runs], digits=0 if key == "clusters" else 2)
                 for key, name in SPCO_COLUMNS]  # fmt: skip
        lines.append(f"| {log} ({len({s.place for s in steps})}) | " + " | ".join(cells) + " |")
    return "\n".join(lines), results


def _cell(values: list) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "—"
    if len(values) == 1:
        return f"{values[0]:.3f}"
    return f"{np.mean(values):.3f} ± {np.std(values, ddof=1):.3f}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("which", choices=["sim", "emlab", "spco"])
    parser.add_argument("logs", nargs="*", help="spco: step files from `concepts import-spco` (with places)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--iterations", type=int, default=100, help="Gibbs sweeps of every fit.")
    parser.add_argument(
        "--steps", default="../shared/datasets/spco_emlab", help="EMLab folder or steps JSONL"
    )
    parser.add_argument("--json", default=None, help="Also write every figure to this JSON file.")
    parser.add_argument("--png", default=None, help="spco: also draw the ARI per log to this PNG.")
    parser.add_argument(
        "--jobs", "-j", type=int, default=1, help="Local worker processes for the seeds and folds."
    )
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS", help=SCHEDULER_HELP)
    args = parser.parse_args(argv)
    try:
        check_workers(args.jobs, args.scheduler)
        _tables(args)
    except SceneManError as exc:
        for problem in exc.problems:
            print(f"{parser.prog}: error: {problem}", file=sys.stderr)
        raise SystemExit(int(exc.status)) from None


def _tables(args) -> None:
    start = time.time()

    def runs_of(tasks: list) -> list:
        return list(run_tasks(tasks, args.jobs, args.scheduler))

    if args.which == "spco":
        from pathlib import Path

        from sceneman_cli.concepts.steps import read_steps

        logs = {Path(p).stem: read_steps(p) for p in args.logs}
        table, runs = spco_table(logs, args.seeds, args.iterations, args.jobs, args.scheduler)
        print(table)
        if args.png:
            from sceneman_cli.concepts.plotting import plot_log_scores

            plot_log_scores(runs, [*SPCO_MODELS, LONGEST_WORD, KMEANS], args.png)
    elif args.which == "sim":
        runs = runs_of([delayed(simulated_run)(seed, n_iter=args.iterations) for seed in range(args.seeds)])
        names = [*MODELS, NEAREST, KMEANS, "words-only mixture"]
        columns = [("word_from_objects", "place word from objects (Table 2)"),
                   ("word_from_position_objects", "place word from position + objects"),
                   ("top3_objects", "top-3 objects per word (Table 3)"), ("ari", "ARI"), ("nmi", "NMI"),
                   ("clusters", "concepts"),
                   ("main_clusters", "concepts with ≥ 1 % of the place steps")]  # fmt: skip
        print(f"| model ({args.seeds} seeds, mean ± sd) | " + " | ".join(c[1] for c in columns) + " |")
        print("|---" * (len(columns) + 1) + "|")
        for name in names:
            print(
                f"| {name} | " + " | ".join(_cell([r[name][key] for r in runs]) for key, _ in columns) + " |"
            )
        print(f"\nsizes: {runs[0]['_sizes']}\n")
        shown = [n for n in names if runs[0][n]["top3_predicted"] is not None]
        print("| place word (seed 0) | " + " | ".join(shown) + " | truth |")
        print("|---" * (len(shown) + 2) + "|")
        for word, objects in runs[0]["_truth"].items():
            cells = [", ".join(runs[0][n]["top3_predicted"].get(word, ["(never heard)"])) for n in shown]
            print(f"| {word} | " + " | ".join(cells) + f" | {', '.join(objects)} |")
    else:
        from pathlib import Path

        from sceneman_cli.concepts.emlab import read_emlab
        from sceneman_cli.concepts.steps import read_steps

        source = Path(args.steps)
        steps = (
            read_steps(source) if source.is_file() else [Step.model_validate(s) for s in read_emlab(source)]
        )
        folds = runs_of([delayed(emlab_fold)(steps, seed, k, n_iter=args.iterations)
                         for seed in range(args.seeds) for k in range(EMLAB_FOLDS)])  # fmt: skip
        runs = [emlab_result(folds[i : i + EMLAB_FOLDS]) for i in range(0, len(folds), EMLAB_FOLDS)]
        print(f"| model | held-out word accuracy ({args.seeds} seeds, mean ± sd) |")
        print("|---|---|")
        for name in [k for k in runs[0] if not k.startswith("_")]:
            print(f"| {name} | {_cell([r[name] for r in runs])} |")
        ceiling = _cell([r["_learnable"] for r in runs])
        print(f"| (share of held-out words whose name occurs in training) | {ceiling} |")
    print(f"\nwall time {time.time() - start:.0f} s", file=sys.stderr)
    if args.json:
        from sceneman_cli.fileio import write_atomic

        write_atomic(args.json, json.dumps(runs, indent=2) + "\n")


if __name__ == "__main__":
    main()
