"""The demonstration loop of Sec. V-A: show an instruction, record the initial scene, then after-scenes.

Instructions are drawn as for NER training (Sec. IV-A) but among the objects present, and only for
relations that moving one object can create: the target carries nothing, and ``on_top`` needs a free
reference top the target fits on. The relation with the fewest samples so far comes next (ties drawn at
random), so a session fills every relation.

Recording is interruption-safe: every file is written atomically, and a demonstration is assembled in a
hidden ``.NNN_relation.partial`` folder that is renamed into place, with its ``demo.json``, once its first
after-scene exists. ``sceneman ingest`` never sees a half-recorded demonstration; a later session finishes
the rename of one that was complete when it was interrupted.

Several sessions may record into one folder at once: a session takes a lock on the folder (``flock``) to
claim the next number and to rename a demonstration into place, and holds a lock on its staging folder for
as long as it exists. A staging folder nobody holds was left by a session that died (``kill -9``).
"""

from __future__ import annotations

import random
import re
import shutil
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import folder_lock
from sceneman_cli.relation_catalog import RELATIONS
from sceneman_cli.scene.model import Scene

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}
RESTING_TOLERANCE = 0.01  # m: an object whose bottom is this close above another's top rests on it
FLUSH_FRAMES = 5  # frames a camera delivers from its buffer before the current one
MAX_DEVICE_INDEX = 199  # OpenCV reads 200 and more as a backend's code plus an index (200: V4L2 camera 0)
KEYS_HELP = "[b] record the initial scene  [a] record an after-scene  [n] next instruction  [q] quit"


@dataclass
class Frame:
    """One capture from a source: the scene, where it came from, and (for images) the photo."""

    scene: Scene
    label: str
    warnings: list[str] = field(default_factory=list)


class SourceExhausted(Exception):
    """A replayed folder has no image left."""


class ImageCapture:
    """Images to scenes through the marker catalog and the camera intrinsics.

    With ``preview``, every shot's detections are drawn to that PNG (keep an image viewer open on it).
    """

    def __init__(self, camera, catalog, base_dir: Path, preview: Path | None = None):
        self.camera, self.catalog, self.base_dir, self.preview = camera, catalog, base_dir, preview

    def frame(self, image: np.ndarray, label: str) -> Frame:
        from sceneman_cli.capture.detect import capture_scene

        result = capture_scene(image, self.camera, self.catalog, self.base_dir, label)
        if self.preview is not None:
            from sceneman_cli.capture.drawing import draw_capture, write_png

            write_png(draw_capture(image, self.camera, result, self.base_dir), self.preview)
        notes = list(result.warnings)
        if result.missing:
            notes.append(f"{label}: not visible: {', '.join(result.missing)}")
        return Frame(result.scene, label, notes)


def photo_paths(folder: Path) -> list[Path]:
    """The photos of a folder in name order (``shot_2`` before ``shot_10``)."""
    paths = sorted(
        (p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES),
        key=lambda p: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.name)],
    )
    if not paths:
        raise InputError(f"{folder}: no images ({', '.join(sorted(IMAGE_SUFFIXES))})")
    return paths


class FolderSource:
    """Replays a folder of photos in name order: every recording takes the next one."""

    def __init__(self, paths: list[Path], capture: ImageCapture):
        self.paths = paths  # see photo_paths
        self.capture = capture
        self.next = 0
        self._seen: tuple[int, Frame] | None = None  # the last photo captured, as peek and take share it

    def _frame(self) -> Frame:
        from sceneman_cli.capture.photos import load_image

        if self.next >= len(self.paths):
            raise SourceExhausted
        if self._seen is None or self._seen[0] != self.next:
            path = self.paths[self.next]
            self._seen = (self.next, self.capture.frame(load_image(path), str(path)))
        return self._seen[1]

    def peek(self) -> Frame:
        return self._frame()

    def skip(self) -> None:
        self.next += 1

    def take(self) -> Frame:
        try:
            return self._frame()
        finally:
            self.next += 1


class CameraSource:
    """A live camera (OpenCV device index): each recording grabs a fresh frame."""

    def __init__(self, device: int | str, capture: ImageCapture):
        from sceneman_cli.capture import opencv

        cv2 = opencv()
        self.video = cv2.VideoCapture(device)
        if not self.video.isOpened():
            raise InputError(f"--device {device}: cannot open the camera")
        self.video.set(cv2.CAP_PROP_FRAME_WIDTH, capture.camera.width)
        self.video.set(cv2.CAP_PROP_FRAME_HEIGHT, capture.camera.height)
        self.device, self.capture, self.count = device, capture, 0
        ok, image = self.video.read()
        if not ok:
            self.video.release()
            raise InputError(f"--device {device}: the camera delivered no frame")
        try:
            capture.camera.check_image(image.shape, f"--device {device}")
        except InputError:
            self.video.release()
            raise

    def take(self) -> Frame:
        for _ in range(FLUSH_FRAMES):
            self.video.grab()
        ok, image = self.video.read()
        if not ok:
            raise InputError(f"--device {self.device}: the camera delivered no frame")
        self.count += 1
        return self.capture.frame(image, f"camera {self.device} frame {self.count}")

    peek = take

    def close(self) -> None:
        self.video.release()


