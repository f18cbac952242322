"""The geometric judge of what people accept, and `eval-placement` built on it."""

import json
from pathlib import Path

import numpy as np
import pytest

from sceneman_cli.placement.judge import has_room, judge, reading
from sceneman_cli.scene.model import scene_from_data

from .conftest import REPO, TABLE_TOP, box, table, write_json


@pytest.fixture(scope="module")
def scene():
    objects = [
        table(),
        box("cup", -0.3, 0.4, size=(0.06, 0.06, 0.1)),
        box("jar", 0.0, 0.6, size=(0.08, 0.08, 0.1)),
        box("tin", 0.3, 0.6, size=(0.08, 0.08, 0.1)),
        box("tray", -0.35, 0.85, size=(0.3, 0.2, 0.02)),
    ]
    return scene_from_data({"objects": objects}, "s.json", Path("."))


def at(x, y, z=TABLE_TOP + 0.05):
    return np.array([x, y, z])


@pytest.mark.parametrize(
    "relation, refs, position, ok",
    [
        ("left", ["jar"], at(-0.12, 0.62), True),
        ("left", ["jar"], at(-0.10, 0.75), False),  # 56 degrees off
        ("left", ["jar"], at(-0.45, 0.6), False),  # 45 cm away: not near
        ("right", ["jar"], at(0.15, 0.5), True),
        ("in_front", ["jar"], at(0.0, 0.45), True),
        ("behind", ["jar"], at(0.0, 0.45), False),
        ("close_to", ["jar"], at(0.13, 0.5), True),  # 6 cm gap
        ("close_to", ["jar"], at(0.0, 0.3), False),  # 17 cm gap
        ("far_from", ["jar"], at(-0.4, 0.3), True),
        ("far_from", ["jar"], at(-0.2, 0.4), False),
        ("on_top", ["tray"], at(-0.35, 0.85, TABLE_TOP + 0.02 + 0.05), True),
        ("on_top", ["tray"], at(-0.35, 0.6), False),
        ("between", ["jar", "tin"], at(0.15, 0.62), True),
        ("between", ["jar", "tin"], at(0.28, 0.4), False),
        ("among", ["jar", "tin"], at(0.15, 0.55), True),
        ("among", ["jar", "tin"], at(0.15, 0.35), False),
        ("closer_to", ["jar"], at(-0.2, 0.45), True),  # cup starts 36 cm from the jar
        ("closer_to", ["jar"], at(-0.32, 0.42), False),
        ("further_from", ["jar"], at(-0.45, 0.3), True),
        ("other_side", ["jar"], at(0.25, 0.8), True),
        ("other_side", ["jar"], at(-0.15, 0.35), False),
    ],
)
def test_plain_readings(scene, relation, refs, position, ok):
    assert reading(scene, relation, "cup", refs, position).ok is ok


def test_judge_also_requires_support_and_no_collision(scene):
    assert judge(scene, "close_to", "cup", ["jar"], at(0.13, 0.5)).ok
    inside_the_jar = judge(scene, "close_to", "cup", ["jar"], at(0.0, 0.6))
    assert not inside_the_jar.ok and "not a valid resting place (collision)" in inside_the_jar.problems
    off_the_table = judge(scene, "far_from", "cup", ["jar"], at(-0.62, 0.3))
    assert not off_the_table.ok


def test_has_room_finds_none_where_the_table_ends(scene):
    assert has_room(scene, "left", "cup", ["jar"])
    edge = scene_from_data(
        {"objects": [table(), box("cup", 0.0, 0.4, size=(0.06, 0.06, 0.1)), box("jar", -0.56, 0.6)]},
        "e.json",
        Path("."),
    )
    assert not has_room(edge, "left", "cup", ["jar"])


