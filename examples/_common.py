"""Helpers shared by the example scripts: where to write, and a check that can fail."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")


def out_dir() -> Path:
    """The output folder: the first command-line argument, else ``runs/examples``."""
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/examples")
    path.mkdir(parents=True, exist_ok=True)
    return path


def save(fig, path: Path) -> None:
    """Write a figure atomically (temp file in the same folder, then rename)."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}.png")
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, path)


def check(ok: bool, what: str) -> None:
    """Print the measured claim; exit non-zero when it does not hold."""
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok:
        raise SystemExit(1)
