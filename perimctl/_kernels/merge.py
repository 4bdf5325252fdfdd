"""Merge and split kernels: which perimeters may merge, which rings have gaps (compiled).

Two perimeters merge when their polygons come within the merge distance (thesis Sec.
3.1.4); a perimeter splits where consecutive samples are farther apart than ``delta``
(Sec. 3.1.4, the gaps). Both tests run over all perimeters of a step at once; these
kernels are the cheap, exact prefilters (bounding-box gaps, edge lengths) in front of
the GEOS predicates of :mod:`perimctl.perimeter.merge` and :mod:`perimctl.perimeter.split`.

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.merge import _box_candidates, _rings_with_gaps
>>> boxes = np.array([[0.0, 0.0, 1.0, 1.0], [1.2, 0.0, 2.0, 1.0], [5.0, 0.0, 6.0, 1.0]])
>>> _box_candidates(boxes, 0.5).tolist()
[True, True, False]
>>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
>>> _rings_with_gaps(square, np.array([0, 4]), 0.9).tolist()
[True]
"""

from __future__ import annotations

import numpy as np

from . import njit

__all__ = ["_box_candidates", "_rings_with_gaps"]


@njit
def _box_candidates(box, d):  # pragma: no cover
    """Whether box ``i`` (``xmin, ymin, xmax, ymax``) is within about ``d`` of another (compiled).

    The gap between two boxes (the larger of the ``x`` and ``y`` gaps) is a lower bound
    of the distance between anything inside them; boxes whose gap exceeds ``d`` plus a
    margin of ``1e-9 (1 + d + max |coordinate|)`` (above the rounding of the gap) hold no
    pair within ``d``.
    """
    n = box.shape[0]
    big = 0.0
    for i in range(n):
        for c in range(4):
            big = max(big, abs(box[i, c]))
    lim = d + 1e-9 * (1.0 + d + big)
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for j in range(i + 1, n):
            if out[i] and out[j]:
                continue
            gx = max(box[i, 0] - box[j, 2], box[j, 0] - box[i, 2])
            gy = max(box[i, 1] - box[j, 3], box[j, 1] - box[i, 3])
            if max(gx, gy) <= lim:
                out[i] = True
                out[j] = True
    return out


@njit
def _rings_with_gaps(pts, offsets, delta):  # pragma: no cover
    """Whether ring ``r`` (``pts[offsets[r] : offsets[r + 1]]``) has a gap (compiled).

    The test of :func:`find_gaps` (``sqrt(dx^2 + dy^2) > delta`` for some edge, the
    closing edge included), for many rings at once.
    """
    m = offsets.size - 1
    out = np.zeros(m, dtype=np.bool_)
    for r in range(m):
        o0 = offsets[r]
        n = offsets[r + 1] - o0
        for i in range(n):
            j = o0 + (i + 1) % n
            dx = pts[j, 0] - pts[o0 + i, 0]
            dy = pts[j, 1] - pts[o0 + i, 1]
            if np.sqrt(dx * dx + dy * dy) > delta:
                out[r] = True
                break
    return out
