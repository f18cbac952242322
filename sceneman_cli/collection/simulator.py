"""A simulated human demonstrator: performs each relation on the shipped scenes and records the result.

The paper's recordings are not public, so the demonstrations are simulated. The policy of each relation
mimics what a person does when told e.g. "put the apple tea left of the mint tea": it thinks in metric
gaps and rough directions, varies them from one demonstration to the next, never knocks anything over and
always sets the object down on a surface. Every proposal goes through the same settle/collision/stability
checks as ``place``; a proposal that fails them is discarded and redrawn.

Policies (angles about +z from +x = the agent's right; phi0 and r0 are the target's initial azimuth and
horizontal distance from the references' bottom centroid):

* left / right / in_front / behind: direction 180 / 0 / -90 / 90 deg + N(0, 10 deg); the gap between the
  two bounding boxes along that direction ~ N(6 cm, 2 cm), clipped to [1.5, 15] cm; on the table.
* on_top: centre over the reference's top + N(0, 10 % of its half size); resting on the top.
* close_to: any direction; gap ~ N(2.5 cm, 1 cm), clipped to [0.8, 5] cm.
* far_from: any direction; 35-60 cm from the reference.
* between: the midpoint of the two references + N(0, 1 cm) along and N(0, 1.5 cm) across their line.
* among (2-3 references): the centroid of the references' centres + N(0, 2 cm) per axis.
* closer_to: r = r0 * U(0.45, 0.75), phi = phi0 + N(0, 15 deg).
* further_from: r = r0 * U(1.3, 1.8), phi = phi0 + N(0, 15 deg).
* other_side: r = r0 * N(1, 0.12), phi = phi0 + 180 deg + N(0, 12 deg).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import pretty_json, write_atomic
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.relations.catalog import RELATIONS
from sceneman_cli.scene.geometry import AABB, aabb_of, reference_aabb
from sceneman_cli.scene.model import Scene

# The paper's sample counts (Table I).
PAPER_COUNTS = {
    "left": 9, "right": 10, "in_front": 9, "behind": 9, "on_top": 13, "close_to": 3, "far_from": 6,
    "between": 10, "among": 8, "closer_to": 19, "further_from": 10, "other_side": 15,
}  # fmt: skip
MARKER = ".sceneman-demos"  # marks a folder this command made and may replace
PROPOSALS_PER_SCENE = 200
TASK_ATTEMPTS = 5000  # drawn tasks per relation before the scenes are declared unfit for it
DIRECTIONS = {"left": np.pi, "right": 0.0, "in_front": -np.pi / 2, "behind": np.pi / 2}
ON_TOP_MAX_FOOTPRINT = 0.8  # target footprint must be smaller than this share of the reference top


@dataclass
class Task:
    relation: str
    target: str
    references: list[str]


def _extent_along(box: AABB, direction: np.ndarray) -> float:
    """Distance from the box centre to its boundary along a horizontal unit direction."""
    half = box.size[:2] / 2
    with np.errstate(divide="ignore"):
        return float(np.min(np.where(np.abs(direction) > 1e-9, half / np.abs(direction), np.inf)))


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])


class Demonstrator:
    """Proposes target positions for a task on a scene, as a person would (see the module docstring)."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def propose(self, scene: Scene, task: Task) -> np.ndarray:
        """An xy position for the target's bottom centroid and the height of the surface it goes on."""
        rng = self.rng
        refs = reference_aabb(scene, task.references)
        target_box = aabb_of(scene, scene.get(task.target))
        centre = refs.bottom_centroid[:2]
        table_top = min(aabb_of(scene, scene.get(r)).lower[2] for r in task.references)
        start = target_box.bottom_centroid[:2]
        r0, phi0 = np.linalg.norm(start - centre), np.arctan2(*(start - centre)[::-1])
        relation = task.relation
        if relation in DIRECTIONS:
            direction = _unit(DIRECTIONS[relation] + rng.normal(0, np.deg2rad(10)))
            gap = np.clip(rng.normal(0.06, 0.02), 0.015, 0.15)
            distance = _extent_along(refs, direction) + _extent_along(target_box, direction) + gap
            return np.array([*(centre + distance * direction), table_top])
        if relation == "on_top":
            xy = centre + rng.normal(0, 0.1, 2) * refs.size[:2] / 2
            return np.array([*xy, refs.upper[2]])
        if relation == "close_to":
            direction = _unit(rng.uniform(-np.pi, np.pi))
            gap = np.clip(rng.normal(0.025, 0.01), 0.008, 0.05)
            distance = _extent_along(refs, direction) + _extent_along(target_box, direction) + gap
            return np.array([*(centre + distance * direction), table_top])
        if relation == "far_from":
            return np.array(
                [*(centre + rng.uniform(0.35, 0.6) * _unit(rng.uniform(-np.pi, np.pi))), table_top]
            )
        if relation == "between":
            a, b = (aabb_of(scene, scene.get(r)).bottom_centroid[:2] for r in task.references)
            along = (b - a) / np.linalg.norm(b - a)
            across = np.array([-along[1], along[0]])
            xy = (a + b) / 2 + rng.normal(0, 0.01) * along + rng.normal(0, 0.015) * across
            return np.array([*xy, table_top])
        if relation == "among":
            centres = [aabb_of(scene, scene.get(r)).bottom_centroid[:2] for r in task.references]
            return np.array([*(np.mean(centres, axis=0) + rng.normal(0, 0.02, 2)), table_top])
        if relation == "closer_to":
            r, phi = r0 * rng.uniform(0.45, 0.75), phi0 + rng.normal(0, np.deg2rad(15))
        elif relation == "further_from":
            r, phi = r0 * rng.uniform(1.3, 1.8), phi0 + rng.normal(0, np.deg2rad(15))
        elif relation == "other_side":
            r, phi = r0 * rng.normal(1.0, 0.12), phi0 + np.pi + rng.normal(0, np.deg2rad(12))
        else:
            raise ValueError(f"no demonstrator policy for {relation!r}")
        return np.array([*(centre + r * _unit(phi)), table_top])


