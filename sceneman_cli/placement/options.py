"""The options of a placement request and their one definition: feasibility parameters, the number of
candidates, and the rule that a request is either a command or a relation with its target and references.
Light (no numpy), so that the command line reads its defaults from here."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sceneman_cli.errors import InputError

DEFAULT_SAMPLES = 1000
MAX_SAMPLES = 1_000_000
# A clearance or settle distance beyond a metre is no longer a tolerance: with --clearance 1e300 the
# broad phase overflowed and collision checking silently stopped.
MAX_TOLERANCE = 1.0


@dataclass(frozen=True)
class FeasibilityParams:
    clearance: float = 0.005
    settle_tolerance: float = 0.03
    contact_tolerance: float = 0.002
    stability_margin: float = 0.01
    min_support: float = 0.6

    def margin_for(self, footprint_width: float) -> float:
        """The centre-of-mass margin for a footprint this wide: the set margin, at most a quarter of it."""
        return min(self.stability_margin, footprint_width / 4.0)

    def __post_init__(self) -> None:
        for name, zero_allowed in (
            ("clearance", True),
            ("settle_tolerance", False),
            ("contact_tolerance", True),
        ):
            value = getattr(self, name)
            positive = value >= 0 if zero_allowed else value > 0
            if not (math.isfinite(value) and positive and value <= MAX_TOLERANCE):
                rule = f"{'>=' if zero_allowed else '>'} 0 and <= {MAX_TOLERANCE:g} m"
                raise InputError(f"--{name.replace('_', '-')}: must be {rule} (got {value})")
        margin = self.stability_margin
        if not (math.isfinite(margin) and 0 <= margin <= MAX_TOLERANCE):
            raise InputError(f"--stability-margin: must be >= 0 and <= {MAX_TOLERANCE:g} m (got {margin})")
        if not (math.isfinite(self.min_support) and 0 <= self.min_support <= 1):
            raise InputError(f"--min-support: must be in [0, 1] (got {self.min_support})")


def check_samples(samples: int) -> None:
    if not 1 <= samples <= MAX_SAMPLES:
        raise InputError(f"--samples: must be from 1 to {MAX_SAMPLES} (got {samples})")


def request_form_problem(
    command, relation, target, references, names: tuple[str, str, str, str]
) -> str | None:
    """Why this is not a request (a command, or a relation with a target and references), or None.

    ``names`` are how the caller spells the four parts: options, keyword arguments or JSON fields.
    """
    command_name, *structured_names = names
    structured = [relation, target, references]
    if command is not None and any(v is not None and v != [] for v in structured):
        return f"give either {command_name} or {'/'.join(structured_names)}, not both"
    if command is None:
        missing = [name for name, value in zip(structured_names, structured, strict=True) if not value]
        if missing:
            return f"give {command_name}, or {', '.join(missing)}"
    return None
