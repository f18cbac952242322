"""Checks of a collection of demonstration folders, as `sceneman demos check` reports them.

Every before/after pair goes through the same checks as ``ingest`` (objects present in both scenes, the
target moved, reference counts, a movable target), so a collection that passes here ingests cleanly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from sceneman_cli.errors import InputError


@dataclass
class CollectionReport:
    folders: int = 0
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    samples: dict[str, int] = field(default_factory=dict)  # relation -> valid after-scenes
    demonstrations: dict[str, int] = field(default_factory=dict)  # relation -> folders


def check_collection(root: Path) -> CollectionReport:
    from sceneman_cli.collection.dataset import demonstration_from_scenes, read_demo_folder
    from sceneman_cli.scene import load_scene

    if not root.is_dir():
        raise InputError(f"{root}: not a folder of demonstrations")
    report = CollectionReport()
    single = (root / "demo.json").exists()
    candidates = [root] if single else sorted(p for p in root.iterdir() if p.is_dir())
    for folder in candidates:
        if folder.name.endswith(".partial"):
            report.warnings.append(_staging_note(folder))
            continue
        if folder.name.startswith("."):
            continue
        scenes = list(folder.glob("*.json"))
        if not (folder / "demo.json").exists():
            if scenes:
                report.problems.append(f"{folder}: missing demo.json (relation, target, references)")
            continue
        report.folders += 1
        try:
            spec, before_path, afters = read_demo_folder(folder)
            before = load_scene(before_path)
        except InputError as exc:
            report.problems.extend(_naming(folder, exc.problems))
            continue
        strays = sorted(
            p.name
            for p in scenes
            if p.name not in ("demo.json", "before.json") and not p.name.startswith("after")
        )
        if strays:
            report.warnings.append(
                f"{folder}: files that are neither scenes nor demo.json: {', '.join(strays)}"
            )
        valid = 0
        for after_path in afters:
            try:
                after = load_scene(after_path)
                _, notes = demonstration_from_scenes(
                    before,
                    after,
                    spec.relation,
                    spec.target,
                    list(spec.references),
                    (str(before_path), str(after_path)),
                    folder,
                )
            except InputError as exc:
                report.problems.extend(_naming(folder, exc.problems))
                continue
            report.warnings.extend(notes)
            valid += 1
        if valid:
            report.samples[spec.relation] = report.samples.get(spec.relation, 0) + valid
            report.demonstrations[spec.relation] = report.demonstrations.get(spec.relation, 0) + 1
    report.problems = list(dict.fromkeys(report.problems))  # a folder-wide problem, once per folder
    if report.folders == 0 and not report.problems:
        report.problems.append(f"{root}: no demonstration folders (NNN_relation/ with demo.json)")
    return report


def _naming(folder: Path, problems: tuple[str, ...] | list[str]) -> list[str]:
    """Problems that say which demonstration folder they are about."""
    return [p if str(folder) in p else f"{folder}: {p}" for p in problems]


def _staging_note(folder: Path) -> str:
    """What a hidden ``.NNN_relation.partial`` staging folder of `sceneman collect` is."""
    from sceneman_cli.collection.recording import held_by_a_session

    if held_by_a_session(folder):
        return f"{folder}: being recorded by a running `sceneman collect` (not counted yet)"
    if (folder / "demo.json").exists():
        return (
            f"{folder}: an interrupted recording, complete; the next `sceneman collect` into this folder "
            "puts it in place"
        )
    return (
        f"{folder}: an interrupted recording with no after-scene (an initial scene only); not a "
        "demonstration: delete it"
    )
