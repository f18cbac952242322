"""Templates, the object vocabulary, and generated training commands."""

import json

import pytest
import spacy

from sceneman_cli.language.generate import Command, generate_commands, misaligned_spans
from sceneman_cli.language.templates import load_templates, name_split
from sceneman_cli.relation_catalog import RELATIONS

from .conftest import SHIPPED_SCENE, template_frames


@pytest.fixture(scope="module")
def templates():
    return load_templates()


def test_templates_cover_every_relation_and_split_cleanly(templates):
    assert set(templates.relation_phrases) == set(RELATIONS)
    assert all(len(p) >= 3 for p in templates.relation_phrases.values())
    assert "on" in templates.relation_phrases["on_top"]  # YAML 1.1 would read a bare `on` as true
    assert len(templates.names) >= 300
    train, dev = set(templates.names_for("train")), set(templates.names_for("dev"))
    assert train and dev and not train & dev
    assert not set(templates.sentences["train"]) & set(templates.sentences["dev"])
    assert name_split("apple tea") == name_split("apple tea")  # stable, not order dependent


def test_generated_spans_label_what_was_inserted(templates):
    nlp = spacy.blank("en")
    report = generate_commands(templates, 400, seed=3)
    assert len(report.commands) == 400
    train_names = set(templates.names_for("train"))
    for command in report.commands:
        labels = [label for _, _, label in command.entities]
        assert (
            labels.count("REL") == 1
            and labels.count("TRG") == 1
            and labels.count("REF") == len(command.references)
        )
        texts = {
            label: [command.text[s:e].lower() for s, e, lab in command.entities if lab == label]
            for label in labels
        }
        assert texts["REL"][0] in templates.relation_phrases[command.relation]
        assert texts["TRG"][0].endswith(command.target) and command.target in train_names
        assert all(t.endswith(r) for t, r in zip(texts["REF"], command.references, strict=True))
        assert not texts["TRG"][0].startswith(("the ", "a ", "my "))  # determiners stay outside the span
        assert misaligned_spans(nlp, command) == []
    relations = {c.relation for c in report.commands}
    assert relations == set(RELATIONS)
    assert all(len(c.references) == 2 for c in report.commands if c.relation == "between")
    assert {len(c.references) for c in report.commands if c.relation == "among"} == {2, 3}


def test_generation_is_seeded(templates):
    a = [c.to_dict() for c in generate_commands(templates, 50, seed=1).commands]
    assert a == [c.to_dict() for c in generate_commands(templates, 50, seed=1).commands]
    assert a != [c.to_dict() for c in generate_commands(templates, 50, seed=2).commands]


def test_dev_split_uses_only_held_out_templates_and_names(templates):
    dev_names = set(templates.names_for("dev"))
    patterns = template_frames([t for t in templates.sentences["train"] if "," not in t])
    for command in generate_commands(templates, 200, seed=5, split="dev").commands:
        assert command.target in dev_names and set(command.references) <= dev_names
        core = command.text.rstrip(".!?")
        assert not any(p.fullmatch(core) for p in patterns), command.text


def test_misaligned_spans_are_detected():
    nlp = spacy.blank("en")
    spans = [(8, 12, "TRG"), (18, 20, "REL"), (25, 29, "REF")]
    command = Command("put the wineglass on the tray", spans, "on_top", "wine", ["tray"])
    assert misaligned_spans(nlp, command) == ["wine"]
    spans = [(8, 18, "TRG"), (19, 21, "REL"), (26, 30, "REF")]
    hyphen = Command("put the wine-glass on the tray", spans, "on_top", "wine-glass", ["tray"])
    assert misaligned_spans(nlp, hyphen) == []


def test_gen_commands_cli_jsonl_docbin_and_scene_objects(cli, tmp_path):
    out = tmp_path / "train.jsonl"
    result = cli("gen-commands", "-n", "30", "--seed", "4", "-o", out)
    assert result.exit_code == 0, result.stderr
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(lines) == 30 and {"text", "entities", "relation", "target", "references"} <= set(lines[0])
    docbin = tmp_path / "train.spacy"
    assert cli("gen-commands", "-n", "30", "--seed", "4", "-o", docbin, "--format", "spacy").exit_code == 0
    from spacy.tokens import DocBin

    docs = list(DocBin().from_disk(docbin).get_docs(spacy.blank("en").vocab))
    assert [d.text for d in docs] == [line["text"] for line in lines]
    assert all({e.label_ for e in d.ents} == {"REL", "TRG", "REF"} for d in docs)
    scene_only = cli("gen-commands", "-n", "40", "--objects", SHIPPED_SCENE, "-o", "-", "-q")
    assert scene_only.exit_code == 0
    scene_names = {
        o["name"] for o in json.loads(SHIPPED_SCENE.read_text())["objects"] if o.get("movable", True)
    }
    for line in scene_only.stdout.splitlines():
        data = json.loads(line)
        assert {data["target"], *data["references"]} <= scene_names


def test_gen_commands_errors(cli, tmp_path):
    assert "must be from 1" in cli("gen-commands", "-n", "0", "-o", tmp_path / "x.jsonl").stderr
    bad = tmp_path / "templates"
    bad.mkdir()
    for name in ("relations.yaml", "objects.yaml"):
        (bad / name).write_text((load_templates.__globals__["default_templates_dir"]() / name).read_text())
    (bad / "commands.yaml").write_text(
        "train:\n  - put {target} somewhere\ndev:\n  - x {target} {rel} {refs}\n"
    )
    result = cli("gen-commands", "-n", "5", "-o", tmp_path / "x.jsonl", "--templates", bad)
    assert result.exit_code == 2 and "commands.yaml: train[0]: missing {rel}, {refs}" in result.stderr


def test_a_relation_the_templates_leave_out_is_said_by_its_spec_phrase(tmp_path):
    import yaml

    shipped = load_templates.__globals__["default_templates_dir"]()
    for name in ("commands.yaml", "objects.yaml"):
        (tmp_path / name).write_text((shipped / name).read_text())
    phrasings = yaml.safe_load((shipped / "relations.yaml").read_text())
    del phrasings["among"]
    (tmp_path / "relations.yaml").write_text(yaml.safe_dump(phrasings))
    templates = load_templates(tmp_path)
    assert templates.relation_phrases["among"] == ["among"]
    assert len(templates.relation_phrases["left"]) > 1 and "left of" in templates.relation_phrases["left"]
