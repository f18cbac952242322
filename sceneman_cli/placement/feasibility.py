"""Collision and static-stability checks for candidate target positions.

A candidate keeps the target's orientation. It is first *settled*: dropped vertically onto the highest
surface under its footprint, provided that surface lies within ``settle_tolerance`` of the candidate's
bottom. It is then stable when

* its centre of mass lies inside the convex hull of the footprint points that touch that surface by at
  least the stability margin: ``stability_margin`` (1 cm), but never more than a quarter of the
  footprint's smallest width (a 2 cm wide object needs 5 mm), so that small objects can stand at all;
* and that hull covers at least ``min_support`` (60 %) of the footprint's area: a sponge half over the
  table edge with its centre of mass just inside is rejected as ``unstable``, as a person would;

and collision-free when, released ``clearance`` above the surface, it keeps at least ``clearance`` from
every other object (exact geometry via trimesh's CollisionManager and python-fcl).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from sceneman_cli.scene.geometry import (
    centre_of_mass_offset,
    local_mesh,
    oriented_vertices,
    pose_matrix,
)
from sceneman_cli.scene.model import Scene

# fcl's distances between meshes are exact to well below this (m).
DISTANCE_SLACK = 1e-4
MAX_HULL_PROBES = 8
PROBE_RINGS = (0.98, 0.8, 0.6, 0.4, 0.2)


class Verdict(str, Enum):
    FEASIBLE = "feasible"
    OFF_FURNITURE = "off_furniture"  # nothing at all under the footprint
    UNSUPPORTED = "unsupported"  # the surface under it is further than the settle tolerance
    UNSTABLE = "unstable"  # centre of mass not over the supporting contact area
    COLLISION = "collision"  # penetrates, or comes closer than the clearance to, another object
    # (set by the placer) settles at a height the relation was never demonstrated at, e.g. onto a can
    # beside the references when the relation keeps the target on their level
    OFF_LEVEL = "off_level"


REJECTIONS = [v for v in Verdict if v is not Verdict.FEASIBLE]


# A clearance or settle distance beyond a metre is no longer a tolerance: with --clearance 1e300 the
# broad phase overflowed and collision checking silently stopped.
MAX_TOLERANCE = 1.0


@dataclass(frozen=True)
class FeasibilityParams:
    clearance: float = 0.005
    settle_tolerance: float = 0.03
    contact_tolerance: float = 0.002
    stability_margin: float = 0.01
    min_support: float = 0.6

    def margin_for(self, footprint_width: float) -> float:
        """The centre-of-mass margin for a footprint this wide: the set margin, at most a quarter of it."""
        return min(self.stability_margin, footprint_width / 4.0)

    def __post_init__(self) -> None:
        import math

        from sceneman_cli.errors import InputError

        for name, zero_allowed in (
            ("clearance", True),
            ("settle_tolerance", False),
            ("contact_tolerance", True),
        ):
            value = getattr(self, name)
            positive = value >= 0 if zero_allowed else value > 0
            if not (math.isfinite(value) and positive and value <= MAX_TOLERANCE):
                rule = f"{'>=' if zero_allowed else '>'} 0 and <= {MAX_TOLERANCE:g} m"
                raise InputError(f"--{name.replace('_', '-')}: must be {rule} (got {value})")
        margin = self.stability_margin
        if not (math.isfinite(margin) and 0 <= margin <= MAX_TOLERANCE):
            raise InputError(f"--stability-margin: must be >= 0 and <= {MAX_TOLERANCE:g} m (got {margin})")
        if not (math.isfinite(self.min_support) and 0 <= self.min_support <= 1):
            raise InputError(f"--min-support: must be in [0, 1] (got {self.min_support})")


def _convex_hull_2d(points: np.ndarray) -> np.ndarray | None:
    """Indices of the 2D convex hull, or None for fewer than 3 non-collinear points."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 3:
        return None
    try:
        return ConvexHull(points).vertices
    except QhullError:
        return None


def _hull(polygon: np.ndarray):
    """The 2D convex hull of ``polygon``, or None for a point or line contact (it would tip)."""
    from scipy.spatial import ConvexHull, QhullError

    if len(polygon) < 3:
        return None
    try:
        return ConvexHull(polygon)
    except QhullError:
        return None


def _inside_hull(point: np.ndarray, polygon: np.ndarray, margin: float) -> bool:
    """Whether ``point`` lies in the convex hull of ``polygon`` (2D) at least ``margin`` from its edges."""
    hull = _hull(polygon)
    if hull is None:
        return False
    return bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= -margin))


