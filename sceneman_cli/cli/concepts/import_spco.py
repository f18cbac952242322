"""`sceneman concepts import-spco`: a SpCoDataset folder, read in its original layout, as labelled steps."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import info, reports_errors
from sceneman_cli.cli.concepts._app import check_step_file, concepts_app, write_jsonl
from sceneman_cli.cli.options import Output, Quiet


@concepts_app.command("import-spco")
@reports_errors
def import_spco_cli(
    folder: Path = typer.Argument(..., metavar="DIR", help="A SpCoDataset log folder (e.g. albertB/)."),
    output: Output("Step file to write (JSONL, '-' for stdout).") = ...,
    scale: float = typer.Option(1.0, "--scale", help="Multiply positions by this to get metres."),
    features: bool = typer.Option(True, help="Read the image features as the objects bag."),
    quiet: Quiet = False,
) -> None:
    """Convert positions, utterances, image features and the true category of each step into steps.

    The true category becomes `place` (used by `concepts eval` only); words may be UTF-8 or Shift-JIS.
    Read in place. A SIGVerse 2 home counts about centimetres: give --scale 0.01.

    \b
    Example:
      sceneman concepts import-spco ../shared/datasets/spcodataset/albertB -o albertB.jsonl
    """
    from sceneman_cli.concepts.spco import find_folder, read_folder

    found = find_folder(folder)
    check_step_file(output, found.inputs)
    steps = read_folder(found, scale=scale, features=features)
    write_jsonl(output, steps, found.inputs)
    places = {s["place"] for s in steps if "place" in s}
    info(f"{len(steps)} steps, {sum(1 for s in steps if s['words'])} with words, {len(places)} places", quiet)
