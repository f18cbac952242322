"""The CLI contract over every registered command: the shared options of `sceneman_cli/cli/options.py`
spelt one way (`-o/--output`, `-q/--quiet`, `--seed` >= 0, `-m/--model`, `--json`), choices as enums,
lists as repeated options, and outputs named for their format."""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import pytest
import typer
import yaml

from sceneman_cli.cli import app
from sceneman_cli.cli.options import MAX_SEED

from .conftest import REPO, SHIPPED_MODEL, Cli
from .test_cli_conventions import command_paths

ROOT = typer.main.get_command(app)
EXAMPLES = REPO / "examples"
CATALOG = REPO / "datasets" / "capture" / "markers.yaml"
CALIBRATION = sorted((EXAMPLES / "capture" / "calib").glob("*.jpg"))
BOARD = "chessboard:9x6:0.025"
PHOTO = [EXAMPLES / "capture" / "photo.jpg", "-c", EXAMPLES / "capture" / "camera.yaml", "--markers", CATALOG]


def command(path: list[str]):
    found = ROOT
    for name in path:
        found = found.commands[name]
    return found


COMMANDS = {" ".join(path): command(path) for path in command_paths()}


def options(cmd) -> list:
    return [p for p in cmd.params if p.param_type_name == "option"]


def option(cmd, name: str):
    return next((p for p in options(cmd) if name in p.opts), None)


def names_a_file(param) -> bool:
    return not param.is_flag and (param.type_descriptor.is_path or param.type_descriptor.annotation is str)


def each_option():
    return [(name, p) for name, cmd in COMMANDS.items() for p in options(cmd)]


def ids(cases) -> list[str]:
    return [f"{name} {'/'.join(p.opts)}" for name, p in cases]


# -o/--output

# Names that say "a file this writes" but are not the one spelling of it.
OUTPUT_LIKE = re.compile(r"^--(out|outfile|outdir|output-[\w-]+|[\w-]+-out(put)?|dest[\w-]*|save[\w-]*)$")
# Help that says the option names a file the command writes.
WRITES = re.compile(r"\bto write\b|^(also )?write\b|\bto (this|a) png\b", re.IGNORECASE)
# Files written beside the main output, each under its own name in every command.
SECONDARY_OUTPUTS = {"--plot", "--reliability", "--truth", "--assignments", "--train", "--test"}
# Commands whose only files are secondary, and why.
NO_MAIN_OUTPUT = {
    "place": "prints its placement; --plot draws a picture of it",
    "show": "prints what a model holds; --plot draws it",
    "concepts split": "writes two step files of equal standing, --train and --test",
}


@pytest.mark.parametrize(("name", "param"), each_option(), ids=ids(each_option()))
def test_a_written_file_is_dash_o_output(name, param):
    assert not any(OUTPUT_LIKE.match(opt) for opt in param.opts), (name, param.opts)
    if "-o" in param.opts or "--output" in param.opts:
        assert sorted(param.opts) == ["--output", "-o"], (name, param.opts)
    if names_a_file(param) and WRITES.search(param.help or ""):
        assert "--output" in param.opts or set(param.opts) & SECONDARY_OUTPUTS, (name, param.opts, param.help)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_secondary_outputs_sit_beside_an_output(name):
    cmd = COMMANDS[name]
    secondary = [
        p
        for p in options(cmd)
        if set(p.opts) & SECONDARY_OUTPUTS and names_a_file(p) and WRITES.search(p.help)
    ]
    if secondary and name not in NO_MAIN_OUTPUT:
        assert option(cmd, "--output") is not None, name
    if name in NO_MAIN_OUTPUT:
        assert option(cmd, "--output") is None and secondary, name


# -q/--quiet

# Commands that print nothing but their result, so that --quiet would have nothing to silence.
SILENT = {
    "qsr": ["qsr", EXAMPLES / "scene.json", "-c", "rcc8"],
    "concepts name": ["concepts", "name", "--at", "1,2"],  # with -m of the model fitted below
}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_quiet_wherever_something_goes_to_stderr(name):
    quiet = option(COMMANDS[name], "--quiet")
    if name in SILENT:
        assert quiet is None, name
    else:
        assert quiet is not None and sorted(quiet.opts) == ["--quiet", "-q"] and quiet.is_flag, name