def _eligible_task(scene: Scene, relation: str, count: int, rng: np.random.Generator) -> Task | None:
    """A random target and ``count`` references that make sense for the relation (or None)."""
    movable = [o.id for o in scene.objects if o.movable]
    if len(movable) < count + 1:
        return None
    chosen = [str(x) for x in rng.choice(movable, size=count + 1, replace=False)]
    target, references = chosen[0], chosen[1:]
    if relation == "among":  # people say "among" of a group: the first reference and its nearest neighbours
        anchor = aabb_of(scene, scene.get(references[0])).bottom_centroid[:2]
        others = sorted(
            (o for o in movable if o not in (target, references[0])),
            key=lambda oid: np.linalg.norm(aabb_of(scene, scene.get(oid)).bottom_centroid[:2] - anchor),
        )
        references = [references[0], *others[: count - 1]]
    target_box = aabb_of(scene, scene.get(target))
    refs = reference_aabb(scene, references)
    distance = np.linalg.norm(target_box.bottom_centroid[:2] - refs.bottom_centroid[:2])
    if relation == "on_top":
        ref = scene.get(references[0])
        flat = ref.geometry.type in ("box", "cylinder")
        fits = np.all(target_box.size[:2] <= ON_TOP_MAX_FOOTPRINT * refs.size[:2] * 1.6)
        tall_enough = target_box.size[2] <= 0.2
        if not (flat and fits and tall_enough):
            return None
    if relation == "between":
        a, b = (aabb_of(scene, scene.get(r)) for r in references)
        span = np.linalg.norm(a.bottom_centroid[:2] - b.bottom_centroid[:2])
        needed = (max(a.size[:2]) + max(b.size[:2])) / 2 + max(target_box.size[:2]) + 0.03
        if span < needed or span > 0.5:
            return None
    if relation in ("closer_to", "further_from", "other_side") and not 0.15 <= distance <= 0.45:
        return None
    if relation == "among" and max(refs.size[:2]) > 0.45:
        return None
    return Task(relation, target, references)


