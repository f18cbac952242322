"""Read a SpCoDataset folder (Taniguchi et al.) in its original layout, as labelled steps.

Three layouts are recognised by the files they hold, never by the folder's name:

* ``Data_position_Xt.csv`` (``x,y``, or ``x,y,theta``), ``Data_words_morphological_segment_jp.csv`` (or
  ``Data_words_phrase_segment_jp.csv``), ``img_feature/places365/ft<t>.csv`` (a real robot's log);
* ``Data_position_X_To.csv`` (``index,x,y``, the robot's estimate) and ``Data_words_jp.csv`` (a SIGVerse 2
  home), where ``<trial>_HTW.csv`` (``code,index``) names the place code of each step in time order while
  the words and the truth are grouped by place: their block order is not in the files, so it is given as
  ``place_codes`` and the steps are paired by their rank within each code;
* ``position/position_AURO.csv`` (``x,y``) and ``googlenet_prob_AURO/<a> (<b>).csv``, with the utterances
  ``SpCoSLAM_human.csv`` and the truth ``Ct_correct.csv`` in the folder or its parent (one home of a set
  of similar SIGVerse 3 homes sharing one teaching script).

The true category of every step (``Correct_categorize_Ct.csv`` or ``Ct_correct.csv``: one line of
comma-separated values) becomes ``place``; one utterance per line becomes ``words`` (UTF-8 or Shift-JIS,
whichever decodes); image features become the ``objects`` bag, each step's probabilities normalised to
sum 1 (several views of one step are averaged). Positions are multiplied by ``scale`` (the SIGVerse 2
simulator counts about centimetres: ``scale=0.01`` gives metres).

Only regular files within a size cap are read and every number must be finite; a step count that the
files do not agree on is an error naming them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path

from sceneman_cli.concepts.limits import MAX_COORDINATE
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import read_bytes
from sceneman_cli.validation import finite_number

MAX_TABLE_BYTES = 16 * 2**20  # a position, word or truth file (the real ones are a few KB)
MAX_FEATURE_BYTES = 2**20  # one feature vector: 1000 numbers
MAX_STEPS = 100_000
MAX_FEATURE_FILES = 200_000
POSITIONS = ("Data_position_Xt.csv", "Data_position_X_To.csv", "position/position_AURO.csv")
WORDS = ("Data_words_morphological_segment_jp.csv", "Data_words_phrase_segment_jp.csv",
         "Data_words_jp.csv", "SpCoSLAM_human.csv")  # fmt: skip
TRUTH = ("Correct_categorize_Ct.csv", "Ct_correct.csv")
FEATURES = (("img_feature/places365", "places365"), ("img_feature/places205", "places205"),
            ("googlenet_prob_AURO", "googlenet"))  # fmt: skip
CATEGORY_NAMES = "categories_places365.txt"
STEP_CODES = "_HTW.csv"  # <trial>_HTW.csv: code,index per step, in time order
_FEATURE_NAME = re.compile(r"(?:ft)?([0-9]+)(?: \(([0-9]+)\))?\.csv")


@dataclass
class Folder:
    """The files found for one SpCoDataset log (nothing read yet)."""

    root: Path
    positions: Path
    words: Path | None = None
    truth: Path | None = None
    features: list[tuple[tuple[int, int], Path]] = field(default_factory=list)
    feature_kind: str = ""
    category_names: Path | None = None
    step_codes: Path | None = None

    @property
    def inputs(self) -> tuple[Path, ...]:
        found = [self.positions, self.words, self.truth, self.category_names, self.step_codes]
        return tuple(p for p in found if p is not None) + tuple(p for _, p in self.features)


def _first(root: Path, names: tuple[str, ...], parents: bool = False) -> Path | None:
    for base in (root, root.parent) if parents else (root,):
        for name in names:
            if (base / name).exists():
                return base / name
    return None


def find_folder(root: str | Path) -> Folder:
    """Locate a log's files under ``root``; the words and truth may sit one level up (a set of homes)."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: {'not a folder' if root.exists() else 'not found'} (expected a "
                         "SpCoDataset folder such as albertB/)")  # fmt: skip
    positions = _first(root, POSITIONS)
    if positions is None:
        raise InputError(f"{root}: no {', '.join(POSITIONS)} here (expected a SpCoDataset folder)")
    folder = Folder(root=root, positions=positions, words=_first(root, WORDS, parents=True),
                    truth=_first(root, TRUTH, parents=True))  # fmt: skip
    codes = sorted(p for p in root.glob(f"*{STEP_CODES}") if p.is_file())
    if len(codes) > 1:
        raise InputError(f"{root}: {len(codes)} files name step codes ({', '.join(p.name for p in codes)}); "
                         "expected one")  # fmt: skip
    folder.step_codes = codes[0] if codes else None
    for sub, kind in FEATURES:
        if (root / sub).is_dir():
            folder.feature_kind = kind
            for path in sorted((root / sub).iterdir()):
                match = _FEATURE_NAME.fullmatch(path.name)
                if match is None:
                    continue
                folder.features.append(((int(match[1]), int(match[2] or 0)), path))
                if len(folder.features) > MAX_FEATURE_FILES:
                    raise InputError(f"{root / sub}: more than {MAX_FEATURE_FILES:,} feature files")
            folder.features.sort()
            folder.category_names = _first(root, (CATEGORY_NAMES, f"{sub}/{CATEGORY_NAMES}"))
            break
    return folder


