"""Learning-environment kernels: the per-robot features of :mod:`perimctl.envs.observation`.

* :func:`ring_geometry` -- boundary points, centre, mean radius and polygon length of a
  stack of perimeters (once per perimeter update);
* :func:`features` -- every robot's feature vector: its own pose, phase and errors; its
  nearest perimeters (ranked by centre distance minus mean radius, the ``C`` best
  measured exactly against their boundary points, the ``K`` nearest of those, nearest
  first) and their features; the mean idleness of its own perimeter in sectors that start
  at its reference point. O(R (P C + C M)) for R robots and P perimeters of M points.
"""

from __future__ import annotations

import math

import numpy as np

from . import njit

__all__ = ["features", "ring_geometry"]


@njit
def ring_geometry(calc, rows, pts, centre, rad, length):  # pragma: no cover - compiled
    """For the closed sample rings ``calc[rows[q]]`` (``calc`` (m, n, 2), n >= M):
    ``pts[q]`` (M, 2) every ``n / M``-th sample, ``centre[q]`` and ``rad[q]`` their mean and
    mean distance from it, ``length[q]`` the closed polygon's length through all ``n``
    samples."""
    n = calc.shape[1]
    M = pts.shape[1]
    for q in range(rows.shape[0]):
        g = rows[q]
        cx, cy = 0.0, 0.0
        for m in range(M):
            i = (m * n) // M
            pts[q, m, 0], pts[q, m, 1] = calc[g, i, 0], calc[g, i, 1]
            cx += calc[g, i, 0]
            cy += calc[g, i, 1]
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
            dx, dy = calc[g, j, 0] - calc[g, i, 0], calc[g, j, 1] - calc[g, i, 1]
            L += math.sqrt(dx * dx + dy * dy)
        length[q] = L


@njit
def features(poses, phase, errors, params, own, pts, centre, rad, length, counts, idle,
             n_cand, scales, out, slot_j):  # pragma: no cover - compiled  # fmt: skip
    """Fill ``out`` (R, D) with the feature vectors of :mod:`perimctl.envs.observation`
    and ``slot_j`` (R, K) with the slots' perimeter indices (-1: an empty slot).

    ``poses`` (R, 3), ``phase`` (R,) codes, ``errors`` (R, 3) (NaN: not tracking),
    ``params`` (R,) reference parameters, ``own`` (R,) each robot's perimeter index (-1:
    none); ``pts`` (P, M, 2), ``centre`` (P, 2), ``rad``, ``length``, ``counts`` (P,) of
    the perimeters and ``idle`` (P, M) their points' idleness; ``n_cand``: perimeters
    measured exactly per robot; ``scales`` = (length scale, idleness scale). Ties keep the
    lower perimeter index.
    """
    R, K = slot_j.shape
    D = out.shape[1]
    P, M = pts.shape[0], pts.shape[1]
    S = D - 10 - 8 * K
    C = min(P, n_cand)
    Ls, Is = scales[0], scales[1]
    idle_mean = np.zeros(P)
    for j in range(P):
        acc = 0.0
        for m in range(M):
            acc += idle[j, m]
        idle_mean[j] = acc / M
    cand = np.empty(max(C, 1), dtype=np.int64)
    key = np.empty(max(C, 1))
    dist = np.empty(max(C, 1))
    vec = np.empty((max(C, 1), 2))
    order = np.empty(max(C, 1), dtype=np.int64)
    for r in range(R):
        for q in range(D):
            out[r, q] = 0.0
        x, y, th = poses[r, 0], poses[r, 1], poses[r, 2]
        out[r, 0], out[r, 1] = x / Ls, y / Ls
        out[r, 2], out[r, 3] = math.cos(th), math.sin(th)
        code = min(max(int(phase[r]), 0), 2)
        out[r, 4 + code] = 1.0
        for q in range(3):
            e = errors[r, q]
            out[r, 7 + q] = e if math.isfinite(e) else 0.0
        for k in range(K):
            slot_j[r, k] = -1
        # the C best by centre distance minus mean radius (insertion: ties keep the
        # lower index)
        n = 0
        for j in range(P):
            dx, dy = x - centre[j, 0], y - centre[j, 1]
            v = math.sqrt(dx * dx + dy * dy) - rad[j]
            if n == C and v >= key[C - 1]:
                continue
            i = n if n < C else C - 1
            while i > 0 and key[i - 1] > v:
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
        # the candidates by exact distance (insertion sort; ties: the lower index)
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
            b = 10 + 8 * k
            out[r, b] = 1.0
            out[r, b + 1] = vec[c, 0] / Ls
            out[r, b + 2] = vec[c, 1] / Ls
            out[r, b + 3] = dist[c] / Ls
            out[r, b + 4] = length[j] / Ls
            out[r, b + 5] = counts[j]
            out[r, b + 6] = idle_mean[j] / Is
            out[r, b + 7] = 1.0 if j == own[r] else 0.0
        # sectors of the own perimeter, the first from the point at or before the
        # reference parameter (NaN: parameter 0)
        p = own[r]
        if p >= 0 and S > 0:
            u = params[r]
            shift = 0 if not math.isfinite(u) else math.floor((u % 1.0) * M) % M
            per = M // S
            for s in range(S):
                acc = 0.0
                for m in range(per):
                    acc += idle[p, (shift + s * per + m) % M]
                out[r, D - S + s] = acc / per / Is
