"""The calculi on hand-checked configurations, the registry, `sceneman qsr`'s inputs, outputs, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sceneman_cli.context.traces import trace_from_csv
from sceneman_cli.errors import InputError
from sceneman_cli.qsr import Trace, calculus_names, compute, get_calculus
from tests.conftest import box, table, write_json


def trace_of(points: dict[str, tuple[float, float, float, float]]) -> Trace:
    values = np.array([list(v) for v in points.values()], dtype=float)[None]
    return Trace(tuple(points), values[..., 0], values[..., 1], None, values[..., 2], values[..., 3])


def relation(trace: Trace, name: str, objects: tuple[str, ...], **params) -> str:
    result = compute(trace, get_calculus(name, **params))
    return result.labels()[0][result.tuple_names().index(objects)]


def test_registry_lists_every_calculus():
    assert calculus_names() == ["argd", "cardir", "ra", "rcc8", "tpcc"]
    with pytest.raises(InputError, match="unknown calculus 'rcc9'"):
        get_calculus("rcc9")


def test_tpcc_sectors_follow_the_origin_relatum_axis():
    # Viewer (origin) at (0,0) looking at the relatum at (0,10): "back" is beyond the relatum as seen from
    # the viewer, "front" between it and the viewer; left is counter-clockwise.
    trace = trace_of({"a": (0, 0, 1, 1), "b": (0, 10, 1, 1), "l": (-3, 11, 1, 1), "r": (4, 9, 1, 1),
                      "beyond": (0, 30, 1, 1), "before": (0, 5, 1, 1), "s": (0, 10, 1, 1)})  # fmt: skip
    assert relation(trace, "tpcc", ("a", "b", "l")) == "cbl"  # back-left, closer to b than a is
    assert relation(trace, "tpcc", ("a", "b", "r")) == "cfr"  # front-right
    assert relation(trace, "tpcc", ("a", "b", "beyond")) == "dsb"  # straight back, more distant
    assert relation(trace, "tpcc", ("a", "b", "before")) == "csf"  # straight front
    assert relation(trace, "tpcc", ("a", "b", "s")) == "sam"


def test_rcc8_and_ra_on_nested_touching_and_disjoint_boxes():
    trace = trace_of({"big": (0, 0, 10, 10), "in": (0, 0, 2, 2), "edge": (4, 0, 2, 2),
                      "touch": (6, 0, 2, 2), "far": (20, 0, 2, 2)})  # fmt: skip
    assert relation(trace, "rcc8", ("in", "big")) == "ntpp"
    assert relation(trace, "rcc8", ("big", "edge")) == "tppi"
    assert relation(trace, "rcc8", ("touch", "big")) == "ec"
    assert relation(trace, "rcc8", ("far", "big")) == "dc"
    assert relation(trace, "ra", ("in", "big")) == "d,d"
    assert relation(trace, "ra", ("touch", "big")) == "mi,d"
    assert relation(trace, "ra", ("big", "far")) == "<,di"


def test_cardir_and_argd():
    trace = trace_of({"o": (0, 0, 1, 1), "n": (0, 5, 1, 1), "se": (5, -5, 1, 1)})
    assert relation(trace, "cardir", ("n", "o")) == "n"
    assert relation(trace, "cardir", ("se", "o")) == "se"
    thresholds = {"near": 6.0, "far": 100.0}
    assert relation(trace, "argd", ("o", "n"), thresholds=thresholds) == "near"
    assert relation(trace, "argd", ("o", "se"), thresholds=thresholds) == "far"


def test_all_time_steps_at_once_match_step_by_step():
    rng = np.random.default_rng(0)
    x, y = rng.integers(0, 20, (50, 4)).astype(float), rng.integers(0, 20, (50, 4)).astype(float)
    size = rng.integers(1, 6, (50, 4)).astype(float)
    names = ("a", "b", "c", "d")
    whole = Trace(names, x, y, None, size, size)
    for name in ["tpcc", "rcc8", "ra", "cardir"]:
        codes = compute(whole, get_calculus(name)).codes
        for t in (0, 17, 49):
            one = Trace(names, x[t : t + 1], y[t : t + 1], None, size[t : t + 1], size[t : t + 1])
            assert (compute(one, get_calculus(name)).codes[0] == codes[t]).all()
        assert codes.shape == (50, 24 if name == "tpcc" else 12)


CSV = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2\no1,0,0,2,2,o2,5,0,2,2\no1,0,0,2,2,o2,1,0,2,2\n"


def test_csv_trace_to_jsonl_and_tsv(cli, tmp_path):
    path = tmp_path / "trace.csv"
    path.write_text(CSV)
    lines = cli("qsr", path, "-c", "rcc8").stdout.splitlines()
    assert [json.loads(line) for line in lines[:2]] == [
        {"t": 1, "objects": ["o1", "o2"], "calculus": "rcc8", "relation": "dc"},
        {"t": 1, "objects": ["o2", "o1"], "calculus": "rcc8", "relation": "dc"},
    ]
    assert json.loads(lines[2])["relation"] == "po"
    tsv = cli("qsr", path, "-c", "rcc8", "-c", "cardir", "--format", "tsv").stdout.splitlines()
    assert tsv[0] == "t\tobjects\tcalculus\trelation"
    assert tsv[1:5] == [
        "1\to1 o2\trcc8\tdc", "1\to2 o1\trcc8\tdc", "1\to1 o2\tcardir\tw", "1\to2 o1\tcardir\te"
    ]  # fmt: skip
    assert cli("qsr", "-", "-c", "rcc8", "--format", "tsv", input=CSV).stdout.splitlines() == [
        "t\tobjects\trelation", "1\to1 o2\tdc", "1\to2 o1\tdc", "2\to1 o2\tpo", "2\to2 o1\tpo"
    ]  # fmt: skip


def _scene(objects):
    return {"objects": [table(), *objects]}


def test_scene_jsonl_trace_and_into_scene(cli, tmp_path):
    s1 = _scene([box("mug", 0.1, 0.5), box("tea", 0.4, 0.5)])
    s2 = _scene([box("tea", 0.4, 0.5), box("mug", 0.45, 0.5)])
    trace = tmp_path / "trace.jsonl"
    trace.write_text(json.dumps(s1) + "\n" + json.dumps(s2) + "\n")
    rows = cli("qsr", trace, "-c", "rcc8", "--format", "tsv").stdout.splitlines()
    assert "1\tmug tea\tdc" in rows and "2\tmug tea\tpo" in rows  # objects matched by id, not order
    scene = write_json(tmp_path / "scene.json", s1)
    result = cli("qsr", scene, "-c", "tpcc", "-c", "rcc8", "--into-scene", "-o", tmp_path / "out.json")
    assert result.exit_code == 0, result.stderr
    out = json.loads((tmp_path / "out.json").read_text())
    facts = {(f["calculus"], f["subject"], tuple(f["references"])): f["relation"] for f in out["relations"]}
    assert facts[("rcc8", "mug", ("table",))] == "ntpp"
    assert len(facts) == 6 + 6  # 3 objects: 6 ordered triples and 6 ordered pairs
    assert cli("validate", tmp_path / "out.json").exit_code == 0


@pytest.mark.parametrize(
    ("args", "text", "message"),
    [
        (["-c", "rcc9"], CSV, "unknown calculus 'rcc9'"),
        (["-c", "argd"], CSV, "needs thresholds"),
        (["-c", "argd", "--argd-thresholds", "close=x"], CSV, "LABEL=DISTANCE"),
        (["-c", "rcc8", "--format", "xml"], CSV, "--format"),
        (["-c", "rcc8"], "", "empty input"),
        (["-c", "rcc8"], "o1,x1,y1\no1,0,0\no2,1,1\n", "line 3: lacks object 'o1'"),
        (["-c", "rcc8"], "o1,x1,y1,o2,x2,y2\no1,0,0,o2,1,1\no1,0,0\n", "line 3: 3 fields, the header has 6"),
        (["-c", "rcc8"], "o1,x1,y1\no1,0,nan\n", "y1 must be a finite number"),
        (["-c", "rcc8"], "o1,x1,y1,w1,l1\no1,0,0,-1,1\n", "w1 must be >= 0"),
        (["-c", "rcc8"], '{"objects": []}', "objects: must have at least 1 items"),
        (["-c", "rcc8", "--into-scene"], CSV, "--into-scene needs a single scene"),
    ],
)
def test_bad_input_one_line_exit_2(cli, args, text, message):
    result = cli("qsr", "-", *args, input=text)
    assert result.exit_code == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr


def test_trace_with_a_missing_object_in_jsonl(cli, tmp_path):
    s1 = _scene([box("mug", 0.1, 0.5), box("tea", 0.4, 0.5)])
    s2 = _scene([box("mug", 0.1, 0.5)])
    result = cli("qsr", "-", "-c", "rcc8", input=json.dumps(s1) + "\n" + json.dumps(s2) + "\n")
    assert result.exit_code == 2
    assert "<stdin>: line 2: lacks object 'tea'" in result.stderr


def test_csv_reader_keeps_points_without_sizes():
    trace = trace_from_csv("o1,x1,y1,o2,x2,y2\na,1.5,2,b,3,4\n", "x")
    assert trace.names == ("a", "b") and trace.xsize is None and trace.x[0, 0] == 1.5


def test_csv_cells_are_split_as_the_csv_module_splits_them():
    text = 'o1,x1,y1,o2,x2,y2\n"cup,blue",1.5,"2",b,3,4\n"cup,blue",2.5,2,"b",3,4e0\n'
    trace = trace_from_csv(text, "x")
    assert trace.names == ("cup,blue", "b")
    assert trace.x[:, 0].tolist() == [1.5, 2.5] and trace.y[:, 0].tolist() == [2.0, 2.0]
    assert trace.y[:, 1].tolist() == [4.0, 4.0]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('o1,x1,y1\na,1,2\n"a,1,2\na,1,2\n', "x: line 3: not a CSV row (unexpected end of data)"),
        ('o1,x1,y1\n"a"b,1,2\n', "x: line 2: not a CSV row"),
        ('o1,x1,y1\n"a,b",1\n', "x: line 2: 2 fields, the header has 3"),
        ('o1,x1,y1\na,1,2\na,"1,5",2\n', "x: line 3: x1 must be a finite number (got '1,5')"),
        ('o1,x1,y1,o2,x2,y2\na,1,2,b,3,4\n"a",1,2,"c",3,4\n', "x: line 3: lacks object 'b'"),
    ],
)
def test_csv_rows_that_the_csv_module_refuses_name_their_line(text, message):
    with pytest.raises(InputError) as error:
        trace_from_csv(text, "x")
    assert len(error.value.problems) == 1 and message in error.value.problems[0]


def test_scene_relation_facts_name_a_known_calculus(cli, tmp_path):
    scene = _scene([box("mug", 0.1, 0.5), box("tea", 0.4, 0.5)])
    scene["relations"] = [{"calculus": "rcc9", "relation": "dc", "subject": "mug", "references": ["tea"]}]
    result = cli("validate", write_json(tmp_path / "s.json", scene))
    assert result.exit_code == 2 and "relations[0].calculus: unknown calculus 'rcc9'" in result.stderr
    scene["relations"] = [{"relation": "dc", "subject": "mug", "references": ["tea"]}]  # no calculus
    result = cli("validate", write_json(tmp_path / "s.json", scene))
    assert result.exit_code == 2 and "unknown relation 'dc'" in result.stderr
