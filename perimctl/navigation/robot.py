"""Unicycle robots: parameters, actuator saturation and exact kinematics (Eq. 3.8-3.9).

A robot is a differential-drive (unicycle) vehicle with pose ``(x, y, theta)`` driven by
a linear velocity ``v`` and an angular velocity ``w`` (Eq. 3.8-3.9)::

    x' = v cos(theta),   y' = v sin(theta),   theta' = w.

Everything here is vectorised over robots: poses are ``(R, 3)`` arrays, commands ``(R,)``.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> robot = pc.RobotParams()
>>> v, w = pc.saturate_commands(np.array([1.0]), np.array([0.1]),
...                             v_max=robot.v_max, w_max=robot.w_max)
>>> float(v[0]), float(w[0])
(0.5, 0.05)
>>> pc.unicycle_step(np.array([[0.0, 0.0, 0.0]]), v, w, 0.1).round(4)
array([[0.05  , 0.0001, 0.005 ]])
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.unicycle import _saturate_many, _unicycle_core
from .._validate import positive as _positive
from ..errors import InputError

__all__ = ["RobotParams", "saturate_commands", "unicycle_step", "wrap_angle"]


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters shared by every robot of a team.

    Parameters
    ----------
    v_max : float
        Linear speed limit ``|v| <= v_max`` in m/s (the thesis's 0.5 m/s by default).
    w_max : float
        Angular speed limit ``|w| <= w_max`` in rad/s (the thesis's pi/8 rad/s by default).
    radius : float
        Radius in m of the disc that circumscribes the robot. The thesis gives no
        value; 0.2 m is a typical small differential robot (e.g. a TurtleBot-class
        base). Robots must never come closer than ``2 * radius`` (centre to centre).
    fov_radius : float
        Radius in m of the (circular) field of view; the thesis uses the field of
        view area only as the split significance threshold lambda (Sec. 3.1.3.4) and
        gives no value; 1.0 m by default.
    saturation : {"scale", "clip"}
        How commands beyond the limits are brought within them, see
        :func:`saturate_commands` (default ``"scale"``: keep the path curvature).

    Raises
    ------
    InputError
        If a value is not a finite number > 0.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.RobotParams(radius=0.15).min_separation
    0.3
    >>> pc.RobotParams(v_max=0)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: robot.v_max: must be a finite number > 0, got 0.0
    """

    v_max: float = 0.5
    w_max: float = math.pi / 8
    radius: float = 0.2
    fov_radius: float = 1.0
    saturation: Literal["scale", "clip"] = "scale"

    def __post_init__(self) -> None:
        for name in ("v_max", "w_max", "radius", "fov_radius"):
            object.__setattr__(self, name, _positive(f"robot.{name}", getattr(self, name)))
        if self.saturation not in ("scale", "clip"):
            raise InputError(
                "robot.saturation", f"must be 'scale' or 'clip', got {self.saturation!r}"
            )

    def saturate(
        self, v: ArrayLike, w: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:func:`saturate_commands` with this robot's limits and saturation mode."""
        v, w = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(w, dtype=float))
        if not (np.isfinite(v).all() and np.isfinite(w).all()):
            raise InputError("commands", "contain NaN or infinite values")
        return _saturate(v, w, self.v_max, self.w_max, self.saturation)

    @property
    def min_separation(self) -> float:
        """The smallest admissible centre-to-centre distance, ``2 * radius`` (m)."""
        return 2.0 * self.radius


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to ``[-pi, pi)``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.wrap_angle(np.array([np.pi, 3 * np.pi / 2, -np.pi / 2])).round(4)
    array([-3.1416, -1.5708, -1.5708])
    """
    a = np.asarray(angle, dtype=float)
    return np.mod(a + np.pi, 2.0 * np.pi) - np.pi


def saturate_commands(
    v: ArrayLike,
    w: ArrayLike,
    *,
    v_max: float,
    w_max: float,
    mode: Literal["scale", "clip"] = "scale",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Limit commands to ``|v| <= v_max`` and ``|w| <= w_max``.

    Parameters
    ----------
    v, w : array_like
        Commanded linear (m/s) and angular (rad/s) velocities, broadcastable.
    v_max, w_max : float
        Limits (> 0).
    mode : {"scale", "clip"}
        ``"scale"`` (default) multiplies *both* commands of a robot by the same factor
        ``s = min(1, v_max/|v|, w_max/|w|)``, which keeps the path curvature ``w/v``:
        the robot drives the same arc, only slower, so a tracking robot does not
        swing wide of a tight bend when ``w`` saturates. ``"clip"`` clips each command
        independently (the plain actuator model; the curvature changes).

    Returns
    -------
    v, w : ndarray
        Saturated commands. The limits hold exactly (a final clip absorbs rounding).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> v, w = pc.saturate_commands([1.0, 0.2], [0.2, 1.0], v_max=0.5, w_max=0.4)
    >>> v.round(3), w.round(3)
    (array([0.5 , 0.08]), array([0.1, 0.4]))
    >>> v, w = pc.saturate_commands([1.0, 0.2], [0.2, 1.0], v_max=0.5, w_max=0.4, mode="clip")
    >>> v.round(3), w.round(3)
    (array([0.5, 0.2]), array([0.2, 0.4]))
    """
    v_max = _positive("v_max", v_max)
    w_max = _positive("w_max", w_max)
    if mode not in ("scale", "clip"):
        raise InputError("mode", f"must be 'scale' or 'clip', got {mode!r}")
    v, w = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(w, dtype=float))
    if not (np.isfinite(v).all() and np.isfinite(w).all()):
        raise InputError("commands", "contain NaN or infinite values")
    return _saturate(v, w, v_max, w_max, mode)


