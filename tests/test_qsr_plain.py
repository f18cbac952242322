"""`sceneman qsr` read without typer (`sceneman_cli/cli/qsr_plain.py`): a command line it accepts gives
the parameters typer gives, and the run the same files, messages and exit statuses; any other goes to
typer."""

from __future__ import annotations

import inspect
import itertools

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from sceneman_cli.cli import app, qsr_plain

from .conftest import REPO

COMMAND = typer.main.get_command(app)
TRACE = str(REPO / "examples" / "trace.csv")
SCENE = str(REPO / "examples" / "scene.json")
PLAIN = [
    ["-c", "tpcc"], ["--calculus", "rcc8"], ["--calculus=cardir"], ["-c", "argd"], ["-c", "ra"],
    ["-c", "rcc9"], ["-f", "tsv"], ["--format", "jsonl"], ["--format=tsv"],
    ["--argd-thresholds", "close=1,far=9"], ["--argd-thresholds=a=1"], ["--missing", "skip"],
    ["--missing=carry"], ["--into-scene"], ["--max-relations", "5"], ["--max-relations=0"],
    ["-o", "out.tsv"], ["-o", "-"], ["--output=x.jsonl"],
]  # fmt: skip
ODD = [
    ["--format", "TSV"], ["-f", "xml"], ["--missing", "Skip"], ["--into-scene=1"], ["--max-relations", "007"],
    ["--max-relations", "1_000"], ["--max-relations", "-3"], ["--max-relations", " 7"], ["-o", "-x"],
    ["-o", ""], ["-h"], ["--help"], ["--"], ["-ctpcc"], ["-c"], ["--bogus"], ["-c", "--format"], ["-c="],
    ["-"],
]  # fmt: skip
BENCHMARK = [TRACE, "-c", "tpcc", "-c", "rcc8", "-c", "cardir", "--format", "tsv", "-o", "out.tsv"]
SOURCES = [[TRACE], [TRACE], ["-"], ["a b.csv"], [""], [], [TRACE, SCENE]]


def command_lines(count: int):
    rng = np.random.default_rng(3)
    for _ in range(count):
        picked = [PLAIN[k] for k in rng.choice(len(PLAIN), rng.integers(1, 6))]
        if rng.random() < 0.3:
            picked.insert(rng.integers(len(picked) + 1), ODD[rng.integers(len(ODD))])
        source = SOURCES[rng.integers(len(SOURCES))]
        where = rng.integers(len(picked) + 1)
        yield list(itertools.chain(*picked[:where], source, *picked[where:]))
    yield BENCHMARK


def typer_parameters(args: list[str], monkeypatch) -> tuple[int, dict | None]:
    """The exit status and the parameters typer's command passes on (None if it stops before)."""
    seen, signature = {}, inspect.signature(qsr_plain.qsr)

    def record(*values):
        seen.update(signature.bind(*values).arguments)

    with monkeypatch.context() as patch:
        patch.setattr(qsr_plain, "qsr", record)
        try:
            status = COMMAND.main(["qsr", *args], prog_name="sceneman", standalone_mode=False) or 0
        except SystemExit as exc:  # a usage error, reported as one line
            status = exc.code
    return status, seen or None


def test_an_accepted_command_line_gives_the_parameters_typer_gives(monkeypatch):
    accepted = 0
    for args in command_lines(600):
        plain = qsr_plain.plain_arguments(args)
        if plain is not None:
            accepted += 1
            assert typer_parameters(args, monkeypatch) == (0, plain), args
    assert accepted > 100 and qsr_plain.plain_arguments(BENCHMARK) is not None


@pytest.mark.parametrize(
    "args",
    [
        [TRACE, "-c", "rcc8", "-c", "tpcc", "--format", "tsv", "-o", "{tmp}/out.tsv"],
        [SCENE, "-c", "cardir", "--into-scene", "-o", "{tmp}/scene.json"],
        [TRACE, "--calculus=argd", "--argd-thresholds", "near=5,far=20", "-o", "{tmp}/out.jsonl"],
        ["{tmp}/missing.csv", "-c", "rcc8"],
        [TRACE, "-c", "rcc9"],
        [TRACE, "-c", "rcc8", "--max-relations", "0"],
        [TRACE, "-c", "rcc8", "--max-relations", "3"],
        [TRACE, "-c", "rcc8", "--into-scene", "-o", "{tmp}/x.json"],
        [TRACE, "-c", "rcc8", "-o", "{tmp}/out.txt"],
        [TRACE, "-c", "argd", "--argd-thresholds", "near=x"],
    ],
)
def test_a_plain_run_writes_and_reports_what_the_typer_command_does(args, tmp_path, capfd):
    runs = {}
    for way in ("plain", "typer"):
        folder = tmp_path / way
        folder.mkdir()
        line = [a.replace("{tmp}", str(folder)) for a in args]
        if way == "plain":
            status = qsr_plain.run_plain_command_line(line)
            stderr = capfd.readouterr().err
        else:
            result = CliRunner().invoke(app, ["qsr", *line])
            status, stderr = result.exit_code, result.stderr
        files = {p.name: p.read_bytes() for p in folder.iterdir()}
        runs[way] = status, stderr.replace(str(folder), "{tmp}"), files
    assert runs["plain"] == runs["typer"]
    assert runs["plain"][0] != 0 or runs["plain"][2]
