import hashlib
import json

import numpy as np
import pytest
import yaml

from sceneman_cli.relations.modelfile import RelationModels

from .conftest import write_json


@pytest.fixture
def dataset(cli, tmp_path, tabletop):
    """Five 'left' demonstrations and three 'closer_to' ones, ingested through the CLI."""
    before = write_json(tmp_path / "before.json", tabletop)
    rng = np.random.default_rng(0)
    out = tmp_path / "d.jsonl"
    for k in range(8):
        relation = "left" if k < 5 else "closer_to"
        data = json.loads(json.dumps(tabletop))
        tea = data["objects"][1]
        if relation == "left":
            tea["position"][:2] = [-0.08 + rng.normal(0, 0.01), 0.6 + rng.normal(0, 0.01)]
        else:
            tea["position"][:2] = [-0.25 + 0.15 + rng.normal(0, 0.01), 0.45 + 0.07]
        after = write_json(tmp_path / f"after{k}.json", data)
        result = cli(
            "ingest", before, after, "-r", relation, "-t", "apple_tea", "--ref", "mint_tea", "-o", out
        )
        assert result.exit_code == 0, result.stderr
    return out


def test_fit_writes_validated_yaml_with_provenance(cli, tmp_path, dataset):
    out = tmp_path / "relations.yaml"
    result = cli("fit", dataset, "-o", out, "--frame", "reference")  # the paper's frame
    assert result.exit_code == 0, result.stderr
    assert "left" in result.stderr and "kappa" in result.stderr  # the rich table
    document = yaml.safe_load(out.read_text())
    assert document["schema_version"] == 2
    assert document["provenance"]["sha256"] == hashlib.sha256(dataset.read_bytes()).hexdigest()
    assert document["provenance"]["demonstrations"] == 8
    left = document["relations"]["left"]
    assert left["type"] == "static" and left["samples"] == 5
    assert left["frame"] == "reference" and left["frame_selection"]["method"] == "override"
    assert left["mu_rh"][0] == pytest.approx(0.13 / 0.035, abs=0.4)  # centres 13 cm apart, in half widths
    assert abs(abs(left["mu_phi"]) - np.pi) < 0.3
    assert left["regularisation"]["covariance_floored"] is True  # every demo rests on the table: h = 0
    closer = document["relations"]["closer_to"]
    assert closer["type"] == "dynamic" and 0.2 < closer["mu_rh"][0] < 0.8
    models = RelationModels.load(out)
    assert set(models.distributions) == {"left", "closer_to"}


def test_fit_to_stdout_is_plain_yaml_and_quiet(cli, dataset):
    result = cli("fit", dataset, "-o", "-", "--quiet")
    assert result.exit_code == 0 and result.stderr == ""
    assert yaml.safe_load(result.stdout)["relations"]["left"]["samples"] == 5


def test_fit_plot_writes_png(cli, tmp_path, dataset):
    png = tmp_path / "relations.png"
    assert cli("fit", dataset, "-o", tmp_path / "r.yaml", "--plot", png, "-q").exit_code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fit_errors(cli, tmp_path, dataset):
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n")
    result = cli("fit", empty, "-o", tmp_path / "r.yaml")
    assert result.exit_code == 2 and "no demonstrations to fit" in result.stderr
    broken = tmp_path / "broken.jsonl"
    lines = dataset.read_text().splitlines()
    record = json.loads(lines[1])
    record["relation"] = "inside"
    broken.write_text("\n".join([lines[0], json.dumps(record)]) + "\n")
    result = cli("fit", broken, "-o", tmp_path / "r.yaml")
    assert result.exit_code == 2 and "broken.jsonl:2: relation: unknown relation 'inside'" in result.stderr
    existing = tmp_path / "keep.yaml"
    existing.write_text("precious\n")
    assert cli("fit", broken, "-o", existing).exit_code == 2
    assert existing.read_text() == "precious\n"


def test_fit_rejects_non_positive_hyperparameters(cli, tmp_path, dataset):
    result = cli("fit", dataset, "-o", tmp_path / "r.yaml", "--min-std", "0")
    assert result.exit_code == 2
    assert "min_std (--min-std) must be a number from 0.0001 to 100 (got 0.0)" in result.stderr


def test_fit_never_overwrites_its_input_or_a_folder(cli, tmp_path, dataset):
    before = dataset.read_bytes()
    result = cli("fit", dataset, "-o", dataset)
    assert result.exit_code == 2 and "is also an input of this command" in result.stderr
    assert dataset.read_bytes() == before
    result = cli("fit", dataset, "-o", tmp_path)
    assert result.exit_code == 2 and "is a directory, expected a file to write" in result.stderr
    result = cli("fit", dataset, "-o", tmp_path / "r.yaml", "--kappa-max", "nan")
    assert result.exit_code == 2
