"""Vehicle models: what a command does to a robot's pose (thesis Eq. 3.8-3.9 for the unicycle).

A :class:`VehicleModel` is one part of the simulation loop (:class:`perimctl.World`): it
names the two components of its command, bounds them (actuator limits) and integrates the
pose ``(x, y, theta)`` of every robot of a team over one step. The thesis's robots are
differential-drive unicycles (:class:`Unicycle`, the reference implementation); a
holonomic single integrator (command ``(v_x, v_y)``) or a car-like model (command
``(v, steering angle)``) fits the same interface: the pose stays ``(x, y, theta)``, the
command stays two numbers per robot.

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
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .robot import RobotParams, _saturate, unicycle_step

__all__ = ["Unicycle", "VehicleModel"]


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
    """

    input_names: tuple[str, str]
    v_max: float

    def saturate(self, commands: NDArray[np.float64]) -> NDArray[np.float64]: ...

    def step(
        self, poses: NDArray[np.float64], commands: NDArray[np.float64], dt: float
    ) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class Unicycle:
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


def _commands(commands: NDArray[np.float64]) -> NDArray[np.float64]:
    c = np.asarray(commands, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2:
        raise InputError("commands", f"must have shape (R, 2), got {c.shape}")
    if not np.isfinite(c).all():
        raise InputError("commands", "contain NaN or infinite values")
    return c
