"""Closed-form boxes and cylinders are the meshes trimesh builds for them, and the numpy 2D hull is
qhull's, so the feasibility checks answer as they did with trimesh and scipy."""

import numpy as np
import pytest

from sceneman_cli.placement.feasibility import _ccw_hull, _hull
from sceneman_cli.scene.geometry import CYLINDER_SECTIONS, _box_shape, _cylinder_shape


def same_points(a, b):
    return np.allclose(np.unique(a.round(12), axis=0), np.unique(b.round(12), axis=0), atol=1e-12)


@pytest.mark.parametrize("size", [(0.1, 0.2, 0.3), (1.2, 0.8, 0.04), (1e-4, 5.0, 0.07)])
def test_a_box_shape_is_trimeshs_box(size):
    import trimesh

    shape, mesh = _box_shape(size), trimesh.creation.box(extents=size)
    assert np.array_equal(shape.vertices, mesh.vertices) and np.array_equal(shape.faces, mesh.faces)
    assert same_points(shape.hull_points, mesh.convex_hull.vertices)
    assert shape.mesh.is_watertight and shape.mesh.volume == pytest.approx(np.prod(size))


@pytest.mark.parametrize(("radius", "height"), [(0.05, 0.12), (0.3, 0.01), (1e-3, 2.0)])
def test_a_cylinder_shape_is_trimeshs_circumscribed_prism(radius, height):
    import trimesh

    circumscribed = radius / np.cos(np.pi / CYLINDER_SECTIONS)
    mesh = trimesh.creation.cylinder(circumscribed, height, sections=CYLINDER_SECTIONS)
    shape = _cylinder_shape(radius, height)
    assert same_points(shape.vertices, mesh.vertices)
    assert shape.mesh.is_watertight and shape.mesh.volume == pytest.approx(mesh.volume, rel=1e-12)
    assert same_points(shape.hull_points, mesh.convex_hull.vertices)
    # the cross-section's sides touch the true cylinder and hold every corner of the prism
    planes = shape.cross_section
    assert np.allclose(-planes[:, 2], radius)
    corners = shape.vertices[2:, :2]
    assert np.all(corners @ planes[:, :2].T + planes[:, 2] <= 1e-12)


def test_the_numpy_hull_is_qhulls():
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(0)
    for n in (3, 4, 8, 17, 41):
        for _ in range(40):
            points = rng.normal(size=(n, 2))
            ours, theirs = _hull(points), ConvexHull(points)
            assert set(_ccw_hull(points)) == set(theirs.vertices)
            assert ours.volume == pytest.approx(theirs.volume, rel=1e-12)
            inside = rng.normal(size=(50, 2))
            ours_in = np.all(inside @ ours.equations[:, :2].T + ours.equations[:, 2] <= 0, axis=1)
            theirs_in = np.all(inside @ theirs.equations[:, :2].T + theirs.equations[:, 2] <= 0, axis=1)
            assert np.array_equal(ours_in, theirs_in)
    line = np.column_stack([np.linspace(0, 1, 5), 2 * np.linspace(0, 1, 5)])
    assert _hull(line) is None and _hull(line[:2]) is None  # a line contact tips, as qhull refuses it


def test_plain_obj_files_give_the_vertices_trimesh_loads(tmp_path):
    from sceneman_cli.scene.meshfile import _plain_obj_points, load_mesh_file, mesh_points

    from .conftest import REPO

    quads = (
        tmp_path / "quads.obj"
    )  # a polygon, negative indices, texture and normal indices, an unused vertex
    quads.write_text("# a square and a triangle\nv 0 0 0 1 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 9 9 9\n"
                     "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1 4\nf -2 -3 -4\n")  # fmt: skip
    for path in [*sorted((REPO / "datasets" / "meshes").glob("*.obj")), quads]:
        assert _plain_obj_points(str(path), path.stat().st_mtime_ns) is not None, path
        assert same_points(mesh_points(path), np.asarray(load_mesh_file(path).vertices)), path
    curve = tmp_path / "curve.obj"  # a statement the plain reader does not know: trimesh reads the file
    curve.write_text(quads.read_text() + "l 1 2\n")
    assert _plain_obj_points(str(curve), curve.stat().st_mtime_ns) is None
    assert same_points(mesh_points(curve), np.asarray(load_mesh_file(curve).vertices))
