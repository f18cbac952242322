"""Rectangle algebra: Allen's interval relation of the footprints' x projections, then their y projections.

A relation reads "first interval REL second interval"; the output is ``x,y`` (e.g. ``mi,<``).
"""

from __future__ import annotations

import numpy as np

from sceneman_cli.qsr.base import Calculus, Trace, register

ALLEN = ("<", ">", "m", "mi", "o", "oi", "s", "si", "d", "di", "f", "fi", "=")
_INVERSE = {"<": ">", "m": "mi", "o": "oi", "s": "si", "d": "di", "f": "fi", "=": "="}


def _direct(a0, a1, b0, b1) -> np.ndarray:
    """Index into ALLEN of the base relations (< m o s d f =) of interval a to b, -1 where none holds."""
    conditions = [
        a1 < b0,
        a1 == b0,
        (a0 < b0) & (b0 < a1) & (a1 < b1),
        (a0 == b0) & (a1 < b1),
        (b0 < a0) & (a0 < b1) & (b0 < a1) & (a1 < b1),
        (b0 < a0) & (a0 < b1) & (a1 == b1),
        (a0 == b0) & (a1 == b1),
    ]
    names = ["<", "m", "o", "s", "d", "f", "="]
    return np.select(conditions, [ALLEN.index(n) for n in names], default=-1)


def allen(a0, a1, b0, b1) -> np.ndarray:
    """Index into ALLEN of interval a relative to interval b: a base relation, or the inverse of b's to a."""
    forward = _direct(a0, a1, b0, b1)
    inverse_of = np.full(len(ALLEN) + 1, -1)
    for base, inv in _INVERSE.items():
        inverse_of[ALLEN.index(base)] = ALLEN.index(inv)
    backward = inverse_of[_direct(b0, b1, a0, a1)]
    return np.where(forward >= 0, forward, backward)


@register
class RectangleAlgebra(Calculus):
    id = "ra"
    arity = 2
    relations = tuple(f"{x},{y}" for x in ALLEN for y in ALLEN)

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = trace.boxes_2d()
        i, j = tuples[:, 0], tuples[:, 1]
        on_x = allen(x0[:, i], x1[:, i], x0[:, j], x1[:, j])
        on_y = allen(y0[:, i], y1[:, i], y0[:, j], y1[:, j])
        return on_x * len(ALLEN) + on_y
