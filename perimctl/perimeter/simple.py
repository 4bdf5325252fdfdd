"""Fits whose curve does not self-intersect (erratum PER-DEG20, thesis Sec. 3.1.3).

A high-degree interpolant (the thesis's degree 20) of a simple sample ring can loop where
the sample spacing is uneven. :func:`fit_simple` refits with intermediate samples on the
longest straight sample edges until the curve is simple, and reports the repair.

Examples
--------
>>> import perimctl as pc
>>> fit = pc.fit_simple(pc.circle(n=30), degree=3)
>>> fit.rounds, fit.added, fit.perimeter.is_simple
(0, 0, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .samples import PerimeterError
from .spline import Perimeter

__all__ = ["SimpleFit", "fit_simple"]


@dataclass(frozen=True)
class SimpleFit:
    """Result of :func:`fit_simple`.

    Attributes
    ----------
    perimeter : Perimeter
        A fit whose curve is simple (:attr:`Perimeter.is_simple`).
    rounds : int
        Refinement rounds needed (0: the plain fit was simple).
    added : int
        Intermediate samples added (points of the straight sample edges).
    """

    perimeter: Perimeter
    rounds: int
    added: int


def fit_simple(
    samples: ArrayLike,
    *,
    name: str = "P",
    degree: int = 20,
    n_calculated: int = 1000,
    max_rounds: int = 4,
    shrink: float = 0.7,
) -> SimpleFit:
    """Fit a perimeter whose curve does not self-intersect, adding samples if needed.

    A high-degree interpolant (Sec. 3.1.3, degree 20) of a simple sample ring
    can loop where the sample spacing is uneven (erratum PER-DEG20). If the
    plain fit loops, every edge longer than ``shrink**r`` times the longest
    edge gets equally spaced intermediate samples on the straight edge and the
    ring is refitted, for ``r = 1 .. max_rounds``. The repair is reported
    (``rounds``, ``added``), never silent.

    Raises
    ------
    PerimeterError
        The curve still loops after ``max_rounds`` rounds (or bad samples).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> side = np.linspace(0.0, 1.0, 8, endpoint=False)
    >>> ring = np.vstack([np.c_[4 * side, 0 * side], np.c_[4 + 0 * side, side],
    ...                   np.c_[4 - 4 * side, 1 + 0 * side], np.c_[0 * side, 1 - side]])
    >>> pc.Perimeter(ring, degree=20).is_simple
    False
    >>> fit = pc.fit_simple(ring, degree=20)
    >>> fit.perimeter.is_simple, fit.rounds, fit.added
    (True, 1, 16)
    """
    per = Perimeter(samples, name=name, degree=degree, n_calculated=n_calculated)
    if per.is_simple:
        return SimpleFit(per, 0, 0)
    p = per.samples
    nxt = np.roll(p, -1, axis=0)
    edge = np.linalg.norm(nxt - p, axis=1)
    for r in range(1, int(max_rounds) + 1):
        m = np.ceil(edge / (shrink**r * edge.max())).astype(int)
        idx = np.repeat(np.arange(p.shape[0]), m)
        w = (np.arange(idx.size) - np.repeat(np.cumsum(m) - m, m)) / m[idx]
        q = p[idx] + w[:, None] * (nxt[idx] - p[idx])
        per = Perimeter(q, name=name, degree=degree, n_calculated=n_calculated)
        if per.is_simple:
            return SimpleFit(per, r, int(idx.size - p.shape[0]))
    raise PerimeterError(
        name,
        f"the degree-{degree} curve self-intersects even after {max_rounds} rounds of "
        "intermediate samples",
    )
