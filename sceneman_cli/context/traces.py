"""What ``sceneman qsr`` reads: a scene, a JSONL trace of scenes, or a QSRlib-style CSV trace."""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sceneman_cli.errors import InputError
from sceneman_cli.fileio import STDIN, display_name, parse_json, read_gzip_text, read_text
from sceneman_cli.qsr.base import Trace

_OBJECT_COLUMN = re.compile(r"^o(\d+)$")

# Caps on what a trace may hold, checked before its states are parsed. A trace of QSRlib's test data is
# 10,000 states of 3 objects (0.5 MiB); the relations a trace gives are capped by `sceneman qsr
# --max-relations`, these bound the reading itself.
MAX_TRACE_BYTES = 64 * 2**20  # of text, after decompression for .gz
MAX_STATES = 1_000_000
MAX_OBJECTS = 1000  # per state: their ordered pairs alone are a million per state
# Coordinates and sizes beyond this overflow the calculi's arithmetic (squared distances, box corners).
MAX_COORDINATE = 1e100
MAX_ARGD_LABELS = 100
MAX_NAME_LENGTH = 200  # of an object's name, as of a scene's ids
_ROW_CHUNK = 20_000  # rows checked at a time, so that the check holds one chunk's cells, not the trace's

# Called with (states, objects) once they are known and before the states are read, e.g. to refuse a
# trace that would give more relations than wanted.
SizeCheck = Callable[[int, int], None]


@dataclass
class LoadedInput:
    """A trace plus, for a single scene, the parsed scene (``--into-scene`` writes back into it)."""

    kind: str  # "scene", "jsonl" or "csv"
    trace: Trace
    scene_data: dict | None = None
    meshes: tuple[Path, ...] = ()  # the mesh files the scenes' objects were measured from: inputs too


def read_input_text(path: str | Path) -> str:
    """Text of a file (``.gz`` decompressed) or of stdin for ``-``, of at most ``MAX_TRACE_BYTES``."""
    if str(path) != STDIN and str(path).endswith(".gz"):
        return read_gzip_text(path, MAX_TRACE_BYTES)
    return read_text(path, MAX_TRACE_BYTES)


def numbered_lines(text: str, source: str) -> list[tuple[int, str]]:
    """(line number in the file, line) of every non-blank line, at most ``MAX_STATES + 1`` of them.

    Lines end at newlines only: a JSON string may hold U+2028, which ``str.splitlines`` would break at.
    """
    return list(zip(*_numbers_and_lines(text, source), strict=True))


def _numbers_and_lines(text: str, source: str) -> tuple[Sequence[int], list[str]]:
    """:func:`numbered_lines` as the line numbers (a range when no line but the last is blank) and the
    lines, without a tuple per line."""
    if text.count("\n") > MAX_STATES + 1:
        raise InputError(
            f"{source}: more than {MAX_STATES + 1:,} lines; a trace holds at most {MAX_STATES:,} states"
        )
    lines = text.split("\n")
    if lines[-1].strip() == "" and all(map(str.strip, lines[:-1])):  # blank lines at most at the end
        return range(1, len(lines)), lines[:-1]
    kept = [(n, line) for n, line in enumerate(lines, 1) if line.strip()]
    return [n for n, _ in kept], [line for _, line in kept]


def parse_json_line(line: str, source: str, number: int) -> Any:
    """One line of a JSONL file; an error names the file's line and the column in it."""
    try:
        return json.loads(line)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source}: line {number}: invalid JSON at column {exc.colno}: {exc.msg}") from None
    except (RecursionError, ValueError):  # too deep, or an integer beyond Python's digit limit
        return parse_json(line, f"{source}: line {number}")  # raises with its message


