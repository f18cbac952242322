"""`sceneman demos check`: validate a collection of recorded demonstration folders."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import info, printable, reports_errors, stderr_console, sub_app, warn
from sceneman_cli.cli.options import Json, Quiet

demos_app = sub_app("demos", "Look at and check demonstration datasets and recorded demonstrations.")


@demos_app.command("check")
@reports_errors
def check_cli(
    folder: Path = typer.Argument(..., help="A folder of demonstration folders (or one of them)."),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Check every demonstration (missing files, unmoved targets, other objects moved, reference counts)
    and print the samples per relation. Exit status 2 if any demonstration would not ingest. With --json,
    prints {"folder", "folders", "relations", "samples", "warnings", "problems"} on stdout as well.

    \b
    Example:
      sceneman demos check recordings/
    """
    from sceneman_cli.collection.checks import check_collection
    from sceneman_cli.errors import InputError
    from sceneman_cli.relation_catalog import RELATIONS, paper_counts

    report = check_collection(folder)
    rows = {
        rid: {
            "demonstrations": report.demonstrations.get(rid, 0),
            "samples": report.samples.get(rid, 0),
            "paper": paper_counts().get(rid),  # user-defined relations have no paper count
        }
        for rid in RELATIONS
    }
    if json_report:
        from sceneman_cli.fileio import emit

        document = {
            "folder": str(folder),
            "folders": report.folders,
            "relations": rows,
            "samples": sum(report.samples.values()),
            "warnings": report.warnings,
            "problems": report.problems,
        }
        emit(document)
    else:
        for note in report.warnings:
            warn(note, quiet)
        if not quiet:
            stderr_console().print(_table(f"{folder}: {report.folders} demonstration folders", rows))
    if report.problems:
        raise InputError(*report.problems)
    info(f"{folder}: ok ({sum(report.samples.values())} samples)", quiet or json_report)


def _table(title: str, rows: dict):
    from rich.table import Table
    from rich.text import Text

    table = Table(title=Text(printable(title)))
    for column in ("relation", "demonstrations", "samples", "paper (Table I)"):
        table.add_column(column, justify="left" if column == "relation" else "right")
    for rid, row in rows.items():
        paper = "-" if row["paper"] is None else str(row["paper"])
        table.add_row(rid, str(row["demonstrations"]), str(row["samples"]), paper)
    return table
