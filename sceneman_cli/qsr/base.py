"""The trace every calculus reads, the calculus interface and the registry."""

from __future__ import annotations

import importlib
import itertools
import math
import pkgutil
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sceneman_cli.errors import InputError


@dataclass(frozen=True)
class Trace:
    """States of the same ``names`` objects over ``T`` time steps; every array is ``(T, n)``.

    ``x, y`` (and ``z``) are the centres; ``xsize, ysize`` the axis-aligned footprint extents, None for
    point objects (their boxes are then degenerate, as in QSRlib). ``present`` (T, n) marks the states an
    object was seen in (None: every object in every state); an absent object's values are placeholders.
    """

    names: tuple[str, ...]
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray | None = None
    xsize: np.ndarray | None = None
    ysize: np.ndarray | None = None
    present: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        return self.x.shape[0]

    def boxes_2d(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Footprints as (x_min, y_min, x_max, y_max), computed as centre -/+ size/2 like QSRlib."""
        half_x = self.xsize / 2 if self.xsize is not None else np.zeros_like(self.x)
        half_y = self.ysize / 2 if self.ysize is not None else np.zeros_like(self.y)
        return self.x - half_x, self.y - half_y, self.x + half_x, self.y + half_y


@dataclass(frozen=True)
class QSRResult:
    """``codes[t, k]`` indexes ``relations`` for ``tuples[k]`` (indices into ``names``) at step t; where
    ``valid[t, k]`` is False (an object of the tuple was absent) there is no relation."""

    calculus: str
    names: tuple[str, ...]
    tuples: np.ndarray
    codes: np.ndarray
    relations: tuple[str, ...]
    valid: np.ndarray | None = None

    def labels(self) -> np.ndarray:
        return np.asarray(self.relations, dtype=object)[self.codes]

    def tuple_names(self) -> list[tuple[str, ...]]:
        return [tuple(self.names[i] for i in row) for row in self.tuples]


class Calculus:
    """One qualitative calculus: its id, arity, relation set and one vectorised compute method.

    ``compute(trace, tuples)`` receives the index tuples (``(P, arity)``) and returns integer codes
    ``(T, P)`` into :attr:`relations`.
    """

    id: ClassVar[str]
    arity: ClassVar[int]
    relations: tuple[str, ...] = ()

    def compute(self, trace: Trace, tuples: np.ndarray) -> np.ndarray:
        raise NotImplementedError


_REGISTRY: dict[str, type[Calculus]] = {}
_DISCOVERED: list[bool] = []
_NOT_CALCULI = {"base", "output"}  # the package's other modules


def register(cls: type[Calculus]) -> type[Calculus]:
    _REGISTRY[cls.id] = cls
    return cls


def _load_all() -> None:
    """Import every calculus module of the package once (each registers itself)."""
    if _DISCOVERED:
        return
    _DISCOVERED.append(True)
    import sceneman_cli.qsr as package

    for module in pkgutil.iter_modules(package.__path__):
        if module.name not in _NOT_CALCULI and not module.name.startswith("_"):
            importlib.import_module(f"{package.__name__}.{module.name}")


def calculus_names() -> list[str]:
    _load_all()
    return sorted(_REGISTRY)


def get_calculus(name: str, **params: Any) -> Calculus:
    """An instance of the calculus ``name`` with its parameters (e.g. argd's ``thresholds``)."""
    _load_all()
    if name not in _REGISTRY:
        raise InputError(f"unknown calculus {name!r}; known: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name](**params)


BOUNDARY_TOLERANCE = 1e-9


def near_integer(values: np.ndarray, tolerance: float = BOUNDARY_TOLERANCE) -> np.ndarray:
    """Where ``values`` lie within ``tolerance`` of an integer: sector boundaries that need exact arithmetic.

    numpy's SIMD ``arctan2`` may differ from the C library's ``math.atan2`` in the last bit, which moves a
    point lying exactly on a sector boundary into the neighbouring sector; such entries are recomputed with
    ``math`` so the result is the same as QSRlib's, bit for bit.
    """
    return np.abs(values - np.rint(values)) < tolerance


_ATAN2 = np.frompyfunc(math.atan2, 2, 1)
_SIN = np.frompyfunc(math.sin, 1, 1)


def libm_atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``math.atan2`` elementwise (the C library's, as QSRlib uses), for the few entries that need it."""
    return _ATAN2(y, x).astype(float)


def libm_sin(x: np.ndarray) -> np.ndarray:
    return _SIN(x).astype(float)


def ordered_tuples(n: int, arity: int) -> np.ndarray:
    """Every ordered tuple of distinct objects, in QSRlib's order (itertools.permutations: lexicographic),
    built in numpy rather than as a list of Python tuples."""
    grid = np.indices((n,) * arity, dtype=np.intp).reshape(arity, -1).T  # lexicographic
    distinct = np.ones(len(grid), dtype=bool)
    for a, b in itertools.combinations(range(arity), 2):
        distinct &= grid[:, a] != grid[:, b]
    return np.ascontiguousarray(grid[distinct])


def tuples_per_state(n_objects: int, arity: int) -> int:
    """How many ordered tuples of distinct objects a calculus of ``arity`` relates at each time step."""
    return math.perm(n_objects, arity)


def compute(trace: Trace, calculus: Calculus) -> QSRResult:
    tuples = ordered_tuples(len(trace.names), calculus.arity)
    if len(tuples) == 0:
        codes = np.zeros((trace.n_steps, 0), dtype=np.intp)
    else:
        codes = calculus.compute(trace, tuples)
    valid = None
    if trace.present is not None:
        valid = np.ones(codes.shape, dtype=bool)
        for column in range(tuples.shape[1] if len(tuples) else 0):
            valid &= trace.present[:, tuples[:, column]]
    return QSRResult(calculus.id, trace.names, tuples, codes, tuple(calculus.relations), valid)
