"""Tracking-controller design and verification (thesis Sec. 3.3.4, Eq. 3.8-3.26).

* :mod:`~perimctl.control.gains` -- the runtime (pure numpy) gain schedule, tracking error and
  control law the simulator calls for every robot and step;
"""

from __future__ import annotations

from . import gains
from .gains import *  # noqa: F403

__all__: list[str] = [*gains.__all__]
