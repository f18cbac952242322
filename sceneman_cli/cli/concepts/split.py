"""`sceneman concepts split`: hold out word steps for `concepts eval`."""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import info, reports_errors
from sceneman_cli.cli.concepts._app import check_step_file, concepts_app, write_jsonl
from sceneman_cli.cli.options import Quiet, Seed


@concepts_app.command("split")
@reports_errors
def split_cli(
    steps_file: str = typer.Argument(..., metavar="STEPS", help="Step file (JSONL, '-' for stdin)."),
    train: str = typer.Option(..., "--train", help="Training steps to write."),
    test: str = typer.Option(..., "--test", help="Held-out word steps to write."),
    fraction: float = typer.Option(0.3, "--fraction", min=0.0, max=1.0, help="Share of word steps held out."),
    keep_steps: bool = typer.Option(
        False, "--keep-steps", help="Keep held-out steps in training, without their words."
    ),
    seed: Seed = 0,
    quiet: Quiet = False,
) -> None:
    """Hold out a seeded share of the steps that carry words; the rest is the training file.

    Without --keep-steps the held-out steps leave the training file entirely (the simulated-home
    protocol); with it they stay there without their words (the EMLab protocol). Every field of a step
    is kept as it was (extra fields too).

    \b
    Example:
      sceneman concepts split steps.jsonl --train train.jsonl --test held_out.jsonl
    """
    import json
    import os

    from sceneman_cli.concepts.steps import parse_steps, split_steps
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import display_name, read_text

    if "-" in (train, test) or os.path.realpath(train) == os.path.realpath(test):  # a link to it too
        raise InputError("--train and --test must be two different files (not '-')")
    for output in (train, test):
        check_step_file(output, (steps_file,))
    text = read_text(steps_file)
    parse_steps(text, display_name(steps_file))
    records = [json.loads(line) for line in text.splitlines() if line.strip()]
    train_steps, test_steps = split_steps(records, fraction, seed, keep_steps)
    write_jsonl(train, train_steps, (steps_file,))
    write_jsonl(test, test_steps, (steps_file,))
    info(f"{len(train_steps)} training steps, {len(test_steps)} held-out word steps", quiet)
