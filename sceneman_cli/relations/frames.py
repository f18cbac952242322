"""The relation's cylindrical coordinate system and its exact inverse (eq. 13-22 and 28).

All positions here are bottom-projected centroids of AABBs: of the merged references at t0 (the origin) and
of the target (at t0 for dynamic relations, and at a candidate or demonstrated t1 position).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.relations.catalog import RelationType
from sceneman_cli.scene.geometry import AABB

# Below this initial horizontal distance (m) a dynamic relation has no direction to align with.
MIN_INITIAL_RADIUS = 1e-4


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


@dataclass(frozen=True)
class RelationFrame:
    """Maps a target's bottom-projected centroid to the relation's cylindrical coordinates and back."""

    type: RelationType
    origin: np.ndarray  # b_V at t0
    size: np.ndarray  # extents of B_V at t0
    initial: np.ndarray | None = None  # dynamic only: (r, phi, h) of the target at t0 relative to b_V

    @classmethod
    def build(cls, relation_type: RelationType, references: AABB, target_before: np.ndarray) -> RelationFrame:
        origin = references.bottom_centroid
        flat = [axis for axis, extent in zip("xyz", references.size, strict=True) if not extent > 1e-9]
        if flat:
            raise InputError(f"the references' bounding box has no extent along {', '.join(flat)}")
        initial = None
        if relation_type is RelationType.DYNAMIC:
            initial = cylindrical(np.asarray(target_before, dtype=float) - origin)[0]
            if initial[0] < MIN_INITIAL_RADIUS:
                raise InputError(
                    "dynamic relation undefined: the target starts directly above or below the references' "
                    f"centre (horizontal distance {initial[0]:.2g} m)"
                )
        return cls(relation_type, origin, references.size, initial)

    def to_cylindrical(self, bottoms: np.ndarray) -> np.ndarray:
        local = np.atleast_2d(np.asarray(bottoms, dtype=float)) - self.origin  # eq. (15)
        if self.type is RelationType.STATIC:
            scaled = local / np.array([self.size[0] / 2.0, self.size[1] / 2.0, self.size[2]])  # eq. (16)
            return cylindrical(scaled)  # eq. (17)
        r0, phi0, h0 = self.initial
        coords = cylindrical(local)  # eq. (21)
        return np.column_stack(  # eq. (22)
            [coords[:, 0] / r0, wrap_angle(coords[:, 1] - phi0), (coords[:, 2] - h0) / self.size[2]]
        )

    def to_cartesian(self, coords: np.ndarray) -> np.ndarray:
        """Exact inverse of :meth:`to_cylindrical` (eq. 28)."""
        coords = np.atleast_2d(np.asarray(coords, dtype=float))
        if self.type is RelationType.STATIC:
            scaled = cartesian(coords)
            local = scaled * np.array([self.size[0] / 2.0, self.size[1] / 2.0, self.size[2]])
        else:
            r0, phi0, h0 = self.initial
            local = cartesian(
                np.column_stack([coords[:, 0] * r0, coords[:, 1] + phi0, coords[:, 2] * self.size[2] + h0])
            )
        return local + self.origin
