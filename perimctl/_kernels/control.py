"""Control-law kernels: tracking error, gain ``k2`` and velocity command (thesis Sec. 3.3.4).

The compiled side of :mod:`perimctl.control.gains`. Each formula is written once, as a
scalar kernel for one robot:

* :func:`_error_core` -- Eq. 3.10, the tracking error in the robot frame;
* :func:`_k2_core` -- Eq. 3.22 (corrected or as printed), the gain ``k2`` with its floor on
  ``|v_d|`` and clip on ``|w_d|``;
* :func:`_law_core` -- Eq. 3.13 with the feedback of Eq. 3.15 (linear or De Luca).

The ``*_many`` kernels loop a scalar kernel over flat arrays and write into output arrays
the caller allocates; the public, broadcasting functions of :mod:`perimctl.control.gains`
validate their input and call them. The simulator's per-robot navigation kernel calls the
scalar kernels directly, so the simulator and the public functions share one formula.

Examples
--------
>>> import math
>>> from perimctl._kernels.control import _error_core, _k2_core, _law_core
>>> ex, ey, eth = _error_core(0.0, 0.0, 0.0, 1.0, 0.5, 0.2)
>>> print(f"{ex:.1f} {ey:.1f} {eth:.1f}")
1.0 0.5 0.2
>>> k2, floored, clipped = _k2_core(0.4, 0.1, 1.0, 0.05, 0.95, True)
>>> print(f"{k2:.4f}", floored, clipped)
2.4750 False False
>>> v, w = _law_core(ex, ey, eth, 0.4, 0.1, 1.4, k2, 1.4, False)
>>> print(f"{v:.4f} {w:.4f}")
1.7920 1.6175
"""

from __future__ import annotations

import math

from . import njit

__all__ = [
    "_error_core",
    "_errors_many",
    "_k2_core",
    "_k2_many",
    "_law_core",
    "_law_many",
]


@njit
def _error_core(x, y, th, xd, yd, thd):  # pragma: no cover - compiled
    """Eq. 3.10 for one robot: ``(e_x, e_y, e_theta)``, ``e_theta`` in ``(-pi, pi]``."""
    dx, dy = xd - x, yd - y
    c, s = math.cos(th), math.sin(th)
    # pi - mod(pi - a, 2 pi), with numpy's floor-mod semantics (Python's % on floats)
    eth = math.pi - (math.pi - (thd - th)) % (2.0 * math.pi)
    return c * dx + s * dy, -s * dx + c * dy, eth


@njit
def _k2_core(vd, wd, wn, vd_min, wd_clip, corrected):  # pragma: no cover - compiled
    """Eq. 3.22 (corrected or as printed) for one operating point: ``(k2, floored, clipped)``."""
    speed = abs(vd)
    floored = speed < vd_min
    speed = max(speed, vd_min)
    lim = wd_clip * wn
    clipped = abs(wd) > lim
    wd_eff = min(max(wd, -lim), lim)
    numer = wn * wn - wd_eff * wd_eff
    if corrected and vd < 0.0:
        return numer / -speed, floored, clipped
    return numer / speed, floored, clipped


@njit
def _law_core(ex, ey, eth, vd, wd, k1, k2, k3, nonlinear):  # pragma: no cover - compiled
    """Eq. 3.13 with the feedback of Eq. 3.15 (linear or De Luca) for one robot: ``(v, w)``."""
    ky = k2
    if nonlinear and eth != 0.0:
        ky = k2 * (math.sin(eth) / eth)
    return vd * math.cos(eth) + k1 * ex, wd + ky * ey + k3 * eth


@njit
def _errors_many(p, r, out):  # pragma: no cover - compiled
    """:func:`_error_core` per row of the ``(n, 3)`` poses ``p`` and references ``r``."""
    for i in range(p.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _error_core(
            p[i, 0], p[i, 1], p[i, 2], r[i, 0], r[i, 1], r[i, 2]
        )


@njit
def _k2_many(vd, wd, wn, vd_min, wd_clip, corrected, k2, floored, clipped):  # pragma: no cover
    """:func:`_k2_core` per entry of the flat operating points ``vd``, ``wd``."""
    for i in range(vd.size):
        k2[i], floored[i], clipped[i] = _k2_core(vd[i], wd[i], wn, vd_min, wd_clip, corrected)


@njit
def _law_many(e, vd, wd, k1, k2, k3, nonlinear, v, w):  # pragma: no cover - compiled
    """:func:`_law_core` per row of the ``(n, 3)`` errors ``e`` with flat feed-forward/gains."""
    for i in range(vd.size):
        v[i], w[i] = _law_core(
            e[i, 0], e[i, 1], e[i, 2], vd[i], wd[i], k1[i], k2[i], k3[i], nonlinear
        )
