"""Hostile inputs of `sceneman concepts ...`: each once hung, crashed, leaked a warning, wrote NaN or
destroyed a file. Every one now ends in one `sceneman: error:` line (exit 2) naming what is wrong."""

import io
import json
import math
import os
import subprocess
import sys
import tarfile
import zipfile

import numpy as np
import pytest

from .conftest import REPO
from .hostile import character_device, fifo_that_cannot_hang, one_error_line

SYNSETS = "index\twnid\tnames\n0\tn1\tcup, mug\n1\tn2\trefrigerator, icebox\n"


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A small simulated run and a model fitted on it (a few sweeps: the tests need a valid file only)."""
    from typer.testing import CliRunner

    from sceneman_cli.cli import app

    folder = tmp_path_factory.mktemp("hostile_concepts")
    steps, truth, model = folder / "steps.jsonl", folder / "truth.json", folder / "m.npz"
    runner = CliRunner()
    for args in (
        ("concepts", "simulate", "-n", 150, "--seed", 1, "-o", steps, "--truth", truth, "-q"),
        ("concepts", "fit", steps, "-o", model, "--iterations", 4, "-L", 10, "-q"),
    ):
        result = runner.invoke(app, [str(a) for a in args])
        assert result.exit_code == 0, result.stderr
    return steps, truth, model


def emlab_folder(root, positions=None, features=None, words=None):
    """A run in the EMLab layout: three steps, their positions, feature vectors and one word."""
    files = {
        "position_data": {f"{t}.txt": f"{t * 0.5} {-t}\n0.0 1.0\n" for t in (1, 2, 3)},
        "feature_vector": {f"{t}.txt": "1 40\n2 0\n" for t in (1, 2, 3)},
        "word": {"word2.txt": "In front of the fridge\n"},
    }
    for folder, changes in (("position_data", positions), ("feature_vector", features), ("word", words)):
        files[folder].update(changes or {})
    for folder, named in files.items():
        (root / folder).mkdir(parents=True, exist_ok=True)
        for name, text in named.items():
            (root / folder / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    (root / "imagenet_synsets.tsv").write_text(SYNSETS)
    return root


# ---------------------------------------------------------------------------------------- import-emlab
def test_import_emlab_reads_only_regular_files(cli, tmp_path):
    run = emlab_folder(tmp_path / "run")
    data = run / "feature_vector" / "4.txt"
    with fifo_that_cannot_hang(data):
        line = one_error_line(cli("concepts", "import-emlab", run, "-o", tmp_path / "out.jsonl"))
    assert "feature_vector/4.txt: is a FIFO, expected a regular file" in line
    data.unlink()
    data.symlink_to(character_device())
    line = one_error_line(cli("concepts", "import-emlab", run, "-o", tmp_path / "out.jsonl"))
    assert "feature_vector/4.txt: is a character device, expected a regular file" in line
    data.unlink()
    with fifo_that_cannot_hang(tmp_path / "synsets.fifo") as synsets:
        line = one_error_line(cli("concepts", "import-emlab", run, "--synsets", synsets, "-o", "-"))
    assert "synsets.fifo: is a FIFO" in line
    assert not (tmp_path / "out.jsonl").exists()


def test_import_emlab_caps_the_archive_and_its_members(cli, tmp_path, monkeypatch):
    from sceneman_cli.concepts import emlab

    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "imagenet_synsets.tsv").write_text(SYNSETS)

    def archive(members: dict[str, bytes]) -> None:
        with tarfile.open(shared / "example_subset.tar.gz", "w:gz") as tar:
            for name, data in members.items():
                info = tarfile.TarInfo(f"training_data/example/{name}")
                info.size = len(data)
                tar.addfile(info, io.BytesIO(data))

    monkeypatch.setattr(emlab, "MAX_STEP_FILE_BYTES", 1000)
    archive({"position_data/1.txt": b"0 0\n0 1\n", "feature_vector/1.txt": b"1 1\n" * 400})
    line = one_error_line(cli("concepts", "import-emlab", shared, "-o", "-"))
    assert "feature_vector/1.txt: 1600 bytes is more than the cap of a step file" in line
    monkeypatch.setattr(emlab, "MAX_ARCHIVE_BYTES", 2**16)  # a member elsewhere that unpacks past it
    archive({"feature_rank_top5/1.txt": bytes(2**17), "position_data/1.txt": b"0 0\n0 1\n"})
    line = one_error_line(cli("concepts", "import-emlab", shared, "-o", "-"))
    assert "example_subset.tar.gz: unpacks to more than" in line


@pytest.mark.parametrize(
    ("folder", "text", "message"),
    [
        ("position_data", "nan -1\n0.0 1.0\n", "position_data/3.txt:1: 'nan' is not a finite number"),
        ("position_data", "1 2\n0.0 Infinity\n", "position_data/3.txt:2: 'Infinity' is not a finite number"),
        ("position_data", "1e200 2\n0 1\n", "position_data/3.txt: x: must be within ±1e+06 m"),
        ("position_data", "1 2\n0 2\n", "position_data/3.txt: sin^2 + cos^2 must be 1"),
        ("feature_vector", "1 40\n2 inf\n", "feature_vector/3.txt:2: 'inf' is not a finite number"),
        ("feature_vector", "nan 40\n", "feature_vector/3.txt:1: 'nan' is not a finite number"),
        ("feature_vector", "1.5 40\n", "feature_vector/3.txt:1: class index 1.5 outside 1..2"),
        ("feature_vector", "1 -4\n", "feature_vector/3.txt:1: value -4 of class 1 is negative"),
        ("feature_vector", "1 40 7\n", "feature_vector/3.txt:1: expected 2 numbers"),
        ("feature_vector", b"1 40\n2 \xff\n", "feature_vector/3.txt:2: not UTF-8 text"),
    ],
)
def test_import_emlab_writes_only_finite_valid_steps(cli, tmp_path, folder, text, message):
    run = emlab_folder(tmp_path / "run", **{"positions" if folder == "position_data" else "features":
                                            {"3.txt": text}})  # fmt: skip
    out = tmp_path / "out.jsonl"
    out.write_text("kept\n")
    assert message in one_error_line(cli("concepts", "import-emlab", run, "-o", out))
    assert out.read_text() == "kept\n"  # nothing half-written


@pytest.mark.parametrize(
    ("synsets", "message"),
    [
        ("index\twnid\tnames\n0\tn1\n", "synsets.tsv:2: expected index<TAB>wnid<TAB>names (got 2 field(s)"),
        (b"index\twnid\tnames\n0\tn1\tcup\n1\tn2\t\xe9t\xe9\n", "synsets.tsv:3: not UTF-8 text"),
        ("index\twnid\tnames\n", "synsets.tsv: no classes"),
    ],
)
def test_import_emlab_synset_list_errors_name_file_and_line(cli, tmp_path, synsets, message):
    run = emlab_folder(tmp_path / "run")
    listing = tmp_path / "synsets.tsv"
    listing.write_bytes(synsets if isinstance(synsets, bytes) else synsets.encode())
    assert message in one_error_line(cli("concepts", "import-emlab", run, "--synsets", listing, "-o", "-"))


def test_import_emlab_file_names_without_a_step_number(cli, tmp_path):
    """Not a step: skipped with a warning (a note next to the data), so the run still imports; two files
    for one step, or a step number beyond 64 bits, are errors."""
    run = emlab_folder(tmp_path / "run", positions={"notes.txt": "the robot's first run\n"})
    result = cli("concepts", "import-emlab", run, "-o", "-")
    assert result.exit_code == 0, result.stderr
    assert "sceneman: warning: skipped 1 file(s) whose name carries no step number" in result.stderr
    assert "position_data/notes.txt" in result.stderr and len(result.stdout.splitlines()) == 3
    (run / "position_data" / "notes.txt").unlink()
    (run / "position_data" / "03.txt").write_text("1 1\n0 1\n")
    assert "a second position_data file of step 3" in one_error_line(
        cli("concepts", "import-emlab", run, "-o", "-")
    )
    (run / "position_data" / "03.txt").rename(run / "position_data" / f"{10**30}.txt")
    assert "does not fit in 64 bits" in one_error_line(cli("concepts", "import-emlab", run, "-o", "-"))


def test_import_emlab_output_may_not_be_one_of_its_inputs(cli, tmp_path):
    run = emlab_folder(tmp_path / "run")
    for victim in (run / "position_data" / "1.txt", run / "imagenet_synsets.tsv"):
        before = victim.read_bytes()
        line = one_error_line(cli("concepts", "import-emlab", run, "-o", victim))
        assert "is also an input of this command" in line and victim.read_bytes() == before
    shared = tmp_path / "shared"
    shared.mkdir()
    with tarfile.open(shared / "example_subset.tar.gz", "w:gz") as tar:
        tar.add(run / "position_data" / "1.txt", "training_data/example/position_data/1.txt")
    before = (shared / "example_subset.tar.gz").read_bytes()
    line = one_error_line(cli("concepts", "import-emlab", shared, "-o", shared / "example_subset.tar.gz"))
    assert "is also an input" in line and (shared / "example_subset.tar.gz").read_bytes() == before


# ------------------------------------------------------------------------------------------------ fit
@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--psi0", "1e308", "psi0 (--psi0) must be a number from 1e-06 to 1e+06 (got 1e+308)"),
        ("--psi0", "1e-320", "psi0 (--psi0) must be a number from 1e-06 to 1e+06"),
        ("--alpha", "1e-320", "alpha (--alpha) must be a number from 1e-06 to 1e+06"),
        ("--alpha", "1e308", "alpha (--alpha) must be a number from 1e-06 to 1e+06 (got 1e+308)"),
        ("--object-weight", "1e308", "object_weight (--object-weight) must be a number from 0 to 1000"),
        ("--nu0", "3", "nu0 (--nu0) must be a number > 3 and at most 1e+06 (got 3.0)"),
        ("--gamma", "nan", "gamma (--gamma) must be a number from 1e-06 to 1e+06 (got nan)"),
        ("--concepts", "1000000000", "'--concepts' / '-L': Input should be less than or equal to 1000"),
        ("--iterations", "100000000", "'--iterations': Input should be less than or equal to 100000"),
    ],
)
def test_fit_refuses_option_values_out_of_range(cli, fitted, tmp_path, option, value, message):
    steps, _, _ = fitted
    line = one_error_line(cli("concepts", "fit", steps, "-o", tmp_path / "m.npz", option, value))
    assert message in line
    assert not (tmp_path / "m.npz").exists()


def test_fit_help_names_the_caps(cli):
    shown = " ".join(cli("concepts", "fit", "-h").stdout.split())
    assert "1<=x<=1000" in shown and "1<=x<=100000" in shown
    assert "(> 3, at most 1e+06)" in shown and "(1e-06 to 1e+06)" in shown


def test_fit_with_nu0_just_above_its_bound_learns_a_finite_model(cli, fitted, tmp_path):
    from sceneman_cli.concepts.model import load_model

    steps, _, _ = fitted
    for nu0, seed in (("3.0000001", "0"), ("3.0000001", "1"), ("4.5", "0")):
        out = tmp_path / f"nu{nu0}-{seed}.npz"
        result = cli(
            "concepts", "fit", steps, "-o", out, "--nu0", nu0, "--seed", seed, "--iterations", 5, "-q"
        )
        assert result.exit_code == 0 and result.stderr == "", result.stderr
        model = load_model(out)  # the loader's checks: finite, positive definite, weights summing to 1
        assert np.isfinite(model.covariances_).all() and np.isfinite(model.log_joint_).all()


@pytest.mark.parametrize(
    ("step", "message"),
    [
        ({"x": 1e200}, "x: must be within ±1e+06 m (got 1e+200)"),
        ({"objects": {"cup": 1e308}}, "objects: weight of 'cup' must be at most 1e+06"),
        ({"objects": [{"label": "cup", "weight": 1e308}]}, "objects.detections[0].weight: must be at most"),
        ({"t": 2**64}, "t: must fit in 64 bits, -2^63 to 2^63-1 (got 18446744073709551616)"),
        (
            {"t": 10**400},
            "t: must fit in 64 bits, -2^63 to 2^63-1 (got 10000000000000000000... (401 digits))",
        ),
    ],
)
def test_steps_that_would_make_the_model_non_finite_are_refused(cli, fitted, tmp_path, step, message):
    steps, _, _ = fitted
    lines = steps.read_text().splitlines()[:20]
    lines[4] = json.dumps({**json.loads(lines[4]), **step})
    hostile = tmp_path / "hostile.jsonl"
    hostile.write_text("\n".join(lines) + "\n")
    line = one_error_line(cli("concepts", "fit", hostile, "-o", tmp_path / "m.npz", "--iterations", 2))
    assert f"hostile.jsonl:5: {message}" in line
    assert not (tmp_path / "m.npz").exists()


def test_schema_bounds_match_the_validation():
    schema = json.loads((REPO / "schemas" / "steps.schema.json").read_text())
    assert schema["properties"]["x"]["maximum"] == 1e6 and schema["properties"]["t"]["maximum"] == 2**63 - 1


@pytest.mark.parametrize("failure", ["singular", "nan"])
def test_a_numerical_failure_is_one_line_and_writes_nothing(cli, fitted, tmp_path, monkeypatch, failure):
    """Should a combination of extremes still break the sampler (positions 2,000 km apart against the
    smallest psi0 make its matrices singular), the fit stops with one line and writes no model."""
    from sceneman_cli.concepts import gibbs

    def broken(*args):
        if failure == "singular":
            raise np.linalg.LinAlgError("Singular matrix")
        return math.nan

    monkeypatch.setattr(gibbs, "sweep", broken)
    steps, _, _ = fitted
    model = tmp_path / "m.npz"
    line = one_error_line(cli("concepts", "fit", steps, "-o", model, "--iterations", 3, "-q"))
    assert "the Gibbs sampler failed numerically at sweep 1" in line and "try a larger --psi0" in line
    assert not model.exists()


def test_fit_warnings_never_leak_with_a_source_line(fitted, tmp_path):
    """A real process (no test runner around it): extreme but valid priors print nothing with -q."""
    steps, _, _ = fitted
    extremes = ["--alpha", "1e-6", "--beta", "1e6", "--kappa0", "1e-6", "--nu0", "3.0000001"]
    args = [
        "concepts",
        "fit",
        str(steps),
        "-o",
        str(tmp_path / "m.npz"),
        "--iterations",
        "4",
        "-q",
        *extremes,
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-m", "sceneman_cli", *args], capture_output=True, text=True, env=env
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr


# ---------------------------------------------------------------------------------------------- queries
def test_name_far_away_is_refused_or_finite(cli, fitted):
    _, _, model = fitted
    line = one_error_line(cli("concepts", "name", "-m", model, "--at", "1e200,1e200"))
    assert "--at: x and y must be within ±1e+06 m" in line
    result = cli("concepts", "name", "-m", model, "--at", "1e6,-1e6,3.1")
    assert result.exit_code == 0, result.stderr
    answer = json.loads(result.stdout)  # strict JSON has no NaN
    probs = [p["p"] for key in ("phrases", "words") for p in answer[key]]
    assert all(math.isfinite(p) and 0 <= p <= 1 for p in probs)


def _zero_first(weights):
    return np.r_[0.0, weights[1:] / weights[1:].sum()]


DAMAGES = {
    "strings": ({"weights": lambda a: a.astype(str)}, None, "array 'weights' holds <U"),
    "singular": ({"covariances": lambda a: a * 0}, None, "array 'covariances' must be positive definite"),
    "asymmetric": ({"covariances": lambda a: a + np.triu(np.ones((4, 4)), 1)}, None, "must be symmetric"),
    "zero weight": ({"weights": _zero_first}, None, "array 'weights' must be positive mixture weights"),
    "zero prob": ({"object_probs": lambda a: a * 0}, None, "'object_probs' must hold positive probabilities"),
    "null alpha": ({}, ("alpha", None), "model hyperparameters: alpha (--alpha) must be a number"),
    "list init": ({}, ("init", ["random"]), "model hyperparameters: init must be one of"),
    "float ints": ({"assignments": lambda a: a + 0.5}, None, "array 'assignments' holds float64"),
    "objects": ({"counts": lambda a: np.array([None] * len(a), dtype=object)}, None, "holds pickled objects"),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_damaged_models_are_refused_naming_the_array(cli, fitted, tmp_path, damage):
    _, _, model = fitted
    arrays, hyperparameter, message = DAMAGES[damage]
    with np.load(model) as archive:
        data = {k: archive[k] for k in archive.files}
    data |= {key: change(data[key]) for key, change in arrays.items()}
    if hyperparameter is not None:
        meta = json.loads(str(data["metadata"]))
        meta["hyperparameters"][hyperparameter[0]] = hyperparameter[1]
        data["metadata"] = np.array(json.dumps(meta))
    path = tmp_path / "damaged.npz"
    np.savez(path, **data)
    line = one_error_line(cli("concepts", "name", "-m", path, "--at", "1,2"))
    assert f"{path}: " in line and message in line


def test_a_place_name_outside_the_vocabulary_is_refused(cli, fitted, tmp_path):
    _, _, model = fitted
    with np.load(model) as archive:
        data = {k: archive[k] for k in archive.files}
    meta = json.loads(str(data["metadata"]))
    meta["phrases"] = ["never heard"] * len(meta["phrases"])
    np.savez(tmp_path / "phrases.npz", **(data | {"metadata": np.array(json.dumps(meta))}))
    line = one_error_line(cli("concepts", "what", "sink", "-m", tmp_path / "phrases.npz"))
    assert "place name 'never heard' has words outside the model's vocabulary" in line


def _rezip(model, path, replace: dict[str, bytes]):
    """The model's members, some replaced by raw bytes (a hand-made or damaged archive)."""
    with zipfile.ZipFile(model) as source, zipfile.ZipFile(path, "w") as target:
        for info in source.infolist():
            if info.filename not in replace:
                target.writestr(info.filename, source.read(info))
        for member, data in replace.items():
            target.writestr(member, data)
    return path


