"""What every picture shares: matplotlib on the Agg backend (files only, no display), imported on first
use, and figures written atomically as PNG."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path: Path, dpi: int, tight: bool = False) -> None:
    """Write ``fig`` to ``path`` as a PNG atomically (``tight``: cropped to what is drawn), and close it."""
    import io

    from sceneman_cli.fileio import write_atomic_bytes

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight" if tight else None)
    pyplot().close(fig)
    write_atomic_bytes(path, buffer.getvalue())
