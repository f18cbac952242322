"""The shipped artifacts are what the shipped generators and data produce."""

import json

import yaml

from sceneman_cli.collection.dataset import dataset_sha256, read_dataset
from sceneman_cli.relations.fitting import fit_relations
from sceneman_cli.relations.modelfile import RelationModels, provenance_for
from sceneman_cli.scene.schema import scene_json_schema_text

from .conftest import REPO, SHIPPED_MODEL
from .same_numbers import assert_same_numbers


def test_checked_in_schema_matches_the_models():
    assert (REPO / "schemas" / "scene.schema.json").read_text() == scene_json_schema_text(), (
        "run `make schemas`"
    )


def test_shipped_model_is_the_fit_of_the_shipped_dataset(monkeypatch):
    monkeypatch.chdir(REPO)
    from pathlib import Path

    dataset = Path("datasets/demos.jsonl")
    records = read_dataset(dataset)
    refit = fit_relations(records, provenance_for(dataset, dataset_sha256(dataset), len(records))).to_yaml()
    shipped = SHIPPED_MODEL.read_text()
    # The provenance (dataset hash, counts) is exact; the fitted numbers agree to 1e-9 on any CPU.
    comments = [line for line in refit.splitlines() if line.startswith("#")]
    assert comments == [line for line in shipped.splitlines() if line.startswith("#")], "run `make models`"
    assert_same_numbers(yaml.safe_load(refit), yaml.safe_load(shipped))


def test_shipped_on_top_height_is_about_one_reference_height():
    on_top = RelationModels.load(SHIPPED_MODEL).get("on_top")
    assert 0.9 <= on_top.mean_rh_[1] <= 1.1  # paper: mu_h = 0.939


def test_shipped_dataset_covers_all_twelve_relations():
    records = read_dataset(REPO / "datasets" / "demos.jsonl")
    assert len({r.relation for r in records}) == 12
    assert len({json.dumps(r.model_dump()["geometry"]) for r in records}) == len(records)
