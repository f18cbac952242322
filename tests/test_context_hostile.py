"""Hostile inputs to `sceneman qsr` and `sceneman context import|fit|label|experiment`: each once hung,
crashed, leaked a warning or destroyed a file. Every one must end in one `sceneman: error:` line, exit 2."""

from __future__ import annotations

import gzip
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, box, table
from tests.desk_fixtures import desk_scenes, write_jsonl

from .hostile import fifo_that_cannot_hang, one_error_line

KTH = Path(__file__).parent / "data" / "kth"
CSV = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2\na,0,0,2,2,b,5,0,2,2\na,1,0,2,2,b,2,0,2,2\n"
CALCULI = [
    ["-c", "tpcc"],
    ["-c", "rcc8"],
    ["-c", "ra"],
    ["-c", "cardir"],
    ["-c", "argd", "--argd-thresholds", "near=5"],
]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """`sceneman ARGS` in a shell whose standard output is closed (`exec 1>&-`), from this tree's code."""
    command = " ".join(f"'{a}'" for a in (sys.executable, "-m", "sceneman_cli", *map(str, args)))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(["sh", "-c", f"exec 1>&-; {command}"], capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def desks(tmp_path_factory) -> Path:
    return write_jsonl(tmp_path_factory.mktemp("desks") / "desks.jsonl", desk_scenes(per_person=6, seed=2))


@pytest.fixture(scope="module")
def model(tmp_path_factory, desks) -> dict:
    from tests.conftest import Cli

    path = tmp_path_factory.mktemp("model") / "model.json"
    assert Cli()("context", "fit", desks, "-o", path, "-q").exit_code == 0
    return json.loads(path.read_text())


def detected_scene() -> dict:
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]
    for obj in scene["objects"]:
        obj["classes"] = {obj["name"]: 0.6, "Mug": 0.4}
    return scene


# 1. Outputs never replace an input


def test_import_refuses_to_write_over_a_desk_xml_it_reads(cli, tmp_path):
    for path in KTH.glob("*.xml"):
        shutil.copy(path, tmp_path)
    target = tmp_path / "Anna_Table_131101_Mor_seg.xml"
    before = target.read_bytes()
    one_error_line(cli("context", "import", tmp_path, "-o", target), str(target), "also an input")
    assert target.read_bytes() == before


@pytest.mark.parametrize("command", ["fit", "experiment", "plot"])
def test_fit_and_experiment_refuse_to_write_over_a_desk_xml_they_read(cli, tmp_path, command):
    for path in KTH.glob("*.xml"):
        shutil.copy(path, tmp_path)
    target = tmp_path / "Bob_Table_131102_Eve_seg.xml"
    before = target.read_bytes()
    args = {
        "fit": ["fit", tmp_path, "-o", target],
        "experiment": ["experiment", tmp_path, "-o", target],
        "plot": ["experiment", tmp_path, "-o", tmp_path / "r.csv", "--plot", target],
    }[command]
    one_error_line(cli("context", *args), "also an input")
    assert target.read_bytes() == before and not (tmp_path / "r.csv").exists()


# 2. Caps on traces and relations


def test_qsr_caps_the_objects_of_a_trace(cli, tmp_path):
    from sceneman_cli.context.traces import MAX_OBJECTS

    n = MAX_OBJECTS + 1
    header = ",".join(f"o{k},x{k},y{k}" for k in range(1, n + 1))
    row = ",".join(f"o{k},{k},0" for k in range(1, n + 1))
    (tmp_path / "t.csv").write_text(header + "\n" + row + "\n")
    one_error_line(
        cli("qsr", tmp_path / "t.csv", "-c", "rcc8"), f"{n:,} objects", f"the {MAX_OBJECTS:,}", "MAX_OBJECTS"
    )


