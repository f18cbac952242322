"""The NER folder is a normal spaCy pipeline, and `gen-commands --format spacy` feeds `train-ner`."""

import json

import pytest
import spacy
from thinc.api import Config

from sceneman_cli import __version__


@pytest.mark.slow
def test_docbin_commands_train_the_same_model_as_jsonl(cli, tmp_path):
    for fmt, name in (("spacy", "train.spacy"), ("jsonl", "train.jsonl")):
        result = cli("gen-commands", "-n", "60", "--seed", "1", "--format", fmt, "-o", tmp_path / name, "-q")
        assert result.exit_code == 0, result.stderr
    assert (
        cli(
            "gen-commands", "-n", "20", "--seed", "2", "--split", "dev", "-o", tmp_path / "dev.jsonl"
        ).exit_code
        == 0
    )
    for train, out in (("train.spacy", "from_docbin"), ("train.jsonl", "from_jsonl")):
        options = ["--max-epochs", "2", "--patience", "1", "--dropout", "0.3", "--seed", "5", "-q"]
        result = cli(
            "train-ner", tmp_path / train, "--dev", tmp_path / "dev.jsonl", "-o", tmp_path / out, *options
        )
        assert result.exit_code == 0, result.stderr
    weights = [(tmp_path / out / "ner" / "model").read_bytes() for out in ("from_docbin", "from_jsonl")]
    assert weights[0] == weights[1]

    model = tmp_path / "from_docbin"
    meta = json.loads((model / "meta.json").read_text())
    history = json.loads((model / "training.json").read_text())
    assert meta["name"] == "sceneman_ner" and meta["version"] == __version__
    assert meta["labels"]["ner"] == ["REF", "REL", "TRG"] and meta["sources"][0]["name"].startswith(
        "sceneman"
    )
    assert meta["performance"]["ents_f"] == history["dev"]["ents_f"]
    assert set(meta["performance"]["ents_per_type"]) <= {"REL", "TRG", "REF"}
    training = Config().from_disk(model / "config.cfg", interpolate=False)
    assert training["training"]["dropout"] == 0.3 and training["training"]["max_epochs"] == 2
    assert training["training"]["seed"] == 5 and training["training"]["batcher"]["size"]["start"] == 8.0
    assert (
        training["sceneman"]["patience_epochs"] == 1
        and training["sceneman"]["best_epoch"] == history["best_epoch"]
    )
    assert spacy.load(model).pipe_names == ["ner"]


def test_broken_docbin_is_bad_input(cli, tmp_path):
    broken = tmp_path / "broken.spacy"
    broken.write_bytes(b"\x78\x9cnot really")
    result = cli("train-ner", broken, "--dev", broken, "-o", tmp_path / "m")
    assert (
        result.exit_code == 2
        and "not a spaCy DocBin" in result.stderr
        and len(result.stderr.splitlines()) == 1
    )
