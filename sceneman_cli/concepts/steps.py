"""Robot steps (JSONL, one step per line) and their conversion to the arrays the sampler works on.

Numbers must be JSON numbers (strict: ``"x": "1"`` is refused, not read as 1).

A step is ``{"t", "x", "y", "theta" | "sin"+"cos" | null, "objects", "words", "place"?}``; extra fields are
ignored. ``objects`` is a ``{label: weight}`` mapping (a classifier's probabilities), a list of labels (a
detector's bag), a list of ``{"label", "depth", "weight"?}`` detections, or null (no camera). ``words`` is
a list of utterances (whitespace-tokenised, case-folded: the text is never parsed) or null.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Strict,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from sceneman_cli.concepts.limits import MAX_COORDINATE, MAX_T, MAX_WEIGHT
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import display_name, parse_json, read_text

# Eq. 11 of the paper: weight(d) = exp(-zeta d / (D - d)), zero from D metres on.
DEPTH_HORIZON = 4.0
DEPTH_DAMPING = 0.7


_ON_THE_MAP = {"minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE}


class Detection(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    label: str = Field(min_length=1)
    depth: float | None = Field(default=None, ge=0, strict=True, description="Distance to the object (m).")
    weight: float = Field(
        default=1.0,
        ge=0,
        strict=True,
        description="Confidence or count of this detection.",
        json_schema_extra={"maximum": MAX_WEIGHT},
    )

    @field_validator("weight")
    @classmethod
    def _weight(cls, value: float) -> float:
        if value > MAX_WEIGHT:
            raise ValueError(f"must be at most {MAX_WEIGHT:g} (got {value:g})")
        return value


def _objects_form(value) -> str | None:
    """Which of the three forms ``objects`` takes, so that an error names only that form's problem."""
    if isinstance(value, dict):
        return "weights"
    if isinstance(value, list):
        return "detections" if any(isinstance(v, (dict, Detection)) for v in value) else "labels"
    return None  # anything else fails against every form


Objects = Annotated[
    Annotated[dict[str, Annotated[float, Strict()]], Tag("weights")]
    | Annotated[list[str], Tag("labels")]
    | Annotated[list[Detection], Tag("detections")],
    Discriminator(
        _objects_form,
        custom_error_type="objects_form",
        custom_error_message="expected {label: weight}, [labels] or [{label, depth}]",
    ),
]


