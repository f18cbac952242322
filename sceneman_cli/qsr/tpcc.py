"""Ternary point configuration calculus (Moratz, Nebel & Freksa 2003) on the objects' centres.

For the triple (A, B, C), A is the origin, B the relatum and C the referent. The first letter says whether C
is closer to B than A is (``c``) or not (``d``); then one of eight 45-degree sectors of the angle of B->C
relative to A->B (``lb bl fl lf rf fr br rb``), or a straight one (``sb sl sf sr``) when that angle is within
about 0.26 degrees of an axis (|sin| < 1e-5 or > 0.99999, QSRlib's tolerance); ``sam`` when C is on B.
"""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.qsr.base import BOUNDARY_TOLERANCE, Calculus, Trace, libm_atan2, libm_sin, register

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
        # Distances and directions per ordered pair (n^2), then gathered for the n^3 triples; arrays are laid
        # out (pair, time) so that numpy's inner loops run along the long time axis.
        n = len(trace.names)
        x, y = np.ascontiguousarray(trace.x.T), np.ascontiguousarray(trace.y.T)  # (n, T)
        dx = (x[None, :, :] - x[:, None, :]).reshape(n * n, -1)  # row i*n + j: x_j - x_i
        dy = (y[None, :, :] - y[:, None, :]).reshape(n * n, -1)
        distance = np.sqrt(dx**2 + dy**2)
        direction = _wrap(np.arctan2(dy, dx))  # of i -> j
        a, b, c = tuples[:, 0], tuples[:, 1], tuples[:, 2]
        ab, bc, cb = a * n + b, b * n + c, c * n + b
        angle = _wrap(direction[bc] - direction[ab])  # (P, T)
        scaled = angle / _SECTOR_SIZE
        nearest = np.rint(scaled)
        offset = np.abs(scaled - nearest)
        k, t = np.nonzero(offset < BOUNDARY_TOLERANCE)
        if len(k):
            angle_ba = libm_atan2(dy[ab[k], t], dx[ab[k], t])
            angle_cb = libm_atan2(dy[bc[k], t], dx[bc[k], t])
            exact = _wrap(_wrap(angle_cb) - _wrap(angle_ba))
            angle[k, t], scaled[k, t] = exact, exact / _SECTOR_SIZE
        sector = scaled.astype(np.intp) & 7  # 2*pi itself (sector 8) wraps to sector 0
        # |sin| < 1e-5 or > 0.99999 only within 0.0045 rad (0.0057 sectors) of an axis, i.e. of an even
        # sector boundary: only that band is tested, with the C library's sin.
        k, t = np.nonzero(offset < 0.008)
        even = (nearest[k, t].astype(np.intp) & 1) == 0
        k, t = k[even], t[even]
        sin_angle = np.abs(libm_sin(angle[k, t]))
        straight = (sin_angle < 0.00001) | (sin_angle > 0.99999)
        k, t = k[straight], t[straight]
        codes = sector
        codes[k, t] = len(SECTORS) + _STRAIGHT_OF_SECTOR[sector[k, t]]
        base_distance, object_distance = distance[ab], distance[cb]
        codes += (object_distance <= base_distance) * (len(SECTORS) + len(STRAIGHT))
        codes[object_distance == 0] = len(self.relations) - 1
        return codes.T


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles from (-2*pi, 2*pi) into [0, 2*pi), adding 2*pi to negative ones (in place) like QSRlib."""
    return np.add(angle, _TWO_PI, out=angle, where=angle < 0)
