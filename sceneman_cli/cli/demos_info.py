"""`sceneman demos info`: what a demonstration dataset holds (counts per relation, scenes, objects)."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import printable, reports_errors, stderr_console
from sceneman_cli.cli.demos import demos_app
from sceneman_cli.cli.options import Json, Quiet


@demos_app.command("info")
@reports_errors
def demos_info_cli(
    dataset: Path = typer.Argument(..., help="JSONL dataset written by `sceneman ingest` ('-' for stdin)."),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Summarise a demonstration dataset: demonstrations and reference counts per relation, the number
    of initial scenes, and how often each object takes part.

    \b
    Example:
      sceneman demos info examples/demos.jsonl
    """
    from sceneman_cli.collection.dataset import read_dataset
    from sceneman_cli.collection.summary import dataset_summary
    from sceneman_cli.fileio import display_name, emit

    summary = dataset_summary(read_dataset(dataset))
    if json_report:
        emit(summary)
        return
    if quiet:
        return
    from rich.table import Table
    from rich.text import Text

    source = display_name(dataset)
    table = Table(
        title=f"{source}: {summary['demonstrations']} demonstrations from {summary['scenes']} scenes"
    )
    for column in ("relation", "demonstrations", "references (count: demos)", "distinct targets"):
        table.add_column(column, justify="left" if column == "relation" else "right")
    for rid, entry in summary["relations"].items():
        refs = ", ".join(f"{k}: {v}" for k, v in entry["references"].items())
        table.add_row(Text(printable(rid)), str(entry["demonstrations"]), refs, str(len(entry["targets"])))
    console = stderr_console()
    console.print(table)
    names = ", ".join(f"{printable(name)} ({count})" for name, count in summary["objects"].items())
    console.print(Text(f"{len(summary['objects'])} objects: {names}"))