@pytest.mark.parametrize("calculus", ["tpcc", "rcc8"])
def test_qsr_caps_the_relations_before_computing(cli, tmp_path, calculus):
    n = 40  # tpcc: 59,280 triples a state; rcc8: 1,560 pairs
    header = ",".join(f"o{k},x{k},y{k}" for k in range(1, n + 1))
    row = ",".join(f"o{k},{k},{k % 7}" for k in range(1, n + 1))
    (tmp_path / "t.csv").write_text(header + "\n" + (row + "\n") * 3)
    line = one_error_line(
        cli("qsr", tmp_path / "t.csv", "-c", calculus, "--max-relations", "1000"), "--max-relations"
    )
    assert "3 states of 40 objects" in line and "more than the cap of 1,000" in line
    assert cli("qsr", tmp_path / "t.csv", "-c", "rcc8", "--max-relations", "4680").exit_code == 0  # 3 x 1,560


def test_qsr_caps_the_relations_of_a_jsonl_trace_before_reading_its_states(cli, tmp_path):
    scene = {"objects": [table(), *(box(f"b{k}", -0.5 + 0.1 * k, 0.5) for k in range(10))]}
    lines = [json.dumps(scene)] * 3 + ['{"not": "a scene"}']  # the cap is met before line 4 is read
    (tmp_path / "t.jsonl").write_text("\n".join(lines) + "\n")
    one_error_line(
        cli("qsr", tmp_path / "t.jsonl", "-c", "tpcc", "--max-relations", "100"), "4 states of 11 objects"
    )


def test_qsr_caps_the_states_of_a_trace(cli, tmp_path, monkeypatch):
    from sceneman_cli.context import traces

    monkeypatch.setattr(traces, "MAX_STATES", 5)
    (tmp_path / "t.csv").write_text("o1,x1,y1\n" + "a,0,0\n" * 10)
    one_error_line(cli("qsr", tmp_path / "t.csv", "-c", "rcc8"), "at most 5 states")


@pytest.mark.parametrize(("value", "bound"), [("0", "1"), ("99999999999999999999", "1,000,000,000")])
def test_qsr_max_relations_is_bounded(cli, tmp_path, value, bound):
    (tmp_path / "t.csv").write_text(CSV)
    one_error_line(
        cli("qsr", tmp_path / "t.csv", "-c", "rcc8", "--max-relations", value),
        "--max-relations",
        bound,
        value,
    )


