"""Relation model files (YAML): one fitted cylindrical distribution per relation, with provenance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from sceneman_cli import __version__
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import display_name, write_atomic
from sceneman_cli.relation_catalog import BUILTIN, RELATIONS, RelationType
from sceneman_cli.relations.cylindrical import MAX_KAPPA, MAX_MIN_STD, CylindricalDistribution
from sceneman_cli.relations.frames import FrameKind, candidate_frames, paper_frame
from sceneman_cli.validation import raise_for

# 2 added each relation's frame and the scores it was chosen by; files of version 1 (no frame) still load,
# in the paper's frames, which is what they were fitted in.
SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)
MODEL_KIND = "sceneman.relations"

# Sane ranges for a model's numbers (relation units are reference sizes or initial distances, so a mean
# beyond 10^4 or a spread beyond 10^4 is a broken file, not a relation). Without them a file with
# kappa_phi: 1e300 or min_std: .inf loaded and gave densities of 1e150.
MAX_MEAN = 1e4
MAX_VARIANCE = 1e8
MAX_SAMPLES = 10**9


@dataclass(frozen=True)
class FrameChoice:
    """The frame a relation was fitted in, every candidate's leave-one-out score, and how it was chosen."""

    frame: FrameKind
    scores: dict[str, float | None]  # frame -> mean held-out log density per demonstration (log m^-3)
    method: str  # "leave-one-out", "default (...)", "only frame", "override", "schema 1 (paper frame)"


