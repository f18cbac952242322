"""Every example of README.md and docs/*.md runs: each ```sh block's commands and each ```python block.

Each block runs on its own, in a temporary folder holding a copy of ``examples/``, a link to ``datasets/``
and, beside it, a link to ``../shared``, so nothing is written into the repository and no block needs what
another one made. A front-page block whose every command a docs page runs too is run there only. The
commands run in-process (typer's runner; a pipe feeds one command's stdout to the next, ``< FILE`` feeds a
file, ``cd DIR &&`` changes folder, globs are expanded), and every file a command names as its output must
exist afterwards. A few lines are scaled down, and only in size, to keep the suite fast: the training set
of ``gen-commands -n 6000`` / ``-n 800`` is generated with 200 / 60 commands, ``train-ner`` runs one
epoch, ``context import`` reads the first 3 scenes of each desk of KTH-3D-TOTAL, the simulated home has
1,000 steps, the context experiment runs one protocol, PA and TP on two folds, and the spatial concepts of
the real data sets are fitted with one chain of 10 sweeps; everything else runs exactly as written.
"""

from __future__ import annotations

import glob
import re
import shlex
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from sceneman_cli.relation_catalog import forget_user_relations

from .conftest import REPO, Cli

PAGES = (REPO / "README.md", *sorted((REPO / "docs").glob("*.md")))
SHARED = REPO.parent / "shared"
SCALED = {
    "-n 6000": "-n 200",
    "-n 800": "-n 60",
    "--protocol loof --protocol stf --pa 0 --pa 50 --pa 100 --tp 100 --folds 4": (
        "--protocol stf --pa 0 --tp 10 --folds 2"
    ),
    "-o emlab.npz": "-o emlab.npz --chains 1 --iterations 10",
    "-o albertB.npz": "-o albertB.npz --chains 1 --iterations 10",
}
KTH = "../shared/datasets/kth3d_subset/xml"
KTH_FEW = "kth_first_scenes"  # made by the workdir fixture: links to the first 3 scenes of each desk
SCALED[f"context import {KTH} "] = f"context import {KTH_FEW} "
SCALED["concepts simulate -o steps.jsonl"] = "concepts simulate -n 1000 -o steps.jsonl"
OUTPUT_OPTIONS = {"-o", "--output", "--out", "--plot", "--truth", "--train", "--test", "--assignments"}
OUTPUT_OPTIONS |= {"--reliability"}


@dataclass(frozen=True)
class Example:
    page: str  # relative to the repository
    heading: str
    number: int  # of the blocks under that heading
    code: str

    def __str__(self) -> str:
        return f"{self.page}: {self.heading}" + (f" ({self.number})" if self.number > 1 else "")


def examples(language: str) -> list[Example]:
    """The fenced ``language`` blocks of every page, with the heading each stands under."""
    found: list[Example] = []
    for page in PAGES:
        heading, fence, code, counts = page.stem, None, [], {}
        for line in page.read_text().splitlines():
            if fence is None and line.startswith("```"):
                fence, code = line[3:].strip(), []
            elif fence is not None and line.startswith("```"):
                if fence == language:
                    counts[heading] = counts.get(heading, 0) + 1
                    name = str(page.relative_to(REPO))
                    found.append(Example(name, heading, counts[heading], "\n".join(code) + "\n"))
                fence = None
            elif fence is not None:
                code.append(line)
            elif line.startswith("#"):
                heading = line.lstrip("#").strip()
    return found


def commands(text: str) -> list[str]:
    """The block's command lines, continuations joined and comments dropped."""
    joined = re.sub(r"\s*\\\n\s*", " ", text)
    lines = [line.split(" #", 1)[0].strip() for line in joined.splitlines()]
    return [line for line in lines if line.startswith("sceneman ") or re.match(r"cd \S+ && sceneman ", line)]


def outputs(line: str) -> list[str]:
    words = shlex.split(line.split(" < ", 1)[0])
    return [
        path
        for option, path in zip(words, words[1:], strict=False)
        if option in OUTPUT_OPTIONS and path != "-"
    ]


def run_elsewhere(example: Example, everything: list[Example]) -> bool:
    """A front-page block whose every command is run by a docs page's block."""
    on_pages = {line for other in everything if other.page != "README.md" for line in commands(other.code)}
    return example.page == "README.md" and set(commands(example.code)) <= on_pages


SHELL_EXAMPLES = [
    example
    for example in examples("sh")
    if commands(example.code) and not run_elsewhere(example, examples("sh"))
]
PYTHON_EXAMPLES = examples("python")


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    root = tmp_path / "sceneman"  # stands for the repository's root, with ../shared beside it
    shutil.copytree(REPO / "examples", root / "examples")
    (root / "datasets").symlink_to(REPO / "datasets")
    if SHARED.exists():
        (tmp_path / "shared").symlink_to(SHARED)
        few = root / KTH_FEW
        few.mkdir()
        desks: dict[str, int] = {}
        for scene in sorted((SHARED / "datasets" / "kth3d_subset" / "xml").glob("*.xml")):
            desk = scene.name.split("_")[0]
            desks[desk] = desks.get(desk, 0) + 1
            if desks[desk] <= 3:
                (few / scene.name).symlink_to(scene)
    monkeypatch.chdir(root)
    forget_user_relations()
    yield root
    forget_user_relations()


def run_pipeline(cli: Cli, line: str) -> None:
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


def test_every_part_has_examples_to_run():
    shell_pages = {example.page for example in examples("sh") if commands(example.code)}
    parts = ("placement", "language", "camera", "context", "concepts")
    parts = {"README.md"} | {f"docs/{part}.md" for part in parts}
    assert parts <= shell_pages, parts - shell_pages
    assert {"README.md", "docs/api.md"} <= {example.page for example in PYTHON_EXAMPLES}


@pytest.mark.slow
@pytest.mark.parametrize("example", SHELL_EXAMPLES, ids=str)
def test_the_shell_example_runs_as_written(example, workdir, monkeypatch):
    lines = commands(example.code)
    if any("../shared/" in line for line in lines) and not SHARED.exists():
        pytest.skip("the real datasets are not beside this checkout")
    cli = Cli()
    for line in lines:
        for big, small in SCALED.items():
            line = line.replace(big, small)
        if line.startswith("sceneman train-ner"):
            line += " --max-epochs 1"
        for step in line.split(" && "):
            if step.startswith("cd "):
                monkeypatch.chdir(step[3:].strip())
            else:
                run_pipeline(cli, step)
    for line in lines:
        for output in outputs(line):
            assert (workdir / output).exists(), (line, output)


@pytest.mark.parametrize("example", PYTHON_EXAMPLES, ids=str)
def test_the_python_example_runs(example, workdir):
    namespace: dict = {}
    exec(compile(example.code, example.page, "exec"), namespace)  # noqa: S102  (the page's own example)
    if "result" in namespace:  # a placement
        assert namespace["result"].position.shape == (3,)
    for saved in re.findall(r"\.save\(\"([^\"]+)\"\)", example.code):
        assert (workdir / saved).exists(), saved
