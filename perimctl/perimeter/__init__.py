"""Perimeter representation (thesis Sec. 3.1): closed B-splines, shapes, sample
motion, merge and split, and the evolving set of perimeters.

Examples
--------
>>> import perimctl as pc
>>> pc.Perimeter(pc.circle(n=30), degree=3).name
'P'
"""

from __future__ import annotations

from . import shapes, spline
from .shapes import *  # noqa: F403
from .spline import *  # noqa: F403

__all__: list[str] = [*spline.__all__, *shapes.__all__]
