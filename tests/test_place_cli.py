import json

import pytest

from sceneman_cli.relations.modelfile import RelationModels
from sceneman_cli.scene import load_scene

from .conftest import REPO, SHIPPED_MODEL, SHIPPED_SCENE, box, table, write_json
from .hostile import one_error_line

PLACE = ["--relation", "left", "--target", "apple_tea", "--ref", "mint_tea"]


def test_place_prints_one_json_object(cli, scene_file):
    result = cli("place", scene_file, *PLACE, "--samples", "300", "--seed", "3")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["relation"] == "left" and out["target"] == "apple_tea" and out["references"] == ["mint_tea"]
    assert len(out["position"]) == 3 and out["orientation"] == [0.0, 0.0, 0.0, 1.0]
    counts = out["counts"]
    reasons = {
        "off_furniture",
        "unsupported",
        "over_edge",
        "com_outside",
        "collision",
        "off_level",
        "improbable",
    }
    assert counts["sampled"] == 300 and counts["feasible"] >= 1 and set(counts["rejected"]) == reasons
    assert counts["draws"] == 1
    assert out["density"] > 0 and out["seed"] == 3 and out["model"].endswith("relations.yaml")
    assert out["position"][0] < 0.05 - 0.035  # left of the mint tea


def test_emit_scene_chains_through_stdin(cli, scene_file):
    first = cli("place", scene_file, *PLACE, "--emit", "scene")
    assert first.exit_code == 0, first.stderr
    moved = json.loads(first.stdout)
    on_juice = ["--relation", "on_top", "--target", "milk", "--ref", "orange_juice"]
    second = cli("place", "-", *on_juice, "--emit", "scene", input=first.stdout)
    assert second.exit_code == 0, second.stderr
    final = {o["id"]: o for o in json.loads(second.stdout)["objects"]}
    assert (
        final["apple_tea"]["position"]
        == next(o for o in moved["objects"] if o["id"] == "apple_tea")["position"]
    )
    assert final["milk"]["position"][2] == pytest.approx(0.72 + 0.20 + 0.195 / 2)


