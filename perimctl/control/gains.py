"""Runtime gain schedule, tracking error and control law (thesis Sec. 3.3.4).

This is the fast side of the tracking controller: the simulator evaluates it for
every robot at every step. Each formula here is the closed form of a CasADi
derivation in :mod:`perimctl.control.symbolic`; the tests check the two against
each other on a grid to 1e-12. Each formula is written once, as a compiled scalar
kernel in :mod:`perimctl._kernels.control`: the public, broadcasting functions below
validate their input and loop over it, and the simulator's per-step navigation kernel
calls it directly.

Conventions (all verified by derivation, see :mod:`perimctl.control.errata`):

* tracking error, Eq. 3.10: ``e = R(theta)^T (p_d - p)``, ``e_theta = theta_d - theta``
  wrapped to ``(-pi, pi]``;
* feedback inputs, Eq. 3.12: ``u1 = v_d cos(e_theta) - v``, ``u2 = w_d - w``;
* feedback law (Eq. 3.15 corrected): ``u = -K e`` with ``K = [[k1, 0, 0], [0, k2, k3]]``, so
  by Eq. 3.13 ``v = v_d cos(e_theta) + k1 e_x`` and ``w = w_d + k2 e_y + k3 e_theta``;
* gains, Eq. 3.21-3.22 corrected: ``k1 = k3 = 2 xi wn``, ``k2 = (wn^2 - w_d^2) / v_d`` with the
  *signed* ``v_d`` (the printed ``|v_d|`` destabilises backward motion).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> sched = pc.GainSchedule(xi=0.7, wn=1.0)
>>> g = sched(0.4, 0.1)
>>> print(f"{float(g.k1):.3f} {float(g.k2):.4f} {float(g.k3):.3f}")
1.400 2.4750 1.400
>>> e = pc.tracking_error([0.0, 0.0, 0.0], [1.0, 0.5, 0.2])
>>> v, w = pc.control_law(e, 0.4, 0.1, g)
>>> print(f"{float(v):.4f} {float(w):.4f}")
1.7920 1.6175
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._kernels.control import _errors_many, _k2_many, _law_many
from ..errors import InputError

__all__ = [
    "ControlDesignError",
    "GainSchedule",
    "Gains",
    "control_law",
    "tracking_error",
]

_FORMS = ("corrected", "thesis")


def _flat(*arrays: np.ndarray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast float arrays together; return the shape and C-contiguous flat copies."""
    b = np.broadcast_arrays(*arrays)
    return b[0].shape, [np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in b]


class ControlDesignError(InputError):
    """Invalid controller-design parameters (xi, wn, v_d, w_d, ...).

    Derives from :class:`perimctl.errors.InputError`, so the command line turns it into one
    line on stderr and exit code 2.

    Examples
    --------
    >>> import perimctl as pc
    >>> try:
    ...     pc.GainSchedule(xi=1.5)
    ... except pc.InputError as err:
    ...     print(err)
    xi: must lie in (0, 1) (Eq. 3.17), got 1.5
    """


def _wrap_pi(angle: ArrayLike) -> np.ndarray:
    """Wrap angles to the half-open interval ``(-pi, pi]`` (the range of Eq. 3.10's e_theta).

    Private on purpose: :func:`perimctl.wrap_angle` (navigation) wraps to ``[-pi, pi)``.

    Parameters
    ----------
    angle : array_like
        Angles in radians, any shape.

    Returns
    -------
    numpy.ndarray
        ``pi - mod(pi - angle, 2 pi)``, same shape as ``angle``.

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.control.gains import _wrap_pi
    >>> _wrap_pi(np.array([np.pi, -np.pi, 3 * np.pi / 2, 0.0])) / np.pi
    array([ 1. ,  1. , -0.5,  0. ])
    """
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


