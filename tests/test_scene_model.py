import json
import math

import pytest

from sceneman_cli.errors import InputError
from sceneman_cli.scene import load_scene
from sceneman_cli.scene.geometry import aabb_of, bottom_centroid, reference_aabb

from .conftest import box, table, write_json


def problems(tmp_path, data, name="scene.json"):
    path = write_json(tmp_path / name, data)
    with pytest.raises(InputError) as info:
        load_scene(path)
    return info.value.problems


def test_valid_scene_loads_with_defaults(scene_file):
    scene = load_scene(scene_file)
    assert scene.ids()[:3] == ["table", "apple_tea", "mint_tea"]
    assert scene.get("apple_tea").orientation == (0.0, 0.0, 0.0, 1.0)
    assert scene.get("apple_tea").movable and not scene.get("table").movable


def test_negative_size_names_file_field_and_value(tmp_path):
    data = {
        "objects": [table(), box("a", 0, 0.5), box("b", 0.1, 0.5), box("c", 0.2, 0.5, size=(0.1, 0.1, -0.1))]
    }
    assert problems(tmp_path, data) == [
        f"{tmp_path / 'scene.json'}: objects[3].geometry.size[2]: must be > 0 (got -0.1)"
    ]


def test_every_problem_gets_its_own_line(tmp_path):
    bad = box("a", 0, 0.5)
    bad["orientation"] = [0, 0, 0, 0]
    bad["colour"] = "red"
    data = {"objects": [bad, {"id": "b", "name": "b", "position": [0, 0], "geometry": {"type": "sphere"}}]}
    lines = problems(tmp_path, data)
    assert len(lines) == 4
    joined = "\n".join(lines)
    assert "objects[0].orientation: quaternion must be non-zero" in joined
    assert "objects[0].colour: unknown field" in joined
    assert "objects[1].position[2]: is required" in joined
    assert "objects[1].geometry: type must be one of 'box', 'cylinder', 'mesh' (got 'sphere')" in joined


def test_duplicate_ids_and_non_finite_numbers(tmp_path):
    assert (
        "duplicate object id 'a'"
        in problems(tmp_path, {"objects": [box("a", 0, 0.5), box("a", 0.2, 0.5)]})[0]
    )
    path = tmp_path / "nan.json"
    path.write_text(json.dumps({"objects": [box("a", 0, 0.5)]}).replace("0.5", "NaN"))
    with pytest.raises(InputError, match=r"objects\[0\]\.position\[1\]: must be a finite number"):
        load_scene(path)


def test_bad_json_and_missing_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"objects": [}')
    with pytest.raises(InputError, match=r"broken.json: invalid JSON at line 1 column 14"):
        load_scene(path)
    with pytest.raises(InputError, match="nothere.json: file not found"):
        load_scene(tmp_path / "nothere.json")


def test_mesh_must_exist_and_load(tmp_path, mesh_file):
    mesh_obj = {
        "id": "m",
        "name": "cube",
        "position": [0, 0.5, 0.75],
        "geometry": {"type": "mesh", "path": "meshes/cube.obj"},
    }
    assert load_scene(write_json(tmp_path / "ok.json", {"objects": [mesh_obj]})).get("m")
    missing = dict(mesh_obj, geometry={"type": "mesh", "path": "meshes/nope.obj"})
    assert "objects[0].geometry.path: mesh file not found" in problems(tmp_path, {"objects": [missing]})[0]
    (tmp_path / "meshes" / "junk.obj").write_text("this is not a mesh\n")
    junk = dict(mesh_obj, geometry={"type": "mesh", "path": "meshes/junk.obj"})
    assert "objects[0].geometry.path: mesh file" in problems(tmp_path, {"objects": [junk]})[0]


def test_relations_must_name_known_relation_and_objects(tmp_path):
    data = {"objects": [box("a", 0, 0.5), box("b", 0.2, 0.5)],
            "relations": [{"relation": "left", "subject": "a", "references": ["zz"]}]}  # fmt: skip
    assert "names unknown object 'zz'" in problems(tmp_path, data)[0]
    data["relations"] = [{"relation": "inside", "subject": "a", "references": ["b"]}]
    assert "unknown relation 'inside'" in problems(tmp_path, data)[0]


def test_quaternion_is_normalised(tmp_path):
    obj = box("a", 0, 0.5)
    obj["orientation"] = [0, 0, 0, 2]
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": [obj]}))
    assert scene.get("a").orientation == (0.0, 0.0, 0.0, 1.0)


def test_aabb_is_exact_for_rotated_primitives(tmp_path):
    rotated = box("a", 0.0, 0.0, size=(0.2, 0.1, 0.3), z=1.0)
    rotated["orientation"] = [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)]  # 90 deg about z
    lying = {"id": "c", "name": "can", "position": [1.0, 0.0, 0.5],
             "orientation": [math.sin(math.pi / 4), 0, 0, math.cos(math.pi / 4)],
             "geometry": {"type": "cylinder", "radius": 0.05, "height": 0.4}}  # fmt: skip
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": [rotated, lying]}))
    a = aabb_of(scene, scene.get("a"))
    assert a.size == pytest.approx([0.1, 0.2, 0.3])
    c = aabb_of(scene, scene.get("c"))  # axis along -y
    assert c.size == pytest.approx([0.1, 0.4, 0.1])
    assert bottom_centroid(scene, scene.get("a")) == pytest.approx([0.0, 0.0, 0.85])
    merged = reference_aabb(scene, ["a", "c"])
    assert merged.lower == pytest.approx([-0.05, -0.2, 0.45]) and merged.upper == pytest.approx(
        [1.05, 0.2, 1.15]
    )


def test_mesh_aabb_uses_vertices_at_pose(tmp_path, mesh_file):
    obj = {
        "id": "m",
        "name": "cube",
        "position": [0.1, 0.2, 0.3],
        "geometry": {"type": "mesh", "path": "meshes/cube.obj"},
    }
    scene = load_scene(write_json(tmp_path / "s.json", {"objects": [obj]}))
    assert aabb_of(scene, scene.get("m")).lower == pytest.approx([0.07, 0.17, 0.27])


def test_degenerate_primitives_and_all_consistency_problems_are_reported(tmp_path):
    tiny = {
        "id": "c",
        "name": "speck",
        "position": [0, 0.5, 0.75],
        "geometry": {"type": "cylinder", "radius": 1e-6, "height": 0.1},
    }
    assert (
        "objects[0].geometry.radius: must be at least 0.0001 m (got 1e-06)"
        in problems(tmp_path, {"objects": [tiny]})[0]
    )
    data = {
        "objects": [box("a", 0, 0.5), box("a", 0.2, 0.5), box("b", 0.4, 0.5), box("b", 0.6, 0.5)],
        "relations": [{"relation": "left", "subject": "a", "references": ["zz"]}],
    }
    lines = problems(tmp_path, data)
    assert [line.split(": ", 1)[1] for line in lines] == [
        "objects[1].id: duplicate object id 'a'",
        "objects[3].id: duplicate object id 'b'",
        "relations[0]: relation 'left' names unknown object 'zz'",
    ]


def test_pathological_json_is_a_clean_error(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(InputError, match="deep.json: JSON nested too deeply"):
        load_scene(path)
    path.write_text("[1, 2]")
    with pytest.raises(InputError, match=r"\(top level\): input should be a valid dictionary"):
        load_scene(path)
