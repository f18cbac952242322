"""Reading KTH-3D-TOTAL desk annotations (``scenario/allObjects/object`` XML) into the scene format.

Frame: origin at the table's front-left corner, +x along the front edge, +y into the table, +z up (metres):
the scene format's agent-aligned frame with the viewer standing at the front edge. A pose is the box's
front-left-bottom *corner* and ``yaw`` (radians) turns the box about +z; the box spans +length along its
rotated x, +width along its rotated y and +height up, so the centre is corner + R(yaw) (l/2, w/2, h/2).

Corrupt boxes (a non-finite or non-positive size, a size over ``MAX_OBJECT_SIZE`` such as the uninitialised
4.6e35 floats, or a pose off the desk by more than ``MAX_OFFSET``) are skipped with a warning naming the file,
object, field and value; a desk file with no valid object left is skipped with a warning too.

The XML is parsed by ``defusedxml``: a desk file has no business declaring entities or naming external
resources, and one that does (an entity bomb, a reference to ``/etc/passwd``) is refused.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import ParseError, fromstring

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import MAX_SCENE_BYTES, read_bytes, regular_file

MAX_DESK_FILES = 10_000  # the whole KTH-3D-TOTAL dataset is about 400
MAX_OBJECT_SIZE = 3.0  # metres: nothing on a desk is larger
MAX_OFFSET = 3.0  # metres beyond the table's edges
_FILE_NAME = re.compile(r"^(?P<person>[A-Za-z]+)_Table_(?P<date>\d{6})_(?P<tod>Mor|Aft|Eve)[_-]seg\.xml$")
_TIME_OF_DAY = {"Mor": "morning", "Aft": "afternoon", "Eve": "evening"}

if TYPE_CHECKING:
    from xml.etree.ElementTree import Element


def normalise_class(name: str) -> str:
    """``Monitor_1`` -> Monitor, ``mouse1`` -> Mouse, ``ball`` -> Ball: drop instance numbers, capitalise."""
    base = re.sub(r"[_\s-]*\d+$", "", name.strip())
    return base[:1].upper() + base[1:] if base else name.strip()


def _number(element: Element, path: str, where: str) -> float:
    text = element.findtext(path)
    if text is None:
        raise ValueError(f"{where}: missing <{path}>")
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{where}: <{path}> is not a number (got {text.strip()[:30]!r})") from None


def _yaw_quaternion(yaw: float) -> list[float]:
    return [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def read_desk_xml(path: Path, warn: Callable[[str], None]) -> dict | None:
    """One desk file as scene data (None, with a warning, when no valid object is left)."""
    from sceneman_cli.scene.model import MAX_NAME_LENGTH
    from sceneman_cli.scene.model import MAX_OBJECTS as MAX_SCENE_OBJECTS

    data = read_bytes(path, MAX_SCENE_BYTES)  # a regular file only: a FIFO named *.xml would block
    try:
        root = fromstring(data)
    except DefusedXmlException:
        raise InputError(
            f"{path}: invalid XML: entity declarations and external references are refused in a desk file"
        ) from None
    except ParseError as exc:
        raise InputError(f"{path}: invalid XML: {exc}") from None
    except (LookupError, ValueError) as exc:  # an encoding Python does not know, or expat cannot read
        raise InputError(f"{path}: invalid XML: {exc}") from None
    if root.tag != "scenario" or root.find("allObjects") is None:
        raise InputError(f"{path}: expected a KTH-3D-TOTAL <scenario> with <allObjects>")
    elements = root.find("allObjects").findall("object")  # type: ignore[union-attr]
    if len(elements) > MAX_SCENE_OBJECTS:
        raise InputError(
            f"{path}: {len(elements):,} objects, more than the {MAX_SCENE_OBJECTS} a scene may hold"
        )
    match = _FILE_NAME.match(path.name)
    context: dict = {"source": path.name}
    if match:
        yymmdd = match["date"]
        context.update(
            person=match["person"],
            date=f"20{yymmdd[:2]}-{yymmdd[2:4]}-{yymmdd[4:]}",
            time_of_day=_TIME_OF_DAY[match["tod"]],
        )
    else:  # STF then has no desk or time order for this scene
        warn(
            f"{path.name}: not named like PERSON_Table_YYMMDD_Mor|Aft|Eve_seg.xml; imported without person, "
            "date and time of day"
        )
    try:
        length = _number(root, "dimensions/length", str(path))
        width = _number(root, "dimensions/width", str(path))
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if all(math.isfinite(v) and 0 < v <= 10 for v in (length, width)):
        context["table_size"] = [length, width]
    objects, seen = [], set()
    for k, element in enumerate(elements):
        raw_name = (element.findtext("name") or "").strip()
        where = f"{path.name}: object {k} ({raw_name[:40] or 'no name'})"
        try:
            if not raw_name:
                raise ValueError(f"{where}: missing <name>")
            if len(raw_name) > MAX_NAME_LENGTH:
                raise ValueError(f"{where}: <name> of {len(raw_name)} characters (at most {MAX_NAME_LENGTH})")
            pose = {key: _number(element, f"pose/{key}", where) for key in ("x", "y", "z", "yaw")}
            size = [_number(element, f"dimensions/{key}", where) for key in ("length", "width", "height")]
            for key, value in zip(("length", "width", "height"), size, strict=True):
                if not (math.isfinite(value) and 1e-4 <= value <= MAX_OBJECT_SIZE):
                    raise ValueError(f"{where}: corrupt box, {key} = {value:g} m (expected 0.0001 to 3 m)")
            for key, value in pose.items():
                if not math.isfinite(value):
                    raise ValueError(f"{where}: corrupt pose, {key} = {value}")
            table = context.get("table_size", [length, width])
            off = max(-pose["x"], pose["x"] - table[0], -pose["y"], pose["y"] - table[1], abs(pose["z"]))
            if off > MAX_OFFSET:
                raise ValueError(f"{where}: corrupt pose, {off:g} m off the desk")
        except ValueError as exc:
            warn(f"skipped an object, the rest of the desk kept: {exc}")
            continue
        c, s = math.cos(pose["yaw"]), math.sin(pose["yaw"])
        half_l, half_w = size[0] / 2, size[1] / 2
        centre = [
            pose["x"] + c * half_l - s * half_w,
            pose["y"] + s * half_l + c * half_w,
            pose["z"] + size[2] / 2,
        ]
        oid = re.sub(r"\s+", "_", raw_name)  # an id has no spaces: "Mug 1" and "Mug_1" are then one id
        while oid in seen:  # two objects under one id: keep both
            oid += "_dup"
        seen.add(oid)
        objects.append(
            {
                "id": oid,
                "name": normalise_class(raw_name),
                "position": [round(v, 6) for v in centre],
                "orientation": _yaw_quaternion(pose["yaw"]),
                "geometry": {"type": "box", "size": size},
            }
        )
    if not objects:
        warn(f"skipped {path.name}: no valid object")
        return None
    return {"version": 1, "objects": objects, "context": context}


def desk_files(folder: Path) -> list[Path]:
    """The ``*.xml`` files of a folder, sorted by name: what :func:`read_desk_folder` reads."""
    files = sorted(folder.glob("*.xml"))
    if not files:
        raise InputError(f"{folder}: no .xml desk files in this folder")
    if len(files) > MAX_DESK_FILES:
        raise InputError(
            f"{folder}: {len(files):,} .xml files, more than the {MAX_DESK_FILES:,} read at once"
        )
    for path in files:  # before any is read: a FIFO or a folder named *.xml fails the command at once
        regular_file(path, MAX_SCENE_BYTES)
    return files


def read_desk_folder(folder: Path, warn: Callable[[str], None]) -> list[dict]:
    """Every ``*.xml`` of a folder, sorted by person, date and time of day (morning, afternoon, evening)."""
    scenes = [scene for scene in (read_desk_xml(f, warn) for f in desk_files(folder)) if scene is not None]
    order = {"morning": 0, "afternoon": 1, "evening": 2}
    scenes.sort(
        key=lambda s: (
            s["context"].get("person", ""),
            s["context"].get("date", ""),
            order.get(s["context"].get("time_of_day", ""), 3),
            s["context"]["source"],
        )
    )
    return scenes