@dataclass(frozen=True, eq=False)
class Gains:
    """Controller gains ``K = [[k1, 0, 0], [0, k2, k3]]`` (Eq. 3.15, 3.21-3.22).

    Attributes
    ----------
    k1, k2, k3 : numpy.ndarray
        Broadcast arrays of equal shape (one entry per robot / sample).
    vd_floored : numpy.ndarray or None
        Boolean mask, True where ``|v_d|`` was raised to the schedule's ``vd_min`` before
        computing ``k2`` (None when built by hand).
    wd_clipped : numpy.ndarray or None
        Boolean mask, True where ``|w_d|`` exceeded ``wd_clip * wn`` and was clipped before
        computing ``k2`` (the path turns faster than the design allows).

    Examples
    --------
    >>> import perimctl as pc
    >>> g = pc.GainSchedule(xi=0.5, wn=1.0)([0.4, 0.01], [0.1, 0.1])
    >>> g.vd_floored.tolist(), g.n_adjusted
    ([False, True], 1)
    """

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    vd_floored: np.ndarray | None = None
    wd_clipped: np.ndarray | None = None

    @property
    def matrix(self) -> np.ndarray:
        """The gain matrices ``K``, shape ``(..., 2, 3)``."""
        k1, k2, k3 = np.broadcast_arrays(self.k1, self.k2, self.k3)
        z = np.zeros_like(k1)
        return np.stack([np.stack([k1, z, z], -1), np.stack([z, k2, k3], -1)], -2)

    @property
    def n_adjusted(self) -> int:
        """How many entries had ``v_d`` floored or ``w_d`` clipped."""
        masks = [m for m in (self.vd_floored, self.wd_clipped) if m is not None]
        if not masks:
            return 0
        return int(np.count_nonzero(np.logical_or.reduce(np.broadcast_arrays(*masks))))


def _finite(name: str, value: ArrayLike) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ControlDesignError(name, "must be finite (got NaN or inf)")
    return arr


