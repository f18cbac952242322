"""The relation's cylindrical coordinate systems and their exact inverses (eq. 13-22 and 28).

All positions here are bottom-projected centroids of AABBs: of the merged references at t0 (the origin) and
of the target (at t0 for dynamic relations, and at a candidate or demonstrated t1 position).

Four frames (``FrameKind``), all cylindrical about the vertical through the references' bottom centroid:

* ``reference`` (the paper's static frame, eq. 16): offsets scaled by the references' half sizes in x, y
  and their height in z, so *on top* is h = 1 whatever the sizes; beside a thin reference every offset is
  tiny, whatever the target's size.
* ``size_aware``: r is the centre distance divided by the distance at which the two boxes touch along that
  azimuth (the references' half extent plus the target's half extent along it), so r = 1 means touching
  whatever the two sizes, and r - 1 is the gap in units of both objects' extents; h as in ``reference``.
* ``metric``: plain metres (r, phi, h): for relations whose demonstrations keep a constant distance.
* ``dynamic`` (eq. 22): relative to the target's initial polar position (r/r0, phi - phi0, (h - h0)/dz).

Densities in different frames live in different units; :meth:`RelationFrame.log_det_jacobian` gives
log|det d(r, phi, h)/d(x, y, z)| so that a frame's log density plus it is a log density in scene metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.relation_catalog import RelationType
from sceneman_cli.scene.geometry import AABB

# Below this initial horizontal distance (m) a dynamic relation has no direction to align with.
MIN_INITIAL_RADIUS = 1e-4
# Radii below this (m) count as this in the Jacobian (its log(1/r) term diverges at the axis).
MIN_JACOBIAN_RADIUS = 1e-4


class FrameKind(str, Enum):
    REFERENCE = "reference"
    SIZE_AWARE = "size_aware"
    METRIC = "metric"
    DYNAMIC = "dynamic"


STATIC_FRAMES = (FrameKind.REFERENCE, FrameKind.SIZE_AWARE, FrameKind.METRIC)


def candidate_frames(relation_type: RelationType) -> tuple[FrameKind, ...]:
    """The frames a relation of this type may be fitted in (dynamic relations keep the paper's)."""
    return STATIC_FRAMES if relation_type is RelationType.STATIC else (FrameKind.DYNAMIC,)


def paper_frame(relation_type: RelationType) -> FrameKind:
    """The paper's frame for a relation type: what model files without a frame (schema 1) mean."""
    return FrameKind.REFERENCE if relation_type is RelationType.STATIC else FrameKind.DYNAMIC


def wrap_angle(phi: np.ndarray) -> np.ndarray:
    """Map angles to [-pi, pi)."""
    return (np.asarray(phi) + np.pi) % (2.0 * np.pi) - np.pi


def cylindrical(points: np.ndarray) -> np.ndarray:
    """(x, y, z) -> (r, phi, h), eq. (18)."""
    points = np.atleast_2d(points)
    return np.column_stack(
        [np.hypot(points[:, 0], points[:, 1]), np.arctan2(points[:, 1], points[:, 0]), points[:, 2]]
    )


def cartesian(coords: np.ndarray) -> np.ndarray:
    """(r, phi, h) -> (x, y, z), the inverse of :func:`cylindrical`."""
    coords = np.atleast_2d(coords)
    r, phi, h = coords[:, 0], coords[:, 1], coords[:, 2]
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), h])


