"""Learning-environment kernels: the per-robot features of :mod:`perimctl.envs.observation`.

* :func:`ring_geometry` -- boundary points, centre, mean radius and polygon length of a
  stack of perimeters (once per perimeter update);
* :func:`slot_features` -- each robot's nearest perimeters and their features: the
  perimeters are ranked by centre distance minus mean radius, the ``C`` best are measured
  exactly against their boundary points and the ``K`` nearest of those, nearest first,
  fill the robot's slots. O(R (P log P + C M)) for R robots, P perimeters of M points;
* :func:`sector_means` -- mean idleness of the own perimeter in sectors that start at
  each robot's reference point.
"""

from __future__ import annotations

import math

import numpy as np

from . import njit

__all__ = ["ring_geometry", "sector_means", "slot_features"]


@njit
def ring_geometry(calc, pts, centre, rad, length):  # pragma: no cover - compiled
    """For ``calc`` (k, n, 2) closed sample rings (n >= M): ``pts`` (k, M, 2) every
    ``n / M``-th sample, ``centre`` (k, 2) and ``rad`` (k,) their mean and mean distance
    from it, ``length`` (k,) the closed polygon's length through all ``n`` samples."""
    k, n = calc.shape[0], calc.shape[1]
    M = pts.shape[1]
    for q in range(k):
        cx, cy = 0.0, 0.0
        for m in range(M):
            i = (m * n) // M
            pts[q, m, 0], pts[q, m, 1] = calc[q, i, 0], calc[q, i, 1]
            cx += calc[q, i, 0]
            cy += calc[q, i, 1]
        cx /= M
        cy /= M
        r = 0.0
        for m in range(M):
            dx, dy = pts[q, m, 0] - cx, pts[q, m, 1] - cy
            r += math.sqrt(dx * dx + dy * dy)
        centre[q, 0], centre[q, 1], rad[q] = cx, cy, r / M
        L = 0.0
        for i in range(n):
            j = i + 1 if i + 1 < n else 0
            dx, dy = calc[q, j, 0] - calc[q, i, 0], calc[q, j, 1] - calc[q, i, 1]
            L += math.sqrt(dx * dx + dy * dy)
        length[q] = L


@njit
def slot_features(xy, pts, centre, rad, n_cand, length, counts, idle_mean, own, scales,
                  slot_j, block):  # pragma: no cover - compiled  # fmt: skip
    """Fill ``slot_j`` (R, K) perimeter indices (-1: empty) and ``block`` (R, K, 8) the
    slot features of :mod:`perimctl.envs.observation` (zeros for an empty slot).

    ``xy`` (R, 2) positions; ``pts`` (P, M, 2), ``centre`` (P, 2), ``rad``, ``length``,
    ``counts``, ``idle_mean`` (P,) of the perimeters; ``own`` (R,) each robot's perimeter
    index (-1: none); ``scales`` = (length scale, idleness scale); ``n_cand``: perimeters
    measured exactly per robot. Ties keep the lower index (stable sorts).
    """
    R, K = slot_j.shape
    P, M = pts.shape[0], pts.shape[1]
    C = min(P, n_cand)
    Ls, Is = scales[0], scales[1]
    slot_j[:, :] = -1
    block[:, :, :] = 0.0
    cand = np.empty(C, dtype=np.int64)
    key = np.empty(C)
    dist = np.empty(C)
    vec = np.empty((C, 2))
    order = np.empty(C, dtype=np.int64)
    for r in range(R):
        x, y = xy[r, 0], xy[r, 1]
        # the C best by centre distance minus mean radius (insertion: ties keep the lower
        # index)
        n = 0
        for j in range(P):
            dx, dy = x - centre[j, 0], y - centre[j, 1]
            v = math.sqrt(dx * dx + dy * dy) - rad[j]
            if n == C and v >= key[C - 1]:
                continue
            i = n if n < C else C - 1
            while i > 0 and key[i - 1] > v:
                if i < C:
                    key[i], cand[i] = key[i - 1], cand[i - 1]
                i -= 1
            key[i], cand[i] = v, j
            if n < C:
                n += 1
        for c in range(C):
            j = cand[c]
            best, bm = np.inf, 0
            for m in range(M):
                dx, dy = pts[j, m, 0] - x, pts[j, m, 1] - y
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best, bm = d2, m
            dist[c] = math.sqrt(best)
            vec[c, 0], vec[c, 1] = pts[j, bm, 0] - x, pts[j, bm, 1] - y
        # the candidates by exact distance (stable insertion sort; ties: the lower index)
        for c in range(C):
            i = c
            while i > 0 and (dist[order[i - 1]] > dist[c] or (
                    dist[order[i - 1]] == dist[c] and cand[order[i - 1]] > cand[c])):
                order[i] = order[i - 1]
                i -= 1
            order[i] = c
        for k in range(min(K, C)):
            c = order[k]
            j = cand[c]
            slot_j[r, k] = j
            block[r, k, 0] = 1.0
            block[r, k, 1] = vec[c, 0] / Ls
            block[r, k, 2] = vec[c, 1] / Ls
            block[r, k, 3] = dist[c] / Ls
            block[r, k, 4] = length[j] / Ls
            block[r, k, 5] = counts[j]
            block[r, k, 6] = idle_mean[j] / Is
            block[r, k, 7] = 1.0 if j == own[r] else 0.0


@njit
def sector_means(idle, own, params, idle_scale, out):  # pragma: no cover - compiled
    """``out`` (R, S): mean idleness of robot ``r``'s perimeter ``own[r]`` (row of
    ``idle`` (P, M); -1: zeros) in ``S`` equal sectors of its ``M`` points, the first from
    the point at or before parameter ``params[r]`` (NaN: parameter 0), divided by
    ``idle_scale``."""
    R, S = out.shape
    M = idle.shape[1]
    per = M // S
    for r in range(R):
        p = own[r]
        if p < 0:
            for s in range(S):
                out[r, s] = 0.0
            continue
        u = params[r]
        shift = 0 if not math.isfinite(u) else math.floor((u % 1.0) * M) % M
        for s in range(S):
            acc = 0.0
            for m in range(per):
                acc += idle[p, (shift + s * per + m) % M]
            out[r, s] = acc / per / idle_scale