@pytest.fixture(scope="module")
def concepts_model(tmp_path_factory):
    folder = tmp_path_factory.mktemp("concepts")
    cli = Cli()
    assert cli("concepts", "simulate", "-n", 200, "-o", folder / "s.jsonl", "-q").exit_code == 0
    fit = ["concepts", "fit", folder / "s.jsonl", "-o", folder / "m.npz", "--iterations", 3, "-L", 10]
    assert cli(*fit, "--chains", 1, "-q").exit_code == 0
    return folder / "m.npz"


@pytest.mark.parametrize("name", sorted(SILENT))
def test_the_commands_without_quiet_print_only_their_result(cli, concepts_model, name):
    args = SILENT[name] + (["-m", concepts_model] if name.startswith("concepts") else [])
    result = cli(*args)
    assert result.exit_code == 0 and result.stdout and result.stderr == "", result.stderr


# --seed, -m

SEEDED = sorted(name for name, cmd in COMMANDS.items() if option(cmd, "--seed") is not None)


@pytest.mark.parametrize("name", SEEDED)
def test_seeds_are_from_0_to_2_32_everywhere(cli, name):
    seed = option(COMMANDS[name], "--seed")
    assert seed.opts == ["--seed"] and (seed.min, seed.max) == (0, MAX_SEED), name
    result = cli(*name.split(), "--seed", "-1")
    [line] = result.stderr.splitlines()
    assert result.exit_code == 2 and "Invalid value for '--seed'" in line and "(got '-1')" in line, line


def test_every_command_that_draws_at_random_takes_a_seed():
    assert set(SEEDED) == {
        "place", "parse", "eval-language", "eval-placement", "gen-commands", "gen-scenes", "simulate-demos",
        "train-ner", "collect", "context fit", "context label", "context experiment", "concepts fit",
        "concepts simulate", "concepts split", "markers render",
    }  # fmt: skip


@pytest.mark.parametrize(("name", "param"), each_option(), ids=ids(each_option()))
def test_dash_m_means_model(name, param):
    if "-m" in param.opts or "--model" in param.opts:
        paths = param.type_descriptor.is_path or param.type_descriptor.annotation == list[Path]  # repeatable
        assert sorted(param.opts) == ["--model", "-m"] and paths, (name, param.opts)


# Choices

# The options whose values form a fixed set, each an Enum (a click choice) rather than a checked string.
CHOICES = {
    ("gen-commands", "--split"): {"train", "dev", "all"},
    ("gen-commands", "--format"): {"jsonl", "spacy"},
    ("place", "--emit"): {"placement", "scene"},
    ("qsr", "--format"): {"jsonl", "tsv"},
    ("qsr", "--missing"): {"refuse", "skip", "carry"},
    ("markers print", "--paper"): None,
    ("markers board", "--paper"): None,
    ("context fit", "--relations"): None,
    ("context label", "--method"): {"sm", "qsr"},
    ("context label", "--fusion"): None,
    ("context experiment", "--fusion"): None,
    ("context experiment", "--protocol"): None,
    ("context experiment", "--search"): None,
    ("concepts fit", "--variant"): {"default", "paper"},
    ("concepts fit", "--init"): None,
    ("concepts fit", "--modality"): None,
}


def library_choices() -> dict:
    """The sets the libraries themselves accept, for the choices that mirror them."""
    from sceneman_cli.capture.sheet import PAPERS_MM
    from sceneman_cli.concepts.model import INITS, MODALITIES
    from sceneman_cli.context.experiment import FUSIONS, PROTOCOLS
    from sceneman_cli.context.features import COMBINATIONS
    from sceneman_cli.context.qualitative import SEARCHES

    return {
        ("markers print", "--paper"): set(PAPERS_MM),
        ("markers board", "--paper"): set(PAPERS_MM),
        ("context fit", "--relations"): set(COMBINATIONS),
        ("context label", "--fusion"): set(FUSIONS),
        ("context experiment", "--fusion"): set(FUSIONS),
        ("context experiment", "--protocol"): set(PROTOCOLS),
        ("context experiment", "--search"): set(SEARCHES),
        ("concepts fit", "--init"): set(INITS),
        ("concepts fit", "--modality"): set(MODALITIES),
    }


@pytest.mark.parametrize(("name", "opt"), sorted(CHOICES), ids=" ".join)
def test_fixed_sets_are_enum_choices(name, opt):
    param = option(COMMANDS[name], opt)
    assert param is not None and param.type_descriptor.is_choice, (name, opt)
    values = {getattr(choice, "value", choice) for choice in param.type_descriptor.choices}
    assert values == (CHOICES[name, opt] or library_choices()[name, opt])


