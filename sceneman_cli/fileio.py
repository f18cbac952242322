"""Reading inputs (files or stdin) and writing outputs without ever losing what the user had."""

from __future__ import annotations

import json
import os
import stat
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sceneman_cli.errors import InputError

STDIN = "-"

# Input size caps: a scene or model file is kilobytes to a few megabytes; datasets and batches of many
# lines stay far below the larger cap. Anything bigger is refused before it is read.
MAX_INPUT_BYTES = 256 * 2**20
MAX_SCENE_BYTES = 32 * 2**20


def display_name(path: str | Path) -> str:
    return "<stdin>" if str(path) == STDIN else str(path)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):  # fmt: skip
        if test(mode):
            return name
    return "not a regular file"


def read_text(path: str | Path, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """Read a UTF-8 text file, or standard input for ``-``, of at most ``max_bytes``.

    Only regular files are read: a FIFO or a device such as ``/dev/zero`` would block or never end.
    """
    return _decoded(read_bytes(path, max_bytes), display_name(path))


def read_bytes(path: str | Path, max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file, or of standard input for ``-``, refusing more than ``max_bytes``."""
    if str(path) == STDIN:
        stream = getattr(sys.stdin, "buffer", None)
        if stream is None:  # a text-only stream (e.g. a test runner's)
            data = sys.stdin.read(max_bytes + 1).encode("utf-8", "surrogateescape")
        else:
            data = stream.read(max_bytes + 1)
        if len(data) > max_bytes:
            raise InputError(f"<stdin>: more than {max_bytes // 2**20} MiB of input; at most that is read")
        return data
    p = regular_file(path, max_bytes)
    try:
        with open(p, "rb") as handle:
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from None
    if len(data) > max_bytes:
        raise InputError(f"{p}: more than the {max_bytes // 2**20} MiB cap")
    return data


def regular_file(path: str | Path, max_bytes: int = MAX_INPUT_BYTES) -> Path:
    """``path`` if it is a regular file of at most ``max_bytes``; a FIFO, a device, a folder or a missing or
    larger file is an :class:`InputError` naming it. Call before handing a path to a library that opens it
    itself (OpenCV, numpy, PIL), so that nothing blocks on a FIFO or reads ``/dev/zero``."""
    p = Path(path)
    try:
        info = os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except OSError as exc:  # e.g. a symlink loop
        raise InputError(f"{p}: cannot read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{p}: is a directory, expected a file")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{p}: is {_kind(info.st_mode)}, expected a regular file")
    if info.st_size > max_bytes:
        raise InputError(f"{p}: {info.st_size / 2**20:.0f} MiB is more than the {max_bytes // 2**20} MiB cap")
    return p


def read_gzip_text(path: str | Path, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a gzip file (every member of a concatenated one), decompressed in chunks and
    refused past ``max_bytes`` of *output* (a small file of zeros can decompress to gigabytes)."""
    import zlib

    p = regular_file(path, max_bytes)
    chunks: list[bytes] = []
    total = 0

    def take(piece: bytes) -> None:
        nonlocal total
        chunks.append(piece)
        total += len(piece)
        if total > max_bytes:
            raise InputError(f"{p}: decompresses to more than the {max_bytes // 2**20} MiB cap")

    inflater, fed = zlib.decompressobj(wbits=31), False  # 31: a gzip header and trailer
    try:
        with open(p, "rb") as handle:
            while block := handle.read(2**16):
                while block:
                    fed = True
                    take(inflater.decompress(block, max_bytes + 1 - total))
                    if inflater.eof:  # one member ends; another may follow
                        take(inflater.flush())
                        block = inflater.unused_data
                        inflater, fed = zlib.decompressobj(wbits=31), False
                    else:
                        block = inflater.unconsumed_tail
    except zlib.error as exc:
        raise InputError(f"{p}: not a valid gzip file ({exc})") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror or exc})") from None
    if fed or not chunks:
        raise InputError(f"{p}: not a valid gzip file (the compressed stream is truncated)")
    return _decoded(b"".join(chunks), str(p))


