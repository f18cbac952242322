"""Read the Emergent Systems Lab office run (``../shared/datasets/spco_emlab/``) in its original layout.

``DIR`` may be the shared folder (holding ``example_subset.tar.gz``, read in place without unpacking), an
unpacked copy (holding ``training_data/example/``) or the ``example`` folder itself. Per step t:
``position_data/t.txt`` (``x y`` then ``sin cos``), ``feature_vector/t.txt`` (1000 lines ``k v``: ImageNet
class k, 1-based, with v = floor(100 softmax)) and, for a few steps, ``word/word<t>.txt`` (a typed place
name). Labels are the first name of each class in ``imagenet_synsets.tsv`` (a wnid is appended to the
few names ImageNet uses twice); the weights are v / 100, the classifier's probabilities.
"""

from __future__ import annotations

import re
import tarfile
from collections.abc import Callable, Iterator
from pathlib import Path

from sceneman_cli.errors import InputError

EXAMPLE = "training_data/example"
SYNSETS = "imagenet_synsets.tsv"
_STEP_FILE = re.compile(r"(?:^|/)(position_data|feature_vector|word)/(?:word)?(\d+)\.txt$")


def _members(root: Path) -> Iterator[tuple[str, str]]:
    """(relative path, text) of every file of the run, from the archive or from folders."""
    archive = root / "example_subset.tar.gz"
    if root.is_dir() and archive.is_file():
        try:
            with tarfile.open(archive, "r:gz") as tar:
                for member in tar:
                    if member.isfile() and _STEP_FILE.search(member.name):
                        handle = tar.extractfile(member)
                        yield member.name, handle.read().decode("utf-8", errors="replace")
        except (tarfile.TarError, OSError, EOFError) as exc:
            raise InputError(f"{archive}: cannot read the archive ({exc})") from None
        return
    base = root / EXAMPLE if (root / EXAMPLE).is_dir() else root
    if not (base / "position_data").is_dir():
        raise InputError(
            f"{root}: no example_subset.tar.gz, {EXAMPLE}/ or position_data/ here "
            "(expected the spco_emlab folder or its unpacked layout)"
        )
    for sub in ("position_data", "feature_vector", "word"):
        for path in sorted((base / sub).glob("*.txt")) if (base / sub).is_dir() else []:
            yield f"{sub}/{path.name}", path.read_text(encoding="utf-8", errors="replace")


def _find_synsets(root: Path, given: Path | None) -> Path | None:
    if given is not None:
        if not given.is_file():
            raise InputError(f"{given}: synset list not found")
        return given
    for folder in [root, *root.resolve().parents][:4]:
        if (folder / SYNSETS).is_file():
            return folder / SYNSETS
    return None


def read_labels(path: Path | None) -> list[str]:
    """Class names in index order (a name used twice gets its wnid); ``class <k>`` without a list."""
    if path is None:
        return [f"class {k}" for k in range(1000)]
    rows = [line.split("\t") for line in path.read_text(encoding="utf-8").splitlines()[1:] if line.strip()]
    names = [row[2].split(",")[0].strip() for row in rows]
    twice = {n for n in names if names.count(n) > 1}
    return [f"{n} ({row[1]})" if n in twice else n for n, row in zip(names, rows, strict=True)]


def _numbers(text: str, where: str, count: int) -> list[float]:
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise InputError(f"{where}: expected numbers (got {text.strip()[:40]!r})") from None
    if len(values) != count:
        raise InputError(f"{where}: expected {count} numbers (got {len(values)})")
    return values


def read_emlab(
    root: str | Path, synsets: Path | None = None, on_file: Callable[[], None] | None = None
) -> list[dict]:
    """The run as step dictionaries (the JSONL step format), in time order; ``on_file()`` after each file."""
    root = Path(root)
    if not root.exists():
        raise InputError(f"{root}: not found")
    labels = read_labels(_find_synsets(root, synsets))
    steps: dict[int, dict] = {}
    for name, text in _members(root):
        if on_file is not None:
            on_file()
        kind, t = _STEP_FILE.search(name).group(1), int(_STEP_FILE.search(name).group(2))
        step = steps.setdefault(t, {"t": t, "objects": None, "words": None})
        if kind == "position_data":
            x, y, s, c = _numbers(text, name, 4)
            step.update(x=x, y=y, sin=s, cos=c)
        elif kind == "feature_vector":
            objects = {}
            for number, line in enumerate(text.splitlines(), start=1):
                if not line.strip():
                    continue
                k, v = _numbers(line, f"{name}:{number}", 2)
                if not 1 <= k <= len(labels):
                    raise InputError(f"{name}:{number}: class index {int(k)} outside 1..{len(labels)}")
                if v > 0:
                    objects[labels[int(k) - 1]] = v / 100.0
            step["objects"] = objects
        elif text.strip():
            step["words"] = [text.strip()]
    if not steps:
        raise InputError(f"{root}: no steps found")
    missing = [t for t, s in steps.items() if "x" not in s]
    if missing:
        raise InputError(
            f"{root}: steps {', '.join(map(str, sorted(missing)[:5]))} have no position_data file"
        )
    order = ("t", "x", "y", "sin", "cos", "objects", "words")
    return [{key: steps[t][key] for key in order} for t in sorted(steps)]
