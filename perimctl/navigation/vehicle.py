"""Vehicle models: what a command does to a robot's pose (thesis Eq. 3.8-3.9 for the unicycle).

A :class:`VehicleModel` is one part of the simulation loop (:class:`perimctl.World`): it
names the two components of its command, bounds them (actuator limits) and integrates the
pose ``(x, y, theta)`` of every robot of a team over one step. The thesis's robots are
differential-drive unicycles (:class:`Unicycle`, the reference implementation). Two more
models come with the package, each with a tracking law derived by the design pipeline
(:mod:`perimctl.control.design`): :class:`Drone`, a multirotor at fixed altitude
(holonomic, command ``(v_x, v_y)``, optionally a first-order velocity lag) and
:class:`Car`, a kinematic bicycle (command ``(v, steering rate)``, forward only). The pose
stays ``(x, y, theta)`` and the command two numbers per robot; a model with more states
(the drone's velocity under lag, the car's steering angle) keeps them itself: ``step``
returns the poses without changing them and ``commit`` makes the step's new states
current (the simulator calls it once per real step).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> car = pc.Unicycle(v_max=0.5, w_max=np.pi / 8)
>>> u = car.saturate(np.array([[1.0, 0.1]]))
>>> u.round(4).tolist()
[[0.5, 0.05]]
>>> car.step(np.array([[0.0, 0.0, 0.0]]), u, 0.1).round(4)
array([[0.05  , 0.0001, 0.005 ]])
>>> isinstance(car, pc.VehicleModel)
True
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from .._settings import setting
from ..errors import InputError
from ..registry import register
from .robot import RobotParams, _saturate, unicycle_step

if TYPE_CHECKING:
    from ..control.design import VehicleSpec

__all__ = ["Car", "Drone", "Unicycle", "VehicleBase", "VehicleModel"]


@runtime_checkable
class VehicleModel(Protocol):
    """Kinematics and actuator limits of the robots of a team.

    Attributes
    ----------
    input_names : tuple of two str
        Names of the two command components (``("v", "w")`` for a unicycle); the log
        stores commands as ``(R, 2)`` arrays in this order.
    v_max : float
        Top ground speed (m/s). The allocation's coverage efficiency (Eq. 3.5-3.7) and
        the clearance of collision avoidance use it.

    Methods
    -------
    saturate(commands) -> (R, 2) array
        The commands brought within the actuator limits (finite input, finite output).
    step(poses, commands, dt) -> (R, 3) array
        Poses after holding ``commands`` for ``dt`` seconds from ``poses``.

    Notes
    -----
    The built-in controller, transit planner and collision avoidance of the thesis are
    written for unicycle commands ``(v, w)``; a vehicle with other commands comes with a
    controller and a transit planner of its own (:class:`perimctl.World` checks this).

    A model used in a mixed team with collision avoidance
    (:class:`perimctl.FootprintAvoidance`) also declares ``step_reach(poses, commands, dt)
    -> StepReach``: its displacement over the next step, from its current states, as an
    affine function of a factor applied to the command (see :class:`StepReach`). The
    avoidance refuses a model without it.
    """

    input_names: tuple[str, str]
    v_max: float

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]: ...

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]: ...


class VehicleBase(ABC):
    """Base of the vehicle models: the whole interface a world uses, with defaults.

    A subclass sets :attr:`input_names`, :attr:`v_max` and :attr:`kind`, implements
    :meth:`saturate` and :meth:`step` (as :class:`VehicleModel`), and overrides the hooks
    it needs: :meth:`reset` at the start of a run, :meth:`commit` after a step was taken
    (a model with its own states, e.g. a drone's velocity, makes the step's states
    current) and :meth:`limits` (what a run summary reports). :meth:`of` turns an object
    with only the :class:`VehicleModel` protocol into one of these.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.VehicleBase.of(pc.Unicycle()).limits()["w_max"] == pc.Unicycle().w_max
    True
    >>> pc.VehicleBase.of(pc.Drone()).kind
    'drone'
    """

    input_names: tuple[str, str]
    v_max: float
    kind: str = "vehicle"  #: model name (the run summary's)
    #: the world's default tracking law, transit and avoidance for this model are those of
    #: :mod:`perimctl.navigation.fleet` (the design pipeline's law, which needs ``spec()``
    #: and ``model_state(poses, robots)``); False: the thesis's unicycle parts
    designed_parts: bool = False

    # the hooks are declared no-ops on purpose (a model overrides those it needs)
    def reset(self) -> None:  # noqa: B027
        """Forget the states of a previous run (called when a run starts). Default: none."""

    def commit(self) -> None:  # noqa: B027
        """Make the states of the last :meth:`step` current (called once per step taken;
        a step computed only to log the final row is not committed). Default: none."""

    def limits(self) -> dict[str, float]:
        """The model's actuator limits by name (default: ``{"v_max": v_max}``)."""
        return {"v_max": float(self.v_max)}

    @abstractmethod
    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        """The commands within the actuator limits (see :class:`VehicleModel`)."""

    @abstractmethod
    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        """Poses after holding ``commands`` for ``dt`` (see :class:`VehicleModel`)."""

    @staticmethod
    def of(part: Any) -> VehicleBase:
        """``part`` as a :class:`VehicleBase` (itself, or a protocol object).

        Raises
        ------
        InputError
            When ``part`` is not a :class:`VehicleModel`.
        """
        if isinstance(part, VehicleBase):
            return part
        if not isinstance(part, VehicleModel):
            raise InputError(
                "team.vehicle", "must be a VehicleModel (input_names, v_max, saturate(), step())"
            )
        return _ProtocolVehicle(part)


