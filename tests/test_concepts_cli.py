import csv
import io
import json
import tarfile

import numpy as np
import pytest

from tests.same_numbers import assert_same_json_lines

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """A simulated run and a model fitted on it through the CLI."""
    from typer.testing import CliRunner

    from sceneman_cli.cli import app

    folder = tmp_path_factory.mktemp("concepts")
    runner = CliRunner()

    def run(*args, input=None):
        return runner.invoke(app, [str(a) for a in args], input=input, env={"COLUMNS": "140"})

    steps, truth, model = folder / "steps.jsonl", folder / "truth.json", folder / "m.npz"
    result = run("concepts", "simulate", "-n", 600, "--seed", 2, "-o", steps, "--truth", truth)
    assert result.exit_code == 0, result.stderr
    result = run("concepts", "fit", steps, "-o", model, "--iterations", 25, "--assignments", folder / "a.csv")
    assert result.exit_code == 0, result.stderr
    return folder, steps, truth, model, run


def test_simulate_is_seeded_and_scores_itself(workspace, cli):
    folder, steps, truth, _, _ = workspace
    again = cli("concepts", "simulate", "-n", 600, "--seed", 2, "-o", "-", "-q")
    assert again.exit_code == 0
    assert_same_json_lines(again.stdout, steps.read_text())
    records = [json.loads(line) for line in steps.read_text().splitlines()]
    assert len(records) == 600 and all(r["objects"] is not None for r in records)
    named = [r for r in records if r["words"]]
    assert 0.04 < len(named) / 600 < 0.15 and all(r["place"] for r in named)
    facts = json.loads(truth.read_text())
    assert len(facts["places"]) == 9 and facts["places"]["sink"]["objects"][0] in ("cup", "bottle", "sink")


def test_fit_writes_model_assignments_and_table(workspace):
    folder, steps, _, model, run = workspace
    rows = list(csv.DictReader((folder / "a.csv").open()))
    assert len(rows) == 600 and rows[0].keys() == {"t", "concept"}
    with np.load(model, allow_pickle=False) as archive:
        assert archive["assignments"].tolist() == [int(r["concept"]) for r in rows]
    result = run("concepts", "fit", "-", "-o", folder / "stdin.npz", "--iterations", 3, "--seed", 1,
                 input=steps.read_text())  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "log joint" in result.stderr and "top place word" in result.stderr


def test_queries(workspace):
    _, _, truth, model, run = workspace
    facts = json.loads(truth.read_text())["places"]
    x, y, theta = facts["bookshelf"]["front_pose"]
    result = run("concepts", "name", "-m", model, "--at", f"{x},{y},{theta}")
    assert result.exit_code == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["name"] == "the front of bookshelf" and answer["phrases"][0]["p"] > 0.5
    by_objects = json.loads(
        run("concepts", "name", "-m", model, "--object", "book", "--object", "vase").stdout
    )
    assert by_objects["name"] == "the front of bookshelf" and "x" not in by_objects["query"]
    what = json.loads(run("concepts", "what", "The front of the bookshelf", "-m", model).stdout)
    assert what["objects"][0]["label"] == "book"
    where = json.loads(run("concepts", "where", "book", "-m", model).stdout)
    assert abs(where["goal"]["x"] - x) < 0.5 and abs(where["goal"]["y"] - y) < 0.5
    assert where["goal"]["sd_x"] > 0 and len(where["components"]) >= 1
    by_word = json.loads(run("concepts", "where", "--word", "front of bookshelf", "-m", model).stdout)
    assert by_word["goal"]["concept"] == where["goal"]["concept"]


@pytest.mark.slow
def test_eval_and_plot(workspace):
    folder, steps, truth, model, run = workspace
    result = run("concepts", "eval", steps, "-m", model, "--truth", truth)
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["clustering"]["ari"] > 0.4 and 0 < report["clustering"]["nmi"] <= 1
    assert report["word_accuracy"]["position+objects"]["n"] == sum(
        1 for line in steps.read_text().splitlines() if json.loads(line)["words"]
    )
    assert report["objects_from_words"]["accuracy"] > 0.3
    assert "ARI" in result.stderr
    png = folder / "map.png"
    result = run("concepts", "plot", "-m", model, "--steps", steps, "-o", png)
    assert result.exit_code == 0, result.stderr
    assert png.read_bytes()[:8] == PNG


