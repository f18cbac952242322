"""`sceneman parse`: the phrases of a command and, with a scene, their grounding, as JSON."""

from __future__ import annotations

from pathlib import Path

import typer

from sceneman_cli.cli._app import app, report_ambiguity, reports_errors
from sceneman_cli.cli.options import Model, Ner, Quiet, Seed, Strict


@app.command("parse")
@reports_errors
def parse_cli(
    command: str = typer.Argument(
        ..., metavar="COMMAND", help='A command, e.g. "put the apple tea next to the milk".'
    ),
    scene: Path | None = typer.Option(None, "--scene", help="Ground the object phrases in this scene."),
    ner: Ner = None,
    templates: Path | None = typer.Option(
        None, "--templates", help="Template folder whose relation phrases ground commands [default: shipped]."
    ),
    model: Model("Relation models YAML, to know the user-defined relations it declares.") = None,
    seed: Seed = 0,
    strict: Strict = False,
    quiet: Quiet = False,
) -> None:
    """Extract the relation, target and reference phrases of a command and ground them.

    Prints the NER entities, the phrases (and which came from the whole-command fallback), the grounded
    ids with their match scores, and any ambiguity (all tied candidates; one line on stderr each).
    --seed picks among equally good groundings.
    Exit status 1 when no relation, target or reference is found (or, with a scene, grounded),
    2 for unreadable input.

    \b
    Example:
      sceneman parse "put the tea left of the milk" --scene examples/scene.json
    """
    from sceneman_cli.errors import InputError, JobFailed
    from sceneman_cli.fileio import emit
    from sceneman_cli.language.pipeline import CommandParser, check_command
    from sceneman_cli.scene import load_scene

    check_command(command)
    loaded = load_scene(scene) if scene is not None else None
    if model is not None:
        from sceneman_cli.relations.modelfile import RelationModels

        RelationModels.load(model)  # registers its user-defined relations
    parser = CommandParser(ner, templates, seed=seed)
    try:  # the inputs are readable; what fails now is finding or grounding the phrases
        parsed = parser.parse(command, loaded)
    except InputError as exc:
        raise JobFailed(*exc.problems) from None
    output = parsed.to_dict()
    missing = [role for role in ("relation", "target") if not parsed.phrases.to_dict()[role]]
    missing += [] if parsed.phrases.references else ["reference"]
    report_ambiguity(output, strict, quiet=quiet)
    emit(output)
    if missing:
        raise JobFailed(f"no {' and no '.join(missing)} phrase found in {command!r}")
