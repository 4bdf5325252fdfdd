"""Stability analysis of the tracking loop (thesis Sec. 3.3.4.1, Eq. 3.25-3.26).

* :func:`lyapunov_linear` -- frozen-time linear loop ``A_cl = A - B K`` (Eq. 3.16): solve
  ``A_cl^T P + P A_cl = -Q`` with :func:`control.lyap` and check ``P > 0``;
* :func:`lyapunov_vdot` -- the derivative of the thesis's ``V`` (Eq. 3.25) derived with CasADi
  along the *nonlinear* error dynamics with the nonlinear law of De Luca, Oriolo and
  Vendittelli (it equals Eq. 3.26) and, for comparison, with the linear law along the
  linearised model (it does not, see erratum CTL-3.26);
* :func:`lyapunov_nonlinear` -- integrates the nonlinear closed loop with
  :func:`scipy.integrate.solve_ivp` from many seeded random initial errors and checks that
  ``V`` never increases and that the error converges.

Examples
--------
>>> import perimctl as pc
>>> lin = pc.lyapunov_linear(xi=0.7, wn=1.0, vd=0.4, wd=0.1)
>>> lin.positive_definite
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .gains import ControlDesignError, GainSchedule, _wrap_pi, control_law
from .symbolic import ErrorDynamics, derive_error_dynamics, design_gains, linearize

__all__ = [
    "LinearLyapunov",
    "LyapunovDerivative",
    "NonlinearLyapunovCheck",
    "lyapunov_linear",
    "lyapunov_nonlinear",
    "lyapunov_vdot",
]


@dataclass(frozen=True, eq=False)
class LinearLyapunov:
    """Lyapunov certificate of the frozen-time linearised closed loop.

    Attributes
    ----------
    A_cl : numpy.ndarray
        ``A - B K`` at the operating point (Eq. 3.16, 3.21-3.22).
    Q, P : numpy.ndarray
        ``A_cl^T P + P A_cl = -Q``, ``P`` from :func:`control.lyap`.
    eigvals_P : numpy.ndarray
        Eigenvalues of ``P`` (ascending).
    residual : float
        Max-abs residual of the Lyapunov equation.
    positive_definite : bool
        ``P`` symmetric with all eigenvalues > 0.
    """

    A_cl: np.ndarray
    Q: np.ndarray
    P: np.ndarray
    eigvals_P: np.ndarray
    residual: float
    positive_definite: bool


def lyapunov_linear(
    *, xi: float, wn: float, vd: float, wd: float, Q: ArrayLike | None = None
) -> LinearLyapunov:
    """Solve the Lyapunov equation of the linearised closed loop with ``ct.lyap``.

    Parameters
    ----------
    xi, wn, vd, wd : float
        Design point (see :func:`perimctl.design_gains`).
    Q : array_like, shape (3, 3), optional
        Symmetric positive-definite weight (identity by default).

    Returns
    -------
    LinearLyapunov

    Raises
    ------
    ControlDesignError
        For an inadmissible design point or a ``Q`` that is not 3x3 symmetric positive
        definite.

    Examples
    --------
    >>> import perimctl as pc
    >>> r = pc.lyapunov_linear(xi=0.5, wn=2.0, vd=-0.3, wd=0.2)
    >>> r.positive_definite, r.residual < 1e-12
    (True, True)
    """
    import control as ct  # lazy: python-control costs ~1.5 s at import

    d = design_gains(xi=xi, wn=wn, vd=vd, wd=wd)
    Qm = np.eye(3) if Q is None else np.asarray(Q, dtype=float)
    if Qm.shape != (3, 3) or not np.allclose(Qm, Qm.T) or np.linalg.eigvalsh(Qm).min() <= 0:
        raise ControlDesignError("Q", "must be a 3x3 symmetric positive-definite matrix")
    A_cl = d.A_cl
    P = np.asarray(ct.lyap(A_cl.T, Qm), dtype=float)
    res = float(np.abs(A_cl.T @ P + P @ A_cl + Qm).max())
    eig = np.linalg.eigvalsh(0.5 * (P + P.T))
    pd = bool(np.allclose(P, P.T, atol=1e-12) and eig.min() > 0)
    return LinearLyapunov(A_cl=A_cl, Q=Qm, P=P, eigvals_P=eig, residual=res, positive_definite=pd)


@dataclass(frozen=True, eq=False)
class LyapunovDerivative:
    """Symbolic ``V`` (Eq. 3.25) and its time derivatives along the closed loops.

    Attributes
    ----------
    e : casadi.SX
        ``[e_x, e_y, e_theta]``.
    k : casadi.SX
        ``[k1, k2, k3]``; here ``k2`` is the constant of ``V`` (De Luca's ``b``).
    vd, wd : casadi.SX
        Feed-forward velocities.
    V : casadi.SX
        ``k2/2 (e_x^2 + e_y^2) + e_theta^2 / 2`` (Eq. 3.25).
    u_nonlinear : casadi.SX
        De Luca's law ``u1 = -k1 e_x``, ``u2 = -k2 v_d (sin e_th / e_th) e_y - k3 e_th``
        (undefined at ``e_th = 0`` as written; evaluate the functions away from it).
    u_linear : casadi.SX
        The linear law ``u = -K e`` (Eq. 3.15 corrected).
    vdot_nonlinear : casadi.SX
        ``grad V . f(e, u_nonlinear)`` along the nonlinear error dynamics.
    vdot_linearized : casadi.SX
        ``grad V . (A e + B u_linear)`` along the linearised model (Eq. 3.16), what the thesis
        says it computes.
    eq_3_26 : casadi.SX
        The printed ``-k1 k2 e_x^2 - k3 e_theta^2``.
    V_fn, vdot_nonlinear_fn, vdot_linearized_fn, eq_3_26_fn : casadi.Function
        Each ``(e, k, vd, wd) -> scalar``.
    """

    e: ca.SX
    k: ca.SX
    vd: ca.SX
    wd: ca.SX
    V: ca.SX
    u_nonlinear: ca.SX
    u_linear: ca.SX
    vdot_nonlinear: ca.SX
    vdot_linearized: ca.SX
    eq_3_26: ca.SX
    V_fn: ca.Function
    vdot_nonlinear_fn: ca.Function
    vdot_linearized_fn: ca.Function
    eq_3_26_fn: ca.Function


def lyapunov_vdot(dyn: ErrorDynamics | None = None) -> LyapunovDerivative:
    """Derive ``V-dot`` of Eq. 3.25 symbolically (checks Eq. 3.26).

    Parameters
    ----------
    dyn : ErrorDynamics, optional
        From :func:`perimctl.derive_error_dynamics`.

    Returns
    -------
    LyapunovDerivative

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> ly = pc.lyapunov_vdot()
    >>> args = ([0.3, -0.2, 0.5], [1.4, 6.0, 1.4], 0.4, 0.1)
    >>> bool(abs(float(ly.vdot_nonlinear_fn(*args)) - float(ly.eq_3_26_fn(*args))) < 1e-12)
    True
    >>> bool(abs(float(ly.vdot_linearized_fn(*args)) - float(ly.eq_3_26_fn(*args))) < 1e-3)
    False
    """
    dyn = derive_error_dynamics() if dyn is None else dyn

    e, vd, wd = dyn.e, dyn.vd, dyn.wd
    ex, ey, eth = ca.vertsplit(e)
    k1, k2, k3 = ca.SX.sym("k1"), ca.SX.sym("k2"), ca.SX.sym("k3")
    k = ca.vertcat(k1, k2, k3)
    V = k2 / 2 * (ex**2 + ey**2) + eth**2 / 2  # Eq. 3.25
    u_nl = ca.vertcat(-k1 * ex, -k2 * vd * (ca.sin(eth) / eth) * ey - k3 * eth)
    u_lin = ca.vertcat(-k1 * ex, -k2 * ey - k3 * eth)
    grad = ca.gradient(V, e)
    f_nl = ca.substitute(dyn.f, dyn.u, u_nl)
    vdot_nl = ca.dot(grad, f_nl)
    lin = linearize(dyn)
    vdot_lin = ca.dot(grad, lin.A @ e + lin.B @ u_lin)
    eq326 = -k1 * k2 * ex**2 - k3 * eth**2

    def fn(name: str, expr: ca.SX) -> ca.Function:
        return ca.Function(name, [e, k, vd, wd], [expr], ["e", "k", "vd", "wd"], [name])

    return LyapunovDerivative(
        e=e,
        k=k,
        vd=vd,
        wd=wd,
        V=V,
        u_nonlinear=u_nl,
        u_linear=u_lin,
        vdot_nonlinear=vdot_nl,
        vdot_linearized=vdot_lin,
        eq_3_26=eq326,
        V_fn=fn("V", V),
        vdot_nonlinear_fn=fn("vdot_nonlinear", vdot_nl),
        vdot_linearized_fn=fn("vdot_linearized", vdot_lin),
        eq_3_26_fn=fn("eq_3_26", eq326),
    )


@dataclass(frozen=True, eq=False)
class NonlinearLyapunovCheck:
    """Result of :func:`lyapunov_nonlinear`.

    Attributes
    ----------
    t : numpy.ndarray, shape (nt,)
        Sample times.
    errors : numpy.ndarray, shape (n, nt, 3)
        Error trajectories, ``e_theta`` wrapped to ``(-pi, pi]`` (the law is applied to the
        wrapped error, as :func:`perimctl.tracking_error` delivers it at runtime).
    V : numpy.ndarray, shape (n, nt)
        Eq. 3.25 along each trajectory, with the constant ``b = k2 / v_d`` of each run.
    vd, wd, b : numpy.ndarray, shape (n,)
        Constant reference velocities and Lyapunov constant of each run.
    max_increase : float
        Largest increase of ``V`` between consecutive samples, relative to ``V(0)``.
    final_error : numpy.ndarray, shape (n,)
        ``|e(T)|``.
    nonlinear : bool
        Which law was simulated (see :func:`lyapunov_nonlinear`).
    checks : dict of str to bool
        ``V_nonincreasing`` (``max_increase <= tol``), ``converged`` (all
        ``final_error <= converge_tol``), ``vdot_matches_eq_3_26`` (the RHS-evaluated
        ``V-dot`` equals Eq. 3.26 at every sample to 1e-9 relative).
    """

    t: np.ndarray
    errors: np.ndarray
    V: np.ndarray
    vd: np.ndarray
    wd: np.ndarray
    b: np.ndarray
    max_increase: float
    final_error: np.ndarray
    checks: dict[str, bool] = field(default_factory=dict)
    nonlinear: bool = True

    @property
    def passed(self) -> bool:
        """True if every check passed."""
        return all(self.checks.values())

    def plot(self, ax: Any = None) -> Any:
        """``V(t) / V(0)`` of every run on a log scale; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 4))
        ratio = self.V / self.V[:, :1]
        ax.semilogy(self.t, np.maximum(ratio, 1e-16).T, color="C0", lw=0.5, alpha=0.4)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("V(t) / V(0)  (Eq. 3.25)")
        law = "De Luca nonlinear" if self.nonlinear else "linear (thesis)"
        ax.set_title(f"{self.V.shape[0]} runs, {law} law")
        return ax


