"""Frame and closest-point kernels of stacked perimeters (compiled, one query at a time).

A :class:`~perimctl.perimeter.fasteval.PerimeterBatch` stores every knot interval of
every perimeter in its local power form ``P(u) = sum_q A[i, q] z^q``,
``z = (u - m_i) / r_i`` (the B-spline of Eq. 3.3 as one polynomial per interval); the
kernels read it through the record :class:`FrameTables` (built in one place,
:meth:`~perimctl.perimeter.fasteval.PerimeterBatch.kernel_tables`):

* ``key`` (T,): left breakpoint of every interval, shifted by ``2 s`` for slot ``s``
  (so one sorted search finds the interval of ``(s, u)``);
* ``mid``, ``inv_half`` (T,): interval midpoints and inverse half-widths;
* ``power`` (T, k + 1, 2): the power coefficients;
* ``unit``: True when every knot vector has period ``[0, 1)``; else ``t0``, ``period`` (S,);
* ``calc`` (S, N, 2): the calculated samples ``P(j / N)`` of every slot (start of the
  closest-point search), and ``radii`` (S, B): the radii of their blocks of ``isqrt(N)``
  consecutive samples about the block's middle sample (:func:`_block_radii`), which
  prune the search exactly.

:func:`_frame_at` evaluates point, ``P_u`` and ``P_uu`` by Horner's rule with
derivatives (the feed-forward of Eq. 3.23-3.24 needs them). The closest point of a
curve (Sec. 3.1.3.1) has one algorithm, :func:`_polish`: safeguarded Newton steps on
``(P(u) - q) . P_u(u) = 0``, each limited to one calculated-sample spacing, stopping once
a step is below ``tol``; it starts from the ``candidates`` nearest calculated samples
(:func:`_closest_at`, exact block-pruned search; the closest result wins) or from the
nearest calculated sample within a window about a guess (:func:`_closest_near`).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.perimeter.fasteval import SplineTables
>>> per = pc.Perimeter(pc.circle(n=40, radius=2.0), degree=5)
>>> u, d = SplineTables().batch([per]).closest_point(np.array([0]), np.array([[3.0, 0.0]]))
>>> round(float(d[0]), 9)
1.0
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import njit

__all__ = [
    "FrameTables",
    "_block_radii",
    "_carry_many",
    "_closest_at",
    "_closest_many",
    "_closest_near",
    "_closest_near_many",
    "_frame_at",
    "_frames_many",
    "_nearest_samples",
    "_polish",
    "_project_near",
]


class FrameTables(NamedTuple):
    """The arrays of a batch of perimeters, as the kernels read them (module docstring).

    A tuple: the kernels of other modules index it (``tab[:7]``, ``tab[7]``).
    """

    key: np.ndarray
    mid: np.ndarray
    inv_half: np.ndarray
    power: np.ndarray
    unit: bool
    t0: np.ndarray
    period: np.ndarray
    calc: np.ndarray
    radii: np.ndarray


@njit
def _frame_at(tab, s, u):  # pragma: no cover - compiled
    """``(px, py, d1x, d1y, d2x, d2y)`` of slot ``s`` at parameter ``u`` (any real ``u``)."""
    key, mid, inv_half, power, unit, t0, period = tab[:7]
    if unit:
        uu = u % 1.0
    else:
        uu = t0[s] + (u - t0[s]) % period[s]
    gi = np.searchsorted(key, uu + 2.0 * s, side="right") - 1
    ih = inv_half[gi]
    z = (uu - mid[gi]) * ih
    kp1 = power.shape[1]
    px, py = power[gi, kp1 - 1, 0], power[gi, kp1 - 1, 1]
    ax = ay = bx = by = 0.0  # first and half second z-derivatives (Horner with derivatives)
    for q in range(kp1 - 2, -1, -1):
        bx, by = bx * z + ax, by * z + ay
        ax, ay = ax * z + px, ay * z + py
        px, py = px * z + power[gi, q, 0], py * z + power[gi, q, 1]
    ih2 = 2.0 * ih * ih
    return px, py, ax * ih, ay * ih, bx * ih2, by * ih2


@njit
def _block_radii(calc):  # pragma: no cover - compiled
    """Radii (S, B) of the blocks of ``m = isqrt(N)`` consecutive calculated samples.

    Block ``b`` holds samples ``b m .. min(b m + m, N) - 1``; its representative is its
    middle sample ``(first + last) // 2`` and its radius the largest distance from the
    representative to a member.
    """
    n_slots, n = calc.shape[0], calc.shape[1]
    m = max(1, int(math.sqrt(n)))  # = isqrt(n) (exact below 2**52)
    n_blocks = (n + m - 1) // m
    out = np.zeros((n_slots, n_blocks))
    for s in range(n_slots):
        for b in range(n_blocks):
            first, last = b * m, min(b * m + m, n) - 1
            rep = (first + last) // 2
            r2 = 0.0
            for j in range(first, last + 1):
                dx, dy = calc[s, j, 0] - calc[s, rep, 0], calc[s, j, 1] - calc[s, rep, 1]
                r2 = max(r2, dx * dx + dy * dy)
            r = math.sqrt(r2)
            out[s, b] = r
    return out


@njit
def _nearest_samples(calc, radii, s, qx, qy, best_d, best_i):  # pragma: no cover - compiled
    """The ``len(best_d)`` nearest calculated samples of slot ``s``, nearest first (exact).

    Squared distances into ``best_d`` and indices into ``best_i``. Exact block pruning:
    the representatives are samples, so the ``kq``-th smallest representative distance
    ``ub`` bounds the ``kq``-th nearest distance; a block whose lower bound
    ``|q - rep| - radius`` exceeds ``ub`` cannot hold any of the nearest samples.
    """
    n = calc.shape[1]
    kq = best_d.size
    n_blocks = radii.shape[1]
    m = max(1, int(math.sqrt(n)))  # = isqrt(n) (exact below 2**52)
    best_d[:] = np.inf
    dr = np.empty(n_blocks)
    ub = np.inf
    if kq <= n_blocks:
        top = np.full(kq, np.inf)
        for b in range(n_blocks):
            rep = (b * m + min(b * m + m, n) - 1) // 2
            dr[b] = math.hypot(calc[s, rep, 0] - qx, calc[s, rep, 1] - qy)
            if dr[b] < top[kq - 1]:
                c = kq - 1
                while c > 0 and top[c - 1] > dr[b]:
                    top[c] = top[c - 1]
                    c -= 1
                top[c] = dr[b]
        ub = top[kq - 1] * (1.0 + 1e-12) + 1e-12
    else:
        dr[:] = 0.0
    for b in range(n_blocks):
        if dr[b] - radii[s, b] > ub:
            continue
        for j in range(b * m, min(b * m + m, n)):
            d2 = (calc[s, j, 0] - qx) ** 2 + (calc[s, j, 1] - qy) ** 2
            if d2 < best_d[kq - 1]:
                c = kq - 1
                while c > 0 and best_d[c - 1] > d2:
                    best_d[c], best_i[c] = best_d[c - 1], best_i[c - 1]
                    c -= 1
                best_d[c], best_i[c] = d2, j


@njit
def _polish(tab, s, qx, qy, u, iterations, tol):  # pragma: no cover - compiled
    """``(u, distance)``: the closest-point iteration of slot ``s`` from parameter ``u``.

    At most ``iterations`` Newton steps on ``f(u) = (P(u) - q) . P_u(u) = 0`` with
    ``f' = |P_u|^2 + (P(u) - q) . P_uu`` (replaced by ``|P_u|^2`` unless it exceeds
    ``1e-3 |P_u|^2``), each limited to one calculated-sample spacing ``1 / N``; it stops
    once a step is at most ``tol``. Returns ``u`` wrapped into ``[0, 1)`` and the distance
    of ``P(u)`` to ``q``.
    """
    h = 1.0 / tab[7].shape[1]
    for _ in range(iterations):
        px, py, ax, ay, bx, by = _frame_at(tab, s, u)
        ex, ey = px - qx, py - qy
        f = ex * ax + ey * ay
        g = ax * ax + ay * ay
        fp = g + ex * bx + ey * by
        if not fp > 1e-3 * g:
            fp = g
        step = min(max(f / fp, -h), h)
        u -= step
        if not abs(step) > tol:
            break
    u %= 1.0
    px, py = _frame_at(tab, s, u)[:2]
    return u, math.hypot(px - qx, py - qy)


@njit
def _closest_at(tab, s, qx, qy, candidates, iterations, tol):  # pragma: no cover - compiled
    """``(u, distance)`` of the closest point of slot ``s`` to ``(qx, qy)``.

    :func:`_polish` from each of the ``candidates`` nearest calculated samples
    (:func:`_nearest_samples`); the closest result wins (the first on a tie).
    """
    calc, radii = tab[7], tab[8]
    n = calc.shape[1]
    kq = min(candidates, n)
    best_d = np.empty(kq)
    best_i = np.zeros(kq, dtype=np.int64)
    _nearest_samples(calc, radii, s, qx, qy, best_d, best_i)
    u_best, d_best = 0.0, np.inf
    for c in range(kq):
        u, d = _polish(tab, s, qx, qy, best_i[c] / n, iterations, tol)
        if d < d_best:
            u_best, d_best = u, d
    return u_best, d_best


@njit
def _closest_near(tab, s, qx, qy, u0, window, iterations, tol):  # pragma: no cover - compiled
    """``(u, distance)``: :func:`_polish` from the nearest calculated sample near ``u0``.

    The start is the calculated sample ``j`` nearest to ``(qx, qy)`` among
    ``j = rint(N (u0 mod 1)) + o`` (mod ``N``) with ``|o| <= max(1, ceil(window N))``
    (the first on a tie), so a point followed across refits stays on its branch of the
    curve.
    """
    calc = tab[7]
    n = calc.shape[1]
    w = max(1, math.ceil(window * n))
    j0 = int(np.rint((u0 % 1.0) * n))
    best_j, best_d = 0, np.inf
    for o in range(-w, w + 1):
        j = (j0 + o) % n
        d2 = (calc[s, j, 0] - qx) ** 2 + (calc[s, j, 1] - qy) ** 2
        if d2 < best_d:
            best_j, best_d = j, d2
    return _polish(tab, s, qx, qy, best_j / n, iterations, tol)


@njit
def _project_near(tab, s, qx, qy, u, iterations, window):  # pragma: no cover - compiled
    """Closest point of slot ``s`` to ``(qx, qy)`` by Newton steps from ``u`` (in ``[0, 1)``).

    Newton's method on ``f(u) = |P(u) - q|^2 / 2``, each step limited to ``window``; it
    stops once a step is below 1e-12 (the local form of the closest-point search, for a
    start within the curve's displacement of the optimum).
    """
    for _ in range(iterations):
        px, py, ax, ay, bx, by = _frame_at(tab, s, u)
        ex, ey = px - qx, py - qy
        g = ex * ax + ey * ay
        h = ax * ax + ay * ay + ex * bx + ey * by
        step = min(max(g / h, -window), window) if h > 0.0 else 0.0
        u -= step
        if not abs(step) > 1e-12:
            break
    return u % 1.0


@njit
def _carry_many(old, old_slot, new, new_slot, u, iterations, window):  # pragma: no cover
    """Carry parameters ``u`` (in place) from the curves ``old`` to the refitted ``new``.

    ``old``, ``new`` are kernel tuples; robot ``i`` is on slot ``old_slot[i]`` before and
    ``new_slot[i]`` after; its reference point on the old curve is projected locally.
    """
    for i in range(u.size):
        px, py = _frame_at(old, old_slot[i], u[i])[:2]
        u[i] = _project_near(new, new_slot[i], px, py, u[i], iterations, window)


@njit
def _frames_many(tab, slot, u, out):  # pragma: no cover - compiled
    """``out[i] = (P, P_u, P_uu)`` of ``(slot[i], u[i])``; ``out`` has shape (P, 3, 2)."""
    for i in range(u.size):
        f = _frame_at(tab, slot[i], u[i])
        out[i, 0, 0], out[i, 0, 1] = f[0], f[1]
        out[i, 1, 0], out[i, 1, 1] = f[2], f[3]
        out[i, 2, 0], out[i, 2, 1] = f[4], f[5]


@njit
def _closest_many(tab, slot, q, candidates, iterations, tol, u, dist):  # pragma: no cover
    """:func:`_closest_at` for every row of ``q`` (P, 2) into ``u`` and ``dist`` (P,)."""
    for i in range(q.shape[0]):
        u[i], dist[i] = _closest_at(tab, slot[i], q[i, 0], q[i, 1], candidates, iterations, tol)


@njit
def _closest_near_many(tab, slot, q, u0, window, iterations, tol, u, dist):  # pragma: no cover
    """:func:`_closest_near` for every row of ``q`` (P, 2) from ``u0`` (P,) into ``u``, ``dist``."""
    for i in range(q.shape[0]):
        u[i], dist[i] = _closest_near(
            tab, slot[i], q[i, 0], q[i, 1], u0[i], window, iterations, tol
        )
