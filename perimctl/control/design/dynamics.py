"""Path-frame tracking-error dynamics, nominal motion and linearisation of any planar vehicle.

The generalisation of the thesis's Eq. 3.10-3.16 to a :class:`VehicleSpec`:

1. :func:`path_error_dynamics` -- the state written in the frame of a reference point that
   moves along a curve at speed ``s`` with curvature ``kappa`` (``p_d' = s t``,
   ``theta_d' = kappa s``): positions and world vectors rotated by ``R(theta_d)^T``
   (positions relative to ``p_d``), headings relative to ``theta_d``. By the chain rule
   along the vehicle and the reference, ``z' = F(z, u~; s, kappa)`` with ``u~`` the inputs
   in the path frame. The model must be invariant under planar rigid motions (its roles
   say how); this is checked at random points, and a model that is not is refused;
2. :func:`nominal_motion` -- the motion that keeps the tracked point on the reference:
   ``F(z*, u~*) = 0`` with the tracked point's error ``h(z*) = 0``. From the model's closed
   form if it gives one, else by symbolic Newton steps from the roles' guess (accepted when
   the residual vanishes: a closed form CasADi found), else numerically
   (:func:`casadi.rootfinder`);
3. the Jacobians ``A = dF/dz``, ``B = dF/du~`` at the nominal motion (Eq. 3.16 generalised).

For the unicycle, ``z = -e`` to first order (``e`` of Eq. 3.10 is in the robot frame and
points from robot to reference) and ``u~ - u~* = -(u1, u2)`` (Eq. 3.12), so ``A`` and ``B``
are those of Eq. 3.16 and the same gain matrix ``K`` places the same poles.

Examples
--------
>>> from perimctl.control.design import path_error_dynamics, unicycle_spec
>>> dyn = path_error_dynamics(unicycle_spec())
>>> print(dyn.F)
@1=(kappa*s), [((v*cos(z_theta))+((z_y*@1)-s)), ((v*sin(z_theta))-(z_x*@1)), (w-@1)]
>>> A, B = dyn.linearize().numeric(0.4, 0.25)
>>> A
array([[ 0. ,  0.1,  0. ],
       [-0.1,  0. ,  0.4],
       [ 0. ,  0. ,  0. ]])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..gains import ControlDesignError
from .spec import VehicleSpec

__all__ = ["Linearized", "NominalMotion", "PathErrorDynamics", "path_error_dynamics"]

_RNG_SEED = 20240607  # seed of the random points of the invariance and residual checks


def _rot(th: Any) -> tuple[Any, Any]:
    return ca.cos(th), ca.sin(th)


def _to_path(spec: VehicleSpec, x: Any, r: Any) -> ca.SX:
    """``Phi(x, r)``: the state in the frame of the reference pose ``r = (x_d, y_d, th_d)``."""
    c, s = _rot(r[2])
    ix, iy = spec.state_roles.index("x"), spec.state_roles.index("y")
    dx, dy = x[ix] - r[0], x[iy] - r[1]
    out = []
    roles = spec.state_roles
    for i, role in enumerate(roles):
        if role == "x":
            out.append(c * dx + s * dy)
        elif role == "y":
            out.append(-s * dx + c * dy)
        elif role == "heading":
            out.append(x[i] - r[2])
        elif role == "vx":
            out.append(c * x[i] + s * x[i + 1])
        elif role == "vy":
            out.append(-s * x[i - 1] + c * x[i])
        else:
            out.append(x[i])
    return ca.vertcat(*out)


def _from_path(spec: VehicleSpec, z: Any, r: Any) -> ca.SX:
    """``Phi^-1(z, r)``."""
    c, s = _rot(r[2])
    ix, iy = spec.state_roles.index("x"), spec.state_roles.index("y")
    out = []
    for i, role in enumerate(spec.state_roles):
        if role == "x":
            out.append(r[0] + c * z[ix] - s * z[iy])
        elif role == "y":
            out.append(r[1] + s * z[ix] + c * z[iy])
        elif role == "heading":
            out.append(z[i] + r[2])
        elif role == "vx":
            out.append(c * z[i] - s * z[i + 1])
        elif role == "vy":
            out.append(s * z[i - 1] + c * z[i])
        else:
            out.append(z[i])
    return ca.vertcat(*out)


def _inputs_to_world(roles: tuple[str, ...], ut: Any, th: Any) -> ca.SX:
    c, s = _rot(th)
    out = []
    for i, role in enumerate(roles):
        if role == "vx":
            out.append(c * ut[i] - s * ut[i + 1])
        elif role == "vy":
            out.append(s * ut[i - 1] + c * ut[i])
        else:
            out.append(ut[i])
    return ca.vertcat(*out)


@dataclass(frozen=True, eq=False)
class Linearized:
    """Jacobians of the path-frame error dynamics at the nominal motion.

    Attributes
    ----------
    A, B : casadi.SX or None
        Symbolic ``dF/dz`` and ``dF/du~`` in ``(s, kappa)`` where the nominal motion has a
        closed form (None otherwise).
    A_fn, B_fn : casadi.Function
        ``(s, kappa) -> A`` and ``(s, kappa) -> B`` (always available).
    """

    A: ca.SX | None
    B: ca.SX | None
    A_fn: ca.Function
    B_fn: ca.Function

    def numeric(self, s: float, kappa: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` as numpy arrays at speed ``s`` and curvature ``kappa``."""
        return np.array(self.A_fn(s, kappa)), np.array(self.B_fn(s, kappa))


