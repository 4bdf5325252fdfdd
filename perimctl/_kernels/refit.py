"""Refit kernels: many rings refitted with their fixed parametrisations in one call.

A refit that keeps a perimeter's parametrisation (thesis Sec. 3.1.3.2: the samples move,
the curve is refitted) is a chain of linear maps fixed by the parametrisation: the
B-spline coefficients ``c = wrap(A^-1 p)`` (the inverse of the periodic collocation
matrix of Eq. 3.3), the local power form of every knot interval
(:func:`perimctl._kernels.power._power_kernel`), the calculated samples from it
(:func:`perimctl._kernels.power._horner_calc`), their bounding box and whether their
polygon is simple (:func:`perimctl._kernels.rings._simple_ring_code`).

Records (``typing.NamedTuple``, built in one place: :mod:`perimctl.perimeter.refit`):

* :class:`RefitArena`: the arrays of several parametrisations concatenated into flat
  arrays, with a table of where each one starts and its sizes; the kernels read a
  parametrisation by offset (no memory addresses, nothing borrowed);
* :class:`RefitJob`: the rings of one call, which parametrisation each uses, and where
  each ring's outputs go;
* :class:`RefitOutput`: the output arrays, written by the kernels.

:func:`_refit_rings` is the one loop over the rings (serial);
:func:`_refit_rings_threaded` shares the same rings out among numba's threads, one
:func:`_refit_rings` call on a one-ring range each (the rings write disjoint rows, so the
results are bit-identical; only the schedule differs).

Examples
--------
>>> import perimctl as pc
>>> per = pc.Perimeter(pc.circle(n=30), degree=3, n_calculated=60)
>>> moved = per.refit(per.samples * 2.0)              # one ring through _refit_rings
>>> moved.knot_params is per.knot_params, round(moved.area / per.area, 9)
(True, 4.0)
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from . import njit
from .power import _horner_calc, _power_kernel
from .rings import _box, _simple_ring_code

__all__ = [
    "ARENA_COLUMNS",
    "RefitArena",
    "RefitJob",
    "RefitOutput",
    "_refit_kernel",
    "_refit_ring",
    "_refit_rings",
    "_refit_rings_threaded",
]

#: columns of :attr:`RefitArena.start` and :attr:`RefitArena.dims`
ARENA_COLUMNS = ("params", "inverse_t", "matrix_t", "calc_interval", "calc_z")

#: the code a kernel returns for a ring whose parametrisation cannot be kept
CANNOT_KEEP = -2


class RefitArena(NamedTuple):
    """The arrays of ``U`` parametrisations, concatenated (read-only for the kernels).

    Parametrisation ``a`` has ``n`` knot samples, ``n_coef`` B-spline coefficients,
    ``n_int`` knot intervals, degree ``k`` and ``N`` calculated samples,
    ``dims[a] = (n, n_coef, n_int, k + 1, N)``; its arrays start at ``start[a, c]`` in
    the flat arrays (columns ``c`` in the order of :data:`ARENA_COLUMNS`) and have the
    sizes ``n``, ``n n``, ``n_int (k + 1)^2``, ``N`` and ``N``.
    """

    params: np.ndarray  # (sum n,) knot-sample parameters
    inverse_t: np.ndarray  # (sum n n,) transposed inverse collocation matrices, row-major
    matrix_t: np.ndarray  # (sum n_int (k + 1)^2,) transposed power-form matrices
    calc_interval: np.ndarray  # (sum N,) int64: knot interval of each calculated sample
    calc_z: np.ndarray  # (sum N,) its local coordinate z
    start: np.ndarray  # (U, 5) int64
    dims: np.ndarray  # (U, 5) int64


class RefitJob(NamedTuple):
    """The ``m`` rings of one refit call.

    Ring ``r`` is ``samples[sample_start[r] : sample_start[r + 1]]`` and uses
    parametrisation ``which[r]`` of the arena; its outputs are rows
    ``out_start[r, c] : out_start[r + 1, c]`` of ``coef``, ``power`` (the
    ``(n_int, k + 1, 2)`` table flattened to ``(n_int (k + 1), 2)``) and ``calc``
    (``c = 0, 1, 2``). The rings are visited in the order ``order`` (a permutation:
    rings sharing a parametrisation one after the other, its matrices still in cache).
    """

    samples: np.ndarray  # (sum n, 2)
    sample_start: np.ndarray  # (m + 1,) int64
    which: np.ndarray  # (m,) int64
    out_start: np.ndarray  # (m + 1, 3) int64
    order: np.ndarray  # (m,) int64
    max_drift: float


class RefitOutput(NamedTuple):
    """What the kernels write: ring ``r``'s rows (see :class:`RefitJob`), ``box[r]`` and
    ``codes[r]`` (:func:`_refit_kernel`'s return value; :data:`CANNOT_KEEP`: that ring's
    other outputs are not written)."""

    coef: np.ndarray  # (sum n_coef, 2)
    power: np.ndarray  # (sum n_int (k + 1), 2)
    calc: np.ndarray  # (sum N, 2)
    box: np.ndarray  # (m, 4)
    codes: np.ndarray  # (m,) int64


@njit
def _refit_kernel(
    p, params, max_drift, inverse_t, matrix_t, g, z, coef, power, calc, box
):  # pragma: no cover
    """One refit with a fixed parametrisation, if it may keep it (compiled).

    Returns :data:`CANNOT_KEEP`, and writes nothing, when the signed area of the ring
    ``p`` (n, 2) is not positive or its chord-length parameters differ from ``params`` by
    more than ``max_drift``. Otherwise writes the wrapped coefficients
    ``coef (n_coef, 2) = wrap(inverse @ p)`` (``inverse_t`` is the transposed inverse),
    the power form ``power (n_int, k + 1, 2)`` (:func:`_power_kernel`, ``matrix_t`` the
    transposed power-form matrices), the calculated samples ``calc (N, 2)`` from it
    (:func:`_horner_calc` at intervals ``g`` and local coordinates ``z``) and their
    bounding box ``box (4,)`` (:func:`_box`), and returns the simplicity code of the
    calculated samples (:func:`_simple_ring_code`).
    """
    n = p.shape[0]
    area = p[n - 1, 0] * p[0, 1] - p[n - 1, 1] * p[0, 0]
    for i in range(n - 1):
        area += p[i, 0] * p[i + 1, 1] - p[i, 1] * p[i + 1, 0]
    if not area > 0.0:
        return CANNOT_KEEP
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
            return CANNOT_KEEP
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


@njit
def _refit_ring(r, arena, job, out):  # pragma: no cover
    """Ring ``r`` of ``job``: one :func:`_refit_kernel` call on its slices (compiled).

    A ring whose sample count is not its parametrisation's cannot keep it
    (:data:`CANNOT_KEEP`, nothing written).
    """
    a = job.which[r]
    st = arena.start
    n = arena.dims[a, 0]
    n_int = arena.dims[a, 2]
    kp1 = arena.dims[a, 3]
    s0, s1 = job.sample_start[r], job.sample_start[r + 1]
    if s1 - s0 != n:
        out.codes[r] = CANNOT_KEEP
        return
    o0 = job.out_start[r]
    o1 = job.out_start[r + 1]
    n_calc = arena.dims[a, 4]
    m = n_int * kp1 * kp1
    out.codes[r] = _refit_kernel(
        job.samples[s0:s1],
        arena.params[st[a, 0] : st[a, 0] + n],
        job.max_drift,
        arena.inverse_t[st[a, 1] : st[a, 1] + n * n].reshape((n, n)),
        arena.matrix_t[st[a, 2] : st[a, 2] + m].reshape((n_int, kp1, kp1)),
        arena.calc_interval[st[a, 3] : st[a, 3] + n_calc],
        arena.calc_z[st[a, 4] : st[a, 4] + n_calc],
        out.coef[o0[0] : o1[0]],
        out.power[o0[1] : o1[1]].reshape((n_int, kp1, 2)),
        out.calc[o0[2] : o1[2]],
        out.box[r],
    )


@njit
def _rings(arena, job, out, lo, hi):  # pragma: no cover
    for t in range(lo, hi):
        _refit_ring(job.order[t], arena, job, out)


@njit
def _refit_rings(arena, job, out, lo, hi):  # pragma: no cover
    """Rings ``job.order[lo:hi]`` of ``job`` (:func:`_refit_ring` each): the one loop.

    ``arena``, ``job`` and ``out`` are the flattened records (:func:`perimctl._kernels.flat`).
    The same arithmetic in the same order as one :func:`_refit_kernel` call per ring, so
    the results are bit-identical to refitting the rings one by one.
    """
    _rings(RefitArena(*arena), RefitJob(*job), RefitOutput(*out), lo, hi)


@njit(parallel=True)
def _refit_rings_threaded(arena, job, out):  # pragma: no cover
    """:func:`_refit_rings` of every ring, shared out among numba's threads (``prange``)."""
    a, j, o = RefitArena(*arena), RefitJob(*job), RefitOutput(*out)
    for t in numba.prange(j.order.size):
        _rings(a, j, o, t, t + 1)
