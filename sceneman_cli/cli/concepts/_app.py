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
    """``x,y`` or ``x,y,theta`` (metres, radians), all finite."""
    from sceneman_cli.errors import InputError

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in (2, 3) or not all(map(math.isfinite, values)):
        raise InputError(f"--at: expected x,y or x,y,theta as finite numbers (got {text!r})")
    return values


def parse_labels(text: str | None) -> list[str]:
    return [label.strip() for label in (text or "").split(",") if label.strip()]


def emit(data: dict) -> None:
    from sceneman_cli.fileio import pretty_json

    typer.echo(pretty_json(data), nl=False)


def write_jsonl(output: str, steps: list[dict], inputs: tuple = ()) -> None:
    from sceneman_cli.concepts.steps import write_steps
    from sceneman_cli.fileio import check_output_path, write_atomic

    text = write_steps(steps)
    if output == "-":
        typer.echo(text, nl=False)
        return
    check_output_path(output, inputs)
    write_atomic(output, text)