class _ProtocolVehicle(VehicleBase):
    """A :class:`VehicleModel` protocol object behind the declared default hooks."""

    def __init__(self, part: Any) -> None:
        self.part = part
        self.input_names = tuple(part.input_names)
        self.v_max = float(part.v_max)
        self.kind = type(part).__name__

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.part.saturate(commands)

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        return self.part.step(poses, commands, dt)


@dataclass(frozen=True)
class StepReach:
    """Where a robot can be after the next step, as an affine function of a command factor.

    A clearance layer slows robot ``k`` by a factor ``alpha_k`` in ``[0, 1]`` applied to
    the components ``scales[k]`` of its command. Over a step of ``dt`` from its current
    states (pose, velocity, ...) its displacement is then

    ``Delta_k(alpha) = drift_k + alpha rate_k dt``

    and, if all its commands are zero from then on, it coasts on along the straight segment
    from its new position to ``new position + hold_k + alpha hold_rate_k`` (a first-order
    lag decays; a kinematic robot stops at once: zero). ``coast_k`` is the same segment's
    vector from the *current* position with zero commands from now on. A layer that keeps
    the coasting segments of every pair apart keeps the positions apart at every step, and
    ``alpha = 0`` for everyone always keeps them (each new segment lies on the old one).

    Attributes
    ----------
    drift : ndarray, shape (R, 2)
        Displacement over the step with ``alpha = 0`` (m; zero without lag).
    rate : ndarray, shape (R, 2)
        Displacement per unit ``alpha`` over the step, divided by ``dt`` (m/s): the planar
        velocity the command adds.
    hold, hold_rate : ndarray, shape (R, 2)
        Coasting displacement after the step at ``alpha = 0`` and its increase per unit
        ``alpha`` (m).
    coast : ndarray, shape (R, 2)
        Coasting displacement from the current position with zero commands (m).
    scales : ndarray of bool, shape (R, 2)
        Which command components ``alpha`` multiplies.
    """

    drift: NDArray[np.float64]
    rate: NDArray[np.float64]
    hold: NDArray[np.float64]
    hold_rate: NDArray[np.float64]
    coast: NDArray[np.float64]
    scales: NDArray[np.bool_]

    @property
    def coasts(self) -> NDArray[np.bool_]:
        """``(R,)`` robots that do not stop at once (non-zero drift or coasting)."""
        parts = (self.drift, self.hold, self.hold_rate, self.coast)
        return np.any(np.column_stack([np.abs(a) for a in parts]) > 0.0, axis=1)


def _ground_reach(poses: NDArray[np.float64], commands: NDArray[np.float64]) -> StepReach:
    """:class:`StepReach` of a kinematic ground robot commanded ``(v, .)`` along its heading.

    Straight-line prediction ``Delta = alpha v dt (cos theta, sin theta)`` (``alpha``
    scales ``v``, the turn command is kept); no drift, no coasting: ``v = 0`` stops it.
    """
    c = _commands(commands)
    th = np.asarray(poses, dtype=float)[:, 2]
    zero = np.zeros((c.shape[0], 2))
    rate = np.column_stack([c[:, 0] * np.cos(th), c[:, 0] * np.sin(th)])
    scales = np.zeros((c.shape[0], 2), dtype=bool)
    scales[:, 0] = True
    return StepReach(zero, rate, zero, zero, zero, scales)