class LineReader:
    """The lines of a regular file, or of stdin for ``-``, one at a time (never the whole input in
    memory), with the same checks and cap as :func:`read_bytes`; ``sha256`` is of every byte read."""

    def __init__(self, path: str | Path, max_bytes: int = MAX_INPUT_BYTES):
        import hashlib

        self.source = display_name(path)
        self.path = None if str(path) == STDIN else regular_file(path, max_bytes)
        self.max_bytes = max_bytes
        self._hash = hashlib.sha256()

    @property
    def sha256(self) -> str:
        return self._hash.hexdigest()

    def __iter__(self):
        """Yields (line number, text of the line without its newline)."""
        if self.path is None:
            stream = getattr(sys.stdin, "buffer", None)
            lines = stream if stream is not None else (
                line.encode("utf-8", "surrogateescape") for line in sys.stdin
            )  # fmt: skip
            yield from self._lines(lines)
            return
        try:
            with open(self.path, "rb") as handle:
                yield from self._lines(handle)
        except OSError as exc:
            raise InputError(f"{self.path}: cannot read ({exc.strerror})") from None

    def _lines(self, lines):
        total = 0
        for number, raw in enumerate(lines, start=1):
            total += len(raw)
            if total > self.max_bytes:
                raise InputError(f"{self.source}: more than the {self.max_bytes // 2**20} MiB cap")
            self._hash.update(raw)
            yield number, _decoded(raw, f"{self.source}:{number}").rstrip("\r\n")


