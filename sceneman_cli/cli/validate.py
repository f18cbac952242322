"""`sceneman validate`: check scene files against the scene format."""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import QUIET_HELP, app, info, reports_errors


@app.command("validate")
@reports_errors
def validate_cli(
    scenes: list[str] = typer.Argument(..., metavar="SCENE", help="Scene JSON files ('-' for stdin)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help=QUIET_HELP),
) -> None:
    """Check scene files and report every problem, one line each.

    Exit status 2 if any scene is invalid.
    """
    from sceneman_cli.errors import InputError
    from sceneman_cli.scene import load_scene

    problems = []
    for path in scenes:
        try:
            scene = load_scene(path)
        except InputError as exc:
            problems.extend(exc.problems)
            continue
        info(f"{path}: ok ({len(scene.objects)} objects)", quiet)
    if problems:
        raise InputError(*problems)
