"""Region connection calculus RCC8 on the axis-aligned footprints (boxes closed, touching edges = ``ec``)."""

from __future__ import annotations

import numpy as np

from sceneman_cli.qsr.base import Calculus, Trace, register


@register
class RCC8(Calculus):
    id = "rcc8"
    arity = 2
    relations = ("dc", "ec", "po", "eq", "tpp", "ntpp", "tppi", "ntppi")

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = trace.boxes_2d()
        i, j = tuples[:, 0], tuples[:, 1]
        ax, ay, bx, by = x0[:, i], y0[:, i], x1[:, i], y1[:, i]  # first box: (a) lower, (b) upper corner
        cx, cy, dx, dy = x0[:, j], y0[:, j], x1[:, j], y1[:, j]  # second box: (c) lower, (d) upper corner
        equal = (ax == cx) & (ay == cy) & (bx == dx) & (by == dy)
        apart = (ax > dx) | (bx < cx) | (ay > dy) | (by < cy)
        b_inside_a = (ax <= cx) & (ay <= cy) & (bx >= dx) & (by >= dy)
        a_inside_b = (ax >= cx) & (ay >= cy) & (bx <= dx) & (by <= dy)
        shares_edge_line = (ax == cx) | (ax == dx) | (bx == cx) | (bx == dx)
        shares_edge_line |= (ay == cy) | (ay == dy) | (by == cy) | (by == dy)
        touching = (cx == bx) | (dx == ax) | (cy == by) | (dy == ay)
        r = self.relations.index
        return np.select(
            [
                equal,
                apart,
                a_inside_b & shares_edge_line,
                b_inside_a & shares_edge_line,
                a_inside_b,
                b_inside_a,
                touching,
            ],
            [r("eq"), r("dc"), r("tpp"), r("tppi"), r("ntpp"), r("ntppi"), r("ec")],
            default=r("po"),
        )
