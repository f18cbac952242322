"""`sceneman demos check`: validate a collection of recorded demonstration folders."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import QUIET_HELP, app, info, printable, reports_errors, stderr_console, warn

demos_app = typer.Typer(help="Collections of recorded demonstrations (folders that `ingest` reads).")
app.add_typer(demos_app, name="demos")


@demos_app.callback()
def _demos() -> None:
    """Collections of recorded demonstrations (folders that `ingest` reads)."""


@demos_app.command("check")
@reports_errors
def check_cli(
    folder: Path = typer.Argument(..., help="A folder of demonstration folders (or one of them)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """Check every demonstration (missing files, unmoved targets, other objects moved, reference counts)
    and print the samples per relation. Exit status 2 if any demonstration would not ingest.

    \b
    Example:
      sceneman demos check recordings/
    """
    from rich.table import Table
    from rich.text import Text

    from sceneman_cli.collection.checks import check_collection
    from sceneman_cli.errors import InputError
    from sceneman_cli.relation_catalog import RELATIONS, paper_counts

    report = check_collection(folder)
    for note in report.warnings:
        warn(note, quiet)
    if not quiet:
        table = Table(title=Text(printable(f"{folder}: {report.folders} demonstration folders")))
        for column in ("relation", "demonstrations", "samples", "paper (Table I)"):
            table.add_column(column, justify="left" if column == "relation" else "right")
        for rid in RELATIONS:
            table.add_row(
                rid,
                str(report.demonstrations.get(rid, 0)),
                str(report.samples.get(rid, 0)),
                str(paper_counts().get(rid, "-")),  # user-defined relations have no paper count,
            )
        stderr_console().print(table)
    if report.problems:
        raise InputError(*report.problems)
    info(f"{folder}: ok ({sum(report.samples.values())} samples)", quiet)