def _decoded(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{source}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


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
    text = read_text(path, MAX_SCENE_BYTES)
    try:
        return yaml.load(text, Loader=NoAliasLoader)  # noqa: S506 (a SafeLoader subclass)
    except RecursionError:
        raise InputError(f"{source}: YAML nested too deeply") from None
    except ValueError as exc:  # a number of thousands of digits, a date such as 2024-13-45
        raise InputError(f"{source}: invalid YAML: {str(exc).split(';')[0]}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
        raise InputError(f"{source}: invalid YAML{where}: {getattr(exc, 'problem', None) or exc}") from None


def check_output_path(path: str | Path, inputs: tuple[str | Path, ...] = (), stdout: bool = True) -> None:
    """Refuse an output that would destroy something: a folder, a device/FIFO, or an input of the command
    (pass every file the command reads, not the folders they were found in).

    Also checks that the output's folder can be written, so that a bad path fails before any work.
    ``stdout=False`` is for outputs that have no standard-output form: ``-`` is then refused rather than
    written as a file named ``-``.
    """
    if str(path) == STDIN:
        if not stdout:
            raise InputError("-: this output is written to a file, not to standard output; give a file name")
        return
    target = Path(path)
    resolved = os.path.realpath(target)
    if target.is_dir():
        raise InputError(f"{target}: is a directory, expected a file to write")
    try:
        mode = os.stat(resolved).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise InputError(f"{target}: cannot write ({exc.strerror or exc})") from None
    if mode is not None and not stat.S_ISREG(mode):
        raise InputError(f"{target}: is {_kind(mode)}; refusing to replace it with a regular file")
    for source in inputs:
        if str(source) == STDIN:
            continue
        same = os.path.realpath(source) == resolved or (
            mode is not None and Path(source).exists() and os.path.samefile(resolved, source)
        )
        if same:
            raise InputError(f"{target}: is also an input of this command; write the output elsewhere")
    folder = Path(resolved).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise InputError(f"{target}: cannot write ({folder} is not a folder)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{target}: cannot write (no permission in {folder})")


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename.

    A reader never sees a half-written file and an interrupted write leaves the old file intact.
    """
    write_atomic_bytes(path, text.encode("utf-8"))


def check_output_format(path: str | Path, suffixes: tuple[str, ...], what: str) -> None:
    """An output written as ``what`` (e.g. "YAML") goes to a file named for it (``suffixes``, lower case), so
    that ``-o camera.json`` does not quietly hold YAML; ``-`` (standard output) is the caller's to allow."""
    if str(path) == STDIN:
        return
    if Path(path).suffix.lower() not in suffixes:
        raise InputError(f"{path}: this output is {what}; give a file name ending in {' or '.join(suffixes)}")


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
    write_atomic_pieces(path, (data,))


def _new_temporary_file(target: Path) -> tuple[int, Path]:
    """A new, empty file beside ``target`` that only its owner may read, open for writing: what
    ``tempfile.mkstemp`` makes, without importing ``tempfile`` (and ``random``) at every start."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    while True:
        path = target.parent / f".{target.name}.{os.urandom(6).hex()}.tmp"
        try:
            return os.open(path, flags, 0o600), path
        except FileExistsError:
            continue


def write_atomic_pieces(path: str | Path, pieces: Iterable[bytes]) -> None:
    """:func:`write_atomic_bytes` of the bytes ``pieces`` make, written as they come (a long output need
    not be held whole)."""
    target = Path(os.path.realpath(path))
    check_output_path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = _new_temporary_file(target)
    except OSError as exc:
        raise InputError(f"{target}: cannot write ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            for piece in pieces:
                handle.write(piece)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, target.stat().st_mode & 0o777 if target.exists() else 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[None]:
    """Hold an exclusive lock (``flock``) on ``folder`` itself, so that several processes that read, decide
    and write in it (deduplicating ingests, recording sessions claiming numbers) take turns. No lock file
    is left behind; closing the descriptor releases the lock, whatever ends the process."""
    import fcntl

    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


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


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output; a closed standard output (``>&-``) is an :class:`InputError`,
    never a silent success."""
    _to_stdout(lambda stream: stream.write(text))


def write_stdout_pieces(pieces: Iterable[bytes]) -> None:
    """Write the UTF-8 ``pieces`` to standard output as they come, as :func:`write_stdout` writes text."""

    def write(stream) -> None:
        buffer = getattr(stream, "buffer", None)
        if buffer is not None:
            stream.flush()  # what was written as text goes first
        for piece in pieces:
            if buffer is not None:
                buffer.write(piece)
            else:
                stream.write(piece.decode())

    _to_stdout(write)


def _to_stdout(write) -> None:
    stream = sys.stdout
    try:
        if stream is None:
            raise OSError(9, "Bad file descriptor")
        write(stream)
        stream.flush()
    except BrokenPipeError:
        raise
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise InputError(
            f"<stdout>: cannot write the output ({reason}); redirect it or use -o FILE"
        ) from None


def emit(data: Any, fmt: str = "json", dest: str | Path | None = None) -> None:
    """Every answer a command gives, printed or written: ``fmt`` "json" (indented), "line" (one line, what a
    batch prints per query), "jsonl" (``data`` a list: a record per line) or "scene" (:func:`pretty_json`);
    ``data`` that is already text (a TSV, say) goes as it is. ``dest`` None or "-" is standard output,
    anything else a file written atomically. A non-finite number, which JSON cannot hold, is never written."""

    encode = {
        "json": lambda: json.dumps(data, indent=2, allow_nan=False) + "\n",
        "line": lambda: json.dumps(data, allow_nan=False) + "\n",
        "jsonl": lambda: "".join(json.dumps(record, allow_nan=False) + "\n" for record in data),
        "scene": lambda: pretty_json(data, finite=True),
    }[fmt]
    try:
        text = data if isinstance(data, str) else encode()
    except ValueError:
        raise InputError("the answer holds a number JSON cannot (NaN or infinity)") from None
    if dest is None or str(dest) == "-":
        write_stdout(text)
    else:
        write_atomic(dest, text)


def emit_pieces(pieces: Iterable[bytes], dest: str | Path | None = None) -> None:
    """An answer already encoded as UTF-8 pieces (a long TSV, say), written as they come: to standard
    output for ``dest`` None or "-", as :func:`emit` writes it, anything else a file written atomically."""
    if dest is None or str(dest) == "-":
        write_stdout_pieces(pieces)
    else:
        write_atomic_pieces(dest, pieces)


def pretty_json(data: Any, finite: bool = False) -> str:
    """Indented JSON with lists of numbers kept on one line (readable scene files); strings are untouched.
    ``finite``: a NaN or infinity is a ValueError, as ``json.dumps(allow_nan=False)`` makes it."""
    import math

    def plain_number(value: Any) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)

    def encode(value: Any, pad: str) -> str:
        inner = pad + "  "
        if isinstance(value, dict) and value:
            items = (f"{inner}{json.dumps(str(k))}: {encode(v, inner)}" for k, v in value.items())
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(value, (list, tuple)) and value:
            if all(plain_number(v) for v in value):
                return "[" + ", ".join(json.dumps(v) for v in value) + "]"
            return "[\n" + ",\n".join(inner + encode(v, inner) for v in value) + "\n" + pad + "]"
        return json.dumps(value, allow_nan=not finite)

    return encode(data, "") + "\n"
