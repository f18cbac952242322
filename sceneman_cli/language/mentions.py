"""Scene-aware mention finding: which of the scene's objects a command names, and where.

At parse time the scene is known, so object mentions are found by matching the scene's names against
the command with spaCy's ``PhraseMatcher`` over lemmas (a rule-based English noun singulariser: the
blank pipeline has no lemmatizer, and names need no more), instead of asking the NER to find the words:

* every contiguous run of a name's words is a pattern ("tomato soup can", "soup can", "can", "tomato
  soup"), except runs of modifiers or function words alone ("red", "of") that are not the name's head
  noun ("glass" of "wine glass" is one); where matches overlap the
  longest wins (spaCy's ``filter_spans``), so "table lamp" beats "table";
* a match is ``exact`` (the words as written), ``lemma`` (a plural or other inflection), ``partial``
  (part of the name) or ``fuzzy`` (a word within a small edit distance of a name's word: "mustrad", or
  after a determiner at most the first half of exactly one: "the loco");
* a plural head noun ("the cups", "among the jars") names every object with that head, and a count
  ("the two candles", "both mugs") must match how many there are; a name's head is its last word and,
  in "X of Y", X too (a "box of paper clips" is a box and the paper clips);
* a head noun names the objects it heads before those it only qualifies: "the pencil" is the yellow
  pencil, not the pencil cup; a plural of several words of one name, not its head, names that object
  ("the sticky notes": the sticky note pad), while one such word does not ("the birds": no bird feeder);
* words of one name said side by side in another order name it ("the track box": the box of track
  pieces);
* a head noun said once is shared (``elided``): "the red and the blue spool", "the blue one" (of the
  spools named before), and "both spools, the red and the blue one" names the two spelled out.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from sceneman_cli.errors import InputError
from sceneman_cli.scene.model import Scene

DETERMINERS = frozenset(["the", "a", "an"])
FUNCTION_WORDS = frozenset(["of", "the", "a", "an", "and", "with", "for", "in", "on", "to", "de"])
COUNTS = {"two": 2, "three": 3, "four": 4, "five": 5, "both": 2, "pair": 2, "2": 2, "3": 3, "4": 4, "5": 5}
EVERY = frozenset(["all", "every", "each"])
FUZZY_MIN_LETTERS = 4
_IRREGULAR = {"knives": "knife", "leaves": "leaf", "shelves": "shelf", "halves": "half", "loaves": "loaf",
              "mice": "mouse", "teeth": "tooth", "feet": "foot", "geese": "goose"}  # fmt: skip


def singular(word: str) -> str:
    """A rule-based English singular of a lower-case noun ("glasses" -> "glass", "berries" -> "berry")."""
    if word in _IRREGULAR:
        return _IRREGULAR[word]
    if len(word) <= 3 or not word.endswith("s") or word.endswith(("ss", "us", "is", "'s")):
        return word
    if word.endswith("ies") and len(word) > 4:
        return word[:-3] + "y"
    if word.endswith(("ses", "xes", "zes", "ches", "shes", "oes")):
        return word[:-2]
    return word[:-1]


def head_ends(words: list[str]) -> set[int]:
    """Where the runs of a name that end with a head noun end: after its last word and, in "X of Y",
    after X as well (a "box of paper clips" is a box and the paper clips)."""
    return {len(words), words.index("of")} if "of" in words[1:-1] else {len(words)}


def fuzzy_bound(letters: int) -> int:
    """Edits allowed when matching a word of this length to a name's word."""
    return 0 if letters < FUZZY_MIN_LETTERS else 1 if letters <= 6 else 2


@dataclass
class Mention:
    text: str
    start: int  # character span in the command
    end: int
    ids: list[str]  # every object this mention may name (best matches only)
    kind: str  # exact, lemma, partial, plural, fuzzy, elided (pronoun: see pronouns.py)
    score: int  # name words matched
    plural: bool = False
    count: int | None = None  # "the two candles" -> 2; "all the cups" -> -1 (every one)
    corrected: dict[str, str] = field(default_factory=dict)  # fuzzy: command word -> name word
    heads: list[str] = field(default_factory=list)  # every object its head noun heads ("spool": all spools)

    def overlaps(self, start: int, end: int) -> bool:
        return self.start < end and start < self.end


