"""Reading and writing files: the pretty scene JSON, one way to give an answer, outputs without a
standard-output form."""

import json

import pytest

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import check_output_path, emit, pretty_json

from .conftest import REPO


def test_pretty_json_keeps_number_lists_on_one_line_and_strings_as_they_are():
    data = {"name": "[1,2]", "note": "a [0.5,  1] b", "position": [0.0, -0.6, 1e-05], "nested": [[1, 2], [3]]}
    text = pretty_json(data)
    assert json.loads(text) == data
    assert '"name": "[1,2]"' in text and '"note": "a [0.5,  1] b"' in text
    assert '"position": [0.0, -0.6, 1e-05]' in text and "    [1, 2],\n" in text


def test_pretty_json_writes_the_shipped_scenes_as_they_are():
    for path in sorted((REPO / "datasets" / "scenes").glob("*.json")):
        assert pretty_json(json.loads(path.read_text())) == path.read_text(), path.name


def test_dash_is_refused_for_an_output_with_no_stdout_form(tmp_path):
    check_output_path("-")  # an output that can be standard output
    with pytest.raises(InputError, match="not to standard output"):
        check_output_path("-", stdout=False)
    assert not (tmp_path / "-").exists()


@pytest.mark.parametrize(
    ("command", "wrong"),
    [
        (["fit", REPO / "examples" / "demos.jsonl"], "model.json"),
        (["calibrate", REPO / "examples/capture/calib/view_0.jpg", "--board", "chessboard:9x6:0.025"],
         "cam.json"),
    ],
)  # fmt: skip
def test_an_output_named_for_another_format_is_refused(cli, tmp_path, command, wrong):
    result = cli(*command, "-o", tmp_path / wrong)
    assert result.exit_code == 2 and "give a file name ending in .yaml or .yml" in result.stderr
    assert not (tmp_path / wrong).exists()


def test_a_gzip_file_of_several_members_is_read_whole_and_a_truncated_one_is_refused(tmp_path):
    import gzip

    from sceneman_cli.fileio import read_gzip_text

    joined = tmp_path / "trace.jsonl.gz"
    joined.write_bytes(gzip.compress(b'{"state": 1}\n') + gzip.compress(b'{"state": 2}\n'))
    assert read_gzip_text(joined) == '{"state": 1}\n{"state": 2}\n'
    cut = tmp_path / "cut.gz"
    cut.write_bytes(gzip.compress(b"x" * 1000)[:-6])
    with pytest.raises(InputError, match="truncated"):
        read_gzip_text(cut)


def test_outputs_that_are_files_refuse_dash(cli, tmp_path):
    view = REPO / "examples/capture/calib/view_0.jpg"
    result = cli("calibrate", view, "--board", "chessboard:9x6:0.025", "-o", "-")
    assert result.exit_code == 2 and "not to standard output" in result.stderr
    pair = [REPO / "examples" / "before.json", REPO / "examples" / "after.json"]
    result = cli("ingest", *pair, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "-o", "-")
    assert result.exit_code == 2 and "not to standard output" in result.stderr


def test_a_photo_too_small_for_any_board_is_a_view_without_it(cli, tmp_path):
    import numpy as np

    from sceneman_cli.capture import opencv

    tiny = tmp_path / "tiny.png"
    opencv().imwrite(str(tiny), np.full((8, 8), 128, np.uint8))
    result = cli("calibrate", tiny, "--board", "chessboard:9x6:0.025", "-o", tmp_path / "cam.yaml")
    assert (
        result.exit_code == 2 and "found in 0 of 1" in result.stderr and "internal error" not in result.stderr
    )


@pytest.mark.parametrize(("text", "value"), [("1e-3", 1e-3), (" 2 ", 2.0), ("1_0", 10.0), ("-0", 0.0)])
def test_finite_number_reads_what_float_reads(text, value):
    from sceneman_cli.validation import finite_number

    assert finite_number(text, "f:1") == value


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x", "f:1: 'x' is not a number (try 1.5)"),
        ("", "f:1: '' is not a number (try 1.5)"),
        (" nan", "f:1: 'nan' is not a finite number"),
        ("1e400", "f:1: '1e400' is not a finite number"),
        ("-inf", "f:1: '-inf' is not a finite number"),
    ],
)
def test_finite_number_names_where_and_what(text, message):
    from sceneman_cli.validation import finite_number

    with pytest.raises(InputError) as error:
        finite_number(text, "f:1", " (try 1.5)")
    assert error.value.problems == [message]


def test_emit_gives_each_json_style_to_stdout_or_atomically_to_a_file(tmp_path, capsys):
    records = [{"a": 1}, {"b": [0.5, 2]}]
    emit(records, "jsonl")
    assert [json.loads(line) for line in capsys.readouterr().out.splitlines()] == records
    emit({"a": [1, 2]}, "line", "-")
    assert capsys.readouterr().out == '{"a": [1, 2]}\n'
    emit({"position": [0.0, 1.0]}, "scene", tmp_path / "s.json")
    assert (tmp_path / "s.json").read_text() == '{\n  "position": [0.0, 1.0]\n}\n'
    emit("t\tx\n", dest=tmp_path / "r.tsv")
    assert (tmp_path / "r.tsv").read_text() == "t\tx\n" and capsys.readouterr().out == ""


def test_emit_refuses_a_number_json_cannot_hold_and_leaves_the_file_as_it_was(tmp_path):
    path = tmp_path / "answer.json"
    path.write_text("{}\n")
    for style in ("json", "line", "jsonl", "scene"):
        data = [{"x": float("nan")}] if style == "jsonl" else {"x": float("inf")}
        with pytest.raises(InputError, match="NaN or infinity"):
            emit(data, style, path)
    assert path.read_text() == "{}\n"
