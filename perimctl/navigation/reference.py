"""The moving reference point on a perimeter and its feed-forward (Sec. 3.1.3.1, Eq. 3.23-3.24).

A robot tracking perimeter ``P`` follows a reference point ``p_d = P(u)`` that runs along the
spline in its own (counter-clockwise) orientation at a commanded speed ``s`` (m/s). Its state
is just the spline parameter ``u`` in ``[0, 1)``; everything here is vectorised over the
robots that share one perimeter.

* **Initial goal** (Sec. 3.1.3.1): the closest point of the curve to the robot
  (:func:`initial_reference_params`); the thesis takes the closest *calculated sample*, we
  refine it to the exact closest point of the spline.
* **Feed-forward** (Eq. 3.23-3.24, erratum NAV-FF): with ``u' = s / |P_u(u)|``,
  ``x_d' = x_u u'``, ``x_d'' = x_uu u'^2 + x_u u''`` and the ``u''`` terms cancel in
  Eq. 3.24, so ``v_d = s`` and ``w_d = (y_uu x_u - x_uu y_u) / |P_u|^2 * u' = kappa(u) s``;
  ``theta_d = atan2(y_u, x_u)`` (:func:`reference_states`).
* **Advance** (:func:`advance_reference_params`): ``u`` is moved ``s dt`` along the curve by a
  second-order Taylor step of ``u(s)`` (error O((s dt)^3) per step, from the derivatives the
  feed-forward needs anyway: far cheaper than an arclength inversion).
* **Carrying across refit / merge / split** (:func:`carry_reference_params`): the current
  reference *point* is projected onto the new curve (locally, ``near`` the old parameter,
  for a refit that keeps the parametrisation; globally after a merge or split). The jump
  of the reference point is then at most the distance from the old point to the new curve,
  i.e. bounded by how much the curve moved there.
* **Governor** (:func:`governed_speed`): when the robot lags (saturation, avoidance) the
  reference slows down, so that it cannot run away from the robot.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=5)
>>> u = pc.initial_reference_params(per, [[3.0, 0.0]])
>>> ref = pc.reference_states(per, u, speed=0.4)
>>> ref.round(4) + 0.0                 # x_d, y_d, theta_d, v_d, w_d = kappa s
array([[2.    , 0.    , 1.5708, 0.4   , 0.2   ]])
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels.reference import _advance_many, _governed_many
from ..errors import InputError
from ..perimeter import Perimeter

__all__ = [
    "advance_reference_params",
    "carry_reference_params",
    "governed_speed",
    "initial_reference_params",
    "reference_states",
]


def _points(points: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2:
        raise InputError("positions", f"must have shape (R, 2) or (R, 3), got {p.shape}")
    if not np.isfinite(p[:, :2]).all():
        raise InputError("positions", "contain NaN or infinite values")
    return p[:, :2]


def _params(params: ArrayLike, n: int | None = None) -> NDArray[np.float64]:
    u = np.asarray(params, dtype=float).reshape(-1)
    if n is not None and u.shape != (n,):
        raise InputError("params", f"must have shape ({n},), got {u.shape}")
    if not np.isfinite(u).all():
        raise InputError("params", "contain NaN or infinite values")
    return u


def _frame(perimeter: Perimeter, u: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Point, first and second ``u``-derivatives of the curve at ``u`` (any real ``u``).

    Calls the periodic :attr:`Perimeter.spline` directly (hot path; ``evaluate`` would only
    add the ``mod 1`` that the periodic extrapolation already does).
    """
    spl = perimeter.spline
    return spl(u), spl(u, 1), spl(u, 2)


def _advance(u: NDArray, h: NDArray, d1: NDArray, d2: NDArray) -> NDArray:
    """:func:`_advance_core` over arrays ``u``, ``h`` (R,) and frames ``d1``, ``d2`` (R, 2)."""
    out = np.empty(u.shape)
    _advance_many(
        np.ascontiguousarray(u, dtype=np.float64), np.ascontiguousarray(h, dtype=np.float64),
        np.ascontiguousarray(d1, dtype=np.float64), np.ascontiguousarray(d2, dtype=np.float64),
        out,
    )  # fmt: skip
    return out


