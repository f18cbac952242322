"""Every one of QSRlib 0.4.1's 720,000 conformance rows, reproduced through `sceneman qsr --format tsv`."""

from __future__ import annotations

import gzip
from pathlib import Path

import pytest

CONFORMANCE = Path(__file__).resolve().parents[1] / ".." / "shared" / "conformance" / "qsrlib"
CASES = sorted(p.name.split(".")[0] for p in CONFORMANCE.glob("data*_*.tsv.gz"))
THRESHOLDS = "close=10,near=20,far=30,veryfar=40"

pytestmark = pytest.mark.skipif(not CASES, reason="../shared/conformance/qsrlib is not beside the repository")


def test_all_twelve_files_are_present():
    assert len(CASES) == 12


@pytest.mark.parametrize("case", CASES)
def test_cli_reproduces_every_row(cli, case):
    data, calculus = case.split("_")
    extra = ["--argd-thresholds", THRESHOLDS] if calculus == "argd" else []
    result = cli("qsr", CONFORMANCE / f"{data}.csv.gz", "-c", calculus, "--format", "tsv", *extra)
    assert result.exit_code == 0, result.stderr
    expected = gzip.decompress((CONFORMANCE / f"{case}.tsv.gz").read_bytes()).decode()
    got, want = result.stdout.splitlines(), expected.splitlines()
    assert len(got) == len(want) == 60001
    mismatches = [(g, w) for g, w in zip(got, want, strict=True) if g != w]
    assert not mismatches, f"{len(mismatches)} rows differ, first: {mismatches[:3]}"
    assert result.stdout == expected  # byte-compatible, final newline included
