"""The scikit-learn estimator conventions every model of sceneman follows, in one mixin.

``__init__`` only stores hyperparameters; :meth:`Estimator.get_params` and :meth:`Estimator.set_params`
are derived from its signature (so ``sklearn.base.clone`` works); ``fit`` checks the hyperparameters
(:meth:`Estimator.check_params` raises :class:`~sceneman_cli.errors.ParameterError`), learns attributes
ending in ``_`` and returns ``self``; using an unfitted model raises :class:`NotFittedError`.
scikit-learn's own ``BaseEstimator`` would give the same, but importing scikit-learn takes over a second,
and the commands that only load a model must start at once.
"""

from __future__ import annotations

import inspect
import math
import numbers
from typing import Any

from sceneman_cli.errors import ParameterError

# numpy's and scikit-learn's generators take seeds from 0 to 2**32 - 1. (numpy is imported only where it
# is used: the commands read these bounds at start-up.)
MAX_SEED = 2**32 - 1


class NotFittedError(RuntimeError):
    """A model was used before ``fit`` (or its loader) gave it its learned attributes."""


class Estimator:
    """get_params / set_params / repr from the ``__init__`` signature, and the fitted-state check."""

    # How a model of this class gets its learned attributes, for the not-fitted message.
    _fitted_by = "fit()"

    @classmethod
    def _parameter_names(cls) -> list[str]:
        signature = inspect.signature(cls.__init__)
        return [
            name
            for name, p in signature.parameters.items()
            if name != "self" and p.kind == p.POSITIONAL_OR_KEYWORD
        ]

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyperparameters by name, as scikit-learn's ``BaseEstimator.get_params`` (``deep`` is
        accepted for compatibility: no sceneman estimator holds another)."""
        return {name: getattr(self, name) for name in self._parameter_names()}

    def set_params(self, **params: Any):
        """Set hyperparameters by name and return ``self``; an unknown name raises ParameterError.

        As in scikit-learn, this does not refit: call ``fit`` again for the new values to take effect.
        """
        names = self._parameter_names()
        for name, value in params.items():
            if name not in names:
                raise ParameterError(
                    f"invalid parameter {name!r} for {type(self).__name__}; valid: {', '.join(names)}"
                )
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        """The class and the hyperparameters that differ from their defaults, as scikit-learn prints."""
        defaults = inspect.signature(type(self).__init__).parameters
        shown = [f"{k}={v!r}" for k, v in self.get_params().items() if not _same(v, defaults[k].default)]
        return f"{type(self).__name__}({', '.join(shown)})"

    def check_params(self) -> None:
        """Raise a ParameterError naming every hyperparameter out of its range; ``fit`` calls it first,
        and a command calls it before reading its input."""
        raise NotImplementedError

    def learned_attributes(self) -> list[str]:
        """The names of what ``fit`` learned (public attributes ending in ``_``); empty before fit."""
        return [name for name in vars(self) if name.endswith("_") and not name.startswith("_")]

    def _check_fitted(self) -> None:
        if not self.learned_attributes():
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet; call {self._fitted_by} first"
            )


def _same(value: Any, default: Any) -> bool:
    if value is default:
        return True
    try:
        return type(value) is type(default) and bool(value == default)
    except (TypeError, ValueError):  # an array compares element by element
        return False


def _named(name: str, option: str) -> str:
    return f"{name} ({option})" if option else name


def integer_problem(name: str, value: Any, low: int, high: int, option: str = "") -> str | None:
    """The one-line problem of a hyperparameter that is not an integer from ``low`` to ``high``, or None.
    ``option`` names the command-line option that sets it."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool) and low <= value <= high:
        return None
    return f"{_named(name, option)} must be an integer from {low} to {high} (got {value!r})"


def number_problem(
    name: str, value: Any, low: float, high: float, option: str = "", low_open: bool = False
) -> str | None:
    """The one-line problem of a hyperparameter that is not a finite number within [low, high] (or
    (low, high] with ``low_open``), or None."""
    real = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if real and (value > low if low_open else value >= low) and value <= high:
        return None
    interval = f"> {low:g} and at most {high:g}" if low_open else f"from {low:g} to {high:g}"
    return f"{_named(name, option)} must be a number {interval} (got {value!r})"


def choice_problem(name: str, value: Any, choices: tuple[str, ...], option: str = "") -> str | None:
    """The one-line problem of a hyperparameter that is not one of ``choices``, or None."""
    if isinstance(value, str) and value in choices:
        return None
    return f"{_named(name, option)} must be one of {', '.join(choices)} (got {value!r})"


def random_state_problem(value: Any, option: str = "--seed") -> str | None:
    """None, a seed from 0 to ``MAX_SEED`` or a numpy Generator, as ``random_state`` takes."""
    import numpy as np

    if value is None or isinstance(value, np.random.Generator):
        return None
    return integer_problem("random_state", value, 0, MAX_SEED, option)


def raise_problems(*problems: str | None) -> None:
    """Raise a ParameterError of every problem found (one line each); nothing when all are None."""
    found = [p for p in problems if p]
    if found:
        raise ParameterError(*found)


def integer_seed(random_state: Any) -> int | None:
    """A seed for generators that take an integer (scikit-learn's, in sceneman's use): an int as it is,
    a numpy Generator's next draw, None as None."""
    import numpy as np

    if isinstance(random_state, np.random.Generator):
        return int(random_state.integers(2**31))
    return None if random_state is None else int(random_state)
