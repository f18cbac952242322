"""`sceneman parse`: the phrases of a command and, with a scene, their grounding, as JSON."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, reports_errors


@app.command("parse")
@reports_errors
def parse_cli(
    command: str = typer.Argument(..., help='A command, e.g. "put the apple tea next to the milk".'),
    scene: Path | None = typer.Option(None, "--scene", help="Ground the object phrases in this scene."),
    ner: Path | None = typer.Option(None, "--ner", help="NER model folder [default: shipped]."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed that picks among equally good groundings."),
) -> None:
    """Extract the relation, target and reference phrases of a command and ground them.

    Prints the NER entities, the phrases (and which came from the whole-command fallback), the grounded
    ids with their match scores, and any ambiguity (all tied candidates).
    """
    import json

    from sceneman_cli.language.pipeline import CommandParser
    from sceneman_cli.scene import load_scene

    loaded = load_scene(scene) if scene is not None else None
    parsed = CommandParser(ner, seed=seed).parse(command, loaded)
    typer.echo(json.dumps(parsed.to_dict(), indent=2))
