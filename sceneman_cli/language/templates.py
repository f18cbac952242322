"""The YAML templates under ``templates/``: relation phrases, sentence templates, object vocabulary."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import read_text
from sceneman_cli.relations.catalog import RELATIONS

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


def _load_yaml(path: Path):
    import yaml

    try:
        return yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: invalid YAML: {exc}") from None


def load_templates(folder: Path | None = None) -> Templates:
    """Load and check the three template files; errors name the file and entry."""
    folder = folder or default_templates_dir()
    relations = _load_yaml(folder / "relations.yaml")
    commands = _load_yaml(folder / "commands.yaml")
    objects = _load_yaml(folder / "objects.yaml")
    problems = []
    if not isinstance(relations, dict):
        raise InputError(f"{folder / 'relations.yaml'}: expected a mapping of relation id to phrases")
    for rid in RELATIONS:
        phrases = relations.get(rid)
        if not phrases or not all(isinstance(p, str) and p.strip() for p in phrases):
            problems.append(f"{folder / 'relations.yaml'}: {rid}: needs a list of phrases")
    problems += [
        f"{folder / 'relations.yaml'}: {rid}: unknown relation" for rid in relations if rid not in RELATIONS
    ]
    for split in SPLITS:
        for i, sentence in enumerate((commands or {}).get(split) or []):
            missing = [slot for slot in SLOTS if slot not in sentence]
            if missing:
                problems.append(f"{folder / 'commands.yaml'}: {split}[{i}]: missing {', '.join(missing)}")
        if not (commands or {}).get(split):
            problems.append(f"{folder / 'commands.yaml'}: {split}: needs sentence templates")
    names = [n for group in (objects or {}).get("names", {}).values() for n in group]
    if len(names) != len(set(names)):
        problems.append(f"{folder / 'objects.yaml'}: names repeat")
    if problems:
        raise InputError(*problems)
    modifiers = {kind: list(words) for kind, words in objects.get("modifiers", {}).items()}
    return Templates(
        {rid: [p.strip().lower() for p in relations[rid]] for rid in RELATIONS},
        {split: list(commands[split]) for split in SPLITS},
        {where: list((commands.get("fillers") or {}).get(where) or []) for where in ("before", "after")},
        names,
        modifiers,
    )