def lyapunov_nonlinear(
    *,
    n: int = 200,
    seed: int = 0,
    xi: float = 0.7,
    wn: float = 1.0,
    vd_range: tuple[float, float] = (0.1, 0.5),
    wd_max: float = np.pi / 8,
    e_max: tuple[float, float, float] = (1.0, 1.0, 3.0),
    horizon: float = 40.0,
    n_samples: int = 401,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    tol: float = 1e-6,
    converge_tol: float = 1e-3,
    nonlinear: bool = True,
) -> NonlinearLyapunovCheck:
    """Integrate the nonlinear closed loop from random initial errors and check ``V``.

    Each run has a constant reference ``(v_d, w_d)`` (``|v_d|`` uniform in ``vd_range`` with a
    random sign, so backward motion is included; ``w_d`` uniform in ``[-wd_max, wd_max]``),
    gains from :class:`GainSchedule` (``form="corrected"``) and the De Luca law
    (:func:`perimctl.control_law` with ``nonlinear=True``). The error obeys the derived
    nonlinear dynamics ``e-dot = edot_vw(e, v, w; v_d, w_d)`` (CasADi function, Eq. 3.11),
    all runs integrated together by :func:`scipy.integrate.solve_ivp` (DOP853).
    ``V = b/2 (e_x^2 + e_y^2) + e_theta^2/2`` with ``b = k2 / v_d > 0``.

    Parameters
    ----------
    n : int, default 200
        Number of runs.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.
    xi, wn : float
        Design parameters; ``wn`` must exceed ``wd_max``.
    vd_range : (float, float)
        Range of ``|v_d|`` (m/s), both > 0.
    wd_max : float
        Largest ``|w_d|`` (rad/s).
    e_max : (float, float, float)
        Initial errors are uniform in ``[-e_max, e_max]`` per component (``e_theta`` < pi).
    horizon : float
        Integration time (s).
    n_samples : int
        Samples stored per run.
    rtol, atol : float
        Integration tolerances.
    tol : float
        Allowed relative increase of ``V`` between samples (integration error).
    converge_tol : float
        Required final ``|e|``.
    nonlinear : bool, default True
        Use De Luca's law (for which Eq. 3.26 holds). ``False`` runs the thesis's linear law
        instead: then ``V-dot = -k1 b e_x^2 - b v_d e_y (e_th - sin e_th) - k3 e_th^2`` is
        sign-indefinite for large errors and the checks may fail (this demonstrates
        erratum CTL-3.26).

    Returns
    -------
    NonlinearLyapunovCheck

    Raises
    ------
    ControlDesignError
        For inadmissible parameters.

    Examples
    --------
    >>> import perimctl as pc
    >>> r = pc.lyapunov_nonlinear(n=10, seed=1, horizon=30.0)
    >>> r.passed
    True
    """
    from scipy.integrate import solve_ivp

    if n < 1:
        raise ControlDesignError("n", f"must be >= 1, got {n}")
    if not 0 < vd_range[0] <= vd_range[1]:
        raise ControlDesignError("vd_range", f"must satisfy 0 < low <= high, got {vd_range}")
    if not 0 < e_max[2] < np.pi:
        raise ControlDesignError("e_max", "the e_theta bound must lie in (0, pi)")
    sched = GainSchedule(xi=xi, wn=wn)
    sched.check_path(wd_max)
    rng = np.random.default_rng(seed)
    vd = rng.uniform(*vd_range, n) * rng.choice([-1.0, 1.0], n)
    wd = rng.uniform(-wd_max, wd_max, n)
    e0 = rng.uniform(-1.0, 1.0, (n, 3)) * np.asarray(e_max, dtype=float)
    gains = sched(vd, wd)
    b = gains.k2 / vd

    edot = derive_error_dynamics().edot_vw_fn.map(n)
    vd_row, wd_row = vd[None, :], wd[None, :]

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        e = y.reshape(n, 3).copy()
        e[:, 2] = _wrap_pi(e[:, 2])  # the law sees the wrapped error, as at runtime
        v, w = control_law(e, vd, wd, gains, nonlinear=nonlinear)
        return np.asarray(edot(e.T, v[None, :], w[None, :], vd_row, wd_row)).T.ravel()

    t = np.linspace(0.0, horizon, n_samples)
    sol = solve_ivp(rhs, (0.0, horizon), e0.ravel(), method="DOP853", t_eval=t, rtol=rtol,
                    atol=atol)  # fmt: skip
    if not sol.success:  # pragma: no cover - integration failure is a bug, not input
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    errors = sol.y.reshape(n, 3, -1).transpose(0, 2, 1).copy()
    errors[..., 2] = _wrap_pi(errors[..., 2])
    ex, ey, eth = errors[..., 0], errors[..., 1], errors[..., 2]
    V = b[:, None] / 2 * (ex**2 + ey**2) + eth**2 / 2
    dV = np.diff(V, axis=1) / V[:, :1]
    max_inc = float(max(dV.max(), 0.0))
    # V-dot from the actual right-hand side versus Eq. 3.26 at every sample
    flat = errors.reshape(-1, 3)
    vd_s, wd_s = np.repeat(vd, t.size), np.repeat(wd, t.size)
    g_s = sched(vd_s, wd_s)
    v_s, w_s = control_law(flat, vd_s, wd_s, g_s, nonlinear=nonlinear)
    edot_all = np.asarray(
        derive_error_dynamics().edot_vw_fn.map(flat.shape[0])(
            flat.T, v_s[None, :], w_s[None, :], vd_s[None, :], wd_s[None, :]
        )
    ).T
    b_s = np.repeat(b, t.size)
    grad = np.stack([b_s * flat[:, 0], b_s * flat[:, 1], flat[:, 2]], -1)
    vdot = np.sum(grad * edot_all, axis=-1)
    eq326 = -g_s.k1 * b_s * flat[:, 0] ** 2 - g_s.k3 * flat[:, 2] ** 2
    scale = 1.0 + np.abs(eq326)
    final = np.linalg.norm(errors[:, -1, :], axis=-1)
    checks = {
        "V_nonincreasing": max_inc <= tol,
        "converged": bool(final.max() <= converge_tol),
        "vdot_matches_eq_3_26": bool(np.all(np.abs(vdot - eq326) <= 1e-9 * scale)),
    }
    return NonlinearLyapunovCheck(
        t=t,
        errors=errors,
        V=V,
        vd=vd,
        wd=wd,
        b=b,
        max_increase=max_inc,
        final_error=final,
        checks=checks,
        nonlinear=nonlinear,
    )
