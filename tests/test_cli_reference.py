"""The command reference in docs/ is the commands' own help, for every command."""

from sceneman_cli.cli.reference import reference_text

from .conftest import REPO


def test_the_command_reference_matches_every_commands_help():
    text = reference_text()
    for command in ("## `sceneman place`", "## `sceneman context fit`", "## `sceneman concepts fit`"):
        assert command in text
    assert "Traceback" not in text and text.count("Usage: sceneman") == text.count("## `sceneman")
    assert (REPO / "docs" / "cli.md").read_text() == text, "run `make cli-docs`"
