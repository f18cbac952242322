import copy

import numpy as np
import pytest
import yaml

from sceneman_cli.errors import InputError
from sceneman_cli.relations.cylindrical import CylindricalDistribution
from sceneman_cli.relations.modelfile import RelationModels

PROVENANCE = {"dataset": "d.jsonl", "sha256": "0" * 64, "demonstrations": 3, "sceneman": "0.1.0"}


def models() -> RelationModels:
    rng = np.random.default_rng(1)
    left = CylindricalDistribution().fit(
        np.column_stack([rng.normal(3, 0.5, 9), rng.normal(np.pi, 0.1, 9), np.zeros(9)])
    )
    closer = CylindricalDistribution().fit([[0.5, 1e-5, 1e-3], [0.6, 0.0, 0.0]])
    return RelationModels({"left": left, "closer_to": closer}, PROVENANCE)


def test_yaml_round_trips_exactly(tmp_path):
    original = models()
    path = tmp_path / "relations.yaml"
    original.save(path)
    text = path.read_text()
    document = yaml.safe_load(text)
    assert all(
        isinstance(v, float) for v in document["relations"]["closer_to"]["mu_rh"]
    )  # 1e-05 stays a float
    loaded = RelationModels.load(path)
    for rid, dist in original.distributions.items():
        back = loaded.distributions[rid]
        assert np.array_equal(back.mean_rh_, dist.mean_rh_) and np.array_equal(back.cov_rh_, dist.cov_rh_)
        assert (
            back.mu_phi_ == dist.mu_phi_ and back.kappa_ == dist.kappa_ and back.n_samples_ == dist.n_samples_
        )
        assert back.regularisation_ == dist.regularisation_
    assert loaded.to_yaml() == text


def test_unknown_schema_version_is_refused(tmp_path):
    document = models().to_document()
    document["schema_version"] = 3
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(
        InputError, match=r"m.yaml: schema_version: unsupported schema version 3 \(this sceneman reads 1, 2\)"
    ):
        RelationModels.load(path)


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            lambda d: d["relations"]["left"].update(sigma_rh=[[1.0, 2.0], [2.0, 1.0]]),
            "relations.left.sigma_rh: must be positive definite",
        ),
        (lambda d: d["relations"]["left"].update(type="dynamic"), "relations.left.type: must be 'static'"),
        (
            lambda d: d["relations"].update(inside=copy.deepcopy(d["relations"]["left"])),
            "relations.inside: unknown relation",
        ),
        (lambda d: d["relations"]["left"].pop("kappa_phi"), "relations.left.kappa_phi: is required"),
    ],
)
def test_invalid_model_files_name_the_field(tmp_path, edit, message):
    document = models().to_document()
    edit(document)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError) as info:
        RelationModels.load(path)
    assert message in info.value.problems[0]


def test_invalid_yaml_and_wrong_top_level(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("relations: [unclosed\n")
    with pytest.raises(InputError, match="m.yaml: invalid YAML at line"):
        RelationModels.load(path)
    path.write_text("- just a list\n")
    with pytest.raises(InputError, match="expected a YAML mapping"):
        RelationModels.load(path)


def test_missing_relation_lists_fitted_ones():
    with pytest.raises(
        InputError, match="has no model for relation 'among'; fitted relations: left, closer_to"
    ):
        models().get("among", "m.yaml")


def test_model_files_that_would_hang_or_break_sampling_are_refused(tmp_path):
    document = models().to_document()
    document["relations"]["left"]["mu_rh"] = [-5.0, 0.0]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError, match=r"relations.left.mu_rh: mean radius must be >= 0 \(got -5.0\)"):
        RelationModels.load(path)
    document = models().to_document()
    document["relations"]["left"]["sigma_rh"] = [[1.0, 0.0], [0.0, 1e-17]]
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError, match="relations.left.sigma_rh: must be positive definite"):
        RelationModels.load(path)


def test_yaml_aliases_are_refused(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text("a: &a [1, 2]\nb: [*a, *a]\n")
    with pytest.raises(
        InputError, match="bomb.yaml: invalid YAML at line 2 column 5: aliases are not allowed"
    ):
        RelationModels.load(path)