@dataclass(frozen=True, kw_only=True)
class GainSchedule:
    """The runtime gain schedule ``k(v_d, w_d; xi, wn)`` (Eq. 3.21-3.22), vectorised.

    Places the closed-loop poles of the linearised error dynamics (Eq. 3.16) at the roots of
    Eq. 3.17, ``-2 xi wn`` and ``-xi wn +/- j wn sqrt(1 - xi^2)``, at every operating point.

    Parameters
    ----------
    xi : float, default 0.7
        Damping ratio, ``0 < xi < 1`` (Eq. 3.17).
    wn : float, default 1.0
        Natural frequency (rad/s), ``wn > 0``. Must exceed the largest ``|w_d|`` the path
        needs, otherwise ``k2 <= 0`` (check with :meth:`check_path`).
    vd_min : float, default 0.05
        Floor on ``|v_d|`` (m/s) used in ``k2 = (wn^2 - w_d^2) / v_d``: ``k2`` grows without
        bound as ``v_d -> 0`` (Sec. 3.3.4, condition 2). Below the floor the gain is that of
        ``sign(v_d) vd_min`` (``v_d = 0`` counts as forward) and the entry is flagged in
        :attr:`Gains.vd_floored`; the poles then are not exactly the design poles.
    form : {"corrected", "thesis"}, default "corrected"
        ``"corrected"`` divides by the signed ``v_d`` (correct for backward motion);
        ``"thesis"`` divides by ``|v_d|`` as Eq. 3.22 prints (unstable for ``v_d < 0``; kept to
        reproduce the thesis).
    wd_clip : float, default 0.95
        Runtime safeguard: when ``|w_d| > wd_clip * wn`` (the path turns faster than the
        design allows) ``w_d`` is clipped to ``+/- wd_clip * wn`` inside ``k2`` so that
        ``k2`` keeps its sign and stays finite; flagged in :attr:`Gains.wd_clipped`. The
        feed-forward ``w_d`` of the control law is not clipped.

    Raises
    ------
    ControlDesignError
        If ``xi`` is outside ``(0, 1)``, ``wn <= 0``, ``vd_min <= 0``, ``wd_clip`` outside
        ``(0, 1)`` or ``form`` is unknown.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> sched = pc.GainSchedule(xi=0.7, wn=1.0)
    >>> g = sched(np.array([0.4, -0.4]), np.array([0.1, 0.1]))
    >>> g.k2
    array([ 2.475, -2.475])
    >>> sched.check_path(0.39)
    >>> sched.check_path(1.2)
    Traceback (most recent call last):
    ...
    perimctl.control.gains.ControlDesignError: wn: 1 rad/s must exceed the largest |w_d| ...
    """

    xi: float = 0.7
    wn: float = 1.0
    vd_min: float = 0.05
    form: str = "corrected"
    wd_clip: float = 0.95

    def __post_init__(self) -> None:
        for name in ("xi", "wn", "vd_min", "wd_clip"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(
                value, int | float | np.integer | np.floating
            ):
                raise ControlDesignError(name, f"must be a number, got {value!r}")
            if not np.isfinite(value):
                raise ControlDesignError(name, f"must be finite, got {value}")
        if not 0.0 < self.xi < 1.0:
            raise ControlDesignError("xi", f"must lie in (0, 1) (Eq. 3.17), got {self.xi:g}")
        if not self.wn > 0.0:
            raise ControlDesignError("wn", f"must be > 0 (Eq. 3.17), got {self.wn:g}")
        if not self.vd_min > 0.0:
            raise ControlDesignError("vd_min", f"must be > 0, got {self.vd_min:g}")
        if not 0.0 < self.wd_clip < 1.0:
            raise ControlDesignError("wd_clip", f"must lie in (0, 1), got {self.wd_clip:g}")
        if self.form not in _FORMS:
            raise ControlDesignError("form", f"must be one of {_FORMS}, got {self.form!r}")

    def __call__(self, vd: ArrayLike, wd: ArrayLike) -> Gains:
        """Gains at the operating points ``(v_d, w_d)`` (broadcast together).

        Parameters
        ----------
        vd : array_like
            Feed-forward linear velocity (m/s, Eq. 3.23), signed.
        wd : array_like
            Feed-forward angular velocity (rad/s, Eq. 3.24).

        Returns
        -------
        Gains
            Finite gains, one entry per broadcast element.

        Raises
        ------
        ControlDesignError
            If ``vd`` or ``wd`` contain NaN or inf.
        """
        shape, (vd_f, wd_f) = _flat(_finite("vd", vd), _finite("wd", wd))
        k2 = np.empty(vd_f.size)
        floored = np.empty(vd_f.size, dtype=np.bool_)
        clipped = np.empty(vd_f.size, dtype=np.bool_)
        _k2_many(
            vd_f, wd_f, float(self.wn), float(self.vd_min), float(self.wd_clip),
            self.form == "corrected", k2, floored, clipped,
        )  # fmt: skip
        k13 = np.full(shape, 2.0 * self.xi * self.wn)
        return Gains(
            k1=k13,
            k2=k2.reshape(shape),
            k3=k13.copy(),
            vd_floored=floored.reshape(shape),
            wd_clipped=clipped.reshape(shape),
        )

    def check_path(self, wd_max: float) -> None:
        """Check that the design can follow a path needing turn rates up to ``wd_max``.

        ``k2 = (wn^2 - w_d^2) / v_d`` has the right sign only if ``wn > |w_d|``
        (Sec. 3.3.4, condition 1; the thesis's "strictly positive" claim needs it).

        Parameters
        ----------
        wd_max : float
            Largest ``|w_d|`` (rad/s) along the path, e.g. curvature times reference speed.

        Raises
        ------
        ControlDesignError
            If ``wn <= |wd_max|`` or ``wd_max`` is not finite.
        """
        wd_max = float(_finite("wd_max", wd_max))
        if not self.wn > abs(wd_max):
            raise ControlDesignError(
                "wn",
                f"{self.wn:g} rad/s must exceed the largest |w_d| = {abs(wd_max):g} rad/s the "
                "path requires (else k2 <= 0, Eq. 3.22)",
            )


def tracking_error(pose: ArrayLike, reference: ArrayLike) -> np.ndarray:
    """Tracking error in the robot frame (Eq. 3.10).

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        Robot poses ``[x, y, theta]``.
    reference : array_like, shape (..., 3)
        Reference poses ``[x_d, y_d, theta_d]`` (broadcast against ``pose``).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``[e_x, e_y, e_theta]`` with ``[e_x, e_y] = R(theta)^T [x_d - x, y_d - y]`` and
        ``e_theta = theta_d - theta`` wrapped to ``(-pi, pi]``.

    Raises
    ------
    InputError
        If the last axis does not have length 3.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.tracking_error([0.0, 0.0, np.pi / 2], [0.0, 1.0, np.pi / 2]).round(12)
    array([1., 0., 0.])
    """
    p = np.asarray(pose, dtype=float)
    r = np.asarray(reference, dtype=float)
    if p.shape[-1:] != (3,):
        raise InputError("pose", f"last axis must have length 3, got shape {p.shape}")
    if r.shape[-1:] != (3,):
        raise InputError("reference", f"last axis must have length 3, got shape {r.shape}")
    p, r = np.broadcast_arrays(p, r)
    shape = p.shape
    p = np.ascontiguousarray(p).reshape(-1, 3)
    out = np.empty(p.shape)
    _errors_many(p, np.ascontiguousarray(r).reshape(-1, 3), out)
    return out.reshape(shape)


def control_law(
    error: ArrayLike,
    vd: ArrayLike,
    wd: ArrayLike,
    gains: Gains,
    *,
    nonlinear: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity commands from the tracking error (Eq. 3.13 with the feedback of Eq. 3.15).

    Linear law (tangent linearisation, the thesis's controller)::

        u1 = -k1 e_x,  u2 = -k2 e_y - k3 e_theta
        v  = v_d cos(e_theta) - u1,   w = w_d - u2

    Nonlinear law (``nonlinear=True``, De Luca, Oriolo and Vendittelli), the one for which
    the Lyapunov derivative Eq. 3.26 holds: ``u2 = -k2 sinc(e_theta) e_y - k3 e_theta``
    with ``sinc(x) = sin(x) / x``; it equals the De Luca law
    ``u2 = -b v_d (sin e_theta / e_theta) e_y - k3 e_theta`` with ``b = k2 / v_d`` and reduces
    to the linear law as ``e_theta -> 0``.

    Parameters
    ----------
    error : array_like, shape (..., 3)
        Tracking error ``[e_x, e_y, e_theta]`` from :func:`tracking_error`.
    vd, wd : array_like, shape (...)
        Feed-forward velocities (Eq. 3.23-3.24).
    gains : Gains
        Gains broadcastable to the leading shape of ``error``.
    nonlinear : bool, default False
        Use the De Luca nonlinear ``u2`` instead of the linear one.

    Returns
    -------
    v, w : numpy.ndarray
        Linear and angular velocity commands, before actuator saturation.

    Examples
    --------
    >>> import perimctl as pc
    >>> g = pc.GainSchedule(xi=0.7, wn=1.0)(0.4, 0.0)
    >>> v, w = pc.control_law([0.0, 0.1, 0.0], 0.4, 0.0, g, nonlinear=True)
    >>> print(f"{float(v):.3f} {float(w):.3f}")
    0.400 0.250
    """
    e = np.asarray(error, dtype=float)
    if e.shape[-1:] != (3,):
        raise InputError("error", f"last axis must have length 3, got shape {e.shape}")
    shape, flat = _flat(
        e[..., 0], np.asarray(vd, dtype=float), np.asarray(wd, dtype=float),
        gains.k1, gains.k2, gains.k3,
    )  # fmt: skip
    _, vd_f, wd_f, k1, k2, k3 = flat
    e3 = np.ascontiguousarray(np.broadcast_to(e, (*shape, 3)), dtype=np.float64).reshape(-1, 3)
    v, w = np.empty(vd_f.size), np.empty(vd_f.size)
    _law_many(e3, vd_f, wd_f, k1, k2, k3, bool(nonlinear), v, w)
    if not shape:
        return v[0], w[0]
    return v.reshape(shape), w.reshape(shape)
