"""Calibrated fusion of a detector with the scene context: per-object evidence, weights fitted held out.

The paper multiplies every pair's evidence (n(n - 1) pairs, 7 predicate families, 5-D and 7-D densities),
so the context term grows with the number of objects and overrules a good detector. Here each object gets,
per class c, a few evidence features:

- the detector's log-likelihood of what it reported, log p(reported | c), from a confusion model learned
  on the training desks;
- the log class frequency on the training desks;
- SM: the object's own log-density under c's mixture; QSR: nothing of its own;
- per partner j, the pair evidence marginalised over j's class q, weighted by what j's own detector (and
  for SM its own density; for QSR the class frequency) says about q, then **averaged** over the partners
  (so it does not grow with n); SM has one such term, the QSR models one per predicate family.

The fused log posterior is a weighted sum of the features, softmax over classes: a conditional-logit
model whose non-negative weights (a temperature per feature) maximise the log-likelihood of the true labels
on training desks held out of the fit (an inner leave-desks-out over groups of the training desks, see
:func:`inner_splits`). A final temperature on the fused log posterior, fitted on the same held-out groups
with weights that did not see them (:func:`fit_calibrated`), sets how sharp the posterior is; it does
not change the labels.
"""

from __future__ import annotations

import numpy as np

from sceneman_cli.context.features import COMBINATIONS, predicate_values
from sceneman_cli.errors import InputError

# A single pair or density may say at most this many nats against a class: one odd box (a GMM far in its
# tail) must not outweigh everything else an object's evidence says.
EVIDENCE_FLOOR = 10.0
CONFUSION_SHRINKAGE = 10.0  # pseudo-objects per class pulling the confusion towards a pooled accuracy
# L2 pulling the weights towards "the detector alone" (1, 0, ..., 0), as strong as this many held-out
# objects: with few of them (a single desk's scenes) the fit stays near what cannot hurt.
PRIOR_OBJECTS = 3.0
INNER_FOLDS = 4  # at most this many held-out groups of training desks, or blocks of one desk's scenes