def extent_along(half_size: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Distance from a box's centre to its boundary along the horizontal azimuth(s) ``phi``."""
    c, s = np.abs(np.cos(phi)), np.abs(np.sin(phi))
    with np.errstate(divide="ignore"):
        return np.minimum(
            np.where(c > 1e-12, half_size[..., 0] / np.maximum(c, 1e-300), np.inf),
            np.where(s > 1e-12, half_size[..., 1] / np.maximum(s, 1e-300), np.inf),
        )


@dataclass(frozen=True)
class RelationFrame:
    """Maps a target's bottom-projected centroid to the relation's cylindrical coordinates and back."""

    kind: FrameKind
    origin: np.ndarray  # b_V at t0
    size: np.ndarray  # extents of B_V at t0
    initial: np.ndarray | None = None  # dynamic only: (r, phi, h) of the target at t0 relative to b_V
    target_size: np.ndarray | None = None  # size-aware only: the target's AABB extents

    @classmethod
    def build(
        cls,
        kind: FrameKind | RelationType,
        references: AABB,
        target_before: np.ndarray,
        target_size: np.ndarray | None = None,
    ) -> RelationFrame:
        if isinstance(kind, RelationType):
            kind = paper_frame(kind)
        origin = references.bottom_centroid
        flat = [axis for axis, extent in zip("xyz", references.size, strict=True) if not extent > 1e-9]
        if flat:
            raise InputError(f"the references' bounding box has no extent along {', '.join(flat)}")
        initial = None
        if kind is FrameKind.DYNAMIC:
            initial = cylindrical(np.asarray(target_before, dtype=float) - origin)[0]
            if initial[0] < MIN_INITIAL_RADIUS:
                raise InputError(
                    "dynamic relation undefined: the target starts directly above or below the references' "
                    f"centre (horizontal distance {initial[0]:.2g} m)"
                )
        if kind is FrameKind.SIZE_AWARE:
            if target_size is None:
                raise InputError(
                    "the size-aware frame needs the target's size (re-ingest the demonstrations)"
                )
            target_size = np.asarray(target_size, dtype=float)
            if not np.all(target_size[:2] > 1e-9):
                raise InputError("the target's bounding box has no horizontal extent")
        return cls(kind, origin, references.size, initial, target_size)

    @classmethod
    def build_many(
        cls,
        kind: FrameKind,
        lower: np.ndarray,
        upper: np.ndarray,
        target_before: np.ndarray,
        target_size: np.ndarray | None = None,
    ) -> tuple[RelationFrame, int | None]:
        """One frame per row (references' box ``lower``/``upper``, (n, 3) each), as :meth:`build` makes
        them, evaluated at once: ``to_cylindrical`` and ``log_det_jacobian`` then take one point per row.

        Returns the frame and the first row :meth:`build` would refuse (None when all are valid).
        """
        size = upper - lower
        origin = np.column_stack(
            [(lower[:, 0] + upper[:, 0]) / 2, (lower[:, 1] + upper[:, 1]) / 2, lower[:, 2]]
        )
        bad = ~np.all(size > 1e-9, axis=1)
        initial = None
        if kind is FrameKind.DYNAMIC:
            initial = cylindrical(target_before - origin)
            bad |= initial[:, 0] < MIN_INITIAL_RADIUS
        if kind is FrameKind.SIZE_AWARE:
            bad |= ~np.all(target_size[:, :2] > 1e-9, axis=1)
        first = int(np.flatnonzero(bad)[0]) if bad.any() else None
        return cls(kind, origin, size, initial, target_size), first

    def _touching(self, phi: np.ndarray) -> np.ndarray:
        """Centre distance at which the references' and the target's boxes touch along ``phi``."""
        return extent_along(self.size[..., :2] / 2, phi) + extent_along(self.target_size[..., :2] / 2, phi)

    def _scale(self) -> np.ndarray:
        return np.stack([self.size[..., 0] / 2.0, self.size[..., 1] / 2.0, self.size[..., 2]], axis=-1)

    def to_cylindrical(self, bottoms: np.ndarray) -> np.ndarray:
        local = np.atleast_2d(np.asarray(bottoms, dtype=float)) - self.origin  # eq. (15)
        if self.kind is FrameKind.REFERENCE:
            return cylindrical(local / self._scale())  # eq. (16-17)
        coords = cylindrical(local)  # eq. (21)
        if self.kind is FrameKind.METRIC:
            return coords
        if self.kind is FrameKind.SIZE_AWARE:
            touching = self._touching(coords[:, 1])
            return np.column_stack([coords[:, 0] / touching, coords[:, 1], coords[:, 2] / self.size[..., 2]])
        r0, phi0, h0 = self.initial[..., 0], self.initial[..., 1], self.initial[..., 2]
        return np.column_stack(  # eq. (22)
            [coords[:, 0] / r0, wrap_angle(coords[:, 1] - phi0), (coords[:, 2] - h0) / self.size[..., 2]]
        )

    def to_cartesian(self, coords: np.ndarray) -> np.ndarray:
        """Exact inverse of :meth:`to_cylindrical` (eq. 28)."""
        coords = np.atleast_2d(np.asarray(coords, dtype=float))
        if self.kind is FrameKind.REFERENCE:
            local = cartesian(coords) * self._scale()
        elif self.kind is FrameKind.METRIC:
            local = cartesian(coords)
        elif self.kind is FrameKind.SIZE_AWARE:
            touching = self._touching(coords[:, 1])
            local = cartesian(
                np.column_stack([coords[:, 0] * touching, coords[:, 1], coords[:, 2] * self.size[2]])
            )
        else:
            r0, phi0, h0 = self.initial
            local = cartesian(
                np.column_stack([coords[:, 0] * r0, coords[:, 1] + phi0, coords[:, 2] * self.size[2] + h0])
            )
        return local + self.origin

    def log_det_jacobian(self, bottoms: np.ndarray) -> np.ndarray:
        """log|det d(r, phi, h)/d(x, y, z)| at each point: frame log density + this = log density in m^-3.

        Cylindrical coordinates contribute log(1/rho) (rho the horizontal distance in the scaled plane);
        every axis scaled by 1/s contributes -log s.
        """
        local = np.atleast_2d(np.asarray(bottoms, dtype=float)) - self.origin
        if self.kind is FrameKind.REFERENCE:
            scale = self._scale()
            scaled = local / scale
            rho = np.maximum(np.hypot(scaled[:, 0], scaled[:, 1]), MIN_JACOBIAN_RADIUS)
            return -np.log(rho) - np.sum(np.log(scale), axis=-1)
        rho = np.maximum(np.hypot(local[:, 0], local[:, 1]), MIN_JACOBIAN_RADIUS)
        if self.kind is FrameKind.METRIC:
            return -np.log(rho)
        if self.kind is FrameKind.SIZE_AWARE:
            touching = self._touching(np.arctan2(local[:, 1], local[:, 0]))
            return -np.log(rho) - np.log(touching) - np.log(self.size[..., 2])
        return -np.log(rho) - np.log(self.initial[..., 0]) - np.log(self.size[..., 2])
