"""`sceneman qsr`: qualitative spatial relations of a scene or a trace (QSRlib-compatible)."""

from __future__ import annotations

from enum import Enum

import typer

from sceneman_cli.cli._app import app, reports_errors
from sceneman_cli.cli.options import Output

# Relations computed and written in one run by default: each takes about 250 bytes of memory while the
# output is formatted (2 million: about 0.5 GB). QSRlib's test traces give 60,000.
MAX_RELATIONS = 2_000_000
MAX_RELATIONS_LIMIT = 10**9


class Layout(str, Enum):
    jsonl = "jsonl"
    tsv = "tsv"


class Missing(str, Enum):
    """What a JSONL trace's absent object does (``context.traces``)."""

    refuse = "refuse"
    skip = "skip"
    carry = "carry"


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
        help="Refuse an input giving more relations than this (states x tuples x calculi, ~250 bytes each).",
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
    from sceneman_cli.context.traces import load_input, parse_thresholds
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import (
        check_output_format,
        check_output_path,
        display_name,
        emit,
        emit_pieces,
    )
    from sceneman_cli.qsr import compute, get_calculus
    from sceneman_cli.qsr.output import jsonl_pieces, relation_facts, tsv_pieces

    if not 1 <= max_relations <= MAX_RELATIONS_LIMIT:
        raise InputError(
            f"--max-relations: must be within 1 to {MAX_RELATIONS_LIMIT:,} (got {max_relations})"
        )
    thresholds = parse_thresholds(argd_thresholds) if argd_thresholds is not None else None
    calculi = list(dict.fromkeys(calculi))
    engines = [get_calculus(c, thresholds=thresholds) if c == "argd" else get_calculus(c) for c in calculi]
    to_stdout = output is None or str(output) == "-"
    if not to_stdout:
        check_output_path(output, (source,))  # type: ignore[arg-type]
        suffix = ".json" if into_scene else f".{output_format.value}"
        what = "a scene JSON" if into_scene else f"{output_format.value.upper()} relations"
        check_output_format(output, (suffix,), what)  # type: ignore[arg-type]
    loaded = load_input(source, _relation_cap(engines, max_relations, display_name(source)), missing.value)
    if not to_stdout and loaded.meshes:
        check_output_path(output, (source, *loaded.meshes))  # type: ignore[arg-type]
    if into_scene and loaded.kind != "scene":
        raise InputError(f"--into-scene needs a single scene as INPUT (got a {loaded.kind} trace)")
    results = [compute(loaded.trace, engine) for engine in engines]
    if into_scene:
        scene = dict(loaded.scene_data or {})
        kept = [f for f in scene.get("relations", []) if f.get("calculus") not in set(calculi)]
        scene["relations"] = kept + relation_facts(results)
        emit(scene, "scene", output)
    else:
        emit_pieces(tsv_pieces(results) if output_format is Layout.tsv else jsonl_pieces(results), output)


def _relation_cap(engines: list, max_relations: int, source: str):
    """A size check for the trace reader: refuse, before any state is read, an input that would give more
    than ``max_relations`` relations."""
    from sceneman_cli.errors import InputError
    from sceneman_cli.qsr.base import tuples_per_state

    def check(n_states: int, n_objects: int) -> None:
        per_state = sum(tuples_per_state(n_objects, engine.arity) for engine in engines)
        if n_states * per_state > max_relations:
            raise InputError(
                f"{source}: {n_states:,} state{'s' * (n_states != 1)} of {n_objects:,} objects give "
                f"{n_states * per_state:,} "
                f"relations ({per_state:,} a state), more than the cap of {max_relations:,}; "
                "raise it with --max-relations"
            )

    return check
