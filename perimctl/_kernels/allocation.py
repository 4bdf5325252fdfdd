"""Allocation kernels: the control-polygon bound on a perimeter's length (Sec. 3.3.5).

The exit-point swap decision (:func:`perimctl.decide_swap`) scores only the candidate
perimeters whose coverage efficiency can be the highest; an upper bound of each
candidate's length (Eq. 3.4) without sampling the curve is the length of its B-spline
control polygon (:func:`control_polygon_length`).

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.allocation import control_polygon_length
>>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
>>> control_polygon_length(square, 1)          # periodic (last == first): one closed lap
4.0
>>> control_polygon_length(square[:3], 3)      # too short to wrap: the open polygon
2.0
"""

from __future__ import annotations

import math

from . import njit

__all__ = ["control_polygon_length"]


@njit
def control_polygon_length(c, k):  # pragma: no cover - compiled
    """Length of the control polygon of a 2-D B-spline; one closed period if periodic.

    Parameters
    ----------
    c : ndarray, shape (m, 2), float64, C-contiguous
        B-spline coefficients.
    k : int
        Degree; the coefficients are periodic when ``c[m - k:] == c[:k]`` (and
        ``m - k >= 2``), and then only ``c[:m - k]`` closed into a ring is measured.
    """
    m = c.shape[0]
    wrap = m - k >= 2
    if wrap:
        for j in range(k):
            if c[m - k + j, 0] != c[j, 0] or c[m - k + j, 1] != c[j, 1]:
                wrap = False
                break
    n = m - k if wrap else m
    total = 0.0
    for i in range(n - 1):
        total += math.hypot(c[i + 1, 0] - c[i, 0], c[i + 1, 1] - c[i, 1])
    if wrap:
        total += math.hypot(c[0, 0] - c[n - 1, 0], c[0, 1] - c[n - 1, 1])
    return total