class SceneFileSource:
    """A scene JSON that an external perception system keeps rewriting: each recording reads it."""

    def __init__(self, path: Path):
        self.path = path

    def take(self) -> Frame:
        from sceneman_cli.scene import load_scene

        for attempt in range(3):  # a writer that does not write atomically may be mid-write
            try:
                return Frame(load_scene(self.path), str(self.path))
            except InputError:
                if attempt == 2:
                    raise
                time.sleep(0.2)
        raise AssertionError("unreachable")

    peek = take


@dataclass
class Instruction:
    relation: str
    target: str
    references: list[str]
    text: str


class InstructionPicker:
    """Draws the next instruction among the objects of a scene (seeded: ``random.Random(seed)``)."""

    def __init__(self, templates, seed: int, relations: list[str] | None = None):
        from sceneman_cli.language.generate import CommandGenerator

        self.generator = CommandGenerator(templates, "all", seed, objects=[])
        self.rng: random.Random = self.generator.rng
        self.relations = list(relations or RELATIONS)

    def pick(self, scene: Scene, counts: dict[str, int]) -> Instruction | None:
        from sceneman_cli.relations.tasks import makes_sense
        from sceneman_cli.scene.geometry import aabb_of

        movable = [o for o in scene.objects if o.movable]
        boxes = {o.id: aabb_of(scene, o) for o in movable}
        carrying = {
            o.id for o in movable if any(_rests_on(boxes[p.id], boxes[o.id]) for p in movable if p is not o)
        }
        targets = [o.id for o in movable if o.id not in carrying]  # moving it must not move anything else
        order = sorted(self.relations, key=lambda r: (counts.get(r, 0), self.rng.random()))
        for relation in order:
            spec = RELATIONS[relation]
            wanted = self.rng.choice([2, 3]) if relation == "among" else spec.min_references
            wanted = min(wanted, len(movable) - 1) if relation == "among" else wanted
            for _ in range(20):
                if not targets or len(movable) < wanted + 1 or wanted < spec.min_references:
                    break
                target = self.rng.choice(targets)
                others = [o.id for o in movable if o.id != target]
                references = self.rng.sample(others, wanted)
                if relation == "on_top" and references[0] in carrying:  # its top is taken
                    continue
                if not makes_sense(scene, relation, target, references):
                    continue
                names = {o.id: o.name for o in scene.objects}
                command = self.generator.command_for(relation, names[target], [names[r] for r in references])
                return Instruction(relation, target, references, command.text)
        return None


def _rests_on(upper, lower) -> bool:
    """Whether box ``upper`` stands on box ``lower`` (bottom at its top, footprints overlapping)."""
    touching = abs(upper.lower[2] - lower.upper[2]) < RESTING_TOLERANCE
    overlap = np.all(upper.lower[:2] < lower.upper[:2]) and np.all(lower.lower[:2] < upper.upper[:2])
    return bool(touching and overlap)


# ---------------------------------------------------------------------------------------------- writing


FOLDER = re.compile(r"^\.?(\d+)_([a-z_]+)(\.partial)?$")


def existing_counts(out: Path) -> dict[str, int]:
    """Samples (after-scenes) per relation already recorded under ``out``."""
    from sceneman_cli.collection.dataset import DemoSpec
    from sceneman_cli.fileio import parse_json, read_text

    counts: dict[str, int] = {}
    for folder in sorted(out.glob("[0-9]*_*/demo.json")):
        try:
            spec = DemoSpec.model_validate(parse_json(read_text(folder), str(folder)))
        except Exception:  # a broken folder is `demos check`'s to report; it adds no samples here
            continue
        counts[spec.relation] = counts.get(spec.relation, 0) + len(list(folder.parent.glob("after*.json")))
    return counts


def _hold(folder: Path, wait: bool = False) -> int | None:
    """An open descriptor of ``folder`` with its exclusive lock taken, or None if a session holds it
    (``wait``: wait for the lock instead, e.g. while `demos check` looks at a new staging folder)."""
    import fcntl
    import os

    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def held_by_a_session(staging: Path) -> bool:
    """Whether a running ``sceneman collect`` is recording into this staging folder."""
    import os

    fd = _hold(staging)
    if fd is None:
        return True
    os.close(fd)
    return False


def _highest_number(out: Path) -> int:
    return max((int(m[1]) for p in out.iterdir() if (m := FOLDER.match(p.name))), default=0)


