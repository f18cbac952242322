"""Property-based fuzzing (hypothesis) of scenes, models, datasets, batches and commands.

Every input, however broken, must give exit status 0, 1 or 2 with no traceback and no "internal error".
The inputs are valid files with one to three fields replaced by hostile values (huge, non-finite or
negative numbers, wrong types, control characters, empty or very long strings), so that they get past
JSON/YAML parsing and reach the validation and the algorithms. The number of inputs tried is printed
at the end of the module (run with ``-s`` to see it); ``make fuzz`` runs a 20 times larger campaign.
"""

from __future__ import annotations

import json
import os
from collections import Counter

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sceneman_cli.errors import SceneManError

from .conftest import REPO, SHIPPED_MODEL, Cli, box, cylinder, table

TRIED: Counter = Counter()
# CI tries a fixed set (derandomized, ~20 s); `make fuzz` multiplies the counts by SCENEMAN_FUZZ_SCALE and
# draws new inputs each run.
SCALE = int(os.environ.get("SCENEMAN_FUZZ_SCALE", "1"))
FAST = settings(
    max_examples=30 * SCALE, deadline=None, suppress_health_check=list(HealthCheck), database=None,
    derandomize=SCALE == 1,
)  # fmt: skip

hostile_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, 1e308, -1e308, 2**63, -(2**64), 9999]),
    st.integers(min_value=-(10**30), max_value=10**30),
)
hostile_strings = st.one_of(
    st.text(max_size=30),
    st.sampled_from(["", " ", "\x00", "\x1b[2J", "a\nb", "\u202e", "../../etc/passwd", "-", "x" * 5000]),
)
hostile_values = st.one_of(
    hostile_numbers,
    hostile_strings,
    st.none(),
    st.booleans(),
    st.lists(hostile_numbers, max_size=4),
    st.dictionaries(hostile_strings, hostile_numbers, max_size=2),
)


@pytest.fixture(scope="module", autouse=True)
def report_count():
    yield
    total = sum(TRIED.values())
    print(f"\nfuzz: {total} inputs ({', '.join(f'{k} {v}' for k, v in sorted(TRIED.items()))})")


def check(result) -> None:
    """The contract: a known exit status, one-line errors, never a traceback."""
    assert result.exit_code in (0, 1, 2), (result.exit_code, result.stderr)
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr, result.stderr


def mutate(document, path: list, value):
    """``document`` with the field at ``path`` (keys and indexes, clipped to what exists) set to ``value``."""
    document = json.loads(json.dumps(document))
    node = document
    for step in path[:-1]:
        if isinstance(node, list) and node:
            node = node[step % len(node)]
        elif isinstance(node, dict) and node:
            node = node[sorted(node)[step % len(node)]]
        else:
            return document
    last = path[-1]
    if isinstance(node, list) and node:
        node[last % len(node)] = value
    elif isinstance(node, dict) and node:
        node[sorted(node)[last % len(node)]] = value
    return document


mutations = st.lists(
    st.tuples(st.lists(st.integers(0, 20), min_size=1, max_size=5), hostile_values), min_size=1, max_size=3
)


def base_scene() -> dict:
    return {
        "objects": [
            table(),
            box("apple_tea", -0.2, 0.5),
            box("mint_tea", 0.1, 0.6),
            cylinder("can", 0.3, 0.4),
        ]
    }


def write(tmp_path_factory, name: str, text: str):
    path = tmp_path_factory.mktemp("fuzz") / name
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    return path


@settings(FAST, max_examples=25 * SCALE)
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


@settings(FAST, max_examples=80 * SCALE)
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
