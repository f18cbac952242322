"""The command reference in docs/ is the commands' own help, for every command."""

from sceneman_cli.cli.reference import reference_text

from .conftest import REPO


def test_the_command_reference_matches_every_commands_help():
    text = reference_text()
    for command in ("## `sceneman place`", "## `sceneman context fit`", "## `sceneman concepts fit`"):
        assert command in text
    assert "Traceback" not in text and text.count("Usage: sceneman") == text.count("## `sceneman")
    # white space folded: another click or typer release may wrap the same help differently
    shipped = (REPO / "docs" / "cli.md").read_text()
    assert " ".join(shipped.split()) == " ".join(text.split()), "run `make cli-docs`"