def test_a_header_declaring_2_to_the_40_elements_is_refused_before_loading(cli, fitted, tmp_path):
    _, _, model = fitted
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (2**20, 2**20)}
    )
    path = _rezip(model, tmp_path / "huge.npz", {"means.npy": header.getvalue() + bytes(64)})  # fmt: skip
    line = one_error_line(cli("concepts", "where", "cup", "-m", path))
    assert "array 'means' declares shape (1048576, 1048576), more than the cap of 50,000,000" in line


def test_a_member_that_is_not_npy_is_refused(cli, fitted, tmp_path):
    _, _, model = fitted
    path = _rezip(model, tmp_path / "notes.npz", {"notes.txt": b"hello"})
    assert "member 'notes.txt' is not a .npy array" in one_error_line(
        cli("concepts", "where", "cup", "-m", path)
    )
    path = _rezip(model, tmp_path / "text.npz", {"weights.npy": b"hello, world"})
    line = one_error_line(cli("concepts", "where", "cup", "-m", path))
    assert "array 'weights' is not a readable .npy array" in line


@pytest.mark.parametrize(
    ("place", "field"),
    [
        ({"phrase": 5, "objects": ["cup"]}, "places.sink.phrase: expected a place word (got 5)"),
        ({"phrase": "the front of sink", "objects": 3}, "places.sink.objects: expected a non-empty list"),
        (
            {"phrase": "the front of sink", "objects": [1, 2]},
            "places.sink.objects: expected a non-empty list",
        ),
        ({"phrase": "the front of sink", "objects": []}, "places.sink.objects: expected a non-empty list"),
    ],
)
def test_eval_truth_fields_of_the_wrong_type(cli, fitted, tmp_path, place, field):
    steps, _, model = fitted
    truth = tmp_path / "truth.json"
    truth.write_text(json.dumps({"places": {"sink": place}}))
    line = one_error_line(cli("concepts", "eval", steps, "-m", model, "--truth", truth, "-q"))
    assert f"{truth}: {field}" in line


