"""The navigation kernel: phases, references, feed-forward and nominal commands (Sec. 3.3).

Called by :func:`perimctl.navigation_step` (validated API) and the team kernel.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from . import njit
from .control import _error_core, _k2_core, _law_core
from .frames import _closest_at, _frame_at
from .reference import _advance_core, _governed_core
from .unicycle import _saturate_core

__all__ = ["ScheduleParams", "TrackerParams", "_navigation_core", "navigation_params"]


class TrackerParams(NamedTuple):
    """Tracker part of :func:`_navigation_core` (built by :func:`navigation_params`)."""

    speed: float  #: reference speed along the perimeter (the default of ``ref_speed``)
    d_in: float
    d_out: float
    v_transit: float
    heading_gain: float
    governor_free: float
    governor_stop: float
    nonlinear: bool
    v_max: float
    w_max: float
    scale: bool  #: "scale" saturation (else "clip")


class ScheduleParams(NamedTuple):
    """Gain-schedule part of :func:`_navigation_core` (built by :func:`navigation_params`)."""

    xi: float
    wn: float
    vd_min: float
    wd_clip: float
    corrected: bool  #: signed v_d in Eq. 3.22 (else abs(v_d) as printed)


_IDLE, _TRANSIT, _TRACKING = 0, 1, 2  # NavigationPhase codes


@njit
def _navigation_core(
    p, u_in, ph_in, slot, tab, trk, sched, dt, ref_speed,
    u, ph, reference, error, v, w, adjusted,
):  # pragma: no cover - compiled  # fmt: skip
    """Phases, references, feed-forward and saturated nominal commands of a team.

    The per-robot body of :func:`navigation_step` (steps 1, 2 and 4 of the module
    docstring) on validated arrays; ``tab`` is the kernel tuple of the batch
    (:mod:`perimctl._kernels.frames`), ``trk`` and ``sched`` are the
    :class:`TrackerParams` and :class:`ScheduleParams` records, ``ref_speed (R,)`` each
    robot's reference speed along its perimeter (the tracker's ``speed`` for all, or the
    even-spacing controller's, :mod:`perimctl.sim.spacing`). Writes every output array;
    collision avoidance is applied afterwards by the caller
    (:func:`perimctl._kernels.avoidance._avoid_core`).
    """
    _, d_in, d_out, v_transit, k_head, free, stop, nonlinear, v_max, w_max, scale = trk
    xi, wn, vd_min, wd_clip, corrected = sched
    k13 = 2.0 * xi * wn
    two_pi = 2.0 * math.pi
    for r in range(p.shape[0]):
        x, y, th = p[r, 0], p[r, 1], p[r, 2]
        s = slot[r]
        v[r] = w[r] = 0.0
        adjusted[r] = False
        if s < 0:  # unassigned: idle, no goal
            ph[r] = _IDLE
            u[r] = np.nan
            for c in range(5):
                reference[r, c] = np.nan
            error[r, 0] = error[r, 1] = error[r, 2] = np.nan
            continue
        phase, ur = ph_in[r], u_in[r]
        if phase == _IDLE or not math.isfinite(ur):
            phase = _TRANSIT
        # --- 1. phase and curve frame
        if phase == _TRACKING:
            px, py, ax, ay, bx, by = _frame_at(tab, s, ur)
            if math.hypot(px - x, py - y) > d_out:  # too far from the reference: hysteresis
                phase = _TRANSIT
        if phase == _TRANSIT:
            # entry point = closest point (Sec. 3.1.3.1): the closest calculated sample while
            # far, refined to the exact closest point within d_out
            # (np.int64 counts, not literals: one compiled closest-point search serves
            # these calls and Perimeter.closest_point alike, instead of one per literal)
            ur, dist = _closest_at(tab, s, x, y, np.int64(1), np.int64(0), 1e-13)
            if dist < d_out:
                ur, dist = _closest_at(tab, s, x, y, np.int64(4), np.int64(8), 1e-13)
            if dist < d_in:
                phase = _TRACKING
            px, py, ax, ay, bx, by = _frame_at(tab, s, ur)
        # --- 2. reference and feed-forward
        reference[r, 0], reference[r, 1] = px, py
        reference[r, 2] = math.atan2(ay, ax)
        reference[r, 3] = reference[r, 4] = 0.0
        ex, ey, eth = _error_core(x, y, th, px, py, reference[r, 2])
        error[r, 0], error[r, 1], error[r, 2] = ex, ey, eth
        if phase == _TRACKING:
            su = math.hypot(ax, ay)  # |P_u|
            lag = ((px - x) * ax + (py - y) * ay) / su
            vd = _governed_core(ref_speed[r], lag, free, stop)
            wd = (ax * by - ay * bx) / su**3 * vd  # Eq. 3.24 = kappa s (erratum NAV-FF)
            reference[r, 3], reference[r, 4] = vd, wd
            # --- 3. commands (Eq. 3.13, 3.15, 3.21-3.22)
            k2, floored, clipped = _k2_core(vd, wd, wn, vd_min, wd_clip, corrected)
            vr, wr = _law_core(ex, ey, eth, vd, wd, k13, k2, k13, nonlinear)
            adjusted[r] = floored or clipped
            # --- 4. advance the reference by v_d dt along the curve
            ur = _advance_core(ur, vd * dt, ax, ay, bx, by)
        else:  # transit: go to the entry point
            alpha = (math.atan2(py - y, px - x) - th + math.pi) % two_pi - math.pi
            vr = v_transit * max(math.cos(alpha), 0.0)
            wr = k_head * alpha
        v[r], w[r] = _saturate_core(vr, wr, v_max, w_max, scale)
        ph[r], u[r] = phase, ur


def navigation_params(
    schedule: Any, robot: Any, config: Any
) -> tuple[TrackerParams, ScheduleParams]:
    """The records of :func:`_navigation_core` (the one place they are built).

    ``schedule`` a :class:`perimctl.GainSchedule`, ``robot`` a :class:`perimctl.RobotParams`,
    ``config`` a :class:`perimctl.TrackerConfig` (its ``avoidance`` is not read).
    """
    v_transit = (
        robot.v_max if config.transit_speed is None else min(config.transit_speed, robot.v_max)
    )
    trk = TrackerParams(
        speed=config.speed,
        d_in=config.d_in,
        d_out=config.d_out,
        v_transit=float(v_transit),
        heading_gain=config.heading_gain,
        governor_free=config.governor_free,
        governor_stop=config.governor_stop,
        nonlinear=bool(config.nonlinear),
        v_max=float(robot.v_max),
        w_max=float(robot.w_max),
        scale=robot.saturation == "scale",
    )
    sched = ScheduleParams(
        xi=float(schedule.xi),
        wn=float(schedule.wn),
        vd_min=float(schedule.vd_min),
        wd_clip=float(schedule.wd_clip),
        corrected=schedule.form == "corrected",
    )
    return trk, sched
