"""Command -> phrases -> grounded relation, target and references: what `parse` and `place` run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sceneman_cli.errors import InputError
from sceneman_cli.language.grounding import Grounding, Phrases, ground_in_scene, phrases_from
from sceneman_cli.language.ner import Entity, extract_entities, load_ner
from sceneman_cli.language.templates import load_templates
from sceneman_cli.scene.model import Scene


@dataclass
class ParsedCommand:
    command: str
    entities: list[Entity]
    phrases: Phrases
    grounding: Grounding | None = None
    relation_only: dict | None = None  # relation grounding when no scene is given

    def to_dict(self) -> dict:
        out = {
            "command": self.command,
            "entities": [e.to_dict() for e in self.entities],
            "phrases": self.phrases.to_dict(),
            "fallback": self.phrases.fallback,
            "ignored": self.phrases.ignored,
        }
        if self.grounding is not None:
            out["grounding"] = self.grounding.to_dict()
            out["ambiguous"] = self.grounding.ambiguous
        elif self.relation_only is not None:
            out["grounding"] = {"relation": self.relation_only}
        return out


MAX_COMMAND_LENGTH = 1000


def check_command(command: str) -> None:
    """A command is non-empty, printable text of reasonable length (spoken commands are short)."""
    if not command.strip():
        raise InputError("empty command")
    if len(command) > MAX_COMMAND_LENGTH:
        raise InputError(f"command too long ({len(command)} characters; at most {MAX_COMMAND_LENGTH})")
    try:
        command.encode("utf-8")
    except UnicodeEncodeError:
        raise InputError(
            f"command is not valid text (undecodable bytes): {command.encode('utf-8', 'replace')!r}"
        ) from None


class CommandParser:
    """Loads the NER model and the relation phrases once; parses and grounds many commands."""

    def __init__(self, ner_path: Path | None = None, templates_dir: Path | None = None, seed: int = 0):
        from sceneman_cli.language.mentions import protected_words
        from sceneman_cli.language.relation_phrases import RelationMatcher

        self.nlp = load_ner(ner_path)
        templates = load_templates(templates_dir)
        self.relation_phrases = templates.phrase_table()
        self.relations = RelationMatcher(self.relation_phrases)
        self.modifiers = {
            w for words in templates.modifiers.values() for m in words for w in m.lower().split()
        }
        self.protected = protected_words(templates) | self.modifiers
        self._finders: dict[int, tuple[Scene, object]] = {}
        self.seed = seed
        self._add_user_relation_phrases()

    def _add_user_relation_phrases(self) -> None:
        """Mark the phrases of user-defined relations as REL with spaCy's entity ruler.

        The NER never saw them in training and splits them ("apple tea diagonally" + "behind"); the ruler
        runs after it and overwrites what overlaps, as spaCy's own pipelines combine rules with a model.
        Retraining the NER on commands generated with the new phrases makes this unnecessary.
        """
        from sceneman_cli.relation_catalog import BUILTIN

        phrases = sorted({phrase for rid, phrase in self.relation_phrases if rid not in BUILTIN})
        if not phrases:
            return
        ruler = self.nlp.add_pipe(
            "entity_ruler", name="user_relations", last=True,
            config={"overwrite_ents": True, "phrase_matcher_attr": "LOWER"},
        )  # fmt: skip
        ruler.add_patterns([{"label": "REL", "pattern": phrase} for phrase in phrases])

    def finder(self, scene: Scene):
        """The scene's mention finder, built once per scene object."""
        from sceneman_cli.language.mentions import MentionFinder

        key = id(scene)
        if key not in self._finders or self._finders[key][0] is not scene:
            self._finders[key] = (scene, MentionFinder(self.nlp, scene, self.modifiers, self.protected))
        return self._finders[key][1]

    def entities(self, commands: list[str]) -> list[list[Entity]]:
        return extract_entities(self.nlp, commands)

    def parse(
        self,
        command: str,
        scene: Scene | None = None,
        entities: list[Entity] | None = None,
        seed: int | None = None,
    ) -> ParsedCommand:
        """Phrases of ``command`` and, with a scene, their grounding; ``seed`` picks among ties.

        Each call seeds its own generator, so a command grounds the same way wherever it stands in a batch.
        """
        check_command(command)
        seed = self.seed if seed is None else seed
        entities = self.entities([command])[0] if entities is None else entities
        if scene is not None:
            phrases, grounding = ground_in_scene(
                command, entities, scene, self.finder(scene), self.relations, self.modifiers, seed
            )
            return ParsedCommand(command, entities, phrases, grounding)
        # without a scene: the NER's object phrases, and the relation phrase outside them
        phrases = phrases_from(command, entities, self.relation_phrases)
        objects = [(e.start, e.end) for e in entities if e.label in ("TRG", "REF")]
        match = self.relations.match(command, objects)
        relation = None
        if match is not None:
            phrases.relation = match.text
            relation = {**match.to_dict(), "ambiguous": []}
        return ParsedCommand(command, entities, phrases, relation_only=relation)