def test_a_gzip_trace_is_refused_once_it_decompresses_past_the_cap(cli, tmp_path, monkeypatch):
    from sceneman_cli.context import traces

    monkeypatch.setattr(traces, "MAX_TRACE_BYTES", 2**20)
    bomb = tmp_path / "zeros.csv.gz"
    bomb.write_bytes(gzip.compress(b"0" * (3 * 2**20)))  # 3 KiB that decompress to 3 MiB
    assert bomb.stat().st_size < 2**16
    one_error_line(cli("qsr", bomb, "-c", "rcc8"), str(bomb), "decompresses to more than the 1 MiB cap")


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_a_corrupt_gzip_trace_is_one_line(cli, tmp_path, damage):
    packed = gzip.compress(CSV.encode())
    data = packed[: len(packed) // 2] if damage == "truncated" else packed[:10] + b"\xff" * 40
    (tmp_path / "t.csv.gz").write_bytes(data)
    one_error_line(cli("qsr", tmp_path / "t.csv.gz", "-c", "rcc8"), "t.csv.gz: not a valid gzip file")


# 3. FIFOs are refused before they are opened


def test_import_refuses_a_fifo_named_xml_in_its_folder(cli, tmp_path):
    shutil.copy(KTH / "Anna_Table_131101_Mor_seg.xml", tmp_path)
    with fifo_that_cannot_hang(tmp_path / "Zed_Table_131101_Mor_seg.xml") as pipe:
        result = cli("context", "import", tmp_path, "-o", tmp_path / "out.jsonl")
    one_error_line(result, str(pipe), "is a FIFO, expected a regular file")
    assert not (tmp_path / "out.jsonl").exists()


def test_qsr_refuses_a_fifo(cli, tmp_path):
    with fifo_that_cannot_hang(tmp_path / "trace.csv") as pipe:
        one_error_line(cli("qsr", pipe, "-c", "rcc8"), "is a FIFO")


# 4. XML that Python cannot decode


_REFUSED = "entity declarations and external references are refused"
# an entity bomb: each entity expands to ten of the one before, 10^9 characters in all
_BOMB = '<!ENTITY a "aaaaaaaaaa">' + "".join(
    f'<!ENTITY {name} "{("&" + before + ";") * 10}">'
    for before, name in zip("abcdefgh", "bcdefghi", strict=True)
)


@pytest.mark.parametrize(
    ("document", "message"),
    [
        ('<?xml version="1.0" encoding="x-unknown"?>\n<scenario/>', "unknown encoding: x-unknown"),
        (
            '<?xml version="1.0" encoding="utf-16"?>\n<scenario/>',
            "encoding specified in XML declaration is incorrect",
        ),
        (
            '<?xml version="1.0"?><!DOCTYPE s [<!ENTITY e SYSTEM "file:///etc/passwd">]>\n'
            "<scenario><allObjects>&e;</allObjects></scenario>",
            _REFUSED,
        ),
        (f"<!DOCTYPE s [{_BOMB}]>\n<scenario><allObjects>&i;</allObjects></scenario>", _REFUSED),
        ("<scenario><allObjects>", "no element found"),
    ],
)
def test_an_undecodable_desk_xml_is_one_line(cli, tmp_path, document, message):
    (tmp_path / "desk.xml").write_text(document)
    one_error_line(
        cli("context", "import", tmp_path, "-o", tmp_path / "o.jsonl"), "desk.xml: invalid XML", message
    )


# 5. and 8. Seeds and parallel jobs are bounded


@pytest.mark.parametrize("seed", ["-1", str(2**32), "99999999999999999999"])
@pytest.mark.parametrize("command", ["fit", "label", "experiment"])
def test_seeds_are_bounded(cli, tmp_path, desks, model, seed, command):
    (tmp_path / "m.json").write_text(json.dumps(model))
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    args = {
        "fit": ["fit", desks, "-o", tmp_path / "out.json"],
        "label": ["label", tmp_path / "s.json", "-m", tmp_path / "m.json", "-o", tmp_path / "out.json"],
        "experiment": ["experiment", desks, "-o", tmp_path / "out.json"],
    }[command]
    one_error_line(cli("context", *args, "--seed", seed), "Invalid value for '--seed'", f"(got '{seed}')")
    assert not (tmp_path / "out.json").exists()


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--jobs", ["99999999999999999999"], "--jobs: must be within 1 to"),
        ("--jobs", ["0"], "Invalid value for '--jobs' / '-j': Input should be greater than or equal to 1"),
        ("--folds", ["99999999999999999999"], "--folds: must be within 1 to 100"),
        ("--pa", ["50"] * 500, "--pa: 500 values, at most 101"),
        ("--tp", ["1e400"], "--tp: inf is not a finite number"),
    ],
)
def test_experiment_options_are_bounded(cli, tmp_path, desks, option, value, message):
    repeated = [token for v in value for token in (option, v)]
    one_error_line(cli("context", "experiment", desks, "-o", tmp_path / "r.csv", *repeated), message)
    assert not (tmp_path / "r.csv").exists()


# 6. Line numbers are the file's


def test_a_bad_third_line_of_a_desks_jsonl_is_reported_as_line_3(cli, tmp_path):
    lines = [json.dumps(s) for s in desk_scenes(per_person=1, seed=3)[:2]] + ['{"objects": []} trailing']
    data = tmp_path / "desks.jsonl"
    data.write_text("\n".join(lines) + "\n")
    one_error_line(
        cli("context", "fit", data, "-o", tmp_path / "m.json"),
        "desks.jsonl: line 3: invalid JSON at column 17",
    )
    data.write_text(lines[0] + "\n\n" + lines[1] + "\n" + lines[2] + "\n")  # a blank line counts too
    one_error_line(cli("context", "fit", data, "-o", tmp_path / "m.json"), "desks.jsonl: line 4:")
    one_error_line(cli("qsr", data, "-c", "rcc8"), "desks.jsonl: line 4: invalid JSON at column 17")