def _width(points: np.ndarray) -> float:
    """Smallest width of a 2D point set over a few directions (enough for a margin)."""
    angles = np.linspace(0, np.pi, 12, endpoint=False)
    projections = points @ np.column_stack([np.cos(angles), np.sin(angles)]).T
    return float(np.min(projections.max(axis=0) - projections.min(axis=0)))


def footprint_probes(vertices: np.ndarray, band: float) -> np.ndarray:
    """xy points over the target's underside (relative to its position) used to find what supports it."""
    z_min = vertices[:, 2].min()
    bottom = np.unique(np.round(vertices[vertices[:, 2] <= z_min + band][:, :2], 9), axis=0)
    hull = _convex_hull_2d(bottom)
    if hull is None:
        return bottom
    ring = bottom[hull]
    if len(ring) < MAX_HULL_PROBES:  # e.g. a box's four corners: add the edge midpoints
        ring = np.vstack([ring, (ring + np.roll(ring, -1, axis=0)) / 2])
    if len(ring) > MAX_HULL_PROBES:
        ring = ring[np.linspace(0, len(ring) - 1, MAX_HULL_PROBES).round().astype(int)]
    centre = ring.mean(axis=0)
    # the outer ring just inside the rim, so rays do not graze edges; inner rings so that the supported
    # share of the footprint shrinks gradually as the target slides over an edge
    rings = [centre + share * (ring - centre) for share in PROBE_RINGS]
    return np.vstack([centre, *rings])


_INTERSECTORS: dict[int, tuple[object, object]] = {}


def _intersector(mesh):
    """A ray intersector per (cached, immutable) local mesh, so its spatial index is built once.

    Intel Embree (embreex) is ~30x faster than trimesh's pure-numpy caster; where no embreex wheel exists
    the numpy one gives the same answers up to Embree's float32 precision (well below a micrometre here).
    """
    key = id(mesh)
    if key not in _INTERSECTORS:
        try:
            from trimesh.ray.ray_pyembree import RayMeshIntersector
        except ImportError:
            from trimesh.ray.ray_triangle import RayMeshIntersector
        _INTERSECTORS[key] = (mesh, RayMeshIntersector(mesh))
    return _INTERSECTORS[key][1]


_FCL_GEOMETRY: dict[int, tuple[object, object]] = {}


def _collision_manager():
    """trimesh's CollisionManager, reusing one fcl geometry per (cached, immutable) mesh.

    The stock manager rebuilds the query mesh's BVH on every ``*_single`` call, which dominated the cost
    of checking candidates of non-convex meshes (a mug, a bowl).
    """
    from trimesh.collision import CollisionManager

    class CachingCollisionManager(CollisionManager):
        def _get_fcl_obj(self, mesh):
            key = id(mesh)
            if key not in _FCL_GEOMETRY:
                _FCL_GEOMETRY[key] = (mesh, super()._get_fcl_obj(mesh))
            return _FCL_GEOMETRY[key][1]

    return CachingCollisionManager()


