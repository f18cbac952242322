"""`sceneman show` and `sceneman demos info`: looking at what was learned and what it was learned from."""

import json

import pytest
import yaml

from .conftest import REPO, SHIPPED_MODEL

DATASET = REPO / "datasets" / "demos.jsonl"


def test_show_lists_every_relation(cli):
    result = cli("show", SHIPPED_MODEL)
    assert result.exit_code == 0 and result.stdout == ""
    document = yaml.safe_load(SHIPPED_MODEL.read_text())
    for rid, entry in document["relations"].items():
        row = next(line for line in result.stderr.splitlines() if f" {rid} " in line)
        assert entry["type"] in row and f" {entry['samples']} " in row and f"{entry['kappa_phi']:.2f}" in row
    shown = json.loads(cli("show", SHIPPED_MODEL, "--json").stdout)
    assert shown["relations"] == document["relations"] and shown["provenance"] == document["provenance"]


@pytest.mark.slow
def test_show_plots_from_the_model_file_with_demonstrations(cli, tmp_path):
    alone, with_demos = tmp_path / "alone.png", tmp_path / "demos.png"
    assert cli("show", SHIPPED_MODEL, "--plot", alone).exit_code == 0
    result = cli("show", SHIPPED_MODEL, "--plot", with_demos, "--dataset", DATASET)
    assert result.exit_code == 0 and "warning" not in result.stderr
    for picture in (alone, with_demos):
        assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert with_demos.read_bytes() != alone.read_bytes()
    other = tmp_path / "other.jsonl"
    other.write_text(DATASET.read_text().splitlines()[0] + "\n")
    result = cli("show", SHIPPED_MODEL, "--plot", tmp_path / "o.png", "-d", other)
    assert result.exit_code == 0 and "is not the dataset this model was fitted on" in result.stderr
    assert cli("show", SHIPPED_MODEL, "--dataset", DATASET).exit_code == 2  # nothing to draw on


def test_demos_info_counts(cli):
    result = cli("demos", "info", DATASET, "--json")
    assert result.exit_code == 0, result.stderr
    info = json.loads(result.stdout)
    lines = [json.loads(line) for line in DATASET.read_text().splitlines()]
    assert info["demonstrations"] == len(lines)
    assert info["relations"]["among"]["demonstrations"] == sum(line["relation"] == "among" for line in lines)
    assert info["relations"]["between"]["references"] == {"2": info["relations"]["between"]["demonstrations"]}
    assert info["scenes"] == len({line["source"]["before"] for line in lines})
    assert info["objects"]["milk"] == sum(any(o["name"] == "milk" for o in line["before"]) for line in lines)
    table = cli("demos", "info", DATASET)
    assert table.exit_code == 0
    assert f"{len(lines)} demonstrations" in table.stderr and "other_side" in table.stderr