@register("vehicle", "unicycle", context=("v_max", "w_max"),
          summary="the thesis's differential-drive robot")  # fmt: skip
@dataclass(frozen=True)
class Unicycle(VehicleBase):
    """Differential-drive robot: ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = w``.

    The reference :class:`VehicleModel` (thesis Eq. 3.8-3.9), integrated exactly over a step
    with constant commands (:func:`perimctl.unicycle_step`) and saturated as
    :func:`perimctl.saturate_commands` does.

    Parameters
    ----------
    v_max : float
        Linear speed limit ``|v| <= v_max`` (m/s; the thesis's 0.5 m/s).
    w_max : float
        Angular speed limit ``|w| <= w_max`` (rad/s; the thesis's pi/8 rad/s).
    saturation : {"scale", "clip"}
        ``"scale"`` keeps the path curvature ``w / v``; ``"clip"`` clips each component.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.Unicycle().input_names, pc.Unicycle().v_max
    (('v', 'w'), 0.5)
    >>> pc.Unicycle(w_max=-1.0)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: robot.w_max: must be a finite number > 0, got -1.0
    """

    v_max: float = 0.5
    w_max: float = math.pi / 8
    saturation: Literal["scale", "clip"] = "scale"

    input_names: tuple[str, str] = ("v", "w")

    kind = "unicycle"  #: model name (class constant)

    def __post_init__(self) -> None:
        # one validation of the limits: the robot record's
        p = RobotParams(v_max=self.v_max, w_max=self.w_max, saturation=self.saturation)
        object.__setattr__(self, "v_max", p.v_max)
        object.__setattr__(self, "w_max", p.w_max)
        if tuple(self.input_names) != ("v", "w"):
            raise InputError("vehicle.input_names", "a unicycle's commands are ('v', 'w')")

    def robot(self, *, radius: float = 0.2, fov_radius: float = 1.0) -> RobotParams:
        """The :class:`perimctl.RobotParams` of a robot of this vehicle and body size."""
        return RobotParams(
            v_max=self.v_max,
            w_max=self.w_max,
            radius=radius,
            fov_radius=fov_radius,
            saturation=self.saturation,
        )

    def limits(self) -> dict[str, float]:
        """The actuator limits by name (for the run summary)."""
        return {"v_max": float(self.v_max), "w_max": float(self.w_max)}

    def spec(self) -> VehicleSpec:
        """The symbolic model (:func:`perimctl.control.design.unicycle_spec`)."""
        from ..control.design import unicycle_spec

        return unicycle_spec(v_max=self.v_max, w_max=self.w_max)

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(R, 2)`` commands ``(v, w)`` within ``v_max`` and ``w_max``."""
        c = _commands(commands)
        v, w = _saturate(
            np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1]),
            self.v_max, self.w_max, self.saturation,
        )  # fmt: skip
        return np.column_stack([v, w])

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        """Exact unicycle step (Eq. 3.8-3.9 with constant ``v``, ``w`` over ``dt``)."""
        c = _commands(commands)
        return unicycle_step(poses, c[:, 0], c[:, 1], dt)

    def step_reach(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> StepReach:
        """Reach over the next step (:class:`StepReach`): straight along the heading.

        ``Delta = alpha v dt (cos theta, sin theta)``, no drift or coasting (a kinematic
        robot stops with ``v = 0``). The exact step moves along the chord of the arc,
        ``alpha v dt sinc(w dt/2)`` at ``theta + w dt/2``; the straight prediction differs
        from it by at most ``|v| dt |w| dt / 2`` (the mean of ``e^{i t} - 1`` over ``t`` in
        ``[0, w dt]``; 0.25 mm at the thesis's limits and ``dt = 0.05 s``), well within the
        avoidance's margin.
        """
        return _ground_reach(poses, commands)


def _commands(commands: NDArray[np.float64]) -> NDArray[np.float64]:
    c = np.asarray(commands, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2:
        raise InputError("commands", f"must have shape (R, 2), got {c.shape}")
    if not np.isfinite(c).all():
        raise InputError("commands", "contain NaN or infinite values")
    return c


def _limit(name: str, value: Any, *, zero: bool = False, below: float | None = None) -> float:
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    v = float(value) if ok else math.nan
    if not (math.isfinite(v) and (v >= 0 if zero else v > 0)) or (below is not None and v >= below):
        rng = (
            f"in ({'0' if not zero else '[0'}, {below:g})" if below else (">= 0" if zero else "> 0")
        )
        raise InputError(f"robot.{name}", f"must be a finite number {rng}, got {value!r}")
    return v


class _Extra:
    """Per-robot extra states of a vehicle (velocity under lag, steering angle): the current
    ones and those of the last :meth:`step`, made current by :meth:`commit`."""

    def __init__(self, width: int) -> None:
        self.width = width
        self.now: NDArray[np.float64] | None = None
        self.pending: NDArray[np.float64] | None = None
        #: robots sharing the model, when a :class:`perimctl.Fleet` says (its group's size)
        self.size: int | None = None

    def get(self, n: int) -> NDArray[np.float64]:
        if self.now is None or self.now.shape[0] != n:
            self.now = np.zeros((n, self.width))
        return self.now

    def count(self, rows: int, robots: Any) -> int:
        """How many robots the states are for: the group's size where known, else the rows
        (all robots) or, for the first call with a subset, the largest index + 1."""
        if self.size is not None:
            return self.size
        if self.now is not None:
            return int(self.now.shape[0])
        return rows if robots is None else int(np.max(robots)) + 1


@dataclass(frozen=True)
class DroneKeys:
    """``[[robots]]`` keys of ``model = "drone"`` (:class:`Drone`)."""

    lag: float = setting(0.0, "velocity time constant (0: none)", unit="s", ge=0)


@register("vehicle", "drone", keys=DroneKeys, context=("v_max",),
          summary="a multirotor at fixed altitude (holonomic)")  # fmt: skip
@dataclass(frozen=True)
class Drone(VehicleBase):
    """A multirotor at fixed altitude: holonomic, velocity-commanded, ``|v| <= v_max``.

    The command is the horizontal velocity ``(v_x, v_y)`` (world frame); ``saturate`` scales
    it onto the disc ``|v| <= v_max``. With ``lag > 0`` the velocity follows the command
    through a first-order lag ``v' = (c - v) / lag``, integrated exactly over a step (the
    velocity then stays inside the same disc). The pose's ``theta`` is the direction of
    travel (kept while hovering). Tracking law: :class:`perimctl.DesignedController`.

    Parameters
    ----------
    v_max : float
        Speed limit (m/s).
    lag : float
        Velocity time constant (s); 0: the velocity is the command.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> d = pc.Drone(v_max=0.5)
    >>> c = d.saturate(np.array([[3.0, 4.0]]))
    >>> c.tolist()
    [[0.3, 0.4]]
    >>> d.step(np.zeros((1, 3)), c, 1.0).round(4).tolist()
    [[0.3, 0.4, 0.9273]]
    """

    v_max: float = 0.5
    lag: float = 0.0

    input_names: tuple[str, str] = ("vx", "vy")

    kind = "drone"  #: model name (class constant)
    designed_parts = True  #: its default parts are the design pipeline's

    def __post_init__(self) -> None:
        object.__setattr__(self, "v_max", _limit("v_max", self.v_max))
        object.__setattr__(self, "lag", _limit("lag", self.lag, zero=True))
        object.__setattr__(self, "_extra", _Extra(2))

    def limits(self) -> dict[str, float]:
        """The actuator limits by name."""
        return {"v_max": float(self.v_max), "lag": float(self.lag)}

    def spec(self) -> VehicleSpec:
        """The symbolic model (:func:`perimctl.control.design.drone_spec`)."""
        from ..control.design import drone_spec

        return drone_spec(v_max=self.v_max, lag=self.lag)

    def reset(self) -> None:
        """Forget the velocities (a new run starts at rest)."""
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        ex.now = ex.pending = None

    def velocity(self, n: int) -> NDArray[np.float64]:
        """``(n, 2)`` current velocities (the commands without lag)."""
        return self._extra.get(n).copy()  # type: ignore[attr-defined]

    def model_state(self, poses: NDArray[np.float64], robots: Any = None) -> NDArray[np.float64]:
        """States of :meth:`spec`: ``(x, y)``, or ``(x, y, v_x, v_y)`` with lag."""
        p = np.asarray(poses, dtype=float)
        if self.lag == 0.0:
            return p[:, :2].copy()
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        v = ex.get(ex.count(p.shape[0], robots))
        rows = np.arange(p.shape[0]) if robots is None else np.asarray(robots)
        return np.column_stack([p[:, :2], v[rows]])

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(R, 2)`` velocities scaled onto ``|v| <= v_max`` (direction kept)."""
        c = _commands(commands)
        speed = np.hypot(c[:, 0], c[:, 1])
        scale = np.minimum(1.0, self.v_max / np.maximum(speed, 1e-300))
        return c * scale[:, None]

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        """Poses after ``dt`` (exact for the lag); the new velocities wait for :meth:`commit`."""
        c = _commands(commands)
        p = np.asarray(poses, dtype=float)
        new = p.copy()
        if self.lag == 0.0:
            vel_end, disp = c, c * dt
        else:
            v0 = self._extra.get(p.shape[0])  # type: ignore[attr-defined]
            a = math.exp(-dt / self.lag)
            vel_end = c + (v0 - c) * a
            disp = c * dt + (v0 - c) * self.lag * (1.0 - a)
            self._extra.pending = vel_end  # type: ignore[attr-defined]
        new[:, :2] += disp
        moving = np.hypot(vel_end[:, 0], vel_end[:, 1]) > 1e-9
        new[moving, 2] = np.arctan2(vel_end[moving, 1], vel_end[moving, 0])
        return new

    def step_reach(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> StepReach:
        """Reach over the next step (:class:`StepReach`) from the current velocities.

        ``alpha`` scales the whole command ``c``. Without lag the velocity is the command:
        ``Delta = alpha c dt``, no coasting. With lag ``T`` the velocity ``u`` obeys
        ``u' = (alpha c - u) / T`` from ``u(0) = u_0``, so with ``a = exp(-dt / T)``::

            u(dt)  = a u_0 + (1 - a) alpha c
            Delta  = integral of u over dt = T (1 - a) u_0 + alpha c (dt - T (1 - a))

        (exactly :meth:`step`): ``drift = T (1 - a) u_0`` and ``rate = c (1 - T (1 - a) /
        dt)``. A drone commanded zero from velocity ``u`` coasts ``integral_0^inf u
        exp(-t / T) dt = T u`` along a straight line, hence ``hold = a T u_0``,
        ``hold_rate = (1 - a) T c`` and ``coast = T u_0``.
        """
        c = _commands(commands)
        n = c.shape[0]
        scales = np.ones((n, 2), dtype=bool)
        zero = np.zeros((n, 2))
        if self.lag == 0.0:
            return StepReach(zero, c.copy(), zero, zero, zero, scales)
        u0 = self._extra.get(np.asarray(poses).shape[0])  # type: ignore[attr-defined]
        a = math.exp(-dt / self.lag)
        k = self.lag * (1.0 - a)
        return StepReach(
            drift=u0 * k,
            rate=c * (1.0 - k / dt),
            hold=u0 * (a * self.lag),
            hold_rate=c * k,
            coast=u0 * self.lag,
            scales=scales,
        )

    def commit(self) -> None:
        """Make the velocities of the last :meth:`step` current."""
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        if ex.pending is not None:
            ex.now, ex.pending = ex.pending, None


@dataclass(frozen=True)
class CarKeys:
    """``[[robots]]`` keys of ``model = "car"`` (:class:`Car`)."""

    wheelbase: float = setting(0.3, "wheelbase", unit="m", gt=0)
    steer_max: float = setting(0.6, "steering-angle limit", unit="rad", gt=0, lt=1.5707963)
    steer_rate_max: float = setting(1.5, "steering-rate limit", unit="rad/s", gt=0)


@register("vehicle", "car", keys=CarKeys, context=("v_max",),
          summary="a car-like robot (kinematic bicycle)")  # fmt: skip
@dataclass(frozen=True)
class Car(VehicleBase):
    """A car-like robot: kinematic bicycle, forward only, steering angle and rate limits.

    ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = v tan(delta) / L``,
    ``delta' = sigma`` about the rear-axle midpoint. The command is ``(v, sigma)``: speed
    ``0 <= v <= v_max`` and steering rate ``|sigma| <= steer_rate_max``; the steering angle
    ``delta`` (kept by the model) stays within ``|delta| <= steer_max``. A step integrates
    ``delta`` and drives the arc of the mean curvature of the step. Tracking law:
    :class:`perimctl.DesignedController`.

    Parameters
    ----------
    wheelbase : float
        ``L`` (m).
    v_max : float
        Top speed (m/s).
    steer_max : float
        Steering-angle limit (rad, below pi/2).
    steer_rate_max : float
        Steering-rate limit (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> car = pc.Car(wheelbase=0.3)
    >>> car.saturate(np.array([[-0.2, 9.0], [0.9, -0.5]])).tolist()
    [[0.0, 1.5], [0.5, -0.5]]
    >>> round(car.min_turn_radius(), 4)
    0.4385
    """

    wheelbase: float = 0.3
    v_max: float = 0.5
    steer_max: float = 0.6
    steer_rate_max: float = 1.5

    input_names: tuple[str, str] = ("v", "sigma")

    kind = "car"  #: model name (class constant)
    designed_parts = True  #: its default parts are the design pipeline's

    def __post_init__(self) -> None:
        object.__setattr__(self, "wheelbase", _limit("wheelbase", self.wheelbase))
        object.__setattr__(self, "v_max", _limit("v_max", self.v_max))
        object.__setattr__(self, "steer_max", _limit("steer_max", self.steer_max,
                                                     below=math.pi / 2))  # fmt: skip
        object.__setattr__(self, "steer_rate_max", _limit("steer_rate_max", self.steer_rate_max))
        object.__setattr__(self, "_extra", _Extra(1))

    def limits(self) -> dict[str, float]:
        """The actuator limits by name."""
        return {"v_max": float(self.v_max), "wheelbase": float(self.wheelbase),
                "steer_max": float(self.steer_max),
                "steer_rate_max": float(self.steer_rate_max)}  # fmt: skip

    def min_turn_radius(self) -> float:
        """``L / tan(steer_max)`` (m)."""
        return float(np.float64(self.wheelbase / math.tan(self.steer_max)))

    def spec(self) -> VehicleSpec:
        """The symbolic model (:func:`perimctl.control.design.car_spec`)."""
        from ..control.design import car_spec

        return car_spec(wheelbase=self.wheelbase, v_max=self.v_max, steer_max=self.steer_max,
                        steer_rate_max=self.steer_rate_max)  # fmt: skip

    def reset(self) -> None:
        """Straighten the wheels (a new run starts with ``delta = 0``)."""
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        ex.now = ex.pending = None

    def steering(self, n: int) -> NDArray[np.float64]:
        """``(n,)`` current steering angles."""
        return self._extra.get(n)[:, 0].copy()  # type: ignore[attr-defined]

    def model_state(self, poses: NDArray[np.float64], robots: Any = None) -> NDArray[np.float64]:
        """States of :meth:`spec`: ``(x, y, theta, delta)``."""
        p = np.asarray(poses, dtype=float)
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        d = ex.get(ex.count(p.shape[0], robots))[:, 0]
        rows = np.arange(p.shape[0]) if robots is None else np.asarray(robots)
        return np.column_stack([p, d[rows]])

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(R, 2)`` commands with ``0 <= v <= v_max`` and ``|sigma| <= steer_rate_max``."""
        c = _commands(commands)
        return np.column_stack(
            [
                np.clip(c[:, 0], 0.0, self.v_max),
                np.clip(c[:, 1], -self.steer_rate_max, self.steer_rate_max),
            ]
        )

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]:
        """Poses after ``dt``; the new steering angles wait for :meth:`commit`."""
        c = _commands(commands)
        p = np.asarray(poses, dtype=float)
        d0 = self._extra.get(p.shape[0])[:, 0]  # type: ignore[attr-defined]
        d1 = np.clip(d0 + c[:, 1] * dt, -self.steer_max, self.steer_max)
        self._extra.pending = d1[:, None]  # type: ignore[attr-defined]
        w = c[:, 0] * np.tan(0.5 * (d0 + d1)) / self.wheelbase
        return unicycle_step(p, c[:, 0], w, dt)

    def step_reach(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> StepReach:
        """Reach over the next step (:class:`StepReach`): straight along the heading.

        ``Delta = alpha v dt (cos theta, sin theta)`` (``alpha`` scales ``v``, the steering
        rate is kept), no drift or coasting (``v = 0`` stops the car), as
        :meth:`Unicycle.step_reach`; the arc of the step differs from the straight
        prediction by at most ``v dt |kappa| v dt / 2`` with the step's mean curvature
        ``|kappa| <= tan(steer_max) / L`` (0.7 mm with the defaults at ``dt = 0.05 s``).
        """
        return _ground_reach(poses, commands)

    def commit(self) -> None:
        """Make the steering angles of the last :meth:`step` current."""
        ex: _Extra = self._extra  # type: ignore[attr-defined]
        if ex.pending is not None:
            ex.now, ex.pending = ex.pending, None
