"""`sceneman qsr`: qualitative spatial relations of a scene or a trace (QSRlib-compatible)."""

from __future__ import annotations

from enum import Enum

import typer

from sceneman_cli.cli import qsr_plain
from sceneman_cli.cli._app import app, reports_errors
from sceneman_cli.cli.options import Output
from sceneman_cli.cli.qsr_plain import MAX_RELATIONS

Layout = Enum("Layout", {name: name for name in qsr_plain.FORMATS}, type=str)
Missing = Enum("Missing", {name: name for name in qsr_plain.MISSING}, type=str)  # absent objects' fate


@app.command("qsr")
@reports_errors
def qsr_cli(
    source: str = typer.Argument(
        ..., metavar="INPUT", help="Scene JSON, JSONL of scenes, CSV trace (o1,x1,y1[,w1,l1],...) or '-'."
    ),
    calculi: list[str] = typer.Option(..., "--calculus", "-c", help="tpcc, argd, ra, rcc8, cardir (repeat)."),
    output_format: Layout = typer.Option(
        Layout.jsonl, "--format", "-f", help="jsonl or tsv (QSRlib's layout)."
    ),
    argd_thresholds: str | None = typer.Option(
        None, "--argd-thresholds", help="argd's labels and distances: close=10,near=20,far=30,veryfar=40."
    ),
    missing: Missing = typer.Option(
        Missing.refuse,
        "--missing",
        help="JSONL traces whose states do not hold the same objects: refuse, skip (no relation with an "
        "absent object) or carry (an absent object stays where it was last seen).",
    ),
    into_scene: bool = typer.Option(
        False, "--into-scene", help="Scene input only: write the scene with the relations in its list."
    ),
    max_relations: int = typer.Option(
        MAX_RELATIONS,
        "--max-relations",
        help="Refuse an input giving more relations than this (states x tuples x calculi, ~60 bytes each).",
    ),
    output: Output(
        "File to write: .jsonl, .tsv, or .json with --into-scene (default or '-': stdout)."
    ) = None,
) -> None:
    """Compute qualitative relations over every ordered pair (triple for tpcc) at every time step.

    Time steps are numbered from 1 (the row or line number). One relation per line: JSON objects
    {"t", "objects", "calculus", "relation"}, or with --format tsv rows t, objects, [calculus,] relation.

    \b
    Example:
      sceneman qsr trace.csv -c tpcc -c rcc8 --format tsv
    """
    qsr_plain.qsr(
        source,
        calculi,
        output_format.value,
        argd_thresholds,
        missing.value,
        into_scene,
        max_relations,
        output,
    )
