"""Unicycle kernels: actuator saturation and the exact step (Eq. 3.8-3.9).

Called by :mod:`perimctl.navigation.robot` (validated API) and the other kernels.
"""

from __future__ import annotations

import math

from . import njit

__all__ = ["_saturate_core", "_saturate_many", "_unicycle_core"]


@njit
def _saturate_core(v, w, v_max, w_max, scale):  # pragma: no cover - compiled
    """:func:`saturate_commands` for one robot (``scale``: the ``"scale"`` mode)."""
    if scale:
        # s = min(1, v_max/|v|, w_max/|w|), written without dividing by zero.
        s = 1.0 / max(max(abs(v) / v_max, abs(w) / w_max), 1.0)
        v, w = v * s, w * s
    # the final clip absorbs rounding of the scaling: the limits hold exactly
    return min(max(v, -v_max), v_max), min(max(w, -w_max), w_max)


@njit
def _saturate_many(v, w, v_max, w_max, scale, out_v, out_w):  # pragma: no cover - compiled
    for i in range(v.size):
        out_v[i], out_w[i] = _saturate_core(v[i], w[i], v_max, w_max, scale)


@njit
def _unicycle_core(poses, v, w, dt, out):  # pragma: no cover - compiled
    """:func:`unicycle_step` on validated arrays; returns False if a new pose is not finite."""
    ok = True
    two_pi = 2.0 * math.pi
    for i in range(poses.shape[0]):
        half = 0.5 * w[i] * dt
        sinc = math.sin(half) / half if half != 0.0 else 1.0
        chord = v[i] * dt * sinc
        mid = poses[i, 2] + half
        out[i, 0] = poses[i, 0] + chord * math.cos(mid)
        out[i, 1] = poses[i, 1] + chord * math.sin(mid)
        out[i, 2] = (poses[i, 2] + w[i] * dt + math.pi) % two_pi - math.pi  # wrap_angle
        ok &= math.isfinite(out[i, 0]) and math.isfinite(out[i, 1]) and math.isfinite(out[i, 2])
    return ok
