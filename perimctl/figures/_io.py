"""Atomic file output for the figures and the report (temp file, then ``os.replace``)."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any

from ..sim.result import atomic_write_bytes

__all__ = ["save_figure", "write_json", "write_text"]


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 text atomically (creating the parent directory); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, text.encode("utf-8"))
    return path


def write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as indented JSON atomically; returns the path."""
    return write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def save_figure(fig, path: str | os.PathLike, *, dpi: int = 110) -> Path:
    """Render a matplotlib figure to PNG in memory, write it atomically and close it.

    The PNG carries no creation timestamp, so the same figure gives the same bytes.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path
