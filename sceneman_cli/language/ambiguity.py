"""Ambiguous groundings, read from a parsed command's JSON (its ``ambiguous`` field): what was tied, what won.

The grounder already records every tie; this turns them into one line each for people and into a
refusal for callers that would rather ask the user (``--strict``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Ambiguity:
    role: str  # "target", "references[0]", "relation", "also[0].references[0]"
    phrase: str | None
    candidates: list[str]
    chosen: str

    def describe(self) -> str:
        phrase = f"{self.phrase!r}" if self.phrase else self.role
        return f"{phrase} ({self.role}) is ambiguous: {', '.join(self.candidates)}; chose {self.chosen}"


def _phrase(phrases: dict, role: str) -> str | None:
    match = re.fullmatch(r"(?:also\[(\d+)\]\.)?references\[(\d+)\]", role)
    if match is None:
        return phrases.get(role)
    clause, index = match.groups()
    if clause is not None:
        clauses = phrases.get("also") or []
        phrases = clauses[int(clause)] if int(clause) < len(clauses) else {}
    refs = phrases.get("references") or []
    return refs[int(index)] if int(index) < len(refs) else None


def ambiguities(output: dict) -> list[Ambiguity]:
    """Every tie in the JSON of ``parse`` or ``place``, with the candidate the seeded pick chose."""
    phrases = output.get("phrases") or {}
    grounding = output.get("grounding") or {}
    found = []
    ties = dict(output.get("ambiguous") or {})
    relation = grounding.get("relation") or {}
    if "ambiguous" in relation and relation["ambiguous"]:  # parse without a scene
        ties.setdefault("relation", relation["ambiguous"])
    further = [r for clause in grounding.get("also") or [] for r in clause["references"]]
    chosen_ids = [
        h["id"]
        for h in [grounding.get("target"), relation, *(grounding.get("references") or []), *further]
        if h
    ]
    for role, candidates in ties.items():
        if role == "relation":
            chosen = relation.get("id")
        elif role == "target":
            chosen = (grounding.get("target") or {}).get("id")
        else:
            chosen = next((c for c in chosen_ids if c in candidates), None)
        found.append(Ambiguity(role, _phrase(phrases, role), list(candidates), chosen or "?"))
    return found
