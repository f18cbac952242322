import json
import math

import numpy as np
import pytest

from sceneman_cli.concepts.schema import step_json_schema_text
from sceneman_cli.concepts.steps import Step, depth_weight, read_steps, to_arrays
from sceneman_cli.errors import InputError

from .conftest import REPO


def write_lines(path, records) -> str:
    path.write_text("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in records))
    return str(path)


def test_schema_file_matches_the_models():
    assert (REPO / "schemas" / "steps.schema.json").read_text() == step_json_schema_text()


def test_depth_weight_is_eq_11():
    assert depth_weight(0.0) == 1.0
    assert depth_weight(2.0) == pytest.approx(math.exp(-0.7 * 2.0 / 2.0))
    assert depth_weight(4.0) == 0.0 and depth_weight(7.5) == 0.0
    assert depth_weight(None) == 1.0
    assert depth_weight(1.0, horizon=2.0, damping=1.0) == pytest.approx(math.exp(-1.0))


def test_every_object_form_becomes_fractional_counts(tmp_path):
    steps = [
        Step(t=0, x=0, y=0, theta=0.5, objects={"cup": 0.25, "bowl": 0.75}),
        Step(t=1, x=1, y=0, sin=1.0, cos=0.0, objects=["cup", "cup", "sink"]),
        Step(t=2, x=2, y=0, objects=[{"label": "cup", "depth": 2.0}, {"label": "tv", "depth": 5.0}]),
        Step(t=3, x=3, y=0, objects=None, words=["The front of  SINK"]),
    ]
    data = to_arrays(steps)
    dense = data.objects.toarray()
    cup, bowl, sink = data.labels.index("cup"), data.labels.index("bowl"), data.labels.index("sink")
    assert dense[0, cup] == 0.25 and dense[0, bowl] == 0.75
    assert dense[1, cup] == 2 and dense[1, sink] == 1
    assert dense[2, cup] == pytest.approx(math.exp(-0.7)) and dense[2].sum() == pytest.approx(math.exp(-0.7))
    assert dense[3].sum() == 0
    assert data.has_heading.tolist() == [True, True, False, False]
    assert data.position[0, 2:] == pytest.approx([math.sin(0.5), math.cos(0.5)])
    assert data.phrases == [None, None, None, "the front of sink"]
    assert data.words.sum() == 4
    plain = to_arrays(steps, depth_weighting=False).objects.toarray()
    assert plain[2].sum() == 2  # every detection counts 1 without the weighting


def test_fixed_vocabulary_ignores_and_counts_unknown_labels():
    steps = [Step(t=0, x=0, y=0, objects=["cup", "zebra"], words=["near the moon"])]
    data = to_arrays(steps, labels=["cup"], vocabulary=["the"])
    assert data.objects.toarray().tolist() == [[1.0]]
    assert data.ignored == {"object zebra": 1, "word near": 1, "word moon": 1}


def test_reader_names_line_and_field(tmp_path):
    good = {"t": 0, "x": 0.0, "y": 1.0, "theta": None, "objects": ["cup"], "words": None, "extra": 1}
    path = write_lines(tmp_path / "s.jsonl", [good, "", {**good, "t": 1, "x": "NaN"}])
    with pytest.raises(InputError) as err:
        read_steps(path)
    assert "s.jsonl:3: x: must be a number (got 'NaN')" in err.value.problems[0]  # strings are not numbers
    nan = tmp_path / "nan.jsonl"
    nan.write_text('{"t": 0, "x": NaN, "y": 0}\n')
    with pytest.raises(InputError, match=r"nan.jsonl:1: x: must be a finite number"):
        read_steps(nan)
    cases = {
        "dup": ([good, good], "t: 0 repeats line 1"),
        "half": ([{**good, "sin": 1.0}], "sin and cos go together"),
        "norm": ([{**good, "sin": 0.5, "cos": 0.5}], "sin^2 + cos^2 must be 1"),
        "list": (["[1, 2]"], "a step is a JSON object"),
        "weight": ([{**good, "objects": {"cup": -1}}], "must be >= 0"),
        "missing": ([{"t": 0, "x": 1}], "y: is required"),
        "string": ([{**good, "y": "1"}], "y: must be a number (got '1')"),
        "string weight": ([{**good, "objects": {"cup": "0.5"}}], "objects.weights.cup: must be a number"),
    }
    for name, (records, message) in cases.items():
        with pytest.raises(InputError) as err:
            read_steps(write_lines(tmp_path / f"{name}.jsonl", records))
        assert message in " ".join(err.value.problems), name
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n\n")
    with pytest.raises(InputError, match="no steps"):
        read_steps(empty)
    assert len(read_steps(write_lines(tmp_path / "ok.jsonl", [good]))) == 1


def test_positions_are_float_arrays():
    data = to_arrays([Step(t=5, x=1.5, y=-2, theta=np.pi)])
    assert data.position.dtype == float and data.t.tolist() == [5]
