"""Pronouns in a command: which object "it", "them", "both" or "that one" stands for.

Two readings, told apart by where the pronoun stands:

* in a relation's reference slot — right after the relation phrase, or ending the list of objects after
  it, and followed by nothing but the end, a conjunction or the next phrase ("left of the wash bottle and
  close to it", "between the cups, and near both") — it refers back to the most recent object named
  before it that is not the target and agrees in number: "it" / "that one" a single object, "them" /
  "both" / "those" a plural ("the jars") or a list of objects named together ("the cup and the plate");
* anywhere else — after a verb ("keeping it close to", "keep them behind") or as a subject ("it should
  also be", "so they're left of") — it is the target, the object being placed: no reference at all.

Either way a pronoun is never part of a relation phrase: it is masked when relation phrases are matched,
as object mentions are, so that "keeping it close to" is *close to*, not a typo of "in closer to".
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from sceneman_cli.language.mentions import Mention

SINGULAR = ("it", "that one", "this one")
PLURAL = ("them", "they", "both", "those", "these")
# determiners that are pronouns only when they end the noun phrase ("close to both", not "both cups")
DETERMINERS = frozenset(["both", "those", "these"])
PRONOUN = re.compile(r"(?<![\w'])(" + "|".join(sorted(SINGULAR + PLURAL, key=len, reverse=True)) + r")(?!\w)")
# what may follow a pronoun that ends a reference list
LIST_END = frozenset(["and", "but", "or", "while", "then", "too", "also", "as", "please", "so"])
SENTENCE_END = re.compile(r"[.;:!?]")
WORD = re.compile(r"[a-z0-9']+")
NEXT_WORD = re.compile(r"\s+([a-z0-9']+)")


@dataclass(frozen=True)
class Pronoun:
    text: str
    start: int  # character span in the command
    end: int
    plural: bool


@dataclass
class PronounMention(Mention):
    """A pronoun that refers back to objects named before it: their ids, under the pronoun's own words."""

    antecedents: tuple = ()  # the mentions it stands for (several: a list such as "the cup and the plate")


def find_pronouns(command: str, mentions: list[Mention]) -> list[Pronoun]:
    """The pronouns of a command outside the object mentions, in order."""
    lowered = command.lower()
    found = []
    for match in PRONOUN.finditer(lowered):
        start, end = match.span()
        if any(m.overlaps(start, end) for m in mentions):
            continue
        word = match.group()
        following = NEXT_WORD.match(lowered, end)
        if word in DETERMINERS and following and following.group(1) not in LIST_END:
            continue  # "both cups", "those jars": a determiner of the words that follow
        found.append(Pronoun(command[start:end], start, end, word not in SINGULAR))
    return found


def _ends_list(command: str, pronoun: Pronoun, clause_starts: set[int]) -> bool:
    """Whether nothing but the end, a conjunction or the next relation phrase follows the pronoun."""
    rest = command[pronoun.end :]
    following = WORD.search(rest.lower())
    if following is None or SENTENCE_END.match(rest[: following.start()].strip(" ,")):
        return True
    return following.group() in LIST_END or pronoun.end + following.start() in clause_starts


def _glue_only(command: str, start: int, end: int, mentions: list, glue) -> bool:
    """Whether only list glue and object mentions lie between ``start`` and ``end``, in one sentence."""
    if SENTENCE_END.search(command, start, end):
        return False
    words = WORD.finditer(command.lower(), start, end)
    return all(w.group() in glue or any(m.overlaps(*w.span()) for m in mentions) for w in words)


def _antecedents(command: str, pronoun: Pronoun, mentions: list, target, glue) -> tuple:
    """The most recent mention (or list of mentions) before the pronoun, other than the target, that
    agrees with it in number; () when there is none."""
    earlier = [m for m in mentions if m.end <= pronoun.start and m is not target]
    for k in range(len(earlier) - 1, -1, -1):
        mention = earlier[k]
        several = mention.plural and len(mention.ids) > 1
        if not pronoun.plural and not several:
            return (mention,)
        if pronoun.plural and several:
            return (mention,)
        if pronoun.plural:  # "the cup and the plate ... them": the list this mention ends
            listed = [mention]
            for previous in reversed(earlier[:k]):
                if not _glue_only(command, previous.end, listed[0].start, [], glue):
                    break
                listed.insert(0, previous)
            if len(listed) > 1:
                return tuple(listed)
    return ()


def reference_pronouns(
    command: str, pronouns: list[Pronoun], mentions: list, clauses: list, target, glue
) -> list[PronounMention]:
    """The pronouns that stand in a relation's reference slot, each as a mention of what it refers to.

    ``clauses``: the relation matches; ``target``: the target's mention; ``glue``: the words that may join
    a list of objects ("and", determiners, modifiers)."""
    clause_starts = {c.start for c in clauses}
    resolved = []
    for pronoun in pronouns:
        before = [c for c in clauses if c.end <= pronoun.start]
        if not before or not _ends_list(command, pronoun, clause_starts):
            continue
        # only the relation's other references may come between ("..., keeping it" is a verb's object)
        if not _glue_only(command, max(c.end for c in before), pronoun.start, mentions, glue):
            continue
        antecedents = _antecedents(command, pronoun, mentions, target, glue)
        if not antecedents:
            continue
        ids = list(dict.fromkeys(oid for m in antecedents for oid in m.ids))
        several = len(antecedents) > 1 or antecedents[0].plural
        resolved.append(
            PronounMention(
                pronoun.text, pronoun.start, pronoun.end, ids, "pronoun", max(m.score for m in antecedents),
                several, antecedents=antecedents,
            )
        )  # fmt: skip
    return resolved
