"""The README's tables (the paper's Tables 2 and 3, with baselines) and maps: ``make concepts-tables``.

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
role), and the nearest labelled step in (x, y).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from sceneman_cli.concepts.evaluation import (
    _subset,
    clustering_scores,
    model_top_objects,
    nearest_labelled_objects,
    nearest_labelled_phrases,
    top_k_accuracy,
    word_accuracy,
)
from sceneman_cli.concepts.model import SpatialConcepts
from sceneman_cli.concepts.steps import Step, to_arrays

MODELS = {
    "proposed, BoO": {"depth_weighting": False},
    "proposed, weighted BoO": {"depth_weighting": True},
    "words + position only": {"modalities": ("position", "words")},
    "objects + words, no position": {"modalities": ("objects", "words"), "depth_weighting": False},
}
NEAREST = "nearest labelled step"
CLUSTERING = ("ari", "nmi", "clusters")


def _nearest_accuracy(train_arrays, test_arrays) -> float:
    rows = [i for i, p in enumerate(test_arrays.phrases) if p]
    predicted = nearest_labelled_phrases(train_arrays, _subset(test_arrays, rows))
    return float(np.mean([p == test_arrays.phrases[i] for p, i in zip(predicted, rows, strict=True)]))


def simulated_run(seed: int, n_steps: int = 2000, n_test: int = 60, n_iter: int = 100) -> dict:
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
    out["_truth"] = truth
    out["_sizes"] = {"train": len(train), "test": len(test), "train_word_steps": len(named) - len(test)}
    return out


def emlab_run(steps: list[Step], seed: int, folds: int = 4) -> dict:
    named = [i for i, s in enumerate(steps) if s.words]
    rng = np.random.default_rng(seed)
    splits = np.array_split(rng.permutation(named), folds)
    hits: dict[str, list[bool]] = {}
    learnable = []
    for fold in splits:
        hidden = set(fold.tolist())
        train = [s.model_copy(update={"words": None}) if i in hidden else s for i, s in enumerate(steps)]
        test = [steps[i] for i in sorted(hidden)]
        train_phrases = {" ".join(s.words[0].casefold().split()) for s in train if s.words}
        learnable += [" ".join(s.words[0].casefold().split()) in train_phrases for s in test]
        for name, options in MODELS.items():
            if name == "proposed, weighted BoO":
                continue  # the EMLab objects have no depth
            model = SpatialConcepts(random_state=seed, **options).fit(train)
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
        hits.setdefault(NEAREST, []).extend(
            p == test_arrays.phrases[i] for p, i in zip(predicted, rows, strict=True)
        )
    result = {name: float(np.mean(v)) for name, v in hits.items()}
    result["_learnable"] = float(np.mean(learnable))
    return result


def _cell(values: list) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "—"
    if len(values) == 1:
        return f"{values[0]:.3f}"
    return f"{np.mean(values):.3f} ± {np.std(values, ddof=1):.3f}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("which", choices=["sim", "emlab"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument(
        "--steps", default="../shared/datasets/spco_emlab", help="EMLab folder or steps JSONL"
    )
    parser.add_argument("--json", default=None, help="Also write every figure to this JSON file.")
    args = parser.parse_args(argv)
    start = time.time()
    if args.which == "sim":
        runs = [simulated_run(seed) for seed in range(args.seeds)]
        names = [*MODELS, NEAREST]
        columns = [("word_from_objects", "place word from objects (Table 2)"),
                   ("word_from_position_objects", "place word from position + objects"),
                   ("top3_objects", "top-3 objects per word (Table 3)"), ("ari", "ARI"), ("nmi", "NMI"),
                   ("clusters", "concepts")]  # fmt: skip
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
        runs = [emlab_run(steps, seed) for seed in range(args.seeds)]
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