@dataclass(frozen=True, eq=False)
class NominalMotion:
    """Path-frame state and inputs that keep the tracked point on the reference.

    Attributes
    ----------
    z, u : casadi.SX or None
        Closed forms in ``(s, kappa)`` (None when found numerically).
    how : str
        ``"model"`` (the model's closed form), ``"symbolic"`` (Newton steps CasADi carried
        out symbolically, exact) or ``"numeric"`` (``casadi.rootfinder``).
    fn : casadi.Function
        ``(s, kappa) -> (z*, u~*)``.
    """

    z: ca.SX | None
    u: ca.SX | None
    how: str
    fn: ca.Function

    def numeric(self, s: float, kappa: float) -> tuple[np.ndarray, np.ndarray]:
        """``(z*, u~*)`` as flat arrays."""
        z, u = self.fn(s, kappa)
        return np.array(z).ravel(), np.array(u).ravel()


@dataclass(frozen=True, eq=False)
class PathErrorDynamics:
    """The tracking-error dynamics of a vehicle in the path frame (Eq. 3.10-3.14 generalised).

    Attributes
    ----------
    spec : VehicleSpec
    z, u : casadi.SX
        Path-frame state symbols (``z_<state>``) and input symbols (the model's names).
    s, kappa : casadi.SX
        Reference speed and curvature.
    F : casadi.SX
        ``z' = F(z, u~; s, kappa)``.
    tracked_error : casadi.SX
        The tracked point relative to the reference, in the path frame (``h`` of ``z``).
    F_fn : casadi.Function
        ``(z, u, s, kappa) -> z'``.
    to_path_fn, to_world_fn : casadi.Function
        ``(x, r) -> z`` and ``(u~, theta_d) -> u`` (world inputs).
    invariance_residual : float
        Largest difference of ``F`` at random reference poses from ``F`` at the origin.
    """

    spec: VehicleSpec
    z: ca.SX
    u: ca.SX
    s: ca.SX
    kappa: ca.SX
    F: ca.SX
    tracked_error: ca.SX
    F_fn: ca.Function
    to_path_fn: ca.Function
    to_world_fn: ca.Function
    invariance_residual: float

    def nominal(
        self, *, s_range: tuple[float, float] = (0.05, 0.5), kappa_max: float = 1.0
    ) -> NominalMotion:
        """The nominal motion (see :func:`nominal_motion`)."""
        return nominal_motion(self, s_range=s_range, kappa_max=kappa_max)

    def linearize(self, nominal: NominalMotion | None = None) -> Linearized:
        """Jacobians at the nominal motion (Eq. 3.16 generalised)."""
        nom = self.nominal() if nominal is None else nominal
        Jz, Ju = ca.jacobian(self.F, self.z), ca.jacobian(self.F, self.u)
        if nom.z is not None and nom.u is not None:
            pt = ca.vertcat(self.z, self.u)
            val = ca.vertcat(nom.z, nom.u)
            A, B = ca.substitute(Jz, pt, val), ca.substitute(Ju, pt, val)
            args = [self.s, self.kappa]
            return Linearized(
                A=A,
                B=B,
                A_fn=ca.Function("A", args, [ca.densify(A)], ["s", "kappa"], ["A"]),
                B_fn=ca.Function("B", args, [ca.densify(B)], ["s", "kappa"], ["B"]),
            )
        jac = ca.Function("jacobians", [self.z, self.u, self.s, self.kappa], [Jz, Ju])
        s, k = ca.MX.sym("s"), ca.MX.sym("kappa")
        zs, us = nom.fn(s, k)
        Am, Bm = jac(zs, us, s, k)
        return Linearized(
            A=None,
            B=None,
            A_fn=ca.Function("A", [s, k], [Am], ["s", "kappa"], ["A"]),
            B_fn=ca.Function("B", [s, k], [Bm], ["s", "kappa"], ["B"]),
        )


