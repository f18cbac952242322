"""An independent reference for the feasibility checker: every candidate ray-cast against every other
object's mesh and every collision a python-fcl query through a broad-phase manager, with no screening.

It takes only the rules from sceneman (the options, the verdicts and the constants that define the
footprint probes and the cylinder's collision prism, see ``sceneman_cli/placement/feasibility.py``) and
builds everything else itself from the scene with trimesh, python-fcl, scipy and numpy: the meshes, the
poses, the centre of mass, the footprint probes and its hulls. A shared helper can therefore not make
the fast checker and its reference wrong in the same way.
"""

from __future__ import annotations

import functools

import numpy as np

from sceneman_cli.placement.feasibility import (
    DISTANCE_SLACK,
    MAX_HULL_PROBES,
    PROBE_RINGS,
    FeasibilityParams,
    Verdict,
)
from sceneman_cli.scene.geometry import CYLINDER_SECTIONS
from sceneman_cli.scene.model import Scene

MARGIN_DIRECTIONS = 12  # the footprint's width is its smallest extent over this many directions


@functools.lru_cache(maxsize=256)
def _box(size: tuple[float, float, float]):
    import trimesh

    return trimesh.creation.box(extents=size)


@functools.lru_cache(maxsize=256)
def _prism(radius: float, height: float):
    """A cylinder as it collides: the prism of CYLINDER_SECTIONS sides around it (its faces touch it)."""
    import trimesh

    return trimesh.creation.cylinder(
        radius / np.cos(np.pi / CYLINDER_SECTIONS), height, sections=CYLINDER_SECTIONS
    )


@functools.lru_cache(maxsize=64)
def _mesh_file(path: str):
    import trimesh

    return trimesh.load(path, force="mesh", process=True)


def object_mesh(scene: Scene, obj):
    """The object's geometry in its own frame (cached: never modify it)."""
    geometry = obj.geometry
    if geometry.type == "box":
        return _box(tuple(geometry.size))
    if geometry.type == "cylinder":
        return _prism(geometry.radius, geometry.height)
    return _mesh_file(str(scene.mesh_path(obj)))


def pose(obj) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat(obj.orientation).as_matrix()  # [x, y, z, w], normalised
    matrix[:3, 3] = obj.position
    return matrix


def hull_2d(points: np.ndarray):
    """The convex hull of 2D points, or None for a point or a line (nothing can stand on it)."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 3:
        return None
    try:
        return ConvexHull(points)
    except QhullError:
        return None


def footprint_probes(vertices: np.ndarray, band: float) -> np.ndarray:
    """xy points under the target (relative to its position): the centre of the bottom's convex hull and
    rings at PROBE_RINGS of the way to the hull's corners (MAX_HULL_PROBES of them: a box's four corners
    and its edge midpoints; a polygon of more corners thinned evenly)."""
    bottom = vertices[vertices[:, 2] <= vertices[:, 2].min() + band][:, :2]
    bottom = np.unique(np.round(bottom, 9), axis=0)
    hull = hull_2d(bottom)
    if hull is None:
        return bottom
    ring = bottom[hull.vertices]
    if len(ring) < MAX_HULL_PROBES:
        ring = np.vstack([ring, (ring + np.roll(ring, -1, axis=0)) / 2])
    if len(ring) > MAX_HULL_PROBES:
        ring = ring[np.linspace(0, len(ring) - 1, MAX_HULL_PROBES).round().astype(int)]
    centre = ring.mean(axis=0)
    return np.vstack([centre, *(centre + share * (ring - centre) for share in PROBE_RINGS)])


def smallest_width(points: np.ndarray) -> float:
    angles = np.linspace(0, np.pi, MARGIN_DIRECTIONS, endpoint=False)
    extents = points @ np.column_stack([np.cos(angles), np.sin(angles)]).T
    return float(np.min(extents.max(axis=0) - extents.min(axis=0)))


def inside_by(point: np.ndarray, polygon: np.ndarray, margin: float) -> bool:
    """Whether ``point`` lies in the convex hull of ``polygon`` at least ``margin`` from every edge."""
    hull = hull_2d(polygon)
    return hull is not None and bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= -margin))


_INTERSECTORS: dict[int, object] = {}


def _intersector(mesh):
    """A ray intersector per cached mesh (Embree where its wheel exists, else trimesh's numpy caster)."""
    if id(mesh) not in _INTERSECTORS:
        try:
            from trimesh.ray.ray_pyembree import RayMeshIntersector
        except ImportError:
            from trimesh.ray.ray_triangle import RayMeshIntersector
        _INTERSECTORS[id(mesh)] = RayMeshIntersector(mesh)
    return _INTERSECTORS[id(mesh)]


_BVHS: dict[int, object] = {}


def _bvh(mesh):
    """python-fcl's BVH of a cached mesh, built once."""
    import fcl

    if id(mesh) not in _BVHS:
        model = fcl.BVHModel()
        model.beginModel(len(mesh.vertices), len(mesh.faces))
        model.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32))
        model.endModel()
        _BVHS[id(mesh)] = model
    return _BVHS[id(mesh)]