# ------------------------------------------------------------------------------------------------- plot
MAPS = {
    "huge image": ("big.pgm", "0.05", "declares 999999 x 999999 pixels, more than the cap"),
    "nan resolution": ("room.pgm", ".nan", "resolution must be a finite number > 0 (m per pixel; got nan)"),
    "negative resolution": ("room.pgm", "-0.05", "resolution must be a finite number > 0"),
    "huge resolution": ("room.pgm", "1e300", "it must lie within ±1e+06 m"),
    "fifo image": ("pipe.pgm", "0.05", "pipe.pgm: is a FIFO, expected a regular file"),
    "list image": ("[1]", "0.05", "expected a ROS map YAML with image, resolution and origin"),
}


@pytest.mark.parametrize("case", MAPS)
def test_plot_map_yaml_and_image(cli, fitted, tmp_path, case):
    from PIL import Image

    _, _, model = fitted
    image, resolution, message = MAPS[case]
    Image.fromarray(np.full((8, 12), 254, dtype=np.uint8)).save(tmp_path / "room.pgm")
    (tmp_path / "big.pgm").write_bytes(b"P5\n999999 999999\n255\n")  # a header, no pixels
    (tmp_path / "map.yaml").write_text(f"image: {image}\nresolution: {resolution}\norigin: [0, 0, 0]\n")
    with fifo_that_cannot_hang(tmp_path / "pipe.pgm"):
        result = cli(
            "concepts", "plot", "-m", model, "--map", tmp_path / "map.yaml", "-o", tmp_path / "o.png"
        )
    line = one_error_line(result)
    assert message in line
    assert not (tmp_path / "o.png").exists()


