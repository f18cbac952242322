"""Cross-modal estimation: place words from a position and objects (eq. 16), objects from a place word
(eq. 17), and navigation goals (a pose with its uncertainty) for an object or a word."""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.concepts.model import SpatialConcepts
from sceneman_cli.concepts.steps import Step
from sceneman_cli.errors import InputError


def _ranked(names: list[str], probs: np.ndarray, top: int, key: str) -> list[dict]:
    order = np.argsort(-probs, kind="stable")[:top]
    return [{key: names[i], "p": round(float(probs[i]), 6)} for i in order]


def _concepts(model: SpatialConcepts, probs: np.ndarray, top: int = 5) -> list[dict]:
    order = np.argsort(-probs, kind="stable")[:top]
    return [{"concept": int(k), "p": round(float(probs[k]), 6)} for k in order if probs[k] > 1e-6]


def pose_of(model: SpatialConcepts, k: int) -> dict:
    """A concept's centre as a pose: (x, y), heading, and their spreads (heading by the delta method)."""
    mean, cov = model.means_[k], model.covariances_[k]
    s, c = mean[2], mean[3]
    resultant = math.hypot(s, c)
    theta = math.atan2(s, c)
    jac = np.array([c, -s]) / max(resultant**2, 1e-12)
    heading_sd = math.sqrt(max(float(jac @ cov[2:, 2:] @ jac), 0.0))
    return {
        "x": round(float(mean[0]), 4),
        "y": round(float(mean[1]), 4),
        "theta": round(theta, 4),
        "sd_x": round(math.sqrt(cov[0, 0]), 4),
        "sd_y": round(math.sqrt(cov[1, 1]), 4),
        "cov_xy": [[round(float(v), 6) for v in row] for row in cov[:2, :2]],
        "sd_theta_deg": round(math.degrees(min(heading_sd, math.pi)), 2),
        "heading_resultant": round(resultant, 4),
    }


def query_step(x: float, y: float, theta: float | None, objects: list[str]) -> Step:
    return Step(t=0, x=x, y=y, theta=theta, objects=objects or None)


def name_place(
    model: SpatialConcepts,
    at: tuple[float, ...] | None,
    objects: list[str],
    top: int = 5,
) -> dict:
    """The place word for a position (and/or seen objects): eq. 16 over known utterances and tokens."""
    if at is None and not objects:
        raise InputError("give --at x,y[,theta] or --object (or both)")
    for label in objects:
        model.label_index(label)
    use = ["objects"] if objects else []
    if at is not None:
        use.append("position")
    x, y, theta = (at + (None,) * 3)[:3] if at is not None else (0.0, 0.0, None)
    data = model.arrays([query_step(x, y, theta, objects)])
    log_post = model.concept_log_posterior(data, use=use)
    phrases = model.phrase_posterior(log_post)[0]
    tokens = model.token_distribution(log_post)[0]
    query = {"objects": objects}
    if at is not None:
        query.update(x=x, y=y, theta=theta)
    return {
        "query": query,
        "name": model.phrases_[int(np.argmax(phrases))],
        "phrases": _ranked(model.phrases_, phrases, top, "phrase"),
        "words": _ranked(model.vocabulary_, tokens, top * 2, "word"),
        "concepts": _concepts(model, np.exp(log_post[0])),
    }


def objects_at(model: SpatialConcepts, text: str, top: int = 10) -> dict:
    """What is usually at the place a word names (eq. 17)."""
    concepts, unknown = model.concepts_given_words(text)
    probs = model.objects_given_concepts(concepts)
    return {
        "words": text,
        "ignored_words": unknown,
        "objects": _ranked(model.labels_, probs, top, "label"),
        "concepts": _concepts(model, concepts),
    }


def where(model: SpatialConcepts, label: str | None = None, words: str | None = None, top: int = 5) -> dict:
    """Where to go for an object or a place word: a mixture of the concepts' position Gaussians.

    ``goal`` is the centre of the most probable concept, with its spread; ``components`` the mixture.
    """
    if (label is None) == (words is None):
        raise InputError("give an object label or --word TEXT (one of them)")
    if label is not None:
        concepts, unknown, query = model.concepts_given_object(label), [], {"object": label}
    else:
        concepts, unknown = model.concepts_given_words(words)
        query = {"words": words}
    order = [k for k in np.argsort(-concepts, kind="stable")[:top] if concepts[k] > 1e-6]
    components = [{"concept": int(k), "p": round(float(concepts[k]), 6), **pose_of(model, k)} for k in order]
    best = components[0]
    return {"query": query, "ignored_words": unknown, "goal": best, "components": components}