def test_csv_trace_errors_name_the_files_line_across_blank_lines(cli):
    one_error_line(cli("qsr", "-", "-c", "rcc8", input="o1,x1,y1\n\n\na,0,0\na,0,x\n"), "<stdin>: line 5: y1")
    one_error_line(
        cli("qsr", "-", "-c", "rcc8", input="o1,x1,y1,o2,x2,y2\na,0,0,b,1,1\n\nb,0,0,a,1,1\n"),
        "line 4: holds",
    )


# 7. Overflowing coordinates and library warnings


@pytest.mark.parametrize("calculus", CALCULI, ids=lambda c: c[1])
@pytest.mark.parametrize("value", ["1e308", "-1e308", "1e101"])
def test_qsr_refuses_coordinates_that_overflow_the_calculi(cli, calculus, value):
    text = f"o1,x1,y1,w1,l1,o2,x2,y2,w2,l2\na,0,0,1,1,b,3,0,1,1\na,0,1,1,1,b,{value},0,1,1\n"
    line = one_error_line(cli("qsr", "-", *calculus, input=text), "line 3: x2", "beyond ±1e+100")
    assert "Warning" not in line


def test_qsr_refuses_sizes_that_overflow_the_calculi(cli):
    text = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2\na,0,0,1,1e300,b,3,0,1,1\n"
    one_error_line(cli("qsr", "-", "-c", "rcc8", input=text), "line 2: l1 = 1e+300 is beyond")


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf", "1e400", "9" * 400, "0x10", ""])
def test_qsr_refuses_non_finite_or_unreadable_cells(cli, cell):
    text = f"o1,x1,y1,o2,x2,y2\na,0,0,b,1,{cell}\n"
    one_error_line(cli("qsr", "-", "-c", "cardir", input=text), "line 2: y2 must be a finite number")


def test_qsr_extreme_but_valid_coordinates_give_relations_without_warnings(cli):
    header = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2,o3,x3,y3,w3,l3\n"
    text = header + "a,1e100,-1e100,1e100,1e100,b,-1e100,1e100,0,0,c,1e-300,0,1e-300,0\n"
    for calculus in CALCULI:
        result = cli("qsr", "-", *calculus, input=text)
        assert result.exit_code == 0 and result.stderr == "", (calculus, result.stderr)
        assert len(result.stdout.splitlines()) == 6  # 6 ordered pairs, or 6 ordered triples


def near_duplicate_distances() -> list[dict]:
    """Pair distances 0 (objects on one spot), 9000 m and the float just below: distinct, yet k-means sees two
    points and warned (ConvergenceWarning) when it looked for three clusters."""
    scenes = desk_scenes(persons=("A", "B"), per_person=3, seed=1)
    for k, scene in enumerate(scenes):
        far = 9000.0 if k % 2 else float(np.nextafter(9000.0, 0.0))
        for j, obj in enumerate(scene["objects"]):
            obj["position"] = [0.0 if j < 3 else far, 0.4, 0.05]
    return scenes


@pytest.mark.slow
def test_fit_and_experiment_on_near_duplicate_distances_warn_nothing(cli, tmp_path):
    data = write_jsonl(tmp_path / "desks.jsonl", near_duplicate_distances())
    result = cli("context", "fit", data, "-o", tmp_path / "m.json", "-q")  # -q: none of its own warnings
    assert result.exit_code == 0 and result.stderr == "", result.stderr
    boundaries = json.loads((tmp_path / "m.json").read_text())["qualitative"]["distance_boundaries"]
    assert boundaries[0] <= boundaries[1]
    args = ["--folds", "1", "--tp", "100", "--pa", "50", "-j", "2"]
    result = cli("context", "experiment", data, "-o", tmp_path / "r.csv", *args)
    assert result.exit_code == 0 and "warning" not in result.stderr, result.stderr  # nor its workers'


