"""Messages on stderr and the mapping of failures to exit statuses, without typer: a command run without
the typer app (``sceneman qsr`` read directly, ``cli/qsr_plain.py``) reports exactly as one run through it."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import Any


def printable(text: str) -> str:
    """``text`` with control and formatting characters escaped, so a message stays one honest line.

    Object names and paths come from files: a raw newline would forge a second error line, an ANSI
    escape or a bidirectional override would rewrite the terminal.
    """

    def shown(ch: str) -> str:
        if ch.isprintable():
            return ch
        code = ord(ch)
        return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"

    return "".join(shown(ch) for ch in str(text))


def error_line(text: str) -> None:
    sys.stderr.write(f"sceneman: error: {printable(text)}\n")


def warn(text: str, quiet: bool = False) -> None:
    if not quiet:
        sys.stderr.write(f"sceneman: warning: {printable(text)}\n")


def info(text: str, quiet: bool = False) -> None:
    if not quiet:
        sys.stderr.write(f"{printable(text)}\n")


def _warning_line(message, category, filename, lineno, file=None, line=None, quiet=False) -> None:
    """A library's warning (numpy, scikit-learn, OpenCV's Python layer) as one ``sceneman: warning:`` line,
    without the source line Python's default format prints; nothing with ``--quiet``."""
    warn(f"{category.__name__}: {message}", quiet)


def run_reporting_errors(
    command: Callable[..., Any], args: tuple, kwargs: dict, passing: tuple[type[BaseException], ...] = ()
) -> tuple[Any, int]:
    """``command(*args, **kwargs)``'s result and exit status 0, or, for an expected failure, None and its
    status, with one line per problem on stderr and no traceback. ``passing``: exceptions left to the
    caller (typer's own exit)."""
    import warnings

    from sceneman_cli.errors import SceneManError

    quiet = bool(kwargs.get("quiet"))
    try:
        with warnings.catch_warnings():
            warnings.showwarning = functools.partial(_warning_line, quiet=quiet)
            return command(*args, **kwargs), 0
    except SceneManError as exc:
        for problem in exc.problems:
            error_line(problem)
        return None, int(exc.status)
    except KeyboardInterrupt:
        error_line("interrupted")
        return None, 130
    except BrokenPipeError:
        sys.stderr.close()  # the reader went away (e.g. `| head`); nothing more to say
        return None, 1
    except passing:
        raise
    except OSError as exc:  # a path the user gave cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        error_line(f"{where}{exc.strerror or exc}")
        return None, 2
    except Exception as exc:
        if os.environ.get("SCENEMAN_DEBUG"):
            raise
        error_line(f"internal error: {type(exc).__name__}: {exc} (set SCENEMAN_DEBUG=1 for the traceback)")
        return None, 1
