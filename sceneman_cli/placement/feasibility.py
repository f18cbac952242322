"""Collision and static-stability checks for candidate target positions.

A candidate keeps the target's orientation. It is first *settled*: dropped vertically onto the highest
surface under its footprint, provided that surface lies within ``settle_tolerance`` of the candidate's
bottom. It is then stable when

* its centre of mass lies inside the convex hull of the footprint points that touch that surface by at
  least the stability margin: ``stability_margin`` (1 cm), but never more than a quarter of the
  footprint's smallest width (a 2 cm wide object needs 5 mm), so that small objects can stand at all;
* and that hull covers at least ``min_support`` (60 %) of the footprint's area: a sponge half over the
  table edge with its centre of mass just inside is rejected as ``over_edge``, as a person would (a
  centre of mass outside the contact area is ``com_outside``);

and collision-free when, released ``clearance`` above the surface, it keeps at least ``clearance`` from
every other object (exact geometry via python-fcl).

How it stays fast at any scene size (the verdicts are those of checking every candidate exactly, which
the tests prove against an independent exact checker in ``tests/exact_feasibility.py``):

* the scene's geometry is built once per scene and shared by every query on it (:func:`scene_geometry`),
  and so is each target's checker (for every orientation the placer turns it to); boxes and cylinders
  are closed-form (their boxes, cross-sections and hulls need no mesh, nor a convexity test), all
  objects' boxes are found at once, and the rest (cross-sections, hull vertices, fcl objects, ray
  casters) only for the objects the broad phase finds near a candidate, so a fresh scene of 2,000 boxes
  costs little more than one of 10;
* a numpy broad phase over all objects' boxes at once lets a candidate meet only its neighbours;
* support under boxes and cylinders standing upright (axis vertical, any rotation about it) is found
  exactly by a footprint test against their polygon; only other meshes are ray-cast, in one call each;
* collision: candidates whose clearance-inflated box meets no other object's box are free; a candidate
  with a vertex strictly inside an upright prism collides; only the rest go to fcl, one direct
  distance (or collision) query per neighbour.
"""

from __future__ import annotations

import functools
from enum import Enum

import numpy as np

from sceneman_cli.placement.options import FeasibilityParams
from sceneman_cli.scene.geometry import (
    BOX_SIGNS,
    CYLINDER_SECTIONS,
    Shape,
    centre_of_mass_offset,
    hull3d_vertices,
    rotation_matrices,
    rotation_matrix,
    shape_of,
)
from sceneman_cli.scene.meshfile import mesh_points
from sceneman_cli.scene.model import Scene

# fcl's distances between meshes are exact to well below this (m).
DISTANCE_SLACK = 1e-4
MAX_HULL_PROBES = 8
PROBE_RINGS = (0.98, 0.8, 0.6, 0.4, 0.2)


class Verdict(str, Enum):
    FEASIBLE = "feasible"
    OFF_FURNITURE = "off_furniture"  # nothing at all under the footprint
    UNSUPPORTED = "unsupported"  # the surface under it is further than the settle tolerance
    OVER_EDGE = "over_edge"  # less than min_support of the footprint rests on the support
    COM_OUTSIDE = "com_outside"  # the centre of mass is not inside the contact area by the margin
    COLLISION = "collision"  # penetrates, or comes closer than the clearance to, another object
    # (set by the placer) settles at a height the relation was never demonstrated at, e.g. onto a can
    # beside the references when the relation keeps the target on their level
    OFF_LEVEL = "off_level"
    # (set by the placer) below the relation's density floor: a spot the relation was never demonstrated
    # at, however free it is (left of the knife for "right of the knife")
    IMPROBABLE = "improbable"


REJECTIONS = [v for v in Verdict if v is not Verdict.FEASIBLE]


