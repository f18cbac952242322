"""Comparing computed documents across machines: numbers to a relative tolerance, everything else exactly.

Floating-point results differ in the last digits between CPUs (SIMD dispatch, BLAS kernels), so a test that
compares text made from floats passes on one machine and fails on the next. Parse both sides and compare
the parsed values with :func:`assert_same_numbers`.
"""

from __future__ import annotations

import math
from numbers import Real

RTOL = 1e-9
ATOL = 1e-15  # values that are zero up to rounding (e.g. a mean of symmetric data)


def _as_number(value):
    if isinstance(value, bool):
        return None
    if isinstance(value, Real):
        return float(value)
    if isinstance(value, str):  # PyYAML reads `1e-3` as a string
        try:
            return float(value)
        except ValueError:
            return None
    return None


def assert_same_numbers(actual, expected, rtol: float = RTOL, atol: float = ATOL, where: str = "") -> None:
    """``actual`` equals ``expected`` (nested dicts/lists of anything), numbers to ``rtol``/``atol``."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict), f"{where or '<root>'}: {actual!r} is not a mapping"
        assert list(actual) == list(expected), f"{where or '<root>'}: keys {list(actual)} != {list(expected)}"
        for key in expected:
            assert_same_numbers(actual[key], expected[key], rtol, atol, f"{where}.{key}")
        return
    if isinstance(expected, (list, tuple)):
        assert isinstance(actual, (list, tuple)), f"{where}: {actual!r} is not a list"
        assert len(actual) == len(expected), f"{where}: {len(actual)} items != {len(expected)}"
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_same_numbers(a, e, rtol, atol, f"{where}[{i}]")
        return
    if isinstance(actual, bool) or isinstance(expected, bool):
        assert actual is expected, f"{where}: {actual!r} != {expected!r}"
        return
    if actual == expected:
        return
    a, e = _as_number(actual), _as_number(expected)
    assert a is not None and e is not None, f"{where}: {actual!r} != {expected!r}"
    close = math.isclose(a, e, rel_tol=rtol, abs_tol=atol)
    assert close, f"{where}: {actual!r} != {expected!r} (rtol {rtol})"


def assert_same_json_lines(actual: str, expected: str, **tolerance) -> None:
    """Two JSON Lines texts: the same records in the same order, numbers to a tolerance."""
    import json

    a, e = actual.splitlines(), expected.splitlines()
    assert len(a) == len(e), f"{len(a)} lines != {len(e)}"
    for number, (line_a, line_e) in enumerate(zip(a, e, strict=True), start=1):
        assert_same_numbers(json.loads(line_a), json.loads(line_e), where=f"line {number}", **tolerance)


def assert_same_csv(actual: str, expected: str, **tolerance) -> None:
    """Two CSV texts: the same header and rows, numeric cells to a tolerance."""
    import csv
    import io

    rows_a, rows_e = list(csv.reader(io.StringIO(actual))), list(csv.reader(io.StringIO(expected)))
    assert_same_numbers(rows_a, rows_e, **tolerance)
