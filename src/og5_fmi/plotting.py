"""Matplotlib helpers: a non-interactive backend and figures saved atomically."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

from og5_fmi.files import atomic_write_bytes

__all__ = [
    'figure_bytes', 'pyplot', 'save_figure'
]


def figure_bytes(fig, fmt: str = "png", dpi: int = 100) -> bytes:
    """A matplotlib figure rendered in ``fmt`` (then closed): what :func:`save_figure`
    writes."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def save_figure(fig, path: str | os.PathLike, dpi: int = 100) -> Path:
    """Save a matplotlib figure atomically (format from the suffix) and close it."""
    path = Path(path)
    return atomic_write_bytes(path, figure_bytes(fig, path.suffix.lstrip(".") or "png", dpi))


def pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        with contextlib.suppress(Exception):
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
