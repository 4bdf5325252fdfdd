"""Closed periodic B-spline perimeters (thesis Sec. 3.1.2-3.1.3, Eq. 3.1-3.4).

A :class:`Perimeter` interpolates an ordered ring of unique planar *knot
samples* with a closed, periodic B-spline: the knot vector of
:func:`scipy.interpolate.make_interp_spline` (``bc_type="periodic"``), the
collocation matrix from :meth:`scipy.interpolate.BSpline.design_matrix`
with the periodic wrap, one dense solve, and a
:class:`scipy.interpolate.BSpline` for evaluation (the result equals
``make_interp_spline``'s; building the system directly avoids its Woodbury
solver, several times slower at degree 20, and lets refits reuse it).

Conventions (fixed for the whole package):

* **Orientation.** Samples are stored **counter-clockwise** (positive signed
  area). The thesis assumes clockwise input; input in either orientation is
  accepted and, when clockwise, the sample order is reversed (``samples[0]``
  stays the first sample, the rest are reversed).
* **Parametrisation.** Chord length: sample ``i`` sits at
  ``u_i = (|p_1-p_0| + ... + |p_i-p_{i-1}|) / L_knots`` in ``[0, 1)``, where
  ``L_knots`` includes the closing segment; the curve has period 1 in ``u``
  and every public method wraps ``u`` modulo 1.
* **Calculated samples** (the thesis's "calculated samples", the robot's
  waypoints) are taken **uniformly in u**: ``u_j = j / n_calculated``.
* **Refit.** :meth:`Perimeter.refit` keeps the parametrisation of the first
  fit while the sample count is unchanged, unless the chord-length parameters
  of the moved samples drift by more than ``max_param_drift``; then it refits
  from scratch. Everything a refit derives is then a linear map of the samples
  fixed by the parametrisation: the inverse of the collocation matrix (computed
  once from its LU factorisation) gives the coefficients, the local power form
  of every knot interval (:class:`_PowerForm`, also the table of
  :class:`~perimctl.perimeter.fasteval.SplineTables`) follows from them, and
  the calculated samples from it by Horner's rule: one compiled kernel
  (:func:`_refit_kernel`) per refit. :class:`~perimctl.PerimeterSet` refits all its
  moving perimeters of a step in one compiled call (:func:`_refit_many`,
  :func:`_refit_batch`; bit-identical to one refit each).
* **Simple curves.** :attr:`Perimeter.is_simple` (the calculated-sample polygon
  is valid) is decided by a compiled monotone-chain test with certified
  floating-point predicates (:func:`_simple_ring_code`); the few rings it
  leaves undecided (touching, collinear or repeated points) go to GEOS.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
>>> per = pc.Perimeter.fit(np.c_[np.cos(th), np.sin(th)], name="A", degree=5)
>>> round(per.area, 4), round(per.length, 4)   # unit circle: pi, 2 pi
(3.1416, 6.2832)
>>> bool(per.contains(np.array([0.0, 0.0])))
True
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np
import shapely
from numba import types
from numba.extending import intrinsic
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline
from scipy.linalg import lu_factor, lu_solve
from scipy.spatial import cKDTree

from .._jit import njit
from .._kernels.rings import (  # noqa: F401  (re-exported: old import path)
    _box,
    _chain_pair_code,
    _clip_chain,
    _corner_code,
    _edge_code,
    _mono_range,
    _orient_sign,
    _ring_pair_code,
    _simple_ring_code,
)
from ..errors import InputError

__all__ = ["ClosestPoint", "Perimeter", "PerimeterError", "SimpleFit", "fit_simple"]


class PerimeterError(InputError):
    """Bad perimeter input; the message names the perimeter and the problem.

    Parameters
    ----------
    name : str
        Name of the offending perimeter.
    problem : str
        What is wrong, as a short phrase.

    Examples
    --------
    >>> import perimctl as pc
    >>> print(pc.PerimeterError("P2", "has 3 samples; degree 20 needs at least 21"))
    perimeter 'P2': has 3 samples; degree 20 needs at least 21
    """

    def __init__(self, name: str, problem: str) -> None:
        self.name = name
        super().__init__(f"perimeter {name!r}", problem)


@dataclass(frozen=True)
class ClosestPoint:
    """Closest points on a perimeter curve to query points.

    Attributes
    ----------
    param : ndarray, shape (...)
        Curve parameter ``u`` in ``[0, 1)`` of each closest point.
    point : ndarray, shape (..., 2)
        The closest points.
    distance : ndarray, shape (...)
        Euclidean distance from each query point to its closest point.
    """

    param: np.ndarray
    point: np.ndarray
    distance: np.ndarray


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _signed_area(p: np.ndarray) -> float:
    # shoelace without np.roll (called on every refit)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(x[:-1] @ y[1:] - y[:-1] @ x[1:] + x[-1] * y[0] - y[-1] * x[0])


def _chord_params(p: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(np.diff(p, axis=0, append=p[:1]), axis=1)
    c = np.concatenate(([0.0], np.cumsum(d)))
    return c[:-1] / c[-1]


@njit
def _power_kernel(matrix_t, c, out):  # pragma: no cover
    """``out[i] = matrix_t[i].T @ c[i : i + k + 1]`` for every interval ``i`` (compiled).

    ``matrix_t (n_int, k + 1, k + 1)`` is :attr:`_PowerForm.matrix` with its last two axes
    swapped, ``c (n_coef, 2)`` the B-spline coefficients, ``out (n_int, k + 1, 2)`` the
    power coefficients (each sum in the order of the coefficients).
    """
    kp1 = matrix_t.shape[1]
    ox = np.empty(kp1)  # contiguous accumulators (x and y apart): the loops vectorise
    oy = np.empty(kp1)
    for i in range(matrix_t.shape[0]):
        for q in range(kp1):
            ox[q] = 0.0
            oy[q] = 0.0
        for j in range(kp1):
            cx = c[i + j, 0]
            cy = c[i + j, 1]
            row = matrix_t[i, j]
            for q in range(kp1):
                ox[q] += row[q] * cx
                oy[q] += row[q] * cy
        for q in range(kp1):
            out[i, q, 0] = ox[q]
            out[i, q, 1] = oy[q]


@njit
def _horner_calc(power, g, z, calc):  # pragma: no cover
    """Calculated samples from the power form: ``calc[r] = sum_q power[g[r], q] z[r]^q``.

    Horner's rule, the powers from ``k`` down; rows on the same interval (up to 64 at a
    time, in small contiguous buffers so the loops vectorise) run together.
    """
    m = g.size
    kp1 = power.shape[1]
    zz = np.empty(64)
    sx = np.empty(64)
    sy = np.empty(64)
    r0 = 0
    while r0 < m:
        i = g[r0]
        r1 = r0 + 1
        while r1 < m and g[r1] == i and r1 - r0 < 64:
            r1 += 1
        size = r1 - r0
        for t in range(size):
            zz[t] = z[r0 + t]
            sx[t] = power[i, kp1 - 1, 0]
            sy[t] = power[i, kp1 - 1, 1]
        for q in range(kp1 - 2, -1, -1):
            ax = power[i, q, 0]
            ay = power[i, q, 1]
            for t in range(size):
                sx[t] = sx[t] * zz[t] + ax
                sy[t] = sy[t] * zz[t] + ay
        for t in range(size):
            calc[r0 + t, 0] = sx[t]
            calc[r0 + t, 1] = sy[t]
        r0 = r1


@njit
def _speed_z(power, i, z):  # pragma: no cover
    """``|dP/dz|`` of the power form on interval ``i`` at ``z`` (Horner)."""
    kp1 = power.shape[1]
    dx = dy = 0.0
    for q in range(kp1 - 1, 0, -1):
        dx = dx * z + q * power[i, q, 0]
        dy = dy * z + q * power[i, q, 1]
    return math.sqrt(dx * dx + dy * dy)  # (no overflow at curve scales; hypot is slower)


@njit
def _span_lengths(power, xg, wg, out):  # pragma: no cover
    """Arc length of every knot interval by Gauss-Legendre in ``z``.

    ``ds = |dP/du| du = |dP/dz| dz`` (``z = (u - m_i) / r_i``), so the length of
    interval ``i`` is ``sum_g w_g |dP/dz(x_g)|`` whatever its width.
    """
    for i in range(power.shape[0]):
        acc = 0.0
        for g in range(xg.size):
            acc += wg[g] * _speed_z(power, i, xg[g])
        out[i] = acc


@njit
def _partial_lengths(power, left, mid, half, cum, xg, wg, u, out):  # pragma: no cover
    """``s(u)`` from 0 for ``u`` in ``[0, 1)``: whole intervals ``cum``, then the partial one.

    On interval ``j`` the partial length from its left end to ``u`` is the Gauss-Legendre
    rule on ``[-1, z_u]``: ``(z_u + 1) / 2 sum_g w_g |dP/dz(-1 + (z_u + 1)(x_g + 1) / 2)|``.
    """
    n_int = left.size
    for r in range(u.size):
        j = min(max(np.searchsorted(left, u[r], side="right") - 1, 0), n_int - 1)
        zu = (u[r] - mid[j]) / half[j]
        h = 0.5 * (zu + 1.0)
        acc = 0.0
        for g in range(xg.size):
            acc += wg[g] * _speed_z(power, j, -1.0 + h * (xg[g] + 1.0))
        out[r] = cum[j] + h * acc


@njit
def _refit_kernel(
    p, params, max_drift, inverse_t, matrix_t, g, z, coef, power, calc, box
):  # pragma: no cover
    """One refit with a fixed parametrisation, if it may keep it (compiled).

    Returns -2, and writes nothing, when the signed area of the ring ``p`` (n, 2) is
    not positive or its chord-length parameters (:func:`_chord_params`) differ from
    ``params`` by more than ``max_drift``. Otherwise writes the wrapped coefficients
    ``coef (n_coef, 2) = wrap(inverse @ p)`` (:meth:`_Basis.coefficients`; ``inverse_t``
    is the transposed inverse), the power form ``power (n_int, k + 1, 2)``
    (:func:`_power_kernel`), the calculated samples ``calc (N, 2)`` from it
    (:func:`_horner_calc`) and their bounding box ``box (4,)`` (:func:`_box`), and
    returns the simplicity code of the calculated samples (:func:`_simple_ring_code`).
    """
    n = p.shape[0]
    area = p[n - 1, 0] * p[0, 1] - p[n - 1, 1] * p[0, 0]
    for i in range(n - 1):
        area += p[i, 0] * p[i + 1, 1] - p[i, 1] * p[i + 1, 0]
    if not area > 0.0:
        return -2
    cum = np.empty(n)
    c = 0.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        dx = p[j, 0] - p[i, 0]
        dy = p[j, 1] - p[i, 1]
        cum[i] = c
        c += np.sqrt(dx * dx + dy * dy)
    for i in range(n):
        if not abs(cum[i] / c - params[i]) <= max_drift:
            return -2
    # loops ordered so that every accumulation is independent of the previous one (no
    # reduction chains: the sums keep their order, the rows run in parallel)
    n_coef = coef.shape[0]
    cx = np.zeros(n_coef)
    cy = np.zeros(n_coef)
    for j in range(n):
        px = p[j, 0]
        py = p[j, 1]
        for i in range(n):
            cx[i] += inverse_t[j, i] * px
            cy[i] += inverse_t[j, i] * py
    for i in range(n, n_coef):
        cx[i] = cx[i - n]
        cy[i] = cy[i - n]
    for i in range(n_coef):
        coef[i, 0] = cx[i]
        coef[i, 1] = cy[i]
    _power_kernel(matrix_t, coef, power)
    _horner_calc(power, g, z, calc)
    box[0], box[1], box[2], box[3] = _box(calc)
    return _simple_ring_code(calc)


@intrinsic
def _as_pointer(typingctx, addr):  # pragma: no cover
    """The integer address ``addr`` as a ``void *`` (for :func:`numba.carray`)."""

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.voidptr))

    return types.voidptr(addr), codegen


@njit
def _refit_ring(
    r, p_all, off, max_drift, ptr, dims, coef_all, power_all, calc_all, box_all, codes
):  # pragma: no cover
    """Ring ``r`` of :func:`_refit_batch` (one :func:`_refit_kernel` call on its slices).

    Its parametrisation's arrays are read in place through their addresses ``ptr[r]``
    (knot parameters, transposed inverse, transposed power-form matrices, calculated
    intervals, calculated ``z``; C-contiguous, kept alive by the caller) with the
    sizes ``dims[r] = (n, n_coef, n_int, k + 1, N)``.
    """
    n = dims[r, 0]
    n_int = dims[r, 2]
    kp1 = dims[r, 3]
    n_calc = dims[r, 4]
    mt = numba.carray(_as_pointer(ptr[r, 2]), (n_int, kp1, kp1), np.float64)
    power = power_all[off[r, 2] : off[r + 1, 2]].reshape((n_int, kp1, 2))
    codes[r] = _refit_kernel(
        p_all[off[r, 0] : off[r + 1, 0]],
        numba.carray(_as_pointer(ptr[r, 0]), (n,), np.float64),
        max_drift,
        numba.carray(_as_pointer(ptr[r, 1]), (n, n), np.float64),
        mt,
        numba.carray(_as_pointer(ptr[r, 3]), (n_calc,), np.int64),
        numba.carray(_as_pointer(ptr[r, 4]), (n_calc,), np.float64),
        coef_all[off[r, 1] : off[r + 1, 1]],
        power,
        calc_all[off[r, 3] : off[r + 1, 3]],
        box_all[r],
    )


@njit
def _refit_batch(
    p_all, off, max_drift, ptr, dims, coef_all, power_all, calc_all, box_all, codes, order
):  # pragma: no cover
    """:func:`_refit_kernel` of many rings, each with its own parametrisation (compiled).

    Ring ``r`` is ``p_all[off[r, 0] : off[r + 1, 0]]``; its parametrisation's arrays are
    at the addresses ``ptr[r]`` with the sizes ``dims[r]`` (:func:`_refit_ring`; the
    arrays :meth:`_Basis.refit` passes); its outputs are rows ``off[r, 1] .. off[r + 1,
    1]`` of ``coef_all``, rows ``off[r, 2] ..`` of ``power_all`` (the ``(n_int, k + 1,
    2)`` table flattened to ``(n_int (k + 1), 2)``), rows ``off[r, 3] ..`` of
    ``calc_all`` and ``box_all[r]``; ``codes[r]`` is what :func:`_refit_kernel` returns
    (-2: the parametrisation cannot be kept; that ring's outputs are not written). The
    rings are refitted in the order ``order`` (a permutation: rings sharing a
    parametrisation run one after the other, its matrices still in cache). The same
    arithmetic in the same order as one :func:`_refit_kernel` call per ring: the
    results are bit-identical.
    """
    args = (p_all, off, max_drift, ptr, dims, coef_all, power_all, calc_all, box_all, codes)
    for t in range(order.size):
        _refit_ring(order[t], *args)


@njit(parallel=True)
def _refit_batch_parallel(
    p_all, off, max_drift, ptr, dims, coef_all, power_all, calc_all, box_all, codes, order
):  # pragma: no cover
    """:func:`_refit_batch` with the rings shared out among numba's threads (``prange``).

    The rings are independent (disjoint outputs), so the results are bit-identical to
    the serial loop; only their schedule differs.
    """
    args = (p_all, off, max_drift, ptr, dims, coef_all, power_all, calc_all, box_all, codes)
    for t in numba.prange(order.size):
        _refit_ring(order[t], *args)




def validate_samples(samples: ArrayLike, *, name: str, degree: int) -> np.ndarray:
    """Check a knot-sample ring and return it as a counter-clockwise float array.

    Raises :class:`PerimeterError` for a wrong shape, too few samples for the
    degree, non-finite coordinates, repeated samples (closer than ``1e-12`` of
    the ring's size) and a self-intersecting sample polygon.

    Parameters
    ----------
    samples : array_like, shape (n, 2)
        Ordered ring of samples (not closed: the last sample is not repeated).
    name : str
        Perimeter name used in error messages.
    degree : int
        Spline degree; at least ``degree + 1`` samples (and at least 3) are needed.

    Returns
    -------
    ndarray, shape (n, 2)
        The samples, counter-clockwise (reversed if the input was clockwise).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.perimeter.spline.validate_samples([[0, 0], [0, 1], [1, 0]], name="T", degree=1)
    array([[0., 0.],
           [1., 0.],
           [0., 1.]])
    """
    try:
        p = np.array(samples, dtype=float)
    except (TypeError, ValueError) as err:
        raise PerimeterError(name, f"samples are not numeric ({err})") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise PerimeterError(name, f"samples must have shape (n, 2), got {p.shape}")
    n = p.shape[0]
    need = max(degree + 1, 3)
    if n < need:
        raise PerimeterError(name, f"has {n} samples; degree {degree} needs at least {need}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise PerimeterError(
            name, f"sample {int(np.flatnonzero(bad)[0])} has a NaN or infinite coordinate"
        )
    size = float(np.ptp(p, axis=0).max())
    if size == 0.0:
        raise PerimeterError(name, "all samples coincide")
    pairs = cKDTree(p).query_pairs(1e-12 * size, output_type="ndarray")
    if len(pairs):
        i, j = sorted(pairs[0])
        raise PerimeterError(name, f"samples {i} and {j} are repeated (coincide)")
    if not shapely.LinearRing(p).is_simple:
        raise PerimeterError(name, "the sample polygon is self-intersecting")
    return _orient(p)[0]


def _orient(p: np.ndarray) -> tuple[np.ndarray, bool]:
    if _signed_area(p) < 0:
        return np.concatenate((p[:1], p[:0:-1])), True
    return p, False


def periodic_knots(params: np.ndarray, degree: int) -> np.ndarray:
    """Knot vector of the periodic interpolating spline with period 1.

    The same construction as :func:`scipy.interpolate.make_interp_spline`
    with ``bc_type="periodic"`` (for ``degree >= 2``): breakpoints at the
    parameters (odd degree) or at the midpoints between them (even degree),
    extended periodically by ``degree`` knots on each side.

    Parameters
    ----------
    params : ndarray, shape (n,)
        Increasing parameters in ``[0, 1)``, ``params[0] == 0``.
    degree : int

    Returns
    -------
    ndarray, shape (n + 1 + 2 degree,)

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.perimeter.spline.periodic_knots(np.array([0.0, 0.25, 0.5, 0.75]), 3)
    array([-0.75, -0.5 , -0.25,  0.  ,  0.25,  0.5 ,  0.75,  1.  ,  1.25,  1.5 ,  1.75])
    """
    xc = np.concatenate((params, [1.0]))
    k = degree
    if k % 2 == 0:
        xc[1:-1] -= 0.5 * np.diff(xc)[:-1]
    dx = np.diff(xc)
    m = np.arange(k) % dx.size
    left = xc[0] - np.cumsum(dx[::-1][m])[::-1]
    right = xc[-1] + np.cumsum(dx[m])
    return np.concatenate((left, xc, right))


@dataclass(frozen=True, eq=False)
class _PowerForm:
    """Local power form of a parametrisation (knots ``t``, degree ``k``, period 1).

    On base interval ``i`` (``t[k + i] <= u < t[k + i + 1]``) with midpoint ``m_i`` and
    half-width ``r_i``, ``P(u) = sum_q A[i, q] z^q`` with ``z = (u - m_i) / r_i`` in
    ``[-1, 1]`` and ``A[i] = M[i] @ c[i : i + k + 1]`` (the ``k + 1`` B-spline
    coefficients that act on the interval; ``M[i, q, j]`` is the Taylor coefficient
    ``B_{i+j}^{(q)}(m_i) r_i^q / q!``). The calculated parameters ``u_j`` lie on
    intervals ``calc_interval[j]`` at ``z = calc_z[j]``.
    """

    left: np.ndarray  # (n_int,) left breakpoints (base period)
    mid: np.ndarray  # (n_int,)
    half: np.ndarray  # (n_int,)
    matrix: np.ndarray  # (n_int, k + 1, k + 1)
    matrix_t: np.ndarray  # (n_int, k + 1, k + 1), C-contiguous transpose for the kernels
    calc_interval: np.ndarray  # (N,) int64
    calc_z: np.ndarray  # (N,)

    @classmethod
    def build(cls, t: np.ndarray, k: int, calc_params: np.ndarray) -> _PowerForm:
        n_coef = t.size - k - 1
        n_int = n_coef - k
        left, right = t[k:n_coef], t[k + 1 : n_coef + 1]
        mid, half = 0.5 * (left + right), 0.5 * (right - left)
        unit = BSpline(t, np.eye(n_coef), k)
        cols = np.arange(n_int)[:, None] + np.arange(k + 1)  # coefficients acting on interval i
        rows = np.arange(n_int)[:, None]
        m = np.empty((n_int, k + 1, k + 1))
        for q in range(k + 1):  # Taylor coefficients f^(q)(m_i) r_i^q / q! of each basis function
            m[:, q, :] = unit(mid, nu=q)[rows, cols] * (half[:, None] ** q / math.factorial(q))
        g = np.clip(np.searchsorted(left, calc_params, side="right") - 1, 0, n_int - 1)
        z = (calc_params - mid[g]) / half[g]
        mt = np.ascontiguousarray(m.transpose(0, 2, 1))
        arrays = (left, mid, half, m, mt, g.astype(np.int64), z)
        for a in arrays:
            a.setflags(write=False)
        return cls(*arrays)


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
        xg, wg = np.polynomial.legendre.leggauss(max(self.degree + 1, 12))
        return _readonly(xg), _readonly(wg)

    @cached_property
    def power_form(self) -> _PowerForm:
        """The local power form of this parametrisation (:class:`_PowerForm`)."""
        return _PowerForm.build(self.knots, self.degree, self.calc_params)

    @cached_property
    def inverse_t(self) -> np.ndarray:
        """Transpose of :attr:`inverse` (C-contiguous, for the refit kernel)."""
        return _readonly(self.inverse.T)

    def __getstate__(self) -> dict:
        # memory addresses are meaningless in another process or copy: not pickled
        return {k: v for k, v in self.__dict__.items() if k not in ("_addresses", "_single")}

    @cached_property
    def _addresses(self) -> tuple[int, int, int, int, int]:
        """Addresses of the refit kernel's arrays (:func:`_refit_ring`; they live as long
        as this object)."""
        pf = self.power_form
        arrays = (self.params, self.inverse_t, pf.matrix_t, pf.calc_interval, pf.calc_z)
        for a, dtype in zip(arrays, (float, float, float, np.int64, float), strict=True):
            assert a.flags.c_contiguous and a.dtype == dtype  # (what the kernel reads)
        return tuple(a.ctypes.data for a in arrays)

    @cached_property
    def _dims(self) -> tuple[int, int, int, int, int]:
        """``(n, n_coef, n_int, k + 1, N)``: the sizes of :attr:`_addresses`' arrays."""
        pf = self.power_form
        n_int = pf.left.size
        return (self.params.size, self.n_coef, n_int, self.degree + 1, self.calc_params.size)

    @cached_property
    def _single(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(off, ptr, dims, order)`` of a :func:`_refit_batch` call on one ring."""
        n, n_coef, n_int, kp1, n_calc = self._dims
        off = np.array([[0, 0, 0, 0], [n, n_coef, n_int * kp1, n_calc]], dtype=np.int64)
        ptr = np.array([self._addresses], dtype=np.int64)
        dims = np.array([self._dims], dtype=np.int64)
        return off, ptr, dims, np.zeros(1, dtype=np.int64)

    def refit(self, p: np.ndarray, max_drift: float) -> tuple | None:
        """A refit keeping the parametrisation: coefficients, power form, calculated samples,
        their bounding box and simplicity code (:func:`_refit_kernel`, through
        :func:`_refit_batch` on one ring: one compiled specialisation for both paths).

        ``None`` when it cannot be kept: the ring ``p`` is clockwise (or degenerate) or its
        chord-length parameters drift by more than ``max_drift`` from :attr:`params`.
        """
        if p.shape[0] != self.params.size:
            return None
        _, n_coef, n_int, kp1, n_calc = self._dims
        off, ptr, dims, order = self._single
        coef = np.empty((n_coef, 2))
        power = np.empty((n_int * kp1, 2))
        calc = np.empty((n_calc, 2))
        box = np.empty((1, 4))
        code = np.empty(1, dtype=np.int64)
        _refit_batch(
            np.ascontiguousarray(p, dtype=float),
            off,
            float(max_drift),
            ptr,
            dims,
            coef,
            power,
            calc,
            box,
            code,
            order,
        )
        if code[0] == -2:
            return None
        return coef, power.reshape(n_int, kp1, 2), calc, box[0], int(code[0])

    def _wrap(self, cb: np.ndarray) -> np.ndarray:
        return np.concatenate((cb, cb[: self.n_coef - cb.shape[0]]))

    def coefficients(self, p: np.ndarray) -> np.ndarray:
        """Coefficients reusing the cached inverse (refits)."""
        return self._wrap(self.inverse @ p)

    def solve(self, p: np.ndarray) -> np.ndarray:
        """Coefficients by one dense solve (first fits)."""
        return self._wrap(np.linalg.solve(self.collocation, p))


class _RefitPack:
    """The parametrisations of many rings packed for :func:`_refit_batch` (built once).

    ``bases`` is the tuple of :class:`_Basis` objects (one per ring); ``ptr (m, 5)`` and
    ``dims (m, 5)`` give the addresses and sizes of their arrays
    (:attr:`_Basis._addresses`; the pack holds the bases, which keep the arrays alive:
    the kernel reads them in place, nothing is copied) and ``off (m + 1, 4)`` the row
    offsets of the rings' samples, coefficients, flattened power tables and calculated
    samples in the concatenated arrays. Everything depends only on the
    parametrisations, so a caller refitting the same perimeters step after step
    (:class:`~perimctl.PerimeterSet`) keeps the pack while ``bases`` is unchanged.

    Rings whose parametrisations are equal (distinct objects with the same degree,
    knot parameters and arrays, e.g. translated copies of one sampled shape) share one
    set of arrays, and ``order`` refits them one after the other: the second reads the
    ``(n_int, k + 1, k + 1)`` matrices from cache instead of memory. Equal arrays give
    the same arithmetic, so the results do not change.
    """

    __slots__ = ("_pool", "bases", "dims", "off", "order", "ptr", "rows", "shapes", "shared")

    def __init__(self, bases: tuple[_Basis, ...]) -> None:
        self.bases = bases
        canon: dict[tuple, list[int]] = {}  # key -> indices of the distinct bases with it
        first: list[int] = []  # per ring: index of the first ring with an equal basis
        for r, b in enumerate(bases):
            key = (b.degree, b.calc_params.size, b.params.tobytes())
            for j in canon.setdefault(key, []):
                if bases[j] is b or _same_arrays(bases[j], b):
                    first.append(j)
                    break
            else:
                canon[key].append(r)
                first.append(r)
        shared = [bases[j] for j in first]
        self.ptr = np.array([b._addresses for b in shared], dtype=np.int64).reshape(-1, 5)
        self.dims = np.array([b._dims for b in shared], dtype=np.int64).reshape(-1, 5)
        self.shared = shared  # (keeps the arrays at those addresses alive)
        sizes = self.dims[:, :4].copy()
        sizes[:, 2] *= self.dims[:, 3]  # rows of the flattened power table: n_int (k + 1)
        sizes[:, 3] = self.dims[:, 4]
        self.off = np.zeros((len(bases) + 1, 4), dtype=np.int64)
        np.cumsum(sizes, axis=0, out=self.off[1:])
        self.rows = self.off.tolist()
        self.order = np.argsort(np.array(first, dtype=np.int64), kind="stable")
        #: per ring: (n_int, k + 1) of its power table
        self.shapes = [(int(d[2]), int(d[3])) for d in self.dims]
        self._pool: list[tuple[np.ndarray, ...]] = []

    def __reduce__(self):
        # rebuilt from the bases (fresh addresses) when pickled or deep-copied
        return (_RefitPack, (self.bases,))

    def outputs(self, *, keep: int = 3) -> tuple[np.ndarray, ...]:
        """Writable ``(coef_all, power_all, calc_all)`` for one :func:`_refit_batch` call.

        A set from an earlier call is reused when nothing but the pool refers to its
        arrays any more (every view of a refitted perimeter holds a reference to its
        array, so no live perimeter can see the overwrite); else a new set is allocated
        and pooled (the last ``keep``). Reusing warm memory instead of fresh pages saves
        the page faults of several MB per update.
        """
        for bufs in self._pool:
            if all(sys.getrefcount(a) <= 3 for a in bufs):  # pool's tuple, bufs, argument
                for a in bufs:
                    a.setflags(write=True)
                return bufs
        m = len(self.bases)
        bufs = tuple(np.empty((self.off[m, c], 2)) for c in (1, 2, 3))
        self._pool.append(bufs)
        if len(self._pool) > keep:
            del self._pool[0]
        return bufs


def _same_arrays(a: _Basis, b: _Basis) -> bool:
    """Whether two parametrisations have equal arrays (the refit kernel's inputs)."""
    pa, pb = a.power_form, b.power_form
    return (
        a.degree == b.degree
        and np.array_equal(a.params, b.params)
        and np.array_equal(a.calc_params, b.calc_params)
        and np.array_equal(a.inverse_t, b.inverse_t)
        and np.array_equal(pa.matrix_t, pb.matrix_t)
        and np.array_equal(pa.calc_interval, pb.calc_interval)
        and np.array_equal(pa.calc_z, pb.calc_z)
    )


def _refit_many(
    pers: Sequence[Perimeter],
    rings: Sequence[np.ndarray],
    pack: _RefitPack | None,
    *,
    max_param_drift: float = 0.05,
    parallel_from: int = 32,
) -> tuple[list[Perimeter], _RefitPack]:
    """``[per._refit_valid(p) for per, p in zip(pers, rings)]`` with one compiled call.

    For :class:`~perimctl.PerimeterSet` (the same preconditions as
    :meth:`Perimeter._refit_valid`: every ring is valid, finite and has its perimeter's
    sample count). The rings whose parametrisation can be kept are refitted together by
    :func:`_refit_batch` (bit-identical to one :func:`_refit_kernel` call each); the others
    fall back to :meth:`Perimeter.refit`, as :meth:`Perimeter._refit_valid` does. ``pack``
    is the previous call's :class:`_RefitPack`, reused when the perimeters'
    parametrisations are the same; the one used is returned. From ``parallel_from``
    rings on, :func:`_refit_batch_parallel` shares them out among numba's threads (same
    results; at 192 perimeters on 2 idle cores the step takes ~25 % less, with the other
    core busy ~10 % more; below, thread start-up costs more than it saves).
    """
    if not pers:
        return [], pack
    bases = tuple(per._basis for per in pers)
    if pack is None or pack.bases != bases:
        pack = _RefitPack(bases)
    off = pack.off
    m = len(bases)
    p_all = np.concatenate(rings)
    coef_all, power_all, calc_all = pack.outputs()
    box_all = np.empty((m, 4))
    codes = np.empty(m, dtype=np.int64)
    kernel = _refit_batch_parallel if m >= parallel_from else _refit_batch
    kernel(
        p_all,
        off,
        float(max_param_drift),
        pack.ptr,
        pack.dims,
        coef_all,
        power_all,
        calc_all,
        box_all,
        codes,
        pack.order,
    )
    for a in (coef_all, power_all, calc_all):
        a.setflags(write=False)
    boxes = box_all.tolist()
    rows = pack.rows
    out = []
    new_perimeter = object.__new__
    for r, (per, p, code) in enumerate(zip(pers, rings, codes.tolist(), strict=True)):
        if code == -2:
            out.append(per.refit(p, max_param_drift=max_param_drift))
            continue
        b = bases[r]
        o0, o1 = rows[r], rows[r + 1]
        new = new_perimeter(Perimeter)
        new._init(p, b, per._name, coef_all[o0[1] : o1[1]], refitted=True)
        d = new.__dict__
        n_int, kp1 = pack.shapes[r]
        d["_power_table"] = power_all[o0[2] : o1[2]].reshape(n_int, kp1, 2)
        d["calculated_samples"] = calc_all[o0[3] : o1[3]]
        d["_bounds"] = tuple(boxes[r])
        if code >= 0:  # else undecided: GEOS decides when is_simple is asked
            d["is_simple"] = bool(code)
        out.append(new)
    return out, pack


def _first_fit(p: np.ndarray, degree: int, n_calculated: int) -> tuple[np.ndarray, _Basis]:
    params = _chord_params(p)
    basis = _Basis(
        params=_readonly(params),
        knots=_readonly(periodic_knots(params, degree)),
        degree=degree,
        calc_params=_readonly(np.arange(n_calculated) / n_calculated),
    )
    return basis.solve(p), basis


class Perimeter:
    """A closed periodic B-spline interpolating a ring of knot samples (Sec. 3.1.3).

    Immutable after construction. See the module docstring for the
    orientation (counter-clockwise), parametrisation (chord length, period 1)
    and calculated-sample (uniform in ``u``) conventions.

    Parameters
    ----------
    samples : array_like, shape (n, 2)
        Ordered unique samples of the boundary, either orientation, not closed.
    name : str, optional
        Identifier used in messages and by :class:`~perimctl.PerimeterSet`.
    degree : int, optional
        Spline degree ``k`` (the thesis's order is ``k + 1``); ``1 <= k``. The
        thesis uses 20. The curve is ``C^(k-1)`` everywhere, seam included, so
        ``C^2`` needs ``k >= 3`` (erratum PER-C2).
    n_calculated : int, optional
        Number of calculated samples (thesis: 1000), uniform in ``u``.

    Raises
    ------
    PerimeterError
        Too few samples, NaN/inf, repeated samples, self-intersecting samples,
        or bad ``degree``/``n_calculated``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> sq = [[0, 0], [0, 2], [2, 2], [2, 0]]          # clockwise input
    >>> per = pc.Perimeter(sq, name="S", degree=1, n_calculated=8)
    >>> per.samples.tolist()                          # stored counter-clockwise
    [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    >>> per.area, per.length, per.polyline_length
    (4.0, 8.0, 8.0)
    >>> per.evaluate(0.125)
    array([1., 0.])
    """

    __slots__ = ("__dict__", "_basis", "_coef", "_name", "_refitted", "_samples", "_spline")

    def __init__(
        self,
        samples: ArrayLike,
        *,
        name: str = "P",
        degree: int = 20,
        n_calculated: int = 1000,
    ) -> None:
        if not isinstance(name, str) or not name:
            raise InputError("perimeter name", f"must be a non-empty string, got {name!r}")
        if isinstance(degree, bool) or not isinstance(degree, int | np.integer) or degree < 1:
            raise PerimeterError(name, f"degree must be an integer >= 1, got {degree!r}")
        if (
            isinstance(n_calculated, bool)
            or not isinstance(n_calculated, int | np.integer)
            or n_calculated < 3
        ):
            raise PerimeterError(
                name, f"n_calculated must be an integer >= 3, got {n_calculated!r}"
            )
        p = validate_samples(samples, name=name, degree=int(degree))
        coef, basis = _first_fit(p, int(degree), int(n_calculated))
        self._init(p, basis, name, coef, refitted=False)

    def _init(
        self, p: np.ndarray, basis: _Basis, name: str, coef: np.ndarray, *, refitted: bool
    ) -> None:
        self._name = name
        self._samples = _readonly(p)
        self._basis = basis
        self._coef = _readonly(coef)
        self._refitted = refitted
        # knots and coefficients are valid by construction: skip BSpline's checks
        self._spline = BSpline.construct_fast(
            basis.knots, self._coef, basis.degree, extrapolate="periodic"
        )

    @classmethod
    def fit(
        cls,
        samples: ArrayLike,
        *,
        name: str = "P",
        degree: int = 20,
        n_calculated: int = 1000,
    ) -> Perimeter:
        """Fit a perimeter to knot samples (same as the constructor).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.Perimeter.fit(pc.circle(n=30), name="C", degree=3).name
        'C'
        """
        return cls(samples, name=name, degree=degree, n_calculated=n_calculated)

    # ------------------------------------------------------------------ basics
    @property
    def name(self) -> str:
        """Identifier of the perimeter."""
        return self._name

    @property
    def samples(self) -> np.ndarray:
        """Knot samples, shape (n, 2), counter-clockwise, read-only."""
        return self._samples

    @property
    def degree(self) -> int:
        """Spline degree k (thesis order n = k + 1)."""
        return self._basis.degree

    @property
    def n_calculated(self) -> int:
        """Number of calculated samples."""
        return self._basis.calc_params.size

    @property
    def knot_params(self) -> np.ndarray:
        """Parameter of each knot sample, shape (n,), chord length, in [0, 1)."""
        return self._basis.params

    @property
    def spline(self) -> BSpline:
        """The underlying :class:`scipy.interpolate.BSpline` (period 1, values in R^2)."""
        return self._spline

    @cached_property
    def calculated_params(self) -> np.ndarray:
        """Parameters of the calculated samples, ``j / n_calculated``."""
        return self._basis.calc_params

    @cached_property
    def calculated_samples(self) -> np.ndarray:
        """Calculated samples on the curve, shape (n_calculated, 2), read-only."""
        if self._refitted:  # the power form of the fixed parametrisation (as the refit)
            pf = self._basis.power_form
            calc = np.empty((pf.calc_z.size, 2))
            _horner_calc(self._power_table, pf.calc_interval, pf.calc_z, calc)
            return _readonly(calc)
        return _readonly(self._spline(self._basis.calc_params))

    @cached_property
    def _power_table(self) -> np.ndarray:
        """Power form ``A (n_int, k + 1, 2)`` of the curve on every knot interval.

        See :class:`_PowerForm`; a refit computes it with the coefficients, a first
        fit when it is first asked for (by :class:`~perimctl.perimeter.fasteval.SplineTables`).
        """
        pf = self._basis.power_form
        a = np.empty((pf.left.size, self.degree + 1, 2))
        _power_kernel(pf.matrix_t, self._coef, a)
        return _readonly(a)

    def __repr__(self) -> str:
        return (
            f"Perimeter(name={self._name!r}, n_samples={len(self._samples)}, "
            f"degree={self.degree}, n_calculated={self.n_calculated})"
        )

    def with_name(self, name: str) -> Perimeter:
        """The same curve under another name (shares all arrays).

        Examples
        --------
        >>> import perimctl as pc
        >>> pc.Perimeter(pc.circle(n=25)).with_name("Q").name
        'Q'
        """
        if not isinstance(name, str) or not name:
            raise InputError("perimeter name", f"must be a non-empty string, got {name!r}")
        new = object.__new__(Perimeter)
        new._init(self._samples, self._basis, name, self._coef, refitted=self._refitted)
        for key in ("_power_table", "calculated_samples", "is_simple", "_bounds"):
            if key in self.__dict__:  # the same curve: share what is already computed
                new.__dict__[key] = self.__dict__[key]
        return new

    # ------------------------------------------------------------- evaluation
    def evaluate(self, u: ArrayLike, der: int = 0) -> np.ndarray:
        """Curve point or derivative ``d^der r / du^der`` at parameters ``u``.

        Parameters
        ----------
        u : array_like
            Parameters of any shape; wrapped modulo 1.
        der : {0, 1, 2}
            Derivative order (the feed-forward of Eq. 3.23-3.24 needs 1 and 2).

        Returns
        -------
        ndarray, shape ``u.shape + (2,)``

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=7)
        >>> bool(np.allclose(per.evaluate(per.knot_params), per.samples, atol=1e-12))
        True
        """
        if der not in (0, 1, 2):
            raise InputError("der", f"must be 0, 1 or 2, got {der!r}")
        u = np.mod(np.asarray(u, dtype=float), 1.0)
        return self._spline(u, nu=der)

    def tangent(self, u: ArrayLike) -> np.ndarray:
        """Unit tangent (direction of increasing ``u``, counter-clockwise), ``u.shape + (2,)``."""
        d = self.evaluate(u, 1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def curvature(self, u: ArrayLike) -> np.ndarray:
        """Signed curvature ``(x'y'' - y'x'') / |r'|^3``; positive when turning left.

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=80, radius=2.0), degree=5)
        >>> bool(np.allclose(per.curvature([0.1, 0.6]), 0.5, rtol=1e-6))
        True
        """
        d1 = self.evaluate(u, 1)
        d2 = self.evaluate(u, 2)
        cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        return cross / np.linalg.norm(d1, axis=-1) ** 3

    # --------------------------------------------------- quadrature machinery
    @cached_property
    def _quad(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Span breakpoints, Gauss nodes/weights on [-1, 1], cumulative length.

        The spans are the knot intervals of the period ``[0, 1)`` (the intervals of the
        power form, :class:`_PowerForm`); each span's length is the Gauss-Legendre rule
        with ``max(k + 1, 12)`` nodes on ``|P_u|``, evaluated on the power form
        (:func:`_span_lengths`).
        """
        pf = self._basis.power_form
        b = np.append(pf.left, 1.0)
        xg, wg = self._basis.gauss
        span_len = np.empty(pf.left.size)
        _span_lengths(self._power_table, xg, wg, span_len)
        cum = np.concatenate(([0.0], np.cumsum(span_len)))
        return b, xg, wg, cum

    @cached_property
    def length(self) -> float:
        """Arc length of the spline curve (Gauss-Legendre per knot span)."""
        return float(self._quad[3][-1])

    @cached_property
    def polyline_length(self) -> float:
        """Eq. 3.4 over the calculated samples, closing segment included."""
        c = self.calculated_samples
        return float(np.linalg.norm(np.diff(c, axis=0, append=c[:1]), axis=1).sum())

    @cached_property
    def area(self) -> float:
        """Enclosed area of the spline curve, ``1/2 \u222e (x y' - y x') du`` (> 0).

        Gauss-Legendre with ``k + 1`` nodes per span is exact for the degree
        ``2k - 1`` polynomial integrand.
        """
        b, xg, wg, _ = self._quad
        a, h = b[:-1], np.diff(b)
        nodes = a[:, None] + 0.5 * h[:, None] * (xg + 1.0)
        r = self._spline(nodes)
        d = self._spline(nodes, nu=1)
        f = r[..., 0] * d[..., 1] - r[..., 1] * d[..., 0]
        return float(0.25 * np.sum(h * (f @ wg)))

    @cached_property
    def signed_area(self) -> float:
        """Signed area of the curve; positive because samples are stored CCW."""
        return self.area

    def arclength(self, u: ArrayLike) -> np.ndarray:
        """Arc length ``s(u)`` from ``u = 0`` to ``u`` (wrapped), in ``[0, length)``.

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=50), degree=5)
        >>> bool(np.allclose(per.arclength([0.25, 0.5]), [np.pi / 2, np.pi], rtol=1e-5))
        True
        """
        _, xg, wg, cum = self._quad
        u = np.mod(np.asarray(u, dtype=float), 1.0)
        pf = self._basis.power_form
        flat = np.ascontiguousarray(u).reshape(-1)
        s = np.empty(flat.size)
        _partial_lengths(self._power_table, pf.left, pf.mid, pf.half, cum, xg, wg, flat, s)
        s = s.reshape(u.shape)
        return np.where(s >= self.length, s - self.length, s)

    def param_at_arclength(self, s: ArrayLike, *, iterations: int = 6) -> np.ndarray:
        """Inverse of :meth:`arclength`: the ``u`` with ``s(u) = s mod length``.

        Newton iterations from a piecewise-linear initial guess.

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.ellipse(n=40, a=2.0, b=1.0), degree=5)
        >>> u = np.array([0.1, 0.45, 0.9])
        >>> bool(np.allclose(per.param_at_arclength(per.arclength(u)), u, atol=1e-10))
        True
        """
        b, _, _, cum = self._quad
        L = self.length
        s = np.mod(np.asarray(s, dtype=float), L)
        u = np.interp(s, cum, b)
        for _ in range(iterations):
            si = self.arclength(u)
            # unwrap s(u) near the seam so the residual is continuous
            si = np.where(si - s > 0.5 * L, si - L, si)
            si = np.where(s - si > 0.5 * L, si + L, si)
            speed = np.linalg.norm(self.evaluate(u, 1), axis=-1)
            u = u - (si - s) / speed
        return np.mod(u, 1.0)

    # ------------------------------------------------------------ proximity
    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.calculated_samples)

    def closest_point(
        self,
        points: ArrayLike,
        *,
        near: ArrayLike | None = None,
        window: float = 0.05,
        candidates: int = 4,
        iterations: int = 8,
    ) -> ClosestPoint:
        """Closest points on the curve to many query points (vectorised).

        Coarse search on the calculated samples (the ``candidates`` nearest,
        or, with ``near``, the nearest within ``+-window`` in ``u`` of the
        guess), then safeguarded Newton steps on ``(r(u) - p) . r'(u) = 0``.

        Parameters
        ----------
        points : array_like, shape (..., 2)
        near : array_like, shape (...), optional
            Parameter guesses; the search stays local to them, so a reference
            followed across refits moves continuously.
        window : float
            Half-width in ``u`` of the local search with ``near``.
        candidates : int
            Number of global start points per query (without ``near``).
        iterations : int
            Newton iterations.

        Returns
        -------
        ClosestPoint

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=60), degree=5)
        >>> cp = per.closest_point([[2.0, 0.0], [0.0, 0.5]])
        >>> bool(np.allclose(cp.distance, [1.0, 0.5], rtol=1e-9))
        True
        """
        pts = np.asarray(points, dtype=float)
        if pts.shape[-1:] != (2,):
            raise InputError("points", f"must have shape (..., 2), got {pts.shape}")
        if not np.isfinite(pts).all():
            raise InputError("points", "contain NaN or infinite coordinates")
        shape = pts.shape[:-1]
        p = pts.reshape(-1, 2)
        N = self.n_calculated
        calc = self.calculated_samples
        if near is None:
            kq = min(candidates, N)
            _, idx = self._tree.query(p, k=kq)
            idx = np.asarray(idx).reshape(p.shape[0], kq)
        else:
            u0 = np.broadcast_to(np.asarray(near, dtype=float), shape).reshape(-1)
            w = max(1, int(np.ceil(window * N)))
            offs = np.arange(-w, w + 1)
            win = (np.rint(np.mod(u0, 1.0) * N).astype(int)[:, None] + offs) % N
            d2 = np.sum((calc[win] - p[:, None, :]) ** 2, axis=-1)
            idx = win[np.arange(p.shape[0]), np.argmin(d2, axis=1)][:, None]
        u = self.calculated_params[idx]
        q = p[:, None, :]
        h = 1.0 / N
        for _ in range(iterations):
            r = self._spline(np.mod(u, 1.0))
            d1 = self._spline(np.mod(u, 1.0), nu=1)
            d2v = self._spline(np.mod(u, 1.0), nu=2)
            e = r - q
            f = np.sum(e * d1, axis=-1)
            g = np.sum(d1 * d1, axis=-1)
            fp = g + np.sum(e * d2v, axis=-1)
            fp = np.where(fp > 1e-3 * g, fp, g)
            u = u - np.clip(f / fp, -h, h)
        u = np.mod(u, 1.0)
        r = self._spline(u)
        dist = np.linalg.norm(r - q, axis=-1)
        best = np.argmin(dist, axis=1)
        rows = np.arange(p.shape[0])
        return ClosestPoint(
            param=u[rows, best].reshape(shape),
            point=r[rows, best].reshape((*shape, 2)),
            distance=dist[rows, best].reshape(shape),
        )

    @cached_property
    def boundary_speed_factor(self) -> float:
        """Bound of the curve's speed at fixed ``u`` over the fastest knot sample's speed.

        With the parametrisation fixed, ``r(u) = sum_i L_i(u) p_i`` is linear in
        the knot samples, so ``|dr(u)/dt| <= Lambda max_i |dp_i/dt|`` with the
        Lebesgue constant ``Lambda = max_u sum_i |L_i(u)|`` (evaluated at the
        calculated parameters). The speed assumption of Eq. 3.2 holds for the
        curve only up to this factor (erratum PER-EQ3.2): 1 for degree 1,
        (1 + 3 sqrt 3) / 4 = 1.549 for uniform cubic, about 2.66 at degree 20.

        Examples
        --------
        >>> import perimctl as pc
        >>> round(pc.Perimeter(pc.circle(n=100), degree=3).boundary_speed_factor, 6)
        1.549038
        """
        b = self._basis
        n = b.params.size
        lag = b.calc_map @ np.concatenate((b.inverse, b.inverse[: b.n_coef - n]))
        return float(np.abs(lag).sum(axis=1).max())

    @cached_property
    def polygon(self) -> shapely.Polygon:
        """Shapely polygon of the calculated samples."""
        return shapely.Polygon(self.calculated_samples)

    @cached_property
    def is_simple(self) -> bool:
        """Whether the calculated-sample polygon is a valid simple polygon.

        A high-degree interpolant of a simple sample ring can still loop; this
        flag says so instead of silently repairing it. Decided by a compiled test
        where floating point is certain (:func:`_simple_ring_code`), else by GEOS.
        """
        # (a writable copy: the kernel is compiled for the arrays the refit kernel passes)
        code = _simple_ring_code(np.array(self.calculated_samples))
        if code >= 0:
            return bool(code)
        return bool(self.polygon.is_valid)

    @cached_property
    def _bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the calculated samples (= the polygon's bounds)."""
        return _box(np.array(self.calculated_samples))

    @cached_property
    def _chord_error(self) -> float:
        """Upper estimate of the distance between the curve and the polygon."""
        N = self.n_calculated
        mid = self._spline(self.calculated_params + 0.5 / N)
        c = self.calculated_samples
        chord_mid = 0.5 * (c + np.roll(c, -1, axis=0))
        return float(np.linalg.norm(mid - chord_mid, axis=1).max())

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether points lie strictly inside the spline curve, ``bool`` of shape (...).

        Points far from the boundary use the calculated-sample polygon; points
        within the chord error of it are decided exactly by the side of the
        closest curve point (left of the CCW tangent is inside).

        Examples
        --------
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=30), degree=3)
        >>> per.contains([[0.0, 0.0], [0.9999, 0.0], [1.0001, 0.0]]).tolist()
        [True, True, False]
        """
        pts = np.asarray(points, dtype=float)
        if pts.shape[-1:] != (2,):
            raise InputError("points", f"must have shape (..., 2), got {pts.shape}")
        shape = pts.shape[:-1]
        p = pts.reshape(-1, 2)
        inside = shapely.contains_xy(self.polygon, p[:, 0], p[:, 1])
        tol = 4.0 * self._chord_error + 1e-12 * self.length
        ring = self.polygon.exterior
        dist = shapely.distance(ring, shapely.points(p))
        near = dist <= tol
        if near.any():
            cp = self.closest_point(p[near])
            t = self.evaluate(cp.param, 1)
            e = p[near] - cp.point
            cross = t[:, 0] * e[:, 1] - t[:, 1] * e[:, 0]
            inside[near] = cross > 0
        return inside.reshape(shape)

    # ----------------------------------------------------------------- refit
    def _refit_valid(self, p: np.ndarray, *, max_param_drift: float = 0.05) -> Perimeter:
        """:meth:`refit` for samples already known to form a valid ring.

        For :class:`~perimctl.PerimeterSet` after :func:`~perimctl.safe_displacement`
        checked that the moved ring is finite, simple and without samples closer
        than its ``min_distance`` (callers must ensure ``min_distance`` is at
        least the ``1e-12`` relative duplicate tolerance of :func:`validate_samples`).
        Skips re-validating; falls back to :meth:`refit` when the fixed
        parametrisation cannot be kept.
        """
        new = self._refit_fixed(p, max_param_drift)
        if new is not None:
            return new
        return self.refit(p, max_param_drift=max_param_drift)

    def _refit_fixed(self, p: np.ndarray, max_param_drift: float) -> Perimeter | None:
        """The refit with this parametrisation (None if :meth:`_Basis.refit` refuses)."""
        b = self._basis
        out = b.refit(p, max_param_drift)
        if out is None:
            return None
        new = object.__new__(Perimeter)
        new._init(p, b, self._name, out[0], refitted=True)
        d = new.__dict__
        d["_power_table"] = _readonly(out[1])
        d["calculated_samples"] = _readonly(out[2])
        d["_bounds"] = tuple(out[3].tolist())
        if out[4] >= 0:  # else undecided: GEOS decides when is_simple is asked
            d["is_simple"] = bool(out[4])
        return new

    def refit(self, samples: ArrayLike, *, max_param_drift: float = 0.05) -> Perimeter:
        """Fit moved samples, reusing this perimeter's parametrisation when possible.

        Same name, degree and number of calculated samples. With the same
        sample count the knot parameters, the inverse collocation matrix and
        the power-form matrices are reused. A fresh
        chord-length fit is made instead when the sample count changes, the
        orientation flips, or the chord-length parameters of the new samples
        differ from the fixed ones by more than ``max_param_drift``.

        Examples
        --------
        >>> import numpy as np
        >>> import perimctl as pc
        >>> per = pc.Perimeter(pc.circle(n=100), degree=20)
        >>> moved = per.refit(per.samples * 1.01)
        >>> moved.knot_params is per.knot_params
        True
        >>> round(moved.area / per.area, 6)
        1.0201
        """
        name, k = self._name, self.degree
        p = validate_samples(samples, name=name, degree=k)
        flipped = _signed_area(np.asarray(samples, dtype=float)) < 0
        if not flipped:
            new = self._refit_fixed(p, max_param_drift)
            if new is not None:
                return new
        return Perimeter(p, name=name, degree=k, n_calculated=self.n_calculated)

    # ------------------------------------------------------------------ plot
    def plot(self, ax=None, *, samples: bool = True, **kwargs):
        """Plot the curve (and the knot samples); returns the matplotlib Axes.

        Examples
        --------
        >>> import perimctl as pc
        >>> ax = pc.Perimeter(pc.star(n=20), degree=3).plot()
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        c = np.vstack((self.calculated_samples, self.calculated_samples[:1]))
        (line,) = ax.plot(c[:, 0], c[:, 1], label=self._name, **kwargs)
        if samples:
            ax.plot(self._samples[:, 0], self._samples[:, 1], ".", color=line.get_color())
        ax.set_aspect("equal")
        return ax


