"""`sceneman concepts name`: what is this place called?"""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import reports_errors
from sceneman_cli.cli.concepts._app import ConceptsModel, concepts_app, parse_at
from sceneman_cli.fileio import emit


@concepts_app.command("name")
@reports_errors
def name_cli(
    model_file: ConceptsModel = ...,
    at: str | None = typer.Option(None, "--at", help="Position x,y or pose x,y,theta (m, rad)."),
    objects: list[str] | None = typer.Option(None, "--object", help="An object seen (repeat for several)."),
    top: int = typer.Option(5, "--top", min=1, help="How many names to list."),
) -> None:
    """The place-word distribution at a position and/or for seen objects; JSON on stdout.

    Eq. 16 of the paper, with whole names compared on an equal footing (see docs/concepts.md).

    \b
    Example:
      sceneman concepts name -m concepts.npz --at 1.3,6.0,3.14 --object cup --object bottle
    """
    from sceneman_cli.concepts.model import load_model
    from sceneman_cli.concepts.queries import name_place

    where = parse_at(at) if at is not None else None
    emit(name_place(load_model(model_file), where, objects or [], top), "scene")