def test_eval_placement_cli_structured_and_end_to_end(cli, tmp_path, scene):
    write_json(tmp_path / "s.json", {"objects": [o.model_dump(mode="json") for o in scene.objects]})
    cases = tmp_path / "cases.jsonl"
    lines = [
        {"scene": "s.json", "command": "put the cup to the rigth of the jar", "relation": "right",
         "target": "cup", "references": ["jar"]},
        {"scene": "s.json", "command": "put the jar next to the tin", "relation": "close_to",
         "target": "cup", "references": ["tin"]},  # the command moves the wrong object: end to end fails
    ]  # fmt: skip
    cases.write_text("".join(json.dumps(line) + "\n" for line in lines))
    result = cli("eval-placement", cases, "--samples", "200")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["modes"]["structured"]["all"] == {"valid": 2, "total": 2, "share": 1.0}
    assert report["modes"]["end_to_end"]["all"]["valid"] == 1
    failure = report["failures"][0]
    assert failure["mode"] == "end_to_end" and "target 'jar' (meant 'cup')" in failure["problems"][0]
    assert cli("eval-placement").exit_code == 2


def test_eval_placement_judges_every_relation_of_a_compound_case(cli, tmp_path):
    size = (0.08, 0.08, 0.1)
    objects = [table(), box("cup", -0.3, 0.4, size=(0.06, 0.06, 0.1)), box("jar", 0.0, 0.6, size=size),
               box("tin", 0.22, 0.6, size=size)]  # fmt: skip
    write_json(tmp_path / "s.json", {"objects": objects})
    cases = tmp_path / "cases.jsonl"
    lines = [
        {"scene": "s.json", "command": "put the cup left of the tin and close to the jar",
         "relation": "left", "target": "cup", "references": ["tin"],
         "also": [{"relation": "close_to", "references": ["jar"]}]},
        {"scene": "s.json", "command": "put the cup left of the tin", "relation": "left",
         "target": "cup", "references": ["tin"], "also": [{"relation": "close_to", "references": ["jar"]}]},
    ]  # fmt: skip
    cases.write_text("".join(json.dumps(line) + "\n" for line in lines))
    report = json.loads(cli("eval-placement", cases, "--samples", "300").stdout)
    assert report["modes"]["structured"]["all"] == {"valid": 2, "total": 2, "share": 1.0}
    [missed] = report["failures"]  # the second command leaves the further relation out
    assert missed["case"] == 2 and missed["mode"] == "end_to_end"
    assert missed["problems"][0] == "further relations [] (meant [('close_to', ['jar'])])"


@pytest.mark.parametrize(
    "name, cases_at_least, scenes_at_least",
    [("commands.jsonl", 100, 3), ("holdout.jsonl", 30, 2), ("holdout2.jsonl", 100, 3)],
)
def test_shipped_placement_cases_are_new_scenes_and_objects(name, cases_at_least, scenes_at_least):
    from sceneman_cli.language.templates import load_templates
    from sceneman_cli.placement.judged_cases import read_placement_cases

    path = REPO / "datasets" / "placement_eval" / name
    cases = read_placement_cases(path)
    assert len(cases) >= cases_at_least and len({c.scene for c in cases}) >= scenes_at_least
    vocabulary = set(load_templates().names)
    for scene in {c.scene for c in cases}:
        names = {
            o["name"]
            for o in json.loads((path.parent / scene).read_text())["objects"]
            if o.get("movable", True)
        }
        assert not names & vocabulary, scene


@pytest.mark.parametrize(
    "name, compound",
    [
        ("hard.jsonl", False),
        ("compound.jsonl", True),
        ("hard2.jsonl", False),
        ("compound2.jsonl", True),
        ("hard3.jsonl", False),
        ("compound3.jsonl", True),
        ("hard4.jsonl", False),
        ("compound4.jsonl", True),
    ],
)
def test_the_hard_geometry_and_compound_sets_are_what_they_say(name, compound):
    from sceneman_cli.placement.judged_cases import read_placement_cases
    from sceneman_cli.relation_catalog import RELATIONS, RelationType

    cases = read_placement_cases(REPO / "datasets" / "placement_eval" / name)
    assert len(cases) >= 30 and len({c.scene for c in cases}) >= 3 and all(c.command for c in cases)
    assert all(bool(c.also) == compound for c in cases)
    if compound:
        relations = {r for c in cases for r, _ in c.relations()}
        assert all(RELATIONS[r].type is RelationType.STATIC for r in relations)


