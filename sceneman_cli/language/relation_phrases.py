"""Relation phrases as a closed class: the templates' phrases, matched exactly or with a typo or two.

A command's relation phrase must be one of the known phrases (``templates/relations.yaml``), as whole
words. Typos are forgiven by an optimal-string-alignment edit distance (a swap of two letters counts
one) on the phrase's letters with the spaces removed, so "lfet of", "ontop of" and "bewteen" match: at
most 1 edit for phrases of 5 to 8 letters, 2 for longer ones, none for shorter ones ("on", "by", "near").

Never a silent near miss:

* the longest match wins ("not far from" is close to, not far from; "on the right of" beats "on");
* equally good matches of different relations are an error naming both ("closr to": closer to or
  close to?), not a coin toss;
* a match followed by more relation words that no known phrase contains ("near" in "on the near side
  of") is an error naming the whole phrasing, instead of shrinking to the word it shares.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.relation_catalog import RELATIONS

WORD = re.compile(r"[a-z0-9]+(?:'[a-z]+)?")
FUZZY_MIN_LETTERS = 5
# Words that continue a relation phrase ("... side of", "... from"): after a match they mean the speaker
# used a longer phrasing than the one matched.
TAIL_WORDS = frozenset(["side", "of", "from", "edge", "end", "corner", "half", "part", "away", "way"])


def words_with_spans(text: str) -> list[tuple[str, int, int]]:
    """Lower-case words of ``text`` (hyphens and punctuation split them) with their character spans."""
    return [(m.group(), m.start(), m.end()) for m in WORD.finditer(text.lower())]


def _edit_bound(letters: int) -> int:
    return 0 if letters < FUZZY_MIN_LETTERS else 1 if letters <= 8 else 2


@dataclass(frozen=True)
class RelationMatch:
    relation: str
    phrase: str  # the known phrase
    text: str  # the command's words it matched
    start: int  # character span in the command
    end: int
    kind: str  # "exact" or "fuzzy"
    distance: int

    def to_dict(self) -> dict:
        return {
            "id": self.relation,
            "score": self.end - self.start,
            "matched": self.text,
            "phrase": self.phrase,
            "kind": self.kind,
            "distance": self.distance,
        }


class RelationMatcher:
    """Finds the relation phrase of a command among the known (relation id, phrase) pairs."""

    def __init__(self, phrase_table: list[tuple[str, str]]):
        seen = {}
        for rid, phrase in phrase_table:
            words = tuple(w for w, _, _ in words_with_spans(phrase))
            seen.setdefault(words, (rid, phrase))
        self.phrases = [(rid, phrase, words) for words, (rid, phrase) in seen.items()]
        self.known = set(seen)
        self.vocabulary = frozenset(w for words in seen for w in words)
        # precomputed per phrase: its letters, its edit bound, and the window lengths it is compared with
        self._joined = ["".join(words) for _, _, words in self.phrases]
        bounds = [_edit_bound(len(joined)) for joined in self._joined]
        lengths = [
            {len(words), max(1, len(words) - 1), len(words) + 1} if bound else {len(words)}
            for (_, _, words), bound in zip(self.phrases, bounds, strict=True)
        ]
        self._bounds = np.array(bounds)
        self._sizes = sorted(set().union(*lengths)) if lengths else []
        self._uses = {size: np.array([size in ls for ls in lengths]) for size in self._sizes}

    def relation_of(self, words: tuple[str, ...]) -> tuple[str, str] | None:
        """The (relation id, phrase) of a known phrase, given its words exactly."""
        return next(((rid, phrase) for rid, phrase, known in self.phrases if known == words), None)

    def candidates(self, command: str, masked: list[tuple[int, int]] = ()) -> list[RelationMatch]:
        """Every exact or fuzzy match of a known phrase over words outside the ``masked`` spans.

        The command's windows of words are built once per length and compared with every phrase at once
        (rapidfuzz's ``cdist``), rather than phrase by phrase; the matches and their order are the same.
        """
        from rapidfuzz.distance import OSA
        from rapidfuzz.process import cdist

        words = words_with_spans(command)
        free = [not any(s < e2 and s2 < e for s2, e2 in masked) for _, s, e in words]
        windows: dict[int, list[tuple[tuple[str, ...], int, int]]] = {}
        for size in self._sizes:
            windows[size] = [
                (tuple(w for w, _, _ in words[i : i + size]), words[i][1], words[i + size - 1][2])
                for i in range(len(words) - size + 1)
                if all(free[i : i + size])
            ]
        distances = {
            size: cdist(self._joined, ["".join(w) for w, _, _ in found], scorer=OSA.distance, score_cutoff=2)
            for size, found in windows.items()
            if found
        }
        # every (phrase, window length, window) within the phrase's edit bound, in that order
        hits = [
            (k, np.full(len(k), size), j)
            for size, matrix in distances.items()
            for k, j in [np.nonzero((matrix <= self._bounds[:, None]) & self._uses[size][:, None])]
        ]
        if not hits:
            return []
        k_all, size_all, j_all = (np.concatenate(parts) for parts in zip(*hits, strict=True))
        found = []
        for index in np.lexsort((j_all, size_all, k_all)):
            k, size, j = int(k_all[index]), int(size_all[index]), int(j_all[index])
            rid, phrase, pattern = self.phrases[k]
            window, start, end = windows[size][j]
            exact = window == pattern
            if not exact and not self._bounds[k]:
                continue
            distance = 0 if exact else int(distances[size][k, j])
            kind = "exact" if exact else "fuzzy"
            found.append(RelationMatch(rid, phrase, command[start:end], start, end, kind, distance))
        return found

    def match(
        self, command: str, masked: list[tuple[int, int]] = (), found: list[RelationMatch] | None = None
    ) -> RelationMatch | None:
        """The best match (longest, then exact, then fewest edits); InputError when it is not clear.

        ``found``: the :meth:`candidates` of ``command`` with ``masked``, when they are already known."""
        found = self.candidates(command, masked) if found is None else found
        if not found:
            return None

        def key(m: RelationMatch):
            return (-(m.end - m.start), m.kind != "exact", m.distance)

        best_key = min(key(m) for m in found)
        first = min((m for m in found if key(m) == best_key), key=lambda m: m.start)
        # equally good matches of the same words: unclear; elsewhere in the command: a second phrase
        rivals = [m for m in found if key(m) == best_key and m.start < first.end and first.start < m.end]
        relations = {m.relation: m for m in sorted(rivals, key=lambda m: list(RELATIONS).index(m.relation))}
        if len(relations) > 1:
            options = " or ".join(f"{m.phrase!r} ({m.relation})" for m in relations.values())
            raise InputError(f"relation phrase {first.text!r} is unclear: {options}?")
        chosen = self._merged(command, first, found)
        self._check_tail(command, chosen, masked)
        return chosen

    def matches(
        self,
        command: str,
        masked: list[tuple[int, int]] = (),
        limit: int = 1,
        found: list[RelationMatch] | None = None,
    ) -> list[RelationMatch]:
        """Up to ``limit`` relation phrases of a command, best first: :meth:`match`, then the best match
        outside it, and so on ("left of the plate and close to the bowl"). Only the first may raise; a
        further phrase that is unclear is not one. The candidates are found once (``found``: the
        :meth:`candidates` of ``command`` with ``masked``, when they are already known)."""
        found = self.candidates(command, masked) if found is None else found
        chosen: list[RelationMatch] = []
        while len(chosen) < limit:
            spans = [(m.start, m.end) for m in chosen]
            rest = [m for m in found if not any(m.start < end and start < m.end for start, end in spans)]
            try:
                best = self.match(command, [*masked, *spans], rest)
            except InputError:
                if not chosen:
                    raise
                break
            if best is None:
                break
            chosen.append(best)
        return chosen

    @staticmethod
    def _merged(command: str, match: RelationMatch, found: list[RelationMatch]) -> RelationMatch:
        """The match grown by overlapping matches of the same relation ("sitting on" + "on top of")."""
        start, end, grown = match.start, match.end, True
        while grown:
            grown = False
            for m in found:
                if (
                    m.relation == match.relation
                    and m.start < end
                    and start < m.end
                    and (m.start, m.end) != (start, end)
                ):
                    if m.start < start or m.end > end:
                        start, end, grown = min(start, m.start), max(end, m.end), True
        if (start, end) == (match.start, match.end):
            return match
        return RelationMatch(
            match.relation, match.phrase, command[start:end], start, end, match.kind, match.distance
        )

    def _check_tail(self, command: str, match: RelationMatch, masked) -> None:
        """Refuse a match that a longer, unknown phrasing continues ("near" in "near side of")."""
        tail = []
        for word, start, end in words_with_spans(command[match.end :]):
            absolute = (start + match.end, end + match.end)
            masked_word = any(absolute[0] < e and s < absolute[1] for s, e in masked)
            if masked_word or (word not in self.vocabulary and word not in TAIL_WORDS):
                break
            tail.append(word)
        while tail and tail[-1] not in TAIL_WORDS:
            tail.pop()
        if not tail:
            return
        matched = tuple(w for w, _, _ in words_with_spans(match.text))
        extended = " ".join([*matched, *tail])
        if (*matched, *tail) not in self.known:
            raise InputError(
                f"unknown relation phrase {extended!r}: it is none of the known phrases "
                f"(it contains {match.phrase!r}, which means {match.relation}; see templates/relations.yaml)"
            )
