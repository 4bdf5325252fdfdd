"""Boundary-idleness kernel: which boundary points some robot sees (within its field of view).

Called by :mod:`perimctl.sim.idleness`. Robots are binned on a square grid of the view
radius (sorted bin keys, binary search), so each point checks the robots of its 3 x 3
bins: O((M + R) log R) for M points and R robots instead of O(M R).
"""

from __future__ import annotations

import math

import numpy as np

from . import njit

__all__ = ["seen_points"]


@njit
def _seen(points, robots, radius, out):  # pragma: no cover - compiled
    n_r = robots.shape[0]
    out[:] = False
    if n_r == 0:
        return
    inv = 1.0 / radius
    x0, y0 = robots[0, 0], robots[0, 1]
    for i in range(n_r):
        x0 = min(x0, robots[i, 0])
        y0 = min(y0, robots[i, 1])
    big = np.int64(1) << 31
    keys = np.empty(n_r, dtype=np.int64)
    for i in range(n_r):
        ix = np.int64(math.floor((robots[i, 0] - x0) * inv))
        iy = np.int64(math.floor((robots[i, 1] - y0) * inv))
        keys[i] = ix * big + iy
    order = np.argsort(keys, kind="mergesort")
    sk = keys[order]
    r2 = radius * radius
    for m in range(points.shape[0]):
        px, py = points[m, 0], points[m, 1]
        fx = math.floor((px - x0) * inv)
        fy = math.floor((py - y0) * inv)
        if fx < -1.0 or fy < -1.0 or fx > 2.0e9 or fy > 2.0e9:
            continue  # farther than one bin below every robot: nobody sees it
        ix, iy = np.int64(fx), np.int64(fy)
        hit = False
        for dx in range(-1, 2):
            if hit:
                break
            for dy in range(-1, 2):
                key = (ix + dx) * big + (iy + dy)
                j = np.searchsorted(sk, key)
                while j < n_r and sk[j] == key:
                    r = order[j]
                    ex, ey = robots[r, 0] - px, robots[r, 1] - py
                    if ex * ex + ey * ey <= r2:
                        hit = True
                        break
                    j += 1
                if hit:
                    break
        out[m] = hit


def seen_points(points: np.ndarray, robots: np.ndarray, radius: float) -> np.ndarray:
    """Boolean ``(M,)``: point ``m`` is within ``radius`` of at least one robot ``(R, 2)``."""
    out = np.zeros(points.shape[0], dtype=np.bool_)
    _seen(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(robots, dtype=np.float64), float(radius), out,
    )  # fmt: skip
    return out
