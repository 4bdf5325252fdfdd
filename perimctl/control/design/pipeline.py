"""The design pipeline: from a symbolic vehicle model to a verified, scheduled tracking law.

:func:`design_tracking` runs every step with no algebra by hand:

1. path-frame error dynamics (:func:`~perimctl.control.design.path_error_dynamics`);
2. nominal motion and linearisation about it, ``A(s, kappa)``, ``B(s, kappa)``;
3. controllability at every node of the envelope grid ``s x kappa`` (a clear error where it
   fails);
4. gains: the closed form of the model's gain structure where CasADi solves the coefficient
   matching, else ``control.place`` / ``control.acker`` at every node -- the gain schedule
   over the reference's (speed, curvature), interpolated bilinearly between nodes.

:meth:`TrackingDesign.verify` then checks the design over the envelope with python-control
(eigenvalues at the nodes and between them, loop-at-a-time gain and phase margins, a
Lyapunov certificate ``control.lyap`` at every node) and simulates the nonlinear error
dynamics to measure the decay rate against the designed poles.

The runtime side, :meth:`TrackingDesign.command`, is the tracking law the simulator's
:class:`perimctl.DesignedController` calls: ``u~ = u~*(s, kappa) - K(s, kappa) (z - z*)`` with
the feed-forward ``u~*`` of the spline's speed and curvature, rotated back to world inputs.

Examples
--------
>>> from perimctl.control.design import design_tracking, unicycle_spec
>>> d = design_tracking(unicycle_spec(), xi=0.7, wn=1.0)
>>> d.how, d.closed_form.names
('closed form', ('k1', 'k2'))
>>> import casadi as ca
>>> k2 = ca.Function("k2", [d.closed_form.xi, d.closed_form.wn, d.dynamics.s,
...                         d.dynamics.kappa], [d.closed_form.gains()["k2"]])
>>> float(k2(0.7, 1.0, 0.4, 0.25)), (1.0**2 - (0.25 * 0.4) ** 2) / 0.4   # Eq. 3.22
(2.475, 2.475)
>>> K = d.gains(0.4, 0.25)[0]
>>> K.round(4)
array([[1.4  , 0.   , 0.   ],
       [0.   , 2.475, 1.4  ]])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..gains import ControlDesignError
from .dynamics import Linearized, NominalMotion, PathErrorDynamics, path_error_dynamics
from .placement import (
    ClosedFormGains,
    check_controllable,
    closed_form_gains,
    design_poles,
    place_gains,
)
from .spec import VehicleSpec

__all__ = ["DesignChecks", "TrackingDesign", "design_tracking"]

#: The simulated decay check fits ``log |z - z*|`` at this many samples over this many time
#: constants ``1 / (xi wn)``, after the first four (:meth:`TrackingDesign.simulate_decay`).
_FIT_SAMPLES, _FIT_WINDOW = 400, 12.0


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ControlDesignError(name, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ControlDesignError(name, f"must be finite, got {value}")
    return v


def _check_decay_resolvable(xi: float) -> None:
    """Refuse, naming ``xi``, a damping the simulated decay check cannot resolve.

    See :meth:`TrackingDesign.simulate_decay`: the fit's samples must resolve the dominant
    pair's damped period, ``xi / sqrt(1 - xi^2) >= window / (samples pi)``.
    """
    if xi / math.sqrt(1.0 - xi**2) < _FIT_WINDOW / (_FIT_SAMPLES * math.pi):
        lo = _FIT_WINDOW / math.hypot(_FIT_SAMPLES * math.pi, _FIT_WINDOW)
        raise ControlDesignError(
            "xi",
            f"{xi:g} is too lightly damped for the simulated decay check: its "
            f"{_FIT_SAMPLES} samples over {_FIT_WINDOW:g} time constants resolve the "
            f"dominant oscillation for xi >= {lo:.4f} only (or skip the simulated check)",
        )


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def _interp_weights(grid: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = np.clip(q, grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, q, side="right") - 1, 0, grid.size - 2)
    t = (q - grid[i]) / (grid[i + 1] - grid[i])
    return i, t


def _bilinear(
    table: np.ndarray, sg: np.ndarray, kg: np.ndarray, s: np.ndarray, k: np.ndarray
) -> np.ndarray:
    i, a = _interp_weights(sg, s)
    j, b = _interp_weights(kg, k)
    sh = (-1,) + (1,) * (table.ndim - 2)
    a, b = a.reshape(sh), b.reshape(sh)
    return (
        (1 - a) * (1 - b) * table[i, j]
        + a * (1 - b) * table[i + 1, j]
        + (1 - a) * b * table[i, j + 1]
        + a * b * table[i + 1, j + 1]
    )


@dataclass(frozen=True, eq=False)
class DesignChecks:
    """Result of :meth:`TrackingDesign.verify`.

    Attributes
    ----------
    checks : dict of str to bool
        ``controllable`` (every node), ``poles_match`` (eigenvalues of ``A - BK`` equal the
        design poles to ``tol`` at every node), ``margin_at_least_design`` (stability margin
        ``>= xi wn`` at the nodes), ``margin_between_nodes`` (interpolated gains keep at
        least 90 % of it at the cell centres), ``loop_margins`` (every input loop broken with
        the others closed has a phase margin of at least 30 deg, and the loop stays stable with that
        input's gains halved or doubled, at every node),
        ``lyapunov_positive_definite`` (``control.lyap`` gives ``P > 0`` with a small
        residual at every node), ``nominal_within_limits`` (the feed-forward inputs and
        states respect the model's limits over the envelope) and ``decay_rate_matches``
        (simulated decay rate within 10 % of ``xi wn``).
    pole_error : float
        Largest distance of a closed-loop eigenvalue from the design poles at the nodes.
    min_margin_nodes, min_margin_between : float
        Smallest stability margins (minus the largest real part).
    gain_margin, phase_margin : numpy.ndarray
        Smallest loop-at-a-time gain margin (ratio, as ``control.stability_margins`` reports
        it: below 1 it is a lower gain margin) and phase margin (deg) per input over the
        nodes.
    lyapunov_min_eig : float
        Smallest eigenvalue of ``P`` over the nodes.
    decay_rates : list of dict
        ``s``, ``kappa``, ``measured``, ``design`` of each simulated decay.
    """

    checks: dict[str, bool]
    pole_error: float
    min_margin_nodes: float
    min_margin_between: float
    gain_margin: np.ndarray
    phase_margin: np.ndarray
    lyapunov_min_eig: float
    decay_rates: list[dict[str, float]] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True if every check passed."""
        return all(self.checks.values())


@dataclass(frozen=True, eq=False)
class TrackingDesign:
    """A tracking controller designed by :func:`design_tracking` for one vehicle model.

    Attributes
    ----------
    spec : VehicleSpec
    dynamics : PathErrorDynamics
    nominal_motion : NominalMotion
    linearized : Linearized
    xi, wn : float
        Design parameters (damping and natural frequency of the dominant pair).
    poles : numpy.ndarray
        Design poles (:func:`design_poles`).
    s_grid, kappa_grid : numpy.ndarray
        Nodes of the gain schedule (reference speed from ``s_min`` to ``v_max``, curvature
        over ``[-kappa_max, kappa_max]``).
    K_table : numpy.ndarray, shape (n_s, n_kappa, m, n)
        Gains at the nodes.
    z_table, u_table : numpy.ndarray
        Nominal path-frame state and inputs at the nodes.
    closed_form : ClosedFormGains or None
        The symbolic gains where CasADi solved them.
    how : str
        ``"closed form"``, ``"control.place"`` or ``"control.acker"``.
    """

    spec: VehicleSpec
    dynamics: PathErrorDynamics
    nominal_motion: NominalMotion
    linearized: Linearized
    xi: float
    wn: float
    poles: np.ndarray
    s_grid: np.ndarray
    kappa_grid: np.ndarray
    K_table: np.ndarray
    z_table: np.ndarray
    u_table: np.ndarray
    closed_form: ClosedFormGains | None
    how: str
    _refine: ca.Function | None = field(default=None, repr=False)
    _maps: dict[tuple[str, int], ca.Function] = field(default_factory=dict, repr=False)

    def _map(self, name: str, fn: ca.Function, n: int) -> ca.Function:
        """``fn.map(n)``, built once per size (building a map costs far more than a call)."""
        key = (name, n)
        out = self._maps.get(key)
        if out is None:
            out = self._maps[key] = fn.map(n)
        return out

    @property
    def s_min(self) -> float:
        """Lowest scheduled speed (the floor of the gains' speed)."""
        return float(self.s_grid[0])

    @property
    def kappa_max(self) -> float:
        """Largest scheduled curvature magnitude."""
        return float(self.kappa_grid[-1])

    @property
    def decay_rate(self) -> float:
        """Designed slowest decay rate ``min(-Re poles)`` (= ``xi wn``)."""
        return float(-self.poles.real.max())

    # ------------------------------------------------------------------ schedule

    def gains(self, s: ArrayLike, kappa: ArrayLike) -> np.ndarray:
        """Gains ``K`` at speeds ``s`` and curvatures ``kappa``, shape ``(N, m, n)``.

        Speeds below ``s_min`` use the gains of ``s_min``; ``s`` and ``kappa`` outside the
        grid use its edge (the schedule's safeguards, as ``vd_min`` of
        :class:`perimctl.GainSchedule`).
        """
        s_a, k_a = np.broadcast_arrays(
            np.atleast_1d(np.asarray(s, float)), np.atleast_1d(np.asarray(kappa, float))
        )
        s_a = np.clip(s_a.ravel(), self.s_grid[0], self.s_grid[-1])
        k_a = np.clip(k_a.ravel(), self.kappa_grid[0], self.kappa_grid[-1])
        m, n = self.spec.m, self.spec.n
        if self.closed_form is not None:
            fn = self._map("K", self.closed_form.K_fn, s_a.size)
            out = np.array(fn(self.xi, self.wn, s_a[None, :], k_a[None, :]))
            return out.reshape(m, s_a.size, n).transpose(1, 0, 2)
        return _bilinear(self.K_table, self.s_grid, self.kappa_grid, s_a, k_a)

    def nominal(self, s: ArrayLike, kappa: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Nominal path-frame state ``(N, n)`` and inputs ``(N, m)`` (the feed-forward).

        Below ``s_min`` the nominal motion of ``s_min`` is time-scaled to ``s`` (inputs and
        velocity states scale with the speed, as for a model linear in its inputs).
        """
        s_a, k_a = np.broadcast_arrays(
            np.atleast_1d(np.asarray(s, float)), np.atleast_1d(np.asarray(kappa, float))
        )
        s_a, k_a = s_a.ravel(), k_a.ravel()
        se = np.maximum(s_a, self.s_min)
        N = s_a.size
        if self.nominal_motion.how != "numeric":
            z, u = self._map("nominal", self.nominal_motion.fn, N)(se[None, :], k_a[None, :])
            z, u = np.array(z).T, np.array(u).T
        else:
            z = _bilinear(self.z_table, self.s_grid, self.kappa_grid, se, k_a)
            u = _bilinear(self.u_table, self.s_grid, self.kappa_grid, se, k_a)
            if self._refine is not None:
                w = np.column_stack([z, u]).T
                for _ in range(2):
                    w = np.array(self._map("refine", self._refine, N)(w, se[None, :], k_a[None, :]))
                z, u = w[: self.spec.n].T, w[self.spec.n :].T
        scale = (s_a / se)[:, None]
        vel = np.array([r in ("vx", "vy", "speed") for r in self.spec.state_roles])
        z = np.where(vel[None, :], z * scale, z)
        return z, u * scale

    def path_state(self, x: ArrayLike, references: ArrayLike) -> np.ndarray:
        """Model states ``(N, n)`` written in the path frame of references ``(N, 3)``."""
        xa = np.atleast_2d(np.asarray(x, float))
        r = np.atleast_2d(np.asarray(references, float))[:, :3]
        N = xa.shape[0]
        z = np.array(self._map("to_path", self.dynamics.to_path_fn, N)(xa.T, r.T)).T
        h = self.spec.role_index("heading")
        if h is not None:
            z[:, h] = _wrap(z[:, h])
        return z

    def command(self, x: ArrayLike, references: ArrayLike, dt: float | None = None) -> np.ndarray:
        """World-frame inputs of the tracking law (before saturation).

        Parameters
        ----------
        x : array_like, shape (N, n)
            Model states (world frame).
        references : array_like, shape (N, 5)
            ``x_d, y_d, theta_d, v_d, w_d`` (Eq. 3.23-3.24): the speed is ``s = v_d`` and the
            curvature ``kappa = w_d / v_d`` (0 where ``v_d = 0``).
        dt : float, optional
            The step over which the inputs are held: world-vector inputs (roles ``vx``,
            ``vy``) are then rotated back with the path's heading at mid-step,
            ``theta_d + w_d dt / 2`` (the midpoint rule for a held vector while the path
            frame turns), which removes the chord error of a zero-order hold on curves.

        Returns
        -------
        numpy.ndarray, shape (N, m)
        """
        r = np.atleast_2d(np.asarray(references, float))
        s, w = r[:, 3], r[:, 4]
        kappa = np.divide(w, s, out=np.zeros_like(w), where=np.abs(s) > 1e-9)
        z = self.path_state(x, r)
        zs, us = self.nominal(s, kappa)
        dz = z - zs
        h = self.spec.role_index("heading")
        if h is not None:
            dz[:, h] = _wrap(dz[:, h])
        K = self.gains(s, kappa)
        ut = us - np.einsum("kij,kj->ki", K, dz)
        N = ut.shape[0]
        th = r[:, 2] if dt is None else r[:, 2] + 0.5 * w * float(dt)
        return np.array(self._map("to_world", self.dynamics.to_world_fn, N)(ut.T, th[None, :])).T

    # ------------------------------------------------------------------ verification

    def closed_loop(self, s: float, kappa: float) -> np.ndarray:
        """``A - B K`` at an operating point (scheduled gains)."""
        A, B = self.linearized.numeric(s, kappa)
        return A - B @ self.gains(s, kappa)[0]

    def verify(self, *, tol: float = 1e-9, simulate: bool = True) -> DesignChecks:
        """Check the design over its envelope with python-control (see :class:`DesignChecks`).

        Examples
        --------
        >>> from perimctl.control.design import design_tracking, drone_spec
        >>> r = design_tracking(drone_spec(), n_s=3, n_kappa=3).verify()
        >>> r.passed, round(r.min_margin_nodes, 9)
        (True, 0.7)
        """
        import control as ct

        spec = self.spec
        n, m = spec.n, spec.m
        sig = self.decay_rate
        pole_err, min_margin, min_eigP = 0.0, np.inf, np.inf
        gm = np.full(m, np.inf)
        pm = np.full(m, np.inf)
        ok_ctrb, ok_lyap, ok_loops = True, True, True
        for s in self.s_grid:
            for k in self.kappa_grid:
                A, B = self.linearized.numeric(s, k)
                try:
                    check_controllable(A, B, state_names=spec.state_names, where="")
                except ControlDesignError:
                    ok_ctrb = False
                K = self.gains(s, k)[0]
                Acl = A - B @ K
                eig = np.linalg.eigvals(Acl)
                d = np.abs(eig[:, None] - self.poles[None, :])
                pole_err = max(pole_err, float(max(d.min(0).max(), d.min(1).max())))
                min_margin = min(min_margin, float(-eig.real.max()))
                P = np.asarray(ct.lyap(Acl.T, np.eye(n)), dtype=float)
                res = float(np.abs(Acl.T @ P + P @ Acl + np.eye(n)).max())
                ev = float(np.linalg.eigvalsh(0.5 * (P + P.T)).min())
                min_eigP = min(min_eigP, ev)
                scale = max(1.0, float(np.abs(Acl).max() * np.abs(P).max()))
                ok_lyap &= bool(
                    ev > 0 and res < 1e-9 * scale and np.allclose(P, P.T, atol=1e-12 * scale)
                )
                for j in range(m):
                    others = [i for i in range(m) if i != j]
                    Ao = A - B[:, others] @ K[others, :] if others else A
                    mg = ct.stability_margins(ct.ss(Ao, B[:, [j]], K[[j], :], 0))
                    g = float(mg[0]) if mg[0] is not None and np.isfinite(mg[0]) else np.inf
                    p = float(mg[1]) if mg[1] is not None and np.isfinite(mg[1]) else np.inf
                    gm[j], pm[j] = min(gm[j], g), min(pm[j], p)
                    ok_loops &= bool(p >= 30.0)
                    for alpha in (0.5, 2.0):  # the loop's gain halved or doubled
                        gain = np.ones(m)
                        gain[j] = alpha
                        Aa = A - B @ (gain[:, None] * K)
                        ok_loops &= bool(np.linalg.eigvals(Aa).real.max() < 0)
        # between the nodes (interpolated gains)
        sc = 0.5 * (self.s_grid[1:] + self.s_grid[:-1])
        kc = 0.5 * (self.kappa_grid[1:] + self.kappa_grid[:-1])
        between = np.inf
        for s in sc:
            for k in kc:
                between = min(between, float(-np.linalg.eigvals(self.closed_loop(s, k)).real.max()))
        # nominal motion within limits
        S, Kp = np.meshgrid(self.s_grid, self.kappa_grid, indexing="ij")
        zs, us = self.nominal(S.ravel(), Kp.ravel())
        lim_ok = True
        for i, (lo, hi) in enumerate(spec.input_bounds):
            lim_ok &= bool(np.all(us[:, i] >= lo - 1e-12) and np.all(us[:, i] <= hi + 1e-12))
        if spec.norm_bound is not None:
            a, b, rmax = spec.norm_bound
            lim_ok &= bool(np.all(np.hypot(us[:, a], us[:, b]) <= rmax + 1e-12))
        if spec.state_bounds is not None:
            for i, (lo, hi) in enumerate(spec.state_bounds):
                lim_ok &= bool(np.all(zs[:, i] >= lo - 1e-12) and np.all(zs[:, i] <= hi + 1e-12))
        rates = self.simulate_decay() if simulate else []
        checks = {
            "controllable": ok_ctrb,
            "poles_match": pole_err <= tol,
            "margin_at_least_design": min_margin >= sig - tol,
            "margin_between_nodes": between >= 0.9 * sig,
            "loop_margins": ok_loops,
            "lyapunov_positive_definite": ok_lyap,
            "nominal_within_limits": lim_ok,
        }
        if simulate:
            checks["decay_rate_matches"] = all(
                abs(r["measured"] - r["design"]) <= 0.1 * r["design"] for r in rates
            )
        return DesignChecks(
            checks=checks,
            pole_error=pole_err,
            min_margin_nodes=min_margin,
            min_margin_between=between,
            gain_margin=gm,
            phase_margin=pm,
            lyapunov_min_eig=min_eigP,
            decay_rates=rates,
        )

    def simulate_decay(
        self,
        points: list[tuple[float, float]] | None = None,
        *,
        amplitude: float = 1e-3,
        seed: int = 0,
    ) -> list[dict[str, float]]:
        """Measured decay rate of the *nonlinear* error dynamics under the scheduled law.

        From a small seeded random error about the nominal motion, integrates
        ``z' = F(z, u~* - K (z - z*))`` (``scipy.integrate.solve_ivp``) and fits the slope of
        ``log |z - z*|`` over ``t in [4, 16] / (xi wn)``.

        The run is bounded by the loop's own scales, whatever the envelope:

        * the absolute tolerance is ``1e-4`` of the error the design predicts at the end of
          the fit window (``amplitude exp(-16)``), so the fitted slope is exact to far
          better than the 10 % the check allows; a fixed tiny tolerance would instead chase
          the rounding floor of ``F`` (about ``eps s`` at speed ``s``), whose steps shrink
          without end as the speed grows;
        * the quadratic form ``V = e' P e`` of the loop's Lyapunov certificate at the point
          (``(A - B K)' P + P (A - B K) = -I``) never grows along the linearised loop, so a
          run whose ``V`` reaches four times its start (the error doubled in that norm) is
          decided by the model's nonlinear terms, not by the design, at this amplitude: it
          stops there and its rate is measured from its two ends (negative: growth), as is
          a run the integrator cannot continue (a model driven to a singular state);
        * a loop whose fastest closed-loop pole is far faster than the slowest (a short
          velocity lag under a slow design) is integrated with the implicit ``Radau``
          method, whose steps the slow motion sets, not the fast pole's stability limit;
        * the fit's 400 samples over 12 time constants must resolve the dominant pair's
          oscillation (at least two samples per damped period ``2 pi / (wn sqrt(1 -
          xi^2))``, else the fitted norm aliases it), which holds for ``xi / sqrt(1 - xi^2)
          >= 12 / (400 pi)``, ``xi >= 0.0095``; a smaller ``xi`` is refused here (the run
          would also span ``16 sqrt(1 - xi^2) / (2 pi xi)``, more than 270, periods).

        Returns
        -------
        list of dict
            ``s``, ``kappa``, ``measured`` and ``design`` (``xi wn``) per point (default:
            middle speed on a straight line, top speed on the tightest curve of each sign).

        Raises
        ------
        ControlDesignError
            Naming ``xi`` where the fit cannot resolve the dominant oscillation (above).
        """
        _check_decay_resolvable(self.xi)
        import control as ct
        from scipy.integrate import solve_ivp

        if points is None:
            s_mid = float(self.s_grid[len(self.s_grid) // 2])
            points = [
                (s_mid, 0.0),
                (float(self.s_grid[-1]), self.kappa_max),
                (float(self.s_grid[-1]), -self.kappa_max),
            ]
        rng = np.random.default_rng(seed)
        sig = self.decay_rate
        n = self.spec.n
        out = []
        F = self.dynamics.F_fn
        T = (4.0 + _FIT_WINDOW) / sig
        t_fit = np.linspace(4.0 / sig, T, _FIT_SAMPLES)
        atol = amplitude * math.exp(-16.0) * 1e-4
        for s, k in points:
            zs, us = (a[0] for a in self.nominal(s, k))
            K = self.gains(s, k)[0]
            A, B = self.linearized.numeric(s, k)
            Acl = A - B @ K
            P = np.asarray(ct.lyap(Acl.T, np.eye(n)), dtype=float)

            def rhs(
                _t: float,
                z: np.ndarray,
                s: float = s,
                k: float = k,
                zs: Any = zs,
                us: Any = us,
                K: Any = K,
            ) -> np.ndarray:
                return np.array(F(z, us - K @ (z - zs), s, k)).ravel()

            d = rng.normal(size=n)
            z0 = zs + amplitude * d / np.linalg.norm(d)
            V0 = float((z0 - zs) @ P @ (z0 - zs))

            def left(_t: float, z: np.ndarray, zs: Any = zs, P: Any = P, V0: float = V0) -> float:
                e = z - zs
                return float(e @ P @ e) - 4.0 * V0

            left.terminal = True  # type: ignore[attr-defined]
            left.direction = 1.0  # type: ignore[attr-defined]
            fast = float(-np.linalg.eigvals(Acl).real.min())  # the fastest decay
            method = "Radau" if fast > 100.0 * sig else "DOP853"
            sol = solve_ivp(
                rhs, (0.0, T), z0, t_eval=t_fit, rtol=1e-10, atol=atol, method=method,
                events=left, dense_output=True,
            )  # fmt: skip
            if sol.status == 0 and sol.t.size >= 2:
                nrm = np.linalg.norm(sol.y - zs[:, None], axis=0)
                rate = -float(np.polyfit(sol.t, np.log(nrm), 1)[0])
            else:  # stopped (left the design's neighbourhood) or failed: rate of the ends
                dense = sol.sol  # (None where the integrator failed at its first step)
                t_end = float(sol.t_events[0][0]) if sol.status == 1 else (
                    0.0 if dense is None else float(dense.t_max))  # fmt: skip
                e_end = amplitude if dense is None or t_end <= 0 else float(
                    np.linalg.norm(dense(t_end) - zs))  # fmt: skip
                rate = -math.log(max(e_end, 1e-300) / amplitude) / max(t_end, 1e-300)
            out.append({"s": float(s), "kappa": float(k), "measured": rate, "design": sig})
        return out

    def to_dict(self, checks: DesignChecks | None = None) -> dict[str, Any]:
        """JSON-ready summary (the ``perimctl design --model ... --json`` object)."""

        def pairs(p: np.ndarray) -> list[list[float]]:
            return [[float(z.real), float(z.imag)] for z in p]

        s0 = float(self.s_grid[len(self.s_grid) // 2])
        out: dict[str, Any] = {
            "model": self.spec.name,
            "states": list(self.spec.state_names),
            "inputs": list(self.spec.input_names),
            "input_bounds": [[float(a), float(b)] for a, b in self.spec.input_bounds],
            "xi": self.xi,
            "wn": self.wn,
            "method": self.how,
            "nominal": self.nominal_motion.how,
            "envelope": {
                "s": [float(self.s_grid[0]), float(self.s_grid[-1])],
                "kappa": [float(self.kappa_grid[0]), float(self.kappa_grid[-1])],
                "nodes": [int(self.s_grid.size), int(self.kappa_grid.size)],
            },
            "poles": pairs(self.poles),
            "gains_at": {
                "s": s0,
                "kappa": 0.0,
                "K": self.gains(s0, 0.0)[0].round(12).tolist(),
            },
        }
        if self.closed_form is not None:
            out["closed_form"] = {k: str(v) for k, v in self.closed_form.gains().items()}
        if checks is not None:
            out["margins"] = {
                "stability_margin_nodes": checks.min_margin_nodes,
                "stability_margin_between_nodes": checks.min_margin_between,
                "gain_margin": [
                    None if not np.isfinite(g) else float(g) for g in checks.gain_margin
                ],
                "phase_margin_deg": [
                    None if not np.isfinite(p) else float(p) for p in checks.phase_margin
                ],
                "pole_error": checks.pole_error,
                "lyapunov_min_eig": checks.lyapunov_min_eig,
            }
            out["decay_rates"] = checks.decay_rates
            out["checks"] = {k: bool(v) for k, v in checks.checks.items()}
        return out

    def plot_poles(self, ax: Any = None) -> Any:
        """Closed-loop eigenvalues over the envelope (nodes and cell centres) and the design."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5, 4))
        sc = np.r_[self.s_grid, 0.5 * (self.s_grid[1:] + self.s_grid[:-1])]
        kc = np.r_[self.kappa_grid, 0.5 * (self.kappa_grid[1:] + self.kappa_grid[:-1])]
        eig = np.array([np.linalg.eigvals(self.closed_loop(s, k)) for s in sc for k in kc])
        ax.plot(
            eig.real.ravel(),
            eig.imag.ravel(),
            ".",
            ms=3,
            alpha=0.5,
            label="A - BK over the envelope",
        )
        ax.plot(self.poles.real, self.poles.imag, "o", mfc="none", ms=11, label="design poles")
        ax.axvline(0.0, color="0.6", lw=0.8)
        ax.axvline(-self.decay_rate, color="C3", ls=":", lw=0.8, label="-xi wn")
        ax.set_xlabel("Re s")
        ax.set_ylabel("Im s")
        ax.set_title(f"{self.spec.name}: {self.how}")
        ax.legend(loc="best", fontsize="small")
        return ax


def design_tracking(
    spec: VehicleSpec,
    *,
    xi: float = 0.7,
    wn: float = 1.0,
    s_min: float = 0.05,
    s_max: float | None = None,
    kappa_max: float = 0.5,
    n_s: int = 9,
    n_kappa: int = 9,
) -> TrackingDesign:
    """Design the tracking controller of a vehicle model (the whole pipeline).

    Parameters
    ----------
    spec : VehicleSpec
        The vehicle model (e.g. :func:`~perimctl.control.design.car_spec`).
    xi : float, default 0.7
        Damping of the dominant pole pair, in (0, 1) (Eq. 3.17).
    wn : float, default 1.0
        Its natural frequency (rad/s), in [0.01, 100].
    s_min : float, default 0.05
        Lowest reference speed of the envelope (m/s), in [0.001, s_max); slower references
        use its gains.
    s_max : float, optional
        Highest reference speed (default: the model's ``v_max``), at most ``v_max``.
    kappa_max : float, default 0.5
        Largest path curvature of the envelope (1/m), in [0, 100].
    n_s, n_kappa : int, default 9
        Nodes of the gain schedule (>= 2 each).

    Returns
    -------
    TrackingDesign

    Raises
    ------
    ControlDesignError
        For invalid parameters (one line naming the parameter and its range), a model that
        is not invariant, has no nominal motion or is not controllable somewhere in the
        envelope (:class:`~perimctl.control.design.NotControllableError`, naming the point
        and the mode).

    Examples
    --------
    >>> from perimctl.control.design import car_spec, design_tracking
    >>> d = design_tracking(car_spec(), n_s=3, n_kappa=3)
    >>> d.how, d.nominal_motion.how, d.K_table.shape
    ('control.place', 'symbolic', (3, 3, 2, 4))
    >>> design_tracking(car_spec(), kappa_max=1.5, n_s=3, n_kappa=3).nominal_motion.how
    'numeric'
    """
    xi, wn = _number("xi", xi), _number("wn", wn)
    s_min, kappa_max = _number("s_min", s_min), _number("kappa_max", kappa_max)
    s_hi = spec.v_max if s_max is None else _number("s_max", s_max)
    if not 0.0 < xi < 1.0:
        raise ControlDesignError("xi", f"must lie in (0, 1), got {xi:g}")
    if not 1e-2 <= wn <= 1e2:
        raise ControlDesignError("wn", f"must lie in [0.01, 100] rad/s, got {wn:g}")
    # (s_min's range depends on s_max: a given s_max is checked first)
    if s_max is not None and not 1e-3 < s_hi <= spec.v_max * (1 + 1e-12):
        raise ControlDesignError(
            "s_max", f"must lie in (0.001, v_max = {spec.v_max:g}] m/s, got {s_hi:g}"
        )
    if not 1e-3 <= s_min < s_hi:
        raise ControlDesignError(
            "s_min", f"must lie in [0.001, s_max = {s_hi:g}) m/s, got {s_min:g}"
        )
    if not 0.0 <= kappa_max <= 1e2:
        raise ControlDesignError("kappa_max", f"must lie in [0, 100] 1/m, got {kappa_max:g}")
    for name, val in (("n_s", n_s), ("n_kappa", n_kappa)):
        if isinstance(val, bool) or not isinstance(val, int) or not 2 <= val <= 101:
            raise ControlDesignError(name, f"must be an integer in [2, 101], got {val!r}")
    dyn = path_error_dynamics(spec)
    nom = dyn.nominal(s_range=(s_min, s_hi), kappa_max=max(kappa_max, 1e-3))
    lin = dyn.linearize(nom)
    n, m = spec.n, spec.m
    poles = design_poles(n, xi, wn, spec.extra_poles)
    s_grid = np.linspace(s_min, s_hi, n_s)
    k_grid = (
        np.linspace(-kappa_max, kappa_max, n_kappa) if kappa_max > 0 else np.array([-1e-9, 1e-9])
    )
    for s in s_grid:
        for k in k_grid:
            A, B = lin.numeric(s, k)
            if not (np.isfinite(A).all() and np.isfinite(B).all()):
                raise ControlDesignError(
                    f"{spec.name}.nominal", f"non-finite linearisation at s={s:g}, kappa={k:g}"
                )
            check_controllable(
                A,
                B,
                state_names=spec.state_names,
                where=f"{spec.name} at s = {s:g} m/s, kappa = {k:g} 1/m",
            )
    cf = None
    if spec.structure is not None and lin.A is not None and lin.B is not None:
        pts = [
            (xi, wn, float(s), float(k))
            for s in s_grid[:: max(1, n_s // 3)]
            for k in k_grid[:: max(1, n_kappa // 3)]
        ]
        cf = closed_form_gains(
            lin.A, lin.B, spec.structure, dyn.s, dyn.kappa, check=pts, extra=spec.extra_poles
        )
    how = "closed form" if cf is not None else ("control.acker" if m == 1 else "control.place")
    K_tab = np.empty((n_s, k_grid.size, m, n))
    z_tab = np.empty((n_s, k_grid.size, n))
    u_tab = np.empty((n_s, k_grid.size, m))
    for i, s in enumerate(s_grid):
        for j, k in enumerate(k_grid):
            A, B = lin.numeric(s, k)
            if cf is not None:
                K_tab[i, j] = np.array(cf.K_fn(xi, wn, s, k))
            else:
                K_tab[i, j] = place_gains(A, B, poles)
            z_tab[i, j], u_tab[i, j] = nom.numeric(s, k)
    refine = None
    if nom.how == "numeric":
        w = ca.vertcat(dyn.z, dyn.u)
        G = ca.vertcat(dyn.F, dyn.tracked_error)
        step = w - ca.solve(ca.jacobian(G, w), G)
        refine = ca.Function("refine", [w, dyn.s, dyn.kappa], [step])
    return TrackingDesign(
        spec=spec,
        dynamics=dyn,
        nominal_motion=nom,
        linearized=lin,
        xi=xi,
        wn=wn,
        poles=poles,
        s_grid=s_grid,
        kappa_grid=k_grid,
        K_table=K_tab,
        z_table=z_tab,
        u_table=u_tab,
        closed_form=cf,
        how=how,
        _refine=refine,
    )
