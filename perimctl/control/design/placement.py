"""Pole placement for the linearised path-frame error dynamics of any vehicle.

* :func:`design_poles` -- the desired poles of an ``n``-state loop from ``(xi, wn)``: the
  thesis's pattern (Eq. 3.17: a pair of damping ``xi`` and frequency ``wn`` and a real pole
  at ``-2 xi wn``), extended with real poles at ``-3 xi wn, -4 xi wn, ...``; the slowest
  decay rate is ``xi wn`` for every ``n``;
* :func:`check_controllable` -- the Kalman rank test (``control.ctrb``) and, where it fails,
  the PBH test naming the mode the inputs cannot move;
* :func:`closed_form_gains` -- coefficient matching of ``det(sI - A + BK)`` with the desired
  polynomial for a gain *structure*, solved by CasADi one linear equation at a time
  (Eq. 3.18-3.22 generalised); None where that does not solve it;
* :func:`place_gains` -- ``control.acker`` (one input) or ``control.place``.

Examples
--------
>>> import numpy as np
>>> from perimctl.control.design import check_controllable, design_poles
>>> design_poles(3, 0.7, 1.0).round(4)
array([-0.7+0.7141j, -0.7-0.7141j, -1.4+0.j    ])
>>> check_controllable(np.zeros((3, 3)), np.array([[1.0, 0], [0, 0], [0, 1]]),
...                    state_names=("x", "y", "theta"), where="s = 0")
Traceback (most recent call last):
...
perimctl.control.design.placement.NotControllableError: s = 0: not controllable ...
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..gains import ControlDesignError

__all__ = [
    "ClosedFormGains",
    "NotControllableError",
    "check_controllable",
    "closed_form_gains",
    "design_poles",
    "place_gains",
]


class NotControllableError(ControlDesignError):
    """The linearised error dynamics are not controllable at an operating point."""


def design_poles(
    n: int, xi: float, wn: float, extra: tuple[float, ...] | None = None
) -> np.ndarray:
    """Desired closed-loop poles of an ``n``-state loop (Eq. 3.17 for ``n = 3``).

    ``n = 1``: ``-xi wn``; ``n >= 2``: ``-xi wn +/- j wn sqrt(1 - xi^2)`` then
    ``-2 xi wn, -3 xi wn, ...``; ``extra`` replaces the poles after the pair.
    """
    sig = xi * wn
    if n == 1:
        return np.array([-sig + 0j])
    wd = wn * np.sqrt(1.0 - xi**2)
    reals = [-(k + 2) * sig for k in range(n - 2)]
    if extra is not None and n > 2:
        reals = list(extra)
    return np.array([-sig + 1j * wd, -sig - 1j * wd] + [r + 0j for r in reals])


def _desired_poly(n: int, xi: Any, wn: Any, lam: Any, extra: Any = None) -> Any:
    if n == 1:
        return lam + xi * wn
    p = lam**2 + 2 * xi * wn * lam + wn**2
    for k in range(n - 2):
        if extra is not None:
            p = p * (lam - extra[k])
        else:
            p = p * (lam + (k + 2) * xi * wn)
    return p


def _scaled_pair(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(A / rho, B D, rho)``: time scaled by ``rho``, each input column to unit norm.

    Controllability is invariant under both (``rho > 0``, ``D`` diagonal positive), but the
    Kalman matrix of an envelope's extreme (a frame turning at ``s kappa = 1e4`` rad/s, a
    velocity lag of 1 ms) spans powers ``A^k`` whose sizes differ by more than floating point
    resolves; scaled, its columns are of comparable size.
    """
    rho = max(1.0, float(np.abs(A).max(initial=0.0)))
    cols = np.linalg.norm(B, axis=0)
    D = np.where(cols > 0, 1.0 / np.where(cols > 0, cols, 1.0), 1.0)
    return A / rho, B * D[None, :], rho


