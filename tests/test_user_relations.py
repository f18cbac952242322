"""User-defined relations: declared with `ingest --new-relation`, learned by `fit`, used by `place`."""

import json
import shutil

import pytest
import yaml

from sceneman_cli.relation_catalog import BUILTIN, RELATIONS, forget_user_relations

from .conftest import REPO, box, table, write_json

NEW = [
    "--new-relation",
    "diagonal_to:static:1",
    "--phrase",
    "diagonally behind",
    "--phrase",
    "kitty-corner from",
]


@pytest.fixture(autouse=True)
def clean_catalogue():
    forget_user_relations()
    yield
    forget_user_relations()


def scene(tea_xy) -> dict:
    milk = box("milk", 0.0, 0.55, size=(0.07, 0.07, 0.195))
    return {
        "objects": [
            table(),
            box("apple_tea", *tea_xy),
            milk,
            box("sponge", 0.3, 0.8, size=(0.09, 0.06, 0.03)),
        ]
    }


def ingest(cli, before, after, dataset, relation: str, *options: str):
    return cli(
        "ingest", before, after, "-r", relation, "-t", "apple_tea", "--ref", "milk", "-o", dataset, *options
    )


@pytest.fixture
def demos(cli, tmp_path):
    """Three demonstrations of a new relation: behind and to the right of the milk, diagonally."""
    before = write_json(tmp_path / "before.json", scene((-0.3, 0.4)))
    dataset = tmp_path / "demos.jsonl"
    for i, (dx, dy) in enumerate([(0.11, 0.12), (0.13, 0.10), (0.12, 0.13)]):
        after = write_json(tmp_path / f"after{i}.json", scene((dx, 0.55 + dy)))
        result = ingest(cli, before, after, dataset, "diagonal_to", *NEW)
        assert result.exit_code == 0, result.stderr
    return before, dataset


def test_declared_once_in_the_dataset_and_checked(cli, demos, tmp_path):
    before, dataset = demos
    lines = [json.loads(line) for line in dataset.read_text().splitlines()]
    assert [line.get("declare") for line in lines] == ["relation", None, None, None]
    assert (
        lines[0]["phrases"] == ["diagonally behind", "kitty-corner from"] and lines[0]["max_references"] == 1
    )
    forget_user_relations()
    after = write_json(tmp_path / "again.json", scene((0.2, 0.7)))
    other = ["--new-relation", "diagonal_to:static:2+"]
    result = ingest(cli, before, after, dataset, "diagonal_to", *other)
    assert result.exit_code == 2 and "declared twice differently" in result.stderr
    result = ingest(cli, before, after, dataset, "left", "--new-relation", "left:static:1")
    assert result.exit_code == 2 and "is built in" in result.stderr
    assert len(dataset.read_text().splitlines()) == 4  # nothing appended on error
    forget_user_relations()
    assert cli("place", before, "-r", "diagonal_to", "-t", "apple_tea", "--ref", "milk").exit_code == 2


def test_fitted_and_placed_like_a_built_in_relation(cli, demos, tmp_path):
    before, dataset = demos
    model = tmp_path / "model.yaml"
    assert cli("fit", dataset, "-o", model, "-q").exit_code == 0
    entry = yaml.safe_load(model.read_text())["relations"]["diagonal_to"]
    assert (
        entry["type"] == "static" and entry["samples"] == 3 and entry["user_defined"]["min_references"] == 1
    )
    forget_user_relations()  # the model file alone declares it again
    result = cli(
        "place", before, "-r", "diagonal_to", "-t", "apple_tea", "--ref", "milk", "-m", model, "-k", "300"
    )
    assert result.exit_code == 0, result.stderr
    x, y, _ = json.loads(result.stdout)["position"]
    assert x > 0.05 and y > 0.6  # right of and behind the milk at (0, 0.55)
    assert "diagonal_to" in cli("show", model).stderr
    assert set(RELATIONS) - BUILTIN == {"diagonal_to"}


def test_grounded_by_its_phrases_and_by_template_phrases(cli, demos, tmp_path):
    before, dataset = demos
    model = tmp_path / "model.yaml"
    assert cli("fit", dataset, "-o", model, "-q").exit_code == 0
    result = cli("place", before, "put the apple tea diagonally behind the milk", "-m", model, "-k", "200")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["relation"] == "diagonal_to" and out["target"] == "apple_tea" and out["references"] == ["milk"]
    templates = tmp_path / "templates"
    shutil.copytree(REPO / "templates", templates)
    with open(templates / "relations.yaml", "a") as handle:
        handle.write("diagonal_to:\n  - catty-corner to\n")
    command = "put the apple tea catty-corner to the milk"
    assert (
        json.loads(cli("place", before, command, "-m", model, "-k", "50").stdout or "{}").get("relation")
        != "diagonal_to"
    )
    result = cli("place", before, command, "-m", model, "--templates", templates, "-k", "200")
    assert result.exit_code == 0 and json.loads(result.stdout)["relation"] == "diagonal_to", result.stderr
    parsed = json.loads(
        cli("parse", command, "--scene", before, "-m", model, "--templates", templates).stdout
    )
    assert parsed["grounding"]["relation"]["id"] == "diagonal_to"


@pytest.mark.parametrize(
    "spec, message",
    [("Diag:static:1", "lower-case"), ("diag:sideways:1", "static or dynamic"),
     ("diag:static:0", "1 <= min_references"), ("diag:static", "ID:TYPE:REFERENCES")],
)  # fmt: skip
def test_bad_declarations(cli, tmp_path, tabletop, spec, message):
    before = write_json(tmp_path / "b.json", tabletop)
    result = ingest(cli, before, before, tmp_path / "d.jsonl", "diag", "--new-relation", spec)
    assert result.exit_code == 2 and message in result.stderr, result.stderr


def test_a_user_model_beside_the_shipped_one(cli, demos, tmp_path):
    before, dataset = demos
    model = tmp_path / "mine.yaml"
    assert cli("fit", dataset, "-o", model, "-q").exit_code == 0
    shipped = REPO / "datasets" / "relations.yaml"
    left = ("-r", "left", "-t", "sponge", "--ref", "milk", "-k", "300")
    result = cli("place", before, *left, "-m", model)
    assert result.exit_code == 2 and "has no model for relation 'left'" in result.stderr
    assert "give that model file too" in result.stderr

    both = ("-m", model, "-m", shipped)
    for request in (left, ("-r", "diagonal_to", "-t", "apple_tea", "--ref", "milk", "-k", "300")):
        result = cli("place", before, *request, *both)
        assert result.exit_code == 0, result.stderr
        assert json.loads(result.stdout)["model"] == f"{model} + {shipped}"

    twice = cli("place", before, *left, "-m", shipped, "-m", shipped)
    [line] = twice.stderr.splitlines()
    assert (
        twice.exit_code == 2
        and "relation 'left' is fitted in both" in line
        and line.count("relations.yaml") == 2
    )

    import sceneman

    result = sceneman.place(before, relation="diagonal_to", target="apple_tea", references=["milk"],
                            models=[model, shipped], samples=300)  # fmt: skip
    assert result.position[0] > 0.05