class MentionFinder:
    """Finds mentions of one scene's objects in commands (built once per scene and parser)."""

    def __init__(self, nlp, scene: Scene, modifiers: set[str], protected: set[str]):
        from spacy.matcher import PhraseMatcher

        self.nlp = nlp
        self.scene = scene
        self.protected = protected  # words a typo correction never turns into a name ("place", "plate")
        self.matcher = PhraseMatcher(nlp.vocab, attr="LEMMA")
        self.patterns: dict[str, list[tuple[str, int, bool]]] = {}  # key -> (id, words, is head)
        self.name_words: set[str] = set()
        self._name_words: dict[str, set[str]] = {}  # object id -> its name's words (see _words_of)
        self.joined: set[str] = set()
        self.modifiers = modifiers
        for obj in scene.objects:
            # names only: ids carry qualifiers ("candlestick_left") that read as relation words
            doc = self._lemmatised(obj.name.lower())
            lemmas = [t.lemma_ for t in doc if not t.is_punct]
            self.name_words.update(w for w in lemmas if w.isalpha())
            n = len(doc)
            ends_with_head = head_ends([t.lower_ for t in doc])
            for i in range(n):
                for j in range(i + 1, n + 1):
                    run = [t.lemma_ for t in doc[i:j]]
                    # "red" alone is no mention of the red mug, but a head noun is ("wine glass")
                    if j < n and all(w in modifiers or w in FUNCTION_WORDS or not w.isalnum() for w in run):
                        continue
                    if doc[i].is_punct or doc[j - 1].is_punct or run[0] in FUNCTION_WORDS:
                        continue
                    self._add(" ".join(run), doc[i:j].as_doc(), (obj.id, j - i, j in ends_with_head))
            if len(lemmas) > 1:  # written as one word: "cheeseboard" for "cheese board"
                joined = "".join(lemmas)
                self._add(joined, self._lemmatised(joined), (obj.id, len(lemmas), True))
                self.joined.add(joined)

    def _add(self, key: str, pattern, entry: tuple[str, int, bool]) -> None:
        if key not in self.patterns:
            self.patterns[key] = []
            self.matcher.add(key, [pattern])
        if entry not in self.patterns[key]:
            self.patterns[key].append(entry)

    def _lemmatised(self, text: str, corrections: dict[int, str] | None = None):
        doc = self.nlp.make_doc(text)
        for token in doc:
            token.lemma_ = (corrections or {}).get(token.i) or singular(token.lower_)
        return doc

    def find(self, command: str, exclude: list[tuple[int, int]] = (), fuzzy: bool = True) -> list[Mention]:
        """Mentions in ``command`` outside the ``exclude`` spans (e.g. the relation phrase).

        A possessive is a mention only when its "'s" is excluded (a relation's side: "the box's left")."""
        from spacy.util import filter_spans

        doc = self._lemmatised(command)
        corrections = {}
        if fuzzy:
            corrections = self._corrections(doc, exclude)
            if corrections:
                doc = self._lemmatised(command, {i: w for i, (_, w) in corrections.items()})
        spans = [doc[s:e] for _, s, e in self.matcher(doc)]
        spans = [s for s in spans if not any(s.start_char < e and b < s.end_char for b, e in exclude)]
        mentions = []
        for span in sorted(filter_spans(spans), key=lambda s: s.start):
            following = doc[span.end] if span.end < len(doc) else None
            possessive = following is not None and following.text in ("'", "'s", "’s", "’")
            if possessive and not any(b <= following.idx < e for b, e in exclude):
                continue  # a possessive ("the tumblers' friend") qualifies another noun, not a side of it
            key = " ".join(t.lemma_ for t in span)
            entries = self.patterns[key]
            best = max(w for _, w, _ in entries)
            last = span[-1]
            plural = last.lower_ != last.lemma_ and last.i not in corrections and last.lower_.endswith("s")
            # a word spelled as a name spells it is no plural ("the thermos" of the thermos flask)
            plural = plural and not any(last.lower_ in self._spelled(oid) for oid, _, _ in entries)
            heads = list(dict.fromkeys(oid for oid, _, head in entries if head))
            if plural and not heads:
                if best < 2:
                    continue  # "the birds" are no bird feeder
                plural = False  # several words of one name, though not its head: "the sticky notes" (pad)
            if plural:  # every object these words are the head of
                ids = heads
            else:
                ids = list(dict.fromkeys(oid for oid, w, _ in entries if w == best))
                # a head noun names an object it heads before one it only qualifies: "the pencil" is the
                # yellow pencil, not the pencil cup (as "the pencils" would be)
                ids = [oid for oid in ids if oid in heads] or ids
            # words just before a partial match that only some candidates' names hold narrow them down:
            # "the red block" is the red building block, "the blue tin" the blue paint tin
            start, ids = self._narrowed(doc, span.start, ids)
            if not ids:
                continue
            fixed = {doc[i].text: w for i, (_, w) in corrections.items() if start <= i < span.end}
            full = any(
                w == best and self._full_name_words(oid) == best for oid, w, _ in entries if oid in ids
            )
            if key in self.joined:
                kind = "fuzzy"
            elif fixed:
                kind = "fuzzy"
            elif plural:
                kind = "plural"
            else:
                kind = "exact" if span.text.lower() == key else "lemma"
                if not full:
                    kind = "partial"
            text_span = doc[start : span.end]
            mentions.append(
                Mention(text_span.text, text_span.start_char, text_span.end_char, ids, kind, best, plural,
                        self._count(doc, start), fixed, heads=self._headed_by(last.lemma_))
            )  # fmt: skip
        mentions = self._reordered(command, mentions)
        return self._without_spelled_out(doc, self._shared_heads(doc, self._elided_ones(doc, mentions)))

    @staticmethod
    def _reordered(command: str, mentions: list[Mention]) -> list[Mention]:
        """One mention for words of one name said side by side in another order: "the track box" is the
        box of track pieces, not the track layout board beside a box."""
        out: list[Mention] = []
        for mention in mentions:
            before = out[-1] if out else None
            common = [oid for oid in before.ids if oid in mention.ids] if before else []
            if common and not command[before.end : mention.start].strip():
                out[-1] = Mention(command[before.start : mention.end], before.start, mention.end, common,
                                  "partial", before.score + mention.score, mention.plural, before.count,
                                  {**before.corrected, **mention.corrected}, heads=mention.heads)  # fmt: skip
            else:
                out.append(mention)
        return out

    def _headed_by(self, word: str) -> list[str]:
        """Every object whose name ``word`` (a lemma) is the head noun of."""
        return list(dict.fromkeys(oid for oid, _, head in self.patterns.get(word, []) if head))

    def _narrowed(self, doc, end: int, ids: list[str]) -> tuple[int, list[str]]:
        """(first token, ids) of the words just before token ``end`` that narrow ``ids`` down to fewer
        objects whose names hold them ("blue" of the spools: the blue spool); (end, ids) when none do."""
        start = end
        while start > 0:
            narrowed = [oid for oid in ids if doc[start - 1].lemma_ in self._words_of(oid)]
            if not narrowed or len(narrowed) == len(ids):
                break
            ids, start = narrowed, start - 1
        return start, ids

    def _elided_ones(self, doc, mentions: list[Mention]) -> list[Mention]:
        """Mentions whose head noun is "one": "the blue one" is the blue one of the objects the nearest
        mention before it that the words narrow names or heads ("the two spools on the right, the blue one
        and the white one"; "the red spool next to the thimble and the white one")."""
        out = list(mentions)
        for token in doc:
            if token.lower_ not in ("one", "ones") or any(m.overlaps(token.idx, token.idx + 1) for m in out):
                continue
            start = token.i
            for before in reversed([m for m in out if m.end <= token.idx]):
                heads = before.heads or before.ids
                start, ids = self._narrowed(doc, token.i, heads)
                if start < token.i:
                    break
            if start == token.i:
                continue  # "that one" is a pronoun, "the one" names nothing
            span = doc[start : token.i + 1]
            out.append(Mention(span.text, span.start_char, span.end_char, ids, "elided", len(span) - 1,
                               token.lower_ == "ones", self._count(doc, start), heads=heads))  # fmt: skip
        return sorted(out, key=lambda m: m.start)

    def _shared_heads(self, doc, mentions: list[Mention]) -> list[Mention]:
        """Mentions of modifiers that share the head noun said after them: "the red and the blue spool"
        names the red spool and the blue spool."""
        out = list(mentions)
        for mention in mentions:
            anchor = mention
            while anchor.heads:
                i = doc.char_span(anchor.start, anchor.end, alignment_mode="expand").start
                i -= 1 if i > 0 and doc[i - 1].lower_ in DETERMINERS else 0
                if i == 0 or doc[i - 1].lower_ not in ("and", "or", ","):
                    break
                i -= 1
                i -= 1 if i > 0 and doc[i - 1].lower_ in DETERMINERS else 0
                start, ids = self._narrowed(doc, i, anchor.heads)
                if start == i or any(m.overlaps(doc[start].idx, doc[i - 1].idx + 1) for m in out):
                    break
                span = doc[start:i]
                anchor = Mention(span.text, span.start_char, span.end_char, ids, "elided", len(span),
                                 count=self._count(doc, start), heads=anchor.heads)  # fmt: skip
                out.append(anchor)
        return sorted(out, key=lambda m: m.start)

    @staticmethod
    def _without_spelled_out(doc, mentions: list[Mention]) -> list[Mention]:
        """Without a mention that the mentions after a comma (or colon) spell out: in "both spools, the red
        and the blue one" the spools named are the red one and the blue one, in "the spool, the white one"
        the white one."""
        out = []
        for k, mention in enumerate(mentions):
            spelled = []
            for later in mentions[k + 1 :]:  # the mentions right after it, each naming some of its objects
                if not set(later.ids) < set(mention.ids):
                    break
                spelled.append(later)
            said_after = spelled and re.search(r"[,:;]", doc.text[mention.end : spelled[0].start])
            several = mention.plural and len(spelled) >= 2
            one = not mention.plural and len(spelled) == 1 and spelled[0].kind == "elided"
            if said_after and (several or one):
                continue
            out.append(mention)
        return out

    def _spelled(self, oid: str) -> set[str]:
        """The words of an object's name as written, in lower case."""
        return {t.lower_ for t in self.nlp.make_doc(self.scene.get(oid).name)}

    def _words_of(self, oid: str) -> set[str]:
        """The singular words of an object's name (tokenised once per object: narrowing asks often)."""
        if oid not in self._name_words:
            self._name_words[oid] = {singular(t.lower_) for t in self.nlp.make_doc(self.scene.get(oid).name)}
        return self._name_words[oid]

    def _full_name_words(self, oid: str) -> int:
        return len(self.nlp.make_doc(self.scene.get(oid).name))

    def _count(self, doc, start: int) -> int | None:
        """A number or "both"/"all" within the three words before a mention."""
        for token in reversed(doc[max(0, start - 3) : start]):
            word = token.lower_
            if word in COUNTS:
                return COUNTS[word]
            if word in EVERY:
                return -1
            if token.is_punct or word in ("and", "or"):
                return None
        return None

    def _corrections(self, doc, exclude) -> dict[int, tuple[str, str]]:
        """Words within a small edit distance of exactly one name word (and not a word of the templates)."""
        from rapidfuzz.distance import OSA

        out = {}
        for token in doc:
            word = token.lower_
            lemma = singular(word)
            if (
                not word.isalpha()
                or len(word) < FUZZY_MIN_LETTERS
                or lemma in self.name_words
                or word in self.protected
                or lemma in self.protected
                or any(token.idx < e and b < token.idx + len(token) for b, e in exclude)
            ):
                continue
            bound = fuzzy_bound(len(word))
            scored = sorted(
                (OSA.distance(lemma, name, score_cutoff=bound), name)
                for name in self.name_words
                if abs(len(name) - len(lemma)) <= bound
            )
            scored = [(d, n) for d, n in scored if d <= bound]
            if scored and (len(scored) == 1 or scored[0][0] < scored[1][0]):
                out[token.i] = (word, scored[0][1])
                continue
            # a clipped word after a determiner ("the loco"): the start of exactly one name word
            # (at most its first half: "the book" is no bookend, "the pepper" no peppermint tea)
            clipped = [
                name for name in self.name_words if name.startswith(lemma) and 2 * len(lemma) <= len(name)
            ]
            after_determiner = token.i > 0 and doc[token.i - 1].lower_ in DETERMINERS
            if after_determiner and len(clipped) == 1:
                out[token.i] = (word, clipped[0])
        return out


def protected_words(templates) -> set[str]:
    """Words of the sentence templates, fillers and relation phrases: never typo-corrected into names."""
    text = " ".join(
        [
            *templates.sentences_for("all"),
            *templates.fillers["before"],
            *templates.fillers["after"],
            *(p for phrases in templates.relation_phrases.values() for p in phrases),
        ]
    )
    words = set(re.findall(r"[a-z]+", text.lower().replace("{target}", " ").replace("{refs}", " ")))
    pronouns = {"it", "them", "they", "both", "those", "these", "this", "that", "one", "there", "here"}
    return words | {singular(w) for w in words} | pronouns


def check_count(mention: Mention) -> None:
    if mention.count and mention.count > 0 and mention.plural and len(mention.ids) != mention.count:
        raise InputError(
            f"{mention.text!r}: {len(mention.ids)} objects match ({', '.join(mention.ids)}), "
            f"not {mention.count}"
        )
