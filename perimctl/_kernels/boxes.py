"""Box kernels: which positions lie in which axis-aligned boxes (compiled).

The hazard-exposure record (:mod:`perimctl.sim.exposure`) asks, for a batch of rows of
team positions, which position lies in which region's bounding box (its prefilter in
front of the exact GEOS distance test). :func:`points_in_boxes` answers with a sorted
sweep: the boxes sorted by their left edge, each robot's positions over the batch bound
by one box, and only the boxes whose left edge lies within the widest box's width of that
box compared; every candidate position is then compared with the box exactly.

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.boxes import points_in_boxes
>>> pos = np.array([[[0.5, 0.5], [3.0, 0.0]]])          # one row, two robots
>>> boxes = np.array([[0.0, 0.0, 1.0, 1.0], [2.0, -1.0, 3.0, 1.0]])
>>> li, pj = points_in_boxes(pos, boxes)
>>> li.tolist(), pj.tolist()                             # (row * R + robot, box)
([0, 1], [0, 1])
"""

from __future__ import annotations

import numpy as np

from . import njit

__all__ = ["_points_in_boxes", "points_in_boxes"]


def points_in_boxes(pos: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(row * R + robot, box)`` of every position ``pos (n, R, 2)`` in a closed box
    ``boxes (P, 4)`` (``xmin, ymin, xmax, ymax``), robot by robot.

    A position on a box's edge is in it. :func:`_points_in_boxes` with the boxes' order by
    left edge from numpy (a sort inside the kernel would compile numba's own, seconds of a
    fresh checkout's first run).
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    boxes = np.ascontiguousarray(boxes, dtype=np.float64).reshape(-1, 4)
    order = np.argsort(boxes[:, 0], kind="stable").astype(np.int64, copy=False)
    return _points_in_boxes(pos, boxes, order)


@njit
def _points_in_boxes(pos, boxes, order):  # pragma: no cover
    """:func:`points_in_boxes` (compiled), ``order`` sorting the boxes by left edge.

    Box ``j`` can hold a position of robot ``r`` only if it meets the box of ``r``'s
    ``n`` positions; its left edge then lies in ``[x0 - W, x1]`` (``x0, x1`` that box's
    ``x`` range, ``W`` the widest box; searched with a margin above the rounding of the
    widths), found by two binary searches in the sorted left edges. Two passes: count,
    then fill.
    """
    n, R = pos.shape[0], pos.shape[1]
    P = boxes.shape[0]
    left = np.empty(P)
    width = 0.0
    big = 0.0
    for t in range(P):
        j = order[t]
        left[t] = boxes[j, 0]
        width = max(width, boxes[j, 2] - boxes[j, 0])
        big = max(big, abs(boxes[j, 0]), abs(boxes[j, 2]))
    margin = 1e-9 * (1.0 + width + big)
    li = np.empty(0, dtype=np.int64)
    pj = np.empty(0, dtype=np.int64)
    for fill in range(2):
        k = 0
        for r in range(R):
            x0 = x1 = pos[0, r, 0]
            y0 = y1 = pos[0, r, 1]
            for i in range(1, n):
                x0 = min(x0, pos[i, r, 0])
                x1 = max(x1, pos[i, r, 0])
                y0 = min(y0, pos[i, r, 1])
                y1 = max(y1, pos[i, r, 1])
            a = np.searchsorted(left, x0 - width - margin, side="left")
            b = np.searchsorted(left, x1, side="right")
            for t in range(a, b):
                j = order[t]
                if boxes[j, 2] < x0 or boxes[j, 3] < y0 or boxes[j, 1] > y1:
                    continue
                for i in range(n):
                    x, y = pos[i, r, 0], pos[i, r, 1]
                    inside = x >= boxes[j, 0] and x <= boxes[j, 2]
                    if inside and y >= boxes[j, 1] and y <= boxes[j, 3]:
                        if fill:
                            li[k] = i * R + r
                            pj[k] = j
                        k += 1
        if not fill:
            li = np.empty(k, dtype=np.int64)
            pj = np.empty(k, dtype=np.int64)
    return li, pj
