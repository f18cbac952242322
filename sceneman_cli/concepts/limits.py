"""Caps and ranges of the spatial-concept commands, in one place (and light: the CLI's options and help
read them without importing numpy).

Beyond them the sampler's sums and log densities over- or underflow (alpha = 1e-320 divides by zero,
psi0 = 1e308 overflows its inverse, a position of 1e200 m squares to infinity), or its dense
(steps x concepts) matrices exhaust memory.
"""

from __future__ import annotations

# The step format: a map of 2,000 km, a weight (a confidence or a count of one detection) of a million,
# and a step index of a 64-bit integer.
MAX_COORDINATE = 1e6
MAX_WEIGHT = 1e6
MAX_T = 2**63 - 1

# The sampler (`concepts fit`).
MAX_CONCEPTS = 1000  # the truncation level L
MAX_ITERATIONS = 100_000
MAX_CHAINS = 100  # chains of one fit (the highest log joint is kept)
MAX_SPLIT_MERGE = 10_000  # split-merge proposals per sweep
MAX_CELLS = 20_000_000  # steps x L (or L x labels, L x tokens) in one dense matrix: 160 MB of float64
PRIOR_RANGE = (1e-6, 1e6)  # alpha, beta, gamma, kappa0, psi0
MAX_NU0 = 1e6
MAX_OBJECT_WEIGHT = 1e3

# The model file: all its arrays together (400 MB of float64); a fitted model holds L x (labels + words)
# numbers and one per step, far fewer. A damaged .npy header declaring 2^40 elements is refused.
MAX_MODEL_ELEMENTS = 50_000_000
# The spread of a concept's position Gaussian: a fitted model's lie far inside these bounds, which keep
# the queries' quadratic forms finite anywhere on the map.
MIN_VARIANCE, MAX_VARIANCE = 1e-15, 1e15
