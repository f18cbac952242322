"""The options every command spells the same way, as shared ``Annotated`` types.

A command declares ``quiet: Quiet = False`` or ``output: Output("Camera YAML to write.") = ...`` (``...``
makes it required, as in ``typer.Option(...)``): an option's names, bounds and meaning are written here
once, so ``-o`` is ``--output``, ``-m`` is ``--model`` and ``--seed`` takes 0 to 2**32 - 1 in every
command (``tests/test_cli_contract.py`` holds every command to it). Options that name a file
(``Output``, ``Model``, ``Plot``) take the file's description, which differs from command to command;
the others mean the same everywhere and are plain types.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from sceneman_cli.estimator import MAX_SEED
from sceneman_cli.parallel import SCHEDULER_HELP

QUIET_HELP = "Print nothing but results (no progress, tables or warnings)."
JSON_HELP = "Print the report as one JSON object on stdout instead of a table on stderr."
STRICT_HELP = "Treat an ambiguous grounding (two objects match equally well) as a failure (exit 1)."

Quiet = Annotated[bool, typer.Option("--quiet", "-q", help=QUIET_HELP)]
Json = Annotated[bool, typer.Option("--json", help=JSON_HELP)]
Strict = Annotated[bool, typer.Option("--strict", help=STRICT_HELP)]
Force = Annotated[bool, typer.Option("--force", help="Replace existing files that have other contents.")]
Seed = Annotated[
    int,
    typer.Option("--seed", min=0, max=MAX_SEED, help="Random seed; the same seed gives the same result."),
]
# The upper bound depends on the machine, so it is checked by parallel.check_workers, not shown in the help.
Jobs = Annotated[int, typer.Option("--jobs", "-j", min=1, help="Parallel workers (at most 4 x the CPUs).")]
Scheduler = Annotated[str | None, typer.Option("--scheduler", metavar="ADDRESS", help=SCHEDULER_HELP)]
Ner = Annotated[Path | None, typer.Option("--ner", help="NER model folder [default: shipped].")]


def Output(description: str) -> Any:
    """``-o/--output``: the file (or folder) a command writes; ``description`` says what it holds."""
    return Annotated[Path, typer.Option("--output", "-o", help=description)]


def Model(description: str) -> Any:
    """``-m/--model``: a model file the command reads; ``description`` says which kind."""
    return Annotated[Path, typer.Option("--model", "-m", help=description)]


def Models(description: str) -> Any:
    """``-m/--model``, repeatable: model files read together."""
    return Annotated[list[Path] | None, typer.Option("--model", "-m", help=description)]


def Plot(description: str) -> Any:
    """``--plot PNG``: a picture the command also draws; ``description`` says of what."""
    return Annotated[Path | None, typer.Option("--plot", metavar="PNG", help=description)]
