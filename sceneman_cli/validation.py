"""Turn pydantic validation errors into one line per problem: ``file: objects[3].geometry.size[2]: ...``;
and read a number from text the same way wherever text files or options hold numbers."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

from pydantic import ValidationError

from sceneman_cli.errors import InputError

# Segments that pydantic adds for discriminated unions (the tag) and that users never wrote.
_UNION_TAGS = {"box", "cylinder", "mesh"}


def format_location(loc: Sequence[Any]) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _UNION_TAGS and i > 0 and loc[i - 1] == "geometry":
            continue
        else:
            out += f".{part}" if out else str(part)
    return out or "(top level)"


def _shown(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def describe_error(err: dict[str, Any]) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    if kind == "greater_than":
        return f"must be > {_shown(ctx['gt'])} (got {_shown(got)})"
    if kind == "greater_than_equal":
        return f"must be >= {_shown(ctx['ge'])} (got {_shown(got)})"
    if kind == "missing":
        return "is required"
    if kind == "extra_forbidden":
        return f"unknown field (got {_shown(got)})"
    if kind in ("too_short", "too_long"):
        expected = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        actual = ctx.get("actual_length")
        return f"must have {'at least' if kind == 'too_short' else 'at most'} {expected} items (got {actual})"
    if kind == "finite_number":
        return f"must be a finite number (got {_shown(got)})"
    if kind in ("float_type", "float_parsing", "int_type", "int_parsing"):
        return f"must be a number (got {_shown(got)})"
    if kind == "union_tag_invalid":
        return f"type must be one of {ctx.get('expected_tags')} (got {_shown(ctx.get('tag'))})"
    if kind == "union_tag_not_found":
        return "needs a 'type' field"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind == "literal_error":
        return f"must be {ctx.get('expected')} (got {_shown(got)})"
    return f"{err['msg'][0].lower()}{err['msg'][1:]} (got {_shown(got)})"


def problems_from(exc: ValidationError, source: str, prefix: Iterable[Any] = ()) -> list[str]:
    prefix = list(prefix)
    return [
        f"{source}: {format_location(prefix + list(err['loc']))}: {describe_error(err)}"
        for err in exc.errors()
    ]


def raise_for(exc: ValidationError, source: str, prefix: Iterable[Any] = ()) -> None:
    raise InputError(*problems_from(exc, source, prefix)) from None


def finite_number(text: str, where: str, hint: str = "") -> float:
    """``text`` as a finite float, as Python's float() reads it (``1e-3``, `` 2 ``, ``1_0``); anything else
    is an InputError naming ``where`` and the text: ``where: 'x' is not a number`` (then ``hint``, e.g.
    " (expected e.g. 0,25,50)") or ``where: 'inf' is not a finite number``."""
    shown = text.strip()[:30]
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{where}: {shown!r} is not a number{hint}") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: {shown!r} is not a finite number")
    return value