def test_warnings_of_experiment_workers_come_back_as_one_line_each(monkeypatch):
    import warnings

    from joblib import delayed

    from sceneman_cli.context import experiment

    def warns(*args):
        warnings.warn("something odd\nover two lines", RuntimeWarning, stacklevel=1)
        return [{"fold": "0"}]

    monkeypatch.setattr(experiment, "evaluate", warns)
    rows, caught = experiment.evaluate_collecting_warnings()
    assert rows == [{"fold": "0"}] and caught == ["RuntimeWarning: something odd\nover two lines"]
    seen: list[str] = []
    tasks = [delayed(lambda: ([], ["UserWarning: a", "UserWarning: b"]))() for _ in range(3)]
    assert experiment.run_experiment(tasks, 2, on_warning=seen.append) == []
    assert sorted(seen) == ["UserWarning: a", "UserWarning: b"]  # each distinct warning once


# 9. Degenerate context models


def _set(document: dict, path: str, value) -> dict:
    document = json.loads(json.dumps(document))
    *parents, last = path.split(".")
    node = document
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return document


def _first_object_model(model: dict) -> str:
    return next(iter(model["metric"]["object_models"]))


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "metric.object_models.{c}.weights",
            [0.0],
            "metric.object_models.{c}.weights[0]: a component's weight must be > 0",
        ),
        ("metric.object_models.{c}.weights", [-1.0], "weight must be > 0 (got -1)"),
        ("metric.object_models.{c}.weights", [float("nan")], "weights[0]: must be a finite number"),
        ("metric.object_models.{c}.weights", [0.5], "weights: must sum to 1"),
        (
            "metric.background_object.covariances.0.0.0",
            -1.0,
            "background_object.covariances[0]: must be positive definite",
        ),
        (
            "metric.background_object.covariances.0.0.1",
            5.0,
            "background_object.covariances[0]: must be symmetric",
        ),
        ("metric.background_object.means", [[0.0] * 3], "background_object.means: must have shape (1, 7)"),
        ("metric.background_pair", [], "metric.background_pair: must be an object or null (got a list)"),
        ("metric.n_scenes", 10**400, "metric.n_scenes: must be within 0 to"),
        ("metric.class_scene_counts", [1.0], "metric.class_scene_counts: must have shape (5,)"),
        ("metric.hyperparameters.reg_covar", True, "reg_covar: must be a number (got a boolean)"),
        ("qualitative.hyperparameters.restarts", 10**12, "restarts: must be within 0 to 100"),
        ("qualitative.hyperparameters.alpha", 0, "alpha: must be a number within (0, 1e+06]"),
        ("qualitative.hyperparameters.relations", "XYZ", "relations: must be one of T, TD, TDR, TDRC"),
        ("qualitative.distance_boundaries", [0.5, 0.1], "distance_boundaries: must be ascending"),
        ("qualitative.counts.direction", [[[1]]], "qualitative.counts.direction: must have shape (5, 5, 5)"),
        ("qualitative.counts.distance.0.0.0", 1e300, "qualitative.counts.distance[0, 0, 0]"),
        ("classes", ["Mug"], "classes: must hold 2 to 100 classes (got 1)"),
        ("classes.1", "Keyboard", "classes: 'Keyboard' is named twice"),
    ],
)
def test_a_degenerate_context_model_is_refused_on_load(cli, tmp_path, model, field, value, message):
    name = _first_object_model(model)
    document = _set(model, field.format(c=name), value)
    (tmp_path / "m.json").write_text(json.dumps(document))
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    result = cli(
        "context", "label", tmp_path / "s.json", "-m", tmp_path / "m.json", "-o", tmp_path / "out.json"
    )
    line = one_error_line(result, "m.json: damaged context model")
    assert message.format(c=name) in line, line
    assert not (tmp_path / "out.json").exists()