def test_a_refused_choice_is_one_line_naming_the_choices(cli):
    result = cli("qsr", EXAMPLES / "scene.json", "-c", "rcc8", "--format", "xml")
    [line] = result.stderr.splitlines()
    assert result.exit_code == 2 and "Value error" not in line
    assert line.startswith("sceneman: error: Invalid value for '--format' / '-f': 'xml' is not one of")


# Lists


@pytest.mark.parametrize(("name", "param"), each_option(), ids=ids(each_option()))
def test_lists_are_repeated_options(name, param):
    text = (param.help or "").lower()
    assert not re.search(r"\bcomma\b|comma-separated", text), (name, param.opts, param.help)  # no "a,b,c"
    assert ("repeat" in text) == param.multiple, (name, param.opts, param.help)


def test_a_repeated_option_collects_every_value(cli, concepts_model):
    result = cli("qsr", EXAMPLES / "scene.json", "-c", "rcc8", "-c", "cardir")
    calculi = {json.loads(line)["calculus"] for line in result.stdout.splitlines()}
    assert result.exit_code == 0 and calculi == {"rcc8", "cardir"}
    seen = ["--object", "chair", "--object", "bowl"]
    answer = json.loads(cli("concepts", "name", "-m", concepts_model, *seen).stdout)
    assert answer["query"]["objects"] == ["chair", "bowl"]


# --json

# Commands that print a report besides what they write, without a rich table in their own code.
REPORTS = {"calibrate", "capture", "validate", "ingest", "context experiment"}


def prints_a_table(cmd) -> bool:
    """Whether the command's own code builds a rich Table or calls a ``*_table`` helper."""
    return re.search(r"\b\w*(Table|_table)\(", inspect.getsource(inspect.unwrap(cmd.callback))) is not None


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_json_wherever_a_table_is_printed(name):
    cmd = COMMANDS[name]
    if prints_a_table(cmd) or name in REPORTS:
        flag = option(cmd, "--json")
        assert flag is not None and flag.opts == ["--json"] and flag.is_flag, name


def test_the_table_detector_sees_the_tables():
    assert {"demos check", "markers check", "fit", "show", "train-ner", "concepts fit"} <= {
        name for name, cmd in COMMANDS.items() if prints_a_table(cmd)
    }
    assert not prints_a_table(COMMANDS["place"])


def json_of(result) -> dict:
    assert result.exit_code == 0, result.stderr
    assert "━" not in result.stderr and "┃" not in result.stderr  # no table beside the JSON
    return json.loads(result.stdout)


def test_markers_check_json(cli):
    report = json_of(cli("markers", "check", CATALOG, "--json"))
    catalog = yaml.safe_load(CATALOG.read_text())
    assert [o["id"] for o in report["objects"]] == [o["id"] for o in catalog["objects"]]
    assert report["world"]["marker"] == catalog["world"]["marker"] and report["dictionary"] == "DICT_4X4_50"
    assert all(o["face_height_mm"] > 0 for o in report["objects"])


def test_demos_check_json_counts_what_the_summary_counts(cli):
    folder = EXAMPLES / "recordings"
    report = json_of(cli("demos", "check", folder, "--json"))
    text = cli("demos", "check", folder)
    assert f"ok ({report['samples']} samples)" in text.stderr
    assert report["samples"] == sum(r["samples"] for r in report["relations"].values()) > 0
    assert report["problems"] == [] and report["relations"]["left"]["paper"] is not None


def test_capture_json_names_what_it_wrote(cli, tmp_path):
    out = tmp_path / "scene.json"
    args = ["capture", *PHOTO, "-o", out]
    report = json_of(cli(*args, "--json"))
    scene = json.loads(out.read_text())
    by_id = {o["id"]: o for o in scene["objects"]}
    assert report["output"] == str(out) and report["located"]
    for located in report["located"]:
        assert by_id[located["id"]]["position"] == pytest.approx(located["position"], abs=1e-5)  # 0.01 mm
    assert cli(*args[:-1], "-", "--json").exit_code == 2  # the scene and the report cannot share stdout


