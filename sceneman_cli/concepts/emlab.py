"""Read the Emergent Systems Lab office run (``../shared/datasets/spco_emlab/``) in its original layout.

``DIR`` may be the shared folder (holding ``example_subset.tar.gz``, read in place without unpacking), an
unpacked copy (holding ``training_data/example/``) or the ``example`` folder itself. Per step t:
``position_data/t.txt`` (``x y`` then ``sin cos``), ``feature_vector/t.txt`` (1000 lines ``k v``: ImageNet
class k, 1-based, with v = floor(100 softmax)) and, for a few steps, ``word/word<t>.txt`` (a typed place
name). Labels are the first name of each class in ``imagenet_synsets.tsv`` (a wnid is appended to the
few names ImageNet uses twice); the weights are v / 100, the classifier's probabilities.

Only regular files are read, each within a size cap (a FIFO would block, ``/dev/zero`` never ends), and
every number must be finite: the step file written is always one that ``concepts fit`` accepts. A
``.txt`` file in the run's folders whose name carries no step number (``notes.txt``) is not a step: it is
skipped with a warning, as the archive's other folders are skipped.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sceneman_cli.concepts.limits import MAX_T
from sceneman_cli.errors import InputError
from sceneman_cli.fileio import MAX_INPUT_BYTES, read_bytes, regular_file
from sceneman_cli.validation import finite_number

EXAMPLE = "training_data/example"
SYNSETS = "imagenet_synsets.tsv"
ARCHIVE = "example_subset.tar.gz"
FOLDERS = ("position_data", "feature_vector", "word")
# A feature vector is 1000 short lines (about 10 KB) and the synset list 35 KB: these caps are far above
# any real file and far below what would exhaust memory. The archive's cap is on its unpacked bytes (the
# real one unpacks to 34 MB; a small archive of zeros could unpack to terabytes).
MAX_STEP_FILE_BYTES = 2**20
MAX_SYNSET_BYTES = 4 * 2**20
MAX_ARCHIVE_BYTES = MAX_INPUT_BYTES
_IN_FOLDER = re.compile(r"(?:^|/)(position_data|feature_vector|word)/([^/]+\.txt)$")
_STEP_NAME = re.compile(r"(?:word)?([0-9]+)\.txt")
# The fast path of a feature vector: lines of two fields separated by blanks (anything else is read line
# by line, which names the line at fault).
_PAIRS = re.compile(r"(?:[ \t\r]*(?:[^\s]+[ \t]+[^\s]+[ \t\r]*)?(?:\n|\Z))*")


@dataclass
class Run:
    """Where the run's files are: the archive, or (relative name, path) of each file in the folders."""

    root: Path
    archive: Path | None = None
    files: list[tuple[str, Path]] = field(default_factory=list)
    synsets: Path | None = None

    @property
    def inputs(self) -> tuple[Path, ...]:
        """Every file the import reads (so that an output can be refused if it is one of them)."""
        found = [self.archive] if self.archive is not None else [path for _, path in self.files]
        return tuple(found + ([self.synsets] if self.synsets is not None else []))


def find_run(root: str | Path, synsets: Path | None = None) -> Run:
    """Locate the run's files under ``root`` (nothing is read yet)."""
    root = Path(root)
    if not root.exists():
        raise InputError(f"{root}: not found")
    run = Run(root=root, synsets=_find_synsets(root, synsets))
    archive = root / ARCHIVE
    if root.is_dir() and archive.exists():
        run.archive = regular_file(archive)
        return run
    base = root / EXAMPLE if (root / EXAMPLE).is_dir() else root
    if not (base / "position_data").is_dir():
        raise InputError(
            f"{root}: no {ARCHIVE}, {EXAMPLE}/ or position_data/ here "
            "(expected the spco_emlab folder or its unpacked layout)"
        )
    for sub in FOLDERS:
        for path in sorted((base / sub).glob("*.txt")) if (base / sub).is_dir() else []:
            run.files.append((f"{sub}/{path.name}", path))
    return run


def _find_synsets(root: Path, given: Path | None) -> Path | None:
    if given is not None:
        if not given.exists():
            raise InputError(f"{given}: synset list not found")
        return regular_file(given, MAX_SYNSET_BYTES)
    for folder in [root, *root.resolve().parents][:4]:
        if (folder / SYNSETS).exists():
            return regular_file(folder / SYNSETS, MAX_SYNSET_BYTES)
    return None


