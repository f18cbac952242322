"""Command-line interface: one module per subcommand, registered on the shared typer app."""

from sceneman_cli.cli import fit, gen_scenes, ingest, place, simulate_demos, validate  # noqa: F401  (registers)
from sceneman_cli.cli._app import app


def main() -> None:
    app()
