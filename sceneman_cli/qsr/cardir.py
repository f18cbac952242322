"""Cardinal direction of the first object's footprint centre relative to the second's.

Eight 45-degree sectors centred on the compass directions (+y is north, +x east), ``eq`` for equal centres.
"""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.qsr.base import Calculus, Trace, libm_atan2, near_integer, register

# Sector k covers [45k - 22.5, 45k + 22.5) degrees of the bearing from the first centre to the second.
_BY_SECTOR = ("s", "sw", "w", "nw", "n", "ne", "e", "se")


@register
class CardinalDirection(Calculus):
    id = "cardir"
    arity = 2
    relations = ("n", "ne", "e", "se", "s", "sw", "w", "nw", "eq")

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = trace.boxes_2d()
        cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0  # the box centre, exactly as the boxes give it
        i, j = tuples[:, 0], tuples[:, 1]
        dx = cx[:, j] - cx[:, i]
        dy = cy[:, j] - cy[:, i]
        angle = np.arctan2(dx, dy) * (180 / math.pi) + 22.5
        angle = np.where(angle < 0.0, 360.0 + angle, angle)
        k = np.nonzero(near_integer(angle / 45.0))
        exact = libm_atan2(dx[k], dy[k]) * (180 / math.pi) + 22.5
        angle[k] = np.where(exact < 0.0, 360.0 + exact, exact)
        sector = np.floor(angle / 45.0).astype(np.intp) % 8
        by_sector = np.array([self.relations.index(name) for name in _BY_SECTOR])
        return np.where((dx == 0) & (dy == 0), self.relations.index("eq"), by_sector[sector])
