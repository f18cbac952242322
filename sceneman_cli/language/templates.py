"""The YAML templates under ``templates/``: relation phrases, sentence templates, object vocabulary."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    RootModel,
    StringConstraints,
    ValidationError,
)

from sceneman_cli.errors import InputError
from sceneman_cli.relation_catalog import RELATIONS
from sceneman_cli.scene.model import RelationId
from sceneman_cli.validation import raise_for

SPLITS = ("train", "dev")
SLOTS = ("{target}", "{rel}", "{refs}")
DEV_SHARE = 5  # one name in five goes to dev


def default_templates_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "templates"


def name_split(name: str) -> str:
    """Stable train/dev split of object names (independent of their order in the file)."""
    bucket = int(hashlib.sha1(name.encode()).hexdigest(), 16) % DEV_SHARE
    return "dev" if bucket == 0 else "train"


@dataclass(frozen=True)
class Templates:
    relation_phrases: dict[str, list[str]]
    sentences: dict[str, list[str]]  # split -> templates
    fillers: dict[str, list[str]]  # "before"/"after" -> words said around a command
    names: list[str]
    modifiers: dict[str, list[str]]  # kind (size, state, colour, material) -> words, in English order

    def names_for(self, split: str) -> list[str]:
        return self.names if split == "all" else [n for n in self.names if name_split(n) == split]

    def sentences_for(self, split: str) -> list[str]:
        return (
            [s for part in SPLITS for s in self.sentences[part]] if split == "all" else self.sentences[split]
        )

    def phrase_table(self) -> list[tuple[str, str]]:
        """(relation id, phrase) pairs, for grounding relation phrases."""
        return [(rid, phrase) for rid, phrases in self.relation_phrases.items() for phrase in phrases]


Phrase = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1)]


def _has_slots(sentence: str) -> str:
    missing = [slot for slot in SLOTS if slot not in sentence]
    if missing:
        raise ValueError(f"missing {', '.join(missing)}")
    return sentence


Sentence = Annotated[Phrase, AfterValidator(_has_slots)]


class _RelationsFile(RootModel[dict[RelationId, list[Phrase]]]):
    pass


class _Fillers(BaseModel):
    model_config = ConfigDict(extra="forbid")
    before: list[str] = Field(default_factory=list)
    after: list[str] = Field(default_factory=list)


class _CommandsFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    train: list[Sentence] = Field(min_length=1)
    dev: list[Sentence] = Field(min_length=1)
    fillers: _Fillers = Field(default_factory=_Fillers)


class _ObjectsFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    names: dict[str, list[Phrase]] = Field(min_length=1)
    modifiers: dict[str, list[Phrase]] = Field(min_length=1)


def _validated(model, path: Path):
    from sceneman_cli.fileio import load_yaml

    try:
        return model.model_validate(load_yaml(path))
    except ValidationError as exc:
        raise_for(exc, str(path))


def load_templates(folder: Path | None = None) -> Templates:
    """Load and check the three template files; errors name the file and entry.

    ``relations.yaml`` adds phrasings to the phrase each relation's spec gives (built in, or declared by a
    loaded dataset or model file); a relation it does not list is said by its spec's phrase alone.
    """
    folder = folder or default_templates_dir()
    relations = _validated(_RelationsFile, folder / "relations.yaml").root
    commands = _validated(_CommandsFile, folder / "commands.yaml")
    objects = _validated(_ObjectsFile, folder / "objects.yaml")
    names = [n for group in objects.names.values() for n in group]
    if len(names) != len(set(names)):
        raise InputError(f"{folder / 'objects.yaml'}: names repeat")
    if any(not words for words in objects.modifiers.values()):
        raise InputError(f"{folder / 'objects.yaml'}: every modifier kind needs words")
    phrases = {rid: [p.lower() for p in relations.get(rid, [])] for rid in RELATIONS}
    for rid, spec in RELATIONS.items():  # every relation is also said the way its spec says it
        phrases[rid] += [p for p in (spec.phrase, *spec.phrases) if p not in phrases[rid]]
    return Templates(
        phrases,
        {"train": commands.train, "dev": commands.dev},
        {"before": commands.fillers.before, "after": commands.fillers.after},
        names,
        objects.modifiers,
    )