def load_input(path: str | Path, check_size: SizeCheck | None = None, missing: str = "refuse") -> LoadedInput:
    """Detect the kind from the content: a JSON object, JSON lines, or a CSV with an ``o1,...`` header.

    ``check_size(states, objects)`` runs before the states are read (with ``missing`` other than
    ``refuse``, once they are read: the objects are those of every state). ``missing``: see
    :func:`trace_from_scenes`.
    """
    source = display_name(path)
    text = read_input_text(path)
    base_dir = Path.cwd() if str(path) == STDIN else Path(path).resolve().parent
    stripped = text.lstrip()
    if not stripped:
        raise InputError(f"{source}: empty input, expected a scene, a JSONL trace or a CSV trace")
    check_size = check_size or (lambda states, objects: None)
    meshes: set[Path] = set()
    if stripped.startswith("{"):
        lines = numbered_lines(text, source)
        if len(lines) > 1 and all(line.lstrip().startswith("{") for _, line in lines):
            try:
                json.loads(lines[0][1])
                one_per_line = True
            except (json.JSONDecodeError, RecursionError, ValueError):
                one_per_line = False  # a pretty-printed scene
            if one_per_line:
                states = ((source, n, line) for n, line in lines)
                trace = trace_from_scenes(states, len(lines), base_dir, check_size, meshes, missing)
                return LoadedInput("jsonl", trace, meshes=tuple(sorted(meshes)))
        data = parse_json(text, source)
        trace = trace_from_scenes([(source, None, data)], 1, base_dir, check_size, meshes)
        return LoadedInput("scene", trace, scene_data=data, meshes=tuple(sorted(meshes)))
    return LoadedInput("csv", trace_from_csv(text, source, check_size))


def extents(obj: Any, scene: Any) -> tuple[float, float, float]:
    """Axis-aligned x, y and z extents of an object's geometry at its orientation."""
    from sceneman_cli.scene.model import BoxGeometry, CylinderGeometry

    geometry = obj.geometry
    x, y, z, w = obj.orientation
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    if isinstance(geometry, BoxGeometry):
        size = np.abs(rotation) @ np.asarray(geometry.size)
    elif isinstance(geometry, CylinderGeometry):
        axis = rotation[:, 2]  # a cylinder's AABB: its caps' extents plus the axis' span
        caps = 2 * geometry.radius * np.sqrt(np.clip(1 - axis**2, 0, 1))
        size = caps + np.abs(axis) * geometry.height
    else:
        from sceneman_cli.scene.geometry import aabb_of

        size = aabb_of(scene, obj).size
    return float(size[0]), float(size[1]), float(size[2])


def trace_from_scenes(
    states, n_states: int, base_dir: Path, check_size: SizeCheck | None = None, meshes: set | None = None,
    missing: str = "refuse",
) -> Trace:  # fmt: skip
    """One state per scene, from ``(source, line number, JSONL line)`` or ``(source, None, scene data)``.

    ``missing`` says what an object absent from some states does: ``refuse`` (every scene must hold the
    same object ids, the first scene's order is kept), ``skip`` (the objects are those of every state in
    order of first appearance; tuples with an absent object have no relation in that state) or ``carry``
    (an absent object keeps the state it was last seen in; before it is first seen, as ``skip``). The mesh
    files read for the objects' extents are added to ``meshes``."""
    if missing != "refuse":
        return _trace_with_absences(states, n_states, base_dir, check_size, meshes, missing == "carry")
    from sceneman_cli.scene.model import scene_from_data

    columns: list[list[list[float]]] = []
    names: tuple[str, ...] = ()
    first = ""
    for t, (source, number, data) in enumerate(states, 1):
        where = source if number is None else f"{source}: line {number}"
        if number is not None:  # a JSONL line, parsed only once the earlier states passed
            data = parse_json_line(data, source, number)
        scene = scene_from_data(data, where, base_dir, check_meshes=False)
        if meshes is not None:
            meshes.update(scene.mesh_path(obj) for obj in scene.objects if obj.geometry.type == "mesh")
        ids = tuple(scene.ids())
        if t == 1:
            names, first = ids, f"line {number}"
            _check_object_count(len(names), where)
            if check_size is not None:
                check_size(n_states, len(names))
        elif set(ids) != set(names):
            missing = sorted(set(names) - set(ids))
            extra = sorted(set(ids) - set(names))
            what = f"lacks object {missing[0]!r}" if missing else f"has object {extra[0]!r} not in {first}"
            raise InputError(
                f"{where}: {what}; every state of a trace must hold the same objects (see --missing)"
            )
        row = []
        for oid in names:
            obj = scene.get(oid)
            row.append([*obj.position, *extents(obj, scene)[:2]])
        columns.append(row)
    values = np.asarray(columns, dtype=float)  # (T, n, 5)
    return Trace(names, values[..., 0], values[..., 1], values[..., 2], values[..., 3], values[..., 4])