def initial_reference_params(perimeter: Perimeter, positions: ArrayLike) -> NDArray[np.float64]:
    """Initial goal: the parameter of the closest curve point to each robot (Sec. 3.1.3.1).

    Parameters
    ----------
    perimeter : Perimeter
        The assigned perimeter.
    positions : array_like, shape (R, 2) or (R, 3)
        Robot positions (or poses).

    Returns
    -------
    ndarray, shape (R,)
        Parameters ``u`` in ``[0, 1)``.

    Examples
    --------
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=60), degree=5)
    >>> u = pc.initial_reference_params(per, [[0.0, 3.0], [-0.5, 0.0]])
    >>> per.evaluate(u).round(6) + 0.0
    array([[ 0.,  1.],
           [-1.,  0.]])
    """
    xy = _points(positions)
    return np.asarray(perimeter.closest_point(xy).param, dtype=float).reshape(-1)


def carry_reference_params(
    perimeter: Perimeter,
    points: ArrayLike,
    *,
    near: ArrayLike | None = None,
    window: float = 0.05,
) -> NDArray[np.float64]:
    """Carry references onto a new curve by projecting their points (refit, merge, split).

    Parameters
    ----------
    perimeter : Perimeter
        The new (refitted, merged or split) perimeter.
    points : array_like, shape (R, 2)
        The current reference points on the old curve (``NavigationStep.reference[:, :2]``).
    near : array_like, shape (R,), optional
        The old parameters. Give them after a :meth:`Perimeter.refit` that keeps the
        parametrisation (the search then stays within ``+-window`` of them, so the reference
        cannot hop to another part of a thin curve); omit them after a merge or a split,
        where the new parametrisation is unrelated to the old one (global search).
    window : float
        Half-width in ``u`` of the local search.

    Returns
    -------
    ndarray, shape (R,)
        Parameters on the new curve. The new reference point is the (local) closest point to
        the old one, so the reference jumps by at most the distance the curve moved there.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=60), degree=5)
    >>> u = np.array([0.1, 0.6])
    >>> moved = per.refit(per.samples * 1.05)           # the perimeter grew by 5 cm
    >>> u2 = pc.carry_reference_params(moved, per.evaluate(u), near=u)
    >>> np.linalg.norm(moved.evaluate(u2) - per.evaluate(u), axis=1).round(6)
    array([0.05, 0.05])
    """
    xy = _points(points)
    if near is None:
        cp = perimeter.closest_point(xy)
    else:
        u0 = _params(near, xy.shape[0])
        cp = perimeter.closest_point(xy, near=u0, window=window)
    return np.asarray(cp.param, dtype=float).reshape(-1)


def reference_states(
    perimeter: Perimeter, params: ArrayLike, *, speed: ArrayLike
) -> NDArray[np.float64]:
    """Reference poses and feed-forward velocities (Eq. 3.23-3.24).

    Parameters
    ----------
    perimeter : Perimeter
        The followed perimeter.
    params : array_like, shape (R,)
        Reference parameters ``u``.
    speed : array_like, shape (R,) or scalar
        Reference speed ``s`` along the curve (m/s, >= 0; counter-clockwise).

    Returns
    -------
    ndarray, shape (R, 5)
        Columns ``x_d, y_d, theta_d, v_d, w_d`` with ``theta_d = atan2(y_u, x_u)``,
        ``v_d = s`` (Eq. 3.23, ``+`` sign: forward) and ``w_d = kappa(u) s`` (Eq. 3.24 with
        the chain rule ``d/dt = u' d/du``, ``u' = s/|P_u|``; erratum NAV-FF).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=80, radius=2.0), degree=5)
    >>> pc.reference_states(per, [0.125], speed=0.5)[:, 2:].round(4)   # heading 3 pi / 4
    array([[2.3562, 0.5   , 0.25  ]])
    """
    u = _params(params)
    s = np.broadcast_to(np.asarray(speed, dtype=float), u.shape)
    if not np.isfinite(s).all() or np.any(s < 0.0):
        raise InputError("speed", "must be finite and >= 0")
    p, d1, d2 = _frame(perimeter, u)
    norm2 = np.einsum("ij,ij->i", d1, d1)
    if np.any(norm2 <= 0.0):
        raise InputError(f"perimeter {perimeter.name!r}", "has a singular point (P_u = 0)")
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    kappa = cross / norm2**1.5
    out = np.empty((u.size, 5))
    out[:, :2] = p
    out[:, 2] = np.arctan2(d1[:, 1], d1[:, 0])
    out[:, 3] = s
    out[:, 4] = kappa * s
    return out


