"""`sceneman qsr`: qualitative spatial relations of a scene or a trace (QSRlib-compatible)."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, reports_errors


@app.command("qsr")
@reports_errors
def qsr_cli(
    source: str = typer.Argument(
        ..., metavar="INPUT", help="Scene JSON, JSONL of scenes, CSV trace (o1,x1,y1[,w1,l1],...) or '-'."
    ),
    calculi: list[str] = typer.Option(..., "--calculus", "-c", help="tpcc, argd, ra, rcc8, cardir (repeat)."),
    output_format: str = typer.Option("jsonl", "--format", "-f", help="jsonl or tsv (QSRlib's layout)."),
    argd_thresholds: str | None = typer.Option(
        None, "--argd-thresholds", help="argd's labels and distances: close=10,near=20,far=30,veryfar=40."
    ),
    into_scene: bool = typer.Option(
        False, "--into-scene", help="Scene input only: write the scene with the relations in its list."
    ),
    output: Path | None = typer.Option(None, "--output", "-o", help="File to write (default: stdout)."),
) -> None:
    """Compute qualitative relations over every ordered pair (triple for tpcc) at every time step.

    Time steps are numbered from 1 (the row or line number). One relation per line: JSON objects
    {"t", "objects", "calculus", "relation"}, or with --format tsv rows t, objects, [calculus,] relation.

    \b
    Example:
      sceneman qsr trace.csv -c tpcc -c rcc8 --format tsv
    """
    import sys

    from sceneman_cli.context.qsr import compute, get_calculus
    from sceneman_cli.context.qsr_output import jsonl_text, relation_facts, tsv_text
    from sceneman_cli.context.traces import load_input, parse_thresholds
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_path, pretty_json, write_atomic

    if output_format not in ("jsonl", "tsv"):
        raise InputError(f"--format: must be jsonl or tsv (got {output_format!r})")
    thresholds = parse_thresholds(argd_thresholds) if argd_thresholds is not None else None
    calculi = list(dict.fromkeys(calculi))
    engines = [get_calculus(c, thresholds=thresholds) if c == "argd" else get_calculus(c) for c in calculi]
    if output is not None:
        check_output_path(output, (source,))
    loaded = load_input(source)
    if into_scene and loaded.kind != "scene":
        raise InputError(f"--into-scene needs a single scene as INPUT (got a {loaded.kind} trace)")
    results = [compute(loaded.trace, engine) for engine in engines]
    if into_scene:
        scene = dict(loaded.scene_data or {})
        kept = [f for f in scene.get("relations", []) if f.get("calculus") not in set(calculi)]
        scene["relations"] = kept + relation_facts(results)
        text = pretty_json(scene)
    else:
        text = tsv_text(results) if output_format == "tsv" else jsonl_text(results)
    if output is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        write_atomic(output, text)
