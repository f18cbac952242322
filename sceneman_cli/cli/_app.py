"""The shared typer app, error reporting and progress display used by every subcommand."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import typer

from sceneman_cli import __version__

app = typer.Typer(
    name="sceneman",
    help="Turn placing commands into collision-free, stable positions learned from demonstrations.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

QUIET_HELP = "Print nothing but results (no progress, tables or warnings)."


def _version(value: bool) -> None:
    if value:
        typer.echo(f"sceneman {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Show the version."
    ),
) -> None:
    """sceneman: semantic scene manipulation from spatial relations learned from demonstrations."""


def error_line(text: str) -> None:
    sys.stderr.write(f"sceneman: error: {text}\n")


def warn(text: str, quiet: bool = False) -> None:
    if not quiet:
        sys.stderr.write(f"sceneman: warning: {text}\n")


def info(text: str, quiet: bool = False) -> None:
    if not quiet:
        sys.stderr.write(f"{text}\n")


def reports_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Map expected failures to their exit status and one line per problem on stderr, no traceback."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from sceneman_cli.errors import SceneManError

        try:
            return command(*args, **kwargs)
        except SceneManError as exc:
            for problem in exc.problems:
                error_line(problem)
            raise typer.Exit(int(exc.status)) from None
        except KeyboardInterrupt:
            error_line("interrupted")
            raise typer.Exit(130) from None
        except BrokenPipeError:
            sys.stderr.close()  # the reader went away (e.g. `| head`); nothing more to say
            raise typer.Exit(1) from None
        except (typer.Exit, typer.Abort):
            raise
        except OSError as exc:  # a path the user gave cannot be read or written
            where = f"{exc.filename}: " if exc.filename else ""
            error_line(f"{where}{exc.strerror or exc}")
            raise typer.Exit(2) from None
        except Exception as exc:
            if os.environ.get("SCENEMAN_DEBUG"):
                raise
            error_line(
                f"internal error: {type(exc).__name__}: {exc} (set SCENEMAN_DEBUG=1 for the traceback)"
            )
            raise typer.Exit(1) from None

    return wrapper


def stderr_console():
    from rich.console import Console

    return Console(stderr=True, width=None if sys.stderr.isatty() else 140)


@contextmanager
def progress(description: str, total: int | None, quiet: bool) -> Iterator[Callable[..., None]]:
    """A rich progress bar on stderr when it is a terminal; silent when quiet or piped.

    Yields ``step(advance=1, **fields)``; fields such as ``completed`` or ``description`` update the bar.
    """
    if quiet or not sys.stderr.isatty():
        yield lambda advance=1, **fields: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=stderr_console(),
        transient=True,
    ) as bar:
        task = bar.add_task(description, total=total)
        yield lambda advance=1, **fields: bar.update(task, advance=advance, **fields)