class Regularisation(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    min_std: float = Field(gt=0, le=MAX_MIN_STD)
    kappa_max: float = Field(gt=0, le=MAX_KAPPA)
    kappa_mle: float = Field(ge=0)
    kappa_bias_correction: str
    covariance_floored: bool
    kappa_capped: bool


class UserDefined(BaseModel):
    """How a user-defined relation was declared (absent for the twelve built-in relations)."""

    model_config = ConfigDict(extra="forbid")
    min_references: int = Field(ge=1, le=100)
    max_references: int | None = Field(default=None, ge=1, le=100)
    phrases: list[str] = Field(default_factory=list, max_length=50)


class FrameSelection(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    method: str
    score: Literal["leave-one-out log-likelihood per demonstration, log m^-3"] = (
        "leave-one-out log-likelihood per demonstration, log m^-3"
    )
    scores: dict[FrameKind, float | None]


class RelationEntry(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    type: RelationType
    user_defined: UserDefined | None = None
    samples: int = Field(ge=1, le=MAX_SAMPLES)
    mu_rh: tuple[float, float]
    sigma_rh: tuple[tuple[float, float], tuple[float, float]]
    mu_phi: float = Field(ge=-2 * math.pi, le=2 * math.pi)
    kappa_phi: float = Field(ge=0, le=MAX_KAPPA)
    regularisation: Regularisation
    frame: FrameKind | None = None  # required from schema 2 on
    frame_selection: FrameSelection | None = None

    @field_validator("mu_rh")
    @classmethod
    def _radius_is_a_distance(cls, mu):
        if mu[0] < 0:
            raise ValueError(f"mean radius must be >= 0 (got {mu[0]})")
        if max(abs(v) for v in mu) > MAX_MEAN:
            raise ValueError(f"means must be within ±{MAX_MEAN:g} (got {list(mu)})")
        return mu

    @field_validator("sigma_rh")
    @classmethod
    def _positive_definite(cls, sigma):
        matrix = np.asarray(sigma, dtype=float)
        if np.abs(matrix).max() > MAX_VARIANCE:
            raise ValueError(f"entries must be within ±{MAX_VARIANCE:g} (got {matrix.tolist()})")
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise ValueError(f"must be symmetric (got {matrix.tolist()})")
        eigenvalues = np.linalg.eigvalsh(matrix)
        # numerically positive definite: what scipy's multivariate normal accepts
        if eigenvalues.min() <= 1e-10 * max(1.0, abs(eigenvalues.max())):
            raise ValueError(f"must be positive definite (got {matrix.tolist()})")
        return sigma


class Provenance(BaseModel):
    model_config = ConfigDict(extra="forbid")
    dataset: str
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    demonstrations: int = Field(ge=0)
    sceneman: str


class RelationModelFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    schema_version: int
    kind: Literal["sceneman.relations"]
    provenance: Provenance
    relations: dict[str, RelationEntry]

    @field_validator("schema_version")
    @classmethod
    def _supported(cls, version: int) -> int:
        if version not in READABLE_VERSIONS:
            readable = ", ".join(str(v) for v in READABLE_VERSIONS)
            raise ValueError(f"unsupported schema version {version} (this sceneman reads {readable})")
        return version

    @model_validator(mode="after")
    def _known_relations(self) -> RelationModelFile:
        for rid, entry in self.relations.items():
            if entry.user_defined is not None:
                if rid in BUILTIN:
                    raise ValueError(f"relations.{rid}: is built in, it cannot be user_defined")
                continue  # registered by RelationModels.from_document
            if rid not in RELATIONS:
                raise ValueError(f"relations.{rid}: unknown relation; known: {', '.join(RELATIONS)}")
            if entry.type is not RELATIONS[rid].type:
                raise ValueError(
                    f"relations.{rid}.type: must be {RELATIONS[rid].type.value!r} (got {entry.type.value!r})"
                )
            if self.schema_version == 1 and (entry.frame or entry.frame_selection):
                raise ValueError(
                    f"relations.{rid}.frame: schema version 1 files have no frame; use version 2"
                )
            if self.schema_version >= 2 and entry.frame is None:
                raise ValueError(f"relations.{rid}.frame: required from schema version 2 on")
            allowed = candidate_frames(entry.type)
            if entry.frame is not None and entry.frame not in allowed:
                raise ValueError(
                    f"relations.{rid}.frame: {entry.frame.value!r} is not a frame for a {entry.type.value} "
                    f"relation (allowed: {', '.join(k.value for k in allowed)})"
                )
        return self


class RelationModels:
    """A set of fitted distributions keyed by relation id, plus where they came from."""

    def __init__(
        self,
        distributions: dict[str, CylindricalDistribution],
        provenance: dict,
        frames: dict[str, FrameChoice] | None = None,
    ):
        self.distributions = distributions
        self.provenance = provenance
        self.frames = {
            rid: (frames or {}).get(rid) or FrameChoice(paper_frame(RELATIONS[rid].type), {}, "paper frame")
            for rid in distributions
        }

    def frame(self, relation_id: str) -> FrameKind:
        return self.frames[relation_id].frame

    def __contains__(self, relation_id: str) -> bool:
        return relation_id in self.distributions

    def get(self, relation_id: str, source: str = "model") -> CylindricalDistribution:
        if relation_id not in self.distributions:
            fitted = ", ".join(self.distributions) or "none"
            shipped = default_model_path()
            has_it = relation_id in BUILTIN and shipped.exists()
            also = f" (the shipped {shipped.name} has it: give that model file too)" if has_it else ""
            raise InputError(
                f"{source}: has no model for relation {relation_id!r}; fitted relations: {fitted}{also}"
            )
        return self.distributions[relation_id]

    def to_document(self) -> dict:
        relations = {}
        for rid in sorted(self.distributions, key=list(RELATIONS).index):
            dist = self.distributions[rid]
            spec = RELATIONS[rid]
            relations[rid] = {"type": spec.type.value}
            if spec.user_defined:
                declared = spec.declaration()
                relations[rid]["user_defined"] = {
                    k: declared[k] for k in ("min_references", "max_references", "phrases")
                }
            relations[rid] |= {
                "samples": int(dist.n_samples_),
                "mu_rh": [float(v) for v in dist.mean_rh_],
                "sigma_rh": [[float(v) for v in row] for row in dist.cov_rh_],
                "mu_phi": float(dist.mu_phi_),
                "kappa_phi": float(dist.kappa_),
                "regularisation": {
                    k: (v if isinstance(v, (bool, str)) else float(v))
                    for k, v in dist.regularisation_.items()
                },
                "frame": self.frames[rid].frame.value,
                "frame_selection": {
                    "method": self.frames[rid].method,
                    "score": FrameSelection.model_fields["score"].default,
                    "scores": {
                        k: (None if v is None else float(v)) for k, v in self.frames[rid].scores.items()
                    },
                },
            }
        return {
            "schema_version": SCHEMA_VERSION,
            "kind": MODEL_KIND,
            "provenance": dict(self.provenance),
            "relations": relations,
        }

    def to_yaml(self) -> str:
        import yaml

        class Dumper(yaml.SafeDumper):
            """Mappings in block style, lists of numbers on one line."""

        Dumper.add_representer(
            list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True)
        )
        header = "# sceneman relation models: cylindrical distributions fitted by `sceneman fit`\n"
        return header + yaml.dump(
            self.to_document(), Dumper=Dumper, sort_keys=False, default_flow_style=False, width=120
        )

    def save(self, path: str | Path) -> None:
        write_atomic(path, self.to_yaml())

    @classmethod
    def from_document(cls, document: object, source: str) -> RelationModels:
        try:
            parsed = RelationModelFile.model_validate(document)
        except ValidationError as exc:
            raise_for(exc, source)
        from sceneman_cli.relation_catalog import declare_relation

        for rid, entry in parsed.relations.items():
            if entry.user_defined is not None:
                u = entry.user_defined
                try:
                    declare_relation(rid, entry.type, u.min_references, u.max_references, u.phrases)
                except InputError as exc:
                    raise InputError(f"{source}: relations.{rid}: {exc.problems[0]}") from None
        frames = {
            rid: FrameChoice(
                entry.frame or paper_frame(entry.type),
                {k.value: v for k, v in entry.frame_selection.scores.items()}
                if entry.frame_selection
                else {},
                entry.frame_selection.method if entry.frame_selection else "schema 1 (paper frame)",
            )
            for rid, entry in parsed.relations.items()
        }
        distributions = {
            rid: CylindricalDistribution.from_parameters(
                entry.mu_rh,
                entry.sigma_rh,
                entry.mu_phi,
                entry.kappa_phi,
                n_samples=entry.samples,
                regularisation=entry.regularisation.model_dump(),
                min_std=entry.regularisation.min_std,
                kappa_max=entry.regularisation.kappa_max,
            )
            for rid, entry in parsed.relations.items()
        }
        return cls(distributions, parsed.provenance.model_dump(), frames)

    @classmethod
    def merged(cls, parts: list[tuple[RelationModels, str]]) -> RelationModels:
        """One model set from several files (user-defined relations beside the shipped twelve); a relation
        fitted in two of them is an error naming both."""
        if len(parts) == 1:
            return parts[0][0]
        owner: dict[str, str] = {}
        distributions, frames = {}, {}
        for models, source in parts:
            for rid, distribution in models.distributions.items():
                if rid in owner:
                    raise InputError(f"relation {rid!r} is fitted in both {owner[rid]} and {source}; "
                                     "give each relation in one model file")  # fmt: skip
                owner[rid] = source
                distributions[rid], frames[rid] = distribution, models.frames[rid]
        provenance = {"merged": [{"model": source, **models.provenance} for models, source in parts]}
        return cls(distributions, provenance, frames)

    @classmethod
    def load_all(cls, paths: list[str | Path]) -> RelationModels:
        """:meth:`load` each file and :meth:`merged` them."""
        return cls.merged([(cls.load(path), display_name(path)) for path in paths])

    @classmethod
    def load(cls, path: str | Path) -> RelationModels:
        from sceneman_cli.fileio import load_yaml

        source = display_name(path)
        document = load_yaml(path)
        if not isinstance(document, dict):
            raise InputError(
                f"{source}: expected a YAML mapping with schema_version, kind, provenance, relations"
            )
        return cls.from_document(document, source)


def default_model_path() -> Path:
    """The shipped default model (regenerated by ``make models``)."""
    return Path(__file__).resolve().parents[2] / "datasets" / "relations.yaml"


def provenance_for(dataset: str | Path, sha256: str, demonstrations: int) -> dict:
    return {
        "dataset": Path(dataset).as_posix() if str(dataset) != "-" else "<stdin>",
        "sha256": sha256,
        "demonstrations": demonstrations,
        "sceneman": __version__,
    }
