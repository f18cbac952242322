"""Property-based fuzzing (hypothesis) of scenes, models, datasets, batches and commands (the contract and
the hostile values are in ``fuzzing.py``)."""

from __future__ import annotations

import json

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from sceneman_cli.errors import SceneManError

from .conftest import REPO, SHIPPED_MODEL, Cli, box, cylinder, table
from .fuzzing import FAST, SCALE, TRIED, check, hostile_numbers, hostile_values, mutate, mutations, write

pytestmark = pytest.mark.slow


def base_scene() -> dict:
    return {
        "objects": [
            table(),
            box("apple_tea", -0.2, 0.5),
            box("mint_tea", 0.1, 0.6),
            cylinder("can", 0.3, 0.4),
        ]
    }


@settings(FAST, max_examples=17 * SCALE)
@given(changes=mutations)
def test_fuzz_scenes(tmp_path_factory, changes):
    scene = base_scene()
    for path, value in changes:
        scene = mutate(scene, path, value)
    scene_file = write(tmp_path_factory, "scene.json", json.dumps(scene))
    cli = Cli()
    check(cli("validate", scene_file))
    check(cli("place", scene_file, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "--samples", "20"))
    TRIED["scenes"] += 1


@FAST
@given(changes=mutations)
def test_fuzz_models(tmp_path_factory, changes):
    document = yaml.safe_load(SHIPPED_MODEL.read_text())
    for path, value in changes:
        document = mutate(document, path, value)
    model = write(tmp_path_factory, "model.yaml", yaml.safe_dump(document))
    scene_file = write(tmp_path_factory, "scene.json", json.dumps(base_scene()))
    check(
        Cli()(
            "place", scene_file, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "-k", "20", "-m", model
        )
    )
    TRIED["models"] += 1


DATASET_LINES = (REPO / "datasets" / "demos.jsonl").read_text().splitlines()[:3]


@FAST
@given(changes=mutations, line=st.integers(0, 2))
def test_fuzz_datasets(tmp_path_factory, changes, line):
    records = [json.loads(text) for text in DATASET_LINES]
    for path, value in changes:
        records[line] = mutate(records[line], path, value)
    dataset = write(tmp_path_factory, "demos.jsonl", "".join(json.dumps(r) + "\n" for r in records))
    check(Cli()("fit", dataset, "-o", dataset.parent / "model.yaml", "-q"))
    TRIED["datasets"] += 1


query = st.fixed_dictionaries(
    {"scene": st.sampled_from(["scene.json", "missing.json", "/dev/zero", "."])},
    optional={
        "relation": st.one_of(st.sampled_from(["left", "between", "among", "on_top"]), hostile_values),
        "target": st.one_of(st.sampled_from(["apple_tea", "table", "can"]), hostile_values),
        "references": st.one_of(
            st.lists(st.sampled_from(["mint_tea", "can", "apple_tea"]), max_size=3), hostile_values
        ),
        "seed": hostile_numbers,
        "extra": hostile_values,
    },
)


@settings(FAST, max_examples=20 * SCALE)
@given(lines=st.lists(st.one_of(query, hostile_values), min_size=1, max_size=4))
def test_fuzz_batches(tmp_path_factory, lines):
    batch = write(tmp_path_factory, "queries.jsonl", "".join(json.dumps(line) + "\n" for line in lines))
    (batch.parent / "scene.json").write_text(json.dumps(base_scene()))
    result = Cli()("place", "--batch", batch, "--samples", "20")
    check(result)
    out = [json.loads(text) for text in result.stdout.splitlines()]
    assert [o["line"] for o in out] == list(range(1, len(lines) + 1))  # every line answered
    TRIED["batch lines"] += len(lines)


@pytest.fixture(scope="module")
def parser():
    from sceneman_cli.language.pipeline import CommandParser

    return CommandParser()


words = st.sampled_from(
    [
        "put",
        "the",
        "tea",
        "apple",
        "mint",
        "left",
        "of",
        "on",
        "top",
        "between",
        "and",
        "can",
        "table",
        ",",
        "?",
    ]
)


@settings(FAST, max_examples=50 * SCALE)
@given(command=st.one_of(st.text(max_size=80), st.lists(words, max_size=14).map(" ".join)))
def test_fuzz_commands(parser, command):
    """Any text parses, or fails with an expected error (SceneManError), with or without a scene."""
    from sceneman_cli.scene.model import scene_from_data

    scene = scene_from_data(base_scene(), "scene", REPO)
    for target in (None, scene):
        try:
            out = parser.parse(command, target).to_dict()
            assert json.loads(json.dumps(out)) == out
        except SceneManError as exc:
            assert exc.problems and all(isinstance(p, str) for p in exc.problems)
    TRIED["commands"] += 1
