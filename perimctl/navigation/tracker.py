"""The per-step navigation of a team: transit, tracking and collision avoidance (Sec. 3.3).

:func:`navigation_step` is the one vectorised entry point the simulator calls every step. For
each robot it

1. decides the **phase** (:class:`NavigationPhase`), with hysteresis: a robot in
   ``TRANSIT`` drives to its *entry point* (the closest point of its perimeter, Sec. 3.1.3.1)
   and switches to ``TRACKING`` when closer than ``d_in``; a tracking robot falls back to
   transit only when its position error exceeds ``d_out > d_in`` (then it re-acquires the
   closest point). Robots without a perimeter are ``IDLE`` and stop.
2. computes the **commands**: in transit a go-to-goal law (heading error ``alpha`` to the
   entry point, ``v = v_transit max(cos alpha, 0)``, ``w = k_heading alpha``); in tracking the
   control law of :func:`perimctl.control_law` with the gains of the
   :class:`perimctl.GainSchedule` and the feed-forward of :func:`reference_states`
   (Eq. 3.10-3.24). Both are saturated (:meth:`RobotParams.saturate`).
3. applies **collision avoidance** (:func:`avoid_collisions`) to the whole team, idle robots
   included.
4. **advances** the references of tracking robots along their perimeters at the governed
   speed (:func:`governed_speed`), so the returned ``params`` belong to time ``t + dt``.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=5)
>>> poses = np.array([[4.0, 0.0, np.pi], [0.0, 0.0, 0.0]])
>>> out = pc.navigation_step(poses, [per, None], [np.nan, np.nan], [0, 0],
...     schedule=pc.GainSchedule(), robot=pc.RobotParams(), config=pc.TrackerConfig(), dt=0.05)
>>> [pc.NavigationPhase(p).name for p in out.phase]
['TRANSIT', 'IDLE']
>>> out.v.round(3), out.w.round(3)
(array([0.5, 0. ]), array([0., 0.]))
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels import navigation as _nav
from .._kernels.avoidance import avoid_params
from .._kernels.navigation import _navigation_core, navigation_params
from ..control import GainSchedule
from ..errors import InputError
from ..perimeter import Perimeter
from ..perimeter.fasteval import SplineTables
from .avoidance import (
    AvoidanceConfig,
    AvoidanceResult,
    _avoid_arrays,
)
from .robot import RobotParams

__all__ = ["NavigationPhase", "NavigationStep", "TrackerConfig", "navigation_step"]


class NavigationPhase(IntEnum):
    """Phase codes of a robot (stored as ``int8`` in :attr:`NavigationStep.phase`)."""

    IDLE = _nav._IDLE  #: no perimeter assigned: stop (still avoided by, and avoiding, the others)
    TRANSIT = _nav._TRANSIT  #: driving to the entry point (closest point of the perimeter)
    TRACKING = _nav._TRACKING  #: following the moving reference with the tracking controller


_IDLE, _TRANSIT, _TRACKING = (int(c) for c in NavigationPhase)  # plain ints: fast compares


@dataclass(frozen=True)
class TrackerConfig:
    """Tuning of the tracker (all lengths in m, speeds in m/s).

    Parameters
    ----------
    speed : float
        Reference speed ``s`` along the perimeter (default 0.3 m/s); must be below the
        robot's ``v_max`` so a lagging robot can catch up. ``w_d = kappa s`` must stay below
        the schedule's ``wn`` (check with :meth:`perimctl.GainSchedule.check_path`).
    d_in : float
        Transit -> tracking when the distance to the entry point drops below ``d_in``
        (default 0.3 m).
    d_out : float
        Tracking -> transit when the position error exceeds ``d_out`` (default 1.0 m,
        ``> d_in``: the hysteresis band that prevents chattering).
    transit_speed : float or None
        Cruise speed in transit (None: the robot's ``v_max``).
    heading_gain : float
        ``k_heading`` (1/s) of the transit law ``w = k_heading alpha`` (default 1.5).
    governor_free, governor_stop : float
        Along-track lags (m) where the reference starts slowing and where it waits
        (defaults 0.2 and 0.6 m), see :func:`governed_speed`.
    nonlinear : bool
        Use the nonlinear (De Luca) variant of the control law (default False: the thesis's
        linear law).
    avoidance : AvoidanceConfig or None
        Collision-avoidance tuning; None disables avoidance (no clearance guarantee).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.TrackerConfig(speed=0.25).d_out
    1.0
    >>> pc.TrackerConfig(d_in=1.0, d_out=0.5)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: tracker.d_out: must exceed d_in = 1.0 (hysteresis), got 0.5
    """

    speed: float = 0.3
    d_in: float = 0.3
    d_out: float = 1.0
    transit_speed: float | None = None
    heading_gain: float = 1.5
    governor_free: float = 0.2
    governor_stop: float = 0.6
    nonlinear: bool = False
    avoidance: AvoidanceConfig | None = field(default_factory=AvoidanceConfig)

    def __post_init__(self) -> None:
        names = ["speed", "d_in", "d_out", "heading_gain", "governor_stop"]
        if self.transit_speed is not None:
            names.append("transit_speed")
        for name in names:
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise InputError(f"tracker.{name}", f"must be a number, got {value!r}") from None
            if not math.isfinite(value) or value <= 0.0:
                raise InputError(f"tracker.{name}", f"must be a finite number > 0, got {value}")
            object.__setattr__(self, name, value)
        free = float(self.governor_free)
        if not math.isfinite(free) or not 0.0 <= free < self.governor_stop:
            raise InputError(
                "tracker.governor_free",
                f"must lie in [0, governor_stop = {self.governor_stop}), got {free}",
            )
        object.__setattr__(self, "governor_free", free)
        if self.d_out <= self.d_in:
            raise InputError(
                "tracker.d_out", f"must exceed d_in = {self.d_in} (hysteresis), got {self.d_out}"
            )
        if self.avoidance is not None and not isinstance(self.avoidance, AvoidanceConfig):
            raise InputError("tracker.avoidance", "must be an AvoidanceConfig or None")


@dataclass(frozen=True)
class NavigationStep:
    """Outcome of one :func:`navigation_step` for a team of ``R`` robots.

    Attributes
    ----------
    v, w : ndarray, shape (R,)
        Final commands to hold during the step: saturated (``|v| <= v_max``,
        ``|w| <= w_max``) and collision-checked. Integrate them with
        :func:`unicycle_step` over the same ``dt`` (the clearance proof assumes it).
    nominal_v, nominal_w : ndarray, shape (R,)
        The saturated commands of the transit/tracking laws before collision avoidance.
    error : ndarray, shape (R, 3)
        Tracking error ``e_x, e_y, e_theta`` in the robot frame (Eq. 3.10) with respect to
        the reference (tracking) or the entry point with the curve's tangent heading
        (transit); NaN for idle robots.
    reference : ndarray, shape (R, 5)
        ``x_d, y_d, theta_d, v_d, w_d`` used at this step (transit: ``v_d = w_d = 0``);
        NaN for idle robots.
    params : ndarray, shape (R,)
        Reference parameters for the next step (tracking: advanced by ``v_d dt`` along the
        curve; transit: the entry point's); NaN for idle robots.
    phase : ndarray of int8, shape (R,)
        :class:`NavigationPhase` codes after this step's switching.
    gains_adjusted : ndarray of bool, shape (R,)
        Tracking robots whose gains the schedule had to adjust (``v_d`` floored because the
        governor slowed the reference, or ``w_d`` clipped).
    avoidance : AvoidanceResult or None
        What collision avoidance did (None if disabled).
    """

    v: NDArray[np.float64]
    w: NDArray[np.float64]
    nominal_v: NDArray[np.float64]
    nominal_w: NDArray[np.float64]
    error: NDArray[np.float64]
    reference: NDArray[np.float64]
    params: NDArray[np.float64]
    phase: NDArray[np.int8]
    gains_adjusted: NDArray[np.bool_]
    avoidance: AvoidanceResult | None = field(default=None, repr=False)

    @property
    def position_error(self) -> NDArray[np.float64]:
        """``sqrt(e_x^2 + e_y^2)`` per robot (m; NaN for idle robots)."""
        return np.hypot(self.error[:, 0], self.error[:, 1])


def navigation_step(
    poses: ArrayLike,
    perimeters: Sequence[Perimeter | None],
    params: ArrayLike,
    phase: ArrayLike,
    *,
    schedule: GainSchedule,
    robot: RobotParams,
    config: TrackerConfig,
    dt: float,
) -> NavigationStep:
    """Compute one step of commands for a team (transit / tracking / avoidance).

    Parameters
    ----------
    poses : array_like, shape (R, 3)
        Current poses at time ``t``.
    perimeters : sequence of Perimeter or None, length R
        Each robot's assigned perimeter (robots sharing one pass the same object; None:
        unassigned). All curve work (frames, entry points) is one batched evaluation over
        every robot and perimeter (:class:`perimctl.perimeter.fasteval.PerimeterBatch`);
        everything else is vectorised over the team.
    params : array_like, shape (R,)
        Reference parameters at time ``t`` (the previous step's ``params``). NaN (or an
        ``IDLE`` phase) marks a robot whose reference must be (re)initialised at its closest
        point, e.g. when it is first assigned or assigned to a different perimeter. After a
        refit/merge/split of a robot's perimeter, carry its parameter onto the new curve
        with :func:`carry_reference_params` first.
    phase : array_like of int, shape (R,)
        Phase codes from the previous step (:class:`NavigationPhase`; zeros at the start).
    schedule : GainSchedule
        The gain schedule (control-design part).
    robot : RobotParams
        Limits and radius.
    config : TrackerConfig
        Tracker tuning.
    dt : float
        Step length (s).

    Returns
    -------
    NavigationStep

    Raises
    ------
    InputError
        On inconsistent shapes, non-finite poses, ``dt <= 0`` or a reference speed not
        below ``v_max``.

    Examples
    --------
    A robot on a circle, slightly off its reference, starts tracking at once:

    >>> import numpy as np
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=5)
    >>> out = pc.navigation_step(np.array([[2.1, 0.0, np.pi / 2]]), [per], [np.nan], [0],
    ...     schedule=pc.GainSchedule(), robot=pc.RobotParams(), config=pc.TrackerConfig(),
    ...     dt=0.05)
    >>> pc.NavigationPhase(out.phase[0]).name, out.reference[0, 3:].round(3)
    ('TRACKING', array([0.3 , 0.15]))
    >>> out.error.round(3) + 0.0                       # e_x, e_y, e_theta (Eq. 3.10)
    array([[0. , 0.1, 0. ]])
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError("poses", f"must have shape (R, 3), got {p.shape}")
    if not np.isfinite(p).all():
        raise InputError("poses", "contain NaN or infinite values")
    n = p.shape[0]
    u_in = np.asarray(params, dtype=float).reshape(-1)
    ph_in = np.asarray(phase).reshape(-1)
    if u_in.shape != (n,):
        raise InputError("params", f"must have shape ({n},), got {u_in.shape}")
    if ph_in.shape != (n,):
        raise InputError("phase", f"must have shape ({n},), got {ph_in.shape}")
    if ph_in.size and (
        ph_in.min() < _IDLE or ph_in.max() > _TRACKING or np.any(ph_in != np.trunc(ph_in))
    ):
        raise InputError("phase", "contains codes other than 0 (idle), 1 (transit), 2 (tracking)")
    dt = float(dt)
    if not math.isfinite(dt) or dt <= 0.0:
        raise InputError("dt", f"must be a finite number > 0, got {dt}")
    if config.speed >= robot.v_max:
        raise InputError(
            "tracker.speed",
            f"{config.speed} m/s must be below v_max = {robot.v_max} m/s to let robots catch up",
        )
    if len(perimeters) != n:
        raise InputError(
            "perimeters", f"must have one entry per robot ({n}), got {len(perimeters)}"
        )
    batch = SplineTables().batch(perimeters)
    tab = batch.kernel_tables()
    if tab[7].shape[1] == 0 and np.any((batch.slot >= 0) & (ph_in != _TRACKING)):
        raise InputError("perimeters", "must share one number of calculated samples")
    if config.avoidance is not None:
        config.avoidance.check_reach(robot)
    trk, sched = navigation_params(schedule, robot, config)
    avo = None if config.avoidance is None else avoid_params(robot, config.avoidance)
    u = np.empty(n)
    ph = np.empty(n, dtype=np.int8)
    reference = np.empty((n, 5))
    error = np.empty((n, 3))
    nominal_v, nominal_w = np.empty(n), np.empty(n)
    adjusted = np.empty(n, dtype=np.bool_)
    _navigation_core(
        np.ascontiguousarray(p), np.ascontiguousarray(u_in),
        np.ascontiguousarray(ph_in, dtype=np.int8),
        np.ascontiguousarray(batch.slot, dtype=np.int64), tab, trk, sched, dt,
        np.full(n, trk.speed), u, ph, reference, error, nominal_v, nominal_w, adjusted,
    )  # fmt: skip
    avoid = None
    v_out, w_out = nominal_v, nominal_w
    if avo is not None and config.avoidance is not None:
        avoid = _avoid_arrays(
            p, nominal_v, nominal_w, reference[:, :2], ph == _IDLE,
            robot=robot, config=config.avoidance, dt=dt, params=avo,
        )  # fmt: skip
        v_out, w_out = avoid.v, avoid.w
    return NavigationStep(
        v=v_out,
        w=w_out,
        nominal_v=nominal_v,
        nominal_w=nominal_w,
        error=error,
        reference=reference,
        params=u,
        phase=ph,
        gains_adjusted=adjusted,
        avoidance=avoid,
    )
