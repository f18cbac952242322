"""`sceneman qsr`'s fast paths give what the plain ones give: the CSV reader's check of plain rows the csv
module's row-by-row reading (the same trace, or the same error), on awkward traces and across chunks; its
decimal cells read in numpy what float() reads; the writer, a piece at a time, the bytes of the csv and
json modules writing a row per relation."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from sceneman_cli.context import traces
from sceneman_cli.errors import InputError
from sceneman_cli.qsr import Trace, compute, get_calculus, output

HEADER = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2\n"
AWKWARD = [
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1.5,-2,0,4e0,b,5,6,.5,8.\n",
    HEADER + "tasse_ß,1,2,3,4,杯,5,6,7,8\ntasse_ß,2,2,3,4,杯,5,6,7,8\n",  # names of several bytes
    HEADER + "a,1,2,3,4,b,5,6,7,8\n a ,1,2,3,4,b ,5,6,7,8\n",  # the same names with spaces around
    HEADER + "a,1,2,3,4,b,5,6,7,8\r\na,1,2,3,4,b,5,6,7,8\r\n",  # CRLF
    HEADER + '"a",1,2,3,4,b,5,6,7,8\na,1,2,3,4,"b",5,6,7,8\n',  # quoted cells
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4,c,5,6,7,8\n",  # an object renamed
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4,bb,5,6,7,8\n",  # a name of another length
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4,b,5,6,7\n",  # a field missing
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4,b,5,6,7,8,9\n",  # a field too many
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4\nb,5,6,7,8\n",  # a state over two lines
    HEADER + "a,1_0,2,3,4,b,5,6,7,8\na, 1.5 ,2,3,4,b,5,6,7,8\n",  # cells numpy refuses and float() reads
    HEADER + "a,1,2,3,4,b,5,nan,7,8\n",
    HEADER + "a,1,2,3,4,b,5,6,-7,8\n",
    HEADER + "a,1,2,3,4,a,5,6,7,8\n",  # names not distinct
    HEADER + ",1,2,3,4,b,5,6,7,8\n,1,2,3,4,b,5,6,7,8\n",  # a name empty
    HEADER + "a b,1,2,3,4,b,5,6,7,8\n",
    HEADER + "a,1,2,3,4,b,5,6,7,8\n\n  \na,1,2,3,4,b,5,6,7,8\n",  # blank lines
    HEADER + "a,1,2,3,4,b,5,6,7,8\na,1,2,3,4,b,5,6,7,8\x00\n",
]


def outcome(text: str):
    try:
        trace = traces.trace_from_csv(text, "x")
    except InputError as exc:
        return "error", exc.problems
    arrays = [trace.x, trace.y, trace.xsize, trace.ysize]
    return "trace", trace.names, [a.tolist() for a in arrays], [np.signbit(a).tolist() for a in arrays]


def row_by_row(text: str, monkeypatch) -> tuple:
    with monkeypatch.context() as patch:
        patch.setattr(traces, "_plain_cells", lambda texts, columns, width: None)
        return outcome(text)


@pytest.mark.parametrize("text", AWKWARD)
def test_plain_rows_are_read_as_the_csv_module_reads_them(text, monkeypatch):
    assert outcome(text) == row_by_row(text, monkeypatch)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEADER + "a,1,2,3,4,b,5,6,7,8\n\n  \na,1,2,3,4,b,5,6,7\n", "x: line 5: 9 fields, the header has 10"),
        (
            HEADER + "\n\na,1,2,3,4,b,5,6,7,8\n\na,1,2,3,4,b,5,6,7,x\n",
            "x: line 6: l2 must be a finite number",
        ),
        (HEADER + "a,1,2,3,4,b,5,6,7,8\n\na,1,2,-3,4,b,5,6,7,8\n", "x: line 4: w1 must be >= 0 (got -3)"),
    ],
)
def test_errors_name_the_line_of_the_file_past_blank_lines(text, message):
    assert outcome(text)[0] == "error" and outcome(text)[1][0].startswith(message)


def test_chunks_of_plain_and_quoted_rows(monkeypatch):
    """Rows are read a chunk at a time; a chunk of plain rows after one with quotes (or before) reads the
    same, and an object renamed in a later chunk is refused there (it was once taken for the chunk's own)."""
    monkeypatch.setattr(traces, "_ROW_CHUNK", 2)
    rows = ["a,1,2,3,4,b,5,6,7,8", '"a",2,2,3,4,b,5,6,7,8', "a,3,2,3,4,b,5,6,7,8", " a,4,2,3,4,b,5,6,7,8"]
    text = HEADER + "\n".join(rows * 2) + "\n"
    assert outcome(text) == row_by_row(text, monkeypatch)
    assert outcome(text)[2][0] == [[x, 5.0] for x in (1.0, 2.0, 3.0, 4.0) * 2]
    renamed = HEADER + "\n".join([rows[0], rows[0], "c,1,2,3,4,d,5,6,7,8", "c,1,2,3,4,d,5,6,7,8"]) + "\n"
    assert (
        outcome(renamed)
        == row_by_row(renamed, monkeypatch)
        == (
            "error",
            ["x: line 4: lacks object 'a'; every state must hold the same objects"],
        )
    )


def cells_of(strings: list[str]):
    """``strings`` as the cells of one row: the bytes, and each cell's start and end."""
    lengths = np.array([len(text.encode()) for text in strings])
    starts = np.concatenate(([0], np.cumsum(lengths + 1)[:-1]))
    data = np.frombuffer(",".join(strings).encode(), dtype=np.uint8)
    return data, starts[None, :], (starts + lengths)[None, :]


def test_decimal_cells_are_read_as_float_reads_them():
    rng = np.random.default_rng(7)
    decimals = ["0", "-0", "-0.0", "00012", "5.", ".5", "-.5", "123456789012345", "0.00000000000001",
                "999999999999999", "-99999999999.9999", "43.0", "1.1", "0.3", "2.675"]  # fmt: skip
    for _ in range(3000):
        whole, fraction = rng.integers(0, 16, 2)
        if whole + fraction == 0 or whole + fraction > 15:
            continue
        text = "".join(rng.choice(list("0123456789"), whole)) + "." * bool(fraction)
        text += "".join(rng.choice(list("0123456789"), fraction))
        decimals.append(("-" if rng.random() < 0.3 else "") + text)
    values = traces._decimal_values(*cells_of(decimals))
    expected = np.array([float(text) for text in decimals])
    assert values is not None and values.shape == (1, len(decimals))
    assert values[0].tobytes() == expected.tobytes()  # bit for bit, the sign of zero too


@pytest.mark.parametrize(
    "cell",
    ["", "-", ".", "-.", "1.2.3", "1e5", "+1", " 1", "1 ", "--1", "1-", "٣", "0x1", "inf", "nan", "1_0",
     "1234567890123456", "0.000000000000001", "½", "1,5"],
)  # fmt: skip
def test_other_cells_are_left_to_the_general_reader(cell):
    assert traces._decimal_values(*cells_of([cell])) is None
    assert traces._decimal_values(*cells_of(["1.5", cell, "2"])) is None
    assert traces._decimal_values(*cells_of(["1.5", cell])) is None


AWKWARD_NAMES = "o1,x1,y1,w1,l1,o2,x2,y2,w2,l2,o3,x3,y3,w3,l3\n" + "".join(
    f'"cup,blue",{t},2,3,4,tasse_ß,{t % 3},5.5,1,1,"a""b",3,{-t},2,2\n' for t in range(9)
)


def csv_module_rows(results, with_calculus: bool) -> str:
    """The TSV the plain way: the csv module writing one row per relation that exists."""
    out = io.StringIO()
    writer = csv.writer(out, delimiter="\t", lineterminator="\n", quoting=csv.QUOTE_NONE, quotechar=None)
    writer.writerow(
        ["t", "objects", "calculus", "relation"] if with_calculus else ["t", "objects", "relation"]
    )
    for t in range(results[0].codes.shape[0]):
        for result in results:
            labels = result.labels()[t]
            for k, names in enumerate(result.tuple_names()):
                if result.valid is None or result.valid[t, k]:
                    cells = [t + 1, " ".join(names), result.calculus, labels[k]]
                    writer.writerow(cells if with_calculus else cells[:2] + cells[3:])
    return out.getvalue()


def json_module_lines(results) -> str:
    lines = []
    for t in range(results[0].codes.shape[0]):
        for result in results:
            labels = result.labels()[t]
            for k, names in enumerate(result.tuple_names()):
                if result.valid is None or result.valid[t, k]:
                    record = {
                        "t": t + 1,
                        "objects": list(names),
                        "calculus": result.calculus,
                        "relation": labels[k],
                    }
                    lines.append(json.dumps(record) + "\n")
    return "".join(lines)


def with_absences(trace: Trace) -> Trace:
    present = np.ones(trace.x.shape, dtype=bool)
    present[1, 0] = present[4, 1] = present[4, 2] = False
    present[7] = False  # a step with no object at all
    return Trace(trace.names, trace.x, trace.y, None, trace.xsize, trace.ysize, present)


@pytest.mark.parametrize("lines_per_piece", [7, 20_000])
@pytest.mark.parametrize("calculi", [["rcc8"], ["tpcc", "rcc8", "cardir", "ra", "argd"]])
@pytest.mark.parametrize("absences", [False, True])
def test_the_writer_gives_the_bytes_of_the_csv_and_json_modules(
    monkeypatch, lines_per_piece, calculi, absences
):
    monkeypatch.setattr(output, "_LINES_PER_PIECE", lines_per_piece)  # pieces that end mid-step too
    trace = traces.trace_from_csv(AWKWARD_NAMES, "x")
    assert trace.names == ("cup,blue", "tasse_ß", 'a"b')
    trace = with_absences(trace) if absences else trace
    params = {"argd": {"thresholds": {"near": 2.0, "far": 5.0}}}
    results = [compute(trace, get_calculus(name, **params.get(name, {}))) for name in calculi]
    tsv = b"".join(output.tsv_pieces(results))
    assert tsv == csv_module_rows(results, len(calculi) > 1).encode()
    assert b"".join(output.jsonl_pieces(results)) == json_module_lines(results).encode()