def _fcl_object(mesh, transform: np.ndarray):
    import fcl

    return fcl.CollisionObject(_bvh(mesh), fcl.Transform(transform[:3, :3], transform[:3, 3]))


class ExactChecker:
    """Checks positions of one target object against the rest of a scene, exactly and one by one.

    A numpy test on boxes only skips objects a ray or a collision query cannot reach at all.
    """

    def __init__(self, scene: Scene, target_id: str, params: FeasibilityParams | None = None):
        self.params = params or FeasibilityParams()
        target = scene.get(target_id)
        self.others = [obj for obj in scene.objects if obj.id != target_id]
        self.meshes = [object_mesh(scene, obj) for obj in self.others]
        self.poses = [pose(obj) for obj in self.others]
        corners = [
            np.asarray(mesh.vertices) @ p[:3, :3].T + p[:3, 3]
            for mesh, p in zip(self.meshes, self.poses, strict=True)
        ]
        self.others_lower = np.array([c.min(axis=0) for c in corners]).reshape(-1, 3)
        self.others_upper = np.array([c.max(axis=0) for c in corners]).reshape(-1, 3)
        self.fcl_others = [_fcl_object(mesh, p) for mesh, p in zip(self.meshes, self.poses, strict=True)]

        self.target_mesh = object_mesh(scene, target)
        self.rotation = pose(target)[:3, :3]
        vertices = np.asarray(self.target_mesh.vertices) @ self.rotation.T  # world orientation, at the origin
        self.target_lower = vertices.min(axis=0)
        self.target_upper = vertices.max(axis=0)
        height = self.target_upper[2] - self.target_lower[2]
        self.probes = footprint_probes(vertices, band=max(1e-3, 0.02 * height))
        mesh = self.target_mesh
        centre = mesh.center_mass if mesh.is_watertight and mesh.volume > 0 else mesh.centroid
        self.com_offset = self.rotation @ np.asarray(centre)
        full = hull_2d(self.probes)
        self.footprint_area = full.volume if full is not None else 0.0  # a 2D hull's "volume" is its area
        self.margin = self.params.margin_for(smallest_width(self.probes)) if len(self.probes) else 0.0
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
            transform = self.poses[j]
            local_origins = (origins[rays] - transform[:3, 3]) @ transform[:3, :3]
            local_down = np.tile(-transform[2, :3], (len(rays), 1))  # world -z in the object's frame
            locations, index, _ = _intersector(mesh).intersects_location(
                local_origins, local_down, multiple_hits=False
            )
            if len(index):
                world_z = locations @ transform[2, :3] + transform[2, 3]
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
            verdicts[i] = self._stability(touching)
        return verdicts, settled

    def _stability(self, touching: np.ndarray) -> Verdict | None:
        """Enough of the footprint touches (else over the edge), and the centre of mass is over the
        touching part by the margin, which the touching part's own width may shrink (else outside);
        memoised per contact pattern: it depends on nothing else."""
        key = np.packbits(touching).tobytes()
        if key not in self._stable_for_contacts:
            contact = hull_2d(self.probes[touching])
            area = contact.volume if contact is not None else 0.0
            share = area / self.footprint_area if self.footprint_area > 0 else 0.0
            margin = min(self.margin, self.params.margin_for(smallest_width(self.probes[touching])))
            if share < self.params.min_support:
                verdict = Verdict.OVER_EDGE
            elif inside_by(self.com_offset[:2], self.probes[touching], margin):
                verdict = None
            else:
                verdict = Verdict.COM_OUTSIDE
            self._stable_for_contacts[key] = verdict
        return self._stable_for_contacts[key]

    def collides(self, position: np.ndarray) -> bool:
        """Released ``clearance`` above the settled position, does it come closer than ``clearance``?"""
        import fcl

        clearance = self.params.clearance
        lifted = np.asarray(position, dtype=float) + [0.0, 0.0, clearance]
        # Boxes further apart than this cannot hold geometry closer than it: no exact query needed.
        reach = max(clearance - DISTANCE_SLACK, 0.0)
        lower, upper = lifted + self.target_lower - reach, lifted + self.target_upper + reach
        near = np.flatnonzero(np.all((lower < self.others_upper) & (upper > self.others_lower), axis=1))
        if len(near) == 0:
            return False
        manager = fcl.DynamicAABBTreeCollisionManager()
        manager.registerObjects([self.fcl_others[j] for j in near])
        manager.setup()
        transform = np.eye(4)
        transform[:3, :3] = self.rotation
        transform[:3, 3] = lifted
        target = _fcl_object(self.target_mesh, transform)
        if reach == 0:
            data = fcl.CollisionData()
            manager.collide(target, data, fcl.defaultCollisionCallback)
            return bool(data.result.is_collision)
        # a signed distance: penetration is <= 0, so one query also covers collision
        data = fcl.DistanceData(fcl.DistanceRequest(enable_signed_distance=True))
        manager.distance(target, data, fcl.defaultDistanceCallback)
        return data.result.min_distance < reach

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
