"""Reading inputs (files or stdin) and writing outputs without ever losing what the user had."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from sceneman_cli.errors import InputError

STDIN = "-"


def display_name(path: str | Path) -> str:
    return "<stdin>" if str(path) == STDIN else str(path)


def read_text(path: str | Path) -> str:
    """Read a UTF-8 text file, or standard input for ``-``."""
    if str(path) == STDIN:
        return sys.stdin.read()
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: file not found")
    if p.is_dir():
        raise InputError(f"{p}: is a directory, expected a file")
    try:
        return p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from None


def parse_json(text: str, source: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{source}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise InputError(f"{source}: JSON nested too deeply") from None
    except ValueError as exc:  # e.g. integers beyond Python's digit limit
        raise InputError(f"{source}: invalid JSON: {exc}") from None


def load_yaml(path: str | Path) -> Any:
    """Safe-load a YAML file; aliases are refused (nested ones can expand to gigabytes)."""
    import yaml

    class NoAliasLoader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                mark = self.peek_event().start_mark
                raise yaml.composer.ComposerError(None, None, "aliases are not allowed", mark)
            return super().compose_node(parent, index)

    source = display_name(path)
    try:
        return yaml.load(read_text(path), Loader=NoAliasLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
        raise InputError(f"{source}: invalid YAML{where}: {getattr(exc, 'problem', None) or exc}") from None


def check_output_path(path: str | Path, inputs: tuple[str | Path, ...] = ()) -> None:
    """An output must not be a folder nor one of the command's inputs (that would destroy the input)."""
    if str(path) == STDIN:
        return
    target = Path(path)
    if target.is_dir():
        raise InputError(f"{target}: is a directory, expected a file to write")
    for source in inputs:
        if str(source) != STDIN and target.exists() and Path(source).exists() and target.samefile(source):
            raise InputError(f"{target}: is also an input of this command; write the output elsewhere")


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename.

    A reader never sees a half-written file and an interrupted write leaves the old file intact.
    """
    write_atomic_bytes(path, text.encode("utf-8"))


def check_png_path(path: str | Path, inputs: tuple[str | Path, ...] = ()) -> None:
    """A picture goes to a ``.png`` file that is new or already a PNG, so no other file is overwritten."""
    target = Path(path)
    check_output_path(target, inputs)
    if target.suffix.lower() != ".png":
        raise InputError(f"{target}: a picture is written as PNG; give a file name ending in .png")
    if target.exists() and target.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        raise InputError(f"{target}: exists and is not a PNG; refusing to overwrite it")


def write_atomic_bytes(path: str | Path, data: bytes) -> None:
    """Binary version of :func:`write_atomic`; writing through a symlink replaces the file it points to."""
    target = Path(os.path.realpath(path))
    check_output_path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot write ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, target.stat().st_mode & 0o777 if target.exists() else 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def append_lines(path: str | Path, lines: list[str]) -> None:
    """Append whole lines in one write; never truncates, and repairs a missing final newline first."""
    if not lines:
        return
    target = Path(os.path.realpath(path))
    check_output_path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    payload = "".join(line.rstrip("\n") + "\n" for line in lines)
    with open(target, "a+b") as handle:
        handle.seek(0, os.SEEK_END)
        if handle.tell() > 0:
            handle.seek(-1, os.SEEK_END)
            if handle.read(1) != b"\n":
                payload = "\n" + payload
        handle.write(payload.encode("utf-8"))
        handle.flush()
        os.fsync(handle.fileno())


def pretty_json(data: Any) -> str:
    """Indented JSON with short lists of numbers kept on one line (readable scene files)."""
    import re

    text = json.dumps(data, indent=2)
    number = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
    pattern = re.compile(r"\[\s*(" + number + r"(?:,\s*" + number + r")*)\s*\]")
    return pattern.sub(lambda m: "[" + ", ".join(p.strip() for p in m.group(1).split(",")) + "]", text) + "\n"
