"""typer/spaCy-style conventions: -h, plain usage names, examples, stdin, exit codes, --json, --strict."""

import json

import pytest
import yaml

from sceneman_cli.cli import app

from .conftest import REPO, SHIPPED_SCENE

DATASET = REPO / "datasets" / "demos.jsonl"


def command_paths():
    import typer

    group = typer.main.get_command(app)
    for name, command in group.commands.items():
        subcommands = getattr(command, "commands", None)
        if subcommands:
            yield from ([name, sub] for sub in subcommands)
        else:
            yield [name]


@pytest.mark.parametrize("path", list(command_paths()), ids=" ".join)
def test_every_help_has_an_example_and_plain_names(cli, path):
    result = cli(*path, "-h")
    assert result.exit_code == 0 and result.stdout == cli(*path, "--help").stdout
    assert "Example" in result.stdout and f"sceneman {' '.join(path)}" in result.stdout.split("Example")[1]
    usage = result.stdout.splitlines()[0]
    assert usage.startswith(f"Usage: sceneman {' '.join(path)} ") and "{" not in usage and "[[" not in usage
    for typer_style in ("<str>", "<int", "<float", "<list", "<path>"):
        assert typer_style not in result.stdout, (typer_style, result.stdout)


def test_root_help_offers_completion(cli):
    out = cli("-h").stdout
    assert "--install-completion" in out and "show" in out and "demos" in out


def test_fit_reads_stdin_and_reports_json(cli, tmp_path):
    from_file = cli("fit", DATASET, "-o", tmp_path / "a.yaml", "-q")
    result = cli("fit", "-", "-o", tmp_path / "b.yaml", "--json", input=DATASET.read_text())
    assert from_file.exit_code == 0 and result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    a, b = (yaml.safe_load((tmp_path / n).read_text()) for n in ("a.yaml", "b.yaml"))
    assert b["provenance"]["dataset"] == "<stdin>" and b["provenance"]["sha256"] == a["provenance"]["sha256"]
    assert a["relations"] == b["relations"] == report["relations"] and report["output"].endswith("b.yaml")
    assert result.stderr == ""  # no table with --json
    assert cli("fit", DATASET, "-o", "-", "--json").exit_code == 2


def test_validate_and_ingest_report_json(cli, tmp_path, tabletop, scene_file):
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": []}')
    result = cli("validate", scene_file, bad, "--json")
    report = json.loads(result.stdout)
    assert result.exit_code == 2 and report["valid"] == 1 and report["invalid"] == 1
    assert report["scenes"][0]["objects"] == 6 and "objects" in report["scenes"][1]["problems"][0]
    moved = json.loads(json.dumps(tabletop))
    moved["objects"][1]["position"][0] -= 0.2
    after = tmp_path / "after.json"
    after.write_text(json.dumps(moved))
    args = [
        "ingest",
        scene_file,
        after,
        "-r",
        "left",
        "-t",
        "apple_tea",
        "--ref",
        "mint_tea",
        "-o",
        tmp_path / "d.jsonl",
    ]
    first, second = (json.loads(cli(*args, "--json").stdout) for _ in range(2))
    assert len(first["added"]) == 1 and first["added"][0]["relation"] == "left" and first["duplicates"] == []
    assert second["added"] == [] and len(second["duplicates"]) == 1


def test_parse_exit_codes(cli):
    result = cli("parse", "hello there, how are you")
    assert result.exit_code == 1 and json.loads(result.stdout)["command"] == "hello there, how are you"
    assert result.stderr.startswith("sceneman: error: no relation")
    result = cli("parse", "put the teapot next to the milk", "--scene", SHIPPED_SCENE)
    assert result.exit_code == 1 and "no object matches 'teapot'" in result.stderr
    assert cli("parse", "put the tea left of the milk", "--scene", "/dev/zero").exit_code == 2
    assert cli("parse", "   ").exit_code == 2


def test_ambiguity_is_one_line_and_strict_refuses(cli, tmp_path):
    result = cli("place", SHIPPED_SCENE, "put the tea next to the sponge", "-k", "100")
    assert result.exit_code == 0
    [line] = result.stderr.splitlines()
    chosen = json.loads(result.stdout)["target"]
    assert line == f"sceneman: warning: 'tea' (target) is ambiguous: apple_tea, mint_tea; chose {chosen}"
    strict = cli("place", SHIPPED_SCENE, "put the tea next to the sponge", "--strict")
    assert strict.exit_code == 1 and strict.stdout == "" and "--strict" in strict.stderr
    assert cli("parse", "put the tea next to the sponge", "--scene", SHIPPED_SCENE, "--strict").exit_code == 1
    scene = tmp_path / "scene.json"
    scene.write_text(SHIPPED_SCENE.read_text().replace("../meshes/", f"{REPO}/datasets/meshes/"))
    batch = tmp_path / "q.jsonl"
    batch.write_text(json.dumps({"scene": "scene.json", "command": "put the tea next to the sponge"}) + "\n")
    [out] = [
        json.loads(line)
        for line in cli("place", "--batch", batch, "--strict", "-k", "50").stdout.splitlines()
    ]
    assert out["status"] == 1 and "ambiguous" in out["error"]
    relaxed = cli("place", "--batch", batch, "-k", "50")
    assert relaxed.exit_code == 0 and relaxed.stderr.startswith(
        f"sceneman: warning: {batch}:1: 'tea' (target)"
    )


def test_gen_commands_to_stdout_says_no_file(cli):
    result = cli("gen-commands", "-n", "3", "-o", "-")
    assert result.exit_code == 0 and len(result.stdout.splitlines()) == 3
    assert "to -" not in result.stderr and "wrote 3 commands" in result.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (("concepts", "simulate", "--steps", "0", "-o", "x.jsonl"), "Invalid value for '--steps'"),
        (("place", "examples/scene.json", "--samples", "abc"), "Invalid value for '--samples'"),
        (("concepts", "fit"), "Missing argument 'STEPS'"),
        (("fit", "x.jsonl", "-o", "m.yaml", "--no-such-option"), "No such option: --no-such-option"),
    ],
)
def test_usage_errors_are_one_line_with_where_to_look(cli, args, message):
    result = cli(*args)
    assert result.exit_code == 2
    [line] = result.stderr.splitlines()
    assert line.startswith("sceneman: error: ") and message in line and line.endswith(" -h')")


def test_library_warnings_are_one_line_and_quiet_silences_them(capsys):
    import warnings

    from sceneman_cli.cli._app import reports_errors

    @reports_errors
    def noisy(quiet: bool = False) -> None:
        warnings.simplefilter("always")
        warnings.warn("overflow encountered in multiply\nsecond line", RuntimeWarning, stacklevel=1)

    noisy()
    err = capsys.readouterr().err
    assert err == "sceneman: warning: RuntimeWarning: overflow encountered in multiply\\x0asecond line\n"
    noisy(quiet=True)
    assert capsys.readouterr().err == ""
