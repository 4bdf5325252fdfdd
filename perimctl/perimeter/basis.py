"""The parametrisation of a perimeter: what a fit and its refits share (Sec. 3.1.3).

A closed periodic B-spline of degree ``k`` interpolating ``n`` samples at chord-length
parameters ``u_i`` (Eq. 3.1-3.3) is fixed, up to its coefficients, by the knot vector
built on the ``u_i``. Everything derived from it alone lives in :class:`_Basis`, built
once by the first fit and shared by every refit that keeps the parametrisation (same
object: :attr:`perimctl.Perimeter.knot_params` identity shows it):

* the periodic collocation matrix and its inverse (a refit is one matrix product);
* :class:`_PowerForm`: the local power form ``P(u) = sum_q A[i, q] z^q`` of every knot
  interval, the one power-form description of the package (the refit kernel, the arc
  length quadrature and the batched evaluation of
  :class:`~perimctl.perimeter.fasteval.SplineTables` all read it);
* the refit of one ring with this parametrisation (:meth:`_Basis.refit`, the kernel of
  :mod:`perimctl._kernels.refit` on a one-parametrisation arena).

Examples
--------
>>> import perimctl as pc
>>> per = pc.Perimeter(pc.circle(n=20), degree=3, n_calculated=40)
>>> pf = per._basis.power_form
>>> pf.left.size, pf.matrix.shape, pf.t0, pf.period
(20, (20, 4, 4), 0.0, 1.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import lu_factor, lu_solve

from .._kernels import flat
from .._kernels.refit import CANNOT_KEEP, _refit_rings
from .refit import arena_of, one_ring_job, one_ring_tables, outputs_for
from .samples import _chord_params, _readonly, periodic_knots

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class _PowerForm:
    """Local power form of a parametrisation (knots ``t``, degree ``k``, period 1).

    On base interval ``i`` (``t[k + i] <= u < t[k + i + 1]``) with midpoint ``m_i`` and
    half-width ``r_i``, ``P(u) = sum_q A[i, q] z^q`` with ``z = (u - m_i) / r_i`` in
    ``[-1, 1]`` and ``A[i] = M[i] @ c[i : i + k + 1]`` (the ``k + 1`` B-spline
    coefficients that act on the interval; ``M[i, q, j]`` is the Taylor coefficient
    ``B_{i+j}^{(q)}(m_i) r_i^q / q!``). The calculated parameters ``u_j`` lie on
    intervals ``calc_interval[j]`` at ``z = calc_z[j]``. The base period is
    ``[t0, t0 + period)`` (``t[k]`` to ``t[k + n_int]``).
    """

    degree: int
    left: np.ndarray  # (n_int,) left breakpoints (base period)
    mid: np.ndarray  # (n_int,)
    half: np.ndarray  # (n_int,)
    matrix: np.ndarray  # (n_int, k + 1, k + 1)
    matrix_t: np.ndarray  # (n_int, k + 1, k + 1), C-contiguous transpose for the kernels
    calc_interval: np.ndarray  # (N,) int64
    calc_z: np.ndarray  # (N,)
    t0: float  # start of the base period, t[k]
    period: float  # t[k + n_int] - t[k]

    @classmethod
    def build(cls, t: np.ndarray, k: int, calc_params: np.ndarray) -> _PowerForm:
        """The power form of knots ``t``, degree ``k``, calculated parameters given."""
        n_coef = t.size - k - 1
        n_int = n_coef - k
        left, right = t[k:n_coef], t[k + 1 : n_coef + 1]
        mid, half = 0.5 * (left + right), 0.5 * (right - left)
        # The k + 1 basis functions acting on an interval have distinct indices mod k + 1, so
        # one output per residue gives each of them alone (1.0 times it plus zeros: the same
        # values as the identity coefficients of every basis function, k + 1 outputs instead
        # of n_coef).
        unit_c = np.zeros((n_coef, k + 1))
        unit_c[np.arange(n_coef), np.arange(n_coef) % (k + 1)] = 1.0
        unit = BSpline(t, unit_c, k)
        cols = np.arange(n_int)[:, None] + np.arange(k + 1)  # coefficients acting on interval i
        rows = np.arange(n_int)[:, None]
        m = np.empty((n_int, k + 1, k + 1))
        for q in range(k + 1):  # Taylor coefficients f^(q)(m_i) r_i^q / q! of each basis function
            b = unit(mid, nu=q)[rows, cols % (k + 1)]
            m[:, q, :] = b * (half[:, None] ** q / math.factorial(q))
        g = np.clip(np.searchsorted(left, calc_params, side="right") - 1, 0, n_int - 1)
        z = (calc_params - mid[g]) / half[g]
        mt = np.ascontiguousarray(m.transpose(0, 2, 1))
        arrays = (left, mid, half, m, mt, g.astype(np.int64), z)
        for a in arrays:
            a.setflags(write=False)
        t0 = float(t[k])
        return cls(k, *arrays, t0, float(t[k + n_int]) - t0)


@dataclass(frozen=True, eq=False)
class _Basis:
    """Everything that depends only on the parametrisation (shared by refits).

    The collocation matrix of the periodic interpolation depends only on the
    knot parameters; it is built once with
    :meth:`scipy.interpolate.BSpline.design_matrix` (the periodic wrap folds
    coefficient ``n + j`` onto ``j``), its inverse (via LU), the power form
    and the evaluation matrix of the calculated samples are computed lazily,
    at the first refit (or conversion) that needs them.
    """

    params: np.ndarray  # (n,) knot-sample parameters
    knots: np.ndarray  # B-spline knot vector (periodic)
    degree: int
    calc_params: np.ndarray  # (N,)

    @cached_property
    def n_coef(self) -> int:
        return self.knots.size - self.degree - 1

    @cached_property
    def collocation(self) -> np.ndarray:
        """(n, n) periodic collocation matrix: samples = collocation @ base coefficients."""
        n = self.params.size
        d = BSpline.design_matrix(self.params, self.knots, self.degree).toarray()
        a = d[:, :n].copy()
        a[:, : self.n_coef - n] += d[:, n:]  # periodic: c[n + j] == c[j]
        return _readonly(a)

    @cached_property
    def inverse(self) -> np.ndarray:
        """Inverse of the collocation matrix, from its LU factorisation.

        A refit is then one small matrix product (a LAPACK triangular solve per
        refit costs more in call overhead than the product for n ~ 100).
        """
        return _readonly(lu_solve(lu_factor(self.collocation), np.eye(self.params.size)))

    @cached_property
    def calc_map(self) -> np.ndarray:
        """(N, n_coef) evaluation matrix of the calculated samples."""
        dm = BSpline.design_matrix(self.calc_params, self.knots, self.degree).toarray()
        return _readonly(dm)

    @cached_property
    def gauss(self) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre nodes and weights on ``[-1, 1]`` for the quadratures of a curve."""
        return _gauss_legendre(max(self.degree + 1, 12))

    @cached_property
    def power_form(self) -> _PowerForm:
        """The local power form of this parametrisation (:class:`_PowerForm`)."""
        return _PowerForm.build(self.knots, self.degree, self.calc_params)

    @cached_property
    def inverse_t(self) -> np.ndarray:
        """Transpose of :attr:`inverse` (C-contiguous, for the refit kernel)."""
        return _readonly(self.inverse.T)

    @cached_property
    def dims(self) -> tuple[int, int, int, int, int]:
        """``(n, n_coef, n_int, k + 1, N)``: the sizes the refit kernels read."""
        n_int = self.power_form.left.size
        return (self.params.size, self.n_coef, n_int, self.degree + 1, self.calc_params.size)

    def __getstate__(self) -> dict:
        # the one-ring refit tables are rebuilt on demand (views of the arrays pickled)
        skip = ("_arena", "_arena_flat", "_job_tables")
        return {k: v for k, v in self.__dict__.items() if k not in skip}

    @cached_property
    def _arena(self):
        """The one-parametrisation arena of :meth:`refit` (views of this basis's arrays)."""
        return arena_of((self,))

    @cached_property
    def _arena_flat(self) -> tuple:
        """:attr:`_arena` flattened for the kernel (:func:`perimctl._kernels.flat`)."""
        return flat(self._arena)

    @cached_property
    def _job_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """The offset tables of a one-ring refit job (:func:`one_ring_tables`)."""
        return one_ring_tables(self.dims)

    def refit(self, p: np.ndarray, max_drift: float) -> tuple | None:
        """A refit keeping the parametrisation: coefficients, power form, calculated samples,
        their bounding box and simplicity code (:func:`perimctl._kernels.refit._refit_rings`
        on one ring: the kernel of the batched refit).

        ``None`` when it cannot be kept: the ring ``p`` has another sample count, is
        clockwise (or degenerate) or its chord-length parameters drift by more than
        ``max_drift`` from :attr:`params`.
        """
        if p.shape[0] != self.params.size:
            return None
        job = one_ring_job(self._job_tables, p, max_drift)
        out = outputs_for(job.out_start, 1)
        _refit_rings(self._arena_flat, flat(job), flat(out), 0, 1)
        if out.codes[0] == CANNOT_KEEP:
            return None
        _, _, n_int, kp1, _ = self.dims
        return out.coef, out.power.reshape(n_int, kp1, 2), out.calc, out.box[0], int(out.codes[0])

    def _wrap(self, cb: np.ndarray) -> np.ndarray:
        return np.concatenate((cb, cb[: self.n_coef - cb.shape[0]]))

    def coefficients(self, p: np.ndarray) -> np.ndarray:
        """Coefficients reusing the cached inverse (refits)."""
        return self._wrap(self.inverse @ p)

    def solve(self, p: np.ndarray) -> np.ndarray:
        """Coefficients by one dense solve (first fits)."""
        return self._wrap(np.linalg.solve(self.collocation, p))


def _first_fit(p: np.ndarray, degree: int, n_calculated: int) -> tuple[np.ndarray, _Basis]:
    params = _chord_params(p)
    basis = _Basis(
        params=_readonly(params),
        knots=_readonly(periodic_knots(params, degree)),
        degree=degree,
        calc_params=_readonly(np.arange(n_calculated) / n_calculated),
    )
    return basis.solve(p), basis


@cache
def _gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Read-only Gauss-Legendre nodes and weights of ``order`` (a pure function, memoised:
    every parametrisation of one degree shares them, and the swarm's hundreds of
    perimeters would each solve the same eigenproblem)."""
    xg, wg = np.polynomial.legendre.leggauss(order)
    return _readonly(xg), _readonly(wg)