def _trace_with_absences(states, n_states, base_dir, check_size, meshes, carry: bool) -> Trace:
    from sceneman_cli.scene.model import scene_from_data

    index: dict[str, int] = {}
    seen: list[dict[int, list[float]]] = []
    for source, number, data in states:
        where = source if number is None else f"{source}: line {number}"
        if number is not None:
            data = parse_json_line(data, source, number)
        scene = scene_from_data(data, where, base_dir, check_meshes=False)
        if meshes is not None:
            meshes.update(scene.mesh_path(obj) for obj in scene.objects if obj.geometry.type == "mesh")
        state = {}
        for oid in scene.ids():
            if oid not in index:
                index[oid] = len(index)
                _check_object_count(len(index), f"{where} (objects of every state so far)")
            obj = scene.get(oid)
            state[index[oid]] = [*obj.position, *extents(obj, scene)[:2]]
        seen.append(state)
    if check_size is not None:
        check_size(n_states, len(index))
    values = np.zeros((len(seen), len(index), 5))
    present = np.zeros((len(seen), len(index)), dtype=bool)
    for t, state in enumerate(seen):
        for k, row in state.items():
            values[t, k], present[t, k] = row, True
    if carry:  # each absent object takes the values of the latest state it was seen in
        last = np.where(present, np.arange(len(seen))[:, None], -1)
        last = np.maximum.accumulate(last, axis=0)
        present = last >= 0
        values = values[np.maximum(last, 0), np.arange(len(index))[None, :]]
    x, y, z, xsize, ysize = np.moveaxis(values, 2, 0)
    return Trace(tuple(index), x, y, z, xsize, ysize, present)


def _check_object_count(n_objects: int, where: str) -> None:
    if n_objects > MAX_OBJECTS:
        raise InputError(
            f"{where}: {n_objects:,} objects, more than the {MAX_OBJECTS:,} a state of a trace may hold "
            "(MAX_OBJECTS in sceneman_cli/context/traces.py)"
        )


def _csv_records(numbers: Sequence[int], texts: list[str], source: str) -> list[list[str]]:
    """The cells of each line (``texts``, at line ``numbers`` of the file), as the ``csv`` module splits
    them (a quoted cell may hold a comma); a line that is no CSV row, such as one whose quote is left open
    (a state is one line), is an error naming it."""
    try:
        records = list(csv.reader(texts, strict=True))
    except csv.Error:
        records = []
    if len(records) != len(texts):  # find the line at fault, one at a time
        for number, line in zip(numbers, texts, strict=True):
            try:
                next(csv.reader([line], strict=True))
            except csv.Error as exc:
                raise InputError(f"{source}: line {number}: not a CSV row ({exc})") from None
    return records