def decode(data: bytes, source: str) -> str:
    """UTF-8 (with or without a byte-order mark), else Shift-JIS (cp932), else a one-line error."""
    for encoding in ("utf-8-sig", "cp932"):
        try:
            return data.decode(encoding)
        except UnicodeDecodeError:
            continue
    raise InputError(f"{source}: neither UTF-8 nor Shift-JIS text")


def _text(path: Path, max_bytes: int = MAX_TABLE_BYTES) -> str:
    return decode(read_bytes(path, max_bytes), str(path))


def read_positions(
    path: Path, scale: float
) -> tuple[list[tuple[float, float, float | None]], list[int] | None]:
    """(x, y, theta or None) per line: ``x,y``, ``index,x,y`` (a first column of increasing integers) or
    ``x,y,theta`` (rad), commas or blanks; x and y times ``scale``; blank lines are skipped. Also the
    indices, when the file has them."""
    rows = []
    for number, line in enumerate(_text(path).splitlines(), start=1):
        fields = [f for f in re.split(r"[,\s]+", line.strip()) if f]
        if not fields:
            continue
        where = f"{path}:{number}"
        if len(fields) not in (2, 3):
            raise InputError(f"{where}: expected x,y, index,x,y or x,y,theta (got {len(fields)} fields)")
        rows.append((where, [finite_number(f, where) for f in fields]))
        if len(rows) > MAX_STEPS:
            raise InputError(f"{path}: more than {MAX_STEPS:,} steps")
    if not rows:
        raise InputError(f"{path}: no positions")
    first = [values[0] for _, values in rows]
    indexed = (
        all(len(v) == 3 for _, v in rows)
        and all(f.is_integer() for f in first)
        and all(a < b for a, b in pairwise(first))
    )
    out = []
    for where, values in rows:
        x, y = values[1:3] if indexed else values[:2]
        theta = values[2] if len(values) == 3 and not indexed else None
        x, y = x * scale, y * scale
        if max(abs(x), abs(y)) > MAX_COORDINATE:
            raise InputError(f"{where}: a position must be within ±{MAX_COORDINATE:g} m after --scale "
                             f"(got {x:g}, {y:g})")  # fmt: skip
        out.append((x, y, theta))
    return out, [int(f) for f in first] if indexed else None


def read_step_codes(path: Path) -> list[tuple[str, int | None]]:
    """``code,index`` (or ``code``) per line: the place code of each step, in time order."""
    rows = []
    for number, line in enumerate(_text(path).splitlines(), start=1):
        fields = [f.strip() for f in line.split(",")]
        if not any(fields):
            continue
        where = f"{path}:{number}"
        if len(fields) > 2 or not fields[0]:
            raise InputError(f"{where}: expected code,index (got {line.strip()[:40]!r})")
        index = finite_number(fields[1], where) if len(fields) == 2 else None
        if index is not None and not index.is_integer():
            raise InputError(f"{where}: expected an integer step index (got {fields[1][:30]!r})")
        rows.append((fields[0], None if index is None else int(index)))
        if len(rows) > MAX_STEPS:
            raise InputError(f"{path}: more than {MAX_STEPS:,} steps")
    return rows


def place_order(
    folder: Folder, place_codes: list[str] | None, indices: list[int] | None, n: int
) -> list[int]:
    """For each step in time order, its row in the words and truth files (identity without step codes).

    The files list the places' blocks in ``place_codes`` order, each block in time order."""
    if folder.step_codes is None:
        if place_codes:
            raise InputError(
                f"{folder.root}: --place-codes given, but no *{STEP_CODES} names the steps' codes"
            )
        return list(range(n))
    rows = read_step_codes(folder.step_codes)
    codes = [code for code, _ in rows]
    found = sorted(set(codes))
    if not place_codes:
        raise InputError(f"{folder.step_codes}: the steps' place codes are in time order but the words "
                         f"and truth are grouped by place; give --place-codes, the codes {','.join(found)} "
                         "in the order of those files' blocks")  # fmt: skip
    if len(rows) != n:
        raise InputError(f"{folder.step_codes}: {len(rows)} entries for the {n} steps of {folder.positions}")
    step_indices = [index for _, index in rows]
    if indices is not None and None not in step_indices and step_indices != indices:
        first = next(i for i, (a, b) in enumerate(zip(step_indices, indices, strict=True)) if a != b)
        raise InputError(f"{folder.step_codes}:{first + 1}: step index {step_indices[first]} where "
                         f"{folder.positions} has {indices[first]}")  # fmt: skip
    if len(set(place_codes)) != len(place_codes) or sorted(place_codes) != found:
        raise InputError(
            f"--place-codes: expected each of {','.join(found)} once (got {','.join(place_codes)})"
        )
    block = {code: i for i, code in enumerate(place_codes)}
    file_order = sorted(range(n), key=lambda t: (block[codes[t]], t))  # the steps as the files list them
    rank = [0] * n
    for row, t in enumerate(file_order):
        rank[t] = row
    return rank