def path_error_dynamics(spec: VehicleSpec, *, tol: float = 1e-9) -> PathErrorDynamics:
    """Derive the path-frame error dynamics of a vehicle model with CasADi.

    Parameters
    ----------
    spec : VehicleSpec
    tol : float
        Largest accepted invariance residual (see below).

    Returns
    -------
    PathErrorDynamics

    Raises
    ------
    ControlDesignError
        If ``F`` depends on the reference pose (the model is not invariant under planar
        rigid motions as its roles declare, so no path-frame error dynamics exist).

    Examples
    --------
    >>> from perimctl.control.design import drone_spec, path_error_dynamics
    >>> print(path_error_dynamics(drone_spec()).F)
    @1=(kappa*s), [(vx+((z_y*@1)-s)), (vy-(z_x*@1))]
    """
    n, m = spec.n, spec.m
    z = ca.vertcat(*[ca.SX.sym(f"z_{nm}") for nm in spec.state_names])
    ut = ca.vertcat(*[ca.SX.sym(nm) for nm in spec.input_names])
    s, kappa = ca.SX.sym("s"), ca.SX.sym("kappa")
    r = ca.vertcat(ca.SX.sym("x_d"), ca.SX.sym("y_d"), ca.SX.sym("theta_d"))
    x, u = spec.state, spec.inputs
    phi = _to_path(spec, x, r)
    rdot = ca.vertcat(s * ca.cos(r[2]), s * ca.sin(r[2]), kappa * s)
    zdot = ca.jtimes(phi, x, spec.f) + ca.jtimes(phi, r, rdot)
    x_of_z = _from_path(spec, z, r)
    u_of_ut = _inputs_to_world(spec.input_roles, ut, r[2])
    full = ca.substitute(ca.substitute(zdot, x, x_of_z), u, u_of_ut)
    F = ca.substitute(full, r, ca.DM.zeros(3))
    th_d = ca.SX.sym("theta_d")
    c, sn = ca.cos(th_d), ca.sin(th_d)
    hx = ca.substitute(spec.tracked, x, x_of_z)
    herr = ca.vertcat(
        c * (hx[0] - r[0]) + sn * (hx[1] - r[1]), -sn * (hx[0] - r[0]) + c * (hx[1] - r[1])
    )
    herr = ca.substitute(ca.substitute(herr, th_d, r[2]), r, ca.DM.zeros(3))
    # invariance: F must not depend on the reference pose
    full_fn = ca.Function("full", [z, ut, r, s, kappa], [full])
    F_fn = ca.Function("F", [z, ut, s, kappa], [F], ["z", "u", "s", "kappa"], ["zdot"])
    rng = np.random.default_rng(_RNG_SEED)
    worst = 0.0
    for _ in range(8):
        zz, uu = rng.normal(size=n) * 0.5, rng.normal(size=m) * 0.5
        rr = rng.normal(size=3) * [3.0, 3.0, 2.0]
        ss, kk = rng.uniform(0.1, 0.5), rng.uniform(-1.0, 1.0)
        a = np.array(full_fn(zz, uu, rr, ss, kk)).ravel()
        b = np.array(F_fn(zz, uu, ss, kk)).ravel()
        worst = max(worst, float(np.nanmax(np.abs(a - b))) if np.isfinite(a).all() else np.inf)
    if not worst <= tol:
        raise ControlDesignError(
            f"{spec.name}.f",
            f"the error dynamics depend on the reference pose (residual {worst:.3g}): the model "
            "is not invariant under planar rotations/translations as its roles declare",
        )
    xs, rs = ca.SX.sym("x", n), ca.SX.sym("r", 3)
    to_path = ca.substitute(_to_path(spec, x, rs), x, xs)
    uw, ths = ca.SX.sym("u", m), ca.SX.sym("th")
    to_world = _inputs_to_world(spec.input_roles, uw, ths)
    return PathErrorDynamics(
        spec=spec,
        z=z,
        u=ut,
        s=s,
        kappa=kappa,
        F=F,
        tracked_error=herr,
        F_fn=F_fn,
        to_path_fn=ca.Function("to_path", [xs, rs], [to_path], ["x", "r"], ["z"]),
        to_world_fn=ca.Function("to_world", [uw, ths], [to_world], ["u", "theta_d"], ["u_w"]),
        invariance_residual=worst,
    )


