"""What the hostile-input tests share: the one-error-line contract, a FIFO that cannot hang a test, and a
character device to aim inputs and outputs at."""

from __future__ import annotations

import os
import stat
import threading
from contextlib import contextmanager
from pathlib import Path

import pytest


def one_error_line(result, *expected: str, status: int = 2) -> str:
    """The single ``sceneman: error:`` line of a failed command (exit ``status``), holding every ``expected``
    text; never a traceback or an internal error."""
    assert result.exit_code == status, (result.exit_code, result.stdout[:300], result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sceneman: error: "), result.stderr
    assert "internal error" not in lines[0] and "Traceback" not in result.stderr
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


@contextmanager
def fifo_that_cannot_hang(path: Path):
    """A FIFO at ``path`` (made unless it exists). Should the command under test open it after all (a
    regression), a writer that connects and closes at once gives it an end of file, so that the test fails
    instead of hanging; at the end a waiting writer is released."""
    path = Path(path)
    if not path.exists():
        os.mkfifo(path)
    writer = threading.Thread(target=lambda: open(path, "wb").close(), daemon=True)
    writer.start()
    try:
        yield path
    finally:
        while writer.is_alive():  # a reader that opens and closes releases the writer
            os.close(os.open(path, os.O_RDONLY | os.O_NONBLOCK))
            writer.join(0.05)


def character_device() -> str:
    """A character device (on a shared machine /dev/null itself may have been clobbered)."""
    for path in ("/dev/null", "/dev/zero", "/dev/full"):
        if os.path.exists(path) and stat.S_ISCHR(os.stat(path).st_mode):
            return path
    pytest.skip("no character device found")
