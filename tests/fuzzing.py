"""What the property-based fuzz tests (``tests/test_fuzz*.py``) share: hostile values, mutation of valid
documents, the exit-status contract, and the count of inputs tried per family (printed in pytest's summary).

Every input, however broken, must give exit status 0, 1 or 2 with no traceback and no "internal error".
The inputs are valid files with one to three fields replaced by hostile values (huge, non-finite or
negative numbers, wrong types, control characters, empty or very long strings), so that they get past
JSON/YAML parsing and reach the validation and the algorithms. ``make fuzz`` runs a 20 times larger campaign.
"""

from __future__ import annotations

import json
import os
from collections import Counter

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

TRIED: Counter = Counter()
# CI tries a fixed set (derandomized, about 20 inputs a family); `make fuzz` multiplies the counts by
# SCENEMAN_FUZZ_SCALE and draws new inputs each run.
SCALE = int(os.environ.get("SCENEMAN_FUZZ_SCALE", "1"))
FAST = settings(
    max_examples=20 * SCALE, deadline=None, suppress_health_check=list(HealthCheck), database=None,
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


def summary() -> str | None:
    """``fuzz: N inputs (family n, ...)``, or None when no fuzz test ran."""
    if not TRIED:
        return None
    total = sum(TRIED.values())
    return f"fuzz: {total} inputs ({', '.join(f'{k} {v}' for k, v in sorted(TRIED.items()))})"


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


def write(tmp_path_factory, name: str, text: str):
    path = tmp_path_factory.mktemp("fuzz") / name
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    return path
