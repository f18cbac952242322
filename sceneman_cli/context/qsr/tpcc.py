"""Ternary point configuration calculus (Moratz, Nebel & Freksa 2003) on the objects' centres.

For the triple (A, B, C), A is the origin, B the relatum and C the referent. The first letter says whether C
is closer to B than A is (``c``) or not (``d``); then one of eight 45-degree sectors of the angle of B->C
relative to A->B (``lb bl fl lf rf fr br rb``), or a straight one (``sb sl sf sr``) when that angle is within
about 0.26 degrees of an axis (|sin| < 1e-5 or > 0.99999, QSRlib's tolerance); ``sam`` when C is on B.
"""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.context.qsr.base import Calculus, Trace, libm_atan2, libm_sin, near_integer, register

SECTORS = ("lb", "bl", "fl", "lf", "rf", "fr", "br", "rb")
STRAIGHT = ("sb", "sl", "sf", "sr")
# The straight relation each sector collapses to near an axis (its last letter).
_STRAIGHT_OF_SECTOR = np.array([0, 1, 1, 2, 2, 3, 3, 0])
_SECTOR_SIZE = 2 * math.pi / len(SECTORS)
_TWO_PI = 2 * math.pi


@register
class TPCC(Calculus):
    id = "tpcc"
    arity = 3
    relations = tuple(d + s for d in "dc" for s in SECTORS + STRAIGHT) + ("sam",)

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        # Distances and directions are per ordered pair (n^2), then gathered for the n^3 triples.
        dx = trace.x[:, None, :] - trace.x[:, :, None]  # dx[t, i, j] = x_j - x_i
        dy = trace.y[:, None, :] - trace.y[:, :, None]
        distance = np.sqrt(dx**2 + dy**2)
        direction = np.arctan2(dy, dx)  # of i -> j
        direction = _wrap(direction)
        a, b, c = tuples[:, 0], tuples[:, 1], tuples[:, 2]
        base_distance, object_distance = distance[:, a, b], distance[:, c, b]
        angle = direction[:, b, c] - direction[:, a, b]
        angle = _wrap(angle)
        scaled = angle / _SECTOR_SIZE
        t, k = np.nonzero(near_integer(scaled))
        if len(t):
            x, y = trace.x, trace.y
            angle_ba = libm_atan2(y[t, b[k]] - y[t, a[k]], x[t, b[k]] - x[t, a[k]])
            angle_cb = libm_atan2(y[t, c[k]] - y[t, b[k]], x[t, c[k]] - x[t, b[k]])
            exact = _wrap(_wrap(angle_cb) - _wrap(angle_ba))
            angle[t, k], scaled[t, k] = exact, exact / _SECTOR_SIZE
        sector = scaled.astype(np.intp) % len(SECTORS)  # 2*pi itself wraps to sector 0
        # |sin| < 1e-5 or > 0.99999 only within 0.0045 rad (0.0057 sectors) of an axis, i.e. of an even
        # sector boundary: only that band is tested, with the C library's sin.
        nearest = np.rint(scaled)
        t, k = np.nonzero((np.abs(scaled - nearest) < 0.008) & (nearest % 2 == 0))
        sin_angle = np.abs(libm_sin(angle[t, k]))
        straight = (sin_angle < 0.00001) | (sin_angle > 0.99999)
        part = sector.copy()
        part[t[straight], k[straight]] = len(SECTORS) + _STRAIGHT_OF_SECTOR[sector[t[straight], k[straight]]]
        closer = object_distance <= base_distance
        codes = closer * (len(SECTORS) + len(STRAIGHT)) + part
        return np.where(object_distance == 0, len(self.relations) - 1, codes)


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.where(angle < 0, angle + _TWO_PI, angle)
