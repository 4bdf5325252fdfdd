"""Power-form kernels: a closed B-spline as one polynomial per knot interval (compiled).

On knot interval ``i`` with midpoint ``m_i`` and half-width ``r_i`` the curve is
``P(u) = sum_q A[i, q] z^q`` with ``z = (u - m_i) / r_i`` in ``[-1, 1]`` (the B-spline
to piecewise-polynomial conversion of the thesis's degree-``k`` interpolant, Eq. 3.3).
These kernels build the table ``A`` from the B-spline coefficients, evaluate it by
Horner's rule at the calculated samples (Sec. 3.1.3, uniform in ``u``), and integrate
its speed for the arc length (Eq. 3.4 in the limit of infinitely many samples).

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.power import _horner_calc
>>> power = np.array([[[1.0, 0.0], [2.0, 1.0]]])     # one interval: P(z) = (1 + 2 z, z)
>>> out = np.empty((2, 2))
>>> _horner_calc(power, np.array([0, 0]), np.array([0.0, 0.5]), out)
>>> out.tolist()
[[1.0, 0.0], [2.0, 0.5]]
"""

from __future__ import annotations

import math

import numpy as np

from . import njit

__all__ = ["_horner_calc", "_partial_lengths", "_power_kernel", "_span_lengths", "_speed_z"]


@njit
def _power_kernel(matrix_t, c, out):  # pragma: no cover
    """``out[i] = matrix_t[i].T @ c[i : i + k + 1]`` for every interval ``i`` (compiled).

    ``matrix_t (n_int, k + 1, k + 1)`` is :attr:`_PowerForm.matrix` with its last two axes
    swapped, ``c (n_coef, 2)`` the B-spline coefficients, ``out (n_int, k + 1, 2)`` the
    power coefficients (each sum in the order of the coefficients).
    """
    kp1 = matrix_t.shape[1]
    ox = np.empty(kp1)  # contiguous accumulators (x and y apart): the loops vectorise
    oy = np.empty(kp1)
    for i in range(matrix_t.shape[0]):
        for q in range(kp1):
            ox[q] = 0.0
            oy[q] = 0.0
        for j in range(kp1):
            cx = c[i + j, 0]
            cy = c[i + j, 1]
            row = matrix_t[i, j]
            for q in range(kp1):
                ox[q] += row[q] * cx
                oy[q] += row[q] * cy
        for q in range(kp1):
            out[i, q, 0] = ox[q]
            out[i, q, 1] = oy[q]


@njit
def _horner_calc(power, g, z, calc):  # pragma: no cover
    """Calculated samples from the power form: ``calc[r] = sum_q power[g[r], q] z[r]^q``.

    Horner's rule, the powers from ``k`` down. The rows on one interval run four at a
    time with their eight running sums in locals (independent chains the processor
    overlaps; the buffered form of a block of rows ran 1.35x slower); each row's
    arithmetic is the same, in the same order, whatever its block.
    """
    m = g.size
    kp1 = power.shape[1]
    r0 = 0
    while r0 < m:
        i = g[r0]
        r1 = r0 + 1
        while r1 < m and g[r1] == i:
            r1 += 1
        top_x, top_y = power[i, kp1 - 1, 0], power[i, kp1 - 1, 1]
        t = r0
        while t + 4 <= r1:
            z0, z1, z2, z3 = z[t], z[t + 1], z[t + 2], z[t + 3]
            x0 = x1 = x2 = x3 = top_x
            y0 = y1 = y2 = y3 = top_y
            for q in range(kp1 - 2, -1, -1):
                ax, ay = power[i, q, 0], power[i, q, 1]
                x0, x1, x2, x3 = x0 * z0 + ax, x1 * z1 + ax, x2 * z2 + ax, x3 * z3 + ax
                y0, y1, y2, y3 = y0 * z0 + ay, y1 * z1 + ay, y2 * z2 + ay, y3 * z3 + ay
            calc[t, 0], calc[t + 1, 0], calc[t + 2, 0], calc[t + 3, 0] = x0, x1, x2, x3
            calc[t, 1], calc[t + 1, 1], calc[t + 2, 1], calc[t + 3, 1] = y0, y1, y2, y3
            t += 4
        while t < r1:
            zt, x, y = z[t], top_x, top_y
            for q in range(kp1 - 2, -1, -1):
                x = x * zt + power[i, q, 0]
                y = y * zt + power[i, q, 1]
            calc[t, 0], calc[t, 1] = x, y
            t += 1
        r0 = r1


@njit
def _speed_z(power, i, z):  # pragma: no cover
    """``|dP/dz|`` of the power form on interval ``i`` at ``z`` (Horner)."""
    kp1 = power.shape[1]
    dx = dy = 0.0
    for q in range(kp1 - 1, 0, -1):
        dx = dx * z + q * power[i, q, 0]
        dy = dy * z + q * power[i, q, 1]
    return math.sqrt(dx * dx + dy * dy)  # (no overflow at curve scales; hypot is slower)


@njit
def _span_lengths(power, xg, wg, out):  # pragma: no cover
    """Arc length of every knot interval by Gauss-Legendre in ``z``.

    ``ds = |dP/du| du = |dP/dz| dz`` (``z = (u - m_i) / r_i``), so the length of
    interval ``i`` is ``sum_g w_g |dP/dz(x_g)|`` whatever its width.
    """
    for i in range(power.shape[0]):
        acc = 0.0
        for g in range(xg.size):
            acc += wg[g] * _speed_z(power, i, xg[g])
        out[i] = acc


@njit
def _partial_lengths(power, left, mid, half, cum, xg, wg, u, out):  # pragma: no cover
    """``s(u)`` from 0 for ``u`` in ``[0, 1)``: whole intervals ``cum``, then the partial one.

    On interval ``j`` the partial length from its left end to ``u`` is the Gauss-Legendre
    rule on ``[-1, z_u]``: ``(z_u + 1) / 2 sum_g w_g |dP/dz(-1 + (z_u + 1)(x_g + 1) / 2)|``.
    """
    n_int = left.size
    for r in range(u.size):
        j = min(max(np.searchsorted(left, u[r], side="right") - 1, 0), n_int - 1)
        zu = (u[r] - mid[j]) / half[j]
        h = 0.5 * (zu + 1.0)
        acc = 0.0
        for g in range(xg.size):
            acc += wg[g] * _speed_z(power, j, -1.0 + h * (xg[g] + 1.0))
        out[r] = cum[j] + h * acc
