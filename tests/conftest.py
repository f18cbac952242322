"""Shared fixtures: small scenes written to temporary folders, and a CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sceneman_cli.cli import app

REPO = Path(__file__).resolve().parents[1]
SHIPPED_MODEL = REPO / "datasets" / "relations.yaml"
SHIPPED_SCENE = REPO / "datasets" / "scenes" / "kitchen_01.json"

TABLE_TOP = 0.72


def table() -> dict:
    return {
        "id": "table", "name": "table", "position": [0.0, 0.6, 0.70],
        "geometry": {"type": "box", "size": [1.2, 0.8, 0.04]}, "movable": False,
    }  # fmt: skip


def box(
    oid: str, x: float, y: float, size=(0.07, 0.065, 0.125), z: float | None = None, name: str | None = None
) -> dict:
    z = TABLE_TOP + size[2] / 2 if z is None else z
    return {"id": oid, "name": name or oid.replace("_", " "), "position": [x, y, z],
            "geometry": {"type": "box", "size": list(size)}}  # fmt: skip


def cylinder(oid: str, x: float, y: float, radius=0.033, height=0.10) -> dict:
    return {"id": oid, "name": oid.replace("_", " "), "position": [x, y, TABLE_TOP + height / 2],
            "geometry": {"type": "cylinder", "radius": radius, "height": height}}  # fmt: skip


def write_json(path: Path, data) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2))
    return path


@pytest.fixture
def tabletop() -> dict:
    """A table with two teas, juice and milk, and a soup can."""
    return {
        "objects": [
            table(),
            box("apple_tea", -0.25, 0.45),
            box("mint_tea", 0.05, 0.60),
            box("orange_juice", -0.10, 0.75, size=(0.07, 0.07, 0.20)),
            box("milk", 0.25, 0.75, size=(0.07, 0.07, 0.195)),
            cylinder("tomato_soup", 0.30, 0.40),
        ]
    }


@pytest.fixture
def scene_file(tmp_path: Path, tabletop: dict) -> Path:
    return write_json(tmp_path / "scene.json", tabletop)


@pytest.fixture
def mesh_file(tmp_path: Path) -> Path:
    """A small watertight mesh (a 6 cm cube made by trimesh) saved as OBJ."""
    import trimesh

    path = tmp_path / "meshes" / "cube.obj"
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=[0.06, 0.06, 0.06]).export(path)
    return path


def template_frames(sentences: list[str]) -> list:
    """Regexes that match whatever a sentence template can produce (any text in its slots)."""
    import re

    frames = []
    for sentence in sentences:
        pattern = re.escape(sentence)
        for slot in ("target", "rel", "refs"):
            pattern = pattern.replace(re.escape("{" + slot + "}"), ".+")
        frames.append(re.compile(pattern, re.IGNORECASE))
    return frames


def template_producing(templates, case) -> str | None:
    """The sentence template that produces ``case.command`` from its gold phrases, if any.

    Compared without case, punctuation and determiners, and with the templates' fillers allowed.
    """
    import re

    def norm(text: str) -> str:
        return re.sub(r"\s+", " ", re.sub(r"[.,!?:]", "", text.lower())).strip()

    det = r"(?:(?:the|a|my|that|this) )?"
    target = det + re.escape(case.phrases.TRG.lower())
    refs = r" (?:and )?".join(det + re.escape(r.lower()) for r in case.phrases.REF)
    # The command with each filler the templates may put around it taken off (cheaper than one regex with
    # every filler as an alternative: that made this check take half a minute).
    command = norm(case.command)
    cores = {command}
    for f in templates.fillers["before"]:
        if command.startswith(norm(f) + " "):
            cores.add(command[len(norm(f)) + 1 :])
    for core in list(cores):
        for f in templates.fillers["after"]:
            if core.endswith(" " + norm(f)):
                cores.add(core[: -len(norm(f)) - 1])
    for sentence in templates.sentences_for("all"):
        pattern = re.escape(norm(sentence))
        pattern = pattern.replace(re.escape("{target}"), target).replace(re.escape("{refs}"), refs)
        pattern = pattern.replace(re.escape("{rel}"), re.escape(case.phrases.REL.lower()))
        compiled = re.compile(pattern)
        if any(compiled.fullmatch(core) for core in cores):
            return sentence
    return None


class Cli:
    def __init__(self):
        self.runner = CliRunner()

    def __call__(self, *args: str, input: str | None = None):
        return self.runner.invoke(app, [str(a) for a in args], input=input, env={"COLUMNS": "140"})


@pytest.fixture
def cli() -> Cli:
    return Cli()


def pytest_terminal_summary(terminalreporter):
    """How many inputs the fuzz tests tried, per family (``make fuzz`` runs a larger campaign)."""
    from .fuzzing import summary

    line = summary()
    if line:
        terminalreporter.write_line(line)
