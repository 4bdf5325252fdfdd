"""Verification of the tracking-controller design with python-control (Sec. 3.3.4).

* :func:`verify_design` -- one operating point: ``ct.ss`` of the linearised closed loop
  (Eq. 3.16 with ``u = -K e``), its eigenvalues against the desired poles of Eq. 3.17,
  ``ct.place`` on the same ``(A, B)``, ``ct.damp``, the stability margin and a Lyapunov
  certificate (``ct.lyap``);
* :func:`verify_envelope` -- the *runtime* :class:`~perimctl.control.gains.GainSchedule` over a
  grid of operating points inside the actuator limits (``|v_d| <= 0.5`` m/s,
  ``|w_d| <= pi/8`` rad/s) and of design parameters ``(xi, wn)``, reporting where the design
  breaks (``wn <= |w_d|`` makes ``k2 v_d <= 0``; ``v_d -> 0`` makes ``k2`` unbounded) and what
  the schedule's safeguards (floor on ``|v_d|``, clip of ``w_d``) do there.

Examples
--------
>>> import perimctl as pc
>>> r = pc.verify_design(xi=0.7, wn=1.0, vd=0.4, wd=0.1)
>>> r.passed, round(r.margin, 6)
(True, 0.7)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .gains import ControlDesignError, GainSchedule
from .symbolic import GainDesign, design_gains

if TYPE_CHECKING:
    import control as ct

__all__ = [
    "DesignVerification",
    "EnvelopeVerification",
    "desired_poles",
    "verify_design",
    "verify_envelope",
]


def desired_poles(xi: float, wn: float) -> np.ndarray:
    """Roots of the desired polynomial Eq. 3.17.

    Returns
    -------
    numpy.ndarray, shape (3,), complex
        ``[-2 xi wn, -xi wn + j wn sqrt(1 - xi^2), -xi wn - j wn sqrt(1 - xi^2)]``.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.desired_poles(0.6, 1.0)
    array([-1.2+0.j , -0.6+0.8j, -0.6-0.8j])
    """
    wdamp = wn * np.sqrt(1.0 - xi**2)
    return np.array([-2 * xi * wn + 0j, -xi * wn + 1j * wdamp, -xi * wn - 1j * wdamp])


def _pole_distance(eig: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Symmetric max-min distance between two pole sets over the last axis (vectorised)."""
    d = np.abs(eig[..., :, None] - target[..., None, :])
    return np.maximum(d.min(axis=-2).max(axis=-1), d.min(axis=-1).max(axis=-1))


def _sorted_poles(p: np.ndarray) -> np.ndarray:
    """Poles ordered by real part then imaginary part, rounded so conjugates pair up."""
    p = np.asarray(p, dtype=complex)
    order = np.lexsort((p.imag, np.round(p.real, 9)))
    return p[order]


