"""`place --batch`: stdin, per-line samples and seeds, scene paths relative to the batch file, commands
through nlp.pipe giving what one command at a time gives."""

import json

from .conftest import REPO, SHIPPED_SCENE

SCENE = SHIPPED_SCENE.read_text().replace("../meshes/", f"{REPO}/datasets/meshes/")


def test_structured_lines_from_stdin_resolve_scenes_against_the_working_directory(cli, tmp_path, monkeypatch):
    (tmp_path / "scene.json").write_text(SCENE)
    monkeypatch.chdir(tmp_path)
    lines = [
        {"scene": "scene.json", "relation": "left", "target": "apple_tea", "references": ["mint_tea"],
         "samples": 40, "seed": 2},
        {"scene": "scene.json", "relation": "left", "target": "apple_tea", "references": ["mint_tea"]},
    ]  # fmt: skip
    result = cli("place", "--batch", "-", input="".join(json.dumps(q) + "\n" for q in lines))
    assert result.exit_code == 0, result.stderr
    first, second = (json.loads(line) for line in result.stdout.splitlines())
    assert first["counts"]["sampled"] == 40 and first["seed"] == 2
    assert second["counts"]["sampled"] == 1000 and second["seed"] == 0
    single = cli("place", "scene.json", "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "-k", "40",
                 "--seed", "2")  # fmt: skip
    assert json.loads(single.stdout)["position"] == first["position"]


def test_relative_scenes_are_found_beside_the_batch_file_and_commands_match_single_calls(cli, tmp_path):
    folder = tmp_path / "queries"
    folder.mkdir()
    (folder / "scene.json").write_text(SCENE)
    commands = ["put the apple tea left of the mint tea", "put the sponge on top of the rusk", ""]
    batch = folder / "q.jsonl"
    batch.write_text("".join(json.dumps({"scene": "scene.json", "command": c, "samples": 60}) + "\n"
                             for c in commands))  # fmt: skip
    result = cli("place", "--batch", batch)
    outputs = [json.loads(line) for line in result.stdout.splitlines()]
    assert outputs[2]["error"].endswith("empty command") and result.exit_code == 2
    for command, output in zip(commands[:2], outputs, strict=False):
        single = json.loads(cli("place", folder / "scene.json", command, "-k", "60").stdout)
        assert output["position"] == single["position"] and output["grounding"] == single["grounding"]


def test_a_scene_file_loads_once_per_batch_until_it_changes(tmp_path, monkeypatch):
    import sceneman_cli.scene as scene_package
    from sceneman_cli.placement.requests import PlaceOptions, run_batch
    from sceneman_cli.relations.modelfile import RelationModels

    from .conftest import SHIPPED_MODEL

    scene_file = tmp_path / "scene.json"
    scene_file.write_text(SCENE)
    query = {"scene": "scene.json", "relation": "left", "target": "apple_tea", "references": ["mint_tea"],
             "samples": 40}  # fmt: skip
    batch = tmp_path / "q.jsonl"
    batch.write_text((json.dumps(query) + "\n") * 4)
    loads = []
    real_load = scene_package.load_scene
    monkeypatch.setattr(scene_package, "load_scene", lambda path: loads.append(path) or real_load(path))
    answers = run_batch(batch, RelationModels.load(SHIPPED_MODEL), PlaceOptions(40, 0), lambda: None, "m")
    first, second = next(answers)[1], next(answers)[1]
    assert len(loads) == 1 and first["position"] == second["position"]
    moved = json.loads(SCENE)
    mint = next(o for o in moved["objects"] if o["id"] == "mint_tea")
    mint["position"][1] += 0.05  # the reference moves: "left of" it moves with it
    scene_file.write_text(json.dumps(moved, indent=1))
    third, fourth = next(answers)[1], next(answers)[1]
    assert len(loads) == 2 and third["position"] == fourth["position"] != first["position"]
