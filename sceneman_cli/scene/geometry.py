"""Object geometry at its pose: shapes for collision checks, exact AABBs, bottom-projected centroids."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sceneman_cli.scene.meshfile import load_mesh_file, mesh_points
from sceneman_cli.scene.model import BoxGeometry, CylinderGeometry, Scene, SceneObject

# Cylinders become prisms with this many sides, circumscribing the true cylinder so that collision checks
# stay conservative.
CYLINDER_SECTIONS = 32


@dataclass(frozen=True)
class AABB:
    """Axis-aligned bounding box [min, max] in the world frame (eq. 13)."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def size(self) -> np.ndarray:
        return self.upper - self.lower

    @property
    def bottom_centroid(self) -> np.ndarray:
        """Bottom-projected centroid b = ((x- + x+)/2, (y- + y+)/2, z-) (eq. 14)."""
        centre = (self.lower + self.upper) / 2.0
        return np.array([centre[0], centre[1], self.lower[2]])

    @staticmethod
    def union(boxes: list[AABB]) -> AABB:
        """The AABB enclosing several boxes: the paper's abstract object for |V| > 1 (Sec. IV-C.4)."""
        return AABB(np.min([b.lower for b in boxes], axis=0), np.max([b.upper for b in boxes], axis=0))

    def to_list(self) -> list[list[float]]:
        return [[float(v) for v in self.lower], [float(v) for v in self.upper]]


def rotation_matrices(quaternions) -> np.ndarray:
    """(n, 3, 3) rotations of n quaternions [x, y, z, w] (scalar last, normalised first, as scipy's)."""
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    x, y, z, w = (q / np.sqrt(np.sum(q * q, axis=1, keepdims=True))).T
    matrices = np.empty((len(q), 3, 3))
    matrices[:, 0] = np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)])
    matrices[:, 1] = np.column_stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)])
    matrices[:, 2] = np.column_stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)])
    return matrices


@functools.lru_cache(maxsize=4096)
def _rotation(quaternion: tuple[float, ...]) -> np.ndarray:
    matrix = rotation_matrices(quaternion)[0]
    matrix.flags.writeable = False  # shared by the cache
    return matrix


def rotation_matrix(quaternion: tuple[float, float, float, float]) -> np.ndarray:
    """3x3 rotation of a quaternion given as [x, y, z, w] (scalar last, normalised first, as scipy's).

    Plain numpy, cached: scipy's ``Rotation.from_quat`` cost more than the rest of a placement query;
    :func:`rotation_matrices` turns a whole scene's at once, to the same bits.
    """
    return _rotation(tuple(float(v) for v in quaternion))


def pose_matrix(obj: SceneObject, position: np.ndarray | None = None) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rotation_matrix(obj.orientation)
    transform[:3, 3] = obj.position if position is None else position
    return transform


class Shape:
    """An object's collision geometry in its own frame (centred on its position): vertices, triangles and
    the vertices of its convex hull. Shapes are cached and shared: never modify one.

    Boxes and cylinders are closed-form (a cylinder collides as the prism of ``CYLINDER_SECTIONS`` sides
    around it, so that collision checks stay conservative) and need no mesh library; a trimesh mesh is
    made of them only where a ray caster needs one (:attr:`mesh`, a tilted primitive's).
    """

    def __init__(self, kind: str, vertices: np.ndarray, faces: np.ndarray, mesh=None):
        self.kind = kind  # "box", "cylinder" or "mesh"
        self.vertices = vertices
        self.faces = faces
        self._mesh = mesh
        for array in (vertices, faces):
            array.flags.writeable = False

    @property
    def mesh(self):
        """The shape as a trimesh (the loaded file for a mesh; built on first use for a primitive)."""
        if self._mesh is None:
            import trimesh

            self._mesh = trimesh.Trimesh(self.vertices.copy(), self.faces.copy(), process=False)
        return self._mesh

    @property
    def hull_points(self) -> np.ndarray | None:
        """A primitive's vertices on its convex hull (all but a cylinder's cap centres); None for a mesh,
        whose hull :func:`hull3d_vertices` finds at its pose."""
        if self.kind == "mesh":
            return None
        return self.vertices[2:] if self.kind == "cylinder" else self.vertices

    @functools.cached_property
    def cross_section(self) -> np.ndarray | None:
        """A primitive's cross-section as half-planes a x + b y + c <= 0 in its own xy (None for a mesh)."""
        if self.kind == "box":
            half_x, half_y = self.vertices[-1, :2]
            return np.array(
                [[-1.0, 0.0, -half_x], [1.0, 0.0, -half_x], [0.0, -1.0, -half_y], [0.0, 1.0, -half_y]]
            )
        if self.kind == "cylinder":
            # the prism's sides touch the true cylinder: each at the radius, midway between two corners
            radius = float(np.linalg.norm(self.vertices[2, :2])) * np.cos(np.pi / CYLINDER_SECTIONS)
            normal = (2 * np.arange(CYLINDER_SECTIONS) + 1) * np.pi / CYLINDER_SECTIONS
            return np.column_stack([np.cos(normal), np.sin(normal), np.full(CYLINDER_SECTIONS, -radius)])
        return None


# trimesh's triangulation of a box whose corners are ordered as below (x slowest, z fastest)
BOX_SIGNS = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
_BOX_FACES = np.array([[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4], [5, 7, 1],
                       [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]])  # fmt: skip


