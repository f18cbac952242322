"""Property-based fuzzing of `sceneman qsr` and `sceneman context import|fit|label` (the contract and the
hostile values are in ``fuzzing.py``): valid traces, desk files and context models with a few values
replaced."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from .conftest import Cli
from .desk_fixtures import desk_scenes, write_jsonl
from .fuzzing import (
    FAST,
    SCALE,
    TRIED,
    check,
    hostile_numbers,
    hostile_strings,
    hostile_values,
    mutate,
    mutations,
    write,
)

pytestmark = pytest.mark.slow

KTH = Path(__file__).parent / "data" / "kth"
# Every calculus in one run: each computes on the same trace, any of them failing fails the run.
CALCULI = (
    "-c",
    "tpcc",
    "-c",
    "rcc8",
    "-c",
    "ra",
    "-c",
    "cardir",
    "-c",
    "argd",
    "--argd-thresholds",
    "close=1,far=5",
)
TRACE = [
    ["o1", "0.5", "0.5", "1", "1", "o2", "3", "0", "2", "1", "o3", "1", "2.5", "0", "0"],
    ["o1", "1.5", "0.5", "1", "1", "o2", "2", "0", "2", "1", "o3", "1", "2", "0.5", "0.5"],
    ["o1", "2", "1", "1", "1", "o2", "2", "1", "1", "1", "o3", "-4", "2", "1", "3"],
]
HEADER = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2,o3,x3,y3,w3,l3"

# A cell of a CSV trace: a hostile number as Python writes it, or any hostile text (commas and newlines too).
cells = st.one_of(
    hostile_numbers.map(str),
    hostile_strings,
    st.sampled_from(["o1", "o2", "o3", "1e100", "-0", "1_0", " 2 "]),
)


@settings(FAST, max_examples=20 * SCALE)
@given(
    changes=st.lists(st.tuples(st.integers(0, 3), st.integers(0, 14), cells), min_size=1, max_size=3),
    gzipped=st.booleans(),
)
def test_fuzz_qsr_traces(tmp_path_factory, changes, gzipped):
    import gzip

    rows = [HEADER.split(","), *(list(row) for row in TRACE)]
    for row, column, value in changes:
        rows[row][column] = value
    text = "\n".join(",".join(row) for row in rows) + "\n"
    trace = write(tmp_path_factory, "trace.csv", text)
    if gzipped:
        trace.with_suffix(".csv.gz").write_bytes(gzip.compress(trace.read_bytes()))
        trace = trace.with_suffix(".csv.gz")
    check(Cli()("qsr", trace, *CALCULI, "--format", "tsv"))
    TRIED["qsr traces"] += 1


@pytest.fixture(scope="module")
def desks_and_model(tmp_path_factory):
    """A small desk dataset (too small for per-class mixtures: the fit is fast) and the model fitted on it."""
    folder = tmp_path_factory.mktemp("context")
    scenes = desk_scenes(persons=("Anna", "Bob"), per_person=3, seed=4)
    model = folder / "model.json"
    assert (
        Cli()("context", "fit", write_jsonl(folder / "desks.jsonl", scenes), "-o", model, "-q").exit_code == 0
    )
    return scenes, json.loads(model.read_text())


def labelled(scene):
    """The scene with classifier labels on its objects (as far as a mutated scene still has objects)."""
    objects = scene.get("objects") if isinstance(scene, dict) else None
    for obj in objects if isinstance(objects, list) else []:
        if isinstance(obj, dict):
            obj["classes"] = {str(obj.get("name")): 0.7, "Mug": 0.3}
    return scene


@settings(FAST, max_examples=20 * SCALE)
@given(changes=mutations, line=st.integers(0, 5))
def test_fuzz_desks_jsonl(tmp_path_factory, desks_and_model, changes, line):
    scenes, model = desks_and_model
    scenes = json.loads(json.dumps(scenes))
    for path, value in changes:
        scenes[line] = mutate(scenes[line], path, value)
    data = write(tmp_path_factory, "desks.jsonl", "".join(json.dumps(s) + "\n" for s in scenes))
    model_file = data.parent / "model.json"
    model_file.write_text(json.dumps(model))
    cli = Cli()
    check(cli("context", "fit", data, "-o", data.parent / "fitted.json", "-q"))
    scene = data.parent / "scene.json"
    scene.write_text(json.dumps(labelled(scenes[line])))
    for method in ("sm", "qsr"):
        check(cli("context", "label", scene, "-m", model_file, "--method", method, "-q"))
    TRIED["desks"] += 1


@settings(FAST, max_examples=20 * SCALE)
@given(changes=mutations)
def test_fuzz_context_models(tmp_path_factory, desks_and_model, changes):
    scenes, model = desks_and_model
    for path, value in changes:
        model = mutate(model, path, value)
    model_file = write(tmp_path_factory, "model.json", json.dumps(model))
    scene = model_file.parent / "scene.json"
    scene.write_text(json.dumps(labelled(json.loads(json.dumps(scenes[0])))))
    cli = Cli()
    for method in ("sm", "qsr"):
        check(cli("context", "label", scene, "-m", model_file, "--method", method, "-q"))
    TRIED["context models"] += 1


XML_TEXTS = st.one_of(hostile_numbers.map(str), hostile_strings, hostile_values.map(json.dumps))


@settings(FAST, max_examples=20 * SCALE)
@given(changes=st.lists(st.tuples(st.integers(0, 200), XML_TEXTS), min_size=1, max_size=3))
def test_fuzz_desk_xml(tmp_path_factory, changes):
    """A KTH desk file with the text of a few elements (names, poses, sizes) replaced, imported and fitted."""
    tree = ElementTree.parse(KTH / "Anna_Table_131101_Mor_seg.xml")
    leaves = [element for element in tree.iter() if len(element) == 0]
    for index, text in changes:
        leaves[index % len(leaves)].text = "".join(
            ch for ch in text if ch.isprintable()
        )  # XML 1.0 characters
    folder = tmp_path_factory.mktemp("kth")
    tree.write(folder / "Anna_Table_131101_Mor_seg.xml", encoding="utf-8", xml_declaration=True)
    (folder / "Bob_Table_131102_Mor_seg.xml").write_bytes(
        (KTH / "Anna_Table_131101_Aft-seg.xml").read_bytes()
    )
    cli = Cli()
    out = folder.parent / f"{folder.name}.jsonl"
    check(cli("context", "import", folder, "-o", out, "-q"))
    check(cli("context", "fit", folder, "-o", folder.parent / f"{folder.name}.json", "-q"))
    TRIED["desk XML"] += 1
