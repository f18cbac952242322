"""Qualitative spatial calculi behind a registry, vectorised over all ordered tuples and time steps.

Each calculus lives in its own module of this package and registers itself with :func:`register`; adding
a calculus touches one file. Beside them, ``base`` holds the trace, the calculus interface and the registry,
and ``output`` the formats results are written in. Semantics follow QSRlib 0.4.1 row for row
(``tests/test_qsr_conformance.py``).
"""

from sceneman_cli.qsr.base import (
    Calculus,
    QSRResult,
    Trace,
    calculus_names,
    compute,
    get_calculus,
    register,
)

__all__ = ["Calculus", "QSRResult", "Trace", "calculus_names", "compute", "get_calculus", "register"]