class Step(BaseModel):
    """One step of a robot's log: its pose, what it saw and what it heard."""

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    t: int = Field(
        strict=True, description="Step index (a 64-bit integer); unique within a file.",
        json_schema_extra={"minimum": -MAX_T - 1, "maximum": MAX_T},
    )  # fmt: skip
    x: float = Field(strict=True, description="Position (m, map frame).", json_schema_extra=_ON_THE_MAP)
    y: float = Field(strict=True, description="Position (m, map frame).", json_schema_extra=_ON_THE_MAP)
    theta: float | None = Field(
        default=None, strict=True, description="Heading (rad, 0 along +x, pi/2 along +y)."
    )
    sin: float | None = Field(
        default=None, strict=True, description="sin(theta), with cos, instead of theta."
    )
    cos: float | None = Field(
        default=None, strict=True, description="cos(theta), with sin, instead of theta."
    )
    objects: Objects | None = Field(
        default=None, description="{label: weight}, [labels] or [{label, depth, weight}]; null: no camera."
    )
    words: list[str] | None = Field(default=None, description="Utterances heard here; null: none.")
    place: str | None = Field(default=None, description="True place, when known (used by `eval` only).")

    @field_validator("t")
    @classmethod
    def _64_bits(cls, value: int) -> int:
        if not -MAX_T - 1 <= value <= MAX_T:
            digits = str(value)
            shown = digits if len(digits) <= 24 else f"{digits[:20]}... ({len(digits)} digits)"
            raise ValueError(f"must fit in 64 bits, -2^63 to 2^63-1 (got {shown})")
        return value

    @field_validator("x", "y")
    @classmethod
    def _on_the_map(cls, value: float) -> float:
        if abs(value) > MAX_COORDINATE:
            raise ValueError(f"must be within ±{MAX_COORDINATE:g} m (got {value!r})")
        return value

    @field_validator("objects")
    @classmethod
    def _weights(cls, value):
        if isinstance(value, dict):
            for label, weight in value.items():
                if not label:
                    raise ValueError("object labels must not be empty")
                if weight < 0:
                    raise ValueError(f"weight of {label!r} must be >= 0 (got {weight})")
                if weight > MAX_WEIGHT:
                    raise ValueError(f"weight of {label!r} must be at most {MAX_WEIGHT:g} (got {weight:g})")
        if isinstance(value, list) and any(isinstance(v, str) and not v for v in value):
            raise ValueError("object labels must not be empty")
        return value

    @model_validator(mode="after")
    def _heading(self) -> Step:
        if (self.sin is None) != (self.cos is None):
            raise ValueError("sin and cos go together (give both, or theta)")
        if self.sin is not None:
            if self.theta is not None:
                raise ValueError("give theta or sin/cos, not both")
            if abs(math.hypot(self.sin, self.cos) - 1.0) > 0.05:
                raise ValueError(f"sin^2 + cos^2 must be 1 (got sin {self.sin}, cos {self.cos})")
        return self

    def heading(self) -> tuple[float, float] | None:
        """(sin, cos) of the heading, or None when the step has none."""
        if self.theta is not None:
            return math.sin(self.theta), math.cos(self.theta)
        if self.sin is not None:
            norm = math.hypot(self.sin, self.cos)
            return self.sin / norm, self.cos / norm
        return None

    def detections(self) -> list[Detection]:
        if self.objects is None:
            return []
        if isinstance(self.objects, dict):
            return [Detection(label=k, weight=v) for k, v in self.objects.items()]
        return [Detection(label=o) if isinstance(o, str) else o for o in self.objects]


def depth_weight(
    depth: float | None, horizon: float = DEPTH_HORIZON, damping: float = DEPTH_DAMPING
) -> float:
    """Eq. 11; a detection without depth keeps weight 1, one at or beyond the horizon gets 0."""
    if depth is None:
        return 1.0
    if depth >= horizon:
        return 0.0
    return math.exp(-damping * depth / (horizon - depth))


def tokens(utterance: str) -> list[str]:
    return utterance.casefold().split()


def phrase_key(utterance: str) -> str:
    """The canonical form of an utterance: its case-folded tokens joined by single spaces."""
    return " ".join(tokens(utterance))


def read_steps(path: str | Path) -> list[Step]:
    """Read and validate a JSONL step file ('-' for stdin); errors name the line and the field."""
    return parse_steps(read_text(path), display_name(path))