@functools.lru_cache(maxsize=4096)
def _box_shape(size: tuple[float, float, float]) -> Shape:
    return Shape("box", BOX_SIGNS * (np.asarray(size) / 2.0), _BOX_FACES.copy())


def _prism_faces(sections: int) -> np.ndarray:
    """Triangles of a prism stored as [bottom centre, top centre, bottom ring..., top ring...]."""
    k = np.arange(sections)
    bottom, top = 2 + k, 2 + sections + k
    bottom_next, top_next = 2 + (k + 1) % sections, 2 + sections + (k + 1) % sections
    return np.vstack([
        np.column_stack([np.zeros(sections, int), bottom_next, bottom]),
        np.column_stack([np.ones(sections, int), top, top_next]),
        np.column_stack([bottom, bottom_next, top_next]),
        np.column_stack([bottom, top_next, top]),
    ])  # fmt: skip


@functools.lru_cache(maxsize=4096)
def _cylinder_shape(radius: float, height: float) -> Shape:
    circumscribed = radius / np.cos(np.pi / CYLINDER_SECTIONS)
    angle = 2 * np.pi * np.arange(CYLINDER_SECTIONS) / CYLINDER_SECTIONS
    ring = circumscribed * np.column_stack([np.cos(angle), np.sin(angle)])
    half = height / 2.0
    vertices = np.vstack([
        [[0.0, 0.0, -half], [0.0, 0.0, half]],
        np.column_stack([ring, np.full(CYLINDER_SECTIONS, -half)]),
        np.column_stack([ring, np.full(CYLINDER_SECTIONS, half)]),
    ])  # fmt: skip
    return Shape("cylinder", vertices, _prism_faces(CYLINDER_SECTIONS))


_MESH_SHAPES: dict[int, Shape] = {}


def _mesh_shape(mesh) -> Shape:
    """The shape of a loaded mesh file (keyed by the cached mesh itself, which it keeps alive)."""
    key = id(mesh)
    if key not in _MESH_SHAPES:
        # plain arrays: trimesh's change-tracking array type makes every later operation slower
        vertices = np.array(mesh.vertices, dtype=float)
        _MESH_SHAPES[key] = Shape("mesh", vertices, np.array(mesh.faces), mesh)
    return _MESH_SHAPES[key]


def shape_of(scene: Scene, obj: SceneObject) -> Shape:
    """The object's collision :class:`Shape` (mesh files are loaded once per path and modification time)."""
    geometry = obj.geometry
    if isinstance(geometry, BoxGeometry):
        return _box_shape(tuple(geometry.size))
    if isinstance(geometry, CylinderGeometry):
        return _cylinder_shape(geometry.radius, geometry.height)
    return _mesh_shape(load_mesh_file(scene.mesh_path(obj)))


def local_mesh(scene: Scene, obj: SceneObject):
    """The object's geometry as a trimesh in its own frame (cached and shared: never modify one)."""
    return shape_of(scene, obj).mesh


def oriented_vertices(scene: Scene, obj: SceneObject) -> np.ndarray:
    """Vertices rotated into the world orientation but not translated (position at the origin)."""
    return shape_of(scene, obj).vertices @ rotation_matrix(obj.orientation).T


def hull3d_vertices(points: np.ndarray) -> np.ndarray:
    """The distinct points on the 3D convex hull of ``points``, in lexicographic order."""
    from scipy.spatial import ConvexHull, QhullError

    unique = np.unique(points.round(12), axis=0)
    try:
        return unique[ConvexHull(unique).vertices]
    except (QhullError, ValueError):  # flat or too few points: all of them
        return unique


def aabb_of(scene: Scene, obj: SceneObject, position: np.ndarray | None = None) -> AABB:
    """Exact AABB of the object's geometry at its pose (analytic for boxes and cylinders)."""
    centre = np.asarray(obj.position if position is None else position, dtype=float)
    geometry = obj.geometry
    rot = rotation_matrix(obj.orientation)
    if isinstance(geometry, BoxGeometry):
        half = np.abs(rot) @ (np.asarray(geometry.size) / 2.0)
        return AABB(centre - half, centre + half)
    if isinstance(geometry, CylinderGeometry):
        axis = rot[:, 2]
        half = geometry.height / 2.0 * np.abs(axis) + geometry.radius * np.sqrt(
            np.clip(1.0 - axis**2, 0.0, 1.0)
        )
        return AABB(centre - half, centre + half)
    vertices = mesh_points(scene.mesh_path(obj)) @ rot.T + centre  # no trimesh needed for a plain OBJ
    return AABB(vertices.min(axis=0), vertices.max(axis=0))


def bottom_centroid(scene: Scene, obj: SceneObject, position: np.ndarray | None = None) -> np.ndarray:
    return aabb_of(scene, obj, position).bottom_centroid


def reference_aabb(scene: Scene, reference_ids: list[str]) -> AABB:
    """The merged AABB of all reference objects (one abstract object, Sec. IV-C.4)."""
    return AABB.union([aabb_of(scene, scene.get(rid)) for rid in reference_ids])


def centre_of_mass_offset(scene: Scene, obj: SceneObject) -> np.ndarray:
    """Centre of mass relative to the object's position, in world orientation (uniform density)."""
    shape = shape_of(scene, obj)
    if shape.kind != "mesh":  # a uniform box or prism: its centre
        return np.zeros(3)
    mesh = shape.mesh
    local = mesh.center_mass if mesh.is_watertight and mesh.volume > 0 else mesh.centroid
    return rotation_matrix(obj.orientation) @ np.asarray(local)
