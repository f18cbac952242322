"""`sceneman qsr`'s work as a plain function, and its command line read without typer when it is written
plainly.

Importing typer (and building its command) costs about 0.05 s at each start, a fifth of a whole `sceneman
qsr` on a 20,000-state trace. A command line of known options, each written ``--option VALUE``, ``-o VALUE``
or ``--option=VALUE`` with a value that needs no conversion beyond typer's own (an exact choice, a decimal
integer), runs here directly; any other (``--help``, an unknown or repeated option, a value typer would
refuse or that starts with ``-``) goes to the typer command, which words its help and its errors.
"""

from __future__ import annotations

import re
from pathlib import Path

# Relations computed and written in one run by default: each takes about 60 bytes of memory (the output is
# written a piece at a time; 2 million: about 0.13 GB at the peak). QSRlib's test traces give 60,000.
MAX_RELATIONS = 2_000_000
MAX_RELATIONS_LIMIT = 10**9
FORMATS = ("jsonl", "tsv")
MISSING = ("refuse", "skip", "carry")

_OPTIONS = {  # option name: the parameter it sets
    "--calculus": "calculi",
    "-c": "calculi",
    "--format": "output_format",
    "-f": "output_format",
    "--argd-thresholds": "argd_thresholds",
    "--missing": "missing",
    "--into-scene": "into_scene",
    "--max-relations": "max_relations",
    "--output": "output",
    "-o": "output",
}
_CHOICES = {"output_format": FORMATS, "missing": MISSING}
_INTEGER = re.compile(r"0|[1-9][0-9]{0,17}")


def plain_arguments(args: list[str]) -> dict | None:
    """The parameters of ``sceneman qsr ARGS`` when ``args`` are written plainly (see the module), else
    None: typer reads them."""
    found: dict = {"calculi": []}
    sources = []
    tokens = iter(args)
    for token in tokens:
        name, equals, value = token.partition("=") if token.startswith("--") else (token, "", "")
        if token == "-" or not token.startswith("-"):
            sources.append(token)
            continue
        parameter = _OPTIONS.get(name)
        if parameter is None or (parameter in found and parameter != "calculi"):
            return None
        if parameter == "into_scene":
            if equals:
                return None
            found[parameter] = True
            continue
        if not equals:
            value = next(tokens, None)
        if not value or (value.startswith("-") and not (parameter == "output" and value == "-")):
            return None
        if parameter in _CHOICES and value not in _CHOICES[parameter]:
            return None
        if parameter == "max_relations":
            if not _INTEGER.fullmatch(value):
                return None
            value = int(value)
        if parameter == "calculi":
            found["calculi"].append(value)
        else:
            found[parameter] = Path(value) if parameter == "output" else value
    if len(sources) != 1 or not sources[0] or not found["calculi"]:
        return None
    defaults = {"output_format": "jsonl", "argd_thresholds": None, "missing": "refuse", "into_scene": False}
    return {"source": sources[0], **defaults, "max_relations": MAX_RELATIONS, "output": None, **found}


def run_plain_command_line(args: list[str]) -> int | None:
    """Run ``sceneman qsr ARGS`` without typer and return its exit status, or None if typer must read
    ``args``."""
    parameters = plain_arguments(args)
    if parameters is None:
        return None
    from sceneman_cli.cli.reporting import run_reporting_errors

    return run_reporting_errors(qsr, (), parameters)[1]


def qsr(
    source: str,
    calculi: list[str],
    output_format: str,
    argd_thresholds: str | None,
    missing: str,
    into_scene: bool,
    max_relations: int,
    output: Path | None,
) -> None:
    """The relations of ``source`` under ``calculi``, written to ``output`` (None or '-': stdout); the
    parameters are those of `sceneman qsr`, choices as their names."""
    from sceneman_cli.context.traces import load_input, parse_thresholds
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, display_name, emit, emit_pieces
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
        suffix = ".json" if into_scene else f".{output_format}"
        what = "a scene JSON" if into_scene else f"{output_format.upper()} relations"
        check_output_format(output, (suffix,), what)  # type: ignore[arg-type]
    loaded = load_input(source, _relation_cap(engines, max_relations, display_name(source)), missing)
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
        emit_pieces(tsv_pieces(results) if output_format == "tsv" else jsonl_pieces(results), output)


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
