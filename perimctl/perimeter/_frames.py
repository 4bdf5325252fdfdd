"""Compiled evaluation of stacked perimeters: frames and closest points (one query at a time).

The kernels of :class:`perimctl.perimeter.fasteval.PerimeterBatch`. A batch stores every
knot interval of every perimeter in its local power form ``P(u) = sum_q A[i, q] z^q``,
``z = (u - m_i) / r_i`` (see :mod:`perimctl.perimeter.fasteval`); the arrays of a batch are
passed as the tuple ``tab = (key, mid, inv_half, power, unit, t0, period, calc, radii)``
(:meth:`PerimeterBatch.kernel_tables`, made by :func:`_tables_of`):

* ``key`` (T,): left breakpoint of every interval, shifted by ``2 s`` for slot ``s``
  (so one sorted search finds the interval of ``(s, u)``);
* ``mid``, ``inv_half`` (T,): interval midpoints and inverse half-widths;
* ``power`` (T, k + 1, 2): the power coefficients;
* ``unit``: True when every knot vector has period ``[0, 1)``; else ``t0``, ``period`` (S,);
* ``calc`` (S, N, 2): the calculated samples ``P(j / N)`` of every slot (start of the
  closest-point search), and ``radii`` (S, B): the radii of their blocks of ``isqrt(N)``
  consecutive samples about the block's middle sample (:func:`_block_radii`), which
  prune the search exactly.

:func:`_frame_at` evaluates point, ``P_u`` and ``P_uu`` by Horner's rule with derivatives;
:func:`_closest_at` is the algorithm of :meth:`perimctl.Perimeter.closest_point` (the
``candidates`` nearest calculated samples, exact search, then safeguarded Newton steps on
``(P(u) - q) . P_u(u) = 0``, each limited to one sample spacing; the closest result wins),
stopping a candidate's iteration once its step is below ``tol``.

Both are called from other kernels (the navigation step of
:mod:`perimctl.navigation.tracker`) and, through the loops :func:`_frames_many` and
:func:`_closest_many`, from :meth:`PerimeterBatch.frames` and
:meth:`PerimeterBatch.closest_point`.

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

import numpy as np

from .._jit import njit

__all__: list[str] = []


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
def _closest_at(tab, s, qx, qy, candidates, iterations, tol):  # pragma: no cover - compiled
    """``(u, distance)`` of the closest point of slot ``s`` to ``(qx, qy)``."""
    calc, radii = tab[7], tab[8]
    n = calc.shape[1]
    kq = min(candidates, n)
    best_d = np.empty(kq)
    best_i = np.zeros(kq, dtype=np.int64)
    _nearest_samples(calc, radii, s, qx, qy, best_d, best_i)
    h = 1.0 / n
    u_best, d_best = 0.0, np.inf
    for c in range(kq):
        u = best_i[c] / n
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
        d = math.hypot(px - qx, py - qy)
        if d < d_best:
            u_best, d_best = u, d
    return u_best, d_best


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
def _project_many(tab, slot, q, u, iterations, window):  # pragma: no cover - compiled
    """:func:`_project_near` of every row of ``q`` (P, 2), starting at (and into) ``u``."""
    for i in range(u.size):
        u[i] = _project_near(tab, slot[i], q[i, 0], q[i, 1], u[i], iterations, window)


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


def _tables_of(batch) -> tuple:
    """The kernel tuple ``tab`` of a converted :class:`PerimeterBatch` (see module doc)."""
    if not batch.perimeters:
        z1, z0 = np.zeros(1), np.zeros(0)
        return (
            z1, z1, z1, np.zeros((1, 1, 2)), True, z0, z0, np.zeros((0, 1, 2)), np.zeros((0, 1))
        )  # fmt: skip
    if len({p.n_calculated for p in batch.perimeters}) == 1:
        calc = np.stack([p.calculated_samples for p in batch.perimeters])
    else:  # closest points need one sample count; frames work regardless
        calc = np.zeros((len(batch.perimeters), 0, 2))
    calc = np.ascontiguousarray(calc, dtype=np.float64)
    return (
        np.ascontiguousarray(batch._key, dtype=np.float64),
        np.ascontiguousarray(batch._mid, dtype=np.float64),
        np.ascontiguousarray(batch._inv_half, dtype=np.float64),
        np.ascontiguousarray(batch._power, dtype=np.float64),
        bool(batch._unit),
        np.ascontiguousarray(batch._t0, dtype=np.float64),
        np.ascontiguousarray(batch._period, dtype=np.float64),
        calc,
        _block_radii(calc),
    )
