"""Every example of the README's "Using it" block and its Python API block runs, from a copy of examples/.

The commands run in-process (typer's runner; a pipe feeds one command's stdout to the next, ``< FILE``
feeds a file, globs are expanded) in a temporary folder holding a copy of ``examples/``, a link to
``datasets/`` and, beside it, a link to ``../shared``, so nothing is written into the repository. Three
lines are scaled down, and only in size, to keep the suite fast: the training set of ``gen-commands -n
6000`` / ``-n 800`` is generated with 200 / 60 commands, ``train-ner`` runs one epoch, and the context
experiment runs one protocol, PA and TP on two folds; everything else runs exactly as written.
"""

from __future__ import annotations

import glob
import re
import shlex
import shutil
from pathlib import Path

import pytest

from sceneman_cli.relations.catalog import forget_user_relations

from .conftest import REPO, Cli

README = (REPO / "README.md").read_text()
SHARED = REPO.parent / "shared"
SCALED = {
    "-n 6000": "-n 200",
    "-n 800": "-n 60",
    "--protocol loof --protocol stf --pa 0 --pa 50 --pa 100 --tp 100 --folds 4": (
        "--protocol stf --pa 0 --tp 10 --folds 2"
    ),
}


def block(after_heading: str, language: str) -> str:
    section = README.split(after_heading, 1)[1]
    return section.split(f"```{language}\n", 1)[1].split("```", 1)[0]


def commands(text: str) -> list[str]:
    joined = re.sub(r"\s*\\\n\s*", " ", text)
    lines = [line.split(" #", 1)[0].strip() for line in joined.splitlines()]
    return [line for line in lines if line.startswith("sceneman ")]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    root = tmp_path / "sceneman"  # stands for the repository's root, with ../shared beside it
    shutil.copytree(REPO / "examples", root / "examples")
    (root / "datasets").symlink_to(REPO / "datasets")
    if SHARED.exists():
        (tmp_path / "shared").symlink_to(SHARED)
    monkeypatch.chdir(root)
    forget_user_relations()
    yield root
    forget_user_relations()


@pytest.mark.slow
def test_the_usage_block_runs_as_written(workdir):
    cli = Cli()
    lines = commands(block("## Using it", "sh"))
    assert len(lines) >= 20
    for line in lines:
        if "../shared/" in line and not SHARED.exists():
            continue  # the real datasets are not beside this checkout
        for big, small in SCALED.items():
            line = line.replace(big, small)
        if line.startswith("sceneman train-ner"):
            line += " --max-epochs 1"
        stdin = None
        for part in line.split(" | "):
            forget_user_relations()  # each command is a process of its own
            part, _, redirect = part.partition(" < ")  # as the shell would: stdin from a file
            if redirect:
                stdin = Path(redirect.strip()).read_text()
            words = [w for word in shlex.split(part)[1:] for w in (sorted(glob.glob(word)) or [word])]
            result = cli(*words, input=stdin)
            assert result.exit_code == 0, (part, result.stderr)
            stdin = result.stdout
    outputs = ("between.png", "relations.png", "learned.png", "relations.yaml", "mine.yaml", "my_ner")
    camera = ("sheet.png", "board.png", "camera.yaml", "scene.json", "detections.png")
    camera += ("recordings/001_behind",)
    if SHARED.exists():
        camera += ("scene_with_relations.json", "labelled.json", "results.csv", "fig.png")
    for output in outputs + camera:
        assert (workdir / output).exists(), output


def test_the_python_api_block_runs(workdir):
    code = block("## Python API", "python")
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102  (the README's own example)
    assert namespace["result"].position.shape == (3,) and (workdir / "relations.yaml").exists()
