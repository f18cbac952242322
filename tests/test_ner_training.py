import json

import pytest
import spacy

from sceneman_cli.language.generate import generate_commands
from sceneman_cli.language.templates import load_templates


@pytest.fixture(scope="module")
def small_sets(tmp_path_factory):
    folder = tmp_path_factory.mktemp("commands")
    templates = load_templates()
    for split, n, seed in (("train", 150, 1), ("dev", 40, 2)):
        lines = [json.dumps(c.to_dict()) for c in generate_commands(templates, n, seed, split).commands]
        (folder / f"{split}.jsonl").write_text("\n".join(lines) + "\n")
    return folder / "train.jsonl", folder / "dev.jsonl"


@pytest.mark.slow
def test_training_is_deterministic_and_loads_with_spacy(cli, tmp_path, small_sets):
    train, dev = small_sets
    outputs = []
    for name in ("a", "b"):
        result = cli(
            "train-ner", train, "--dev", dev, "-o", tmp_path / name, "--max-epochs", "2", "--seed", "7"
        )
        assert result.exit_code == 0, result.stderr
        outputs.append(tmp_path / name)
    assert "dev scores of the best epoch" in result.stderr and "TRG" in result.stderr
    assert (outputs[0] / "ner" / "model").read_bytes() == (outputs[1] / "ner" / "model").read_bytes()
    nlp = spacy.load(outputs[0])
    assert nlp.pipe_names == ["ner"] and set(nlp.get_pipe("ner").labels) == {"REL", "TRG", "REF"}
    history = json.loads((outputs[0] / "training.json").read_text())
    assert history["seed"] == 7 and 1 <= history["best_epoch"] <= 2 and len(history["epochs"]) <= 2


def test_training_rejects_bad_input_and_keeps_foreign_folders(cli, tmp_path, small_sets):
    train, dev = small_sets
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"text": "put it on the box", "entities": [[0, 3, "VERB"]]}\n')
    result = cli("train-ner", bad, "--dev", dev, "-o", tmp_path / "m")
    assert result.exit_code == 2 and "bad.jsonl:1: bad entity [0, 3, 'VERB']" in result.stderr
    misaligned = tmp_path / "mis.jsonl"
    misaligned.write_text('{"text": "put the wineglass on the tray", "entities": [[8, 12, "TRG"]]}\n')
    result = cli("train-ner", misaligned, "--dev", dev, "-o", tmp_path / "m")
    assert result.exit_code == 2 and "'wine' does not fall on token boundaries" in result.stderr
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    result = cli("train-ner", train, "--dev", dev, "-o", mine, "--max-epochs", "1")
    assert result.exit_code == 2 and "is not a spaCy model folder" in result.stderr
    assert (mine / "notes.txt").read_text() == "keep"
