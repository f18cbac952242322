"""`sceneman context import | fit | label | experiment` on hand-written KTH XML and synthetic desks."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from tests.desk_fixtures import desk_scenes, write_jsonl
from tests.same_numbers import assert_same_csv

KTH = Path(__file__).parent / "data" / "kth"


def test_import_reads_corners_yaw_and_names_and_skips_corrupt_boxes(cli, tmp_path):
    result = cli("context", "import", KTH, "-o", tmp_path / "desks.jsonl")
    assert result.exit_code == 0, result.stderr
    warnings = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warnings) == 5  # 3 corrupt boxes in Anna's desks, 1 in Bob's, then Bob's empty file
    assert any("Papers_2): corrupt box, length = -1.45964e+37 m" in w for w in warnings)
    assert sum("skipped an object, the rest of the desk kept" in w for w in warnings) == 4
    assert any("Mouse): corrupt box, height = 4.60057e+35 m" in w for w in warnings)
    assert any("skipped Bob_Table_131102_Eve_seg.xml: no valid object" in w for w in warnings)
    scenes = [json.loads(line) for line in (tmp_path / "desks.jsonl").read_text().splitlines()]
    assert [s["context"]["time_of_day"] for s in scenes] == ["morning", "afternoon"]  # time order
    morning = scenes[0]
    assert morning["context"] == {
        "source": "Anna_Table_131101_Mor_seg.xml", "person": "Anna", "date": "2013-11-01",
        "time_of_day": "morning", "table_size": [1.6, 0.8],
    }  # fmt: skip
    by_id = {o["id"]: o for o in morning["objects"]}
    assert [o["name"] for o in morning["objects"]] == ["Monitor", "Keyboard", "Mouse", "Mug"]
    assert by_id["Monitor"]["position"] == pytest.approx([0.8, 0.65, 0.2])  # corner + half the box
    # Mug_1: corner (0.1, 0.2), yaw 90 degrees, 0.4 long and 0.2 wide: its centre is at (0.0, 0.4).
    assert by_id["Mug_1"]["position"] == pytest.approx([0.0, 0.4, 0.05], abs=1e-6)
    assert by_id["Mug_1"]["orientation"] == pytest.approx(
        [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)]
    )
    assert (
        cli("validate", tmp_path / "desks.jsonl").exit_code == 2
    )  # JSONL is not one scene, but each line is
    rows = cli("qsr", "-", "-c", "rcc8", "-f", "tsv", input=json.dumps(morning)).stdout.splitlines()
    assert "1\tKeyboard mouse1\tdc" in rows and len(rows) == 1 + 4 * 3


def test_import_errors(cli, tmp_path):
    broken = cli("context", "import", KTH / "broken", "-o", tmp_path / "x.jsonl")
    assert broken.exit_code == 2 and "invalid XML" in broken.stderr
    assert len(broken.stderr.strip().splitlines()) == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    result = cli("context", "import", empty, "-o", tmp_path / "x.jsonl")
    assert result.exit_code == 2 and "no .xml desk files" in result.stderr
    assert not (tmp_path / "x.jsonl").exists()


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    folder = tmp_path_factory.mktemp("desks")
    data = write_jsonl(folder / "desks.jsonl", desk_scenes(per_person=6, seed=2))
    return folder, data


@pytest.mark.slow
def test_fit_then_label_a_detector_scene(cli, synthetic, tmp_path):
    folder, data = synthetic
    model = tmp_path / "context_model.json"
    result = cli("context", "fit", data, "-o", model, "-q")
    assert result.exit_code == 0, result.stderr
    assert json.loads(model.read_text())["kind"] == "sceneman.context"
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]
    for obj in scene["objects"]:
        obj["classes"] = {"Mug": 0.5, obj["name"]: 0.3, "Unknown": 0.2}  # a detector biased towards Mug
        obj["name"] = "thing"
    table = {"id": "table", "name": "table", "position": [0.8, 0.4, -0.02],
             "geometry": {"type": "box", "size": [1.6, 0.8, 0.04]}, "movable": False}  # fmt: skip
    scene["objects"].insert(0, table)
    (tmp_path / "seen.json").write_text(json.dumps(scene))
    # The paper's products overrule the biased detector with either model; the calibrated fusion with the
    # QSR model, whose predicates these desks' layouts make reliable.
    for method, fusion in (("sm", "paper"), ("qsr", "paper"), ("qsr", "calibrated")):
        out = tmp_path / f"{method}-{fusion}.json"
        result = cli(
            "context", "label", tmp_path / "seen.json", "--model", model, "--method", method, "-o", out,
            "--fusion", fusion,
        )  # fmt: skip
        assert result.exit_code == 0, result.stderr
        labelled = json.loads(out.read_text())["objects"]
        assert labelled[0]["name"] == "table" and "posterior" not in labelled[0]
        assert {o["id"]: o["name"] for o in labelled[1:]} == {
            "monitor": "Monitor", "keyboard": "Keyboard", "mouse": "Mouse", "mug": "Mug", "papers": "Papers"
        }  # fmt: skip
        assert all(abs(sum(o["posterior"].values()) - 1) < 1e-3 for o in labelled[1:])
    assert cli("validate", tmp_path / "sm-paper.json").exit_code == 0
    # Nothing is renamed unless its fused label is confident enough: the names stay, with a warning.
    out = tmp_path / "unsure.json"
    result = cli("context", "label", tmp_path / "seen.json", "-m", model, "--min-confidence", "0.9",
                 "-o", out)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    objects = json.loads(out.read_text())["objects"][1:]
    kept = [o for o in objects if max(o["posterior"].values()) < 0.9]
    assert kept and all(o["name"] == "thing" for o in kept)
    assert all(o["name"] == max(o["posterior"], key=o["posterior"].get) for o in objects if o not in kept)
    assert f"{len(kept)} objects kept their names" in result.stderr


def test_label_refuses_a_scene_of_classes_the_model_never_saw(cli, synthetic, tmp_path):
    _, data = synthetic
    model = tmp_path / "m.json"
    assert cli("context", "fit", data, "-o", model, "-q").exit_code == 0
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]
    for obj, name in zip(scene["objects"], ("bowl", "milk", "sponge", "mug", "rusk"), strict=True):
        obj["name"] = name  # a kitchen: only the mug is a class of the desks
    (tmp_path / "kitchen.json").write_text(json.dumps(scene))
    for fusion in ("calibrated", "paper"):
        result = cli("context", "label", tmp_path / "kitchen.json", "-m", model, "--fusion", fusion)
        assert result.exit_code == 2
        assert "4 of 5 objects are of classes the context model never saw (bowl, milk, rusk, sponge)" in (
            result.stderr
        )
        assert len(result.stderr.strip().splitlines()) == 1
    scene["objects"][1]["classes"] = {"Keyboard": 0.9}  # a detector that knows the class: 3 of 5 unknown
    (tmp_path / "kitchen.json").write_text(json.dumps(scene))
    assert cli("context", "label", tmp_path / "kitchen.json", "-m", model).exit_code == 2
    scene["objects"][2]["classes"] = {"Papers": 0.7, "sponge": 0.3}  # 2 of 5 unknown: labelled
    (tmp_path / "kitchen.json").write_text(json.dumps(scene))
    assert cli("context", "label", tmp_path / "kitchen.json", "-m", model, "-q").exit_code == 0


def test_label_errors(cli, synthetic, tmp_path):
    folder, data = synthetic
    model = tmp_path / "m.json"
    cli("context", "fit", data, "-o", model, "-q")
    scene = desk_scenes(persons=("Dora",), per_person=1)[0]
    scene["objects"][0]["classes"] = {"Spaceship": 1.0}
    (tmp_path / "s.json").write_text(json.dumps(scene))
    result = cli("context", "label", tmp_path / "s.json", "--model", model)
    assert result.exit_code == 2 and "classes name no class of the model" in result.stderr
    result = cli("context", "label", "-", "--model", model, input='{"objects": []}')
    assert result.exit_code == 2 and "objects: must have at least 1 items" in result.stderr
    result = cli("context", "label", "-", "--model", tmp_path / "s.json", input=json.dumps(scene))
    assert result.exit_code == 2 and "not a sceneman context model" in result.stderr


@pytest.mark.slow
def test_experiment_writes_the_results_table_and_figure(cli, synthetic, tmp_path):
    folder, data = synthetic
    out, fig = tmp_path / "results.csv", tmp_path / "fig.png"
    args = ["context", "experiment", data, "--protocol", "loof", "--protocol", "stf", "--pa", "0",
            "--pa", "100", "--tp", "100", "--folds", "2", "--seed", "3",
            "--fusion", "calibrated", "--fusion", "paper"]  # fmt: skip
    result = cli(*args, "-o", out, "--plot", fig, "--reliability", tmp_path / "reliability.png")
    assert result.exit_code == 0, result.stderr
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == [
        "protocol", "fusion", "model", "pa", "tp", "fold", "accuracy", "raw_accuracy", "ece", "n_objects"
    ]  # fmt: skip
    # LOOF: 2 folds; STF: one fold per desk (3); x 2 fusions x 5 models x 2 PA
    assert len(rows) == (2 + 3) * 2 * 5 * 2
    assert {r["model"] for r in rows} == {"SM", "T", "TD", "TDR", "TDRC"}
    assert {r["fusion"] for r in rows} == {"calibrated", "paper"}
    assert all(float(r["accuracy"]) == 1.0 for r in rows if r["pa"] == "100")
    assert all(float(r["raw_accuracy"]) == 0.0 for r in rows if r["pa"] == "0")
    assert all(0 <= float(r["ece"]) <= 1 for r in rows)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "reliability.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The summary table on stderr: a line per protocol x fusion x TP x PA under a header.
    table = [line.split() for line in result.stderr.splitlines() if line.startswith(("loof", "stf"))]
    assert len(table) == 2 * 2 * 1 * 2
    loof_calibrated_pa0 = [row for row in table if row[:2] == ["loof", "calibrated"] and row[3] == "0"][0]
    accuracies = [float(r["accuracy"]) for r in rows if r["protocol"] == "loof"
                  and r["fusion"] == "calibrated" and r["model"] == "SM" and r["pa"] == "0"]  # fmt: skip
    assert float(loof_calibrated_pa0[5]) == pytest.approx(sum(accuracies) / len(accuracies), abs=0.006)
    args.append("-q")
    again = tmp_path / "again.csv"
    assert cli(*args, "-o", again, "--jobs", "1").exit_code == 0
    assert_same_csv(again.read_text(), out.read_text())  # same seed, same table, whatever the parallelism


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--pa", "0", "--pa", "150"], "--pa: perception accuracy must be within [0, 100] (got 150)"),
        (["--pa", "-5"], "within [0, 100] (got -5)"),
        (["--tp", "0"], "--tp: training share must be within (0, 100]"),
        (["--protocol", "kfold"], "Invalid value for '--protocol': 'kfold' is not one of 'loof', 'stf'."),
        (["--search", "greedy"], "Invalid value for '--search': 'greedy' is not one of 'local', 'restarts'."),
        (["--pa", "x"], "Invalid value for '--pa': Input should be a valid number"),
    ],
)
def test_experiment_option_errors(cli, synthetic, tmp_path, extra, message):
    _, data = synthetic
    result = cli("context", "experiment", data, "-o", tmp_path / "r.csv", *extra)
    assert result.exit_code == 2 and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "r.csv").exists()


def test_a_dataset_with_one_class_is_refused(cli, tmp_path):
    data = write_jsonl(tmp_path / "mugs.jsonl", desk_scenes(per_person=2, classes=("Mug",)))
    for command in (["fit", data, "-o", tmp_path / "m.json"], ["experiment", data, "-o", tmp_path / "r.csv"]):
        result = cli("context", *command)
        assert result.exit_code == 2
        assert "the dataset has 1 class (Mug); relabelling needs at least 2" in result.stderr


def test_fit_reads_the_xml_folder_directly(cli, tmp_path):
    result = cli("context", "fit", KTH, "-o", tmp_path / "m.json")
    assert result.exit_code == 0, result.stderr
    assert "skipped" in result.stderr  # the corrupt boxes are reported, not fatal
    model = json.loads((tmp_path / "m.json").read_text())
    assert model["classes"] == ["Keyboard", "Monitor", "Mouse", "Mug"] and model["provenance"]["scenes"] == 2


def test_mesh_paths_are_relative_to_the_scene_file_not_the_working_folder(cli, tmp_path, monkeypatch):
    from tests.conftest import REPO

    monkeypatch.chdir(tmp_path)  # examples/scene.json names ../datasets/meshes/*.obj
    result = cli("context", "fit", REPO / "examples" / "scene.json", "-o", tmp_path / "m.json")
    assert result.exit_code == 0, result.stderr
    assert json.loads((tmp_path / "m.json").read_text())
    assert "SM falls back to its shared background mixture" in result.stderr  # one scene: too few examples


def test_an_xml_not_named_like_kth_is_imported_with_a_warning(cli, tmp_path):
    import shutil

    shutil.copy(KTH / "Anna_Table_131101_Mor_seg.xml", tmp_path / "desk.xml")
    result = cli("context", "import", tmp_path, "-o", tmp_path / "desks.jsonl")
    assert result.exit_code == 0, result.stderr
    assert "desk.xml: not named like PERSON_Table_YYMMDD" in result.stderr
    scene = json.loads((tmp_path / "desks.jsonl").read_text())
    assert "person" not in scene["context"] and scene["context"]["source"] == "desk.xml"


def test_label_refuses_a_damaged_fusion_section(cli, synthetic, tmp_path):
    _, data = synthetic
    model = tmp_path / "m.json"
    assert cli("context", "fit", data, "-o", model, "-q").exit_code == 0
    fitted = model.read_text()
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]
    (tmp_path / "s.json").write_text(json.dumps(scene))
    damages = [
        (lambda f: f["weights"]["SM"].__setitem__(0, -1.0), "fusion.weights.SM[0]: must be a finite number"),
        (lambda f: f["weights"].pop("TDR"), "fusion.weights.TDR: missing"),
        (lambda f: f.__setitem__("class_log_prior", [0.0]), "fusion.class_log_prior: must have shape"),
    ]
    for damage, message in damages:
        document = json.loads(fitted)
        damage(document["fusion"])
        model.write_text(json.dumps(document))
        result = cli("context", "label", tmp_path / "s.json", "-m", model)
        assert result.exit_code == 2 and message in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    del document["fusion"]  # a file without fusion weights can still label the paper's way
    model.write_text(json.dumps(document))
    assert "holds no calibrated fusion" in cli("context", "label", tmp_path / "s.json", "-m", model).stderr
    assert cli("context", "label", tmp_path / "s.json", "-m", model, "--fusion", "paper").exit_code == 0


def test_label_keeps_the_names_of_a_scene_far_less_likely_than_any_training_scene(cli, synthetic, tmp_path):
    _, data = synthetic
    model = tmp_path / "m.json"
    assert cli("context", "fit", data, "-o", model, "-q").exit_code == 0
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]
    for obj in scene["objects"]:
        obj["position"] = [1000 * v for v in obj["position"]]  # millimetres where the model knows metres
        obj["classes"] = {"Mug": 0.9, obj["name"]: 0.1}
    names = [o["name"] for o in scene["objects"]]
    (tmp_path / "mm.json").write_text(json.dumps(scene))
    result = cli("context", "label", tmp_path / "mm.json", "-m", model, "--min-confidence", "0")
    assert result.exit_code == 0, result.stderr
    assert "far less likely under the context model than any training scene" in result.stderr
    labelled = json.loads(result.stdout)["objects"]
    assert [o["name"] for o in labelled] == names and all("posterior" in o for o in labelled)
    assert "0 names changed" in result.stderr
    scene = desk_scenes(persons=("Dora",), per_person=1, seed=9)[0]  # the same scene in metres is fine
    (tmp_path / "m_scene.json").write_text(json.dumps(scene))
    result = cli("context", "label", tmp_path / "m_scene.json", "-m", model)
    assert result.exit_code == 0 and "far less likely" not in result.stderr