def _pbh_defect(A: np.ndarray, B: np.ndarray, tol: float) -> tuple[complex, np.ndarray] | None:
    """An eigenvalue of ``A`` no input moves and its left vector (PBH rank test), or None."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.hstack([A, B]), 2)))
    for lam in np.linalg.eigvals(A):
        M = np.hstack([lam * np.eye(n) - A, B])
        _, sv, vh = np.linalg.svd(M.conj().T)
        if sv[-1] <= tol * scale:
            return complex(lam), vh[-1].conj()
    return None


def check_controllable(
    A: np.ndarray,
    B: np.ndarray,
    *,
    state_names: tuple[str, ...],
    where: str,
    tol: float = 1e-9,
) -> None:
    """Raise :class:`NotControllableError` unless ``(A, B)`` is controllable.

    The Kalman rank test (``control.ctrb``) runs on the pair with time and inputs scaled
    (:func:`_scaled_pair`: the answer does not change, the conditioning does); where it
    reports a defect, the PBH test (``rank [lam I - A, B] = n`` at every eigenvalue, which
    forms no powers of ``A``) decides. The message names the operating point, the rank of
    the controllability matrix and the mode (eigenvalue and the states it lives on) no input
    can move.
    """
    import control as ct

    n = A.shape[0]
    As, Bs, rho = _scaled_pair(np.asarray(A, float), np.asarray(B, float))
    C = np.asarray(ct.ctrb(As, Bs), dtype=float)
    sv = np.linalg.svd(C, compute_uv=False)
    rank = int(np.sum(sv > tol * max(1.0, sv[0])))
    if rank == n:
        return
    defect = _pbh_defect(As, Bs, tol)
    if defect is None:  # every mode moves: the Kalman matrix was only ill-conditioned
        return
    lam0, w = defect
    big = [state_names[j] for j in np.flatnonzero(np.abs(w) > 0.3 * np.abs(w).max())]
    lam0 = lam0 * rho
    mode = (
        f"; the mode at {lam0.real:+.3g}{lam0.imag:+.3g}j on "
        f"({', '.join('z_' + b for b in big)}) cannot be moved by any input"
    )
    raise NotControllableError(
        where, f"not controllable (rank of the controllability matrix {rank} < {n}){mode}"
    )


@dataclass(frozen=True, eq=False)
class ClosedFormGains:
    """Gains solved symbolically from the coefficient matching (Eq. 3.20 generalised).

    Attributes
    ----------
    names : tuple of str
        Free gains, in order of first appearance in the structure.
    values : casadi.SX
        Their closed forms in ``(xi, wn, s, kappa)``.
    K : casadi.SX
        The ``m x n`` gain matrix.
    residual : casadi.SX
        The coefficient-matching residuals with the gains substituted (zero).
    K_fn : casadi.Function
        ``(xi, wn, s, kappa) -> K``.
    xi, wn : casadi.SX
        The design-parameter symbols.
    """

    names: tuple[str, ...]
    values: ca.SX
    K: ca.SX
    residual: ca.SX
    K_fn: ca.Function
    xi: ca.SX
    wn: ca.SX

    def gains(self) -> dict[str, ca.SX]:
        """Name -> closed form."""
        return {nm: self.values[i] for i, nm in enumerate(self.names)}


def closed_form_gains(
    A: ca.SX,
    B: ca.SX,
    structure: tuple[tuple[Any, ...], ...],
    s: ca.SX,
    kappa: ca.SX,
    *,
    check: list[tuple[float, float, float, float]],
    extra: tuple[float, ...] | None = None,
) -> ClosedFormGains | None:
    """Solve ``det(sI - A + BK) = desired`` for a structured ``K`` with CasADi, or None.

    Repeatedly takes a matching equation that is affine in exactly one unknown gain
    (``casadi.depends_on`` of its derivative), solves it and substitutes; succeeds when every
    gain is solved and every residual vanishes at the points ``check`` of
    ``(xi, wn, s, kappa)``.
    """
    n = A.shape[0]
    xi, wn, lam = ca.SX.sym("xi"), ca.SX.sym("w_n"), ca.SX.sym("lambda")
    names: list[str] = []
    for row in structure:
        for e in row:
            if isinstance(e, str) and e not in names:
                names.append(e)
    syms = {nm: ca.SX.sym(nm) for nm in names}
    K = ca.vertcat(
        *[
            ca.horzcat(*[syms[e] if isinstance(e, str) else ca.SX(float(e)) for e in row])
            for row in structure
        ]
    )
    g = ca.det(lam * ca.SX.eye(n) - A + B @ K)
    res = ca.poly_coeff(g, lam)[1:] - ca.poly_coeff(_desired_poly(n, xi, wn, lam, extra), lam)[1:]
    eqs = [res[i] for i in range(res.shape[0])]
    solved: dict[str, ca.SX] = {}
    progress = True
    while progress and len(solved) < len(names):
        progress = False
        for i, r in enumerate(eqs):
            left = [nm for nm in names if nm not in solved and ca.depends_on(r, syms[nm])]
            if len(left) != 1:
                continue
            k = syms[left[0]]
            dr = ca.jacobian(r, k)
            if ca.depends_on(dr, k):
                continue
            val = ca.simplify(-ca.substitute(r, k, 0) / dr)
            solved[left[0]] = val
            eqs = [ca.substitute(e, k, val) for e in eqs]
            eqs[i] = ca.SX(0)
            progress = True
            break  # (restart on the substituted equations)
    if len(solved) < len(names):
        return None
    values = ca.vertcat(*[solved[nm] for nm in names])
    Ks = ca.substitute(K, ca.vertcat(*[syms[nm] for nm in names]), values)
    residual = ca.substitute(res, ca.vertcat(*[syms[nm] for nm in names]), values)
    rfn = ca.Function("r", [xi, wn, s, kappa], [residual])
    for pt in check:
        err = np.abs(np.array(rfn(*pt)))
        if not (np.isfinite(err).all() and err.max() <= 1e-9):
            return None
    return ClosedFormGains(
        names=tuple(names),
        values=values,
        K=Ks,
        residual=residual,
        K_fn=ca.Function(
            "K", [xi, wn, s, kappa], [ca.densify(Ks)], ["xi", "wn", "s", "kappa"], ["K"]
        ),
        xi=xi,
        wn=wn,
    )


def place_gains(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """``control.acker`` for one input, ``control.place`` otherwise (``u = -K z``)."""
    import control as ct

    if B.shape[1] == 1:
        return np.atleast_2d(np.asarray(ct.acker(A, B, poles), dtype=float))
    try:
        return np.asarray(ct.place(A, B, poles), dtype=float)
    except ValueError as err:
        raise ControlDesignError("poles", f"control.place failed: {err}") from None