# ---------------------------------------------------------------------------------------------- outputs
def _closed_stdout(*args: str) -> subprocess.CompletedProcess:
    """Run the CLI with its standard output closed (``>&-``)."""
    command = " ".join([f"'{sys.executable}'", "-m", "sceneman_cli", *(f"'{a}'" for a in args)])
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(["sh", "-c", f"exec 1>&-; {command}"], capture_output=False, stderr=subprocess.PIPE,
                          text=True, env=env)  # fmt: skip


@pytest.mark.parametrize("command", ["simulate", "name"])
def test_a_closed_stdout_is_an_error_not_a_silent_success(fitted, command):
    _, _, model = fitted
    args = ("concepts", "simulate", "-n", "5", "-o", "-") if command == "simulate" else (
        "concepts", "name", "-m", str(model), "--at", "1,2")  # fmt: skip
    done = _closed_stdout(*args)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("sceneman: error: <stdout>: cannot write the output")


def test_outputs_without_a_stdout_form_refuse_dash(cli, fitted, tmp_path, monkeypatch):
    steps, _, _ = fitted
    monkeypatch.chdir(tmp_path)
    line = one_error_line(cli("concepts", "simulate", "-n", 5, "-o", "s.jsonl", "--truth", "-"))
    assert "--truth -: the truth is written to a file" in line
    line = one_error_line(
        cli("concepts", "fit", steps, "-o", "m.npz", "--assignments", "-", "--iterations", 2)
    )
    assert "--assignments -:" in line
    assert not (tmp_path / "-").exists() and not (tmp_path / "s.jsonl").exists()


