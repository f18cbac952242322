"""The Python API, used only through `import sceneman`."""

import json
import subprocess
import sys

import numpy as np
import pytest

import sceneman

from .conftest import REPO, SHIPPED_MODEL, SHIPPED_SCENE, write_json


def test_importing_the_api_is_cheap():
    code = (
        "import sys, sceneman; print(' '.join(m for m in ('scipy', 'trimesh', 'spacy') if m in sys.modules))"
    )
    assert (
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout.strip()
        == ""
    )


def test_place_by_relation_returns_a_result(scene_file):
    scene = sceneman.load_scene(str(scene_file))
    result = sceneman.place(scene, relation="left", target="apple_tea", references=["mint_tea"], samples=300)
    assert isinstance(result.position, np.ndarray) and result.position.shape == (3,)
    assert (
        result.position[0] < 0.05 - 0.035 and result.relation == "left" and result.references == ["mint_tea"]
    )
    out = result.to_dict()
    assert out["position"] == [float(v) for v in result.position] and out["counts"]["sampled"] == 300
    assert json.loads(json.dumps(out)) == out
    again = sceneman.place(scene, relation="left", target="apple_tea", references=["mint_tea"], samples=300)
    assert np.array_equal(again.position, result.position)  # same seed, same position
    moved = result.moved_scene(base_dir=str(scene_file.parent))
    assert moved.get("apple_tea").position == pytest.approx(tuple(result.position))
    assert scene.get("apple_tea").position != moved.get("apple_tea").position  # the input is not changed


def test_place_by_command_with_models_loaded_once():
    models = sceneman.load_models(SHIPPED_MODEL)
    assert "on_top" in models.distributions and models.provenance["demonstrations"] > 0
    result = sceneman.place(
        SHIPPED_SCENE, "put the apple tea on top of the mint tea", models=models, samples=300
    )
    assert result.target == "apple_tea" and result.references == ["mint_tea"] and result.position[2] > 0.9
    assert result.to_dict()["phrases"]["relation"] == "on top of" and result.ambiguous == {}
    assert "apple_tea" in repr(result)


def test_parse_and_ambiguity(tmp_path):
    parsed = sceneman.parse("put the tea next to the sponge", scene=SHIPPED_SCENE)
    assert parsed["ambiguous"] == {"target": ["apple_tea", "mint_tea"]}
    with pytest.raises(sceneman.JobFailed, match="ambiguous: apple_tea, mint_tea"):
        sceneman.place(SHIPPED_SCENE, "put the tea next to the sponge", strict=True, samples=100)


def test_errors_are_typed(tmp_path, scene_file):
    with pytest.raises(sceneman.InputError) as caught:
        sceneman.place(scene_file, relation="left", target="teapot", references=["mint_tea"])
    assert caught.value.problems == ["unknown object id 'teapot'; objects are: table, apple_tea, mint_tea, "
                                     "orange_juice, milk, tomato_soup"]  # fmt: skip
    with pytest.raises(sceneman.InputError, match="not both"):
        sceneman.place(scene_file, "put the milk left of the tea", relation="left")
    with pytest.raises(sceneman.InputError, match="objects"):
        sceneman.load_scene(write_json(tmp_path / "bad.json", {"objects": []}))
    assert issubclass(sceneman.InputError, sceneman.SceneManError)


def test_fit_and_round_trip(tmp_path):
    models = sceneman.fit(REPO / "datasets" / "demos.jsonl")
    models.save(tmp_path / "m.yaml")
    loaded = sceneman.load_models(tmp_path / "m.yaml")
    assert loaded.distributions.keys() == models.distributions.keys() and len(models.distributions) >= 12
    for rid, dist in models.distributions.items():
        assert np.array_equal(loaded.distributions[rid].cov_rh_, dist.cov_rh_)
        assert loaded.distributions[rid].kappa_ == dist.kappa_


def test_the_api_takes_every_feasibility_option_with_the_command_lines_defaults(tmp_path):
    import sceneman
    from sceneman_cli.placement.options import DEFAULT_SAMPLES, FeasibilityParams

    from .conftest import SHIPPED_SCENE

    request = {"relation": "left", "target": "apple_tea", "references": ["mint_tea"], "seed": 3}
    default = sceneman.place(SHIPPED_SCENE, **request)
    defaults = FeasibilityParams()
    options = {name: getattr(defaults, name) for name in ("clearance", "settle_tolerance", "stability_margin",
                                                          "min_support")}  # fmt: skip
    spelled = sceneman.place(SHIPPED_SCENE, samples=DEFAULT_SAMPLES, **options, **request)
    assert default.to_dict() == spelled.to_dict()
    with pytest.raises(sceneman.InputError, match="min-support"):
        sceneman.place(SHIPPED_SCENE, min_support=1.5, **request)
    with pytest.raises(sceneman.InputError, match="give either a command or relation/target/references"):
        sceneman.place(SHIPPED_SCENE, "put the apple tea left of the mint tea", **request)