def test_calibrate_json_is_the_camera_it_wrote(cli, tmp_path):
    out = tmp_path / "camera.yaml"
    report = json_of(cli("calibrate", *CALIBRATION, "--board", BOARD, "-o", out, "--json"))
    camera = yaml.safe_load(out.read_text())
    assert report["camera"]["fx"] == pytest.approx(camera["camera_matrix"]["data"][0])
    assert report["camera"]["distortion"] == pytest.approx(camera["distortion_coefficients"]["data"])
    assert sorted(report["views"]) == sorted(map(str, CALIBRATION)) and 0 < report["rms"] < 1


def test_show_and_demos_info_json(cli):
    shown = json_of(cli("show", SHIPPED_MODEL, "--json"))
    assert set(shown["relations"]) == set(yaml.safe_load(SHIPPED_MODEL.read_text())["relations"])
    info = json_of(cli("demos", "info", EXAMPLES / "demos.jsonl", "--json"))
    lines = (EXAMPLES / "demos.jsonl").read_text().splitlines()
    assert info["demonstrations"] == len([line for line in lines if line.strip()])


def test_concepts_fit_json_lists_every_concept(cli, concepts_model, tmp_path):
    steps = concepts_model.parent / "s.jsonl"
    out = tmp_path / "m.npz"
    fit = ["concepts", "fit", steps, "-o", out, "--iterations", 3, "-L", 10, "--chains", 1, "--json"]
    report = json_of(cli(*fit))
    assert report["output"] == str(out) and report["concepts"]
    assert sum(c["steps"] for c in report["concepts"]) == len(steps.read_text().splitlines())


# Outputs named for their format

# The name is refused before any input is read: the pair's reference need not even exist.
PAIR = [EXAMPLES / "before.json", EXAMPLES / "after.json", "-r", "left", "-t", "apple_tea", "--ref", "x"]
WRONG_SUFFIX = [
    (["calibrate", *CALIBRATION, "--board", BOARD, "-o"], "camera.json", ".yaml or .yml"),
    (["capture", *PHOTO, "-o"], "scene.yaml", ".json"),
    (["fit", EXAMPLES / "demos.jsonl", "-o"], "model.json", ".yaml or .yml"),
    (["ingest", *PAIR, "-o"], "demos.json", ".jsonl"),
    (["gen-commands", "-n", "3", "-o"], "commands.json", ".jsonl"),
    (["gen-commands", "-n", "3", "--format", "spacy", "-o"], "commands.jsonl", ".spacy"),
    (["qsr", EXAMPLES / "scene.json", "-c", "rcc8", "-o"], "relations.json", ".jsonl"),
    (["qsr", EXAMPLES / "scene.json", "-c", "rcc8", "--format", "tsv", "-o"], "relations.jsonl", ".tsv"),
    (["qsr", EXAMPLES / "scene.json", "-c", "rcc8", "--into-scene", "-o"], "scene.jsonl", ".json"),
    (["context", "fit", EXAMPLES / "detected.json", "-o"], "model.yaml", ".json"),
    (
        ["context", "label", EXAMPLES / "detected.json", "-m", EXAMPLES / "scene.json", "-o"],
        "out.yaml",
        ".json",
    ),
    (["context", "experiment", EXAMPLES / "detected.json", "-o"], "results.json", ".csv"),
    (["concepts", "simulate", "-n", "5", "-o"], "steps.json", ".jsonl"),
    (["concepts", "simulate", "-n", "5", "-o", "steps.jsonl", "--truth"], "truth.yaml", ".json"),
    (["concepts", "fit", EXAMPLES / "scene.json", "-o"], "concepts.json", ".npz"),
    (["concepts", "fit", EXAMPLES / "scene.json", "-o", "m.npz", "--assignments"], "a.txt", ".csv"),
    (
        ["concepts", "split", EXAMPLES / "scene.json", "--test", "held.jsonl", "--train"],
        "train.json",
        ".jsonl",
    ),
]


@pytest.mark.parametrize(
    ("args", "name", "suffix"), WRONG_SUFFIX, ids=[f"{a[0]} {n}" for a, n, _ in WRONG_SUFFIX]
)
def test_an_output_named_for_another_format_is_refused_in_one_line(
    cli, tmp_path, monkeypatch, args, name, suffix
):
    monkeypatch.chdir(tmp_path)
    result = cli(*args, name)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    [line] = result.stderr.splitlines()
    assert line.startswith(f"sceneman: error: {name}: this output is ") and line.endswith(
        f"ending in {suffix}"
    )
    assert list(tmp_path.iterdir()) == []  # nothing written, not even the other outputs
