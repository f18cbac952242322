"""`sceneman eval-language`: entity F1 and grounding accuracy on hand-written commands."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, reports_errors, stderr_console
from sceneman_cli.cli.options import Json, Ner, Quiet, Seed


@app.command("eval-language")
@reports_errors
def eval_language_cli(
    cases: Path = typer.Argument(
        ..., help="JSONL cases: scene, command, expected relation/target/references/phrases."
    ),
    ner: Ner = None,
    seed: Seed = 0,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Score the NER (entity P/R/F1 per label) and the grounding (accuracy) on hand-written cases.

    Prints the report as JSON on stdout (with every failure) and a table on stderr (none with --json).
    --seed picks among equally good groundings.

    \b
    Example:
      sceneman eval-language datasets/language_eval/cases.jsonl
    """
    from sceneman_cli.fileio import emit
    from sceneman_cli.language.pipeline import CommandParser
    from sceneman_cli.language.pipeline_scores import evaluate, read_cases

    report = evaluate(read_cases(cases), CommandParser(ner, seed=seed), cases).to_dict()
    emit(report)
    if not (quiet or json_report):
        from rich.table import Table

        table = Table(title=f"{report['cases']} hand-written commands ({cases})")
        for column in ["measure", "precision", "recall", "F1 / accuracy"]:
            table.add_column(column, justify="left" if column == "measure" else "right")
        for label, s in report["entity_f1"].items():
            table.add_row(
                f"entities {label}", f"{100 * s['p']:.1f}", f"{100 * s['r']:.1f}", f"{100 * s['f']:.1f}"
            )
        for key, value in report["grounding_accuracy"].items():
            table.add_row(f"grounding {key}", "", "", f"{100 * value:.1f}")
        stderr_console().print(table)
