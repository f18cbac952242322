"""Demonstration datasets (JSONL): one before/after pair per line, with the geometry that fitting needs.

A line stores the relation, target and references, both scenes' relevant objects (target and references),
and the frame geometry (merged reference AABB at t0, the target's bottom-projected centroid at t0 and t1
and its size), so that ``fit`` needs neither the scene files nor their meshes.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import append_lines, folder_lock, parse_json, read_text
from sceneman_cli.relation_catalog import RELATIONS, get_relation
from sceneman_cli.scene.model import RelationId, Scene, SceneObject, Vector3, load_scene
from sceneman_cli.validation import raise_for

DATASET_VERSION = 1
# A target that moved less than this (m) did not move; other objects moving more than this get a warning.
# Camera capture localises an object to 1-3 mm (docs/camera.md, "Accuracy"), so smaller motions are
# measurement noise, and a person carrying out an instruction moves the target by centimetres.
MIN_TARGET_MOTION = 5e-3
OTHER_MOTION_WARNING = 1e-2
# A person rearranging a table moves an object centimetres to a metre or two; a longer move is warned
# about and one beyond MAX_TARGET_MOTION (a typo such as 9999 for 0.9999) is refused.
FAR_MOTION_WARNING = 2.0
MAX_TARGET_MOTION = 10.0


class FrameGeometry(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    reference_aabb: tuple[Vector3, Vector3]
    target_bottom_before: Vector3
    target_bottom_after: Vector3
    # the target's AABB extents at t0 (for the size-aware frame); absent in datasets ingested before it
    target_size: Vector3 | None = None

    @field_validator("target_size")
    @classmethod
    def _positive(cls, size):
        if size is not None and not all(v > 0 for v in size):
            raise ValueError(f"must be > 0 on every axis (got {list(size)})")
        return size

    @field_validator("reference_aabb")
    @classmethod
    def _ordered(cls, box):
        if not all(low < high for low, high in zip(*box, strict=True)):
            raise ValueError(f"needs lower < upper on every axis (got {[list(c) for c in box]})")
        return box


class Demonstration(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    version: Literal[1] = DATASET_VERSION
    id: str
    relation: RelationId
    target: str
    references: list[str] = Field(min_length=1)
    geometry: FrameGeometry
    before: list[SceneObject]
    after: list[SceneObject]
    source: dict[str, str]

    @model_validator(mode="after")
    def _reference_count(self) -> Demonstration:
        return _with_valid_reference_count(self)


def _with_valid_reference_count(record):
    """``record`` unchanged if its relation accepts its number of references (a validator's result)."""
    problem = RELATIONS[record.relation].reference_count_problem(len(record.references))
    if problem:
        raise ValueError(problem)
    return record


class FitRecord(BaseModel):
    """What ``fit`` reads of a demonstration line: everything but the before/after scenes (``ingest``
    validated those), parsed straight from the JSON text."""

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    version: Literal[1] = DATASET_VERSION
    id: str
    relation: RelationId
    target: str
    references: list[str] = Field(min_length=1)
    geometry: FrameGeometry
    source: dict[str, str] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _reference_count(self) -> FitRecord:
        return _with_valid_reference_count(self)


class RelationDeclaration(BaseModel):
    """A dataset line declaring a user-defined relation; it must come before the relation's demonstrations."""

    model_config = ConfigDict(extra="forbid")
    version: Literal[1] = DATASET_VERSION
    declare: Literal["relation"]
    id: str
    type: str
    min_references: int = Field(default=1, ge=1, le=100)
    max_references: int | None = Field(default=None, ge=1, le=100)
    phrases: list[str] = Field(default_factory=list, max_length=50)

    @classmethod
    def of(cls, spec) -> RelationDeclaration:
        return cls(declare="relation", **spec.declaration())

    def register(self):
        from sceneman_cli.relation_catalog import declare_relation

        return declare_relation(self.id, self.type, self.min_references, self.max_references, self.phrases)


class DemoSpec(BaseModel):
    """``demo.json`` of a recorded demonstration folder."""

    model_config = ConfigDict(extra="forbid")
    relation: str
    target: str = Field(min_length=1)
    references: list[str] = Field(min_length=1)
    instruction: str | None = None  # the command shown to the demonstrator (``sceneman collect``)


@dataclass
class IngestReport:
    added: list[Demonstration] = field(default_factory=list)
    duplicates: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _demo_id(relation: str, target: str, references: list[str], geometry: FrameGeometry) -> str:
    # the references form one merged box, so their order does not make another demonstration
    canonical = json.dumps(
        {
            "relation": relation,
            "target": target,
            "references": sorted(references),
            "geometry": geometry.model_dump(exclude_none=True),  # older records keep their ids
        },
        sort_keys=True,
    )
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def demonstration_from_scenes(
    before: Scene,
    after: Scene,
    relation: str,
    target: str,
    references: list[str],
    sources: tuple[str, str],
    dataset_dir: Path,
) -> tuple[Demonstration, list[str]]:
    """Check one before/after pair and build its dataset record; returns it with any warnings.

    Mesh paths in the record are relative to ``dataset_dir``, the folder of the dataset file.
    """
    from sceneman_cli.relations.frames import RelationFrame
    from sceneman_cli.scene.geometry import aabb_of, bottom_centroid, reference_aabb

    label = f"{sources[0]} -> {sources[1]}"
    spec = get_relation(relation)
    problems = []
    count_problem = spec.reference_count_problem(len(references))
    if count_problem:
        problems.append(f"{label}: {count_problem}")
    if len(set(references)) != len(references):
        problems.append(f"{label}: references repeat an object ({', '.join(references)})")
    if target in references:
        problems.append(f"{label}: target {target!r} is also a reference")
    for scene, name in ((before, sources[0]), (after, sources[1])):
        for oid in [target, *references]:
            if oid not in scene.ids():
                problems.append(f"{name}: unknown object id {oid!r}; objects are: {', '.join(scene.ids())}")
    missing = sorted(set(before.ids()) ^ set(after.ids()))
    if missing:
        problems.append(
            f"{label}: the two scenes must hold the same objects (differ in: {', '.join(missing)})"
        )
    if problems:
        raise InputError(*problems)
    if not before.get(target).movable:
        raise InputError(f"{sources[0]}: target {target!r} is not movable (movable: false)")

    moved_by = {
        oid: float(np.linalg.norm(np.subtract(after.get(oid).position, before.get(oid).position)))
        for oid in before.ids()
    }
    if moved_by[target] < MIN_TARGET_MOTION:
        raise InputError(f"{label}: target {target!r} did not move ({moved_by[target] * 1000:.2f} mm)")
    if moved_by[target] > MAX_TARGET_MOTION:
        raise InputError(
            f"{label}: target {target!r} moved {moved_by[target]:.1f} m; a demonstration moves it at most "
            f"{MAX_TARGET_MOTION:g} m (check the after scene's position)"
        )
    warnings = [
        f"{label}: {oid!r} also moved by {dist * 100:.1f} cm; only the target's motion is learned"
        for oid, dist in moved_by.items()
        if oid != target and dist > OTHER_MOTION_WARNING
    ]
    if moved_by[target] > FAR_MOTION_WARNING:
        warnings.append(
            f"{label}: target {target!r} moved {moved_by[target]:.1f} m, unusually far for a demonstration"
        )

    box = reference_aabb(before, references)
    bottom_before = bottom_centroid(before, before.get(target))
    bottom_after = bottom_centroid(after, after.get(target))
    try:
        frame = RelationFrame.build(spec.type, box, bottom_before)
    except InputError as exc:
        raise InputError(f"{label}: {exc.problems[0]}") from None
    if not np.all(np.isfinite(frame.to_cylindrical(bottom_after))):
        raise InputError(f"{label}: the target's position has no finite coordinates in the relation's frame")
    geometry = FrameGeometry(
        reference_aabb=box.to_list(),
        target_bottom_before=bottom_before.tolist(),
        target_bottom_after=bottom_after.tolist(),
        target_size=aabb_of(before, before.get(target)).size.tolist(),
    )
    relevant = [target, *references]
    record = Demonstration(
        id=_demo_id(relation, target, references, geometry),
        relation=relation,
        target=target,
        references=references,
        geometry=geometry,
        before=[_rebased(before, before.get(oid), dataset_dir) for oid in relevant],
        after=[_rebased(after, after.get(oid), dataset_dir) for oid in relevant],
        source={"before": sources[0], "after": sources[1]},
    )
    return record, warnings


def _rebased(scene: Scene, obj: SceneObject, base: Path) -> SceneObject:
    from sceneman_cli.scene.model import MeshGeometry, relative_path

    if not isinstance(obj.geometry, MeshGeometry):
        return obj
    copy = obj.model_copy(deep=True)
    copy.geometry.path = relative_path(scene.mesh_path(obj), base)
    return copy


def demo_folders(folder: Path) -> list[Path]:
    """A recorded demonstration folder, or a folder of them (sorted by name)."""
    if (folder / "demo.json").exists():
        return [folder]
    found = sorted(p for p in folder.iterdir() if p.is_dir() and (p / "demo.json").exists())
    if not found:
        raise InputError(
            f"{folder}: no demo.json here or in its subfolders (expected before.json, after*.json, demo.json)"
        )
    return found


def read_demo_folder(folder: Path) -> tuple[DemoSpec, Path, list[Path]]:
    spec_path = folder / "demo.json"
    data = parse_json(read_text(spec_path), str(spec_path))
    try:
        spec = DemoSpec.model_validate(data)
    except ValidationError as exc:
        raise_for(exc, str(spec_path))
    before = folder / "before.json"
    if not before.exists():
        raise InputError(f"{folder}: missing before.json")
    afters = sorted(folder.glob("after*.json"))
    if not afters:
        raise InputError(f"{folder}: no after*.json target scene")
    return spec, before, afters


def read_dataset(path: str | Path) -> list[Demonstration]:
    """Read and validate a JSONL dataset (``-`` reads stdin); errors name the line."""
    from sceneman_cli.fileio import display_name

    return parse_dataset(read_text(path), display_name(path))


def parse_dataset(
    text: str, source: str, declared: list | None = None, first_line: int = 1
) -> list[Demonstration]:
    """Validate the lines of a JSONL dataset; errors are ``source:line: field: problem``.

    Relation declarations register their relation (see :mod:`sceneman_cli.relation_catalog`) and, when
    ``declared`` is given, are appended to it.
    """
    records = []
    for number, line in enumerate(text.splitlines(), start=first_line):
        if not line.strip():
            continue
        where = f"{source}:{number}"
        data = parse_json(line, where)
        try:
            if isinstance(data, dict) and "declare" in data:
                declaration = RelationDeclaration.model_validate(data)
                try:
                    spec = declaration.register()
                except InputError as exc:
                    raise InputError(f"{where}: {exc.problems[0]}") from None
                if declared is not None:
                    declared.append(spec)
                continue
            records.append(Demonstration.model_validate(data))
        except ValidationError as exc:
            raise_for(exc, where)
    return records


def stream_fit_records(reader) -> Iterator[FitRecord]:
    """The demonstrations of a dataset read line by line (a :class:`~sceneman_cli.fileio.LineReader`),
    validated as far as fitting needs; declarations register their relation. Errors name the line."""
    for number, line in reader:
        if not line.strip():
            continue
        where = f"{reader.source}:{number}"
        if '"declare"' in line:
            parse_dataset(line, reader.source, first_line=number)
            continue
        try:
            yield FitRecord.model_validate_json(line)
        except ValidationError as exc:
            if any(err["type"] == "json_invalid" for err in exc.errors()):
                parse_json(line, where)  # the usual message for malformed JSON
            raise_for(exc, where)


def existing_ids(path: Path, declared: list | None = None) -> set[str]:
    """Ids of the demonstrations already in ``path`` (registering the relations it declares)."""
    if not path.exists():
        return set()
    return {record.id for record in parse_dataset(read_text(path), str(path), declared)}


def collect_pairs(
    pairs: Iterable[tuple[Path, Path, str, str, list[str]]], dataset_dir: Path
) -> tuple[list[Demonstration], list[str]]:
    """Build records for (before, after, relation, target, references) tuples; all must be valid."""
    records, warnings, problems = [], [], []
    loaded: dict[Path, Scene] = {}

    def scene(path: Path) -> Scene:
        if path not in loaded:
            loaded[path] = load_scene(path)
        return loaded[path]

    for before, after, relation, target, references in pairs:
        try:
            record, notes = demonstration_from_scenes(
                scene(before),
                scene(after),
                relation,
                target,
                references,
                (str(before), str(after)),
                dataset_dir,
            )
        except InputError as exc:
            problems.extend(exc.problems)
            continue
        records.append(record)
        warnings.extend(notes)
    if problems:
        raise InputError(*problems)
    return records, warnings


def ingest(
    pairs: Iterable[tuple[Path, Path, str, str, list[str]]], dataset: Path, new_relations: Iterable = ()
) -> IngestReport:
    """Validate every pair first, then append the new ones in one write (nothing is appended on error).

    ``new_relations`` (user-defined :class:`RelationSpec`, already declared) are written as declaration
    lines ahead of the demonstrations unless the dataset declares them already.
    """
    folder = Path(os.path.realpath(dataset)).parent
    folder.mkdir(parents=True, exist_ok=True)
    # Reading the dataset, deciding what is new and appending it is one step under a lock: concurrent
    # ingests of the same demonstrations add each of them once, and none reads a half-written append.
    with folder_lock(folder):
        declared: list = []
        known = existing_ids(dataset, declared)  # registers its declared relations first
        records, warnings = collect_pairs(pairs, folder)
        report = IngestReport(warnings=warnings)
        declarations = [
            RelationDeclaration.of(spec).model_dump_json()
            for spec in new_relations
            if spec.id not in {d.id for d in declared}
        ]
        for record in records:
            if record.id in known:
                report.duplicates.append(f"{record.source['before']} -> {record.source['after']}")
                continue
            known.add(record.id)
            report.added.append(record)
        if report.added or declarations:
            append_lines(dataset, declarations + [record.model_dump_json() for record in report.added])
    return report


def pairs_from_folders(folders: list[Path]) -> list[tuple[Path, Path, str, str, list[str]]]:
    pairs = []
    for root in folders:
        for folder in demo_folders(root):
            spec, before, afters = read_demo_folder(folder)
            pairs.extend(
                (before, after, spec.relation, spec.target, list(spec.references)) for after in afters
            )
    return pairs


def dataset_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()