def _csv_header(line: str, number: int, source: str) -> tuple[list[str], list[int], int]:
    """The header's cells, the column of each object's ``oK`` and the columns per object (3 or 5)."""
    if line.count(",") >= 5 * MAX_OBJECTS:  # refused before splitting a huge header
        _check_object_count(line.count(",") // 5 + 1, f"{source}: line {number}")
    header = [h.strip() for h in _csv_records([number], [line], source)[0]]
    starts = [k for k, h in enumerate(header) if _OBJECT_COLUMN.match(h)]
    if not starts or starts[0] != 0:
        raise InputError(
            f"{source}: line {number}: expected a CSV header 'o1,x1,y1[,w1,l1],o2,...' (got {line[:60]!r})"
        )
    _check_object_count(len(starts), f"{source}: line {number}")
    width = len(header) // len(starts)
    for index, k in enumerate(starts):
        suffix = _OBJECT_COLUMN.match(header[k]).group(1)  # type: ignore[union-attr]
        expected = [f"{c}{suffix}" for c in ("o", "x", "y", "w", "l")[:width]]
        if width not in (3, 5) or header[k : k + width] != expected or k != index * width:
            raise InputError(
                f"{source}: line {number}: columns of object {header[k]!r} must be {','.join(expected[:3])} "
                f"or {','.join(f'{c}{suffix}' for c in 'oxywl')}, the same layout for every object"
            )
    return header, starts, width


def _csv_states(numbers: Sequence[int], rows: list[str], header: list[str], width: int, source: str):
    """The objects' names (from the first state) and the value columns as a (T, columns) array of the
    ``rows`` (at line ``numbers`` of the file), read ``_ROW_CHUNK`` rows at a time (so that only one
    chunk's cells are held): every row has the header's fields and the first row's names, and every value
    is a finite number within ``MAX_COORDINATE``."""
    columns = len(header)
    n = columns // width
    value_columns = [k * width + c for k in range(n) for c in range(1, width)]
    names: tuple[str, ...] = ()
    first: list[str] = []  # the first row's name cells as written
    blocks = []
    for start in range(0, len(rows), _ROW_CHUNK):
        line_numbers, texts = numbers[start : start + _ROW_CHUNK], rows[start : start + _ROW_CHUNK]
        # Rows of plain cells (most traces) are checked in a few numpy calls; any other chunk, and one that
        # fails that check, goes through the csv module row by row, which finds the fault and words it.
        cells = _plain_cells(texts, columns, width)
        records = None if cells is not None else _csv_records(line_numbers, texts, source)
        if records is not None:
            for number, record in zip(line_numbers, records, strict=True):
                if len(record) != columns:
                    raise InputError(
                        f"{source}: line {number}: {len(record)} fields, the header has {columns} "
                        "(every state of a trace must hold the same objects)"
                    )
        if start == 0:
            first = (records[0] if records is not None else texts[0].split(","))[::width]
            names = tuple(cell.strip() for cell in first)
            if len(set(names)) != n or not all(names):
                raise InputError(
                    f"{source}: line {line_numbers[0]}: object names must be distinct and non-empty "
                    f"(got {list(names)[:8]})"
                )
            _check_names(names, f"{source}: line {line_numbers[0]}")
        if records is None and texts[0].split(",")[::width] != first:
            records = [text.split(",") for text in texts]  # the same names, spelt otherwise: checked below
        if records is not None:
            _check_state_names(line_numbers, records, first, names, width, source)
        blocks.append(
            _chunk_values(
                line_numbers,
                texts,
                records,
                cells,
                [header[c] for c in value_columns],
                value_columns,
                source,
            )
        )
    values = np.concatenate(blocks)
    beyond = np.argwhere(np.abs(values) > MAX_COORDINATE)
    if len(beyond):
        t, c = beyond[0]
        raise InputError(
            f"{source}: line {numbers[t]}: {header[value_columns[c]]} = {values[t, c]:g} is beyond "
            f"±{MAX_COORDINATE:g}, where the calculi's arithmetic overflows"
        )
    return names, values


def _plain_cells(texts: list[str], columns: int, width: int):
    """Where every row is ``columns`` cells without quotes, carriage returns or NULs (which the csv module
    splits at their commas, as ``str.split`` does) and holds the first row's object names (every
    ``width``-th cell) spelt the same: the chunk's UTF-8 bytes and the (rows, columns) start and end of
    each cell in them; otherwise None. Decided on the bytes of the chunk at once, not row by row."""
    body = "\n".join(texts)
    if '"' in body or "\r" in body or "\x00" in body:
        return None
    data = np.frombuffer(body.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    delimiters = np.flatnonzero((data == ord(",")) | (data == ord("\n")))
    if len(delimiters) != len(texts) * columns - 1:
        return None
    bounds = np.empty(len(delimiters) + 2, dtype=np.intp)  # cell k lies between bounds k and k + 1
    bounds[0], bounds[1:-1], bounds[-1] = -1, delimiters, len(data)
    ends = bounds[1:].reshape(len(texts), columns)
    if not (data[ends[:-1, -1]] == ord("\n")).all():  # the newlines fall after every row's last cell
        return None
    starts = bounds[:-1].reshape(ends.shape) + 1
    for column in range(0, columns, width):
        begin, length = starts[:, column], ends[:, column] - starts[:, column]
        if not (length == length[0]).all():
            return None
        if length[0]:
            name = data[begin[:, None] + np.arange(length[0])]
            if not (name == name[0]).all():
                return None
    return data, starts, ends


_MAX_DECIMAL_DIGITS = 15  # an integer of 15 digits is exact in binary64, as are 10**0 ... 10**22
_POWERS_OF_TEN = np.array([float(10**k) for k in range(_MAX_DECIMAL_DIGITS + 1)])


def _decimal_values(data: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray | None:
    """The cells (``starts``, ``ends`` into ``data``) as floats when each is a plain decimal (``-12``,
    ``3.25``, ``.5``: an optional minus, digits, at most one point, at most 15 digits), else None.

    The digits make an integer and the point a power of ten, both exact in binary64, so their quotient is
    the correctly rounded value of the decimal: what float() gives. Every cell is read at once, a
    character position at a time.
    """
    begin, lengths = starts.ravel().astype(np.int32), (ends - starts).ravel().astype(np.int32)  # < 64 MiB
    most = int(lengths.max(initial=0))
    if most == 0 or most > _MAX_DECIMAL_DIGITS + 2:
        return None
    mantissa = np.zeros(len(begin), dtype=np.int64)
    digits, points = np.zeros(len(begin), dtype=np.int8), np.zeros(len(begin), dtype=np.int8)
    point_at = np.full(len(begin), -1, dtype=np.int8)
    minus = (np.take(data, begin, mode="clip") == ord("-")) & (lengths > 0)  # an empty last cell: beyond
    for k in range(most):
        char = np.take(data, begin + k, mode="clip")  # beyond a cell's end: not counted below
        inside = lengths > k
        digit = char - np.uint8(ord("0"))  # wraps below "0": only digits are < 10
        is_digit = (digit < 10) & inside
        is_point = (char == ord(".")) & inside
        mantissa = np.where(is_digit, mantissa * 10 + digit, mantissa)
        digits += is_digit
        points += is_point
        np.copyto(point_at, k, where=is_point)
    # Every character a digit, a point or a leading minus; at most one point; 1 to 15 digits.
    if (digits + points + minus != lengths).any() or points.max() > 1:
        return None
    if digits.min() < 1 or digits.max() > _MAX_DECIMAL_DIGITS:
        return None
    after_point = np.where(point_at >= 0, lengths - 1 - point_at, 0)
    values = mantissa / _POWERS_OF_TEN[after_point]
    return np.where(minus, -values, values).reshape(starts.shape)


def _check_state_names(
    numbers: Sequence[int], records: list[list[str]], first: list[str], names: tuple[str, ...], width: int,
    source: str,
) -> None:  # fmt: skip
    """Every record (at line ``numbers`` of the file) holds the objects ``names``: its name cells are the
    first row's (``first``) or, spelt otherwise (spaces around them), the same names."""
    for t, record in enumerate(records):
        got = record[::width]
        if got != first and tuple(cell.strip() for cell in got) != names:
            got = [cell.strip() for cell in got]
            missing = [m for m in names if m not in got]
            what = f"lacks object {missing[0]!r}" if missing else f"holds objects {got}, not {list(names)}"
            raise InputError(f"{source}: line {numbers[t]}: {what}; every state must hold the same objects")


def _check_names(names: tuple[str, ...], where: str) -> None:
    """Names go into every output line: a tab or newline would forge TSV columns or rows, a space would make
    the ``objects`` column ambiguous, and a long name is copied into every relation it takes part in."""
    for name in names:
        if len(name) > MAX_NAME_LENGTH or not name.isprintable() or any(ch.isspace() for ch in name):
            raise InputError(
                f"{where}: object name {name[:40]!r} must be at most {MAX_NAME_LENGTH} printable characters "
                "without spaces"
            )


def _chunk_values(
    numbers, texts: list[str], records, cells, names: list[str], value_columns: list[int], source: str
) -> np.ndarray:
    """A chunk's value cells as floats (numpy's reader, which splits quoted cells as the ``csv`` module
    does); where it fails, Python's float() cell by cell, the first cell that is not a finite number an
    error naming its line and column (numpy refuses some that float() reads, such as ``1_0``). ``records``
    None: the rows are plain, their cells those of ``str.split`` and ``cells`` where they are
    (:func:`_plain_cells`); plain decimal cells are read from there."""
    if cells is not None:
        data, starts, ends = cells
        values = _decimal_values(data, starts[:, value_columns], ends[:, value_columns])
        if values is not None:
            return values
    try:
        values = np.loadtxt(
            texts, delimiter=",", quotechar='"', usecols=value_columns, ndmin=2,
            comments=None,
        )  # fmt: skip
    except ValueError:
        values = None
    if values is not None and np.isfinite(values).all():
        return values
    if records is None:
        records = [text.split(",") for text in texts]
    values = np.empty((len(records), len(value_columns)))
    for t, record in enumerate(records):
        for c, column in enumerate(value_columns):
            cell = record[column].strip()
            try:
                value = float(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise InputError(
                    f"{source}: line {numbers[t]}: {names[c]} must be a finite number (got {cell!r})"
                )
            values[t, c] = value
    return values


def trace_from_csv(text: str, source: str, check_size: SizeCheck | None = None) -> Trace:
    """A trace in the layout of QSRlib's test data: header ``o1,x1,y1[,w1,l1],o2,...``, one state a row
    (cells split by the ``csv`` module: a quoted name may hold a comma or a quote).

    ``check_size(states, objects)`` runs once the header is read, before the states are.
    """
    numbers, lines = _numbers_and_lines(text, source)
    if not lines:
        raise InputError(f"{source}: empty input, expected a CSV header 'o1,x1,y1[,w1,l1],o2,...'")
    header, starts, width = _csv_header(lines[0], numbers[0], source)
    numbers, rows = numbers[1:], lines[1:]
    if not rows:
        raise InputError(f"{source}: the trace has a header but no states")
    n_rows, n = len(rows), len(starts)
    if check_size is not None:
        check_size(n_rows, n)
    names, values = _csv_states(numbers, rows, header, width, source)
    values = values.reshape(n_rows, n, width - 1)
    if width == 5:
        negative = np.argwhere(values[..., 2:] < 0)
        if len(negative):
            t, k, c = negative[0]
            column = header[k * 5 + 3 + c]
            raise InputError(
                f"{source}: line {numbers[t]}: {column} must be >= 0 (got {values[t, k, 2 + c]:g})"
            )
        return Trace(names, values[..., 0], values[..., 1], None, values[..., 2], values[..., 3])
    return Trace(names, values[..., 0], values[..., 1])


def parse_thresholds(text: str) -> dict[str, float]:
    """``close=10,near=20`` as {label: distance}; labels unique, distances finite and >= 0."""
    if text.count(",") >= MAX_ARGD_LABELS:  # each label is a relation every pair may take
        raise InputError(f"--argd-thresholds: {text.count(',') + 1:,} labels, at most {MAX_ARGD_LABELS}")
    thresholds: dict[str, float] = {}
    for item in text.split(","):
        label, sep, value = item.partition("=")
        label = label.strip()
        try:
            number = float(value) if sep else math.nan
        except ValueError:
            number = math.nan
        if not label or not label.isprintable() or not math.isfinite(number) or number < 0:
            raise InputError(
                f"--argd-thresholds: {item.strip()!r} must be LABEL=DISTANCE, a printable label and a "
                "distance >= 0 (e.g. close=10,near=20,far=30,veryfar=40)"
            )
        if label in thresholds:
            raise InputError(f"--argd-thresholds: label {label!r} given twice")
        thresholds[label] = number
    return thresholds