@dataclass(frozen=True)
class SimpleFit:
    """Result of :func:`fit_simple`.

    Attributes
    ----------
    perimeter : Perimeter
        A fit whose curve is simple (:attr:`Perimeter.is_simple`).
    rounds : int
        Refinement rounds needed (0: the plain fit was simple).
    added : int
        Intermediate samples added (points of the straight sample edges).
    """

    perimeter: Perimeter
    rounds: int
    added: int


def fit_simple(
    samples: ArrayLike,
    *,
    name: str = "P",
    degree: int = 20,
    n_calculated: int = 1000,
    max_rounds: int = 4,
    shrink: float = 0.7,
) -> SimpleFit:
    """Fit a perimeter whose curve does not self-intersect, adding samples if needed.

    A high-degree interpolant (Sec. 3.1.3, degree 20) of a simple sample ring
    can loop where the sample spacing is uneven (erratum PER-DEG20). If the
    plain fit loops, every edge longer than ``shrink**r`` times the longest
    edge gets equally spaced intermediate samples on the straight edge and the
    ring is refitted, for ``r = 1 .. max_rounds``. The repair is reported
    (``rounds``, ``added``), never silent.

    Raises
    ------
    PerimeterError
        The curve still loops after ``max_rounds`` rounds (or bad samples).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> side = np.linspace(0.0, 1.0, 8, endpoint=False)
    >>> ring = np.vstack([np.c_[4 * side, 0 * side], np.c_[4 + 0 * side, side],
    ...                   np.c_[4 - 4 * side, 1 + 0 * side], np.c_[0 * side, 1 - side]])
    >>> pc.Perimeter(ring, degree=20).is_simple
    False
    >>> fit = pc.fit_simple(ring, degree=20)
    >>> fit.perimeter.is_simple, fit.rounds, fit.added
    (True, 1, 16)
    """
    per = Perimeter(samples, name=name, degree=degree, n_calculated=n_calculated)
    if per.is_simple:
        return SimpleFit(per, 0, 0)
    p = per.samples
    nxt = np.roll(p, -1, axis=0)
    edge = np.linalg.norm(nxt - p, axis=1)
    for r in range(1, int(max_rounds) + 1):
        m = np.ceil(edge / (shrink**r * edge.max())).astype(int)
        idx = np.repeat(np.arange(p.shape[0]), m)
        w = (np.arange(idx.size) - np.repeat(np.cumsum(m) - m, m)) / m[idx]
        q = p[idx] + w[:, None] * (nxt[idx] - p[idx])
        per = Perimeter(q, name=name, degree=degree, n_calculated=n_calculated)
        if per.is_simple:
            return SimpleFit(per, r, int(idx.size - p.shape[0]))
    raise PerimeterError(
        name,
        f"the degree-{degree} curve self-intersects even after {max_rounds} rounds of "
        "intermediate samples",
    )