class FeasibilityChecker:
    """Checks positions of one target object against the rest of a scene (built once, queried often).

    A numpy broad phase on AABBs decides which objects a ray or a collision query can involve at all;
    only those are ray-cast (in their own frame, against a cached mesh) or added to the collision manager.
    """

    def __init__(self, scene: Scene, target_id: str, params: FeasibilityParams | None = None):
        self.params = params or FeasibilityParams()
        target = scene.get(target_id)
        self.others = [obj for obj in scene.objects if obj.id != target_id]
        self.meshes = [local_mesh(scene, obj) for obj in self.others]
        self.poses = [pose_matrix(obj) for obj in self.others]
        # Boxes of the collision meshes themselves (a cylinder's prism pokes out of the true cylinder).
        corners = [
            np.asarray(m.vertices).view(np.ndarray) @ p[:3, :3].T + p[:3, 3]
            for m, p in zip(self.meshes, self.poses, strict=True)
        ]
        self.others_lower = np.array([c.min(axis=0) for c in corners]).reshape(-1, 3)
        self.others_upper = np.array([c.max(axis=0) for c in corners]).reshape(-1, 3)
        self.manager = _collision_manager()
        self.in_manager: set[int] = set()

        self.target_mesh = local_mesh(scene, target)
        self.rotation = pose_matrix(target)[:3, :3]
        vertices = oriented_vertices(scene, target)
        self.target_lower = vertices.min(axis=0)  # AABB relative to the position
        self.target_upper = vertices.max(axis=0)
        height = self.target_upper[2] - self.target_lower[2]
        self.probes = footprint_probes(vertices, band=max(1e-3, 0.02 * height))
        self.com_offset = centre_of_mass_offset(scene, target)
        full = _hull(self.probes)
        self.footprint_area = full.volume if full is not None else 0.0  # a 2D hull's "volume" is its area
        self.margin = self.params.margin_for(_width(self.probes)) if len(self.probes) else 0.0
        # Stability depends only on which probes touch the support: memoise it per contact pattern.
        self._stable_for_contacts: dict[bytes, bool] = {}

    def _surface_heights(self, origins: np.ndarray) -> np.ndarray:
        """Height of the first surface hit by a downward ray from each origin (-inf where none)."""
        hit_z = np.full(len(origins), -np.inf)
        for j, mesh in enumerate(self.meshes):
            lower, upper = self.others_lower[j], self.others_upper[j]
            rays = np.flatnonzero(
                np.all((origins[:, :2] >= lower[:2]) & (origins[:, :2] <= upper[:2]), axis=1)
                & (origins[:, 2] >= lower[2])
            )
            if len(rays) == 0:
                continue
            pose = self.poses[j]
            local_origins = (origins[rays] - pose[:3, 3]) @ pose[:3, :3]
            local_down = np.tile(-pose[2, :3], (len(rays), 1))  # world -z in the object's frame
            locations, index, _ = _intersector(mesh).intersects_location(
                local_origins, local_down, multiple_hits=False
            )
            if len(index):
                world_z = locations @ pose[2, :3] + pose[2, 3]
                np.maximum.at(hit_z, rays[index], world_z)
        return hit_z

    def settle(self, positions: np.ndarray) -> tuple[list[Verdict | None], np.ndarray]:
        """Drop each position onto its support; verdicts are None where support and stability hold."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        n, n_probes = len(positions), len(self.probes)
        verdicts: list[Verdict | None] = [Verdict.OFF_FURNITURE] * n
        settled = positions.copy()
        tol = self.params.settle_tolerance
        bottoms = positions[:, 2] + self.target_lower[2]
        origins = np.empty((n * n_probes, 3))
        origins[:, :2] = (positions[:, None, :2] + self.probes[None, :, :]).reshape(-1, 2)
        origins[:, 2] = np.repeat(bottoms + tol, n_probes)
        hit_z = self._surface_heights(origins).reshape(n, n_probes)
        for i in range(n):
            support = hit_z[i].max()
            if not np.isfinite(support):
                continue  # OFF_FURNITURE
            if support < bottoms[i] - tol:
                verdicts[i] = Verdict.UNSUPPORTED
                continue
            settled[i, 2] += support - bottoms[i]
            touching = hit_z[i] >= support - self.params.contact_tolerance
            verdicts[i] = None if self._stable(touching) else Verdict.UNSTABLE
        return verdicts, settled

    def _stable(self, touching: np.ndarray) -> bool:
        key = np.packbits(touching).tobytes()
        if key not in self._stable_for_contacts:
            self._stable_for_contacts[key] = self._supported_share(touching) >= self.params.min_support and (
                _inside_hull(self.com_offset[:2], self.probes[touching], self.margin)
            )
        return self._stable_for_contacts[key]

    def _supported_share(self, touching: np.ndarray) -> float:
        """Area of the hull of the touching footprint points over that of all of them."""
        hull = _hull(self.probes[touching])
        if hull is None or self.footprint_area <= 0:
            return 0.0
        return float(hull.volume / self.footprint_area)

    def collides(self, position: np.ndarray) -> bool:
        """Released ``clearance`` above the settled position, does it come closer than ``clearance``?"""
        clearance = self.params.clearance
        lifted = np.asarray(position, dtype=float) + [0.0, 0.0, clearance]
        # Boxes further apart than this cannot hold geometry closer than it: no exact query needed.
        reach = max(clearance - DISTANCE_SLACK, 0.0)
        lower, upper = lifted + self.target_lower - reach, lifted + self.target_upper + reach
        near = np.flatnonzero(np.all((lower < self.others_upper) & (upper > self.others_lower), axis=1))
        if len(near) == 0:
            return False
        for j in near:
            if j not in self.in_manager:
                self.manager.add_object(self.others[j].id, self.meshes[j], self.poses[j])
                self.in_manager.add(int(j))
        transform = np.eye(4)
        transform[:3, :3] = self.rotation
        transform[:3, 3] = lifted
        if reach == 0:
            return self.manager.in_collision_single(self.target_mesh, transform)
        # fcl reports penetration as a distance <= 0, so one distance query also covers collision
        return self.manager.min_distance_single(self.target_mesh, transform) < reach

    def check(self, positions: np.ndarray) -> tuple[list[Verdict], np.ndarray]:
        """Full check of several positions; returns verdicts and settled positions."""
        verdicts, settled = self.settle(positions)
        final = [
            v if v is not None else (Verdict.COLLISION if self.collides(settled[i]) else Verdict.FEASIBLE)
            for i, v in enumerate(verdicts)
        ]
        return final, settled
