"""`sceneman concepts where`: where does an object belong, or where is the place a word names?"""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import reports_errors, warn
from sceneman_cli.cli.concepts._app import ConceptsModel, concepts_app
from sceneman_cli.cli.options import Quiet
from sceneman_cli.fileio import emit


@concepts_app.command("where")
@reports_errors
def where_cli(
    label: str | None = typer.Argument(None, metavar="OBJECT", help="An object label, e.g. cup."),
    words: str | None = typer.Option(None, "--word", help="A place word instead of an object."),
    model_file: ConceptsModel = ...,
    top: int = typer.Option(5, "--top", min=1, help="How many concepts to list."),
    quiet: Quiet = False,
) -> None:
    """A navigation goal (pose and spread) and the mixture of places for OBJECT or --word; JSON.

    \b
    Example:
      sceneman concepts where cup -m concepts.npz
    """
    from sceneman_cli.concepts.model import load_model
    from sceneman_cli.concepts.queries import where

    result = where(load_model(model_file), label, words, top)
    if result["ignored_words"]:
        ignored = ", ".join(result["ignored_words"])
        warn(f"not place words (never heard, or said everywhere), ignored: {ignored}", quiet)
    emit(result, "scene")
