"""`sceneman ingest`: append demonstrations (before/after scene pairs) to a JSONL dataset."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, info, reports_errors, warn
from sceneman_cli.cli.options import Json, Output, Quiet


@app.command("ingest")
@reports_errors
def ingest_cli(
    paths: list[Path] = typer.Argument(
        ...,
        help="BEFORE.json AFTER.json (with --relation/--target/--ref), or recorded demonstration folders.",
    ),
    output: Output("JSONL dataset to append to (created if missing).") = ...,
    relation: str | None = typer.Option(None, "--relation", "-r", help="Relation the pair demonstrates."),
    target: str | None = typer.Option(None, "--target", "-t", help="Id of the object that was moved."),
    refs: list[str] | None = typer.Option(
        None, "--ref", help="Id of a reference object (repeat for several)."
    ),
    new_relation: str | None = typer.Option(
        None,
        "--new-relation",
        metavar="ID:TYPE:REFS",
        help="Declare a relation of your own, e.g. diagonal_to:static:1 (REFS: N, N-M or N+).",
    ),
    phrases: list[str] | None = typer.Option(
        None, "--phrase", metavar="TEXT", help="How people say the new relation (repeat for several)."
    ),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Append demonstrations (before/after scene pairs) to a JSONL dataset.

    The dataset is never truncated and demonstrations already in it are skipped. A demonstration
    folder holds before.json, one or more after*.json and demo.json naming the relation, target and
    references; a folder of such folders ingests them all. With --json, prints {"output", "added",
    "duplicates", "warnings"} on stdout. --new-relation declares a relation of your own in the dataset
    (static or dynamic, with its number of references); `fit` learns it and `place` uses it, and
    commands ground it by its --phrase texts (or phrases added to a --templates folder).

    \b
    Example:
      sceneman ingest examples/before.json examples/after.json -r left -t apple_tea --ref mint_tea \\
          -o demos.jsonl
    """
    from sceneman_cli.collection.dataset import ingest, pairs_from_folders
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path
    from sceneman_cli.relation_catalog import parse_declaration

    check_output_format(output, (".jsonl",), "a JSONL dataset")
    if phrases and new_relation is None:
        raise InputError("--phrase names how to say a new relation; give --new-relation too")
    declared = [parse_declaration(new_relation, phrases or [])] if new_relation else []

    folders = [p for p in paths if p.is_dir()]
    if folders:
        if len(folders) != len(paths):
            raise InputError("give either two scene files or only demonstration folders, not both")
        if relation or target or refs:
            raise InputError("--relation/--target/--ref are read from demo.json in folder mode; drop them")
        pairs = pairs_from_folders(folders)
    else:
        if len(paths) != 2:
            raise InputError(f"expected BEFORE.json AFTER.json (got {len(paths)} files)")
        missing = [
            flag
            for flag, value in (("--relation", relation), ("--target", target), ("--ref", refs))
            if not value
        ]
        if missing:
            raise InputError(f"a scene pair needs {', '.join(missing)}")
        pairs = [(paths[0], paths[1], relation, target, list(refs))]
    check_output_path(output, tuple(p for pair in pairs for p in pair[:2]), stdout=False)
    report = ingest(pairs, output, declared)
    if json_report:
        from sceneman_cli.fileio import emit

        added = [{"id": r.id, "relation": r.relation, "target": r.target, **r.source} for r in report.added]
        document = {"output": str(output), "added": added, "duplicates": report.duplicates,
                    "warnings": report.warnings}  # fmt: skip
        emit(document)
        return
    for note in report.warnings:
        warn(note, quiet)
    skipped = f" ({len(report.duplicates)} already present, skipped)" if report.duplicates else ""
    info(f"appended {len(report.added)} demonstration(s) to {output}{skipped}", quiet)
