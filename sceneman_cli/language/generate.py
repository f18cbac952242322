"""Generate labelled commands from templates: ``{"text", "entities": [[start, end, label]]}``.

Labels follow the paper: REL (the relation phrase), TRG (the target object) and REF (each reference).
Object spans cover the modifiers and the name but not the determiner ("the red mug" -> "red mug").
Every span is checked against spaCy's tokenizer; a command whose spans do not fall on token boundaries
is dropped and counted, never written silently.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from sceneman_cli.language.templates import Templates

DETERMINERS = [("the ", 0.62), ("", 0.16), ("a ", 0.07), ("my ", 0.04), ("that ", 0.05), ("this ", 0.06)]
QUESTION_STARTS = ("could ", "can ", "would ", "will ")


@dataclass
class Command:
    text: str
    entities: list[tuple[int, int, str]]
    relation: str
    target: str
    references: list[str]

    def to_dict(self) -> dict:
        return {
            "text": self.text,
            "entities": [list(e) for e in self.entities],
            "relation": self.relation,
            "target": self.target,
            "references": self.references,
        }


@dataclass
class GenerationReport:
    commands: list[Command] = field(default_factory=list)
    misaligned: list[str] = field(default_factory=list)


class _Builder:
    """Concatenates text while recording entity offsets."""

    def __init__(self):
        self.parts: list[str] = []
        self.length = 0
        self.entities: list[tuple[int, int, str]] = []

    def text(self, piece: str) -> None:
        self.parts.append(piece)
        self.length += len(piece)

    def entity(self, piece: str, label: str) -> None:
        self.entities.append((self.length, self.length + len(piece), label))
        self.text(piece)


def _weighted(rng: random.Random, options: list[tuple[str, float]]) -> str:
    return rng.choices([o for o, _ in options], weights=[w for _, w in options])[0]


class CommandGenerator:
    """Draws commands from templates with a seeded generator (``random.Random(seed)``)."""

    def __init__(self, templates: Templates, split: str, seed: int, objects: list[str] | None = None):
        self.templates = templates
        self.rng = random.Random(seed)
        self.sentences = templates.sentences_for(split)
        self.names = objects if objects is not None else templates.names_for(split)
        self.use_modifiers = objects is None  # names from a real scene are used as they are
        self.relations = list(templates.relation_phrases)

    def _reference_count(self, relation: str) -> int:
        if relation == "between":
            return 2
        if relation == "among":
            return self.rng.choice([2, 3])
        return 1 if self.rng.random() < 0.85 else 2

    def _object(self, builder: _Builder, name: str, label: str) -> None:
        rng = self.rng
        builder.text(_weighted(rng, DETERMINERS))
        if self.use_modifiers and rng.random() < 0.3:
            kinds = list(self.templates.modifiers)
            chosen = sorted(rng.sample(range(len(kinds)), 2 if rng.random() < 0.2 else 1))
            name = " ".join([rng.choice(self.templates.modifiers[kinds[k]]) for k in chosen] + [name])
        builder.entity(name, label)

    def _references(self, builder: _Builder, names: list[str]) -> None:
        for i, name in enumerate(names):
            if i > 0:
                last = i == len(names) - 1
                builder.text(
                    self.rng.choice([" and ", ", and "])
                    if last and len(names) > 2
                    else (" and " if last else ", ")
                )
            self._object(builder, name, "REF")

    def one(self) -> Command:
        rng = self.rng
        relation = rng.choice(self.relations)
        phrase = rng.choice(self.templates.relation_phrases[relation])
        count = self._reference_count(relation)
        if len(self.names) < count + 1:
            raise ValueError(f"need at least {count + 1} object names (got {len(self.names)})")
        target, *references = rng.sample(self.names, count + 1)
        return self._sentence(relation, phrase, target, references, plain=False)

    def command_for(self, relation: str, target: str, references: list[str]) -> Command:
        """A command for a given task, as shown to a demonstrator: no fillers, sentence case."""
        phrase = self.rng.choice(self.templates.relation_phrases[relation])
        return self._sentence(relation, phrase, target, references, plain=True)

    def _sentence(
        self, relation: str, phrase: str, target: str, references: list[str], plain: bool
    ) -> Command:
        rng = self.rng
        template = rng.choice(self.sentences)
        if not plain and rng.random() < 0.3:
            template = template.replace(",", "")
        builder = _Builder()
        fillers = self.templates.fillers
        if not plain and fillers["before"] and rng.random() < 0.15:
            builder.text(rng.choice(fillers["before"]))
        for piece in re.split(r"(\{target\}|\{rel\}|\{refs\})", template):
            if piece == "{target}":
                self._object(builder, target, "TRG")
            elif piece == "{rel}":
                builder.entity(phrase, "REL")
            elif piece == "{refs}":
                self._references(builder, references)
            else:
                builder.text(piece)
        if not plain and fillers["after"] and rng.random() < 0.15:
            builder.text(rng.choice(fillers["after"]))
        text = "".join(builder.parts)
        question = text.lower().startswith(QUESTION_STARTS)
        if plain:
            text = text[0].upper() + text[1:] + ("?" if question else ".")
            return Command(text, builder.entities, relation, target, references)
        text += rng.choice(["?", "?", ""] if question else [".", ".", "", "!"])
        case = rng.random()
        if case < 0.7:
            text = text[0].upper() + text[1:]
        elif case < 0.75:
            text = text.upper()
        elif case < 0.8:
            text = text.title()
        return Command(text, builder.entities, relation, target, references)


def misaligned_spans(nlp, command: Command) -> list[str]:
    """The entity texts that do not start and end on token boundaries."""
    doc = nlp.make_doc(command.text)
    return [command.text[s:e] for s, e, label in command.entities if doc.char_span(s, e, label=label) is None]


def generate_commands(
    templates: Templates,
    count: int,
    seed: int,
    split: str = "train",
    objects: list[str] | None = None,
    on_command: Callable[[], None] | None = None,
) -> GenerationReport:
    """``count`` token-aligned commands; misaligned ones are dropped and reported.

    ``on_command()`` is called after each kept command (progress).
    """
    import spacy

    nlp = spacy.blank("en")
    generator = CommandGenerator(templates, split, seed, objects)
    report = GenerationReport()
    attempts = 0
    while len(report.commands) < count:
        attempts += 1
        if attempts > 3 * count + 100:
            raise RuntimeError(
                f"too many misaligned commands ({len(report.misaligned)}); check the templates"
            )
        command = generator.one()
        bad = misaligned_spans(nlp, command)
        if bad:
            report.misaligned.append(f"{command.text!r}: {', '.join(map(repr, bad))}")
            continue
        report.commands.append(command)
        if on_command:
            on_command()
    return report


def iter_docs(nlp, commands: list[Command]) -> Iterator:
    """spaCy Docs with the commands' entities set (for a DocBin)."""
    for command in commands:
        doc = nlp.make_doc(command.text)
        doc.ents = [doc.char_span(s, e, label=label) for s, e, label in command.entities]
        yield doc
