"""`sceneman train-ner`: train the spaCy NER model that finds REL, TRG and REF phrases."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, progress, reports_errors, stderr_console
from sceneman_cli.cli.options import Json, Output, Quiet, Seed


@app.command("train-ner")
@reports_errors
def train_ner_cli(
    train: Path = typer.Argument(..., help="Training commands (JSONL from `sceneman gen-commands`)."),
    dev: Path = typer.Option(..., "--dev", help="Dev commands, from held-out templates and names."),
    output: Output("Model folder to write (loads with spacy.load).") = ...,
    seed: Seed = 0,
    max_epochs: int = typer.Option(30, "--max-epochs", help="Upper bound on training epochs."),
    patience: int = typer.Option(
        3, "--patience", help="Stop after this many epochs without a better dev F1."
    ),
    dropout: float = typer.Option(0.2, "--dropout", help="Dropout rate during training."),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Train a blank-English tok2vec + ner pipeline with early stopping on the dev F1.

    Shows a progress bar over each epoch on a terminal, a line per epoch (loss, dev F1, time), and ends
    with a per-label precision/recall/F1 table of the best epoch (with --json, {"output", "best_epoch",
    "epochs", "per_label", "scores"} on stdout instead). TRAIN and --dev are JSONL or `.spacy` DocBin
    files from `sceneman gen-commands`.

    \b
    Example:
      sceneman train-ner train.jsonl --dev dev.jsonl -o my_ner
    """
    from sceneman_cli.errors import InputError
    from sceneman_cli.language.ner import read_commands, train_ner

    if not (1 <= max_epochs <= 1000 and 1 <= patience <= 1000):
        raise InputError(f"--max-epochs and --patience must be from 1 to 1000 (got {max_epochs}, {patience})")
    if not 0 <= dropout < 1:
        raise InputError(f"--dropout: must be in [0, 1) (got {dropout})")
    train_set, dev_set = read_commands(train), read_commands(dev)
    with progress("epoch 1", len(train_set), quiet) as step:

        def report(epoch) -> None:
            if json_report:  # the epochs are in the JSON
                return
            step.print(f"epoch {epoch.epoch:>3}  loss {epoch.loss:10.2f}  dev F1 {100 * epoch.f1:6.2f}  "
                       f"{epoch.seconds:5.1f} s")  # fmt: skip

        result = train_ner(
            train_set, dev_set, output, seed, max_epochs, patience, dropout, on_epoch=report,
            on_batch=lambda epoch, done: step(0, completed=done, description=f"epoch {epoch}"),
        )  # fmt: skip
    if json_report:
        from sceneman_cli.fileio import emit

        document = {
            "output": str(output),
            "best_epoch": result.best_epoch,
            "epochs": [vars(epoch) for epoch in result.history],
            "per_label": result.per_label,
            "scores": result.scores,
        }
        emit(document)
    elif not quiet:
        from rich.table import Table

        table = Table(title=f"dev scores of the best epoch ({result.best_epoch}), saved to {output}")
        for column in ["label", "precision", "recall", "F1"]:
            table.add_column(column, justify="left" if column == "label" else "right")
        for label, s in sorted(result.per_label.items()):
            table.add_row(label, f"{100 * s['p']:.2f}", f"{100 * s['r']:.2f}", f"{100 * s['f']:.2f}")
        s = result.scores
        table.add_row(
            "all", f"{100 * s['ents_p']:.2f}", f"{100 * s['ents_r']:.2f}", f"{100 * s['ents_f']:.2f}"
        )
        stderr_console().print(table)