def test_emit_scene_keeps_mesh_paths_valid_from_the_cwd(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = cli("place", SHIPPED_SCENE, "-r", "left", "-t", "mug", "--ref", "milk", "--emit", "scene")
    assert result.exit_code == 0, result.stderr
    (tmp_path / "new.json").write_text(result.stdout)
    assert load_scene(tmp_path / "new.json").get("mug")


def test_no_feasible_placement_exits_1_with_counts(cli, tmp_path):
    data = {"objects": [table(), box("apple_tea", -0.3, 0.5), box("wall", 0.55, 0.6, size=(0.1, 0.8, 0.1))]}
    scene = write_json(tmp_path / "s.json", data)
    result = cli("place", scene, "-r", "right", "-t", "apple_tea", "--ref", "wall", "--samples", "200")
    assert result.exit_code == 1
    assert result.stdout == ""
    [line] = result.stderr.splitlines()
    assert line.startswith(
        "sceneman: error: no feasible placement among 800 sampled candidates in 4 draws (rejected: "
    )

    picture = tmp_path / "why.png"
    plotted = cli(
        "place", scene, "-r", "right", "-t", "apple_tea", "--ref", "wall", "-k", "200", "--plot", picture
    )
    assert plotted.exit_code == 1 and plotted.stdout == ""
    assert plotted.stderr.splitlines()[-1] == line and f"wrote {picture}" in plotted.stderr
    assert picture.read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize(
    "args, message",
    [
        (["-r", "left", "-t", "teapot", "--ref", "mint_tea"], "unknown object id 'teapot'"),
        (
            ["-r", "between", "-t", "apple_tea", "--ref", "milk"],
            "'between' needs exactly 2 reference objects (got 1)",
        ),
        (["-r", "left", "-t", "table", "--ref", "milk"], "target 'table' is not movable"),
        ([*PLACE, "--samples", "0"], "--samples: must be from 1 to 1000000 (got 0)"),
        ([*PLACE, "--clearance", "-1"], "--clearance: must be >= 0"),
        ([*PLACE, "--model", "missing.yaml"], "missing.yaml: file not found"),
    ],
)
def test_bad_input_exits_2_with_one_line(cli, scene_file, args, message):
    result = cli("place", scene_file, *args)
    assert result.exit_code == 2
    assert message in result.stderr and len(result.stderr.splitlines()) == 1
    assert "Traceback" not in result.stderr


def test_bad_scene_on_stdin(cli):
    result = cli("place", "-", *PLACE, input='{"objects": [{"id": "a"}]}')
    assert result.exit_code == 2
    assert "<stdin>: objects[0].name: is required" in result.stderr


def test_model_without_the_relation(cli, tmp_path, scene_file):
    from sceneman_cli.relations.modelfile import RelationModels

    models = RelationModels.load(SHIPPED_MODEL)
    models.distributions = {"left": models.distributions["left"]}
    path = tmp_path / "only_left.yaml"
    models.save(path)
    result = cli("place", scene_file, "-r", "behind", "-t", "apple_tea", "--ref", "milk", "--model", path)
    assert (
        result.exit_code == 2
        and "has no model for relation 'behind'; fitted relations: left" in result.stderr
    )


def test_plot_writes_a_png(cli, tmp_path, scene_file):
    png = tmp_path / "place.png"
    result = cli("place", scene_file, *PLACE, "--samples", "200", "--plot", png)
    assert result.exit_code == 0, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(result.stdout)["counts"]["checked"] == 200  # a plot shows every candidate


def test_validate_command(cli, scene_file, tmp_path):
    bad = write_json(tmp_path / "bad.json", {"objects": [box("a", 0, 0, size=(0.1, 0.1, 0))]})
    result = cli("validate", scene_file, bad)
    assert result.exit_code == 2
    assert f"{scene_file}: ok (6 objects)" in result.stderr
    assert "bad.json: objects[0].geometry.size[2]: must be > 0 (got 0)" in result.stderr


def test_scene_or_batch_is_required(cli, scene_file, tmp_path):
    assert "give a SCENE (or --batch FILE)" in cli("place", *PLACE).stderr
    batch = tmp_path / "q.jsonl"
    batch.write_text("")
    result = cli("place", scene_file, "--batch", batch)
    assert result.exit_code == 2 and "--batch takes its scenes and commands from the file" in result.stderr
    ok = {"scene": "scene.json", "relation": "left", "target": "apple_tea", "references": ["mint_tea"]}
    bad_lines = [
        '{"scene": "scene.json"}',
        "not json",
        json.dumps({**ok, "references": "mint_tea"}),
        json.dumps({**ok, "seed": -1}),
        json.dumps({**ok, "seed": "x"}),
        '{"scene": "scene.json", "command": null}',
        json.dumps(ok),
    ]
    batch.write_text("\n".join(bad_lines) + "\n")
    result = cli("place", "--batch", batch)
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    assert result.exit_code == 2 and [line.get("status", 0) for line in lines] == [2, 2, 2, 2, 2, 2, 0]
    assert 'give "command", or "relation", "target", "references"' in lines[0]["error"]
    assert "invalid JSON" in lines[1]["error"]
    assert "q.jsonl:3: references: input should be a valid list" in lines[2]["error"]
    assert "q.jsonl:4: seed: must be >= 0 (got -1)" in lines[3]["error"]
    assert lines[6]["target"] == "apple_tea"  # bad lines do not stop the batch


@pytest.mark.parametrize("option", [["--clearance", "nan"], ["--settle-tolerance", "inf"], ["--seed", "-1"]])
def test_non_finite_or_negative_options_are_refused(cli, scene_file, option):
    result = cli("place", scene_file, *PLACE, *option)
    assert result.exit_code == 2 and "Traceback" not in result.stderr


def test_plot_never_overwrites_the_scene(cli, scene_file):
    before = scene_file.read_text()
    result = cli("place", scene_file, *PLACE, "--plot", scene_file)
    assert result.exit_code == 2 and "is also an input of this command" in result.stderr
    assert scene_file.read_text() == before


def test_a_turned_target_is_written_turned(cli, tmp_path):
    data = {"objects": [table(), box("knife", 0.0, 0.6, size=(0.02, 0.18, 0.01)),
                        box("stick", -0.4, 0.4, size=(0.03, 0.25, 0.02)),
                        box("bar_a", 0.27, 0.685, size=(0.5, 0.04, 0.05)),
                        box("bar_b", 0.27, 0.515, size=(0.5, 0.04, 0.05))]}  # fmt: skip
    scene = write_json(tmp_path / "s.json", data)
    request = ("-r", "right", "-t", "stick", "--ref", "knife", "-k", "500")
    placed = json.loads(cli("place", scene, *request).stdout)
    assert placed["counts"]["yaw"] != 0 and placed["orientation"][2] != 0
    moved = json.loads(cli("place", scene, *request, "--emit", "scene").stdout)
    [stick] = [o for o in moved["objects"] if o["id"] == "stick"]
    assert stick["orientation"] == pytest.approx(placed["orientation"]) and stick[
        "position"
    ] == pytest.approx(placed["position"])


def test_a_compound_request_fulfils_every_relation(cli, tmp_path):
    import numpy as np

    from sceneman_cli.placement.placer import density_floor, loosened
    from sceneman_cli.relations.frames import RelationFrame
    from sceneman_cli.scene import load_scene
    from sceneman_cli.scene.geometry import aabb_of, reference_aabb

    shipped = RelationModels.load(SHIPPED_MODEL)
    scene = REPO / "examples" / "scene.json"
    scene_model = load_scene(scene)
    request = ("-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "--also", "close_to:coffee_can")
    result = cli("place", scene, *request)
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    left, close = out["relations"]
    assert (left["relation"], left["references"], close["relation"], close["references"]) == (
        "left", ["mint_tea"], "close_to", ["coffee_can"])  # fmt: skip
    assert left["log_density"] >= density_floor(shipped.get("left"))
    first, further = out["counts"]["loosened"]  # every relation is held to its (loosened) model's floor
    assert first == 1
    loose = loosened(shipped.get("close_to"), further)
    tea = scene_model.get("apple_tea")
    box = aabb_of(scene_model, tea)
    frame = RelationFrame.build(
        shipped.frame("close_to"), reference_aabb(scene_model, ["coffee_can"]), box.bottom_centroid, box.size
    )
    bottom = np.asarray(out["position"]) + box.bottom_centroid - np.asarray(tea.position)
    assert loose.logpdf(frame.to_cylindrical(bottom[None, :]))[0] >= density_floor(loose)
    assert out["log_density"] == pytest.approx(left["log_density"] + close["log_density"])
    x, _, _ = out["position"]
    assert x < 0.495 and abs(x - 0.257) < 0.2  # left of the mint tea, near the coffee can

    batch = tmp_path / "q.jsonl"
    line = {
        "scene": str(scene),
        "target": "apple_tea",
        "relations": [
            {"relation": "left", "references": ["mint_tea"]},
            {"relation": "close_to", "references": ["coffee_can"]},
        ],
    }
    batch.write_text(json.dumps(line) + "\n")
    [answer] = [json.loads(x) for x in cli("place", "--batch", batch).stdout.splitlines()]
    assert answer["position"] == pytest.approx(out["position"]) and len(answer["relations"]) == 2

    impossible = cli(
        "place", scene, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "--also", "close_to:milk"
    )
    assert impossible.exit_code == 1 and "improbable)" in impossible.stderr  # the milk is at the other end
    line = one_error_line(
        cli("place", scene, "put the apple tea left of the mint tea", "--also", "close_to:milk")
    )
    assert "go with a structured request" in line
    line = one_error_line(cli("place", scene, *request[:6], "--also", "close_to"))
    assert "--also: expected RELATION:REF" in line
    line = one_error_line(cli("place", scene, *request[:6], "--also", "left:mint_tea"))
    assert "asked twice" in line


def test_the_api_takes_further_relations():
    import sceneman

    result = sceneman.place(REPO / "examples" / "scene.json", relation="left", target="apple_tea",
                            references=["mint_tea"], also=[("close_to", "coffee_can")])  # fmt: skip
    assert [r["relation"] for r in result.to_dict()["relations"]] == ["left", "close_to"]


def test_a_compound_command_is_placed_as_the_structured_request_it_says(cli):
    scene = REPO / "examples" / "scene.json"
    spoken = cli("place", scene, "put the apple tea left of the mint tea and close to the coffee can")
    structured = cli("place", scene, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea",
                     "--also", "close_to:coffee_can")  # fmt: skip
    assert spoken.exit_code == 0 == structured.exit_code, spoken.stderr
    said, asked = json.loads(spoken.stdout), json.loads(structured.stdout)
    assert said["position"] == pytest.approx(asked["position"])
    assert [(r["relation"], r["references"]) for r in said["relations"]] == [
        ("left", ["mint_tea"]), ("close_to", ["coffee_can"])]  # fmt: skip
