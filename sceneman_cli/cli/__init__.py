"""Command-line interface: one module per subcommand, registered on the shared typer app.

Importing a command's module registers it. ``sceneman COMMAND ...`` imports only that command's modules, so
a command does not pay for the imports of the others; the app with every command (``app`` here, for the
group's help, completion and an unknown command) imports them all. ``sceneman qsr`` written plainly runs
without typer at all (``qsr_plain``).
"""

import gc
import importlib
import os
import sys

# The modules registering each command, imported in this order (which the group's help keeps).
COMMAND_MODULES = {
    "calibrate": ("calibrate",),
    "capture": ("capture",),
    "collect": ("collect",),
    "concepts": ("concepts",),
    "context": ("context",),
    "demos": ("demos", "demos_info"),
    "eval-language": ("eval_language",),
    "eval-placement": ("eval_placement",),
    "fit": ("fit",),
    "gen-commands": ("gen_commands",),
    "gen-scenes": ("gen_scenes",),
    "ingest": ("ingest",),
    "markers": ("markers",),
    "parse": ("parse",),
    "place": ("place",),
    "qsr": ("qsr",),
    "show": ("show",),
    "simulate-demos": ("simulate_demos",),
    "train-ner": ("train_ner",),
    "validate": ("validate",),
}


# Short commands that do no linear algebra and make little cyclic garbage: numpy's OpenBLAS need not start
# a thread per core as it is imported (those threads spin for a while, which costs a short command on a
# busy machine more than its own work), and Python's cycle collector need not run (its passes over the
# objects numpy's import and the command make cost about a tenth of a `sceneman qsr`).
SHORT_COMMANDS = {"qsr"}


def load_commands(names=None):
    """Register the commands ``names`` (default: every command) and return the app."""
    for name in COMMAND_MODULES if names is None else names:
        for module in COMMAND_MODULES[name]:
            importlib.import_module(f"{__name__}.{module}")
    from sceneman_cli.cli._app import app

    return app


def __getattr__(name: str):
    if name == "app":
        return load_commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    command = sys.argv[1] if len(sys.argv) > 1 else None
    completing = "_SCENEMAN_COMPLETE" in os.environ  # completion lists every command
    only = [command] if command in COMMAND_MODULES and not completing else None
    if command in SHORT_COMMANDS:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # read once, when numpy is first imported
        gc.disable()
    if command == "qsr" and not completing:
        from sceneman_cli.cli.qsr_plain import run_plain_command_line

        status = run_plain_command_line(sys.argv[2:])
        if status is not None:
            sys.exit(status)
    load_commands(only)()