def demonstrate(
    scene: Scene, task: Task, demonstrator: Demonstrator, checker: FeasibilityChecker
) -> np.ndarray | None:
    """One feasible demonstrated target position (object position), or None if none is found."""
    target = scene.get(task.target)
    box = aabb_of(scene, target)
    offset = box.bottom_centroid - np.asarray(target.position)
    for _ in range(PROPOSALS_PER_SCENE):
        x, y, surface = demonstrator.propose(scene, task)
        position = np.array([x, y, surface]) - offset
        verdicts, settled = checker.check(position[None, :])
        if verdicts[0] is Verdict.FEASIBLE and np.linalg.norm(settled[0] - target.position) > 0.01:
            return settled[0]
    return None


def simulate(
    scenes: list[tuple[str, Scene]],
    out: Path,
    seed: int,
    counts: dict[str, int] | None = None,
    on_demo: Callable[[], None] | None = None,
) -> list[Path]:
    """Record simulated demonstrations as folders under ``out`` (replaced atomically); returns them."""
    if not scenes:
        raise InputError("no scenes to demonstrate on")
    counts = dict(PAPER_COUNTS if counts is None else counts)
    if out.exists() and not (out / MARKER).exists() and any(out.iterdir()):
        raise InputError(f"{out}: exists and was not made by simulate-demos; refusing to replace it")
    staging = out.parent / f".{out.name}.staging"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    (staging / MARKER).write_text(
        "made by `sceneman simulate-demos`; the whole folder is replaced on rerun\n"
    )
    try:
        folders = _record(scenes, staging, out, seed, counts, on_demo)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if out.exists():
        shutil.rmtree(out)
    staging.rename(out)
    return folders


def _record(scenes, staging: Path, out: Path, seed: int, counts: dict[str, int], on_demo) -> list[Path]:
    from sceneman_cli.errors import JobFailed

    rng = np.random.default_rng(seed)
    demonstrator = Demonstrator(rng)
    folders, number = [], 0
    for relation, wanted in counts.items():
        done, attempts = 0, 0
        while done < wanted:
            attempts += 1
            if attempts > TASK_ATTEMPTS:
                raise JobFailed(
                    f"could not demonstrate {relation!r} on these scenes ({done} of {wanted} after "
                    f"{TASK_ATTEMPTS} attempts): no suitable target and references"
                )
            name, scene = scenes[int(rng.integers(len(scenes)))]
            # "among" alternates between two and three references, as in the paper's Table I
            count = 2 + len(folders) % 2 if relation == "among" else RELATIONS[relation].min_references
            task = _eligible_task(scene, relation, count, rng)
            if task is None:
                continue
            checker = FeasibilityChecker(scene, task.target)
            afters = []
            for _ in range(min(int(rng.integers(1, 4)), wanted - done)):
                position = demonstrate(scene, task, demonstrator, checker)
                if position is not None:
                    afters.append(position)
            if not afters:
                continue
            number += 1
            folder = staging / f"{number:03d}_{relation}"
            _write_demo(folder, scene, task, afters)
            folders.append(out / folder.name)
            done += len(afters)
            if on_demo:
                for _ in afters:
                    on_demo()
    return folders


def _write_demo(folder: Path, scene: Scene, task: Task, afters: list[np.ndarray]) -> None:
    # The staging folder is a sibling of the final one: mesh paths relative to it stay valid after the move.
    folder.mkdir(parents=True)
    before = scene.moved(task.target, scene.get(task.target).position, base_dir=folder)
    write_atomic(folder / "before.json", pretty_json(before.model_dump(mode="json")))
    for k, position in enumerate(afters, start=1):
        after = scene.moved(task.target, np.round(position, 6), base_dir=folder)
        write_atomic(folder / f"after_{k}.json", pretty_json(after.model_dump(mode="json")))
    spec = {"relation": task.relation, "target": task.target, "references": task.references}
    write_atomic(folder / "demo.json", pretty_json(spec))
