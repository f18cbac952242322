"""A simulated human demonstrator: performs each relation on the shipped scenes and records the result.

The paper's recordings are not public, so the demonstrations are simulated. The person it models does not
place objects exactly: they think in gaps that grow with both objects' sizes, aim roughly, say "far" of
whatever free table there is, sometimes read a relation loosely, and are recorded by a camera with a few
millimetres of pose noise. Every proposal goes through the same settle/collision/stability checks as
``place`` (never knocking anything over, always resting on a surface); one that fails them is redrawn.

Policies (angles about +z from +x = the agent's right; phi0 and r0 are the target's initial azimuth and
horizontal distance from the references' bottom centroid; "touching distance" is the centre distance at
which the two boxes touch along the direction; LN(0, s) is a log-normal factor with median 1):

* left / right / in_front / behind: direction 180 / 0 / -90 / 90 deg + N(0, 12 deg) (within 25 deg); one
  in ten is read loosely (25-40 deg to either side, "left, a bit in front"); gap between the boxes
  = 1 cm + 0.3 x touching distance x LN(0, 0.35), at most 15 cm: a big dish is set further from a fork
  than a tea box from another;
* on_top: centre over the reference's top + N(0, 10 % of its half size); resting on the top;
* close_to: any direction; gap = 0.5 cm + 0.12 x touching distance x LN(0, 0.35), at most 6 cm;
* far_from: the direction with the most free table of twelve tried (+ N(0, 15 deg)), and 60-95 % of the
  free table that way (at least 35 cm from the reference): "far" is a share of the table, not a multiple
  of the reference's size;
* between: along the line of the two references at a share N(0.5, 0.06) of the way, N(0, 1.5 cm) across;
* among (2-3 references): the references' centroid + N(0, 20 % of their spread) per axis;
* closer_to: r = r0 * U(0.45, 0.75), phi = phi0 + N(0, 15 deg);
* further_from: r = r0 * U(1.3, 1.8), phi = phi0 + N(0, 15 deg);
* other_side: r = r0 * N(1, 0.12), phi = phi0 + 180 deg + N(0, 12 deg);
* recording: the settled position + N(0, 2 mm) horizontally and N(0, 4 mm) vertically (pose estimation
  of a camera, like the paper's stereo recordings, which gave on_top mu_h = 0.939, not 1).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import pretty_json, write_atomic
from sceneman_cli.placement.feasibility import FeasibilityChecker, Verdict
from sceneman_cli.relation_catalog import FAR_DISTANCE, RELATIONS, paper_counts
from sceneman_cli.relations.tasks import Task, eligible_task
from sceneman_cli.scene.geometry import AABB, aabb_of, reference_aabb
from sceneman_cli.scene.model import Scene

MARKER = ".sceneman-demos"  # marks a folder this command made and may replace
PROPOSALS_PER_SCENE = 200
TASK_ATTEMPTS = 5000  # drawn tasks per relation before the scenes are declared unfit for it
LOOSE_SHARE = 0.1  # directional demonstrations read loosely ("left, a bit in front")
RECORDING_NOISE_XY, RECORDING_NOISE_Z = 0.002, 0.004  # camera pose noise (m, one standard deviation)


def _extent_along(box: AABB, direction: np.ndarray) -> float:
    """Distance from the box centre to its boundary along a horizontal unit direction."""
    half = box.size[:2] / 2
    with np.errstate(divide="ignore"):
        return float(np.min(np.where(np.abs(direction) > 1e-9, half / np.abs(direction), np.inf)))


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])


def _support_box(scene: Scene, level: float) -> AABB | None:
    """The furniture whose top is at ``level`` (the table the references stand on)."""
    boxes = [aabb_of(scene, o) for o in scene.objects if not o.movable]
    boxes = [b for b in boxes if abs(b.upper[2] - level) < 0.01]
    return max(boxes, key=lambda b: float(np.prod(b.size[:2])), default=None)


def _free_distance(table: AABB, start: np.ndarray, direction: np.ndarray, margin: float) -> float:
    """How far one can go from ``start`` along ``direction`` and stay ``margin`` inside the table."""
    lower, upper = table.lower[:2] + margin, table.upper[:2] - margin
    with np.errstate(divide="ignore", invalid="ignore"):
        steps = np.where(direction > 1e-9, (upper - start) / direction, np.inf)
        steps = np.minimum(steps, np.where(direction < -1e-9, (lower - start) / direction, np.inf))
    return float(max(np.min(steps), 0.0))


class Demonstrator:
    """Proposes target positions for a task on a scene, as a person would (see the module docstring)."""

    def __init__(self, rng: np.random.Generator, recording_noise: bool = True):
        self.rng = rng
        self.recording_noise = recording_noise

    def _gap(
        self, refs: AABB, target_box: AABB, direction: np.ndarray, base: float, share: float, cap: float
    ):
        touching = _extent_along(refs, direction) + _extent_along(target_box, direction)
        gap = min(base + share * touching * self.rng.lognormal(0.0, 0.35), cap)
        return touching + gap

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
        aim = RELATIONS[relation].direction
        if aim is not None:
            # aim errors are bounded: a proposal that fails the checks is redrawn, and an unbounded error
            # would let a crowded side select the tail ("left" 70 degrees off)
            angle = aim + np.deg2rad(np.clip(rng.normal(0, 12), -25, 25))
            if rng.random() < LOOSE_SHARE:
                angle = aim + rng.choice([-1, 1]) * np.deg2rad(rng.uniform(25, 40))
            direction = _unit(angle)
            distance = self._gap(refs, target_box, direction, 0.01, 0.3, 0.15)
            return np.array([*(centre + distance * direction), table_top])
        if relation == "on_top":
            xy = centre + rng.normal(0, 0.1, 2) * refs.size[:2] / 2
            return np.array([*xy, refs.upper[2]])
        if relation == "close_to":
            direction = _unit(rng.uniform(-np.pi, np.pi))
            distance = self._gap(refs, target_box, direction, 0.005, 0.12, 0.06)
            return np.array([*(centre + distance * direction), table_top])
        if relation == "far_from":
            table = _support_box(scene, table_top)
            margin = float(max(target_box.size[:2])) / 2 + 0.02
            angles = rng.uniform(-np.pi, np.pi) + np.linspace(0, 2 * np.pi, 12, endpoint=False)
            free = [_free_distance(table, centre, _unit(a), margin) if table else 0.6 for a in angles]
            angle = angles[int(np.argmax(free))] + rng.normal(0, np.deg2rad(15))
            room = _free_distance(table, centre, _unit(angle), margin) if table else 0.6
            distance = max(FAR_DISTANCE, rng.uniform(0.6, 0.95) * room)
            return np.array([*(centre + distance * _unit(angle)), table_top])
        if relation == "between":
            a, b = (aabb_of(scene, scene.get(r)).bottom_centroid[:2] for r in task.references)
            along = (b - a) / np.linalg.norm(b - a)
            across = np.array([-along[1], along[0]])
            xy = a + rng.normal(0.5, 0.06) * (b - a) + rng.normal(0, 0.015) * across
            return np.array([*xy, table_top])
        if relation == "among":
            centres = np.array([aabb_of(scene, scene.get(r)).bottom_centroid[:2] for r in task.references])
            middle = centres.mean(axis=0)
            spread = float(np.max(np.linalg.norm(centres - middle, axis=1)))
            return np.array([*(middle + rng.normal(0, 0.2 * spread, 2)), table_top])
        if relation == "closer_to":
            r, phi = r0 * rng.uniform(0.45, 0.75), phi0 + rng.normal(0, np.deg2rad(15))
        elif relation == "further_from":
            r, phi = r0 * rng.uniform(1.3, 1.8), phi0 + rng.normal(0, np.deg2rad(15))
        elif relation == "other_side":
            r, phi = r0 * rng.normal(1.0, 0.12), phi0 + np.pi + rng.normal(0, np.deg2rad(12))
        else:
            raise ValueError(f"no demonstrator policy for {relation!r}")
        return np.array([*(centre + r * _unit(phi)), table_top])

    def recorded(self, position: np.ndarray) -> np.ndarray:
        """The position as the camera records it (exact without ``recording_noise``)."""
        if not self.recording_noise:
            return np.asarray(position, dtype=float)
        noise = self.rng.normal(0, [RECORDING_NOISE_XY, RECORDING_NOISE_XY, RECORDING_NOISE_Z])
        return np.asarray(position, dtype=float) + noise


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
            return demonstrator.recorded(settled[0])
    return None


def simulate(
    scenes: list[tuple[str, Scene]],
    out: Path,
    seed: int,
    counts: dict[str, int] | None = None,
    on_demo: Callable[[], None] | None = None,
    recording_noise: bool = True,
) -> list[Path]:
    """Record simulated demonstrations as folders under ``out`` (replaced atomically); returns them."""
    if not scenes:
        raise InputError("no scenes to demonstrate on")
    counts = dict(paper_counts() if counts is None else counts)
    if out.exists() and not (out / MARKER).exists() and any(out.iterdir()):
        raise InputError(f"{out}: exists and was not made by simulate-demos; refusing to replace it")
    staging = out.parent / f".{out.name}.staging"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    (staging / MARKER).write_text(
        "made by `sceneman simulate-demos`; the whole folder is replaced on rerun\n"
    )
    try:
        folders = _record(scenes, staging, out, seed, counts, on_demo, recording_noise)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if out.exists():
        shutil.rmtree(out)
    staging.rename(out)
    return folders


def _record(
    scenes, staging: Path, out: Path, seed: int, counts: dict[str, int], on_demo, recording_noise: bool
) -> list[Path]:
    from sceneman_cli.errors import JobFailed

    rng = np.random.default_rng(seed)
    demonstrator = Demonstrator(rng, recording_noise)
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
            task = eligible_task(scene, relation, count, rng)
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