def _saturate(
    v: NDArray, w: NDArray, v_max: float, w_max: float, mode: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`saturate_commands` without input checks (finite float arrays, any shape)."""
    v, w = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(w, dtype=float))
    shape = v.shape
    vf = np.ascontiguousarray(v).reshape(-1)
    wf = np.ascontiguousarray(w).reshape(-1)
    out_v, out_w = np.empty(vf.size), np.empty(vf.size)
    _saturate_many(vf, wf, float(v_max), float(w_max), mode == "scale", out_v, out_w)
    return out_v.reshape(shape), out_w.reshape(shape)


def unicycle_step(poses: ArrayLike, v: ArrayLike, w: ArrayLike, dt: float) -> NDArray[np.float64]:
    """Advance unicycle poses by ``dt`` with constant commands, integrated exactly.

    For constant ``(v, w)`` over the step, Eq. 3.9 integrates in closed form to an arc::

        theta1 = theta0 + w dt
        x1     = x0 + v dt sinc(w dt / 2) cos(theta0 + w dt / 2)
        y1     = y0 + v dt sinc(w dt / 2) sin(theta0 + w dt / 2)

    with ``sinc(a) = sin(a)/a`` (``numpy.sinc`` of ``a/pi``), which equals the textbook
    ``(v/w)(sin(theta1) - sin(theta0))`` form but has no division by ``w`` and tends to
    the straight line ``v dt (cos theta0, sin theta0)`` smoothly as ``w -> 0``. The
    displacement is the chord of the arc, so its length is ``|v| dt sinc(w dt/2) <= |v| dt``
    (used by the collision-avoidance safety proof).

    Parameters
    ----------
    poses : array_like, shape (R, 3)
        Poses ``(x, y, theta)`` (m, m, rad).
    v, w : array_like, shape (R,)
        Linear (m/s) and angular (rad/s) velocities held during the step.
    dt : float
        Step length in s (> 0).

    Returns
    -------
    ndarray, shape (R, 3)
        New poses, ``theta`` wrapped to ``[-pi, pi)``.

    Raises
    ------
    InputError
        On wrong shapes, non-finite values or ``dt <= 0``.

    Examples
    --------
    A quarter circle of radius 1 m (v = 1 m/s, w = 1 rad/s, dt = pi/2 s):

    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.unicycle_step(np.zeros((1, 3)), [1.0], [1.0], np.pi / 2).round(6)
    array([[1.      , 1.      , 1.570796]])
    """
    dt = _positive("dt", dt)
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError("poses", f"must have shape (R, 3), got {p.shape}")
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    if v.shape != (p.shape[0],) or w.shape != (p.shape[0],):
        raise InputError(
            "commands", f"v and w must have shape ({p.shape[0]},), got {v.shape} and {w.shape}"
        )
    if not (np.isfinite(p).all() and np.isfinite(v).all() and np.isfinite(w).all()):
        raise InputError("poses/commands", "contain NaN or infinite values")
    out = np.empty(p.shape)
    _unicycle_core(
        np.ascontiguousarray(p), np.ascontiguousarray(v), np.ascontiguousarray(w), dt, out
    )
    return out
