"""Qualitative distance (QSRlib's ``argd``): named distance thresholds between the objects' centres.

The relation is the first label, in increasing threshold order, whose threshold is >= the Euclidean distance
(3D when both objects have a z, else 2D); beyond every threshold, the last label.
"""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.qsr.base import Calculus, Trace, register


@register
class ArgDistance(Calculus):
    id = "argd"
    arity = 2

    def __init__(self, thresholds: dict[str, float] | None = None):
        if not thresholds:
            raise InputError("calculus 'argd' needs thresholds, e.g. --argd-thresholds close=10,near=20")
        for label, value in thresholds.items():
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise InputError(f"argd threshold {label!r}: must be a finite number >= 0 (got {value!r})")
        ordered = sorted(thresholds.items(), key=lambda item: item[1])  # stable: ties keep their order
        self.relations = tuple(label for label, _ in ordered)
        self.values = np.array([value for _, value in ordered], dtype=float)

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        i, j = tuples[:, 0], tuples[:, 1]
        squared = np.square(trace.x[:, i] - trace.x[:, j]) + np.square(trace.y[:, i] - trace.y[:, j])
        if trace.z is not None:
            squared = squared + np.square(trace.z[:, i] - trace.z[:, j])
        distance = np.sqrt(squared)
        codes = np.searchsorted(self.values, distance, side="left")  # first threshold >= distance
        return np.minimum(codes, len(self.relations) - 1)
