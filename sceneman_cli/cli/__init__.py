"""Command-line interface: one module per subcommand, registered on the shared typer app."""

from sceneman_cli.cli import (  # noqa: F401  (importing a module registers its command)
    calibrate,
    capture,
    collect,
    concepts,
    context,
    demos,
    demos_info,
    eval_language,
    eval_placement,
    fit,
    gen_commands,
    gen_scenes,
    ingest,
    markers,
    parse,
    place,
    qsr,
    show,
    simulate_demos,
    train_ner,
    validate,
)
from sceneman_cli.cli._app import app


def main() -> None:
    app()
