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

Each frame is one :class:`FrameMap` subclass registered under its name (:data:`FRAMES`); which frames a
relation may be fitted in and the paper's frame per relation type are read from that registry.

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
    """The frames' names, as model files write them; each is implemented by one :class:`FrameMap`."""

    REFERENCE = "reference"
    SIZE_AWARE = "size_aware"
    METRIC = "metric"
    DYNAMIC = "dynamic"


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


class FrameMap:
    """How one frame kind maps a target's offset from the references' bottom centroid to (r, phi, h).

    Subclasses register themselves with :func:`register_frame`; adding a frame is one subclass (and its name
    in :class:`FrameKind`). ``frame`` is the :class:`RelationFrame` holding the references' size and, when
    the map says it needs them, the target's initial position or size; every method works on one point per
    row, with the frame's arrays either single or one row per point (:meth:`RelationFrame.build_many`).
    """

    kind: FrameKind
    relation_type: RelationType  # the type of relation that may be fitted in it
    paper: bool = False  # the paper's frame for its relation type (what files without a frame mean)
    needs_initial: bool = False  # relative to the target's position at t0
    needs_target_size: bool = False

    def to_cylindrical(self, frame: RelationFrame, local: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def to_local(self, frame: RelationFrame, coords: np.ndarray) -> np.ndarray:
        """Exact inverse of :meth:`to_cylindrical` (eq. 28)."""
        raise NotImplementedError

    def log_det_jacobian(self, frame: RelationFrame, local: np.ndarray) -> np.ndarray:
        raise NotImplementedError


FRAMES: dict[FrameKind, FrameMap] = {}


def register_frame(cls: type[FrameMap]) -> type[FrameMap]:
    """Class decorator: make a frame map available under its kind."""
    FRAMES[cls.kind] = cls()
    return cls


def candidate_frames(relation_type: RelationType) -> tuple[FrameKind, ...]:
    """The frames a relation of this type may be fitted in (dynamic relations keep the paper's)."""
    return tuple(kind for kind, frame_map in FRAMES.items() if frame_map.relation_type is relation_type)


def paper_frame(relation_type: RelationType) -> FrameKind:
    """The paper's frame for a relation type: what model files without a frame (schema 1) mean."""
    return next(k for k, m in FRAMES.items() if m.paper and m.relation_type is relation_type)


def _horizontal_radius(local: np.ndarray) -> np.ndarray:
    return np.maximum(np.hypot(local[:, 0], local[:, 1]), MIN_JACOBIAN_RADIUS)


@register_frame
class ReferenceFrame(FrameMap):
    """The paper's static frame (eq. 16-17): offsets scaled by the references' half sizes and height."""

    kind, relation_type, paper = FrameKind.REFERENCE, RelationType.STATIC, True

    def to_cylindrical(self, frame, local):
        return cylindrical(local / frame.scale())

    def to_local(self, frame, coords):
        return cartesian(coords) * frame.scale()

    def log_det_jacobian(self, frame, local):
        scale = frame.scale()
        return -np.log(_horizontal_radius(local / scale)) - np.sum(np.log(scale), axis=-1)


@register_frame
class SizeAwareFrame(FrameMap):
    """r in units of the touching distance along the azimuth; h as in the reference frame."""

    kind, relation_type, needs_target_size = FrameKind.SIZE_AWARE, RelationType.STATIC, True

    def to_cylindrical(self, frame, local):
        coords = cylindrical(local)
        touching = frame.touching(coords[:, 1])
        return np.column_stack([coords[:, 0] / touching, coords[:, 1], coords[:, 2] / frame.size[..., 2]])

    def to_local(self, frame, coords):
        touching = frame.touching(coords[:, 1])
        return cartesian(
            np.column_stack([coords[:, 0] * touching, coords[:, 1], coords[:, 2] * frame.size[2]])
        )

    def log_det_jacobian(self, frame, local):
        touching = frame.touching(np.arctan2(local[:, 1], local[:, 0]))
        return -np.log(_horizontal_radius(local)) - np.log(touching) - np.log(frame.size[..., 2])


@register_frame
class MetricFrame(FrameMap):
    """Plain metres (r, phi, h)."""

    kind, relation_type = FrameKind.METRIC, RelationType.STATIC

    def to_cylindrical(self, frame, local):
        return cylindrical(local)

    def to_local(self, frame, coords):
        return cartesian(coords)

    def log_det_jacobian(self, frame, local):
        return -np.log(_horizontal_radius(local))


@register_frame
class DynamicFrame(FrameMap):
    """Relative to the target's initial polar position (eq. 22): (r/r0, phi - phi0, (h - h0)/dz)."""

    kind, relation_type, paper, needs_initial = FrameKind.DYNAMIC, RelationType.DYNAMIC, True, True

    def to_cylindrical(self, frame, local):
        coords = cylindrical(local)
        r0, phi0, h0 = frame.initial[..., 0], frame.initial[..., 1], frame.initial[..., 2]
        return np.column_stack(
            [coords[:, 0] / r0, wrap_angle(coords[:, 1] - phi0), (coords[:, 2] - h0) / frame.size[..., 2]]
        )

    def to_local(self, frame, coords):
        r0, phi0, h0 = frame.initial
        return cartesian(
            np.column_stack([coords[:, 0] * r0, coords[:, 1] + phi0, coords[:, 2] * frame.size[2] + h0])
        )

    def log_det_jacobian(self, frame, local):
        return -np.log(_horizontal_radius(local)) - np.log(frame.initial[..., 0]) - np.log(frame.size[..., 2])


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
        if FRAMES[kind].needs_initial:
            initial = cylindrical(np.asarray(target_before, dtype=float) - origin)[0]
            if initial[0] < MIN_INITIAL_RADIUS:
                raise InputError(
                    "dynamic relation undefined: the target starts directly above or below the references' "
                    f"centre (horizontal distance {initial[0]:.2g} m)"
                )
        if FRAMES[kind].needs_target_size:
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
        if FRAMES[kind].needs_initial:
            initial = cylindrical(target_before - origin)
            bad |= initial[:, 0] < MIN_INITIAL_RADIUS
        if FRAMES[kind].needs_target_size:
            bad |= ~np.all(target_size[:, :2] > 1e-9, axis=1)
        first = int(np.flatnonzero(bad)[0]) if bad.any() else None
        return cls(kind, origin, size, initial, target_size), first

    @property
    def map(self) -> FrameMap:
        return FRAMES[self.kind]

    def touching(self, phi: np.ndarray) -> np.ndarray:
        """Centre distance at which the references' and the target's boxes touch along ``phi``."""
        return extent_along(self.size[..., :2] / 2, phi) + extent_along(self.target_size[..., :2] / 2, phi)

    def scale(self) -> np.ndarray:
        """The reference frame's per-axis units: the references' half sizes in x, y and height in z."""
        return np.stack([self.size[..., 0] / 2.0, self.size[..., 1] / 2.0, self.size[..., 2]], axis=-1)

    def to_cylindrical(self, bottoms: np.ndarray) -> np.ndarray:
        local = np.atleast_2d(np.asarray(bottoms, dtype=float)) - self.origin  # eq. (15)
        return self.map.to_cylindrical(self, local)

    def to_cartesian(self, coords: np.ndarray) -> np.ndarray:
        """Exact inverse of :meth:`to_cylindrical` (eq. 28)."""
        return self.map.to_local(self, np.atleast_2d(np.asarray(coords, dtype=float))) + self.origin

    def log_det_jacobian(self, bottoms: np.ndarray) -> np.ndarray:
        """log|det d(r, phi, h)/d(x, y, z)| at each point: frame log density + this = log density in m^-3.

        Cylindrical coordinates contribute log(1/rho) (rho the horizontal distance in the scaled plane);
        every axis scaled by 1/s contributes -log s.
        """
        return self.map.log_det_jacobian(self, np.atleast_2d(np.asarray(bottoms, dtype=float)) - self.origin)
