"""Old import path of the frame and closest-point kernels (now :mod:`perimctl._kernels.frames`).

Examples
--------
>>> from perimctl.perimeter._frames import _closest_at
>>> from perimctl._kernels.frames import _closest_at as moved
>>> _closest_at is moved
True
"""

from __future__ import annotations

from .._kernels.frames import (  # noqa: F401  (re-exported)
    FrameTables,
    _block_radii,
    _carry_many,
    _closest_at,
    _closest_many,
    _closest_near,
    _closest_near_many,
    _frame_at,
    _frames_many,
    _nearest_samples,
    _polish,
    _project_many,
    _project_near,
)
from .fasteval import _tables_of  # noqa: F401

__all__: list[str] = []