def _qhull_2d(points: np.ndarray) -> np.ndarray | None:
    """Indices of the 2D convex hull in qhull's order, or None for fewer than 3 non-collinear points."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 3:
        return None
    try:
        return ConvexHull(points).vertices
    except QhullError:
        return None


def _ccw_hull(points: np.ndarray) -> np.ndarray | None:
    """Indices of the 2D convex hull counter-clockwise (Andrew's monotone chain), or None when it has no
    area (a point or line contact, which would tip)."""
    if len(points) < 3:
        return None
    xy = points.tolist()  # plain floats: a Python loop over numpy scalars is ten times slower
    order = sorted(range(len(xy)), key=xy.__getitem__)
    chain: list[int] = []
    for sweep in (order, order[::-1]):  # the lower hull, then the upper one
        start = len(chain)
        for i in sweep:
            px, py = xy[i]
            while len(chain) >= start + 2:
                (ox, oy), (ax, ay) = xy[chain[-2]], xy[chain[-1]]
                if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0:
                    break
                chain.pop()
            chain.append(i)
        chain.pop()  # each half's last point starts the other half
    if len(chain) < 3:
        return None
    ring = [xy[i] for i in chain]
    extent = max(max(c) - min(c) for c in zip(*xy, strict=True))
    if _area(ring) <= FLAT_AREA * extent**2:  # collinear up to rounding
        return None
    return np.array(chain)


# a hull thinner than this share of its extent squared is a line to rounding (qhull rejects those too)
FLAT_AREA = 1e-12


def _area(ring: list) -> float:
    """The area of a counter-clockwise polygon (the shoelace formula on plain floats)."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1], strict=True))


class _Hull2D:
    """A 2D convex polygon: its area and its edges as half-planes a x + b y + c <= 0 (unit normals)."""

    def __init__(self, ring: np.ndarray):
        self.ring = ring
        self.volume = _area(ring.tolist())  # named as scipy's: a 2D hull's "volume" is its area

    @functools.cached_property
    def equations(self) -> np.ndarray:
        edges = np.roll(self.ring, -1, axis=0) - self.ring
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for a counter-clockwise ring
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return np.column_stack([normals, -np.sum(normals * self.ring, axis=1)])


def _hull(polygon: np.ndarray) -> _Hull2D | None:
    """The 2D convex hull of ``polygon``, or None for a point or line contact (it would tip)."""
    corners = _ccw_hull(polygon)
    return None if corners is None else _Hull2D(polygon[corners])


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


def footprint_probes(vertices: np.ndarray, band: float, few_corners: bool = False) -> np.ndarray:
    """xy points over the target's underside (relative to its position) used to find what supports it.

    Which probes a ring of more than MAX_HULL_PROBES corners keeps depends on where qhull starts it;
    ``few_corners`` says the underside has fewer (a box's four), whose probes are the same in any order.
    """
    z_min = vertices[:, 2].min()
    bottom = np.unique(np.round(vertices[vertices[:, 2] <= z_min + band][:, :2], 9), axis=0)
    hull = _ccw_hull(bottom) if few_corners else _qhull_2d(bottom)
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


_INTERSECTORS: dict[int, tuple[Shape, object]] = {}


def _intersector(shape: Shape):
    """A ray intersector per (cached, immutable) shape, so its spatial index is built once.

    Intel Embree (embreex) is ~30x faster than trimesh's pure-numpy caster; where no embreex wheel exists
    the numpy one gives the same answers up to Embree's float32 precision (well below a micrometre here).
    """
    key = id(shape)
    if key not in _INTERSECTORS:
        try:
            from trimesh.ray.ray_pyembree import RayMeshIntersector
        except ImportError:
            from trimesh.ray.ray_triangle import RayMeshIntersector
        _INTERSECTORS[key] = (shape, RayMeshIntersector(shape.mesh))
    return _INTERSECTORS[key][1]


_BVH: dict[int, tuple[Shape, object]] = {}


def _bvh(shape: Shape):
    """fcl's BVH of a (cached, immutable) shape's triangles, built once."""
    key = id(shape)
    if key not in _BVH:
        import fcl

        bvh = fcl.BVHModel()
        bvh.beginModel(num_tris_=len(shape.faces), num_vertices_=len(shape.vertices))
        bvh.addSubModel(verts=shape.vertices, triangles=shape.faces)
        bvh.endModel()
        _BVH[key] = (shape, bvh)
    return _BVH[key][1]


def _fcl_object(shape: Shape, rotation: np.ndarray, translation: np.ndarray):
    import fcl

    return fcl.CollisionObject(_bvh(shape), fcl.Transform(np.array(rotation), np.array(translation)))


# Slack of the exact footprint and inside tests: far above float error, far below any tolerance.
INSIDE_SLACK = 1e-7
MAX_COLLISION_VERTICES = 48


def _hull_at(shape: Shape, rotation: np.ndarray, offset: np.ndarray | float = 0.0) -> np.ndarray:
    """Up to MAX_COLLISION_VERTICES of the shape's hull vertices rotated and moved by ``offset``."""
    if shape.kind == "mesh":
        vertices = hull3d_vertices(shape.vertices @ rotation.T + offset)
    else:  # a primitive's hull vertices are known: only their order (lexicographic) is left to find
        vertices = np.unique((shape.hull_points @ rotation.T + offset).round(12), axis=0)
    pick = np.linspace(0, len(vertices) - 1, min(len(vertices), MAX_COLLISION_VERTICES)).round()
    return vertices[pick.astype(int)]


def _stands_upright(rotation: np.ndarray) -> bool:
    return abs(abs(rotation[2, 2]) - 1.0) <= 1e-12


class SceneGeometry:
    """What feasibility needs of every object of one scene (see :func:`scene_geometry`).

    Built up front, in closed form for boxes and cylinders, only what the broad phase reads: every
    object's box and whether it stands upright. The rest (cross-sections, hull vertices, fcl objects,
    ray casters) is made on first use, for the objects the broad phase finds near a candidate.
    """

    def __init__(self, scene: Scene):
        self.scene = scene
        objects = scene.objects
        self.index = {obj.id: j for j, obj in enumerate(objects)}
        self.rotations = rotation_matrices([obj.orientation for obj in objects])
        self.centres = np.array([obj.position for obj in objects], dtype=float).reshape(-1, 3)
        n = len(objects)
        self.lower, self.upper = np.empty((n, 3)), np.empty((n, 3))
        self._upright = np.abs(np.abs(self.rotations[:, 2, 2]) - 1.0) <= 1e-12
        self._shapes: dict[int, Shape] = {}
        self._planes: dict[int, np.ndarray] = {}
        kinds = [obj.geometry.type for obj in objects]
        boxes = [j for j, kind in enumerate(kinds) if kind == "box"]
        if boxes:  # a box's corners straight from its size: no shape needed to find its AABB
            half = np.array([objects[j].geometry.size for j in boxes]) / 2.0
            self._set_bounds(boxes, BOX_SIGNS[None] * half[:, None])
        cylinders = [j for j, kind in enumerate(kinds) if kind == "cylinder"]
        if cylinders:
            self._set_bounds(cylinders, np.stack([self.shape(j).hull_points for j in cylinders]))
        # a mesh's box from the vertices its faces use (a plain OBJ file needs no trimesh for them); whether
        # it is an upright prism is found when the broad phase first meets it
        self._unsure_upright = set()
        for j in (j for j, kind in enumerate(kinds) if kind == "mesh"):
            points = mesh_points(scene.mesh_path(objects[j])) @ self.rotations[j].T + self.centres[j]
            self.lower[j], self.upper[j] = points.min(axis=0), points.max(axis=0)
            if self._upright[j]:
                self._unsure_upright.add(j)
        self._fcl: dict[int, object] = {}
        self._hull_vertices: dict[int, np.ndarray] = {}
        self._checkers: dict[tuple, FeasibilityChecker] = {}

    def _set_bounds(self, rows: list[int], local_points: np.ndarray) -> None:
        """The world AABBs of objects ``rows`` (the boxes of the collision shapes themselves) at once."""
        world = np.matmul(local_points, self.rotations[rows].transpose(0, 2, 1)) + self.centres[rows, None]
        self.lower[rows], self.upper[rows] = world.min(axis=1), world.max(axis=1)

    def shape(self, j: int) -> Shape:
        if j not in self._shapes:
            self._shapes[j] = shape_of(self.scene, self.scene.objects[j])
        return self._shapes[j]

    @staticmethod
    def _upright_prism(shape: Shape, rotation: np.ndarray) -> np.ndarray | None:
        """Half-planes of the cross-section of a box, a cylinder or a straight convex prism mesh when its
        axis stands vertical, else None."""
        if not _stands_upright(rotation):
            return None
        if shape.kind != "mesh":
            return shape.cross_section
        local = shape.vertices
        if len(local) > 2 * CYLINDER_SECTIONS + 2 or not shape.mesh.is_convex:
            return None
        z = local[:, 2]
        on_caps = np.isclose(z, z.min(), atol=1e-12) | np.isclose(z, z.max(), atol=1e-12)
        hull = _hull(local[:, :2])
        if not on_caps.all() or hull is None:
            return None
        bottom, top = local[z <= z.min() + 1e-12, :2], local[z >= z.max() - 1e-12, :2]
        if len(bottom) != len(top) or not np.allclose(np.unique(bottom.round(12), axis=0),
                                                     np.unique(top.round(12), axis=0)):  # fmt: skip
            return None  # not a straight prism
        return hull.equations

    def upright_of(self, rows: np.ndarray) -> np.ndarray:
        """Whether objects ``rows`` are upright prisms (boxes, cylinders or meshes of that shape)."""
        for j in self._unsure_upright.intersection(rows.tolist()):
            self._unsure_upright.discard(j)
            prism = self._upright_prism(self.shape(j), self.rotations[j])
            self._upright[j] = prism is not None
            if prism is not None:
                self._planes[j] = prism
        return self._upright[rows]

    def planes(self, j: int) -> np.ndarray:
        """Upright object ``j``'s cross-section as half-planes in its own xy."""
        if j not in self._planes:
            self._planes[j] = self.shape(j).cross_section
        return self._planes[j]

    def hull_vertices(self, j: int) -> np.ndarray:
        """Up to MAX_COLLISION_VERTICES vertices of object ``j``'s convex hull, in the world frame."""
        if j not in self._hull_vertices:
            self._hull_vertices[j] = _hull_at(self.shape(j), self.rotations[j], self.centres[j])
        return self._hull_vertices[j]

    def fcl_object(self, j: int):
        if j not in self._fcl:
            self._fcl[j] = _fcl_object(self.shape(j), self.rotations[j], self.centres[j])
        return self._fcl[j]

    def local_xy(self, j: int, points: np.ndarray) -> np.ndarray:
        return ((points - self.centres[j]) @ self.rotations[j])[:, :2]

    def inside_footprint(self, j: int, points: np.ndarray, slack: float = 0.0) -> np.ndarray:
        """Whether points lie over (or under) upright prism ``j``'s cross-section, ``slack`` inside it."""
        planes = self.planes(j)
        return np.all(self.local_xy(j, points) @ planes[:, :2].T + planes[:, 2] <= -slack, axis=1)

    def checker(
        self, target_id: str, params: FeasibilityParams | None = None, orientation: tuple | None = None
    ) -> FeasibilityChecker:
        """The target's checker on this scene, built once per (target, parameters, orientation).

        ``orientation`` turns the target (a quaternion): the rest of the scene, and this geometry of it,
        stay as they are, since a target never meets itself.
        """
        params = params or FeasibilityParams()
        key = (target_id, params, orientation)
        if key not in self._checkers:
            self._checkers[key] = FeasibilityChecker(self.scene, target_id, params, self, orientation)
        return self._checkers[key]


_SCENE_GEOMETRY: dict[int, SceneGeometry] = {}
MAX_CACHED_SCENES = 16


def scene_geometry(scene: Scene) -> SceneGeometry:
    """The scene's :class:`SceneGeometry`, cached per scene object (scenes are never changed in place:
    ``Scene.moved`` returns a new one), so that every query of a batch on one scene shares it."""
    key = id(scene)
    cached = _SCENE_GEOMETRY.pop(key, None)
    if cached is None or cached.scene is not scene:
        if len(_SCENE_GEOMETRY) >= MAX_CACHED_SCENES:
            _SCENE_GEOMETRY.pop(next(iter(_SCENE_GEOMETRY)))  # the least recently used
        cached = SceneGeometry(scene)
    _SCENE_GEOMETRY[key] = cached
    return cached


FREE, HIT, EXACT = 0, 1, 2  # collision screening: surely free, surely colliding, ask fcl


class FeasibilityChecker:
    """Checks positions of one target object against the rest of a scene (built once, queried often)."""

    def __init__(
        self,
        scene: Scene,
        target_id: str,
        params: FeasibilityParams | None = None,
        geometry: SceneGeometry | None = None,
        orientation: tuple | None = None,
    ):
        self.params = params or FeasibilityParams()
        self.geometry = geometry or scene_geometry(scene)
        target = scene.get(target_id)
        if orientation is not None:
            target = target.model_copy(update={"orientation": orientation})
        self.target_index = self.geometry.index[target_id]
        self.target_shape = shape_of(scene, target)
        self.rotation = rotation_matrix(target.orientation)
        vertices = self.target_shape.vertices @ self.rotation.T
        self.target_lower = vertices.min(axis=0)  # AABB relative to the position
        self.target_upper = vertices.max(axis=0)
        height = self.target_upper[2] - self.target_lower[2]
        few_corners = self.target_shape.kind == "box"
        self.probes = footprint_probes(vertices, band=max(1e-3, 0.02 * height), few_corners=few_corners)
        self.probe_lower = self.probes.min(axis=0) if len(self.probes) else np.zeros(2)
        self.probe_upper = self.probes.max(axis=0) if len(self.probes) else np.zeros(2)
        # points of the target for the sure-collision screen: its extreme vertices (those of its convex
        # hull), which are the first to enter an obstacle
        self.collision_vertices = _hull_at(self.target_shape, self.rotation)
        self.target_planes = SceneGeometry._upright_prism(self.target_shape, self.rotation)
        self.com_offset = centre_of_mass_offset(scene, target)
        full = _hull(self.probes)
        self.footprint_area = full.volume if full is not None else 0.0  # a 2D hull's "volume" is its area
        self.margin = self.params.margin_for(_width(self.probes)) if len(self.probes) else 0.0
        # Stability depends only on which probes touch the support: memoise it per contact pattern.
        self._stable_for_contacts: dict[bytes, Verdict | None] = {}

    def _region(self, xy_lower, xy_upper, z_upper, z_lower=-np.inf) -> np.ndarray:
        """Indices of the other objects whose boxes meet the box around a whole chunk of candidates: a
        cheap first cut (one pass over the objects) before comparing candidates with objects pairwise."""
        geo = self.geometry
        inside = (
            np.all(geo.lower[:, :2] <= xy_upper, axis=1)
            & np.all(geo.upper[:, :2] >= xy_lower, axis=1)
            & (geo.lower[:, 2] <= z_upper)
            & (geo.upper[:, 2] >= z_lower)
        )
        inside[self.target_index] = False
        return np.flatnonzero(inside)

    def _surface_heights(self, positions: np.ndarray, origin_z: np.ndarray) -> np.ndarray:
        """(n, probes) height of the first surface hit by a downward ray from each probe (-inf: none)."""
        geo = self.geometry
        n, n_probes = len(positions), len(self.probes)
        hit_z = np.full(n * n_probes, -np.inf)
        foot_lower = positions[:, :2] + self.probe_lower
        foot_upper = positions[:, :2] + self.probe_upper
        region = self._region(foot_lower.min(axis=0), foot_upper.max(axis=0), origin_z.max())
        near = (
            np.all(foot_lower[:, None, :] <= geo.upper[None, region, :2], axis=2)
            & np.all(foot_upper[:, None, :] >= geo.lower[None, region, :2], axis=2)
            & (origin_z[:, None] >= geo.lower[None, region, 2])
        )
        met = np.flatnonzero(near.any(axis=0))
        upright = geo.upright_of(region[met])
        for column, is_upright in zip(met, upright, strict=True):
            j = region[column]
            candidates = np.flatnonzero(near[:, column])
            rays = (candidates[:, None] * n_probes + np.arange(n_probes)).ravel()
            origins = np.empty((len(rays), 3))
            origins[:, :2] = (positions[candidates, None, :2] + self.probes[None, :, :]).reshape(-1, 2)
            origins[:, 2] = np.repeat(origin_z[candidates], n_probes)
            lower, upper = geo.lower[j], geo.upper[j]
            if is_upright:
                # an exact footprint test: the ray meets the top face, or from inside the bottom one
                over = geo.inside_footprint(j, origins)
                z = np.where(origins[over, 2] >= upper[2], upper[2], lower[2])
                np.maximum.at(hit_z, rays[over], z)
                continue
            keep = np.all((origins[:, :2] >= lower[:2]) & (origins[:, :2] <= upper[:2]), axis=1)
            rays, origins = rays[keep], origins[keep]
            if len(rays) == 0:
                continue
            rotation, centre = geo.rotations[j], geo.centres[j]
            local_origins = (origins - centre) @ rotation
            local_down = np.tile(-rotation[2, :3], (len(rays), 1))  # world -z in the object's frame
            locations, index, _ = _intersector(geo.shape(j)).intersects_location(
                local_origins, local_down, multiple_hits=False
            )
            if len(index):
                world_z = locations @ rotation[2, :3] + centre[2]
                np.maximum.at(hit_z, rays[index], world_z)
        return hit_z.reshape(n, n_probes)

    def settle(self, positions: np.ndarray) -> tuple[list[Verdict | None], np.ndarray]:
        """Drop each position onto its support; verdicts are None where support and stability hold."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        n = len(positions)
        verdicts: list[Verdict | None] = [Verdict.OFF_FURNITURE] * n
        settled = positions.copy()
        tol = self.params.settle_tolerance
        bottoms = positions[:, 2] + self.target_lower[2]
        hit_z = self._surface_heights(positions, bottoms + tol)
        supports = hit_z.max(axis=1)
        for i in range(n):
            support = supports[i]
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
        """None when stable, else why not (memoised per contact pattern: it depends on nothing else). The
        margin shrinks with the contact area's width too: a block on a narrow top needs less of it."""
        key = np.packbits(touching).tobytes()
        if key not in self._stable_for_contacts:
            contact = self.probes[touching]
            if self._supported_share(touching) < self.params.min_support:
                verdict = Verdict.OVER_EDGE
            else:
                margin = min(self.margin, self.params.margin_for(_width(contact)))
                verdict = None if _inside_hull(self.com_offset[:2], contact, margin) else Verdict.COM_OUTSIDE
            self._stable_for_contacts[key] = verdict
        return self._stable_for_contacts[key]

    def _supported_share(self, touching: np.ndarray) -> float:
        """Area of the hull of the touching footprint points over that of all of them."""
        hull = _hull(self.probes[touching])
        if hull is None or self.footprint_area <= 0:
            return 0.0
        return float(hull.volume / self.footprint_area)

    def _reach(self) -> float:
        # Boxes further apart than this cannot hold geometry closer than it: no exact query needed.
        return max(self.params.clearance - DISTANCE_SLACK, 0.0)

    def screen(
        self, positions: np.ndarray, only: np.ndarray | None = None
    ) -> tuple[np.ndarray, list[np.ndarray]]:
        """Collision screening of settled positions at once: FREE / HIT / EXACT each, and the neighbours
        (objects whose box comes within reach of the lifted target's box) an exact check must query.

        ``only`` (a mask) limits the work to the positions that still need a collision verdict.
        """
        geo = self.geometry
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        if only is not None:
            state, neighbours = np.full(len(positions), FREE), [np.zeros(0, dtype=int)] * len(positions)
            rows = np.flatnonzero(only)
            if len(rows):
                sub_state, sub_neighbours = self.screen(positions[rows])
                state[rows] = sub_state
                for row, found in zip(rows, sub_neighbours, strict=True):
                    neighbours[row] = found
            return state, neighbours
        reach = self._reach()
        lifted = positions + [0.0, 0.0, self.params.clearance]
        lower, upper = lifted + self.target_lower - reach, lifted + self.target_upper + reach
        region = self._region(
            lower.min(axis=0)[:2], upper.max(axis=0)[:2], upper[:, 2].max(), lower[:, 2].min()
        )
        near = np.all(
            (lower[:, None, :] < geo.upper[None, region]) & (upper[:, None, :] > geo.lower[None, region]),
            axis=2,
        )
        state = np.where(near.any(axis=1), EXACT, FREE)
        n_vertices = len(self.collision_vertices)
        met = np.flatnonzero(near.any(axis=0))
        for column in met[geo.upright_of(region[met])]:
            j = region[column]
            candidates = np.flatnonzero(near[:, column] & (state == EXACT))
            if len(candidates) == 0:
                continue
            points = (lifted[candidates, None, :] + self.collision_vertices[None]).reshape(-1, 3)
            inside = geo.inside_footprint(j, points, INSIDE_SLACK)
            inside &= (points[:, 2] > geo.lower[j, 2] + INSIDE_SLACK) & (
                points[:, 2] < geo.upper[j, 2] - INSIDE_SLACK
            )
            state[candidates[inside.reshape(-1, n_vertices).any(axis=1)]] = HIT
        if self.target_planes is not None:  # and the other way round: a neighbour's vertex inside the target
            for column in np.flatnonzero(near.any(axis=0)):
                candidates = np.flatnonzero(near[:, column] & (state == EXACT))
                if len(candidates) == 0:
                    continue
                offsets = geo.hull_vertices(region[column])[None] - lifted[candidates, None]
                local = offsets[..., :2] @ self.rotation[:2, :2]
                planes = self.target_planes
                inside = np.all(local @ planes[:, :2].T + planes[:, 2] <= -INSIDE_SLACK, axis=-1)
                inside &= (offsets[..., 2] > self.target_lower[2] + INSIDE_SLACK) & (
                    offsets[..., 2] < self.target_upper[2] - INSIDE_SLACK
                )
                state[candidates[inside.any(axis=1)]] = HIT
        return state, [region[np.flatnonzero(row)] for row in near]

    def collides_exactly(self, position: np.ndarray, neighbours: np.ndarray) -> bool:
        """fcl: does the target, released ``clearance`` above ``position``, come within reach of one?"""
        import fcl

        reach = self._reach()
        lifted = np.asarray(position, dtype=float) + [0.0, 0.0, self.params.clearance]
        target = _fcl_object(self.target_shape, self.rotation, lifted)
        for j in neighbours:
            other = self.geometry.fcl_object(int(j))
            if reach == 0:
                if fcl.collide(target, other, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                    return True
            # fcl reports penetration as a distance <= 0, so one distance query also covers collision
            elif fcl.distance(target, other, fcl.DistanceRequest(), fcl.DistanceResult()) < reach:
                return True
        return False

    def blocker(self, position: np.ndarray, neighbours: np.ndarray) -> int | None:
        """The scene index of the nearest object a colliding position comes too close to, or None."""
        centres = (self.geometry.lower[neighbours] + self.geometry.upper[neighbours]) / 2
        for j in neighbours[np.argsort(np.linalg.norm(centres - position, axis=1), kind="stable")]:
            if int(j) != self.target_index and self.collides_exactly(position, np.array([j])):
                return int(j)
        return None

    def collides(self, position: np.ndarray) -> bool:
        """Released ``clearance`` above the settled position, does it come closer than ``clearance``?"""
        state, neighbours = self.screen(position)
        if state[0] != EXACT:
            return bool(state[0] == HIT)
        return self.collides_exactly(position, neighbours[0])

    def check(self, positions: np.ndarray) -> tuple[list[Verdict], np.ndarray]:
        """Full check of several positions; returns verdicts and settled positions."""
        verdicts, settled = self.settle(positions)
        state, neighbours = self.screen(settled)
        final = []
        for i, verdict in enumerate(verdicts):
            if verdict is None:
                hit = state[i] == HIT or (
                    state[i] == EXACT and self.collides_exactly(settled[i], neighbours[i])
                )
                verdict = Verdict.COLLISION if hit else Verdict.FEASIBLE
            final.append(verdict)
        return final, settled