def test_a_zero_weight_no_longer_relabels_everything_silently(cli, tmp_path, model):
    """A zero mixture weight made every posterior uniform and every object the first class, with exit 0."""
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    (tmp_path / "good.json").write_text(json.dumps(model))
    result = cli("context", "label", tmp_path / "s.json", "-m", tmp_path / "good.json")
    assert result.exit_code == 0
    posteriors = [o["posterior"] for o in json.loads(result.stdout)["objects"]]
    assert all(max(p.values()) > 0.5 for p in posteriors)  # not uniform
    bad = _set(model, "metric.background_object.weights", [0.0])
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    one_error_line(
        cli("context", "label", tmp_path / "s.json", "-m", tmp_path / "bad.json"), "weight must be > 0"
    )


# 10. Outputs: closed stdout and '-'


def test_qsr_with_a_closed_stdout_is_one_line(tmp_path):
    (tmp_path / "t.csv").write_text(CSV)
    result = run_cli("qsr", tmp_path / "t.csv", "-c", "rcc8")
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        "sceneman: error: <stdout>: cannot write the output (Bad file descriptor); redirect it or use -o FILE"
    ]


def test_label_and_import_with_a_closed_stdout_are_one_line(tmp_path, model):
    (tmp_path / "m.json").write_text(json.dumps(model))
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    for args in (["label", tmp_path / "s.json", "-m", tmp_path / "m.json"], ["import", KTH, "-o", "-", "-q"]):
        result = run_cli("context", *args)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("sceneman: error: <stdout>: cannot write the output")


def test_dash_output_of_qsr_and_label_is_standard_output(cli, tmp_path, model, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "t.csv").write_text(CSV)
    result = cli("qsr", "t.csv", "-c", "rcc8", "-o", "-")
    assert result.exit_code == 0 and json.loads(result.stdout.splitlines()[0])["relation"] == "dc"
    (tmp_path / "m.json").write_text(json.dumps(model))
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    result = cli("context", "label", "s.json", "-m", "m.json", "-o", "-")
    assert result.exit_code == 0 and json.loads(result.stdout)["objects"]
    assert not (tmp_path / "-").exists()