def _decoded(data: bytes, where: str) -> str:
    """UTF-8 text; an error names the line of the first bad byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(f"{where}:{line}: not UTF-8 text ({exc.reason})") from None


def read_labels(path: Path | None) -> list[str]:
    """Class names in index order (a name used twice gets its wnid); ``class <k>`` without a list."""
    if path is None:
        return [f"class {k}" for k in range(1000)]
    text = _decoded(read_bytes(path, MAX_SYNSET_BYTES), str(path))
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if number == 1 or not line.strip():
            continue  # the header line: index, wnid, names
        row = line.split("\t")
        if len(row) < 3 or not row[2].split(",")[0].strip():
            raise InputError(
                f"{path}:{number}: expected index<TAB>wnid<TAB>names (got {len(row)} field(s): {line[:40]!r})"
            )
        rows.append(row)
    if not rows:
        raise InputError(f"{path}: no classes (expected a header line, then index<TAB>wnid<TAB>names lines)")
    names = [row[2].split(",")[0].strip() for row in rows]
    uses = Counter(names)
    return [f"{n} ({row[1].strip()})" if uses[n] > 1 else n for n, row in zip(names, rows, strict=True)]


def _numbers(line: str, where: str) -> list[float]:
    """The finite numbers of one line, separated by blanks."""
    return [finite_number(token, where) for token in line.split()]


def read_position(text: str, where: str) -> tuple[float, float, float, float]:
    """``x y`` and ``sin cos`` (on one or two lines)."""
    values = []
    for number, line in enumerate(text.splitlines(), start=1):
        values += _numbers(line, f"{where}:{number}")
    if len(values) != 4:
        raise InputError(f"{where}: expected 4 numbers, x y then sin cos (got {len(values)})")
    return values[0], values[1], values[2], values[3]


def read_features(text: str, where: str, labels: list[str]) -> dict[str, float]:
    """``{label: v / 100}`` for the lines ``k v`` with v > 0."""
    if _PAIRS.fullmatch(text):  # the usual file: checked as a whole, the slow path only on a problem
        fast = _features_at_once(text, labels)
        if fast is not None:
            return fast
    objects = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        values = _numbers(line, f"{where}:{number}")
        if len(values) != 2:
            raise InputError(f"{where}:{number}: expected 2 numbers, class and value (got {len(values)})")
        k, v = values
        if not (k.is_integer() and 1 <= k <= len(labels)):
            shown = int(k) if k.is_integer() and abs(k) < 1e15 else f"{k:g}"
            raise InputError(f"{where}:{number}: class index {shown} outside 1..{len(labels)}")
        if v < 0:
            raise InputError(f"{where}:{number}: value {v:g} of class {int(k)} is negative")
        if v > 0:
            objects[labels[int(k) - 1]] = v / 100.0
    return objects


def _features_at_once(text: str, labels: list[str]) -> dict[str, float] | None:
    """:func:`read_features` of a file of ``k v`` lines, vectorised; None if any pair is out of range."""
    import numpy as np

    try:
        values = np.fromiter(map(float, text.split()), dtype=float)
    except ValueError:
        return None
    ks, vs = values[0::2], values[1::2]
    good = np.isfinite(values).all() and (vs >= 0).all()
    if not (good and ((ks >= 1) & (ks <= len(labels)) & (ks == np.floor(ks))).all()):
        return None
    return {labels[int(ks[i]) - 1]: float(vs[i]) / 100.0 for i in np.flatnonzero(vs > 0)}


class _Capped:
    """A decompressed stream that refuses to give more than ``MAX_ARCHIVE_BYTES``."""

    def __init__(self, stream, source: Path):
        self.stream, self.source, self.total = stream, source, 0

    def read(self, size: int = -1) -> bytes:
        left = MAX_ARCHIVE_BYTES + 1 - self.total
        data = self.stream.read(left if size < 0 else min(size, left))
        self.total += len(data)
        if self.total > MAX_ARCHIVE_BYTES:
            raise InputError(f"{self.source}: unpacks to more than the {MAX_ARCHIVE_BYTES // 2**20} MiB cap")
        return data


def _archive_members(archive: Path) -> Iterator[tuple[str, bytes]]:
    """(member name, bytes) of each file of the run's folders in the archive, streamed once."""
    import gzip
    import tarfile
    import zlib

    try:
        with (
            gzip.open(archive, "rb") as unpacked,
            tarfile.open(fileobj=_Capped(unpacked, archive), mode="r|") as tar,
        ):
            for member in tar:
                if not (member.isfile() and _IN_FOLDER.search(member.name)):
                    continue
                name = f"{archive}:{member.name}"
                if member.size > MAX_STEP_FILE_BYTES:
                    raise InputError(
                        f"{name}: {member.size} bytes is more than the cap of a step file "
                        f"({MAX_STEP_FILE_BYTES // 2**20} MiB)"
                    )
                yield member.name, tar.extractfile(member).read()
    except (tarfile.TarError, OSError, EOFError, zlib.error) as exc:
        raise InputError(f"{archive}: cannot read the archive ({exc})") from None


