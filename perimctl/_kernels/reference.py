"""Reference-point kernels: the governed reference speed and the arc-length advance.

Called by :mod:`perimctl.navigation.reference` (validated API) and the navigation kernel.
"""

from __future__ import annotations

import math

from . import njit

__all__ = ["_advance_core", "_advance_many", "_governed_core", "_governed_many"]


@njit
def _advance_core(u, h, ax, ay, bx, by):  # pragma: no cover - compiled
    """Second-order Taylor step of ``u(s)`` over the arc length ``h`` (in ``[0, 1)``).

    ``du/ds = 1/|P_u|`` and ``d2u/ds2 = -(P_u . P_uu)/|P_u|^4``, both from the frame
    ``P_u = (ax, ay)``, ``P_uu = (bx, by)`` at ``u`` (no further curve evaluation); local
    error O(h^3), like the midpoint rule.
    """
    g2 = ax * ax + ay * ay
    return (u + h / math.sqrt(g2) - 0.5 * h * h * (ax * bx + ay * by) / (g2 * g2)) % 1.0


@njit
def _governed_core(speed, lag, free, stop):  # pragma: no cover - compiled
    """:func:`governed_speed` for one along-track lag."""
    return speed * min(max((stop - lag) / (stop - free), 0.0), 1.0)


@njit
def _advance_many(u, h, d1, d2, out):  # pragma: no cover - compiled
    for i in range(u.size):
        out[i] = _advance_core(u[i], h[i], d1[i, 0], d1[i, 1], d2[i, 0], d2[i, 1])


@njit
def _governed_many(speed, lag, free, stop, out):  # pragma: no cover - compiled
    for i in range(lag.size):
        out[i] = _governed_core(speed, lag[i], free, stop)
