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
    place_codes: str = typer.Option(
        None,
        "--place-codes",
        metavar="CODE,...",
        help="For a log whose *_HTW.csv gives each step's place code in time order: the codes in the order "
        "of the words and truth files' blocks.",
    ),  # fmt: skip
    quiet: Quiet = False,
) -> None:
    """Convert positions, utterances, image features and the true category of each step into steps.

    The true category becomes `place` (used by `concepts eval` only); words may be UTF-8 or Shift-JIS.
    Read in place. A SIGVerse 2 home counts about centimetres: give --scale 0.01. Its words and truth are
    grouped by place while its positions are in time order; `test000_HTW.csv` names each step's place code,
    and the authors' evaluation lists the blocks as ge,teb,tew,hd,sf,kt,dd,go,tv (give them as --place-codes).

    \b
    Example:
      sceneman concepts import-spco ../shared/datasets/spcodataset/albertB -o albertB.jsonl
      sceneman concepts import-spco ../shared/datasets/spcodataset/SIGVerseV2 --scale 0.01 \
        --place-codes ge,teb,tew,hd,sf,kt,dd,go,tv -o SIGVerseV2.jsonl
    """
    from sceneman_cli.concepts.spco import find_folder, read_folder

    found = find_folder(folder)
    check_step_file(output, found.inputs)
    codes = [c.strip() for c in place_codes.split(",")] if place_codes else None
    steps = read_folder(found, scale=scale, features=features, place_codes=codes)
    write_jsonl(output, steps, found.inputs)
    places = {s["place"] for s in steps if "place" in s}
    info(f"{len(steps)} steps, {sum(1 for s in steps if s['words'])} with words, {len(places)} places", quiet)