def read_truth(path: Path) -> list[str]:
    """The one-line category file: one comma-separated value per step (a trailing comma is allowed)."""
    values = [v.strip() for v in _text(path).replace("\n", ",").split(",")]
    while values and not values[-1]:
        values.pop()
    if not values or any(not v for v in values):
        raise InputError(f"{path}: expected one comma-separated category per step")
    return values


def read_utterances(path: Path) -> list[str]:
    return [" ".join(line.split()) for line in _text(path).splitlines() if line.strip()]


def read_feature(path: Path) -> list[float]:
    """One classifier output: numbers separated by commas, blanks or newlines, all finite and >= 0."""
    fields = [f for f in re.split(r"[,\s]+", _text(path, MAX_FEATURE_BYTES)) if f]
    values = [finite_number(f, f"{path}: value {i + 1}") for i, f in enumerate(fields)]
    if any(v < 0 for v in values):
        raise InputError(f"{path}: probabilities must be >= 0")
    return values


def _feature_groups(folder: Folder, n_steps: int) -> list[list[Path]]:
    """The feature files of each step: ``ft<t>``/``<t> (<view>)`` name step t (counted from 1 or 0), or,
    when the files are exactly one per step under other numbers (``<place> (<k>)``), they follow the
    steps in name order."""
    by_step: dict[int, list[Path]] = {}
    for (first, _), path in folder.features:
        by_step.setdefault(first, []).append(path)
    for first in (1, 0):
        if sorted(by_step) == list(range(first, first + n_steps)):
            return [by_step[t] for t in range(first, first + n_steps)]
    if len(folder.features) == n_steps:
        return [[path] for _, path in folder.features]
    raise InputError(
        f"{folder.root}: {len(folder.features)} {folder.feature_kind} feature files for {n_steps} steps "
        "(expected one per step, or files numbered 1 to the number of steps)"
    )


def _labels(folder: Folder, size: int) -> list[str]:
    if folder.category_names is not None:
        lines = _text(folder.category_names).splitlines()
        names = [line.split()[0].lstrip("/") for line in lines if line.strip()]
        if len(names) == size:
            return names
    return [f"{folder.feature_kind}:{i}" for i in range(size)]


def read_folder(
    folder: Folder, scale: float = 1.0, features: bool = True, place_codes: list[str] | None = None
) -> list[dict]:
    """The log as step dictionaries (t from 1 in time order, x, y, objects, words, place)."""
    if not (math.isfinite(scale) and scale > 0):
        raise InputError(f"--scale must be a finite number > 0 (got {scale:g})")
    positions, indices = read_positions(folder.positions, scale)
    n = len(positions)
    utterances = read_utterances(folder.words) if folder.words is not None else []
    truth = read_truth(folder.truth) if folder.truth is not None else []
    for path, found in ((folder.words, len(utterances)), (folder.truth, len(truth))):
        if path is not None and found != n:
            raise InputError(f"{path}: {found} entries for the {n} steps of {folder.positions}")
    row = place_order(folder, place_codes, indices, n)
    bags: list[dict | None] = [None] * n
    if features and folder.features:
        groups = _feature_groups(folder, n)
        size, labels = None, []
        for t, paths in enumerate(groups):
            total: list[float] = []
            for path in paths:
                values = read_feature(path)
                if size is None:
                    size = len(values)
                if len(values) != size or not size:
                    raise InputError(f"{path}: {len(values)} values, expected {size} as in the other files")
                total = values if not total else [a + b for a, b in zip(total, values, strict=True)]
            labels = labels or _labels(folder, size)
            mass = sum(total)
            if not math.isfinite(mass):
                raise InputError(f"{paths[0]}: the feature values of step {t + 1} add up to no finite number")
            if mass > 0:
                bags[t] = {labels[i]: v / mass for i, v in enumerate(total) if v > 0}
    return [
        {"t": t + 1, "x": x, "y": y, **({"theta": theta} if theta is not None else {}), "objects": bags[t],
         "words": [utterances[row[t]]] if utterances and utterances[row[t]] else None,
         **({"place": truth[row[t]]} if truth else {})}
        for t, (x, y, theta) in enumerate(positions)
    ]  # fmt: skip
