"""Ground commands in the scene's objects and the known relations (Sec. IV-B).

With a scene (:func:`ground_in_scene`, what ``parse --scene`` and ``place`` run), object mentions are found
from the scene's names (``mentions.py``), the relation phrase is one of a closed class (``relations.py``),
and the NER and word order only decide which mention is the target and which the references.

Without a scene (:func:`phrases_from`) the NER's phrases are read as in the paper (eq. 5): each phrase is
compared with each name by their longest common substring, case-insensitively; matches shorter than three
characters are discarded and hypotheses are ranked by match length.

One refinement of the paper's matching: a common substring counts only when it is made of whole words
(a plural ending aside) in both strings. "juice" still finds "orange juice", "the tea" both teas and
"teas" a tea, but a "teapot" is no tea, and fragments such as "head" in "ahead" / "headphones" or "for"
in "forward" / "fork" no longer ground a phrase the NER misread.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.language.ner import Entity
from sceneman_cli.relation_catalog import RELATIONS
from sceneman_cli.scene.model import Scene

MIN_MATCH = 3
LEADING_DETERMINERS = re.compile(r"^(?:(?:the|a|an|this|that|these|those|my|your|our|some)\s+)+")
# A relation phrase ends with its preposition: "on the" is "on" followed by the next noun phrase.
TRAILING_DETERMINERS = re.compile(r"(?:\s+(?:the|a|an|this|that|these|those|my|your|our|some))+$")


def normalise(phrase: str) -> str:
    """Lower case, no surrounding punctuation, single spaces, no leading determiner."""
    text = re.sub(r"\s+", " ", phrase.lower()).strip(" \t.,;:!?\"'")
    return LEADING_DETERMINERS.sub("", text)


def _word_starts(text: str) -> list[int]:
    return [i for i, ch in enumerate(text) if ch.isalnum() and (i == 0 or not text[i - 1].isalnum())]


def _ends_word(text: str, end: int) -> bool:
    """Whether a word ends at ``end``, allowing a plural ending ("tea" in "teas", "box" in "boxes")."""
    return re.match(r"(?:e?s)?(?![a-z0-9])", text[end:]) is not None


def relation_normaliser(relation_phrases: list[tuple[str, str]]):
    """Normalise a relation phrase: drop trailing words that no relation phrase uses, then determiners.

    The NER sometimes runs a relation into the next noun phrase ("on the table"); a relation phrase is
    made of relation words only, so what follows them is not part of it.
    """
    vocabulary = {word for _, phrase in relation_phrases for word in phrase.split()}

    def normaliser(phrase: str) -> str:
        words = normalise(phrase).split()
        while len(words) > 1 and words[-1] not in vocabulary:
            words.pop()
        return TRAILING_DETERMINERS.sub("", " ".join(words))

    return normaliser


def longest_common_substring(a: str, b: str) -> str:
    """The longest substring of both ``a`` and ``b`` made of whole words (a plural ending aside) in each."""
    best = ""
    for i in _word_starts(a):
        for j in _word_starts(b):
            size = len(os.path.commonprefix([a[i:], b[j:]]))
            while size > len(best) and not (_ends_word(a, i + size) and _ends_word(b, j + size)):
                size -= 1
            if size > len(best):
                best = a[i : i + size]
    return best


@dataclass
class Hypothesis:
    id: str
    score: int
    matched: str
    exact: bool = False
    kind: str | None = None  # how it matched: exact, lemma, partial, plural, fuzzy, elided, pronoun
    phrase: str | None = None  # relations: the known phrase matched
    distance: int | None = None  # fuzzy relations: edits from that phrase
    corrected: dict[str, str] | None = None  # fuzzy names: command word -> name word

    def to_dict(self) -> dict:
        out = {"id": self.id, "score": self.score, "matched": self.matched}
        extras = {
            "kind": self.kind,
            "phrase": self.phrase,
            "distance": self.distance,
            "corrected": self.corrected,
        }
        return {**out, **{k: v for k, v in extras.items() if v is not None}}


def rank(phrase: str, candidates: list[tuple[str, str]], normaliser=normalise) -> list[Hypothesis]:
    """Hypotheses for ``phrase`` among (id, name) pairs, best first; one per id, matches >= 3 chars."""
    query = normaliser(phrase)
    best: dict[str, Hypothesis] = {}
    for cid, name in candidates:
        name = name.lower()
        exact = query == name
        common = name if exact else longest_common_substring(query, name).strip()
        if not exact and len(common) < MIN_MATCH:
            continue
        hypothesis = Hypothesis(cid, len(common), common, exact)
        current = best.get(cid)
        if current is None or (hypothesis.score, hypothesis.exact) > (current.score, current.exact):
            best[cid] = hypothesis
    return sorted(best.values(), key=lambda h: (-h.score, not h.exact))


def tied_best(hypotheses: list[Hypothesis]) -> list[Hypothesis]:
    if not hypotheses:
        return []
    top = (hypotheses[0].score, hypotheses[0].exact)
    return [h for h in hypotheses if (h.score, h.exact) == top]


@dataclass
class Grounding:
    relation: Hypothesis | None
    target: Hypothesis
    references: list[Hypothesis]
    ambiguous: dict[str, list[str]] = field(default_factory=dict)  # phrase key -> all tied candidate ids
    dropped: list[str] = field(default_factory=list)  # reference phrases that only named a chosen object
    # a compound command's further relations, each with its references, in the command's order
    also: list[tuple[Hypothesis, list[Hypothesis]]] = field(default_factory=list)

    def to_dict(self) -> dict:
        out = {
            "relation": self.relation.to_dict(),
            "target": self.target.to_dict(),
            "references": [r.to_dict() for r in self.references],
            "dropped": self.dropped,
        }
        if self.also:
            out["also"] = [
                {"relation": relation.to_dict(), "references": [r.to_dict() for r in references]}
                for relation, references in self.also
            ]
        return out


@dataclass
class Phrases:
    """The phrases of one command, with where each came from."""

    relation: str | None
    target: str | None
    references: list[str]
    fallback: list[str] = field(default_factory=list)  # which phrases came from the whole command
    ignored: list[str] = field(default_factory=list)  # NER object phrases that matched no object
    also: list[tuple[str, list[str]]] = field(default_factory=list)  # a compound command's further clauses

    def to_dict(self) -> dict:
        out = {"relation": self.relation, "target": self.target, "references": self.references}
        if self.also:
            out["also"] = [{"relation": r, "references": refs} for r, refs in self.also]
        return out


def _whole_words(phrase: str) -> re.Pattern:
    return re.compile(r"(?<![a-z0-9])" + re.escape(phrase) + r"(?![a-z0-9])")


def _best_grounded(
    entities: list[Entity], candidates: list[tuple[str, str]], normaliser=normalise
) -> tuple[Entity | None, Hypothesis | None]:
    """The entity whose best hypothesis is strongest; entities that ground to nothing are passed over."""
    scored = [(tied_best(rank(e.text, candidates, normaliser)), e) for e in entities]
    scored = [(h[0], e) for h, e in scored if h]
    best = max(scored, key=lambda he: (he[0].score, he[0].exact), default=(None, None))
    return best[1], best[0]


def merge_fragments(command: str, entities: list[Entity]) -> list[Entity]:
    """Join object entities the NER split apart ("spool of" + "twine"): only whitespace or "of" between.

    The merged entity keeps the first part's label.
    """
    merged: list[Entity] = []
    for entity in sorted(entities, key=lambda e: e.start):
        last = merged[-1] if merged else None
        if (
            last is not None
            and entity.start >= last.end
            and {last.label, entity.label} <= {"TRG", "REF"}
            and re.fullmatch(r"\s*(?:of\s+)?", command[last.end : entity.start], re.IGNORECASE)
        ):
            merged[-1] = Entity(last.label, command[last.start : entity.end], last.start, entity.end)
        else:
            merged.append(entity)
    return merged


def phrases_from(
    command: str,
    entities: list[Entity],
    relation_phrases: list[tuple[str, str]],
    objects: list[tuple[str, str]] | None = None,
) -> Phrases:
    """REL/TRG/REF phrases from the NER entities, with the whole command as fallback.

    With the scene's (id, name) pairs, an entity that grounds to nothing is passed over (the NER marks
    stray words of unfamiliar phrasings), and of several TRG entities the best-grounded one is used.
    Fallback, where no usable entity is left: the longest known relation phrase in the command (as whole
    words) is the relation; a REF entity before it, or else the words before it, the target; the words
    after it (split at "and" and commas) the references. Where the fallback finds nothing either, the
    NER's own phrase is kept so that the error names it ("no object matches 'teapot'").
    """
    entities = merge_fragments(command, entities)
    by_label = {label: [e for e in entities if e.label == label] for label in ("REL", "TRG", "REF")}
    relation, relation_match = _best_grounded(
        by_label["REL"], relation_phrases, relation_normaliser(relation_phrases)
    )
    if objects is None:
        target = by_label["TRG"][0] if by_label["TRG"] else None
        references = by_label["REF"]
    else:
        target = _best_grounded(by_label["TRG"], objects)[0]
        references = [e for e in by_label["REF"] if rank(e.text, objects)]
    phrases = Phrases(
        relation.text if relation else None, target.text if target else None, [e.text for e in references]
    )
    span = None
    if relation is not None:  # where the matched relation words are, e.g. "between" in "harmonica between"
        offset = max(relation.text.lower().find(relation_match.matched), 0)
        span = (relation.start + offset, relation.start + offset + len(relation_match.matched))
    if relation is None:
        lowered = command.lower()
        found = [(m.start(), m.end()) for _, p in relation_phrases for m in _whole_words(p).finditer(lowered)]
        if found:
            span = max(found, key=lambda f: (f[1] - f[0], -f[0]))
            phrases.relation = command[span[0] : span[1]]
            phrases.fallback.append("relation")
    if span is None:
        return phrases
    grounds = (lambda text: True) if objects is None else (lambda text: bool(rank(text, objects)))
    if phrases.target is None:
        before = [e for e in references if e.end <= span[0]]
        if before and len(references) > len(before):  # the NER took the target for a reference
            phrases.target = before[0].text
            phrases.references = [e.text for e in references if e is not before[0]]
        elif grounds(command[: span[0]].strip(" ,")):
            phrases.target = command[: span[0]].strip(" ,")
        if phrases.target is not None:
            phrases.fallback.append("target")
        elif by_label["TRG"]:
            phrases.target = by_label["TRG"][0].text  # the NER's phrase matches nothing: say so
    if not phrases.references:
        after = command[span[1] :].strip(" ,.!?")
        parts = [p for p in re.split(r"\s*(?:,\s*and\s+|,\s*|\s+and\s+)\s*", after) if p.strip()]
        grounded = [p for p in parts if grounds(p)]
        if grounded:
            phrases.references = grounded
            phrases.fallback.append("references")
        else:  # nothing to fall back on: keep what the NER (or the words) said, to say what failed
            phrases.references = [e.text for e in by_label["REF"]] or parts
    phrases.ignored = [
        e.text for e in entities if e.label != "REL" and e.text not in [phrases.target, *phrases.references]
    ]
    return phrases


# --- scene-aware grounding: mentions found from the scene's names, roles from the NER and word order ---

LIST_GLUE = frozenset(
    ["and", "the", "a", "an", "my", "your", "our", "both", "two", "three", "four", "all", "of", "those",
     "these", "this", "that", "plus", "also", "as", "well", "either", "side", "every", "each"]
)  # fmt: skip


def _label_of(mention, entities: list[Entity]) -> str | None:
    for entity in entities:
        if entity.label in ("TRG", "REF") and mention.overlaps(entity.start, entity.end):
            return entity.label
    return None


# the rest of a noun phrase that a mention named by part of it ("the steam engine and the wagon"): up to
# two words before the "and", "or" or comma that lists the next object
PHRASE_REST = re.compile(r"^\s*((?:[a-z]+\s+)?[a-z]+)\s*(?:,|\band\b|\bor\b)", re.IGNORECASE)


def _joins_list(command: str, previous, mention, modifiers: set[str]) -> bool:
    """Whether only list glue ("and", commas, determiners, modifiers) lies between two mentions, after the
    rest of a noun phrase that the first named by part of it."""
    between = command[previous.end : mention.start]
    rest = PHRASE_REST.match(between) if previous.kind == "partial" else None
    if rest:
        between = between[rest.end(1) :]
    words = re.findall(r"[a-z0-9']+", between.lower())
    return all(w in LIST_GLUE or w in modifiers for w in words)


def list_after(
    command: str, mentions: list, start: int, stop, modifiers: set[str], until: int | None = None
) -> list:
    """The mentions listed right after ``start`` (joined by "and", commas or determiners), up to the
    mention ``stop`` and before the position ``until``."""
    listed: list = []
    for mention in (m for m in mentions if m.start >= start and (until is None or m.end <= until)):
        if mention is stop or (listed and not _joins_list(command, listed[-1], mention, modifiers)):
            break
        listed.append(mention)
    return listed


def assign_roles(
    command: str, mentions: list, relation_span: tuple[int, int], entities: list[Entity], modifiers
):
    """(target mention, reference mentions, ignored mentions) from word order and the NER's labels.

    The target is the object named before the relation phrase (the NER's TRG among several, else the
    first); when the phrase comes first ("next to the jar, put the cup") it is the NER's TRG after it, else
    the last mention. The references are the list of mentions right after the phrase, joined by "and",
    commas or determiners; whatever else is named ("from the shelf", a second relation) is ignored.
    """
    before = [m for m in mentions if m.end <= relation_span[0]]
    after = [m for m in mentions if m.start >= relation_span[1]]
    if before:
        labelled = [m for m in before if _label_of(m, entities) == "TRG"]
        target = labelled[0] if len(before) > 1 and labelled else before[0]
    elif after:
        labelled = [m for m in after[1:] if _label_of(m, entities) == "TRG"]
        target = labelled[0] if labelled else (after[-1] if len(after) > 1 else None)
    else:
        target = None
    references = list_after(command, mentions, relation_span[1], target, modifiers)
    ignored = [m for m in mentions if m is not target and m not in references]
    return target, references, ignored


# "on the box's left" says "on the left of the box": a possessive and a side, after a preposition
POSSESSIVE_SIDE = re.compile(
    r"(?:'s|’s|'|’)\s+((?:left|right)(?:[- ]hand)?|front|back|rear)(\s+side)?\b", re.IGNORECASE
)
PREPOSITION_BEFORE = re.compile(
    r"\b(on|to|at|in)\s+(?:(?:the|a|an|my|your|our|this|that)\s+)?$", re.IGNORECASE
)


def possessive_sides(command: str, finder, relations) -> list[tuple]:
    """Relation phrases said with a possessive ("on the camera body's left", "to the tin's right-hand side").

    Each is read as the known phrase it rephrases ("on the left of") and returned as (a relation match over
    the preposition and determiner, so that the owner is its reference; the span of the possessive and the
    side words). A rephrasing that is no known phrase ("on the box's back") is no relation phrase.
    """
    from sceneman_cli.language.relation_phrases import RelationMatch

    sides = [(m.start(), m.end(), m) for m in POSSESSIVE_SIDE.finditer(command)]
    if not sides:
        return []
    mentions = finder.find(command, exclude=[(start, end) for start, end, _ in sides])
    found = []
    for start, end, side in sides:
        owner = next((m for m in mentions if m.end == start), None)
        before = PREPOSITION_BEFORE.search(command[: owner.start]) if owner else None
        if before is None:
            continue
        side_words = re.findall(r"[a-z]+", side.group(1).lower()) + (["side"] if side.group(2) else [])
        known = relations.relation_of((before.group(1).lower(), "the", *side_words, "of"))
        if known is not None:
            text = command[before.start() : end]
            match = RelationMatch(*known, text, before.start(), owner.start, "exact", 0)
            found.append((match, (start, end)))
    return found


MAX_CLAUSES = 4  # relations one command may combine ("left of the plate, close to the bowl and ...")


# Words that take back what was just said: "on top of the box? no wait, on top of the tin".
CORRECTION = re.compile(r"\b(?:no|nope|not|sorry|rather|actually|instead|wait|i mean)\b", re.IGNORECASE)


def corrected_from(command: str, clauses: list, mentions: list, modifiers: set[str]) -> int:
    """The index of the last clause that corrects the ones before it (0: none does)."""
    for k in range(len(clauses) - 1, 0, -1):
        said = list_after(command, mentions, clauses[k - 1].end, None, modifiers)
        start = max([clauses[k - 1].end, *(m.end for m in said if m.end <= clauses[k].start)])
        # a fuzzy match may have taken the cue in ("no, in front of" for "in front of")
        spoken = re.findall(r"[\w']+", clauses[k].text)
        leading = " ".join(spoken[: max(len(spoken) - len(clauses[k].phrase.split()), 0)])
        if CORRECTION.search(command[start : clauses[k].start] + " " + leading):
            return k
    return 0


def qualifying_side(command: str, match) -> bool:
    """Whether a relation match is a side said without its "of" and ended by punctuation ("the spools on
    the right, the blue one and the white one"): it says which objects are meant, not where to put one."""
    return (
        match.kind == "fuzzy"
        and match.phrase.endswith(" of")
        and not re.search(r"\bof\b", match.text)
        and re.match(r"\s*(?:[,;:.!?]|$)", command[match.end :]) is not None
    )


def names_support(references: list, clause, scene: Scene) -> bool:
    """Whether a clause only says what the target stands on ("... on the table"): furniture the placer finds
    the target's support on anyway, not a further relation to fulfil."""
    return clause.relation == "on_top" and all(
        not scene.get(oid).movable for m in references for oid in m.ids
    )


def with_pronouns(command: str, mentions: list, pronouns: list, clauses: list, target, modifiers) -> list:
    """The mentions, with every pronoun in a reference slot as a mention of the objects it refers to."""
    from sceneman_cli.language.pronouns import reference_pronouns

    glue = LIST_GLUE | modifiers
    resolved = reference_pronouns(command, pronouns, mentions, clauses, target, glue)
    return sorted([*mentions, *resolved], key=lambda m: m.start)


def _relation_hypothesis(match) -> Hypothesis:
    relation = Hypothesis(
        match.relation, match.end - match.start, match.text, match.kind == "exact", match.kind
    )
    relation.phrase, relation.distance = match.phrase, match.distance
    return relation


def _hypothesis(oid: str, mention) -> Hypothesis:
    corrected = mention.corrected or None
    return Hypothesis(
        oid,
        mention.end - mention.start,
        mention.text,
        mention.kind == "exact",
        mention.kind,
        corrected=corrected,
    )


def ground_in_scene(
    command: str,
    entities: list[Entity],
    scene: Scene,
    finder,
    relations,
    modifiers: set[str],
    seed: int | None = 0,
) -> tuple[Phrases, Grounding]:
    """Ground a command in a scene: relation phrase (closed class), object mentions, roles, distinct ids."""
    from sceneman_cli.language.mentions import check_count
    from sceneman_cli.language.pronouns import PronounMention, find_pronouns

    if not command.strip():
        raise InputError("empty command")
    listing = ", ".join(f"{obj.name} ({obj.id})" for obj in scene.objects)
    # whole names mask relation words ("left" in "left shoe"); parts of names do not ("hand" of a hand
    # plane in "on the right-hand side of"), except a head noun outside every phrase said exactly ("mug"
    # in "the blue mug in front of" is two edits from "up in front of"; "top" in "on top of" stays a
    # relation word beside a spinning top); pronouns are never relation words ("keeping it close to")
    possessive = possessive_sides(command, finder, relations)
    sides = [side for _, side in possessive]  # kept out of mentions and relation phrases alike
    found_mentions = finder.find(command, sides, fuzzy=False)
    exact_mentions = [m for m in found_mentions if m.kind != "partial"]
    pronouns = find_pronouns(command, exact_mentions)
    masked = [(m.start, m.end) for m in [*exact_mentions, *pronouns]]
    masked += [(match.start, side[1]) for match, side in possessive]
    candidates = relations.candidates(command, masked)
    said_exactly = [c for c in candidates if c.kind == "exact"]
    heads = [
        (m.start, m.end)
        for m in found_mentions
        if m.kind == "partial"
        and set(m.ids) & set(m.heads)
        and not any(m.overlaps(c.start, c.end) for c in said_exactly)
    ]
    # a candidate is a window of unmasked words, so masking the head nouns too only drops those over them
    candidates = [c for c in candidates if not any(c.start < end and start < c.end for start, end in heads)]
    masked += heads
    found = [match for match, _ in possessive] + relations.matches(command, masked, MAX_CLAUSES, candidates)
    if len(found) > 1:  # "the two spools on the right, the blue one ...": a side that qualifies a name
        found = [m for m in found if not qualifying_side(command, m)] or found
    found = found[:MAX_CLAUSES]
    match = found[0] if found else None
    if match is None:
        named = [m.text for m in exact_mentions]
        between = command[exact_mentions[0].end : exact_mentions[1].start].strip() if len(named) > 1 else ""
        words = f" (the words between {named[0]!r} and {named[1]!r}: {between!r})" if between else ""
        raise InputError(
            f"no known relation phrase in {command!r}{words}; known relations: {', '.join(RELATIONS)}"
        )
    further: list[tuple] = []  # a compound command's (relation match, reference mentions) after the first
    clauses = sorted(found, key=lambda m: m.start)
    mentions = None
    if len(clauses) > 1:
        mentions = finder.find(command, exclude=[*((m.start, m.end) for m in clauses), *sides])
        first = (clauses[0].start, clauses[0].end)
        target = assign_roles(command, mentions, first, entities, modifiers)[0]
        mentions = with_pronouns(command, mentions, pronouns, clauses, target, modifiers)
        clauses = clauses[corrected_from(command, clauses, mentions, modifiers) :]
        ends = [c.start for c in clauses[1:]] + [None]
        listed = [
            list_after(command, mentions, c.end, target, modifiers, end)
            for c, end in zip(clauses, ends, strict=True)
        ]
        stated = [
            (c, refs) for c, refs in zip(clauses, listed, strict=True) if not names_support(refs, c, scene)
        ]
        # a compound command names its target first (or last, after every relation phrase: "behind the cold
        # pack and left of the gauze box: that's where the pill bottle goes") and objects after every
        # relation phrase, before the next
        said_around = target is not None and (target.end <= first[0] or target.start >= clauses[-1].end)
        if said_around and all(listed) and stated:
            (match, _), further = stated[0], stated[1:]
        else:
            mentions = None
    if mentions is None:
        mentions = finder.find(command, exclude=[(match.start, match.end), *sides])
        if pronouns:  # which object a pronoun stands for depends on which one is the target
            target = assign_roles(command, mentions, (match.start, match.end), entities, modifiers)[0]
            mentions = with_pronouns(command, mentions, pronouns, [match], target, modifiers)
    target, references, ignored = assign_roles(
        command, mentions, (match.start, match.end), entities, modifiers
    )
    ignored = [m for m in ignored if not any(m in refs for _, refs in further)]
    if target is None:
        before = command[: match.start].strip(" ,")
        ner = [e.text for e in entities if e.label == "TRG"]
        said = normalise(ner[0] if ner else before) or before
        raise InputError(f"no object matches {said!r}; objects are: {listing}")
    if not references:
        after = command[match.end :].strip(" ,.!?")
        raise InputError(f"no object matches {normalise(after) or after!r}; objects are: {listing}")
    for mention in [target, *references]:
        check_count(mention)
    if target.plural and len(target.ids) > 1:
        raise InputError(
            f"{target.text!r} names {len(target.ids)} objects; sceneman moves one object at a time"
        )
    rng = np.random.default_rng(seed)
    movable = [oid for oid in target.ids if scene.get(oid).movable]
    if not movable:
        raise InputError(f"target {target.ids[0]!r} ({normalise(target.text)!r}) is not movable")
    # resolve unique mentions first, so that "the tea next to the mint tea" leaves the apple tea
    slots = [("target", target, movable)] + [(f"references[{i}]", m, m.ids) for i, m in enumerate(references)]
    slots += [
        (f"also[{j}].references[{i}]", m, m.ids)
        for j, (_, refs) in enumerate(further)
        for i, m in enumerate(refs)
    ]
    chosen: dict[str, list[str]] = {}
    ambiguous: dict[str, list[str]] = {}
    dropped: list[str] = []

    def clause(key: str) -> str:  # "target", "references[0]" -> "", "also[1].references[0]" -> "also[1]"
        return key.partition(".")[0] if key.startswith("also") else ""

    slot_of = {id(mention): key for key, mention, _ in slots}
    # a pronoun comes after what it refers to, and means the objects chosen for it ("the tea ... close to it")
    order = sorted(slots, key=lambda s: (isinstance(s[1], PronounMention), s[1].plural, len(s[2])))
    for key, mention, ids in order:
        if isinstance(mention, PronounMention):
            ids = [oid for m in mention.antecedents for oid in chosen.get(slot_of.get(id(m)), m.ids)]
        # distinct from the target and from the other references of the same relation; a further relation
        # may name an object another one names ("among the jar, the tin and the cup, right against the tin")
        taken = {
            oid for k, picked in chosen.items() if k == "target" or clause(k) == clause(key) for oid in picked
        }
        free = [oid for oid in ids if oid not in taken]
        if not free:
            named = sum(1 for k, _, _ in slots if k != "target" and clause(k) == clause(key))
            if key != "target" and named > 1:
                dropped.append(mention.text)
                continue
            raise InputError(
                f"{normalise(mention.text)!r} can only be {', '.join(ids)}, "
                "which another phrase already names"
            )
        if mention.plural and key != "target":
            chosen[key] = free
        elif len(free) > 1:
            pick = free[int(rng.integers(len(free)))]
            chosen[key], ambiguous[key] = [pick], free
        else:
            chosen[key] = free
    target_hypothesis = _hypothesis(chosen["target"][0], target)
    kept = [
        _hypothesis(oid, mention)
        for i, mention in enumerate(references)
        for oid in chosen.get(f"references[{i}]", [])
    ]
    also = [
        (
            _relation_hypothesis(clause),
            [
                _hypothesis(oid, m)
                for i, m in enumerate(refs)
                for oid in chosen.get(f"also[{j}].references[{i}]", [])
            ],
        )
        for j, (clause, refs) in enumerate(further)
    ]
    grounding = Grounding(_relation_hypothesis(match), target_hypothesis, kept, ambiguous, dropped, also)
    for relation, refs in [(grounding.relation, kept), *also]:
        problem = RELATIONS[relation.id].reference_count_problem(len(refs))
        if problem:
            raise InputError(f"{problem}: {command!r}")
    phrases = Phrases(match.text, target.text, [m.text for m in references])
    phrases.also = [(clause.text, [m.text for m in refs]) for clause, refs in further]
    phrases.ignored = [m.text for m in ignored]
    return phrases, grounding