def test_only_relations_with_a_reading_are_judged(scene, tmp_path):
    from sceneman_cli.errors import InputError
    from sceneman_cli.placement.judged_cases import read_placement_cases

    with pytest.raises(InputError, match="no geometric reading for relation 'snug_left'"):
        reading(scene, "snug_left", "cup", ["jar"], at(0.1, 0.5))
    cases = tmp_path / "c.jsonl"
    cases.write_text(
        json.dumps({"scene": "s.json", "relation": "left", "target": "cup", "references": ["jar"]})
    )
    assert len(read_placement_cases(cases)) == 1


@pytest.mark.slow
def test_eval_placement_on_scenes_judges_sensible_generated_requests(cli):
    from sceneman_cli.placement.judged_cases import generated_cases
    from sceneman_cli.relation_catalog import BUILTIN
    from sceneman_cli.relations.tasks import makes_sense
    from sceneman_cli.scene import load_scene

    folder = REPO / "datasets" / "scenes"
    result = cli("eval-placement", "--scenes", folder, "--per-relation", "1", "--samples", "100", "-q")
    assert result.exit_code == 0, result.stderr
    structured = json.loads(result.stdout)["modes"]["structured"]
    assert {r: v["total"] for r, v in structured["relations"].items()} == dict.fromkeys(BUILTIN, 1)
    assert structured["all"]["total"] == len(BUILTIN)
    scenes = {p.stem: load_scene(p) for p in sorted(folder.glob("*.json"))}
    cases = generated_cases(scenes, 2, seed=5)
    assert cases == generated_cases(scenes, 2, seed=5) != generated_cases(scenes, 2, seed=6)
    assert all(makes_sense(scenes[c.scene], c.relation, c.target, c.references) for c in cases)


def test_eval_placement_on_a_small_folder_of_scenes(cli, tmp_path, scene):
    from sceneman_cli.placement.judged_cases import generated_cases
    from sceneman_cli.scene import load_scene

    folder = tmp_path / "scenes"
    objects = [o.model_dump(mode="json") for o in scene.objects]
    write_json(folder / "a.json", {"objects": objects})
    write_json(folder / "b.json", {"objects": [o for o in objects if o["id"] != "tray"]})
    (folder / "notes.txt").write_text("not a scene")  # only *.json files are scenes
    result = cli("eval-placement", "--scenes", folder, "--per-relation", "1", "--samples", "50", "-q")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    expected = generated_cases({p.name: load_scene(p) for p in sorted(folder.glob("*.json"))}, 1, seed=0)
    structured = report["modes"]["structured"]
    assert {r: t["total"] for r, t in structured["relations"].items()} == {c.relation: 1 for c in expected}
    assert structured["all"]["total"] == len(expected) and "end_to_end" not in report["modes"]
    assert {f["scene"] for f in report["failures"]} <= {"a.json", "b.json"}
    again = cli("eval-placement", "--scenes", folder, "--per-relation", "1", "--samples", "50", "-q")
    assert again.stdout == result.stdout  # the same seed places and judges the same requests


def test_eval_placement_scenes_errors_name_what_is_wrong(cli, tmp_path, scene):
    def error_lines(*args) -> list[str]:
        result = cli("eval-placement", *args)
        assert result.exit_code == 2 and "Traceback" not in result.stderr, result.stderr
        return result.stderr.strip().splitlines()

    (tmp_path / "empty").mkdir()
    assert error_lines("--scenes", tmp_path / "empty") == [
        f"sceneman: error: {tmp_path / 'empty'}: no *.json scene files"
    ]
    scene_file = write_json(
        tmp_path / "s.json", {"objects": [o.model_dump(mode="json") for o in scene.objects]}
    )
    assert error_lines("--scenes", scene_file) == [
        f"sceneman: error: {scene_file}: not a folder of scene files"
    ]
    assert error_lines(scene_file, "--scenes", tmp_path) == [
        "sceneman: error: give CASES or --scenes FOLDER (not both)"
    ]
    broken = tmp_path / "broken"
    write_json(broken / "bad.json", {"objects": [{"id": "cup"}]})
    lines = error_lines("--scenes", broken)  # one line per problem, each naming the file and the field
    assert lines and all(f"{broken / 'bad.json'}: objects[0]." in line for line in lines)