def test_bad_input_one_line_exit_2(workspace, tmp_path):
    folder, steps, _, model, run = workspace
    cases = [
        (("concepts", "where", "cupboard", "-m", model), "unknown object label 'cupboard'"),
        (
            ("concepts", "name", "-m", model, "--object", "cup", "--object", "unicorn"),
            "unknown object label 'unicorn'",
        ),
        (("concepts", "name", "-m", model, "--at", "1,nan"), "--at: expected x,y or x,y,theta"),
        (("concepts", "name", "-m", model), "give --at"),
        (("concepts", "where", "cup", "--word", "sink", "-m", model), "one of them"),
        (("concepts", "name", "-m", steps, "--at", "1,2"), "not a sceneman concepts model"),
        (("concepts", "fit", steps, "-o", steps), "is also an input"),
        (("concepts", "fit", steps, "-o", tmp_path / "m.npz", "-L", 0), "greater than or equal to 1"),
        (("concepts", "plot", "-m", model, "-o", tmp_path / "x.txt"), "PNG"),
        (("concepts", "fit", steps, "-o", "-"), "-: this output is written to a file"),
        (("concepts", "fit", steps, "-o", tmp_path / "m.txt"), "m.txt: this output is a concepts model"),
        (("concepts", "where", "cup", "-m", tmp_path), "is a directory"),
    ]
    # Files that are not models, or damaged ones: never an internal error, never a silent answer.
    (tmp_path / "empty.npz").write_bytes(b"")
    np.save(tmp_path / "array.npy", np.zeros(3))
    arrays = dict(np.load(model))
    np.savez(tmp_path / "cut.npz", **(arrays | {"weights": arrays["weights"][:1]}))
    np.savez(tmp_path / "nan.npz", **(arrays | {"means": arrays["means"] * np.nan}))
    cases += [
        (("concepts", "where", "cup", "-m", tmp_path / "empty.npz"), "empty, truncated or of another format"),
        (("concepts", "where", "cup", "-m", tmp_path / "array.npy"), "it holds a single array"),
        (("concepts", "where", "cup", "-m", tmp_path / "cut.npz"), "a damaged model"),
        (("concepts", "where", "cup", "-m", tmp_path / "nan.npz"), "non-finite values"),
    ]
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    nan = tmp_path / "nan.jsonl"
    nan.write_text('{"t": 1, "x": 0, "y": Infinity}\n')
    not_truth = tmp_path / "not_truth.json"
    not_truth.write_text('{"x": 1}')
    wrong_truth = ("concepts", "eval", steps, "-m", model, "--truth", not_truth)
    cases.append((wrong_truth, f"{not_truth}: expected simulator truth"))
    depth = tmp_path / "depth.jsonl"
    depth.write_text('{"t": 1, "x": 0, "y": 0, "objects": [{"label": "cup", "depth": -1}]}\n')
    one_line = run("concepts", "fit", depth, "-o", tmp_path / "m.npz")  # only the form the value takes
    assert one_line.stderr.splitlines() == [
        f"sceneman: error: {depth}:1: objects.detections[0].depth: must be >= 0 (got -1)"
    ]
    cases += [
        (("concepts", "fit", empty, "-o", tmp_path / "m.npz"), "no steps"),
        (("concepts", "fit", nan, "-o", tmp_path / "m.npz"), "nan.jsonl:1: y: must be a finite number"),
    ]
    for args, message in cases:
        result = run(*args)
        assert result.exit_code == 2, (args, result.stderr)
        assert message in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr and result.stderr.count("\n") <= 2, result.stderr
    assert not (tmp_path / "m.npz").exists()


def test_documented_behaviour_of_odd_inputs(workspace, tmp_path):
    folder, steps, _, _, run = workspace
    lines = [json.loads(line) for line in steps.read_text().splitlines()][:200]
    silent = tmp_path / "silent.jsonl"
    silent.write_text("".join(json.dumps({**r, "words": None}) + "\n" for r in lines))
    result = run("concepts", "fit", silent, "-o", tmp_path / "silent.npz", "--iterations", 3)
    assert result.exit_code == 0 and "no step has words" in result.stderr
    result = run("concepts", "name", "-m", tmp_path / "silent.npz", "--at", "1,2")
    assert result.exit_code == 2 and "the model has no place words" in result.stderr
    small = run("concepts", "fit", steps, "-o", tmp_path / "small.npz", "-L", 4, "--iterations", 3)
    assert small.exit_code == 0 and "L = 4 is smaller than the 8 distinct true places" in small.stderr
    heard = run("concepts", "what", "the front of the purple sink", "-m", tmp_path / "small.npz")
    assert heard.exit_code == 0 and "ignored: the, front, of, the, purple" in heard.stderr


def _emlab_files():
    files = {"imagenet_synsets.tsv": "index\twnid\tnames\n0\tn1\tcup, mug\n1\tn2\trefrigerator, icebox\n"
             "2\tn3\tcrane\n3\tn4\tcrane\n"}  # fmt: skip
    for t in range(1, 7):
        files[f"training_data/example/position_data/{t}.txt"] = f"{t * 0.5} {-t}\n0.0 1.0\n"
        counts = {1: 40 if t < 4 else 0, 2: 0 if t < 4 else 55, 3: 5, 4: 0}
        vector = "".join(f"{k} {v}\n" for k, v in counts.items())
        files[f"training_data/example/feature_vector/{t}.txt"] = vector
    files["training_data/example/word/word2.txt"] = "In front of the fridge\n"
    return files


