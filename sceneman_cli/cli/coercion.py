"""Command-line values converted without pydantic where the conversion is plain.

typer converts every value through a pydantic ``TypeAdapter``: importing pydantic and building the adapters
costs about 0.1 s at each start, more than the work of a short command (``sceneman qsr`` on a 20,000-state
trace). A string, a decimal integer or number within its bounds, a choice, a path and lists of these come
out of the adapter as the value itself, its ``int``/``float``, or what typer's own choice and path helpers
return: those are computed here directly. Any other value, and every value refused, goes through typer's
adapter, so that unusual spellings (``1_000``, ``" 5 "``) and error messages are exactly typer's.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any, get_args, get_origin

from typer._coercion import RuntimeParam, TypeDescriptor, build_runtime_param
from typer._param_types import coerce_cli_choice, coerce_cli_path, lenient_issubclass, routes_to_path

_INTEGER = re.compile(r"-?(0|[1-9][0-9]{0,17})")
_NUMBER = re.compile(r"-?([0-9]{1,20}(\.[0-9]{0,20})?|\.[0-9]{1,20})([eE][-+]?[0-9]{1,3})?")
_EXACT_FLOAT_INT = 2**53  # ints up to this are converted to float exactly
_UNSURE = object()  # not a plain value: typer's adapter decides


@dataclass(frozen=True)
class PlainRuntimeParam(RuntimeParam):
    """A parameter's conversion: plain values directly, anything else through typer's adapter."""

    descriptor: TypeDescriptor

    def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
        try:
            plain = _plain_value(self.descriptor, value, param, ctx)
        except Exception:  # typer's adapter raises its own error for this value, worded as typer words it
            plain = _UNSURE
        if plain is _UNSURE:
            return build_runtime_param(self.descriptor)._coerce_value(value, param=param, ctx=ctx)
        return plain


def use_plain_coercion(command: Any, ctx: Any) -> None:
    """Give every parameter of ``command`` and of its subcommands the plain conversion, their ``--help``
    too (made here from ``ctx``'s help option names, which every subcommand's context inherits)."""
    for sub in getattr(command, "commands", {}).values():
        use_plain_coercion(sub, ctx)
    for param in command.get_params(ctx):
        descriptor = getattr(param, "type_descriptor", None)
        if descriptor is not None and getattr(param, "_runtime_param", _UNSURE) is None:
            param._runtime_param = PlainRuntimeParam(
                parameter_info=descriptor.parameter_info,
                annotation=descriptor.annotation,
                descriptor=descriptor,
            )


def _plain_value(descriptor: TypeDescriptor, value: Any, param: Any, ctx: Any) -> Any:
    annotation, info = descriptor.annotation, descriptor.parameter_info
    if info.parser is not None or descriptor.is_file:
        return _UNSURE
    if get_origin(annotation) is list:
        if not isinstance(value, list | tuple):
            return _UNSURE
        items = [_plain_leaf(get_args(annotation)[0], info, item, param, ctx) for item in value]
        return _UNSURE if any(item is _UNSURE for item in items) else items
    if get_origin(annotation) is not None:
        return _UNSURE
    return _plain_leaf(annotation, info, value, param, ctx)


def _plain_leaf(annotation: Any, info: Any, value: Any, param: Any, ctx: Any) -> Any:
    """One value, in the order typer's adapters are chosen (``typer._adapters.build_leaf_adapter``)."""
    if lenient_issubclass(annotation, Enum):
        return coerce_cli_choice(value, choices=list(annotation), case_sensitive=info.case_sensitive, ctx=ctx)
    if annotation is int or annotation is float:
        return _plain_number(annotation, info, value)
    if annotation is str or annotation is bool:
        return value if type(value) is annotation else _UNSURE
    if routes_to_path(annotation, info):
        path_type = info.path_type or annotation
        if not lenient_issubclass(path_type, Path) or type(value) is not str:
            return _UNSURE
        return coerce_cli_path(path_type(value), info, path_type=path_type, param=param, ctx=ctx)
    return _UNSURE


def _plain_number(annotation: type, info: Any, value: Any) -> Any:
    if info.clamp:
        return _UNSURE
    if type(value) is str:
        pattern = _INTEGER if annotation is int else _NUMBER
        number = annotation(value) if pattern.fullmatch(value) else _UNSURE
    elif type(value) is annotation or (type(value) is int and abs(value) <= _EXACT_FLOAT_INT):
        number = annotation(value)
    else:
        return _UNSURE
    if number is _UNSURE or not math.isfinite(number):
        return _UNSURE
    if (info.min is not None and number < info.min) or (info.max is not None and number > info.max):
        return _UNSURE
    return number
