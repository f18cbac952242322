"""Scores of a learned model on steps: held-out place words (Table 2), objects from a place word against a
known truth (Table 3), and the concepts against true places (ARI / NMI, scikit-learn); and the nearest
labelled step baseline."""

from __future__ import annotations

from collections import Counter

import numpy as np

from sceneman_cli.concepts.model import SpatialConcepts
from sceneman_cli.concepts.steps import Step, StepArrays, phrase_key
from sceneman_cli.errors import InputError, SceneManError

CUES = {
    "position+objects": ("position", "objects"),
    "objects": ("objects",),
    "position": ("position",),
}


def word_accuracy(model: SpatialConcepts, data: StepArrays, use) -> dict:
    """Accuracy of the most probable known utterance for each step that carries words."""
    rows = [i for i, p in enumerate(data.phrases) if p]
    if not rows:
        return {"n": 0, "accuracy": None}
    log_post = model.concept_log_posterior(_subset(data, rows), use=use)
    predicted = [model.phrases_[i] for i in model.phrase_posterior(log_post).argmax(axis=1)]
    truth = [data.phrases[i] for i in rows]
    hits = sum(p == t for p, t in zip(predicted, truth, strict=True))
    unseen = sum(t not in model.phrases_ for t in truth)
    return {"n": len(rows), "correct": hits, "accuracy": hits / len(rows), "phrases_never_learned": unseen,
            "predictions": [{"t": int(data.t[i]), "true": t, "predicted": p}
                            for i, t, p in zip(rows, truth, predicted, strict=True)]}  # fmt: skip


def _subset(data: StepArrays, rows: list[int]) -> StepArrays:
    return StepArrays(
        t=data.t[rows], position=data.position[rows], has_heading=data.has_heading[rows],
        objects=data.objects[rows], words=data.words[rows], labels=data.labels, vocabulary=data.vocabulary,
        phrases=[data.phrases[i] for i in rows], places=[data.places[i] for i in rows],
    )  # fmt: skip


# A concept holding fewer of the labelled steps than this share is a stray (a drive's concept taking the
# odd edge step of a place), not a place of its own.
MAIN_CLUSTER_SHARE = 0.01


def clustering_scores(labels_true: list, labels_pred) -> dict:
    from sklearn.metrics import adjusted_rand_score, normalized_mutual_info_score

    _, sizes = np.unique(np.asarray(labels_pred), return_counts=True)
    return {
        "n": len(labels_true),
        "ari": float(adjusted_rand_score(labels_true, labels_pred)),
        "nmi": float(normalized_mutual_info_score(labels_true, labels_pred)),
        "clusters": len(sizes),
        "main_clusters": int((sizes >= MAIN_CLUSTER_SHARE * len(labels_true)).sum()),
        "places": len(set(labels_true)),
    }


def top_k_accuracy(predicted: dict[str, list[str]], truth: dict[str, list[str]]) -> dict:
    """Mean |predicted top-k ∩ true top-k| / k over the places (the paper's Table 3 accuracy rate)."""
    per_place = {p: len(set(predicted[p]) & set(truth[p])) / len(truth[p]) for p in truth if p in predicted}
    return {"accuracy": float(np.mean(list(per_place.values()))) if per_place else None,
            "per_place": per_place, "predicted": predicted}  # fmt: skip


def model_top_objects(model: SpatialConcepts, phrases: list[str], k: int = 3) -> dict[str, list[str]]:
    out = {}
    for text in phrases:
        try:
            concepts, _ = model.concepts_given_words(text)
        except SceneManError:  # no place word in it
            continue
        probs = model.objects_given_concepts(concepts)
        out[text] = [model.labels_[i] for i in np.argsort(-probs, kind="stable")[:k]]
    return out


def evaluate(
    model: SpatialConcepts, steps: list[Step], truth: dict | None = None, truth_source: str = "truth"
) -> dict:
    """Everything ``concepts eval`` reports; parts that the steps cannot support are null.

    ``truth_source`` names the truth in errors (its file)."""
    data = model.arrays(steps)
    report: dict = {"steps": data.n, "word_steps": sum(p is not None for p in data.phrases)}
    if data.ignored:
        report["ignored"] = dict(sorted(data.ignored.items(), key=lambda kv: -kv[1])[:20])
    if model.phrases_:
        report["word_accuracy"] = {name: word_accuracy(model, data, use) for name, use in CUES.items()}
    else:
        report["word_accuracy"] = None
    placed = [i for i, p in enumerate(data.places) if p is not None]
    if placed:
        predicted = model.predict(_subset(data, placed))
        report["clustering"] = clustering_scores([data.places[i] for i in placed], predicted)
    if truth is not None:
        wanted = truth_objects(truth, truth_source)
        report["objects_from_words"] = top_k_accuracy(model_top_objects(model, list(wanted)), wanted)
    return report


def truth_objects(truth, source: str) -> dict[str, list[str]]:
    """{place word: its true top objects} from the simulator's truth; errors name the file and field."""
    places = truth.get("places") if isinstance(truth, dict) else None
    if not isinstance(places, dict) or not all(
        isinstance(v, dict) and "phrase" in v and "objects" in v for v in places.values()
    ):
        raise InputError(
            f"{source}: expected simulator truth {{'places': {{name: {{'phrase': ..., "
            "'objects': [...]}}} (from `concepts simulate --truth`)"
        )
    wanted = {}
    for name, place in places.items():
        where = f"{source}: places.{name[:40]}"
        phrase, objects = place["phrase"], place["objects"]
        if not (isinstance(phrase, str) and phrase_key(phrase)):
            raise InputError(f"{where}.phrase: expected a place word (got {_shown(phrase)})")
        if not (isinstance(objects, list) and objects and all(isinstance(o, str) for o in objects)):
            raise InputError(
                f"{where}.objects: expected a non-empty list of object labels (got {_shown(objects)})"
            )
        wanted[phrase_key(phrase)] = list(objects)
    return wanted


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


# ---------------------------------------------------------------------- nearest labelled step baseline
def nearest_labelled_phrases(train: StepArrays, test: StepArrays) -> list[str | None]:
    """Each test step gets the utterance of the closest (x, y) training step that carries one."""
    from scipy.spatial import cKDTree

    rows = [i for i, p in enumerate(train.phrases) if p]
    if not rows:
        return [None] * test.n
    _, nearest = cKDTree(train.position[rows, :2]).query(test.position[:, :2])
    return [train.phrases[rows[j]] for j in np.atleast_1d(nearest)]


def nearest_labelled_objects(train: StepArrays, k: int = 3) -> dict[str, list[str]]:
    """Top objects of each utterance: the summed bags of the training steps that carry it."""
    sums: dict[str, np.ndarray] = {}
    for i, p in enumerate(train.phrases):
        if p:
            sums[p] = sums.get(p, 0) + train.objects[i].toarray().ravel()
    return {p: [train.labels[j] for j in np.argsort(-s, kind="stable")[:k]] for p, s in sums.items()}


def phrase_counts(data: StepArrays) -> Counter:
    return Counter(p for p in data.phrases if p)
