"""Commands end to end with the shipped NER model."""

import json

import pytest
import yaml

from sceneman_cli.language.pipeline_scores import read_cases
from sceneman_cli.language.templates import load_templates

from .conftest import REPO, SHIPPED_SCENE, template_producing

CASES = REPO / "datasets" / "language_eval" / "cases.jsonl"
HOLDOUT = REPO / "datasets" / "language_eval" / "holdout.jsonl"  # written after the pipeline was frozen


def test_parse_without_and_with_a_scene(cli):
    result = cli("parse", "Place the apple tea between the juice and the milk")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["phrases"] == {"relation": "between", "target": "apple tea", "references": ["juice", "milk"]}
    assert out["grounding"]["relation"]["id"] == "between"
    out = json.loads(
        cli("parse", "Place the apple tea between the juice and the milk", "--scene", SHIPPED_SCENE).stdout
    )
    assert out["grounding"]["target"]["id"] == "apple_tea"
    assert [r["id"] for r in out["grounding"]["references"]] == ["orange_juice", "milk"]
    assert out["ambiguous"] == {}


def test_place_with_a_command(cli):
    result = cli("place", SHIPPED_SCENE, "Could you put the apple tea on top of the mint tea?")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["relation"] == "on_top" and out["target"] == "apple_tea" and out["references"] == ["mint_tea"]
    assert out["command"].startswith("Could you") and out["phrases"]["relation"] == "on top of"
    assert out["grounding"]["target"]["matched"] == "apple tea"
    assert out["position"][2] > 0.9  # standing on the tea box


def test_ambiguous_command_reports_the_tied_candidates(cli):
    out = json.loads(cli("place", SHIPPED_SCENE, "put the tea next to the sponge").stdout)
    assert out["ambiguous"] == {"target": ["apple_tea", "mint_tea"]}
    assert out["target"] in ("apple_tea", "mint_tea")


def test_batch_answers_each_line(cli, tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(SHIPPED_SCENE.read_text().replace("../meshes/", f"{REPO}/datasets/meshes/"))
    queries = [
        {"scene": "scene.json", "command": "put the apple tea left of the mint tea"},
        {"scene": "scene.json", "command": "put the teapot next to the milk"},
        {"scene": "scene.json", "relation": "behind", "target": "mug", "references": ["milk"]},
    ]
    batch = tmp_path / "queries.jsonl"
    batch.write_text("\n".join(json.dumps(q) for q in queries) + "\n")
    result = cli("place", "--batch", batch)
    assert result.exit_code == 2  # one bad line: the worst status of the batch
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    assert [line["line"] for line in lines] == [1, 2, 3]
    assert lines[0]["relation"] == "left" and lines[0]["target"] == "apple_tea"
    assert "no object matches 'teapot'" in lines[1]["error"] and lines[1]["status"] == 2
    assert lines[2]["target"] == "mug" and "command" not in lines[2]


@pytest.mark.parametrize(
    "command, message",
    [
        ("   ", "empty command"),
        (
            "put the teapot next to the milk",
            "no object matches 'teapot'; objects are: table (table), bowl (bowl)",
        ),
        ("put the apple tea inside of the bowl", "known relations: left, right, in_front"),
        (
            "put the apple tea between the milk",
            "relation 'between' needs exactly 2 reference objects (got 1)",
        ),
        ("put the apple tea among the milk", "relation 'among' needs 2 or more reference objects (got 1)"),
        ("put the table next to the milk", "is not movable"),
    ],
)
def test_command_errors_exit_2_with_one_line(cli, command, message):
    result = cli("place", SHIPPED_SCENE, command)
    assert result.exit_code == 2, result.stdout
    assert (
        message in result.stderr and len(result.stderr.splitlines()) == 1 and "Traceback" not in result.stderr
    )


def test_command_and_structured_options_do_not_mix(cli):
    result = cli("place", SHIPPED_SCENE, "put the tea left of the milk", "--relation", "left")
    assert result.exit_code == 2 and "not both" in result.stderr


@pytest.mark.slow
@pytest.mark.parametrize("path, at_least", [(CASES, 100), (HOLDOUT, 30)])
def test_hand_written_cases_are_new_phrasings_over_unknown_objects(path, at_least):
    cases = read_cases(path)
    assert len(cases) >= at_least
    templates = load_templates()
    vocabulary = set(templates.names)
    for scene in {c.scene for c in cases}:
        names = {
            o["name"]
            for o in json.loads((path.parent / scene).read_text())["objects"]
            if o.get("movable", True)
        }
        assert not names & vocabulary, scene
    templated = cases[0].model_copy(update={"command": "Okay, put the kazoo to the left of metronome!"})
    templated.phrases = templated.phrases.model_copy(
        update={"REL": "to the left of", "TRG": "kazoo", "REF": ["metronome"]}
    )
    assert template_producing(templates, templated) == "put {target} {rel} {refs}"  # the check can fail
    produced = {case.command: template_producing(templates, case) for case in cases}
    assert {command: t for command, t in produced.items() if t} == {}
    assert {c.relation for c in cases} == set(
        yaml.safe_load((REPO / "templates" / "relations.yaml").read_text())
    )


@pytest.mark.parametrize("path", [CASES, HOLDOUT])
def test_hand_written_evaluation_meets_the_target(cli, path):
    result = cli("eval-language", path)
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["grounding_accuracy"]["all"] >= 0.95, report["failures"]
    assert report["entity_f1"]["all"]["f"] >= 0.75


def test_batch_ties_depend_on_the_seed_not_on_the_line(cli, tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(SHIPPED_SCENE.read_text().replace("../meshes/", f"{REPO}/datasets/meshes/"))
    batch = tmp_path / "q.jsonl"
    batch.write_text('{"scene": "scene.json", "command": "put the tea next to the sponge"}\n' * 6)
    targets = {json.loads(line)["target"] for line in cli("place", "--batch", batch).stdout.splitlines()}
    alone = json.loads(cli("place", scene, "put the tea next to the sponge").stdout)["target"]
    assert targets == {alone}