def _logsumexp(x: np.ndarray, axis: int) -> np.ndarray:
    top = np.max(x, axis=axis, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore"):
        return np.squeeze(top, axis) + np.log(np.exp(x - top).sum(axis=axis))


def _relative(x: np.ndarray) -> np.ndarray:
    """Evidence against each class relative to the best one on the last axis, at most EVIDENCE_FLOOR nats."""
    top = x.max(axis=-1, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    return np.maximum(np.nan_to_num(x - top, nan=-EVIDENCE_FLOOR, neginf=-EVIDENCE_FLOOR), -EVIDENCE_FLOOR)


def learn_confusion(truth: np.ndarray, reported: np.ndarray, n_classes: int) -> np.ndarray:
    """log p(reported | true) (m, m) from a detector's outputs on training objects, each class's row shrunk
    towards the pooled model 'right with the pooled accuracy, otherwise uniformly wrong'."""
    m = n_classes
    counts = np.zeros((m, m))
    np.add.at(counts, (truth, reported), 1)
    accuracy = float(np.trace(counts) / max(1, counts.sum()))
    pooled = np.full((m, m), (1 - accuracy) / (m - 1))
    np.fill_diagonal(pooled, accuracy)
    pooled = np.clip(pooled, 1e-4, None)
    pooled /= pooled.sum(axis=1, keepdims=True)
    totals = counts.sum(axis=1, keepdims=True)
    return np.log((counts + CONFUSION_SHRINKAGE * pooled) / (totals + CONFUSION_SHRINKAGE))


def class_log_prior(desks, classes: list[str]) -> np.ndarray:
    index = {c: i for i, c in enumerate(classes)}
    counts = np.ones(len(classes))  # add-one: a class unseen in training stays possible
    for desk in desks:
        np.add.at(counts, [index[c] for c in desk.classes], 1)
    return np.log(counts / counts.sum())


def _partner_average(pair_terms: np.ndarray) -> np.ndarray:
    """(n, n, m) evidence of partner j about object i's class -> (n, m) mean over j != i."""
    n = pair_terms.shape[0]
    if n == 1:
        return np.zeros(pair_terms.shape[1:])
    terms = _relative(pair_terms)
    terms[np.arange(n), np.arange(n)] = 0.0
    return terms.sum(axis=1) / (n - 1)


def metric_features(tables, detector: np.ndarray, log_prior: np.ndarray) -> np.ndarray:
    """(n, m, 3) SM features: log prior, own log-density, partner-averaged pair evidence.

    ``tables`` are :meth:`MetricContextModel.log_tables`; ``detector`` (n, m) the detector's log-likelihoods.
    """
    so, op = tables
    unary = _relative(so)
    partner = unary + detector  # what j's own evidence says about its class q
    with np.errstate(invalid="ignore"):
        pair = _logsumexp(op + partner[None, :, None, :], axis=3)  # (i, j, c)
    n, m = so.shape
    return np.stack([np.broadcast_to(log_prior, (n, m)), unary, _partner_average(pair)], axis=2)


def qualitative_tables(model, desk) -> dict[str, np.ndarray]:
    """Per predicate family, phi[i, j, c, q] = log p(R_ij | c, q) + log p(R_ji | q, c), (n, n, m, m)."""
    values = predicate_values(desk, model.distance_boundaries_)
    tables = {}
    for family in COMBINATIONS["TDRC"]:
        table = model.log_probabilities(family)  # (m, m, K)
        forward = np.moveaxis(table[:, :, values[family]], (0, 1), (2, 3))  # (i, j, c, q)
        tables[family] = forward + np.transpose(forward, (1, 0, 3, 2))
    return tables


def qualitative_features(
    tables: dict[str, np.ndarray], variant: str, detector: np.ndarray, log_prior: np.ndarray
) -> np.ndarray:
    """(n, m, 1 + families) QSR features: log prior, then one partner-averaged term per family."""
    partner = detector + log_prior
    n, m = detector.shape
    features = [np.broadcast_to(log_prior, (n, m))]
    for family in COMBINATIONS[variant]:
        features.append(_partner_average(_logsumexp(tables[family] + partner[None, :, None, :], axis=3)))
    return np.stack(features, axis=2)


def fit_weights(features: np.ndarray, detector: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Non-negative weights (detector first, then the features) of the conditional logit that maximise the
    mean log-likelihood of ``truth`` (N,) given ``features`` (N, m, F) and ``detector`` (N, m), less an L2
    pull towards the detector alone worth PRIOR_OBJECTS objects."""
    from scipy.optimize import minimize

    x = np.concatenate([detector[:, :, None], features], axis=2)
    rows = np.arange(len(truth))

    def loss(w):
        score = x @ w
        score -= score.max(axis=1, keepdims=True)
        p = np.exp(score)
        p /= p.sum(axis=1, keepdims=True)
        value = -np.mean(np.log(p[rows, truth] + 1e-300)) + penalty * (w - start) @ (w - start)
        p[rows, truth] -= 1
        gradient = np.einsum("nm,nmf->f", p, x) / len(truth) + 2 * penalty * (w - start)
        return value, gradient

    start = np.zeros(x.shape[2])
    start[0] = 1.0
    penalty = PRIOR_OBJECTS / len(truth)
    result = minimize(loss, start, jac=True, method="L-BFGS-B", bounds=[(0, None)] * x.shape[2])
    return result.x


# A fitted temperature stays within these bounds: beyond them one held-out group says little more.
TEMPERATURE_RANGE = (0.05, 20.0)


def fit_temperature(scores: np.ndarray, truth: np.ndarray) -> float:
    """The scalar T that maximises the mean log-likelihood of ``truth`` (N,) under softmax(T * scores)
    over the classes of ``scores`` (N, m): the fused log-posterior's final temperature."""
    from scipy.optimize import minimize_scalar

    rows = np.arange(len(truth))

    def loss(log_t):
        score = np.exp(log_t) * scores
        return -np.mean(score[rows, truth] - _logsumexp(score, axis=1))

    low, high = np.log(TEMPERATURE_RANGE)
    return float(np.exp(minimize_scalar(loss, bounds=(low, high), method="bounded").x))


def fit_calibrated(groups: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, float]:
    """Weights and final temperature from the held-out groups of an inner leave-desks-out, each
    (features (N, m, F), detector (N, m), truth (N,)).

    The weights are fitted on every group (:func:`fit_weights`). The temperature is fitted on scores
    no weight has seen: each group scored with the weights fitted on the other groups (cross-fitting),
    so it corrects what the L2 pull and the fit's own optimism do to the posterior's sharpness. The
    weights returned include the temperature; argmax labels are those of the untempered weights.
    """
    whole = [np.concatenate(parts) for parts in zip(*groups, strict=True)]
    weights = fit_weights(*whole)
    if len(groups) < 2:
        return weights, 1.0
    scores, truths = [], []
    for g, (features, detector, truth) in enumerate(groups):
        rest = [
            np.concatenate(parts) for parts in zip(*(x for h, x in enumerate(groups) if h != g), strict=True)
        ]
        held_out_weights = fit_weights(*rest)
        scores.append(np.concatenate([detector[:, :, None], features], axis=2) @ held_out_weights)
        truths.append(truth)
    temperature = fit_temperature(np.concatenate(scores), np.concatenate(truths))
    return weights * temperature, temperature


def fuse(features: np.ndarray, detector: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Fused posterior (n, m)."""
    score = np.concatenate([detector[:, :, None], features], axis=2) @ weights
    score -= score.max(axis=1, keepdims=True)
    p = np.exp(score)
    return p / p.sum(axis=1, keepdims=True)


def inner_splits(train) -> list[tuple[list, list]]:
    """(fit on, held out) pairs of training scenes: with several desks (persons), each of up to
    INNER_FOLDS groups of desks held out in turn; with one desk, each of up to INNER_FOLDS blocks of its
    scenes in time order. Empty when there is nothing to hold out."""
    persons = sorted({d.person for d in train})
    if len(persons) >= 2:
        k = min(INNER_FOLDS, len(persons))
        groups = [[d for d in train if persons.index(d.person) % k == g] for g in range(k)]
    else:
        blocks = np.array_split(np.arange(len(train)), min(INNER_FOLDS, len(train)))
        groups = [[train[i] for i in block] for block in blocks] if len(blocks) >= 2 else []
    return [([d for d in train if not any(d is h for h in group)], group) for group in groups]


def expected_calibration_error(confidence: np.ndarray, correct: np.ndarray, bins: int = 10) -> float:
    """ECE: the bin-weighted mean |accuracy - confidence| over equal-width confidence bins."""
    confidence, correct = np.asarray(confidence, dtype=float), np.asarray(correct, dtype=float)
    if len(confidence) == 0:
        return float("nan")
    which = np.minimum((confidence * bins).astype(int), bins - 1)
    error = 0.0
    for b in range(bins):
        chosen = which == b
        if chosen.any():
            error += chosen.sum() * abs(correct[chosen].mean() - confidence[chosen].mean())
    return float(error / len(confidence))


# A scene is refused when more than this share of its objects is of classes the model never saw.
MAX_UNKNOWN_SHARE = 0.5
# A scene whose objects are this many nats each less likely than those of the least likely training scene
# is out of the model's domain (another frame, other units, another kind of furniture).
UNLIKELY_MARGIN = 5.0


def scene_log_density(metric, desk) -> float:
    """Mean over the objects of log p(object features) under SM, the classes marginalised with their
    frequencies: how much a scene looks like the training desks, whatever its objects are called."""
    so, _ = metric.log_tables(desk)
    return float(np.mean(_logsumexp(so, axis=1)))


def refuse_out_of_domain(desk, classes: list[str], source: str) -> None:
    """An object is unknown when neither its name nor its detector labels name a class of the model."""
    known = {c.lower() for c in classes}

    def is_known(name: str, labels: dict[str, float] | None) -> bool:
        return name.lower() in known or any(c.lower() in known and p > 0 for c, p in (labels or {}).items())

    unknown = [n for n, lab in zip(desk.classes, desk.confidences, strict=True) if not is_known(n, lab)]
    if len(unknown) > MAX_UNKNOWN_SHARE * desk.n_objects:
        shown = ", ".join(sorted(set(unknown))[:6]) + (", ..." if len(set(unknown)) > 6 else "")
        raise InputError(
            f"{source}: {len(unknown)} of {desk.n_objects} objects are of classes the context model never "
            f"saw ({shown}); it was fitted on other kinds of scenes, so it would only rename them wrongly"
        )


def calibrated_posterior(metric, qualitative, method: str, desk, confidences, fusion: dict):
    """The calibrated fusion's posterior (n, m): the detector's log-probabilities as its evidence."""
    detector = np.log(np.maximum(confidences, 1e-6))  # a detector's 0 is rarely an impossibility
    prior = fusion["class_log_prior"]
    if method == "sm":
        features = metric_features(metric.log_tables(desk), detector, prior)
        return fuse(features, detector, fusion["weights"]["SM"])
    tables = qualitative_tables(qualitative, desk)
    variant = qualitative.relations
    features = qualitative_features(tables, variant, detector, prior)
    return fuse(features, detector, fusion["weights"][variant])
