"""``python -m perimctl.figures``: see :mod:`perimctl.figures._cli` (``make figures``)."""

from __future__ import annotations

from ._cli import main

if __name__ == "__main__":
    raise SystemExit(main())
