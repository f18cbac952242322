"""Object geometry at its pose: meshes for collision checks, exact AABBs, bottom-projected centroids."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sceneman_cli.scene.meshfile import load_mesh_file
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


@functools.lru_cache(maxsize=4096)
def _rotation(quaternion: tuple[float, ...]) -> np.ndarray:
    x, y, z, w = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
    matrix = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    matrix.flags.writeable = False  # shared by the cache
    return matrix


def rotation_matrix(quaternion: tuple[float, float, float, float]) -> np.ndarray:
    """3x3 rotation of a quaternion given as [x, y, z, w] (scalar last, normalised first, as scipy's).

    Plain numpy, cached: scipy's ``Rotation.from_quat`` cost more than the rest of a placement query.
    """
    return _rotation(tuple(float(v) for v in quaternion))


def pose_matrix(obj: SceneObject, position: np.ndarray | None = None) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rotation_matrix(obj.orientation)
    transform[:3, 3] = obj.position if position is None else position
    return transform


@functools.lru_cache(maxsize=1024)
def _box_mesh(size: tuple[float, float, float]):
    import trimesh

    return trimesh.creation.box(extents=size)


@functools.lru_cache(maxsize=1024)
def _cylinder_mesh(radius: float, height: float):
    import trimesh

    circumscribed = radius / np.cos(np.pi / CYLINDER_SECTIONS)
    return trimesh.creation.cylinder(circumscribed, height, sections=CYLINDER_SECTIONS)


def local_mesh(scene: Scene, obj: SceneObject):
    """The object's geometry as a trimesh in its own frame (centred on its position).

    Meshes are cached and shared (so are their collision and ray-casting structures): never modify one.
    """
    geometry = obj.geometry
    if isinstance(geometry, BoxGeometry):
        return _box_mesh(tuple(geometry.size))
    if isinstance(geometry, CylinderGeometry):
        return _cylinder_mesh(geometry.radius, geometry.height)
    return load_mesh_file(scene.mesh_path(obj))


def oriented_vertices(scene: Scene, obj: SceneObject) -> np.ndarray:
    """Vertices rotated into the world orientation but not translated (position at the origin)."""
    # a plain array: trimesh's change-tracking array type makes every later operation slower
    return np.asarray(local_mesh(scene, obj).vertices).view(np.ndarray) @ rotation_matrix(obj.orientation).T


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
    vertices = oriented_vertices(scene, obj) + centre
    return AABB(vertices.min(axis=0), vertices.max(axis=0))


def bottom_centroid(scene: Scene, obj: SceneObject, position: np.ndarray | None = None) -> np.ndarray:
    return aabb_of(scene, obj, position).bottom_centroid


def reference_aabb(scene: Scene, reference_ids: list[str]) -> AABB:
    """The merged AABB of all reference objects (one abstract object, Sec. IV-C.4)."""
    return AABB.union([aabb_of(scene, scene.get(rid)) for rid in reference_ids])


def centre_of_mass_offset(scene: Scene, obj: SceneObject) -> np.ndarray:
    """Centre of mass relative to the object's position, in world orientation (uniform density)."""
    mesh = local_mesh(scene, obj)
    local = mesh.center_mass if mesh.is_watertight and mesh.volume > 0 else mesh.centroid
    return rotation_matrix(obj.orientation) @ np.asarray(local)
