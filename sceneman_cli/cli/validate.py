"""`sceneman validate`: check scene files against the scene format."""

from __future__ import annotations

import typer

from sceneman_cli.cli._app import app, info, reports_errors
from sceneman_cli.cli.options import Json, Quiet


@app.command("validate")
@reports_errors
def validate_cli(
    scenes: list[str] = typer.Argument(..., metavar="SCENE", help="Scene JSON files ('-' for stdin)."),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Check scene files and report every problem, one line each.

    Exit status 2 if any scene is invalid. With --json, prints {"scenes": [{"path", "ok", "objects",
    "problems"}], "valid", "invalid"} on stdout as well.

    \b
    Example:
      sceneman validate examples/scene.json examples/before.json examples/after.json
    """
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import emit
    from sceneman_cli.scene import load_scene

    problems, report = [], []
    for path in scenes:
        try:
            scene = load_scene(path)
        except InputError as exc:
            problems.extend(exc.problems)
            report.append({"path": path, "ok": False, "objects": None, "problems": exc.problems})
            continue
        report.append({"path": path, "ok": True, "objects": len(scene.objects), "problems": []})
        info(f"{path}: ok ({len(scene.objects)} objects)", quiet or json_report)
    if json_report:
        valid = sum(entry["ok"] for entry in report)
        emit({"scenes": report, "valid": valid, "invalid": len(report) - valid})
    if problems:
        raise InputError(*problems)