class DemoWriter:
    """Writes demonstration folders ``NNN_relation/`` under ``out`` (see the module docstring).

    ``recovered``: complete demonstrations of interrupted sessions, renamed into place; ``abandoned``:
    staging folders of interrupted sessions that have no after-scene (left for the user to delete).
    """

    def __init__(self, out: Path):
        if out.exists() and not out.is_dir():
            raise InputError(f"{out}: exists and is not a folder")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{out}: cannot create the folder ({exc.strerror or exc})") from None
        self.out = out
        self.staging: Path | None = None
        self.final: Path | None = None
        self._held: int | None = None  # the staging folder's locked descriptor
        self.afters = 0
        self.instruction: Instruction | None = None
        with folder_lock(out):
            self.recovered, self.abandoned = self._finish_interrupted()
            self.number = _highest_number(out)

    def _finish_interrupted(self) -> tuple[list[Path], list[Path]]:
        import os

        done, abandoned = [], []
        for partial in sorted(self.out.glob(".*.partial")):
            match = FOLDER.match(partial.name)
            if not match or not partial.is_dir():
                continue
            fd = _hold(partial)
            if fd is None:  # a running session's
                continue
            try:
                if (partial / "demo.json").exists():
                    final = self._free_name(int(match[1]), match[2])
                    partial.rename(final)
                    done.append(final)
                else:
                    abandoned.append(partial)
            finally:
                os.close(fd)
        return done, abandoned

    def _free_name(self, number: int, relation: str) -> Path:
        """``NNN_relation`` if no folder has that number, else the next free number (under the lock)."""
        taken = {int(m[1]) for p in self.out.iterdir() if (m := FOLDER.match(p.name)) and p.name[0] != "."}
        if number in taken:
            number = _highest_number(self.out) + 1
        return self.out / f"{number:03d}_{relation}"

    def start(self, instruction: Instruction, before: Frame) -> Path:
        from sceneman_cli.capture.scenes import scene_text
        from sceneman_cli.fileio import write_atomic

        with folder_lock(self.out):
            number = _highest_number(self.out) + 1
            while True:  # under the lock nobody else claims a number; a session without it might
                staging = self.out / f".{number:03d}_{instruction.relation}.partial"
                try:
                    staging.mkdir()
                    break
                except FileExistsError:
                    number += 1
            self._held = _hold(staging, wait=True)
        self.number = number
        self.staging, self.final = staging, self.out / f"{number:03d}_{instruction.relation}"
        write_atomic(self.staging / "before.json", scene_text(before.scene, self.final))
        self.afters, self.instruction = 0, instruction
        return self.final

    def add_after(self, after: Frame) -> Path:
        from sceneman_cli.capture.scenes import scene_text
        from sceneman_cli.fileio import pretty_json, write_atomic

        assert self.final is not None and self.instruction is not None
        self.afters += 1
        path = f"after_{self.afters}.json"
        if self.afters == 1:
            write_atomic(self.staging / path, scene_text(after.scene, self.final))
            task = self.instruction
            spec = {
                "relation": task.relation,
                "target": task.target,
                "references": task.references,
                "instruction": task.text,
            }
            write_atomic(self.staging / "demo.json", pretty_json(spec))
            with folder_lock(self.out):
                if self.final.exists():  # only a session without the lock could have taken it
                    self.final = self._free_name(self.number, task.relation)
                self.staging.rename(self.final)  # the whole demonstration appears at once
            self._release()
            self.staging = None
        else:
            write_atomic(self.final / path, scene_text(after.scene, self.final))
        return self.final / path

    def _release(self) -> None:
        import os

        if self._held is not None:
            os.close(self._held)
            self._held = None

    def finish(self) -> bool:
        """Close the current demonstration; an initial scene without after-scenes is discarded."""
        discarded = self.staging is not None
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
        self._release()
        self.staging = self.final = self.instruction = None
        self.afters = 0
        return discarded


# ------------------------------------------------------------------------------------------------- loop


@dataclass
class SessionReport:
    demonstrations: int = 0
    samples: int = 0
    folders: list[Path] = field(default_factory=list)
    idle_keys: list[str] = field(default_factory=list)  # pressed while no instruction could be shown


def reconcile(before: Scene, after: Frame, target: str) -> tuple[Scene | None, list[str]]:
    """The after-scene with the objects of the initial scene; None if the target is not in it.

    Objects not seen afterwards (hidden by the demonstrator's hand) keep their initial pose; objects new
    in the after-scene are dropped: a demonstration compares the same objects.
    """
    notes = []
    ids = set(after.scene.ids())
    if target not in ids:
        return None, [f"{after.label}: the target {target!r} is not in the after-scene; not recorded"]
    objects = []
    for obj in before.objects:
        if obj.id in ids:
            objects.append(after.scene.get(obj.id))
        else:
            objects.append(obj)
            notes.append(f"{after.label}: {obj.id} not seen; kept at its initial pose")
    extra = sorted(ids - set(before.ids()))
    if extra:
        notes.append(f"{after.label}: {', '.join(extra)} not in the initial scene; left out")
    return Scene(objects=objects).with_base_dir(after.scene.base_dir), notes


