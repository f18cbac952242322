"""Ternary point configuration calculus (Moratz, Nebel & Freksa 2003) on the objects' centres.

For the triple (A, B, C), A is the origin, B the relatum and C the referent. The first letter says whether C
is closer to B than A is (``c``) or not (``d``); then one of eight 45-degree sectors of the angle of B->C
relative to A->B (``lb bl fl lf rf fr br rb``), or a straight one (``sb sl sf sr``) when that angle is within
about 0.26 degrees of an axis (|sin| < 1e-5 or > 0.99999, QSRlib's tolerance); ``sam`` when C is on B.
"""

from __future__ import annotations

import math

import numpy as np

from sceneman_cli.context.qsr.base import Calculus, Trace, near_integer, register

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
        direction = np.where(direction < 0, direction + _TWO_PI, direction)
        a, b, c = tuples[:, 0], tuples[:, 1], tuples[:, 2]
        base_distance, object_distance = distance[:, a, b], distance[:, c, b]
        angle = direction[:, b, c] - direction[:, a, b]
        angle = np.where(angle < 0, angle + _TWO_PI, angle)
        for t, k in zip(*np.nonzero(near_integer(angle / _SECTOR_SIZE)), strict=True):
            angle[t, k] = _relative_angle(trace.x[t], trace.y[t], a[k], b[k], c[k])
        sector = (angle / _SECTOR_SIZE).astype(np.intp) % len(SECTORS)  # 2*pi itself wraps to sector 0
        part = sector.copy()
        # |sin| < 1e-5 or > 0.99999 only within ~0.0045 rad of an axis: test that band with math.sin.
        quarter = angle / (math.pi / 2)
        for t, k in zip(*np.nonzero(np.abs(quarter - np.rint(quarter)) < 0.004), strict=True):
            sin_angle = abs(math.sin(angle[t, k]))
            if sin_angle < 0.00001 or sin_angle > 0.99999:
                part[t, k] = len(SECTORS) + _STRAIGHT_OF_SECTOR[sector[t, k]]
        closer = object_distance <= base_distance
        codes = closer * (len(SECTORS) + len(STRAIGHT)) + part
        return np.where(object_distance == 0, len(self.relations) - 1, codes)


def _relative_angle(x: np.ndarray, y: np.ndarray, a: int, b: int, c: int) -> float:
    """The angle of b->c relative to a->b in [0, 2*pi), with the C library's atan2 (see near_integer)."""
    angle_ba = math.atan2(y[b] - y[a], x[b] - x[a]) % _TWO_PI
    angle_cb = math.atan2(y[c] - y[b], x[c] - x[b]) % _TWO_PI
    return (angle_cb - angle_ba) % _TWO_PI