def advance_reference_params(
    perimeter: Perimeter, params: ArrayLike, *, speed: ArrayLike, dt: float
) -> NDArray[np.float64]:
    """Move references ``speed * dt`` along the curve (counter-clockwise).

    Second-order Taylor step of the arclength parametrisation ``u(s)``, ``h = s dt``::

        u_new = u + h / |P_u| - h^2 (P_u . P_uu) / (2 |P_u|^4)

    (local error O(h^3); uses only the derivatives the feed-forward needs anyway).

    Parameters
    ----------
    perimeter : Perimeter
        The followed perimeter.
    params : array_like, shape (R,)
        Current parameters.
    speed : array_like, shape (R,) or scalar
        Speeds (m/s, >= 0).
    dt : float
        Step (s, > 0).

    Returns
    -------
    ndarray, shape (R,)
        New parameters in ``[0, 1)``.

    Examples
    --------
    Once around a circle of length 2 pi at 0.5 m/s takes 4 pi s:

    >>> import numpy as np
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=80), degree=5)
    >>> u = np.array([0.0])
    >>> for _ in range(1000):
    ...     u = pc.advance_reference_params(per, u, speed=0.5, dt=np.pi / 250)
    >>> per.evaluate(u).round(3)
    array([[1., 0.]])
    """
    u = _params(params)
    s = np.broadcast_to(np.asarray(speed, dtype=float), u.shape)
    if not np.isfinite(s).all() or np.any(s < 0.0):
        raise InputError("speed", "must be finite and >= 0")
    dt = float(dt)
    if not math.isfinite(dt) or dt <= 0.0:
        raise InputError("dt", f"must be a finite number > 0, got {dt}")
    _, d1, d2 = _frame(perimeter, u)
    return _advance(u, s * dt, d1, d2)


def governed_speed(
    speed: float, along_error: ArrayLike, *, free: float, stop: float
) -> NDArray[np.float64]:
    """Reference speed slowed when the robot lags behind (the reference governor).

    ``s_eff = speed * clip((stop - e_along) / (stop - free), 0, 1)``: full speed while the
    along-track lag ``e_along`` (how far the reference is ahead of the robot along the
    curve's tangent, m) is at most ``free``, zero from ``stop`` on. A robot held back by
    saturation or collision avoidance therefore finds its reference waiting at most ``stop``
    ahead, and tracking recovers instead of the reference running away unboundedly. The
    thesis has no such rule (its reference advances regardless).

    Parameters
    ----------
    speed : float
        Nominal reference speed (m/s).
    along_error : array_like
        Along-track lag ``(p_d - p) . t_d`` (m).
    free, stop : float
        Lags (m) with ``0 <= free < stop``.

    Returns
    -------
    ndarray
        Effective speeds, same shape as ``along_error``.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.governed_speed(0.4, [-1.0, 0.2, 0.4, 0.6, 2.0], free=0.2, stop=0.6)
    array([0.4, 0.4, 0.2, 0. , 0. ])
    """
    if not (0.0 <= free < stop):
        raise InputError("governor", f"needs 0 <= free < stop, got free={free}, stop={stop}")
    e = np.asarray(along_error, dtype=float)
    out = np.empty(e.shape)
    _governed_many(
        float(speed), np.ascontiguousarray(e).reshape(-1), float(free), float(stop),
        out.reshape(-1),
    )  # fmt: skip
    return out
