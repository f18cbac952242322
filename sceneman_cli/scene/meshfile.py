"""Mesh files: loaded once per path and modification time, within size limits; errors are InputError.

Its own module so that the scene model (which checks mesh files while validating) and the geometry
(which builds collision meshes from them) both use it without importing each other.

Plain Wavefront OBJ files (vertices and faces) are also read without trimesh (:func:`mesh_points`): what
validating a scene and the broad phase of placement need of a mesh (its face count and the vertices its
faces use) then costs no trimesh import, which takes longer than the rest of a `place`. trimesh loads
the mesh when its surface is needed; a file the plain reader does not fully understand goes to trimesh
from the start, which then decides whether it is a mesh and what its vertices are.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError

MAX_SIZE = 1e3  # a kilometre: a larger dimension or mesh vertex is a unit mistake (boxes, cylinders, meshes)

# Object meshes (KIT/YCB scans) are a few MB and tens of thousands of faces; far larger files would take
# minutes and gigabytes to load and check (a 200 MB STL ran past 300 s at 2.6 GB).
MAX_MESH_BYTES = 64 * 2**20
MAX_MESH_FACES = 500_000


@functools.lru_cache(maxsize=256)
def _load_mesh_cached(path: str, mtime_ns: int):
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many exception types for unreadable files
        raise InputError(f"mesh file {path} cannot be loaded ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"mesh file {path} has no triangles")
    if len(mesh.faces) > MAX_MESH_FACES:
        raise InputError(f"mesh file {path} has {len(mesh.faces)} faces; at most {MAX_MESH_FACES} accepted")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(f"mesh file {path} has non-finite vertices")
    if np.abs(mesh.vertices).max() > MAX_SIZE:
        raise InputError(f"mesh file {path} has vertices beyond {MAX_SIZE:g} m of its origin (unit mistake?)")
    return mesh


def _checked_stat(path: Path):
    """The file's stat once it is known to be a regular file of at most ``MAX_MESH_BYTES``."""
    import os
    import stat

    try:
        info = os.stat(path)
    except OSError:  # missing, or a symlink loop
        raise InputError(f"mesh file not found: {path}") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"mesh file {path} is not a regular file")
    if info.st_size > MAX_MESH_BYTES:
        raise InputError(
            f"mesh file {path} is {info.st_size / 2**20:.0f} MiB; at most {MAX_MESH_BYTES // 2**20} MiB"
        )
    return info


def load_mesh_file(path: Path):
    """Load a mesh file once (cached by path and modification time); errors are InputError.

    Only regular files of at most ``MAX_MESH_BYTES`` with at most ``MAX_MESH_FACES`` faces are loaded.
    """
    return _load_mesh_cached(str(path), _checked_stat(path).st_mtime_ns)


# the OBJ statements the plain reader skips: normals, texture coordinates, names, groups, materials
_SKIPPED_OBJ = {"vn", "vt", "o", "g", "s", "usemtl", "mtllib"}


@functools.lru_cache(maxsize=256)
def _plain_obj_points(path: str, mtime_ns: int) -> np.ndarray | None:
    """The vertices the faces of a plain OBJ file use, or None for anything else (trimesh decides)."""
    vertices, used, n_faces = [], [], 0
    try:
        with open(path, encoding="utf-8") as lines:
            for line in lines:
                words = line.split()
                if not words or words[0].startswith("#") or words[0] in _SKIPPED_OBJ:
                    continue
                if words[0] == "v" and len(words) in (4, 5, 7):  # x y z [w | r g b]
                    vertices.append([float(w) for w in words[1:4]])
                elif words[0] == "f" and len(words) >= 4:
                    corners = [int(w.split("/", 1)[0]) for w in words[1:]]
                    used.extend(c - 1 if c > 0 else len(vertices) + c for c in corners)
                    if min(used[-len(corners) :]) < 0 or max(used[-len(corners) :]) >= len(vertices):
                        return None
                    n_faces += len(corners) - 2  # a polygon is a fan of triangles
                else:
                    return None
    except (UnicodeDecodeError, ValueError):
        return None
    if n_faces == 0 or n_faces > MAX_MESH_FACES:
        return None  # trimesh words the problem
    points = np.asarray(vertices, dtype=float)[np.unique(np.asarray(used))]
    if not np.all(np.isfinite(points)) or np.abs(points).max() > MAX_SIZE:
        return None
    points.flags.writeable = False
    return points


def mesh_points(path: Path) -> np.ndarray:
    """The mesh's vertices (those its faces use, in no particular order), checked as :func:`load_mesh_file`
    checks them: read without trimesh from a plain OBJ file, else from the loaded mesh."""
    info = _checked_stat(path)
    points = _plain_obj_points(str(path), info.st_mtime_ns) if str(path).lower().endswith(".obj") else None
    if points is None:
        points = np.asarray(_load_mesh_cached(str(path), info.st_mtime_ns).vertices).view(np.ndarray)
    return points