def parse_steps(text: str, source: str) -> list[Step]:
    """Validate JSONL step text; ``source`` names it in the errors."""
    from sceneman_cli.validation import problems_from

    steps, problems, seen = [], [], {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        data = parse_json(line, f"{source}:{number}")
        if not isinstance(data, dict):
            problems.append(f"{source}:{number}: a step is a JSON object (got {type(data).__name__})")
            continue
        try:
            step = Step.model_validate(data)
        except ValidationError as exc:
            problems.extend(problems_from(exc, f"{source}:{number}"))
            continue
        if step.t in seen:
            problems.append(f"{source}:{number}: t: {step.t} repeats line {seen[step.t]}; t must be unique")
        seen[step.t] = number
        steps.append(step)
        if len(problems) >= 20:
            break
    if problems:
        raise InputError(*problems[:20])
    if not steps:
        raise InputError(f"{source}: no steps (expected one JSON object per line)")
    return steps


@dataclass
class StepArrays:
    """The steps as arrays: what the sampler, the estimators and the evaluation read."""

    t: np.ndarray  # (N,) int
    position: np.ndarray  # (N, 4): x, y, sin, cos (sin, cos are 0 where the heading is missing)
    has_heading: np.ndarray  # (N,) bool
    objects: object  # scipy.sparse CSR (N, I) of (fractional) counts
    words: object  # scipy.sparse CSR (N, V) of token counts
    labels: list[str]  # object vocabulary (I)
    vocabulary: list[str]  # word tokens (V)
    phrases: list[str | None]  # (N) the first utterance of each step, canonical form, or None
    places: list[str | None]  # (N) true places when given
    ignored: dict[str, float] = field(default_factory=dict)  # labels / tokens outside a fixed vocabulary

    @property
    def n(self) -> int:
        return len(self.t)


def to_arrays(
    steps: list[Step],
    labels: list[str] | None = None,
    vocabulary: list[str] | None = None,
    depth_weighting: bool = True,
    depth_horizon: float = DEPTH_HORIZON,
    depth_damping: float = DEPTH_DAMPING,
) -> StepArrays:
    """Build the arrays; with ``labels``/``vocabulary`` given (a fitted model's), others are ignored."""
    import scipy.sparse as sp

    fixed_labels, fixed_words = labels is not None, vocabulary is not None
    label_index = {k: i for i, k in enumerate(labels or [])}
    word_index = {k: i for i, k in enumerate(vocabulary or [])}
    ignored: dict[str, float] = {}
    o_rows, o_cols, o_vals, w_rows, w_cols = [], [], [], [], []
    position = np.zeros((len(steps), 4))
    has_heading = np.zeros(len(steps), dtype=bool)
    for row, step in enumerate(steps):
        position[row, :2] = step.x, step.y
        heading = step.heading()
        if heading is not None:
            position[row, 2:] = heading
            has_heading[row] = True
        for det in step.detections():
            weight = det.weight * (
                depth_weight(det.depth, depth_horizon, depth_damping) if depth_weighting else 1
            )
            if det.label not in label_index:
                if fixed_labels:
                    ignored[f"object {det.label}"] = ignored.get(f"object {det.label}", 0) + 1
                    continue
                label_index[det.label] = len(label_index)
            if weight > 0:
                o_rows.append(row)
                o_cols.append(label_index[det.label])
                o_vals.append(weight)
        for utterance in step.words or []:
            for token in tokens(utterance):
                if token not in word_index:
                    if fixed_words:
                        ignored[f"word {token}"] = ignored.get(f"word {token}", 0) + 1
                        continue
                    word_index[token] = len(word_index)
                w_rows.append(row)
                w_cols.append(word_index[token])
    n = len(steps)
    objects = sp.csr_matrix((o_vals, (o_rows, o_cols)), shape=(n, len(label_index)), dtype=float)
    words = sp.csr_matrix((np.ones(len(w_rows)), (w_rows, w_cols)), shape=(n, len(word_index)), dtype=float)
    objects.sum_duplicates()
    words.sum_duplicates()
    return StepArrays(
        t=np.array([s.t for s in steps], dtype=np.int64),
        position=position,
        has_heading=has_heading,
        objects=objects,
        words=words,
        labels=list(label_index),
        vocabulary=list(word_index),
        phrases=[phrase_key(s.words[0]) if s.words else None for s in steps],
        places=[s.place for s in steps],
        ignored=ignored,
    )


def split_steps(
    records: list[dict], fraction: float, seed: int, keep_steps: bool = False
) -> tuple[list[dict], list[dict]]:
    """(training, held-out) records, each kept as read: a seeded share of the word steps is held out."""
    named = [i for i, r in enumerate(records) if r.get("words")]
    if not named:
        raise InputError("no step has words: nothing to hold out")
    rng = np.random.default_rng(seed)
    held = set(rng.choice(named, size=int(round(fraction * len(named))), replace=False).tolist())
    train = [
        {**r, "words": None} if i in held else r for i, r in enumerate(records) if keep_steps or i not in held
    ]
    return train, [records[i] for i in sorted(held)]


def write_steps(steps: list[dict]) -> str:
    """JSONL text of step dictionaries (compact, one per line)."""
    import json

    return "".join(json.dumps(s, separators=(",", ":")) + "\n" for s in steps)
