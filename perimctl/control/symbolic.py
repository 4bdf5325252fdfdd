"""Symbolic derivation of the tracking controller with CasADi (thesis Sec. 3.3.4).

Every step that Sec. 3.3.4 does by hand is done here with CasADi SX expressions, in the
thesis's order, and each step also returns compiled :class:`casadi.Function` objects:

1. :func:`derive_error_dynamics` -- unicycle kinematics (Eq. 3.8-3.9), the robot-frame
   tracking error (Eq. 3.10), its time derivative along the model (Eq. 3.11) and the error
   dynamics in the feedback inputs ``u = (u1, u2)`` of Eq. 3.12-3.13 (Eq. 3.14 corrected);
2. :func:`linearize` -- the Jacobians ``A, B`` at ``e = 0, u = 0`` (Eq. 3.16) with
   :func:`casadi.jacobian`;
3. :func:`characteristic_polynomial` -- ``det(sI - A + BK)`` (Eq. 3.18-3.19) and the desired
   polynomial (Eq. 3.17), coefficients by :func:`casadi.poly_coeff`;
4. :func:`solve_gains` -- the gains matching the two (Eq. 3.20-3.22);
5. :func:`design_gains` -- the numeric design at one operating point.

The runtime schedule :class:`perimctl.control.gains.GainSchedule` is the closed form of step 4;
the tests check the two agree on a grid to 1e-12.

Examples
--------
>>> import perimctl as pc
>>> dyn = pc.derive_error_dynamics()
>>> print(dyn.edot_vw)
[(((e_y*w)-v)+(v_d*cos(e_theta))), ((v_d*sin(e_theta))-(e_x*w)), (w_d-w)]
>>> lin = pc.linearize(dyn)
>>> print(lin.A[1, :])
[[(-w_d), 00, v_d]]
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .gains import ControlDesignError

__all__ = [
    "CharacteristicPolynomial",
    "ErrorDynamics",
    "GainDesign",
    "GainSolution",
    "Linearization",
    "characteristic_polynomial",
    "derive_error_dynamics",
    "design_gains",
    "linearize",
    "solve_gains",
]


def _sym(*names: str) -> list[ca.SX]:
    return [ca.SX.sym(n) for n in names]


def _rotation_T(theta: ca.SX) -> ca.SX:
    """``R(theta)^T`` padded to 3x3, the matrix of Eq. 3.10."""
    c, s = ca.cos(theta), ca.sin(theta)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def _unicycle(theta: ca.SX, v: ca.SX, w: ca.SX) -> ca.SX:
    """Eq. 3.9: ``[v cos(theta), v sin(theta), w]``."""
    return ca.vertcat(v * ca.cos(theta), v * ca.sin(theta), w)


@dataclass(frozen=True, eq=False)
class ErrorDynamics:
    """Symbolic tracking-error dynamics (Eq. 3.8-3.14).

    Attributes
    ----------
    pose, reference : casadi.SX
        ``[x, y, theta]`` of the robot and ``[x_d, y_d, theta_d]`` of the reference.
    v, w, vd, wd : casadi.SX
        Robot velocities and feed-forward velocities (scalars).
    e : casadi.SX
        Error symbols ``[e_x, e_y, e_theta]``.
    u : casadi.SX
        Feedback input symbols ``[u1, u2]`` (Eq. 3.12).
    error : casadi.SX
        Eq. 3.10 as a function of ``pose`` and ``reference``.
    kinematics : casadi.SX
        Eq. 3.9, the robot's ``[x-dot, y-dot, theta-dot]``.
    edot_world : casadi.SX
        ``d error / dt`` by the chain rule along the robot *and* the reference (both
        unicycles), in world coordinates -- the raw derivative, before simplification.
    edot_vw : casadi.SX
        The same derivative written in ``e`` (Eq. 3.11): it is rotation and translation
        invariant, so it is obtained exactly by substituting the reference pose in terms of
        ``e`` and evaluating in the robot frame (``x = y = theta = 0``). Inputs ``v, w``.
    f : casadi.SX
        The error dynamics in the feedback inputs, ``e-dot = f(e, u; v_d, w_d)``, obtained by
        substituting Eq. 3.13 (``v = v_d cos e_theta - u1``, ``w = w_d - u2``) into
        ``edot_vw``; this is the corrected Eq. 3.14.
    error_fn : casadi.Function
        ``(pose, reference) -> e`` (Eq. 3.10).
    edot_world_fn : casadi.Function
        ``(pose, reference, v, w, vd, wd) -> e-dot``.
    edot_vw_fn : casadi.Function
        ``(e, v, w, vd, wd) -> e-dot`` (Eq. 3.11).
    f_fn : casadi.Function
        ``(e, u, vd, wd) -> e-dot`` (Eq. 3.14 corrected).
    """

    pose: ca.SX
    reference: ca.SX
    v: ca.SX
    w: ca.SX
    vd: ca.SX
    wd: ca.SX
    e: ca.SX
    u: ca.SX
    error: ca.SX
    kinematics: ca.SX
    edot_world: ca.SX
    edot_vw: ca.SX
    f: ca.SX
    error_fn: ca.Function
    edot_world_fn: ca.Function
    edot_vw_fn: ca.Function
    f_fn: ca.Function


def derive_error_dynamics() -> ErrorDynamics:
    """Derive the tracking error and its dynamics (Eq. 3.8-3.14) symbolically.

    Returns
    -------
    ErrorDynamics
        Expressions and compiled functions; see the class for each field.

    Notes
    -----
    The reference ``(x_d, y_d, theta_d)`` moves as a unicycle with the feed-forward
    velocities ``(v_d, w_d)`` (that is what Eq. 3.23-3.24 construct). Differentiating Eq. 3.10
    along both motions gives ``edot_world``; because it is invariant to rigid motions of the
    world frame it equals ``edot_vw`` evaluated in the robot frame, which the tests confirm
    numerically at random points.

    Examples
    --------
    >>> import perimctl as pc
    >>> print(pc.derive_error_dynamics().f[1])
    ((v_d*sin(e_theta))-(e_x*(w_d-u2)))
    """
    x, y, th, xd, yd, thd = _sym("x", "y", "theta", "x_d", "y_d", "theta_d")
    v, w, vd, wd = _sym("v", "w", "v_d", "w_d")
    ex, ey, eth = _sym("e_x", "e_y", "e_theta")
    u1, u2 = _sym("u1", "u2")
    pose, ref = ca.vertcat(x, y, th), ca.vertcat(xd, yd, thd)
    e_sym, u_sym = ca.vertcat(ex, ey, eth), ca.vertcat(u1, u2)

    error = _rotation_T(th) @ (ref - pose)  # Eq. 3.10
    kin = _unicycle(th, v, w)  # Eq. 3.9
    edot_world = ca.jtimes(error, pose, kin) + ca.jtimes(error, ref, _unicycle(thd, vd, wd))

    # reference pose in terms of the error: p_d = p + R(theta) e_xy, theta_d = theta + e_theta
    c, s = ca.cos(th), ca.sin(th)
    ref_of_e = ca.vertcat(x + c * ex - s * ey, y + s * ex + c * ey, th + eth)
    in_e = ca.substitute(edot_world, ref, ref_of_e)
    edot_vw = ca.substitute(in_e, pose, ca.DM.zeros(3))  # robot frame (Eq. 3.11)
    f = ca.substitute(edot_vw, ca.vertcat(v, w), ca.vertcat(vd * ca.cos(eth) - u1, wd - u2))

    return ErrorDynamics(
        pose=pose,
        reference=ref,
        v=v,
        w=w,
        vd=vd,
        wd=wd,
        e=e_sym,
        u=u_sym,
        error=error,
        kinematics=kin,
        edot_world=edot_world,
        edot_vw=edot_vw,
        f=f,
        error_fn=ca.Function("tracking_error", [pose, ref], [error], ["pose", "ref"], ["e"]),
        edot_world_fn=ca.Function(
            "edot_world",
            [pose, ref, v, w, vd, wd],
            [edot_world],
            ["pose", "ref", "v", "w", "vd", "wd"],
            ["edot"],
        ),
        edot_vw_fn=ca.Function(
            "edot_vw", [e_sym, v, w, vd, wd], [edot_vw], ["e", "v", "w", "vd", "wd"], ["edot"]
        ),
        f_fn=ca.Function("f", [e_sym, u_sym, vd, wd], [f], ["e", "u", "vd", "wd"], ["edot"]),
    )


@dataclass(frozen=True, eq=False)
class Linearization:
    """Jacobians of the error dynamics at an operating point (Eq. 3.16).

    Attributes
    ----------
    A, B : casadi.SX
        ``A = df/de``, ``B = df/du`` (3x3 and 3x2), functions of ``v_d, w_d``.
    vd, wd : casadi.SX
        The feed-forward symbols the matrices depend on.
    A_fn, B_fn : casadi.Function
        ``(vd, wd) -> A`` and ``(vd, wd) -> B``.
    about : str
        ``"nominal"`` (``e = 0, u = 0``, i.e. ``v = v_d, w = w_d``) or ``"zero_velocity"``
        (``e = 0, v = w = 0`` as Eq. 3.16's text literally says; inputs ``(v, w)``).
    """

    A: ca.SX
    B: ca.SX
    vd: ca.SX
    wd: ca.SX
    A_fn: ca.Function
    B_fn: ca.Function
    about: str

    def numeric(self, vd: float, wd: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` as numpy arrays at ``(v_d, w_d)``."""
        return np.array(self.A_fn(vd, wd)), np.array(self.B_fn(vd, wd))


def linearize(dyn: ErrorDynamics | None = None, *, about: str = "nominal") -> Linearization:
    """Linearise the error dynamics with :func:`casadi.jacobian` (Eq. 3.16).

    Parameters
    ----------
    dyn : ErrorDynamics, optional
        From :func:`derive_error_dynamics` (derived afresh if omitted).
    about : {"nominal", "zero_velocity"}, default "nominal"
        ``"nominal"``: ``e = 0`` and ``u = 0`` (the robot moves with the feed-forward
        velocities) -- this reproduces the printed matrices of Eq. 3.16. ``"zero_velocity"``:
        ``e = 0`` and ``v = w = 0`` as the text before Eq. 3.16 says, with inputs ``(v, w)``;
        it does *not* give Eq. 3.16 (see erratum CTL-3.16).

    Returns
    -------
    Linearization

    Examples
    --------
    >>> import perimctl as pc
    >>> A, B = pc.linearize().numeric(0.4, 0.1)
    >>> A
    array([[ 0. ,  0.1,  0. ],
           [-0.1,  0. ,  0.4],
           [ 0. ,  0. ,  0. ]])
    >>> B
    array([[1., 0.],
           [0., 0.],
           [0., 1.]])
    """
    dyn = derive_error_dynamics() if dyn is None else dyn
    if about == "nominal":
        expr, inp = dyn.f, dyn.u
    elif about == "zero_velocity":
        expr, inp = dyn.edot_vw, ca.vertcat(dyn.v, dyn.w)
    else:
        raise ControlDesignError("about", f"must be 'nominal' or 'zero_velocity', got {about!r}")
    point = ca.vertcat(dyn.e, inp)
    zero = ca.DM.zeros(point.shape[0])
    A = ca.substitute(ca.jacobian(expr, dyn.e), point, zero)
    B = ca.substitute(ca.jacobian(expr, inp), point, zero)
    return Linearization(
        A=A,
        B=B,
        vd=dyn.vd,
        wd=dyn.wd,
        A_fn=ca.Function("A", [dyn.vd, dyn.wd], [ca.densify(A)], ["vd", "wd"], ["A"]),
        B_fn=ca.Function("B", [dyn.vd, dyn.wd], [ca.densify(B)], ["vd", "wd"], ["B"]),
        about=about,
    )


@dataclass(frozen=True, eq=False)
class CharacteristicPolynomial:
    """Closed-loop and desired characteristic polynomials (Eq. 3.17-3.19).

    Attributes
    ----------
    s : casadi.SX
        The Laplace variable.
    k : casadi.SX
        Gain symbols ``[k1, k2, k3]``; ``K = [[k1, 0, 0], [0, k2, k3]]`` (Eq. 3.15).
    K : casadi.SX
        The 2x3 gain matrix.
    xi, wn : casadi.SX
        Design parameters of Eq. 3.17.
    vd, wd : casadi.SX
        Feed-forward symbols.
    g : casadi.SX
        ``det(sI - A + BK)`` (Eq. 3.18).
    g_coeffs : casadi.SX
        Its coefficients, highest power first (Eq. 3.19), via :func:`casadi.poly_coeff`.
    f : casadi.SX
        Desired polynomial ``(s + 2 xi wn)(s^2 + 2 xi wn s + wn^2)`` (Eq. 3.17).
    f_coeffs : casadi.SX
        Its coefficients, highest power first.
    g_fn, f_fn : casadi.Function
        ``(k, vd, wd) -> g_coeffs`` and ``(xi, wn) -> f_coeffs``.
    """

    s: ca.SX
    k: ca.SX
    K: ca.SX
    xi: ca.SX
    wn: ca.SX
    vd: ca.SX
    wd: ca.SX
    g: ca.SX
    g_coeffs: ca.SX
    f: ca.SX
    f_coeffs: ca.SX
    g_fn: ca.Function
    f_fn: ca.Function

    @property
    def matching(self) -> ca.SX:
        """Residuals ``g_coeffs - f_coeffs`` of the s^2, s^1, s^0 terms (Eq. 3.20)."""
        return self.g_coeffs[1:] - self.f_coeffs[1:]


def characteristic_polynomial(lin: Linearization | None = None) -> CharacteristicPolynomial:
    """Closed-loop characteristic polynomial of the linearised loop (Eq. 3.17-3.19).

    Parameters
    ----------
    lin : Linearization, optional
        From :func:`linearize` (nominal linearisation if omitted).

    Returns
    -------
    CharacteristicPolynomial

    Examples
    --------
    >>> import perimctl as pc
    >>> cp = pc.characteristic_polynomial()
    >>> cp.g_fn([1.4, 2.475, 1.4], 0.4, 0.1).full().ravel()
    array([1.  , 2.8 , 2.96, 1.4 ])
    >>> cp.f_fn(0.7, 1.0).full().ravel()
    array([1.  , 2.8 , 2.96, 1.4 ])
    """
    lin = linearize() if lin is None else lin
    s, xi, wn = _sym("s", "xi", "w_n")
    k1, k2, k3 = _sym("k1", "k2", "k3")
    k = ca.vertcat(k1, k2, k3)
    K = ca.vertcat(ca.horzcat(k1, 0, 0), ca.horzcat(0, k2, k3))
    g = ca.det(s * ca.SX.eye(3) - lin.A + lin.B @ K)  # Eq. 3.18
    g_coeffs = ca.poly_coeff(g, s)
    f = (s + 2 * xi * wn) * (s**2 + 2 * xi * wn * s + wn**2)  # Eq. 3.17
    f_coeffs = ca.poly_coeff(f, s)
    return CharacteristicPolynomial(
        s=s,
        k=k,
        K=K,
        xi=xi,
        wn=wn,
        vd=lin.vd,
        wd=lin.wd,
        g=g,
        g_coeffs=g_coeffs,
        f=f,
        f_coeffs=f_coeffs,
        g_fn=ca.Function("g", [k, lin.vd, lin.wd], [g_coeffs], ["k", "vd", "wd"], ["c"]),
        f_fn=ca.Function("f", [xi, wn], [f_coeffs], ["xi", "wn"], ["c"]),
    )


@dataclass(frozen=True, eq=False)
class GainSolution:
    """Symbolic gains solving the coefficient matching (Eq. 3.20-3.22).

    Attributes
    ----------
    k1, k2, k3 : casadi.SX
        Gains as expressions of ``xi, wn, vd, wd``: ``k1 = k3 = 2 xi wn`` (the choice of
        Eq. 3.21) and ``k2`` solved from the s^1 equation of Eq. 3.20 (linear in ``k2``).
    residual : casadi.SX
        The three matching residuals with these gains substituted (identically zero; the
        s^0 residual vanishes only with the ``k3 w_d^2`` term of Eq. 3.19).
    fn : casadi.Function
        ``(xi, wn, vd, wd) -> [k1, k2, k3]``.
    residual_fn : casadi.Function
        ``(xi, wn, vd, wd) -> residual``.
    cp : CharacteristicPolynomial
        The polynomials the gains were solved from.
    """

    k1: ca.SX
    k2: ca.SX
    k3: ca.SX
    residual: ca.SX
    fn: ca.Function
    residual_fn: ca.Function
    cp: CharacteristicPolynomial


def solve_gains(cp: CharacteristicPolynomial | None = None) -> GainSolution:
    """Solve the coefficient matching of Eq. 3.20 for the gains (Eq. 3.21-3.22).

    With ``k1 = k3`` the s^2 equation gives ``k1 = k3 = 2 xi wn`` (Eq. 3.21); the s^1
    equation is linear in ``k2`` and is solved exactly (``k2 = -r(0) / r'``, with ``r`` the
    residual, derivative by :func:`casadi.jacobian`), giving ``k2 = (wn^2 - w_d^2) / v_d``
    with the signed ``v_d`` (Eq. 3.22 corrected); the s^0 equation then holds identically.

    Parameters
    ----------
    cp : CharacteristicPolynomial, optional
        From :func:`characteristic_polynomial` (derived afresh if omitted).

    Returns
    -------
    GainSolution

    Examples
    --------
    >>> import perimctl as pc
    >>> sol = pc.solve_gains()
    >>> sol.fn(0.7, 1.0, -0.4, 0.1).full().ravel().round(12)
    array([ 1.4  , -2.475,  1.4  ])
    >>> bool(abs(sol.residual_fn(0.7, 1.0, -0.4, 0.1)).full().max() < 1e-12)
    True
    """
    cp = characteristic_polynomial() if cp is None else cp
    k1, k2, k3 = ca.vertsplit(cp.k)
    res = cp.matching
    # s^2: k1 + k3 = 4 xi wn with the symmetric choice k1 = k3 (Eq. 3.21)
    kk = ca.SX.sym("kk")
    r2 = ca.substitute(res[0], ca.vertcat(k1, k3), ca.vertcat(kk, kk))
    k13 = -ca.substitute(r2, kk, 0) / ca.jacobian(r2, kk)
    # s^1: linear in k2
    r1 = ca.substitute(res[1], ca.vertcat(k1, k3), ca.vertcat(k13, k13))
    k2_sol = -ca.substitute(r1, k2, 0) / ca.jacobian(r1, k2)
    sol = ca.vertcat(k13, k2_sol, k13)
    residual = ca.substitute(res, cp.k, sol)
    args = [cp.xi, cp.wn, cp.vd, cp.wd]
    names = ["xi", "wn", "vd", "wd"]
    return GainSolution(
        k1=k13,
        k2=k2_sol,
        k3=k13,
        residual=residual,
        fn=ca.Function("gains", args, [sol], names, ["k"]),
        residual_fn=ca.Function("gain_residual", args, [residual], names, ["r"]),
        cp=cp,
    )


_WN_RANGE = (1e-2, 1e2)  #: admissible natural frequencies (rad/s) of a design point
_VD_RANGE = (1e-3, 1e2)  #: admissible |v_d| (m/s) of a design point


def validate_design_point(*, xi: float, wn: float, vd: float, wd: float) -> None:
    """Raise :class:`ControlDesignError` unless ``(xi, wn, vd, wd)`` is a valid design point.

    Valid means: all finite, ``0 < xi < 1``, ``wn > |w_d|`` (so ``k2 v_d > 0``),
    ``v_d != 0`` (Eq. 3.17, 3.22), and within the ranges where the numerics are meaningful:
    ``0.01 <= wn <= 100`` rad/s and ``1e-3 <= |v_d| <= 100`` m/s.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.control.symbolic.validate_design_point(xi=0.7, wn=1.0, vd=0.0, wd=0.1)
    Traceback (most recent call last):
    ...
    perimctl.control.gains.ControlDesignError: vd: must be non-zero (k2 = (wn^2 - w_d^2) / v_d...
    """
    for name, value in (("xi", xi), ("wn", wn), ("vd", vd), ("wd", wd)):
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            raise ControlDesignError(name, f"must be a number, got {value!r}")
        if not np.isfinite(value):
            raise ControlDesignError(name, f"must be finite, got {value}")
    if not 0.0 < xi < 1.0:
        raise ControlDesignError("xi", f"must lie in (0, 1) (Eq. 3.17), got {xi:g}")
    if not wn > abs(wd):
        raise ControlDesignError(
            "wn", f"{wn:g} must exceed |w_d| = {abs(wd):g} (else k2 v_d <= 0, Eq. 3.22)"
        )
    if vd == 0.0:
        raise ControlDesignError(
            "vd", "must be non-zero (k2 = (wn^2 - w_d^2) / v_d is unbounded at v_d = 0)"
        )
    # numerically meaningful ranges: outside them k2 = (wn^2 - w_d^2) / v_d and the
    # closed-loop matrix overflow or lose every digit (the checks would be noise)
    if not _WN_RANGE[0] <= wn <= _WN_RANGE[1]:
        raise ControlDesignError(
            "wn", f"must lie in [{_WN_RANGE[0]:g}, {_WN_RANGE[1]:g}] rad/s, got {wn:g}"
        )
    if not _VD_RANGE[0] <= abs(vd) <= _VD_RANGE[1]:
        raise ControlDesignError(
            "vd", f"|v_d| must lie in [{_VD_RANGE[0]:g}, {_VD_RANGE[1]:g}] m/s, got {vd:g}"
        )
    k2 = (wn**2 - wd**2) / abs(vd)
    if not 1e-6 <= k2 * max(1.0, 1.0 / wn) <= 1e5 or not k2 / wn**2 <= 1e5:
        raise ControlDesignError(
            "vd",
            f"with wn = {wn:g} rad/s, |v_d| = {abs(vd):g} m/s gives k2 = {k2:.3g}: outside "
            "the range where the loop's numerics are meaningful (keep (wn^2 - w_d^2) / |v_d| "
            "within [1e-6, 1e5] x min(1, wn) and below 1e5 wn^2)",
        )


@dataclass(frozen=True, eq=False)
class GainDesign:
    """The controller designed at one operating point (Eq. 3.16-3.22).

    Attributes
    ----------
    xi, wn, vd, wd : float
        Design parameters and operating point.
    k1, k2, k3 : float
        Gains (Eq. 3.21-3.22, signed ``v_d``).
    K : numpy.ndarray
        2x3 gain matrix (Eq. 3.15 corrected, ``u = -K e``).
    A, B : numpy.ndarray
        Linearised error dynamics at the operating point (Eq. 3.16).
    desired_poles : numpy.ndarray
        Roots of Eq. 3.17: ``[-2 xi wn, -xi wn + j wn sqrt(1 - xi^2), -xi wn - j ...]``.
    """

    xi: float
    wn: float
    vd: float
    wd: float
    k1: float
    k2: float
    k3: float
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    desired_poles: np.ndarray

    @property
    def A_cl(self) -> np.ndarray:
        """Closed-loop matrix ``A - B K``."""
        return self.A - self.B @ self.K


def design_gains(*, xi: float, wn: float, vd: float, wd: float) -> GainDesign:
    """Design the tracking controller at one operating point (Eq. 3.16-3.22).

    Evaluates the symbolic solution of :func:`solve_gains` and the Jacobians of
    :func:`linearize` at ``(xi, wn, vd, wd)``.

    Parameters
    ----------
    xi : float
        Damping ratio, ``0 < xi < 1``.
    wn : float
        Natural frequency (rad/s), ``wn > |wd|``.
    vd : float
        Feed-forward linear velocity (m/s), non-zero (negative: backward motion).
    wd : float
        Feed-forward angular velocity (rad/s).

    Returns
    -------
    GainDesign

    Raises
    ------
    ControlDesignError
        For parameters outside the admissible set (see :func:`validate_design_point`).

    Examples
    --------
    >>> import perimctl as pc
    >>> d = pc.design_gains(xi=0.7, wn=1.0, vd=0.4, wd=0.1)
    >>> print(f"{d.k1:.3f} {d.k2:.4f} {d.k3:.3f}")
    1.400 2.4750 1.400
    >>> d.desired_poles.round(4)
    array([-1.4+0.j    , -0.7+0.7141j, -0.7-0.7141j])
    """
    validate_design_point(xi=xi, wn=wn, vd=vd, wd=wd)
    sol = solve_gains()
    k1, k2, k3 = (float(k) for k in np.array(sol.fn(xi, wn, vd, wd)).ravel())
    A, B = linearize().numeric(vd, wd)
    K = np.array([[k1, 0.0, 0.0], [0.0, k2, k3]])
    wdamp = wn * np.sqrt(1.0 - xi**2)
    poles = np.array([-2 * xi * wn + 0j, -xi * wn + 1j * wdamp, -xi * wn - 1j * wdamp])
    return GainDesign(
        xi=float(xi),
        wn=float(wn),
        vd=float(vd),
        wd=float(wd),
        k1=k1,
        k2=k2,
        k3=k3,
        K=K,
        A=A,
        B=B,
        desired_poles=poles,
    )