def _members(run: Run) -> Iterator[tuple[str, str, bytes]]:
    """(member name, name for messages, bytes) of every file of the run, from the archive or the folders."""
    if run.archive is not None:
        for member, data in _archive_members(run.archive):
            yield member, f"{run.archive}:{member}", data
        return
    for name, path in run.files:
        yield name, str(path), read_bytes(path, MAX_STEP_FILE_BYTES)


def _step_number(name: str, where: str) -> tuple[str, int] | None:
    """(folder, t) of a step file, or None when its name carries no step number."""
    folder, filename = _IN_FOLDER.search(name).groups()
    match = _STEP_NAME.fullmatch(filename)
    if match is None:
        return None
    digits = match.group(1).lstrip("0") or "0"
    if len(digits) > len(str(MAX_T)) or int(digits) > MAX_T:
        shown = digits if len(digits) <= 24 else f"{digits[:20]}... ({len(digits)} digits)"
        raise InputError(f"{where}: step number {shown} does not fit in 64 bits")
    return folder, int(digits)


def read_emlab(
    root: str | Path,
    synsets: Path | None = None,
    on_file: Callable[[], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> list[dict]:
    """The run under ``root`` as step dictionaries (see :func:`read_run`)."""
    return read_run(find_run(root, synsets), on_file, on_warning)


def read_run(
    run: Run, on_file: Callable[[], None] | None = None, on_warning: Callable[[str], None] | None = None
) -> list[dict]:
    """The run as step dictionaries (the JSONL step format), in time order; ``on_file()`` after each file,
    ``on_warning(text)`` for the files skipped."""
    labels = read_labels(run.synsets)
    steps: dict[int, dict] = {}
    seen: dict[tuple[str, int], str] = {}
    skipped = []
    for name, where, data in _members(run):
        if on_file is not None:
            on_file()
        found = _step_number(name, where)
        if found is None:
            skipped.append(where)
            continue
        if found in seen:
            raise InputError(
                f"{where}: a second {found[0]} file of step {found[1]} (the first: {seen[found]})"
            )
        seen[found] = where
        kind, t = found
        step = steps.setdefault(t, {"t": t, "objects": None, "words": None, "_files": {}})
        step["_files"][kind] = where
        text = _decoded(data, where)
        if kind == "position_data":
            step["x"], step["y"], step["sin"], step["cos"] = read_position(text, where)
        elif kind == "feature_vector":
            step["objects"] = read_features(text, where, labels)
        elif text.strip():
            step["words"] = [text.strip()]
    if skipped and on_warning is not None:
        shown = ", ".join(skipped[:3]) + (f" and {len(skipped) - 3} more" if len(skipped) > 3 else "")
        on_warning(f"skipped {len(skipped)} file(s) whose name carries no step number: {shown}")
    if not steps:
        raise InputError(f"{run.root}: no steps found")
    missing = [t for t, s in steps.items() if "x" not in s]
    if missing:
        raise InputError(
            f"{run.root}: steps {', '.join(map(str, sorted(missing)[:5]))} have no position_data file"
        )
    order = ("t", "x", "y", "sin", "cos", "objects", "words")
    out = []
    for t in sorted(steps):
        out.append({key: steps[t][key] for key in order})
        _check_step(out[-1], steps[t]["_files"])
    return out


def _check_step(step: dict, files: dict[str, str]) -> None:
    """The step as ``concepts fit`` will read it (heading normalised, coordinates on the map, weights in
    range); a problem names the file it comes from."""
    from pydantic import ValidationError

    from sceneman_cli.concepts.steps import Step
    from sceneman_cli.validation import describe_error, format_location

    try:
        Step.model_validate(step)
    except ValidationError as exc:
        err = exc.errors()[0]
        field_name = str(err["loc"][0]) if err["loc"] else ""
        kind = {"objects": "feature_vector", "words": "word"}.get(field_name, "position_data")
        where = files.get(kind) or files.get("position_data")
        field_path = f"{format_location(err['loc'])}: " if err["loc"] else ""
        raise InputError(f"{where}: {field_path}{describe_error(err)}") from None
