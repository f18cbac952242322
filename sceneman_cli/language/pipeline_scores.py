"""Evaluation of the language pipeline on hand-written cases: entity F1 and grounding accuracy."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import read_text
from sceneman_cli.language.ner import LABELS
from sceneman_cli.scene.model import RelationId
from sceneman_cli.validation import raise_for


class GoldPhrases(BaseModel):
    model_config = ConfigDict(extra="forbid")
    REL: str = Field(min_length=1)
    TRG: str = Field(min_length=1)
    REF: list[Annotated[str, Field(min_length=1)]] = Field(min_length=1)


class Case(BaseModel):
    """One hand-written command with its expected phrases and grounding."""

    model_config = ConfigDict(extra="forbid")
    scene: str
    command: str = Field(min_length=1)
    relation: RelationId
    target: str
    references: list[str] = Field(min_length=1)
    phrases: GoldPhrases
    note: str | None = None


def read_cases(path: Path) -> list[Case]:
    cases = []
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("//"):
            continue
        try:
            cases.append(Case.model_validate(json.loads(line)))
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{number}: invalid JSON: {exc.msg}") from None
        except ValidationError as exc:
            raise_for(exc, f"{path}:{number}")
    if not cases:
        raise InputError(f"{path}: no cases")
    return cases


def gold_spans(case: Case) -> set[tuple[int, int, str]]:
    """Character spans of the gold phrases, found left to right in the command (case-insensitive)."""
    text = case.command.lower()
    spans, used = set(), []
    wanted = [("REL", case.phrases.REL), ("TRG", case.phrases.TRG), *(("REF", r) for r in case.phrases.REF)]
    for label, phrase in wanted:
        start = -1
        while True:
            start = text.find(phrase.lower(), start + 1)
            if start < 0:
                raise InputError(f"case {case.command!r}: phrase {phrase!r} is not in the command")
            end = start + len(phrase)
            if all(end <= s or start >= e for s, e in used):
                break
        used.append((start, end))
        spans.add((start, end, label))
    return spans


@dataclass
class Counts:
    tp: int = 0
    fp: int = 0
    fn: int = 0

    def prf(self) -> dict[str, float]:
        p = self.tp / (self.tp + self.fp) if self.tp + self.fp else 0.0
        r = self.tp / (self.tp + self.fn) if self.tp + self.fn else 0.0
        return {"p": p, "r": r, "f": 2 * p * r / (p + r) if p + r else 0.0}


@dataclass
class EvaluationReport:
    cases: int = 0
    entities: dict[str, Counts] = field(default_factory=lambda: {label: Counts() for label in LABELS})
    correct: dict[str, int] = field(
        default_factory=lambda: {"relation": 0, "target": 0, "references": 0, "all": 0}
    )
    failures: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        total = Counts(*(sum(getattr(c, k) for c in self.entities.values()) for k in ("tp", "fp", "fn")))
        return {
            "cases": self.cases,
            "entity_f1": {**{label: c.prf() for label, c in self.entities.items()}, "all": total.prf()},
            "grounding_accuracy": {k: v / self.cases for k, v in self.correct.items()},
            "failures": self.failures,
        }


def evaluate(cases: list[Case], parser, cases_path: Path) -> EvaluationReport:
    """Run the NER and grounding on every case; scenes are resolved relative to the cases file."""
    from sceneman_cli.scene import load_scene

    report = EvaluationReport(cases=len(cases))
    scenes = {}
    entity_lists = parser.entities([case.command for case in cases])
    for case, entities in zip(cases, entity_lists, strict=True):
        predicted = {(e.start, e.end, e.label) for e in entities}
        gold = gold_spans(case)
        for label in LABELS:
            p = {s for s in predicted if s[2] == label}
            g = {s for s in gold if s[2] == label}
            report.entities[label].tp += len(p & g)
            report.entities[label].fp += len(p - g)
            report.entities[label].fn += len(g - p)
        path = (cases_path.parent / case.scene).resolve()
        if path not in scenes:
            try:
                scenes[path] = load_scene(path)
            except InputError as exc:
                raise InputError(f"{cases_path}: case {case.command!r}: {exc.problems[0]}") from None
        try:
            grounding = parser.parse(case.command, scenes[path], entities).grounding
            got = {"relation": grounding.relation.id, "target": grounding.target.id,
                   "references": [r.id for r in grounding.references]}  # fmt: skip
        except InputError as exc:
            got = {"error": exc.problems[0]}
        ok = {
            "relation": got.get("relation") == case.relation,
            "target": got.get("target") == case.target,
            "references": sorted(got.get("references", [])) == sorted(case.references),
        }
        for key, value in ok.items():
            report.correct[key] += value
        report.correct["all"] += all(ok.values())
        if not all(ok.values()):
            expected = {"relation": case.relation, "target": case.target, "references": case.references}
            found = [{"label": e.label, "text": e.text} for e in entities]
            report.failures.append(
                {"command": case.command, "expected": expected, "got": got, "entities": found}
            )
    return report
