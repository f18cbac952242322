"""Exceptions that map to exit statuses and one-line messages (no tracebacks for expected failures)."""

from __future__ import annotations

from enum import IntEnum


class ExitStatus(IntEnum):
    OK = 0
    FAILED = 1  # the job could not be done, e.g. no feasible placement
    BAD_INPUT = 2  # bad usage or bad input


class SceneManError(Exception):
    """An expected failure. ``problems`` holds one line per problem; ``status`` is the exit status."""

    status: ExitStatus = ExitStatus.FAILED

    def __init__(self, *problems: str):
        if not problems:
            raise ValueError("SceneManError needs at least one problem line")
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class InputError(SceneManError):
    """The user's input (a file, a field, an option) is invalid."""

    status = ExitStatus.BAD_INPUT


class ParameterError(InputError, ValueError):
    """An estimator's hyperparameter is out of its range (raised by ``fit``): one line for the CLI, and a
    ValueError, as scikit-learn's parameter checks raise."""


class JobFailed(SceneManError):
    """The input is valid but the job cannot be done (e.g. nothing feasible)."""

    status = ExitStatus.FAILED