def test_import_emlab_reads_folders_and_the_archive_in_place(cli, tmp_path):
    unpacked = tmp_path / "unpacked"
    for name, text in _emlab_files().items():
        (unpacked / name).parent.mkdir(parents=True, exist_ok=True)
        (unpacked / name).write_text(text)
    result = cli("concepts", "import-emlab", unpacked, "-o", tmp_path / "a.jsonl")
    assert result.exit_code == 0, result.stderr
    steps = [json.loads(line) for line in (tmp_path / "a.jsonl").read_text().splitlines()]
    assert [s["t"] for s in steps] == list(range(1, 7))
    assert steps[0]["objects"] == {"cup": 0.4, "crane (n3)": 0.05} and steps[0]["sin"] == 0.0
    assert steps[1]["words"] == ["In front of the fridge"] and steps[0]["words"] is None
    assert steps[5]["objects"]["refrigerator"] == 0.55 and steps[5]["x"] == 3.0
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "imagenet_synsets.tsv").write_text(_emlab_files()["imagenet_synsets.tsv"])
    with tarfile.open(shared / "example_subset.tar.gz", "w:gz") as tar:
        for name, text in _emlab_files().items():
            if name.startswith("training_data"):
                info = tarfile.TarInfo(name)
                info.size = len(text.encode())
                tar.addfile(info, io.BytesIO(text.encode()))
    result = cli("concepts", "import-emlab", shared, "-o", "-", "-q")
    assert result.exit_code == 0
    assert_same_json_lines(result.stdout, (tmp_path / "a.jsonl").read_text())
    assert sorted(p.name for p in shared.iterdir()) == ["example_subset.tar.gz", "imagenet_synsets.tsv"]
    result = cli("concepts", "import-emlab", tmp_path, "-o", "-")
    assert result.exit_code == 2 and "no example_subset.tar.gz" in result.stderr
    (unpacked / "training_data/example/feature_vector/3.txt").write_text("9 12\n")
    result = cli("concepts", "import-emlab", unpacked, "-o", "-")
    assert result.exit_code == 2 and "class index 9 outside 1..4" in result.stderr


def test_plot_over_a_ros_map(workspace, tmp_path):
    from PIL import Image

    _, steps, _, model, run = workspace
    Image.fromarray(np.full((40, 60), 254, dtype=np.uint8)).save(tmp_path / "room.pgm")
    (tmp_path / "room.yaml").write_text("image: room.pgm\nresolution: 0.25\norigin: [-1.0, -1.0, 0.0]\n")
    result = run(
        "concepts", "plot", "-m", model, "--map", tmp_path / "room.yaml", "-o", tmp_path / "m.png", "-q"
    )
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "m.png").read_bytes()[:8] == PNG
    (tmp_path / "bad.yaml").write_text("image: missing.pgm\n")
    result = run("concepts", "plot", "-m", model, "--map", tmp_path / "bad.yaml", "-o", tmp_path / "n.png")
    assert result.exit_code == 2 and "expected a ROS map YAML" in result.stderr


def test_experiment_tables_run_small():
    from sceneman_cli.concepts.experiments import KMEANS, NEAREST, simulated_run

    run = simulated_run(seed=1, n_steps=300, n_test=12, n_iter=5)
    assert 5 <= run["_sizes"]["test"] <= 12  # at most half the word steps are held out
    clustering_only = {KMEANS, "words-only mixture"}
    for name, scores in run.items():
        if name.startswith("_"):
            continue
        assert -1 <= scores["ari"] <= 1, name
        if name in clustering_only:
            assert scores["word_from_position_objects"] is None, name
        else:
            assert 0 <= scores["word_from_position_objects"] <= 1, name
    assert run[KMEANS]["clusters"] <= 9  # told the true number of places
    assert (
        run[NEAREST]["word_from_objects"] is None
        and run["paper, words + position only"]["top3_objects"] is None
    )