@dataclass(frozen=True, eq=False)
class DesignVerification:
    """Result of :func:`verify_design`.

    Attributes
    ----------
    design : GainDesign
        The design that was checked.
    system : control.StateSpace
        Closed loop ``e-dot = (A - BK) e`` (identity output).
    eigenvalues : numpy.ndarray
        Closed-loop eigenvalues, ``system.poles()``.
    desired_poles : numpy.ndarray
        Roots of Eq. 3.17.
    margin : float
        Stability margin: minus the largest real part of the eigenvalues.
    damping_wn, damping_zeta : numpy.ndarray
        Natural frequencies and damping ratios from ``ct.damp``.
    place_K : numpy.ndarray
        Full 2x3 gain ``ct.place(A, B, desired_poles)`` returns (not of the structure of
        Eq. 3.15 in general: multi-input placement is not unique).
    place_eigenvalues : numpy.ndarray
        Eigenvalues of ``A - B place_K``.
    lyapunov_P : numpy.ndarray
        Solution of ``A_cl^T P + P A_cl = -I`` from ``ct.lyap``.
    checks : dict of str to bool
        ``gains_positive`` (``k1, k3 > 0`` and ``k2 v_d > 0``), ``poles_match``,
        ``margin_at_least_xi_wn``, ``damping_matches``, ``place_poles_match``,
        ``lyapunov_positive_definite`` and, only where meaningful (``w_d = 0``, the loop then
        decouples into two single-input systems whose placement is unique),
        ``place_entries_agree``.
    tol : float
        Tolerance the pole checks used.
    """

    design: GainDesign
    system: ct.StateSpace
    eigenvalues: np.ndarray
    desired_poles: np.ndarray
    margin: float
    damping_wn: np.ndarray
    damping_zeta: np.ndarray
    place_K: np.ndarray
    place_eigenvalues: np.ndarray
    lyapunov_P: np.ndarray
    checks: dict[str, bool] = field(default_factory=dict)
    tol: float = 1e-9

    @property
    def passed(self) -> bool:
        """True if every check passed."""
        return all(self.checks.values())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the ``perimctl design --json`` object)."""
        d = self.design

        def pairs(p: np.ndarray) -> list[list[float]]:
            return [[float(z.real), float(z.imag)] for z in _sorted_poles(p)]

        return {
            "xi": d.xi,
            "wn": d.wn,
            "vd": d.vd,
            "wd": d.wd,
            "k1": d.k1,
            "k2": d.k2,
            "k3": d.k3,
            "desired_poles": pairs(self.desired_poles),
            "eigenvalues": pairs(self.eigenvalues),
            "margin": float(self.margin),
            "checks": {k: bool(v) for k, v in self.checks.items()},
        }

    def summary(self) -> str:
        """Human-readable multi-line report."""
        d = self.design

        def fmt(p: np.ndarray) -> str:
            return ", ".join(f"{z.real:+.6f}{z.imag:+.6f}j" for z in _sorted_poles(p))

        lines = [
            f"design point: xi={d.xi:g} wn={d.wn:g} rad/s v_d={d.vd:g} m/s w_d={d.wd:g} rad/s",
            f"gains (Eq. 3.21-3.22): k1={d.k1:.6g} k2={d.k2:.6g} k3={d.k3:.6g}",
            f"desired poles (Eq. 3.17): {fmt(self.desired_poles)}",
            f"closed-loop eigenvalues:  {fmt(self.eigenvalues)}",
            f"stability margin: {self.margin:.6g} (xi*wn = {d.xi * d.wn:.6g})",
            "checks:",
        ]
        lines += [f"  {name:28s} {'PASS' if ok else 'FAIL'}" for name, ok in self.checks.items()]
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Pole map: desired poles, closed-loop eigenvalues and the ``ct.place`` ones."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5, 4))
        ax.plot(self.desired_poles.real, self.desired_poles.imag, "o", mfc="none", ms=12,
                label="desired (Eq. 3.17)")  # fmt: skip
        ax.plot(self.eigenvalues.real, self.eigenvalues.imag, "x", ms=9, label="A - BK")
        ax.plot(self.place_eigenvalues.real, self.place_eigenvalues.imag, "+", ms=9,
                label="ct.place")  # fmt: skip
        ax.axvline(0.0, color="0.6", lw=0.8)
        ax.axvline(-self.design.xi * self.design.wn, color="C3", ls=":", lw=0.8,
                   label="-xi wn")  # fmt: skip
        ax.set_xlabel("Re s")
        ax.set_ylabel("Im s")
        ax.legend(loc="best", fontsize="small")
        return ax


def verify_design(
    *, xi: float, wn: float, vd: float, wd: float, tol: float = 1e-9
) -> DesignVerification:
    """Verify the gain design at one operating point with python-control.

    Parameters
    ----------
    xi, wn : float
        Design parameters (Eq. 3.17), ``0 < xi < 1``, ``wn > |wd|``.
    vd, wd : float
        Operating point (feed-forward velocities), ``vd != 0``.
    tol : float, default 1e-9
        Tolerance of the pole comparisons, in ``(0, 1)``.

    Returns
    -------
    DesignVerification

    Raises
    ------
    ControlDesignError
        For an inadmissible design point.

    Examples
    --------
    >>> import perimctl as pc
    >>> r = pc.verify_design(xi=0.7, wn=1.0, vd=-0.3, wd=0.0)
    >>> sorted(k for k, ok in r.checks.items() if ok)  # doctest: +NORMALIZE_WHITESPACE
    ['damping_matches', 'gains_positive', 'lyapunov_positive_definite',
     'margin_at_least_xi_wn', 'place_entries_agree', 'place_poles_match', 'poles_match']
    """
    import control as ct  # lazy: python-control costs ~1.5 s at import

    from .._validate import bounded

    tol = bounded("tol", tol, gt=0.0, lt=1.0)  # tol <= 0 would fail every valid design
    d = design_gains(xi=xi, wn=wn, vd=vd, wd=wd)
    A_cl = d.A_cl
    sys = ct.ss(A_cl, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)))
    eig = np.asarray(sys.poles(), dtype=complex)
    target = d.desired_poles
    margin = float(-eig.real.max())
    wn_d, zeta_d, _ = ct.damp(sys, doprint=False)
    wn_d, zeta_d = np.asarray(wn_d, dtype=float), np.asarray(zeta_d, dtype=float)
    # damp of the design: complex pair (wn, xi), real pole (2 xi wn, 1)
    expect_wn = np.sort([wn, wn, 2 * xi * wn])
    expect_zeta = np.sort([xi, xi, 1.0])
    K_place = np.asarray(ct.place(d.A, d.B, target), dtype=float)
    eig_place = np.linalg.eigvals(d.A - d.B @ K_place)
    P = np.asarray(ct.lyap(A_cl.T, np.eye(3)), dtype=float)
    checks = {
        "gains_positive": bool(d.k1 > 0 and d.k3 > 0 and d.k2 * d.vd > 0),
        "poles_match": bool(_pole_distance(eig, target) <= tol),
        "margin_at_least_xi_wn": bool(margin >= xi * wn - tol),
        "damping_matches": bool(
            np.allclose(np.sort(wn_d), expect_wn, atol=1e-7)
            and np.allclose(np.sort(zeta_d), expect_zeta, atol=1e-7)
        ),
        "place_poles_match": bool(_pole_distance(eig_place, target) <= 1e3 * tol),
        "lyapunov_positive_definite": bool(
            np.allclose(P, P.T, atol=1e-12 * max(1.0, np.abs(P).max()))
            and np.linalg.eigvalsh(0.5 * (P + P.T)).min() > 0
            and np.allclose(  # (residual relative to the size of the equation's terms)
                A_cl.T @ P + P @ A_cl, -np.eye(3),
                atol=1e-9 * max(1.0, np.abs(A_cl).max() * np.abs(P).max()),
            )
        ),
    }
    if wd == 0.0:
        # decoupled: e_x-dot = u1 and (e_y, e_th)-dot = [[0, v_d], [0, 0]] + [0, 1] u2
        k1_p = np.asarray(ct.place(np.zeros((1, 1)), np.ones((1, 1)), target[:1])).ravel()
        k23_p = np.asarray(
            ct.place(np.array([[0.0, vd], [0.0, 0.0]]), np.array([[0.0], [1.0]]), target[1:])
        ).ravel()
        checks["place_entries_agree"] = bool(
            np.allclose(np.r_[k1_p, k23_p], [d.k1, d.k2, d.k3], rtol=1e-9, atol=1e-12)
        )
    return DesignVerification(
        design=d,
        system=sys,
        eigenvalues=eig,
        desired_poles=target,
        margin=margin,
        damping_wn=wn_d,
        damping_zeta=zeta_d,
        place_K=K_place,
        place_eigenvalues=eig_place,
        lyapunov_P=P,
        checks=checks,
        tol=tol,
    )


@dataclass(frozen=True, eq=False)
class EnvelopeVerification:
    """Result of :func:`verify_envelope`: the runtime schedule over an operating grid.

    Arrays have shape ``(n_xi, n_wn, n_vd, n_wd)`` (eigenvalues one more axis of 3).

    Attributes
    ----------
    xi, wn, vd, wd : numpy.ndarray
        The 1-D grid axes.
    k1, k2, k3 : numpy.ndarray
        Gains the runtime :class:`GainSchedule` returns.
    eigenvalues : numpy.ndarray
        Eigenvalues of the linearised closed loop ``A(v_d, w_d) - B K``.
    margin : numpy.ndarray
        Minus the largest real part.
    gains_positive : numpy.ndarray
        ``k1 > 0``, ``k3 > 0`` and ``k2 sign(v_d) > 0`` (``v_d = 0`` counts as forward).
    poles_match : numpy.ndarray
        Eigenvalues equal the desired poles of Eq. 3.17 to ``tol``.
    margin_ok : numpy.ndarray
        ``margin >= xi wn`` (to ``tol``).
    vd_floored, wd_clipped : numpy.ndarray
        Where the schedule's safeguards were active (``|v_d| < vd_min``;
        ``|w_d| > wd_clip wn``, which includes every point with ``wn <= |w_d|``).
    design_defined : numpy.ndarray
        ``wn > |w_d|`` and ``v_d != 0``: the exact design of Eq. 3.22 exists.
    schedule : GainSchedule
        The schedule of the first ``(xi, wn)`` pair, for its ``vd_min``, ``form``, ``wd_clip``.
    tol : float
    """

    xi: np.ndarray
    wn: np.ndarray
    vd: np.ndarray
    wd: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    eigenvalues: np.ndarray
    margin: np.ndarray
    gains_positive: np.ndarray
    poles_match: np.ndarray
    margin_ok: np.ndarray
    vd_floored: np.ndarray
    wd_clipped: np.ndarray
    design_defined: np.ndarray
    schedule: GainSchedule
    tol: float

    @property
    def ok(self) -> np.ndarray:
        """Every check passes at the grid point."""
        return self.gains_positive & self.poles_match & self.margin_ok

    @property
    def stable(self) -> np.ndarray:
        """The linearised loop is asymptotically stable (margin > 0)."""
        return self.margin > 0

    def breaks(self) -> list[dict[str, Any]]:
        """Where the design breaks, one entry per failing ``(xi, wn)`` and reason.

        Returns
        -------
        list of dict
            Keys ``xi``, ``wn``, ``reason``, ``count``, ``vd_range``, ``wd_range``,
            ``min_margin``, ``stable`` (all points of the entry stable). Reasons:
            ``"wn <= |w_d| (k2 v_d <= 0 by Eq. 3.22; schedule clips w_d)"``,
            ``"|v_d| < vd_min (k2 unbounded; schedule floors |v_d|)"``,
            ``"|w_d| > wd_clip wn (schedule clips w_d inside k2)"``,
            ``"gains not positive"`` and ``"poles or margin off design"`` (other failures).
        """
        out: list[dict[str, Any]] = []
        VD, WD = np.meshgrid(self.vd, self.wd, indexing="ij")
        for i, xi in enumerate(self.xi):
            for j, wn in enumerate(self.wn):
                bad = ~self.ok[i, j]
                no_design = np.abs(WD) >= wn
                reasons = {
                    "wn <= |w_d| (k2 v_d <= 0 by Eq. 3.22; schedule clips w_d)": bad & no_design,
                    "|v_d| < vd_min (k2 unbounded; schedule floors |v_d|)": bad
                    & ~no_design
                    & self.vd_floored[i, j],
                }
                rest = bad & ~no_design & ~self.vd_floored[i, j]
                reasons["|w_d| > wd_clip wn (schedule clips w_d inside k2)"] = (
                    rest & self.wd_clipped[i, j]
                )
                rest = rest & ~self.wd_clipped[i, j]
                reasons["gains not positive"] = rest & ~self.gains_positive[i, j]
                reasons["poles or margin off design"] = rest & self.gains_positive[i, j]
                for reason, mask in reasons.items():
                    if not mask.any():
                        continue
                    out.append(
                        {
                            "xi": float(xi),
                            "wn": float(wn),
                            "reason": reason,
                            "count": int(mask.sum()),
                            "vd_range": (float(VD[mask].min()), float(VD[mask].max())),
                            "wd_range": (float(WD[mask].min()), float(WD[mask].max())),
                            "min_margin": float(self.margin[i, j][mask].min()),
                            "stable": bool(self.stable[i, j][mask].all()),
                        }
                    )
        return out

    def summary(self) -> dict[str, Any]:
        """Counts over the grid and the worst margins."""
        exact = self.design_defined & ~self.vd_floored & ~self.wd_clipped
        return {
            "points": int(self.ok.size),
            "ok": int(self.ok.sum()),
            "stable": int(self.stable.sum()),
            "design_defined": int(self.design_defined.sum()),
            "vd_floored": int(self.vd_floored.sum()),
            "wd_clipped": int(self.wd_clipped.sum()),
            "min_margin_where_exact": float(self.margin[exact].min()) if exact.any() else None,
            "all_ok_where_exact": bool(self.ok[exact].all()),
            "max_abs_k2": float(np.abs(self.k2).max()),
        }

    def plot(self, ax: Any = None, *, xi: float | None = None, wn: float | None = None) -> Any:
        """Heat map of ``margin / (xi wn)`` over ``(v_d, w_d)`` for one ``(xi, wn)`` pair.

        Defaults to the first grid values. Failing points are marked with a cross.
        """
        import matplotlib.pyplot as plt

        i = 0 if xi is None else int(np.argmin(np.abs(self.xi - xi)))
        j = 0 if wn is None else int(np.argmin(np.abs(self.wn - wn)))
        if ax is None:
            _, ax = plt.subplots(figsize=(6, 4))
        ratio = self.margin[i, j] / (self.xi[i] * self.wn[j])
        mesh = ax.pcolormesh(self.vd, self.wd, ratio.T, shading="nearest", cmap="viridis")
        ax.figure.colorbar(mesh, ax=ax, label="margin / (xi wn)")
        VD, WD = np.meshgrid(self.vd, self.wd, indexing="ij")
        bad = ~self.ok[i, j]
        ax.plot(VD[bad], WD[bad], "rx", ms=4, label="check fails")
        ax.set_xlabel("v_d [m/s]")
        ax.set_ylabel("w_d [rad/s]")
        ax.set_title(f"xi = {self.xi[i]:g}, wn = {self.wn[j]:g}")
        if bad.any():
            ax.legend(loc="upper right", fontsize="small")
        return ax


def verify_envelope(
    *,
    xi_values: tuple[float, ...] = (0.3, 0.5, 0.7, 0.9),
    wn_values: tuple[float, ...] = (0.5, 1.0, 2.0),
    vd_max: float = 0.5,
    wd_max: float = np.pi / 8,
    n_vd: int = 41,
    n_wd: int = 21,
    vd_min: float = 0.05,
    form: str = "corrected",
    wd_clip: float = 0.95,
    tol: float = 1e-9,
) -> EnvelopeVerification:
    """Check the runtime gain schedule over a grid of operating points (Sec. 3.3.4).

    Evaluates :class:`GainSchedule` (the function the simulator calls) on
    ``v_d in linspace(-vd_max, vd_max, n_vd)``, ``w_d in linspace(-wd_max, wd_max, n_wd)``
    for every ``(xi, wn)`` pair, forms ``A(v_d, w_d) - B K`` (Eq. 3.16) and computes all
    eigenvalues at once (batched ``numpy.linalg.eigvals``).

    Parameters
    ----------
    xi_values, wn_values : tuple of float
        Design parameters; each must be admissible for :class:`GainSchedule`
        (``0 < xi < 1``, ``wn > 0``). ``wn`` values not above ``wd_max`` show where the
        design breaks.
    vd_max, wd_max : float
        Actuator limits (defaults 0.5 m/s and pi/8 rad/s).
    n_vd, n_wd : int
        Grid sizes (odd values include ``v_d = 0`` / ``w_d = 0``).
    vd_min, form, wd_clip : see :class:`GainSchedule`.
    tol : float, default 1e-9
        Tolerance of the pole and margin checks.

    Returns
    -------
    EnvelopeVerification

    Raises
    ------
    ControlDesignError
        For non-positive limits or grid sizes, or inadmissible ``(xi, wn)``.

    Examples
    --------
    >>> import perimctl as pc
    >>> env = pc.verify_envelope(xi_values=(0.7,), wn_values=(1.0,), n_vd=11, n_wd=5)
    >>> s = env.summary()
    >>> s["all_ok_where_exact"], round(s["min_margin_where_exact"], 9)
    (True, 0.7)
    >>> [b["reason"] for b in env.breaks()]
    ['|v_d| < vd_min (k2 unbounded; schedule floors |v_d|)']
    """
    if not (vd_max > 0 and wd_max > 0):
        raise ControlDesignError("vd_max/wd_max", "actuator limits must be > 0")
    if n_vd < 2 or n_wd < 2:
        raise ControlDesignError("n_vd/n_wd", "grid sizes must be >= 2")
    xi_a = np.asarray(xi_values, dtype=float)
    wn_a = np.asarray(wn_values, dtype=float)
    vd = np.linspace(-vd_max, vd_max, n_vd)
    wd = np.linspace(-wd_max, wd_max, n_wd)
    VD, WD = np.meshgrid(vd, wd, indexing="ij")
    shape = (xi_a.size, wn_a.size, n_vd, n_wd)
    k1, k2, k3 = (np.empty(shape) for _ in range(3))
    floored = np.empty(shape, dtype=bool)
    clipped = np.empty(shape, dtype=bool)
    schedules = []
    for i, xi in enumerate(xi_a):
        for j, wn in enumerate(wn_a):
            sched = GainSchedule(
                xi=float(xi), wn=float(wn), vd_min=vd_min, form=form, wd_clip=wd_clip
            )
            schedules.append(sched)
            g = sched(VD, WD)
            k1[i, j], k2[i, j], k3[i, j] = g.k1, g.k2, g.k3
            floored[i, j], clipped[i, j] = g.vd_floored, g.wd_clipped
    A_cl = np.zeros((*shape, 3, 3))
    A_cl[..., 0, 0] = -k1
    A_cl[..., 0, 1] = WD
    A_cl[..., 1, 0] = -WD
    A_cl[..., 1, 2] = VD
    A_cl[..., 2, 1] = -k2
    A_cl[..., 2, 2] = -k3
    eig = np.linalg.eigvals(A_cl)
    XI, WN = np.meshgrid(xi_a, wn_a, indexing="ij")
    target = np.stack(
        [desired_poles(x, w) for x, w in zip(XI.ravel(), WN.ravel(), strict=True)]
    ).reshape(xi_a.size, wn_a.size, 1, 1, 3)
    target = np.broadcast_to(target, (*shape, 3))
    margin = -eig.real.max(axis=-1)
    sign = np.where(VD < 0, -1.0, 1.0)
    return EnvelopeVerification(
        xi=xi_a,
        wn=wn_a,
        vd=vd,
        wd=wd,
        k1=k1,
        k2=k2,
        k3=k3,
        eigenvalues=eig,
        margin=margin,
        gains_positive=(k1 > 0) & (k3 > 0) & (k2 * sign > 0),
        poles_match=_pole_distance(eig, target) <= tol,
        margin_ok=margin >= (XI * WN)[:, :, None, None] - tol,
        vd_floored=floored,
        wd_clipped=clipped,
        design_defined=(WN[:, :, None, None] > np.abs(WD)) & (VD != 0),
        schedule=schedules[0],
        tol=tol,
    )
