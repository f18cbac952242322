"""The `concepts` sub-app and the option parsing its commands share."""

from __future__ import annotations

import math
from pathlib import Path

from sceneman_cli.cli._app import sub_app
from sceneman_cli.cli.options import Model

concepts_app = sub_app(
    "concepts", "Learn spatial concepts tying positions, seen objects and place words; query them."
)

ConceptsModel = Model("Model file written by `sceneman concepts fit` (.npz).")


def parse_at(text: str) -> tuple[float, ...]:
    """``x,y`` or ``x,y,theta`` (metres, radians), all finite, x and y on the map (as in a step)."""
    from sceneman_cli.concepts.limits import MAX_COORDINATE
    from sceneman_cli.errors import InputError

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in (2, 3) or not all(map(math.isfinite, values)):
        raise InputError(f"--at: expected x,y or x,y,theta as finite numbers (got {text[:60]!r})")
    if max(abs(values[0]), abs(values[1])) > MAX_COORDINATE:
        raise InputError(
            f"--at: x and y must be within ±{MAX_COORDINATE:g} m, as in a step (got {text[:60]!r})"
        )
    return values


def check_step_file(output: str | Path, inputs: tuple = ()) -> None:
    """A step file to write: JSONL, or '-' for stdout, and none of the command's inputs."""
    from sceneman_cli.fileio import check_output_format, check_output_path

    check_output_path(output, inputs)
    check_output_format(output, (".jsonl",), "a step file (JSONL)")


def write_jsonl(output: str | Path, steps: list[dict], inputs: tuple = ()) -> None:
    from sceneman_cli.concepts.steps import write_steps
    from sceneman_cli.fileio import emit

    if str(output) != "-":
        check_step_file(output, inputs)
    emit(write_steps(steps), dest=output)
