"""Perimeter representation (thesis Sec. 3.1): closed B-splines, shapes, sample
motion, merge and split, and the evolving set of perimeters.

Examples
--------
>>> import perimctl as pc
>>> pc.Perimeter(pc.circle(n=30), degree=3).name
'P'
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (  # noqa: F401
        basis,
        certificates,
        containment,
        evolving,
        fasteval,
        merge,
        motion,
        refit,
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

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        (
            "basis", "certificates", "containment", "evolving", "fasteval", "merge", "motion",
            "refit", "samples", "shapes", "simple", "spline", "split",
        ),
        (
            "spline", "certificates", "containment", "simple", "shapes", "motion", "merge",
            "split", "evolving", "fasteval",
        ),
    )  # fmt: skip
