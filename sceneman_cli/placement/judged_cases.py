"""Placement evaluation: run structured or spoken requests and judge every result by geometry alone.

Cases are JSONL lines ``{"scene", "relation", "target", "references"}`` with an optional ``command``
(what a person said; the structured fields are then the intended reading) and, for a compound
request, ``"also": [{"relation", "references"}, ...]``: the further relations, judged at the same spot.
With a command a case is run twice: end to end (parse, ground, place, judged against the intended
reading: moving the wrong object or using the wrong relation fails) and structured (the intended reading
placed directly).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sceneman_cli.errors import InputError, SceneManError
from sceneman_cli.fileio import read_text
from sceneman_cli.placement.judge import READABLE, has_room, judge
from sceneman_cli.placement.options import DEFAULT_SAMPLES
from sceneman_cli.placement.placer import place
from sceneman_cli.relation_catalog import RELATIONS
from sceneman_cli.relations.tasks import eligible_task
from sceneman_cli.scene.geometry import reference_aabb
from sceneman_cli.scene.model import RelationId, Scene
from sceneman_cli.validation import raise_for


class FurtherRelation(BaseModel):
    model_config = ConfigDict(extra="forbid")
    relation: RelationId
    references: list[str] = Field(min_length=1)


class PlacementCase(BaseModel):
    model_config = ConfigDict(extra="forbid")
    scene: str = Field(min_length=1)
    relation: RelationId
    target: str = Field(min_length=1)
    references: list[str] = Field(min_length=1)
    also: list[FurtherRelation] = Field(default_factory=list, max_length=7)
    command: str | None = None
    note: str | None = None

    def relations(self) -> list[tuple[str, list[str]]]:
        """Every (relation, references) the request asks for, the first relation first."""
        return [(self.relation, self.references), *((r.relation, r.references) for r in self.also)]


def read_placement_cases(path: Path) -> list[PlacementCase]:
    cases = []
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("//"):
            continue
        try:
            case = PlacementCase.model_validate(json.loads(line))
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{number}: invalid JSON: {exc.msg}") from None
        except ValidationError as exc:
            raise_for(exc, f"{path}:{number}")
        unread = [relation for relation, _ in case.relations() if relation not in READABLE]
        if unread:
            raise InputError(
                f"{path}:{number}: relation: the judge has no geometric reading of {unread[0]!r}"
            )
        cases.append(case)
    if not cases:
        raise InputError(f"{path}: no cases")
    return cases


@dataclass
class Tally:
    valid: int = 0
    total: int = 0

    def to_dict(self) -> dict:
        return {
            "valid": self.valid,
            "total": self.total,
            "share": self.valid / self.total if self.total else 0.0,
        }


@dataclass
class PlacementReport:
    modes: dict[str, dict[str, Tally]] = field(default_factory=dict)  # mode -> relation -> tally
    failures: list[dict] = field(default_factory=list)
    no_room: list[dict] = field(default_factory=list)  # requests no position on the table could fulfil

    def add(self, mode: str, relation: str, ok: bool) -> None:
        tally = self.modes.setdefault(mode, {}).setdefault(relation, Tally())
        tally.total += 1
        tally.valid += ok

    def to_dict(self) -> dict:
        out = {}
        for mode, per_relation in self.modes.items():
            total = Tally(
                sum(t.valid for t in per_relation.values()), sum(t.total for t in per_relation.values())
            )
            ordered = {r: per_relation[r].to_dict() for r in RELATIONS if r in per_relation}
            out[mode] = {"all": total.to_dict(), "relations": ordered}
        return {"modes": out, "failures": self.failures, "no_room": self.no_room}


def _run(scene, case: PlacementCase, models, samples: int, seed: int, parser=None) -> dict:
    """One placement judged against the intended reading; a dict with ok, problems and what was done.

    Every relation of the request is judged at the chosen spot, with the target turned as it was placed;
    with an *on top* relation among several, the others are read at the level of that top."""
    asked = case.relations()
    said, target = asked, case.target
    done: dict = {}
    try:
        if parser is not None:
            grounding = parser.parse(case.command, scene, seed=seed).grounding
            target = grounding.target.id
            said = [(grounding.relation.id, [r.id for r in grounding.references])]
            said += [(clause.id, [r.id for r in refs]) for clause, refs in grounding.also]
            done = {"relation": said[0][0], "target": target, "references": said[0][1]}
            if len(said) > 1:
                done["also"] = [{"relation": r, "references": refs} for r, refs in said[1:]]
        (relation, references), *also = said
        result = place(scene, relation, target, references, models, samples=samples, seed=seed, also=also)
    except SceneManError as exc:
        return {"ok": False, "problems": [exc.problems[0]], **done}
    wrong = [
        f"{key} {got!r} (meant {want!r})"
        for key, got, want in (
            ("relation", said[0][0], case.relation),
            ("target", target, case.target),
            ("references", sorted(said[0][1]), sorted(case.references)),
            (
                "further relations",
                [(r, sorted(f)) for r, f in said[1:]],
                [(r, sorted(f)) for r, f in asked[1:]],
            ),
        )
        if got != want
    ]
    turned = scene.moved(case.target, scene.get(case.target).position, orientation=result.orientation)
    tops = [reference_aabb(scene, refs).upper[2] for relation, refs in asked if relation == "on_top"]
    support = float(tops[0]) if tops and len(asked) > 1 else None
    problems = wrong + [
        problem
        for relation, references in asked
        for problem in judge(
            turned,
            relation,
            case.target,
            references,
            result.position,
            None if relation == "on_top" else support,
        ).problems  # fmt: skip
    ]
    return {"ok": not problems, "problems": problems, **done, "position": [float(v) for v in result.position]}


def evaluate_placements(
    cases: list[PlacementCase],
    scene_loader: Callable[[str], Scene],
    models,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    parser=None,
    on_case: Callable[[], None] | None = None,
) -> PlacementReport:
    """Structured placement of every case and, where it has a command and a parser is given, end to end.

    A request that no position on the table fulfils (left of an object at the table's left edge) is
    listed under ``no_room`` and not counted: no placer could do it.
    """
    report = PlacementReport()
    for number, case in enumerate(cases, start=1):
        scene = scene_loader(case.scene)
        if not all(has_room(scene, r, case.target, refs) for r, refs in case.relations()):
            report.no_room.append({"case": number, **case.model_dump(exclude_none=True)})
            if on_case:
                on_case()
            continue
        runs = {"structured": _run(scene, case, models, samples, seed)}
        if case.command is not None and parser is not None:
            runs["end_to_end"] = _run(scene, case, models, samples, seed, parser)
        for mode, outcome in runs.items():
            report.add(mode, case.relation, outcome["ok"])
            if not outcome["ok"]:
                report.failures.append(
                    {"case": number, "mode": mode, **case.model_dump(exclude_none=True), **outcome}
                )
        if on_case:
            on_case()
    return report


def generated_cases(scenes: dict[str, Scene], per_relation: int, seed: int) -> list[PlacementCase]:
    """Random structured requests that make sense on these scenes (the demonstrator's eligibility rules)."""
    rng = np.random.default_rng(seed)
    names = sorted(scenes)
    cases = []
    for relation, spec in RELATIONS.items():
        if relation not in READABLE:  # user-declared relations have no plain reading to judge by
            continue
        made, attempts = 0, 0
        while made < per_relation and attempts < 200 * per_relation:
            attempts += 1
            name = names[int(rng.integers(len(names)))]
            count = 2 + made % 2 if relation == "among" else spec.min_references
            task = eligible_task(scenes[name], relation, count, rng)
            if task is not None:
                cases.append(
                    PlacementCase(
                        scene=name, relation=relation, target=task.target, references=task.references
                    )
                )
                made += 1
    return cases
