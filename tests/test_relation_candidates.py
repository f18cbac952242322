"""The precomputed, all-phrases-at-once relation matching finds exactly what comparing every phrase with
every window of words one by one finds (the matcher as it was), in the same order."""

import dataclasses
import json

from rapidfuzz.distance import OSA

from sceneman_cli.language.relation_phrases import (
    RelationMatch,
    RelationMatcher,
    _edit_bound,
    words_with_spans,
)
from sceneman_cli.language.templates import load_templates

from .conftest import REPO


def one_by_one(matcher, command, masked=()):
    words = words_with_spans(command)
    free = [not any(s < e2 and s2 < e for s2, e2 in masked) for _, s, e in words]
    found = []
    for rid, phrase, pattern in matcher.phrases:
        n, joined = len(pattern), "".join(pattern)
        bound = _edit_bound(len(joined))
        for size in sorted({n, max(1, n - 1), n + 1}) if bound else [n]:
            for i in range(len(words) - size + 1):
                if not all(free[i : i + size]):
                    continue
                window = tuple(w for w, _, _ in words[i : i + size])
                if window == pattern:
                    kind, distance = "exact", 0
                elif bound:
                    distance = OSA.distance("".join(window), joined, score_cutoff=bound)
                    if distance > bound:
                        continue
                    kind = "fuzzy"
                else:
                    continue
                start, end = words[i][1], words[i + size - 1][2]
                found.append(RelationMatch(rid, phrase, command[start:end], start, end, kind, distance))
    return found


def test_candidates_equal_the_one_by_one_comparison():
    matcher = RelationMatcher(load_templates(None).phrase_table())
    lines = (REPO / "datasets" / "commands" / "dev.jsonl").read_text().splitlines()[:150]
    commands = [json.loads(line)["text"] for line in lines]
    commands += ["lfet of the milk", "put it ontop of the box", "bewteen the x and y", "closr to", "", "on"]
    for command in commands:
        for masked in ([], [(0, 8)]):
            fast = [dataclasses.astuple(m) for m in matcher.candidates(command, masked)]
            assert fast == [dataclasses.astuple(m) for m in one_by_one(matcher, command, masked)], command