def run_session(
    source,
    writer: DemoWriter,
    picker: InstructionPicker,
    keys: Iterator[str],
    say: Callable[[str, str], None],
) -> SessionReport:
    """Drive the loop from ``keys``; ``say(kind, text)`` shows messages (kinds: instruction, info, warn)."""
    from sceneman_cli.collection.dataset import MIN_TARGET_MOTION

    report = SessionReport()
    counts = existing_counts(writer.out)
    instruction: Instruction | None = None
    before: Frame | None = None

    def capture(kind: str) -> Frame | None:
        try:
            frame = source.take()
        except InputError as exc:
            for problem in exc.problems:
                say("warn", f"{problem}; {kind} not recorded")
            return None
        for note in frame.warnings:
            say("warn", note)
        return frame

    def close() -> None:
        nonlocal instruction, before
        if writer.finish():
            say("warn", "no after-scene was recorded: the initial scene is discarded")
        instruction, before = None, None

    try:
        while True:
            if instruction is None:
                try:
                    frame = source.peek()
                except InputError as exc:
                    retry = (
                        "press a key for the next image"
                        if hasattr(source, "skip")
                        else "press a key to retry"
                    )
                    say("warn", f"{exc.problems[0]}; {retry}, [q] to quit")
                    frame = None
                    key = next(keys, "q")
                    if key == "q":
                        break
                    report.idle_keys.append(key)
                    if hasattr(source, "skip"):
                        source.skip()
                    continue
                if frame is not None:
                    instruction = picker.pick(frame.scene, counts)
                    if instruction is None:
                        say(
                            "warn",
                            "no instruction fits the objects in view (need at least two movable, "
                            "free objects); rearrange them and press a key",
                        )
                    else:
                        say("instruction", instruction.text)
            key = next(keys, "q")
            if key == "q":
                break
            if instruction is None:
                report.idle_keys.append(key)
                continue
            if key == "b":
                if writer.afters:
                    say("warn", "this initial scene already has after-scenes: [a] for another, [n] for next")
                    continue
                frame = capture("initial scene")
                if frame is None:
                    continue
                missing = [
                    o for o in [instruction.target, *instruction.references] if o not in frame.scene.ids()
                ]
                if missing:
                    say(
                        "warn", f"{frame.label}: {', '.join(missing)} not in view; initial scene not recorded"
                    )
                    continue
                writer.finish()
                folder = writer.start(instruction, frame)
                before = frame
                say("info", f"initial scene recorded ({folder.name}); now follow the instruction, then [a]")
            elif key == "a":
                if before is None:
                    say("warn", "record the initial scene first: [b]")
                    continue
                frame = capture("after-scene")
                if frame is None:
                    continue
                scene, notes = reconcile(before.scene, frame, instruction.target)
                for note in notes:
                    say("warn", note)
                if scene is None:
                    continue
                moved = np.linalg.norm(
                    np.subtract(
                        scene.get(instruction.target).position, before.scene.get(instruction.target).position
                    )
                )
                if moved < MIN_TARGET_MOTION:
                    say("warn", f"{frame.label}: {instruction.target} did not move; after-scene not recorded")
                    continue
                path = writer.add_after(Frame(scene, frame.label))
                counts[instruction.relation] = counts.get(instruction.relation, 0) + 1
                report.samples += 1
                if writer.afters == 1:
                    report.demonstrations += 1
                    report.folders.append(writer.final)
                say("info", f"after-scene recorded ({path.parent.name}/{path.name}); [a] another, [n] next")
            elif key in ("n", "s"):
                close()
            elif key in ("h", "?"):
                say("info", KEYS_HELP)
            else:
                say("warn", f"unknown key {key!r}; {KEYS_HELP}")
    except SourceExhausted:
        say("info", "no more images in the folder")
    finally:
        close()
    return report


def key_stream(stream) -> Iterator[str]:
    """Keys from a terminal (one key press each, no Enter) or from lines of a pipe (first letter)."""
    if stream.isatty():
        import termios
        import tty

        fd = stream.fileno()
        saved = termios.tcgetattr(fd)
        try:
            tty.setcbreak(fd)  # Ctrl-C still interrupts
            while True:
                char = stream.read(1)
                if not char:
                    return
                if not char.isspace():
                    yield char.lower()
        finally:
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)
    for line in stream:
        stripped = line.strip().lower()
        if stripped and not stripped.startswith("#"):
            yield stripped[0]
