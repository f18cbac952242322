"""The `concepts` sub-app and the option parsing its commands share."""

from __future__ import annotations

import math

import typer

from sceneman_cli.cli._app import app

concepts_app = typer.Typer(
    name="concepts",
    help="Learn spatial concepts tying positions, seen objects and place words; query them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
app.add_typer(concepts_app, name="concepts")

MODEL_HELP = "Model file written by `sceneman concepts fit` (.npz)."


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


def parse_labels(text: str | None) -> list[str]:
    return [label.strip() for label in (text or "").split(",") if label.strip()]


def emit(data: dict) -> None:
    """The JSON answer on stdout; a closed stdout is an error, never a silent success, and a non-finite
    number (which JSON cannot hold) is never printed."""
    import json

    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import pretty_json, write_stdout

    try:
        json.dumps(data, allow_nan=False)
    except ValueError:
        raise InputError("the model gives no finite answer to this query (NaN or infinity)") from None
    write_stdout(pretty_json(data))


def write_jsonl(output: str, steps: list[dict], inputs: tuple = ()) -> None:
    from sceneman_cli.concepts.steps import write_steps
    from sceneman_cli.fileio import check_output_path, write_atomic, write_stdout

    text = write_steps(steps)
    if output == "-":
        write_stdout(text)
        return
    check_output_path(output, inputs)
    write_atomic(output, text)