def _role_guess(spec: VehicleSpec, s: Any) -> list[Any]:
    zs = [s if r in ("vx", "speed") else 0.0 for r in spec.state_roles]
    us = [s if r in ("vx", "speed") else 0.0 for r in spec.input_roles]
    return zs + us


def nominal_motion(
    dyn: PathErrorDynamics,
    *,
    s_range: tuple[float, float] = (0.05, 0.5),
    kappa_max: float = 1.0,
    tol: float = 1e-10,
) -> NominalMotion:
    """The nominal motion ``(z*, u~*)(s, kappa)``: ``F = 0`` with the tracked point on the path.

    Parameters
    ----------
    dyn : PathErrorDynamics
    s_range, kappa_max : float
        Where the closed forms are checked (random points of ``s_range x [-kappa_max,
        kappa_max]``).
    tol : float
        Largest accepted residual of a closed form.

    Returns
    -------
    NominalMotion

    Raises
    ------
    ControlDesignError
        If the model's closed form is wrong, or the nominal motion is not determined (the
        model needs exactly two inputs, one per coordinate of the tracked point, unless it
        gives ``nominal``).
    """
    spec = dyn.spec
    n, m = spec.n, spec.m
    w = ca.vertcat(dyn.z, dyn.u)
    G = ca.vertcat(dyn.F, dyn.tracked_error)
    G_fn = ca.Function("G", [w, dyn.s, dyn.kappa], [G])
    rng = np.random.default_rng(_RNG_SEED + 1)
    pts = [(rng.uniform(*s_range), rng.uniform(-kappa_max, kappa_max)) for _ in range(8)]
    pts += [(s_range[0], 0.0), (s_range[1], kappa_max), (s_range[1], -kappa_max)]

    def residual(expr: ca.SX) -> float:
        fn = ca.Function("r", [dyn.s, dyn.kappa], [ca.substitute(G, w, expr)])
        out = [np.abs(np.array(fn(a, b))).max() for a, b in pts]
        return float(np.max(out)) if np.all(np.isfinite(out)) else np.inf

    def make(zz: ca.SX, uu: ca.SX, how: str) -> NominalMotion:
        fn = ca.Function("nominal", [dyn.s, dyn.kappa], [zz, uu], ["s", "kappa"], ["z", "u"])
        return NominalMotion(z=zz, u=uu, how=how, fn=fn)

    if spec.nominal is not None:
        zz, uu = spec.nominal(dyn.s, dyn.kappa)
        zz, uu = ca.vertcat(*zz) if isinstance(zz, list | tuple) else zz, uu
        uu = ca.vertcat(*uu) if isinstance(uu, list | tuple) else uu
        res = residual(ca.SX(ca.vertcat(zz, uu)))
        if not res <= tol:
            raise ControlDesignError(
                f"{spec.name}.nominal", f"does not solve F = 0, h = 0 (residual {res:.3g})"
            )
        return make(ca.SX(zz), ca.SX(uu), "model")
    if m != 2:
        raise ControlDesignError(
            f"{spec.name}.nominal",
            f"the nominal motion is not determined by {m} inputs for 2 tracked coordinates: "
            "give the model's nominal(s, kappa)",
        )
    # symbolic Newton steps from the roles' guess: exact where the equations allow it
    J = ca.jacobian(G, w)
    it = ca.vertcat(*_role_guess(spec, dyn.s))
    for _ in range(3):
        Jk = ca.substitute(J, w, it)
        Gk = ca.substitute(G, w, it)
        try:
            it = ca.simplify(it - ca.solve(Jk, Gk))
        except RuntimeError:  # (a structurally singular Jacobian)
            break
        if residual(it) <= tol:
            return make(it[:n], it[n:], "symbolic")
    # numeric roots
    s_mx, k_mx = ca.MX.sym("s"), ca.MX.sym("kappa")
    if spec.guess is not None:
        g0 = ca.vertcat(*spec.guess(s_mx, k_mx))  # type: ignore[arg-type]
    else:
        g0 = ca.vertcat(*_role_guess(spec, s_mx))
    sol: Any
    try:
        g_fn = ca.Function("g", [w, ca.vertcat(dyn.s, dyn.kappa)], [G])
        rf = ca.rootfinder(
            "nominal_root", "newton", g_fn, {"abstol": 1e-13, "show_eval_warnings": False}
        )  # (a NaN on the way is a failed search, reported below, not printed)
        sol = rf(g0, ca.vertcat(s_mx, k_mx))
    except RuntimeError:
        # a singular Jacobian (a state no equation fixes, e.g. one nothing drives): damped
        # least-squares steps keep it at its guess; the controllability check then names it
        gj = ca.Function("gj", [w, dyn.s, dyn.kappa], [G, J])
        sol = g0
        for _ in range(40):
            Gm, Jm = gj(sol, s_mx, k_mx)
            sol = sol - ca.solve(Jm.T @ Jm + 1e-12 * ca.MX.eye(n + m), Jm.T @ Gm)
    fn = ca.Function("nominal", [s_mx, k_mx], [sol[:n], sol[n:]], ["s", "kappa"], ["z", "u"])
    worst = 0.0
    for a, b in pts:
        try:
            zz, uu = fn(a, b)
        except RuntimeError:
            worst = np.inf
            break
        worst = max(worst, float(np.abs(np.array(G_fn(ca.vertcat(zz, uu), a, b))).max()))
    if not worst <= 1e-8:
        raise ControlDesignError(
            f"{spec.name}.nominal",
            "no nominal motion keeps the tracked point on the path (root search failed); "
            "give guess(s, kappa) or nominal(s, kappa)",
        )
    return NominalMotion(z=None, u=None, how="numeric", fn=fn)