def test_outputs_naming_an_input_are_refused(cli, fitted, tmp_path):
    from PIL import Image

    steps, _, model = fitted
    Image.fromarray(np.full((8, 12), 254, dtype=np.uint8)).save(tmp_path / "room.png")
    (tmp_path / "room.yaml").write_text("image: room.png\nresolution: 0.5\norigin: [0, 0, 0]\n")
    before = (tmp_path / "room.png").read_bytes()
    line = one_error_line(
        cli("concepts", "plot", "-m", model, "--map", tmp_path / "room.yaml", "-o", tmp_path / "room.png")
    )
    assert "room.png: is also an input" in line and (tmp_path / "room.png").read_bytes() == before
    out, picture = tmp_path / "a.csv", tmp_path / "a.png"
    picture.symlink_to(out)  # one file under the names of both formats
    result = cli(
        "concepts", "fit", steps, "-o", tmp_path / "m.npz", "--assignments", out, "--plot", picture, "-q"
    )
    assert "a.png: is also an input" in one_error_line(result)


def test_split_outputs_that_are_one_file_under_two_names(cli, fitted, tmp_path):
    steps, _, _ = fitted
    (tmp_path / "train.jsonl").write_text("kept\n")
    (tmp_path / "test.jsonl").symlink_to(tmp_path / "train.jsonl")
    result = cli(
        "concepts", "split", steps, "--train", tmp_path / "train.jsonl", "--test", tmp_path / "test.jsonl"
    )
    assert "--train and --test must be two different files" in one_error_line(result)
    assert (tmp_path / "train.jsonl").read_text() == "kept\n"


def test_fit_caps_the_sampler_matrices(cli, fitted, tmp_path, monkeypatch):
    """steps x L cells in one dense matrix (the cap is 2e7; lowered here so that a small file reaches it)."""
    from sceneman_cli.concepts import model

    steps, _, _ = fitted
    monkeypatch.setattr(model, "MAX_CELLS", 1000)
    line = one_error_line(cli("concepts", "fit", steps, "-o", tmp_path / "m.npz", "-L", 10, "-q"))
    assert "150 steps x L = 10 concepts is more than the sampler's cap of 1,000 cells" in line
    assert "lower --concepts (-L)" in line and not (tmp_path / "m.npz").exists()
