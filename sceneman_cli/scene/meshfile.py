"""Mesh files: loaded once per path and modification time, within size limits; errors are InputError.

Its own module so that the scene model (which checks mesh files while validating) and the geometry
(which builds collision meshes from them) both use it without importing each other.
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


def load_mesh_file(path: Path):
    """Load a mesh file once (cached by path and modification time); errors are InputError.

    Only regular files of at most ``MAX_MESH_BYTES`` with at most ``MAX_MESH_FACES`` faces are loaded.
    """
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
    return _load_mesh_cached(str(path), info.st_mtime_ns)
