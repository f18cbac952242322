"""A simulated perception system of accuracy PA, and reading a real classifier's confidences.

The simulated system reports the true class with probability PA, otherwise one of the other m - 1 classes
uniformly at random. Its confidence vector is that system's calibrated posterior over the true class given
what it reported (uniform class prior): PA on the reported class and (1 - PA) / (m - 1) on each other one.
At PA = 1 it is one-hot (no context model can overrule it); at PA = 0 it rules out the reported class and
says nothing about the others.
"""

from __future__ import annotations

import numpy as np

from sceneman_cli.errors import InputError


def simulate(true_labels: np.ndarray, n_classes: int, accuracy: float, rng: np.random.Generator):
    """(reported labels (n,), confidences (n, m)) for objects of classes ``true_labels``."""
    if not 0.0 <= accuracy <= 1.0:
        raise InputError(f"perception accuracy must be within [0, 100] % (got {accuracy * 100:g})")
    if n_classes < 2:
        raise InputError(f"a perception system needs at least 2 classes to choose from (got {n_classes})")
    n = len(true_labels)
    right = rng.random(n) < accuracy
    wrong = rng.integers(n_classes - 1, size=n)
    wrong = wrong + (wrong >= true_labels)  # one of the other classes, uniformly
    reported = np.where(right, true_labels, wrong)
    confidences = np.full((n, n_classes), (1.0 - accuracy) / (n_classes - 1))
    confidences[np.arange(n), reported] = accuracy
    return reported, confidences


def log_confidences(confidences: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.log(confidences)


def confidences_from_detector(
    labels: list[dict[str, float] | None], classes: list[str], source: str, ids: list[str]
) -> np.ndarray:
    """Confidence rows over the model's classes from objects' ``classes`` dicts (None: no information,
    uniform). Classes the model does not know are dropped; each row is renormalised."""
    index = {c: i for i, c in enumerate(classes)}
    rows = np.full((len(labels), len(classes)), 1.0 / len(classes))
    for k, entry in enumerate(labels):
        if entry is None:
            continue
        row = np.zeros(len(classes))
        for name, value in entry.items():
            if name in index:
                row[index[name]] = value
        if row.sum() <= 0:
            known = ", ".join(classes[:8]) + (", ..." if len(classes) > 8 else "")
            raise InputError(
                f"{source}: object {ids[k]!r}: classes name no class of the model with a confidence > 0 "
                f"(got {sorted(entry)}; the model knows {known})"
            )
        rows[k] = row / row.sum()
    return rows