def _small_office_run(root):
    """A run in the EMLab layout: 24 steps at two places 6 m apart (a desk and a fridge, told apart by
    their objects), 12 of them with the place's name."""
    files = {"imagenet_synsets.tsv": "index\twnid\tnames\n0\tn1\tdesk\n1\tn2\trefrigerator\n2\tn3\tchair\n"}
    for t in range(1, 25):
        at_desk = t % 2 == 0
        x, y = (0.0, 0.0) if at_desk else (6.0, 2.0)
        files[f"position_data/{t}.txt"] = f"{x + 0.05 * (t % 5)} {y - 0.04 * (t % 3)}\n0.0 1.0\n"
        files[f"feature_vector/{t}.txt"] = f"1 {60 if at_desk else 2}\n2 {3 if at_desk else 70}\n3 10\n"
        if t % 4 in (1, 2):
            files[f"word/word{t}.txt"] = "the desk\n" if at_desk else "the fridge\n"
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_emlab_experiment_on_a_small_run(cli, tmp_path, capsys):
    from sceneman_cli.concepts.experiments import MODELS, NEAREST, main

    run = _small_office_run(tmp_path / "run")
    options = ["--seeds", "1", "--iterations", "5"]
    main(["emlab", "--steps", str(run), *options, "--json", str(tmp_path / "folder.json")])
    table = capsys.readouterr().out
    runs = json.loads((tmp_path / "folder.json").read_text())
    assert len(runs) == 1
    shown = {line.split(" | ")[0].removeprefix("| ") for line in table.splitlines()[2:] if line}
    for seed_run in runs:
        assert shown == {
            *(k for k in seed_run if not k.startswith("_")),
            "(share of held-out words whose name occurs in training)",
        }
        assert all(0 <= v <= 1 for v in seed_run.values())
        # the held-out steps lie at a place whose name the other folds heard: the nearest named step
        # (0.3 m away at most, the other place 6 m) names every one
        assert seed_run["_learnable"] == 1.0 and seed_run[NEAREST] == 1.0
        assert set(MODELS) - {"paper, weighted BoO"} <= set(seed_run)  # no depths in the run: no weighting
    imported = tmp_path / "run.jsonl"
    assert cli("concepts", "import-emlab", run, "-o", imported, "-q").exit_code == 0
    main(["emlab", "--steps", str(imported), *options, "--json", str(tmp_path / "steps.json")])
    assert json.loads((tmp_path / "steps.json").read_text()) == runs  # the folder and its steps file alike


def test_split_holds_out_word_steps_and_keeps_every_field(cli, tmp_path):
    lines = [
        {"t": t, "x": float(t), "y": 0.0, "words": ["here"] if t % 2 else None, "note": t} for t in range(20)
    ]
    source = tmp_path / "s.jsonl"
    source.write_text("".join(json.dumps(r) + "\n" for r in lines))
    train, test = tmp_path / "train.jsonl", tmp_path / "test.jsonl"
    result = cli(
        "concepts", "split", source, "--train", train, "--test", test, "--fraction", 0.4, "--seed", 3
    )
    assert result.exit_code == 0, result.stderr
    held = [json.loads(line) for line in test.read_text().splitlines()]
    kept = [json.loads(line) for line in train.read_text().splitlines()]
    assert len(held) == 4 and all(r["words"] and "note" in r for r in held)
    assert len(kept) == 16 and not {r["t"] for r in held} & {r["t"] for r in kept}
    cli("concepts", "split", source, "--train", train, "--test", test, "--fraction", 0.4, "--seed", 3,
        "--keep-steps")  # fmt: skip
    kept = {json.loads(line)["t"]: json.loads(line) for line in train.read_text().splitlines()}
    assert len(kept) == 20 and all(kept[r["t"]]["words"] is None for r in held)
    result = cli("concepts", "split", source, "--train", source, "--test", test)
    assert result.exit_code == 2 and "is also an input" in result.stderr
    silent = tmp_path / "silent.jsonl"
    silent.write_text('{"t": 0, "x": 0, "y": 0}\n')
    result = cli("concepts", "split", silent, "--train", train, "--test", test)
    assert result.exit_code == 2 and "nothing to hold out" in result.stderr


def test_outputs_that_would_clobber_each_other_or_odd_models(cli, tmp_path):
    same = tmp_path / "x.jsonl"
    result = cli("concepts", "simulate", "-n", 10, "-o", same, "--truth", same)
    assert result.exit_code == 2 and "must be different files" in result.stderr and not same.exists()
    meta = {"format": "sceneman-spatial-concepts", "version": 1, "hyperparameters": {"bogus": 1}}
    np.savez(tmp_path / "odd.npz", metadata=np.array(json.dumps(meta)))
    result = cli("concepts", "name", "-m", tmp_path / "odd.npz", "--at", "1,2")
    assert result.exit_code == 2 and "model metadata is incomplete or unknown" in result.stderr
    meta["version"] = 7
    np.savez(tmp_path / "new.npz", metadata=np.array(json.dumps(meta)))
    result = cli("concepts", "what", "sink", "-m", tmp_path / "new.npz")
    assert result.exit_code == 2 and "model version 7 is not supported" in result.stderr
