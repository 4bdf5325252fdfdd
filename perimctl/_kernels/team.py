"""The simulator's per-step kernel: navigation, avoidance, log row and motion of a team.

Records (the engine of :class:`perimctl.World` builds them; they cross into the kernels
flattened by :func:`perimctl._kernels.flat` and are rebuilt here):

* :class:`TeamArrays` -- the team's state arrays, updated in place;
* :class:`LogArrays` -- the arrays of the run log; the kernel writes row ``k``;
* :class:`StepParams` -- the step's constant parameters (tracker, gain schedule and
  avoidance records, ``dt``, whether avoidance is on and the neighbour radius).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import njit
from .avoidance import AvoidParams, _avoid_core, _pairs_brute
from .frames import FrameTables
from .navigation import _IDLE, _TRACKING, ScheduleParams, TrackerParams, _navigation_core
from .unicycle import _unicycle_core

__all__ = [
    "LogArrays",
    "StepParams",
    "TeamArrays",
    "leavers",
    "navigate",
    "team_finish",
    "team_step",
]


class TeamArrays(NamedTuple):
    """State arrays of a team of ``R`` robots (float64 / int8 / int64, C-contiguous)."""

    poses: np.ndarray  #: (R, 3) poses at t
    params: np.ndarray  #: (R,) reference parameters, advanced in place to t + dt
    phase: np.ndarray  #: (R,) int8 phase codes, updated in place
    slot: np.ndarray  #: (R,) int64 curve slot of each robot in the batch (-1: none)
    knot_lo: np.ndarray  #: (R,) knot interval [lo, hi) each reference was last seen in
    knot_hi: np.ndarray
    new_poses: np.ndarray  #: (R, 3) output: poses at t + dt
    ref_speed: np.ndarray  #: (R,) reference speed of each robot along its perimeter


class LogArrays(NamedTuple):
    """The run log (rows are steps)."""

    pose: np.ndarray  #: (T, R, 3)
    cmd: np.ndarray  #: (T, R, 2)
    ref: np.ndarray  #: (T, R, 5)
    err: np.ndarray  #: (T, R, 3)
    phase: np.ndarray  #: (T, R) int8


class StepParams(NamedTuple):
    """Constant parameters of a step (see :func:`perimctl.sim.world.World`)."""

    trk: TrackerParams  #: tracker record of the navigation kernel
    sched: ScheduleParams  #: gain-schedule record
    avoid: AvoidParams  #: avoidance record (a default one when avoidance is off)
    dt: float
    avoid_on: bool
    pair_radius: float  #: neighbour radius of the avoidance


@njit
def _left_interval(u, lo, hi):  # pragma: no cover - compiled
    """Whether parameter ``u`` is outside the (cyclic) knot interval ``[lo, hi)``."""
    um = u % 1.0
    inside = (um >= lo and um < hi) if lo < hi else (um >= lo or um < hi)
    return not inside  # (a NaN interval: never inside)


@njit
def leavers(params, phase, lo, hi):  # pragma: no cover - compiled
    """Indices of the tracking robots whose reference left its knot interval."""
    out = np.empty(params.size, dtype=np.int64)
    m = 0
    for r in range(params.size):
        if phase[r] == _TRACKING and _left_interval(params[r], lo[r], hi[r]):
            out[m] = r
            m += 1
    return out[:m]


@njit
def _step_params(p):  # pragma: no cover - compiled
    """:class:`StepParams` from its flattened form."""
    return StepParams(
        TrackerParams(*p[0]), ScheduleParams(*p[1]), AvoidParams(*p[2]), p[3], p[4], p[5]
    )


@njit
def _navigate(a, tab, prm, ref, err, nom_v, nom_w):  # pragma: no cover - compiled
    adjusted = np.empty(a.poses.shape[0], dtype=np.bool_)
    _navigation_core(
        a.poses, a.params, a.phase, a.slot, tab, prm.trk, prm.sched, prm.dt, a.ref_speed,
        a.params, a.phase, ref, err, nom_v, nom_w, adjusted,
    )  # fmt: skip


@njit
def navigate(a, tab, prm, ref, err, nom_v, nom_w):  # pragma: no cover - compiled
    """Phases, references (advanced in place) and the built-in nominal commands.

    ``a``, ``tab`` and ``prm`` are the flattened :class:`TeamArrays`, frame tables and
    :class:`StepParams`.
    """
    _navigate(TeamArrays(*a), FrameTables(*tab), _step_params(prm), ref, err, nom_v, nom_w)


@njit
def team_step(a_flat, tab, prm_flat, pairs, log_flat, k):  # pragma: no cover - compiled
    """One step of the whole team: navigation, avoidance, log row ``k``, unicycle motion.

    ``a_flat``, ``prm_flat`` and ``log_flat`` are the flattened :class:`TeamArrays`,
    :class:`StepParams` and :class:`LogArrays`; ``tab`` the batch's frame tables.

    :func:`perimctl.navigation_step` (its compiled core and the compiled Algorithm 6, with
    the references as goals and idle robots parked) followed by the exact unicycle step,
    writing the log row and ``a.new_poses``; ``a.params`` and ``a.phase`` are updated in
    place (to ``t + dt``). ``pairs`` are the neighbour pairs of a large team (a grid, by
    the caller); for an empty ``pairs`` of a team of at most 48 robots they are found
    here. Returns ``(finite, left)``: whether all commands and new poses are finite, and
    whether some tracking robot's reference left its knot interval (then the caller
    updates its visited set).
    """
    a, prm, log = TeamArrays(*a_flat), _step_params(prm_flat), LogArrays(*log_flat)
    tab = FrameTables(*tab)  # (the record type every frame kernel is compiled for)
    row_ref = log.ref[k]
    poses = a.poses
    n = poses.shape[0]
    for r in range(n):  # (element copies: an array assignment compiles numba's shape checks)
        for c in range(3):
            log.pose[k, r, c] = poses[r, c]
    nom_v, nom_w = np.empty(n), np.empty(n)
    _navigate(a, tab, prm, row_ref, log.err[k], nom_v, nom_w)
    return _finish(a, prm, pairs, log, k, nom_v, nom_w)


@njit
def team_finish(a_flat, prm_flat, pairs, log_flat, k, nom_v, nom_w):  # pragma: no cover
    """The rest of :func:`team_step` after :func:`navigate`: avoidance, log row, motion.

    For a step whose phases and references were decided by :func:`navigate` (which wrote
    the log's reference and error rows and the nominal commands ``nom_v``, ``nom_w``):
    the same avoidance, log row ``k`` and unicycle motion as :func:`team_step`, with the
    same returns.
    """
    a, prm, log = TeamArrays(*a_flat), _step_params(prm_flat), LogArrays(*log_flat)
    poses = a.poses
    for r in range(poses.shape[0]):
        for c in range(3):
            log.pose[k, r, c] = poses[r, c]
    return _finish(a, prm, pairs, log, k, nom_v, nom_w)


@njit
def _finish(a, prm, pairs, log, k, nom_v, nom_w):  # pragma: no cover - compiled
    row_cmd, row_ref, row_phase = log.cmd[k], log.ref[k], log.phase[k]
    poses = a.poses
    n = poses.shape[0]
    v, w = nom_v, nom_w
    if prm.avoid_on:
        if pairs.shape[0] == 0 and n <= 48:
            pairs = _pairs_brute(poses[:, :2], prm.pair_radius)
        v, w = np.empty(n), np.empty(n)
        _avoid_core(
            poses, nom_v, nom_w, row_ref[:, :2], a.phase == _IDLE, pairs, prm.dt, prm.avoid,
            v, w, np.empty((n, 2)), np.empty(n), np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_), np.empty(pairs.shape[0]),
        )  # fmt: skip
    finite = True
    left = False
    for r in range(n):
        row_cmd[r, 0], row_cmd[r, 1] = v[r], w[r]
        row_phase[r] = a.phase[r]
        finite &= math.isfinite(v[r]) and math.isfinite(w[r])
        if a.phase[r] == _TRACKING:
            left |= _left_interval(a.params[r], a.knot_lo[r], a.knot_hi[r])
    finite &= _unicycle_core(poses, v, w, prm.dt, a.new_poses)
    return finite, left