def test_dash_output_of_fit_and_experiment_is_refused(cli, tmp_path, desks, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for command in ("fit", "experiment"):
        one_error_line(cli("context", command, desks, "-o", "-"), "-: this output is written to a file")
    assert not (tmp_path / "-").exists()


# 11. The same pattern elsewhere


def test_label_caps_the_pair_scores_of_a_big_scene(cli, tmp_path, model, monkeypatch):
    from sceneman_cli.context import desks as desks_module

    monkeypatch.setattr(desks_module, "MAX_PAIR_SCORES", 100)
    (tmp_path / "m.json").write_text(json.dumps(model))
    (tmp_path / "s.json").write_text(json.dumps(detected_scene()))
    one_error_line(
        cli("context", "label", tmp_path / "s.json", "-m", tmp_path / "m.json"),
        "5 objects under 5 classes need 625 pair scores, more than the 100",
    )


def test_fit_caps_the_classes_and_pairs_of_a_dataset(cli, tmp_path, desks, monkeypatch):
    from sceneman_cli.context import experiment

    monkeypatch.setattr(experiment, "MAX_TRAINING_PAIRS", 50)
    one_error_line(
        cli("context", "fit", desks, "-o", tmp_path / "m.json"), "360 ordered object pairs, more than the 50"
    )
    monkeypatch.setattr(experiment, "MAX_CLASSES", 3)
    one_error_line(cli("context", "fit", desks, "-o", tmp_path / "m.json"), "5 classes, more than the 3")
    assert not (tmp_path / "m.json").exists()


def test_import_skips_an_object_with_an_overlong_name(cli, tmp_path):
    original = (KTH / "Anna_Table_131101_Mor_seg.xml").read_text()
    text = original.replace("<name>Mug_1</name>", f"<name>{'M' * 300}</name>", 1)
    assert text != original
    (tmp_path / "Anna_Table_131101_Mor_seg.xml").write_text(text)
    result = cli("context", "import", tmp_path, "-o", tmp_path / "o.jsonl")
    assert result.exit_code == 0 and "<name> of 300 characters (at most 200)" in result.stderr
    scene = json.loads((tmp_path / "o.jsonl").read_text())
    assert "Mug_1" not in {o["id"] for o in scene["objects"]}
    assert cli("validate", "-", input=json.dumps(scene)).exit_code == 0


def test_a_state_of_many_objects_formats_only_the_relations_it_has():
    """ra has 169 relations: a table of every (pair, relation) of 1,000 objects was 169 million strings. The
    lines built from the relations that occur are the ones the full table gives."""
    from sceneman_cli.context.traces import trace_from_csv
    from sceneman_cli.qsr import compute, get_calculus
    from sceneman_cli.qsr.output import tsv_pieces

    def tsv_text(results) -> str:
        return b"".join(tsv_pieces(results)).decode()

    n = 12
    header = ",".join(f"o{k},x{k},y{k},w{k},l{k}" for k in range(1, n + 1))
    row = ",".join(f"o{k},{k % 5},{k % 3},1,{k % 4}" for k in range(1, n + 1))
    one_state = compute(trace_from_csv(f"{header}\n{row}\n", "t"), get_calculus("ra"))  # 132 pairs x 169
    many = compute(trace_from_csv(f"{header}\n" + f"{row}\n" * 200, "t"), get_calculus("ra"))  # full table
    assert tsv_text([one_state]).splitlines()[1:] == tsv_text([many]).splitlines()[1 : 1 + n * (n - 1)]
    labels = one_state.labels()[0]
    expected = [
        f"1\to{a + 1} o{b + 1}\t{label}" for (a, b), label in zip(one_state.tuples, labels, strict=True)
    ]
    assert tsv_text([one_state]).splitlines()[1:] == expected


@pytest.mark.parametrize(
    ("name", "message"),
    [("a b", "'a b' must be at most 200 printable"), ("a\tb", "'a\\tb'"), ("x" * 201, "must be at most 200")],
)
def test_csv_object_names_that_would_forge_output_columns_are_refused(cli, name, message):
    text = f"o1,x1,y1,o2,x2,y2\n{name},0,0,b,1,1\n"
    one_error_line(cli("qsr", "-", "-c", "rcc8", "-f", "tsv", input=text), "line 2: object name", message)


@pytest.mark.parametrize(
    ("thresholds", "message"),
    [
        (",".join(f"l{k}={k}" for k in range(101)), "101 labels, at most 100"),
        ("ne\tar=5", "must be LABEL=DISTANCE, a printable label"),
        ("near=1e400", "must be LABEL=DISTANCE"),
    ],
)
def test_argd_thresholds_are_bounded(cli, thresholds, message):
    result = cli("qsr", "-", "-c", "argd", "--argd-thresholds", thresholds, input=CSV)
    one_error_line(result, "--argd-thresholds: ", message)


def test_outputs_never_replace_a_mesh_the_scene_was_measured_from(cli, tmp_path, mesh_file, model):
    scene = detected_scene()
    scene["objects"][0]["geometry"] = {"type": "mesh", "path": "meshes/cube.obj"}
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    (tmp_path / "m.json").write_text(json.dumps(model))
    before = mesh_file.read_bytes()
    link = tmp_path / "out.json"  # a JSON name, so that only the mesh check can refuse it
    link.symlink_to(mesh_file)
    for args in (
        ["qsr", path, "-c", "rcc8", "--into-scene", "-o", link],
        ["context", "label", path, "-m", tmp_path / "m.json", "-o", link],
        ["context", "fit", path, "-o", link],
    ):
        one_error_line(cli(*args), "out.json: is also an input")
    assert mesh_file.read_bytes() == before


def test_fit_names_the_relations_option(cli, tmp_path, desks):
    one_error_line(
        cli("context", "fit", desks, "-o", tmp_path / "m.json", "--relations", "XYZ"),
        "Invalid value for '--relations': 'XYZ' is not one of 'T', 'TD', 'TDR', 'TDRC'.",
    )
