"""The feasibility checker as it was before issue 10, kept as the exact reference the fast one is tested
against: every candidate ray-cast against every object's mesh and every collision checked by fcl
through trimesh's CollisionManager, with no screening.
"""

from __future__ import annotations

import numpy as np

from sceneman_cli.placement.feasibility import (
    FeasibilityParams,
    Verdict,
    _hull,
    _inside_hull,
    _width,
    footprint_probes,
)
from sceneman_cli.scene.geometry import (
    centre_of_mass_offset,
    local_mesh,
    oriented_vertices,
    pose_matrix,
)
from sceneman_cli.scene.model import Scene

DISTANCE_SLACK = 1e-4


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


class ExactChecker:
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

    # the interface the placer uses: no screening, every collision through fcl
    def screen(self, positions, only=None):
        return np.full(len(np.atleast_2d(positions)), 2), [None] * len(np.atleast_2d(positions))

    def collides_exactly(self, position, neighbours) -> bool:
        return self.collides(position)
