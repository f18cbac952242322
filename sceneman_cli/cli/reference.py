"""The command reference (``docs/cli.md``): every command's help, as ``sceneman CMD --help`` prints it.

``make cli-docs`` writes it; a test checks that the checked-in page matches the commands.
"""

from __future__ import annotations

TERMINAL = {"COLUMNS": "80", "TERM": "dumb"}  # the help as an 80-column terminal shows it, whatever runs this


def command_paths(command, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command path of the app, depth first in name order (``("context", "fit")``...)."""
    paths = [prefix]
    for name in sorted(getattr(command, "commands", {})):
        paths.extend(command_paths(command.commands[name], (*prefix, name)))
    return paths


def reference_text() -> str:
    """The Markdown page: a heading and the help text of each command."""
    import typer
    from typer.testing import CliRunner

    from sceneman_cli.cli import app

    root = typer.main.get_command(app)
    runner = CliRunner()
    sections = [
        "# Command reference\n",
        "Every command's `--help`, as it prints it (`make cli-docs` regenerates this page).\n",
    ]
    for path in command_paths(root):
        result = runner.invoke(app, [*path, "--help"], env=TERMINAL)
        title = " ".join(("sceneman", *path))
        sections.append(f"## `{title}`\n\n```text\n{result.stdout.rstrip()}\n```\n")
    return "\n".join(sections)


if __name__ == "__main__":
    import sys

    sys.stdout.write(reference_text())
