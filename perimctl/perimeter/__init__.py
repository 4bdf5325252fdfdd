"""Perimeter representation (thesis Sec. 3.1): closed B-splines, shapes, sample
motion, merge and split, and the evolving set of perimeters.

Examples
--------
>>> import perimctl as pc
>>> pc.Perimeter(pc.circle(n=30), degree=3).name
'P'
"""

from __future__ import annotations

from . import (  # noqa: F401
    certificates,
    containment,
    evolving,
    fasteval,
    merge,
    motion,
    samples,
    shapes,
    simple,
    spline,
    split,
)
from .certificates import *  # noqa: F403
from .containment import *  # noqa: F403
from .evolving import *  # noqa: F403
from .fasteval import *  # noqa: F403
from .merge import *  # noqa: F403
from .motion import *  # noqa: F403
from .shapes import *  # noqa: F403
from .simple import *  # noqa: F403
from .spline import *  # noqa: F403
from .split import *  # noqa: F403

__all__: list[str] = [
    *spline.__all__,
    *certificates.__all__,
    *containment.__all__,
    *simple.__all__,
    *shapes.__all__,
    *motion.__all__,
    *merge.__all__,
    *split.__all__,
    *evolving.__all__,
    *fasteval.__all__,
]
