"""The shared typer app, error reporting (``reporting``) and progress display used by every subcommand."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import typer

from sceneman_cli import __version__
from sceneman_cli.cli.reporting import error_line, info, printable, run_reporting_errors, warn  # noqa: F401

_ID_OPTIONS = {"relation", "target", "refs", "ref"}


def conventional_metavars(command) -> None:
    """Give every option of ``command`` (and its subcommands) a plain metavar: INT, FLOAT, PATH, ID…

    typer's defaults read `<int range>`, `<list[str]>` and `<str>` in help and usage lines.
    """
    for sub in getattr(command, "commands", {}).values():
        conventional_metavars(sub)
    for param in command.params:
        if param.param_type_name == "argument":
            _plain_argument(param)
            continue
        if getattr(param, "is_flag", False) or param.metavar:
            continue
        kind = param.type_descriptor
        if param.name in _ID_OPTIONS:
            param.metavar = "ID"
        elif kind.is_choice:
            param.metavar = "[" + "|".join(str(getattr(c, "value", c)) for c in kind.choices) + "]"
        elif kind.is_path:
            param.metavar = "PATH"
        else:
            element = kind.annotation
            if kind.is_list:
                element = (getattr(element, "__args__", None) or (str,))[0]
            names = {int: "INT", float: "FLOAT", str: "TEXT"}
            param.metavar = names.get(element, getattr(element, "__name__", "VALUE").upper())


def _plain_argument(param) -> None:
    """Usage shows ``SCENE``, ``[COMMAND]``, ``SCENE...`` (typer's own: ``{SCENE}``, ``<str>``)."""
    name = (param.metavar or param.name.upper()).strip("[]{}").rstrip(".")  # "[COMMAND]", "SCENE..." too
    usage = (name if param.required else f"[{name}]") + ("..." if param.nargs != 1 else "")
    param._usage_display_name = lambda: usage
    param._rich_display_name = lambda: name + ("..." if param.nargs != 1 else "")
    param.display_type_rich = lambda ctx: None


# typer's own (vendored) click UsageError: bad option values, missing arguments, unknown options.
_USAGE_ERROR = typer.BadParameter.__mro__[1]


class SceneManGroup(typer.core.TyperGroup):
    """The command group, with conventional metavars on every subcommand's options, their plain values
    converted without pydantic (``coercion``), and usage errors of every subcommand as one line, like every
    other bad input (click's form repeats the usage block)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        conventional_metavars(self)

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        try:  # it builds on typer's own conversion modules, which a typer other than the tested one may lack
            from sceneman_cli.cli.coercion import use_plain_coercion
        except ImportError:
            pass
        else:
            use_plain_coercion(self, ctx)  # here, once typer has added its completion options too
        ctx.meta["sceneman.args"] = list(args)  # the whole command line, to name a refused value
        return super().parse_args(ctx, args)

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _USAGE_ERROR as exc:
            if type(exc).__name__ == "NoArgsIsHelpError":  # a bare sub-app: its help, as click shows it
                raise
            where = exc.ctx.command_path if exc.ctx is not None else "sceneman"
            # typer words a refused choice as pydantic does ("Value error, 'x' is not one of ...")
            message = exc.format_message().replace(": Value error, ", ": ")
            given = _given_value(ctx.meta.get("sceneman.args", []), getattr(exc, "param", None))
            if given is not None and repr(given) not in message:
                message += f" (got {given!r})"
            typer.echo(f"sceneman: error: {printable(message)} (see '{where} -h')", err=True)
            raise SystemExit(2) from None


def _given_value(args: list[str], param: Any) -> str | None:
    """The value the command line gave an option, when it gave it once (a range error does not say it)."""
    if param is None or param.param_type_name != "option" or getattr(param, "is_flag", False):
        return None
    found = []
    for k, token in enumerate(args):
        for name in param.opts:
            if token == name and k + 1 < len(args):
                found.append(args[k + 1])
            elif token.startswith(f"{name}=") and name.startswith("--"):
                found.append(token[len(name) + 1 :])
    return found[0] if len(found) == 1 else None


CONTEXT = {"help_option_names": ["-h", "--help"]}

app = typer.Typer(
    name="sceneman",
    help="Turn placing commands into collision-free, stable positions learned from demonstrations.",
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion; completion code loads only when used
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings=CONTEXT,
    cls=SceneManGroup,
)


def sub_app(name: str, description: str) -> typer.Typer:
    """A command group ``sceneman NAME ...``, registered on the app with the app's own settings; every
    group is made here, so that they all behave alike (``-h``, their help when called bare, no markup)."""
    group = typer.Typer(
        name=name,
        help=description,
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        context_settings=CONTEXT,
    )
    app.add_typer(group, name=name)
    return group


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


def report_ambiguity(output: dict, strict: bool = False, where: str = "", quiet: bool = False) -> None:
    """One line on stderr per ambiguous grounding (none when ``quiet``: the JSON names them too); with
    ``strict`` they are a failure (exit 1).

    ``where`` (e.g. ``queries.jsonl:3: ``) prefixes each line.
    """
    from sceneman_cli.errors import JobFailed
    from sceneman_cli.language.ambiguity import ambiguities

    found = ambiguities(output)
    if strict and found:
        raise JobFailed(*(f"{where}{a.describe()} (--strict: name it more precisely)" for a in found))
    for ambiguity in found:
        warn(f"{where}{ambiguity.describe()}", quiet)


def reports_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Map expected failures to their exit status and one line per problem on stderr, no traceback
    (:func:`reporting.run_reporting_errors`)."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        result, status = run_reporting_errors(command, args, kwargs, passing=(typer.Exit, typer.Abort))
        if status:
            raise typer.Exit(status)
        return result

    return wrapper


def stderr_console():
    from rich.console import Console

    return Console(stderr=True, width=None if sys.stderr.isatty() else 140)


class _Step:
    """Advances a progress bar; ``print`` writes a line above it through the bar's own console."""

    def __init__(self, bar=None, task=None, quiet: bool = False):
        self.bar, self.task, self.quiet = bar, task, quiet

    def __call__(self, advance: float = 1, **fields: Any) -> None:
        if self.bar is not None:
            self.bar.update(self.task, advance=advance, **fields)

    def print(self, *objects: Any) -> None:
        if self.quiet:
            return
        console = self.bar.console if self.bar is not None else stderr_console()
        console.print(*objects)


@contextmanager
def progress(description: str, total: int | None, quiet: bool) -> Iterator[_Step]:
    """A rich progress bar on stderr when it is a terminal; silent when quiet or piped.

    Yields ``step(advance=1, **fields)``; fields such as ``completed`` or ``description`` update the bar,
    and ``step.print(...)`` prints a line (e.g. an epoch's scores) above the bar: one console, one live
    display.
    """
    if quiet or not sys.stderr.isatty():
        yield _Step(quiet=quiet)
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
        yield _Step(bar, bar.add_task(description, total=total))
