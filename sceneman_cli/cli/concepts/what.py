"""`sceneman concepts what`: what is usually at the place a word names?"""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import reports_errors, warn
from sceneman_cli.cli.concepts._app import ConceptsModel, concepts_app
from sceneman_cli.cli.options import Quiet
from sceneman_cli.fileio import emit


@concepts_app.command("what")
@reports_errors
def what_cli(
    words: str = typer.Argument(..., metavar="WORDS", help='A place word, e.g. "the front of the sink".'),
    model_file: ConceptsModel = ...,
    top: int = typer.Option(10, "--top", min=1, help="How many objects to list."),
    quiet: Quiet = False,
) -> None:
    """Objects usually at the place WORDS names, most probable first; JSON on stdout.

    Eq. 17 of the paper. Words never heard or said at every place are ignored with a warning;
    with no place word left, exit 1.

    \b
    Example:
      sceneman concepts what "the front of the sink" -m concepts.npz
    """
    from sceneman_cli.concepts.model import load_model
    from sceneman_cli.concepts.queries import objects_at

    result = objects_at(load_model(model_file), words, top)
    if result["ignored_words"]:
        ignored = ", ".join(result["ignored_words"])
        warn(f"not place words (never heard, or said everywhere), ignored: {ignored}", quiet)
    emit(result, "scene")
