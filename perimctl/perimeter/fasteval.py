"""Batched evaluation of many perimeters at once: points, derivatives, closest points.

The simulator evaluates, at every step and for every robot, the point and the first and
second ``u``-derivatives of the robot's perimeter (the feed-forward of Eq. 3.23-3.24) and,
for robots in transit, the closest point of the curve (Sec. 3.1.3.1). Calling
:class:`scipy.interpolate.BSpline` three times per perimeter costs 6-15 us per call
(degree-20 de Boor, O(k^2) per point, plus call overhead), and the loop over perimeters
dominates large teams (192 perimeters: ~600 scipy calls per step for the frames alone).
This module converts each spline, once per refit, to its local polynomial form on every
knot interval (the B-spline to piecewise-polynomial conversion
of :meth:`scipy.interpolate.PPoly.from_spline`, expanded about the interval midpoints) and
stacks the pieces of all perimeters in one table, so that point, ``P_u`` and ``P_uu`` of
any number of (robot, perimeter) pairs come from one gather and one batched matrix
product.

* :class:`SplineTables` caches what depends only on a parametrisation (the matrix that maps
  B-spline coefficients to the local power coefficients of every interval, keyed by the
  knot vector, which :meth:`Perimeter.refit` shares) and the power coefficients of each
  perimeter (keyed by the perimeter object). Make one per simulation run; it holds
  references to the perimeters it has seen until :meth:`SplineTables.prune`.
* :class:`PerimeterBatch` is the stacked table of a list of perimeters, with
  :meth:`~PerimeterBatch.frames` (point, ``P_u``, ``P_uu``) and
  :meth:`~PerimeterBatch.closest_point` (the algorithm of :meth:`Perimeter.closest_point`:
  nearest calculated samples, then safeguarded Newton steps, vectorised over all
  perimeters).

The results equal the scipy evaluation to rounding (about 1e-13 relative at degree 20,
``tests/test_fasteval.py``).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> from perimctl.perimeter.fasteval import SplineTables
>>> a = pc.Perimeter(pc.circle(n=40), name="A", degree=5)
>>> b = pc.Perimeter(pc.ellipse(a=2.0, b=1.0, n=40), name="B", degree=5)
>>> batch = SplineTables().batch([a, b])
>>> p, d1, d2 = batch.frames(np.array([0, 1]), np.array([0.25, 0.5]))
>>> np.allclose(p, [a.evaluate(0.25), b.evaluate(0.5)], atol=1e-12)
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .spline import Perimeter

__all__ = ["PerimeterBatch", "SplineTables"]


@dataclass(frozen=True, eq=False)
class _Pieces:
    """Local power form of one parametrisation (knots ``t``, degree ``k``).

    On base interval ``i`` (``t[k + i] <= u < t[k + i + 1]``) with midpoint ``m_i`` and
    half-width ``r_i``, ``P(u) = sum_q A[i, q] z^q`` with ``z = (u - m_i) / r_i`` in
    ``[-1, 1]`` and ``A[i] = M[i] @ c[i : i + k + 1]`` (the ``k + 1`` B-spline coefficients
    that act on the interval).
    """

    knots: NDArray  # kept alive: the cache key is its id
    degree: int
    left: NDArray  # (n_int,) left breakpoints (base period)
    mid: NDArray  # (n_int,)
    half: NDArray  # (n_int,)
    matrix: NDArray  # (n_int, k + 1, k + 1)
    matrix_t: NDArray  # (n_int, k + 1, k + 1), C-contiguous transpose for the kernel
    t0: float  # start of the base period, t[k]
    period: float  # t[k + n_int] - t[k]

    @classmethod
    def of(cls, per: Perimeter) -> _Pieces:
        """The pieces of ``per``'s parametrisation (built once per knot vector, shared)."""
        pf = per._basis.power_form
        t, k = per.spline.t, per.degree
        t0 = float(t[k])
        period = float(t[k + pf.left.size]) - t0
        return cls(t, k, pf.left, pf.mid, pf.half, pf.matrix, pf.matrix_t, t0, period)


class SplineTables:
    """Cache of the local polynomial forms of perimeters (one per simulation run).

    Parameters
    ----------
    convert : bool
        True (default): convert the curves to the stacked polynomial table. The matrix that
        maps B-spline coefficients to local power coefficients is built once per knot vector
        (about 2.5 ms for 60 samples at degree 20); every refit that keeps the
        parametrisation then costs one small matrix product (~0.1 ms). False: no conversion;
        batches evaluate each perimeter's scipy spline directly (three calls per perimeter
        and evaluation), which is cheaper for curves evaluated only a few times, e.g. in a
        single :func:`perimctl.navigation_step` call.

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.perimeter.fasteval import SplineTables
    >>> tables = SplineTables()
    >>> per = pc.Perimeter(pc.circle(n=30), degree=3)
    >>> moved = per.refit(per.samples * 1.1)
    >>> batch = tables.batch([per, moved, None])
    >>> batch.slot.tolist(), tables.n_parametrisations     # refits share the parametrisation
    ([0, 1, -1], 1)
    """

    def __init__(self, *, convert: bool = True) -> None:
        self._convert = bool(convert)
        self._pieces: dict[int, _Pieces] = {}
        self._coef: dict[int, tuple[Perimeter, NDArray]] = {}
        self._derivs: dict[int, NDArray] = {}

    def copy(self) -> SplineTables:
        """A new cache that starts with this one's entries (they are never modified)."""
        new = SplineTables(convert=self._convert)
        new._pieces = dict(self._pieces)
        new._coef = dict(self._coef)
        new._derivs = dict(self._derivs)
        return new

    @property
    def n_parametrisations(self) -> int:
        """Number of cached parametrisations (knot vectors)."""
        return len(self._pieces)

    def _pieces_of(self, per: Perimeter) -> _Pieces:
        t = per.spline.t
        pc = self._pieces.get(id(t))
        if pc is None or pc.knots is not t:
            pc = self._pieces[id(t)] = _Pieces.of(per)
        return pc

    def _power_of(self, per: Perimeter, pieces: _Pieces) -> NDArray:
        """(n_int, k + 1, 2) coefficients ``A`` of ``P`` in powers of ``z`` (cached)."""
        hit = self._coef.get(id(per))
        if hit is not None and hit[0] is per:
            return hit[1]
        a = per._power_table  # A[i] = M[i] @ c[i : i + k + 1] (a refit made it already)
        self._coef[id(per)] = (per, a)
        return a

    def _deriv_of(self, kp1: int) -> NDArray:
        """Powers ``z^0 .. z^k`` -> ``[z^m, m z^(m-1), m (m-1) z^(m-2)]``, one matmul (cached)."""
        deriv = self._derivs.get(kp1)
        if deriv is None:
            m = np.arange(kp1)
            deriv = np.zeros((kp1, 3 * kp1))
            deriv[m, m] = 1.0
            deriv[m[1:] - 1, kp1 + m[1:]] = m[1:]
            deriv[m[2:] - 2, 2 * kp1 + m[2:]] = m[2:] * (m[2:] - 1)
            deriv.setflags(write=False)
            self._derivs[kp1] = deriv
        return deriv

    def prune(self, keep: Sequence[Perimeter]) -> None:
        """Forget every perimeter (and parametrisation) not in ``keep``."""
        ids = {id(p) for p in keep if p is not None}
        self._coef = {i: v for i, v in self._coef.items() if i in ids}
        knots = {id(p.spline.t) for p in keep if p is not None}
        self._pieces = {i: v for i, v in self._pieces.items() if i in knots}

    def batch(self, perimeters: Sequence[Perimeter | None]) -> PerimeterBatch:
        """Stack the given perimeters (None entries get slot -1).

        Parameters
        ----------
        perimeters : sequence of Perimeter or None
            E.g. each robot's assigned perimeter; repeated objects share one slot.

        Returns
        -------
        PerimeterBatch
        """
        slot = np.full(len(perimeters), -1, dtype=np.intp)
        distinct: dict[int, int] = {}
        objs: list[Perimeter] = []
        for r, per in enumerate(perimeters):
            if per is None:
                continue
            s = distinct.get(id(per))
            if s is None:
                if not isinstance(per, Perimeter):
                    raise InputError(
                        f"perimeters[{r}]", f"must be a Perimeter or None, got {type(per)}"
                    )
                s = distinct[id(per)] = len(objs)
                objs.append(per)
            slot[r] = s
        return PerimeterBatch(self, tuple(objs), slot)


class PerimeterBatch:
    """Several perimeters stacked for vectorised evaluation (see :class:`SplineTables`).

    Attributes
    ----------
    perimeters : tuple of Perimeter
        The distinct perimeters, in slot order.
    slot : ndarray of int, shape (len(input),)
        Slot of every entry of the list the batch was made from (-1 for None).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> from perimctl.perimeter.fasteval import SplineTables
    >>> per = pc.Perimeter(pc.circle(n=60, radius=2.0), degree=20)
    >>> batch = SplineTables().batch([per])
    >>> u, dist = batch.closest_point(np.array([0]), np.array([[3.0, 0.0]]))
    >>> float(u[0]) + 0.0, round(float(dist[0]), 9)
    (0.0, 1.0)
    """

    def __init__(
        self, tables: SplineTables, perimeters: tuple[Perimeter, ...], slot: NDArray
    ) -> None:
        self.perimeters = perimeters
        self.slot = slot
        self._tables = tables
        self._calc: NDArray | None = None
        self._direct = not tables._convert
        if self._direct or not perimeters:
            return
        pieces = [tables._pieces_of(p) for p in perimeters]
        kmax = max(pc.degree for pc in pieces)
        parts = [tables._power_of(p, pc) for p, pc in zip(perimeters, pieces, strict=True)]
        if any(pc.degree < kmax for pc in pieces):  # mixed degrees: pad with zero powers
            parts = [np.pad(t, ((0, 0), (0, kmax + 1 - t.shape[1]), (0, 0))) for t in parts]
        a = np.concatenate(parts)  # (T, k + 1, 2) for all intervals of all slots
        n_int = [pc.left.size for pc in pieces]
        # search key: slot s occupies [2 s, 2 s + 1) (period 1 plus a gap of 1)
        self._key = np.concatenate([pc.left for pc in pieces])
        self._key += np.repeat(2.0 * np.arange(len(pieces)), n_int)
        self._mid = np.concatenate([pc.mid for pc in pieces])
        self._inv_half = 1.0 / np.concatenate([pc.half for pc in pieces])
        self._power = a
        self._deriv = tables._deriv_of(kmax + 1)
        self._t0 = np.array([pc.t0 for pc in pieces])
        self._period = np.array([pc.period for pc in pieces])
        self._unit = all(pc.t0 == 0.0 and pc.period == 1.0 for pc in pieces)
        self._kp1 = kmax + 1

    def frames(self, slot: ArrayLike, u: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """Point, first and second ``u``-derivatives at parameters ``u`` (any real ``u``).

        Parameters
        ----------
        slot : array_like of int, shape (P,)
            Slot of each query (``>= 0``).
        u : array_like, shape (P,) or (P, C)
            Parameters (periodic: wrapped like the spline's periodic extrapolation).

        Returns
        -------
        p, d1, d2 : ndarray, shape ``u.shape + (2,)``
            Equal to ``spline(u)``, ``spline(u, 1)``, ``spline(u, 2)`` to rounding.
        """
        s = np.asarray(slot, dtype=np.intp)
        u = np.asarray(u, dtype=float)
        if u.ndim == 2:
            s = np.broadcast_to(s[:, None], u.shape)
        shape = u.shape
        s, u = s.reshape(-1), u.reshape(-1)
        if self._direct:
            return self._frames_direct(s, u, shape)
        if self._unit:  # the perimeters' knot vectors have period [0, 1)
            u = np.mod(u, 1.0)
        else:
            t0 = self._t0[s]
            u = t0 + np.mod(u - t0, self._period[s])
        gi = np.searchsorted(self._key, u + 2.0 * s, side="right") - 1
        ih = self._inv_half[gi]
        z = (u - self._mid[gi]) * ih
        w = (np.vander(z, self._kp1, increasing=True) @ self._deriv).reshape(z.size, 3, -1)
        out = w @ self._power[gi]  # (P, 3, 2): d^j/dz^j of P
        out[:, 1] *= ih[:, None]  # chain rule, dz/du = 1 / r_i
        out[:, 2] *= (ih * ih)[:, None]
        return (
            out[:, 0].reshape((*shape, 2)),
            out[:, 1].reshape((*shape, 2)),
            out[:, 2].reshape((*shape, 2)),
        )

    def _frames_direct(self, s: NDArray, u: NDArray, shape) -> tuple[NDArray, NDArray, NDArray]:
        """:meth:`frames` by the perimeters' own scipy splines (``convert=False``)."""
        out = np.empty((3, u.size, 2))
        for j in np.unique(s).tolist():
            m = s == j
            spl = self.perimeters[j].spline
            for der in range(3):
                out[der, m] = spl(u[m], der)
        return tuple(o.reshape((*shape, 2)) for o in out)

    def _calculated(self) -> tuple[NDArray, NDArray, NDArray]:
        """Calculated samples (S, N, 2) and their blocks: representatives and radii.

        Block ``b`` holds samples ``b m .. b m + m - 1`` (``m ~ sqrt N``); its
        representative is its middle sample and its radius the longest chord path from
        the representative to a block member, so every member is within the radius of it
        (triangle inequality).
        """
        if self._calc is None:
            sizes = {p.n_calculated for p in self.perimeters}
            if len(sizes) != 1:
                raise InputError("perimeters", "must share one number of calculated samples")
            calc = np.stack([p.calculated_samples for p in self.perimeters])
            n = calc.shape[1]
            m = max(1, math.isqrt(n))
            chord = np.hypot(*np.moveaxis(np.diff(calc, axis=1), -1, 0))  # (S, N - 1)
            path = np.concatenate((np.zeros((calc.shape[0], 1)), np.cumsum(chord, axis=1)), 1)
            first = np.arange(0, n, m)
            last = np.minimum(first + m - 1, n - 1)
            rep = (first + last) // 2
            radius = np.maximum(path[:, rep] - path[:, first], path[:, last] - path[:, rep])
            self._calc = (calc, calc[:, rep], radius, m)
        return self._calc

    def _nearest_samples(
        self, s: NDArray, q: NDArray, kq: int, *, brute_max: int = 16_000
    ) -> NDArray:
        """Indices (P, kq) of the ``kq`` nearest calculated samples, nearest first.

        Up to ``brute_max`` query-sample distances are simply all computed. Beyond, exact
        pruning: blocks whose lower bound ``|q - rep| - radius`` exceeds the ``kq``-th
        smallest representative distance cannot hold any of the ``kq`` nearest samples,
        so only the others (typically two or three blocks) are searched.
        """
        calc, rep, radius, m = self._calculated()
        n_calc = calc.shape[1]
        n_blocks = rep.shape[1]
        if q.shape[0] * n_calc > brute_max and kq <= n_blocks:
            dr = np.hypot(rep[s, :, 0] - q[:, 0, None], rep[s, :, 1] - q[:, 1, None])  # (P, B)
            if kq == 1:
                ub = dr.min(axis=1, keepdims=True)
            else:
                ub = np.partition(dr, kq - 1, axis=1)[:, kq - 1 : kq]
            lower = dr - radius[s]
            n_blocks = int((lower <= ub * (1.0 + 1e-12) + 1e-12).sum(axis=1).max())
        if n_blocks * m * 2 < n_calc:  # search the candidate blocks only
            blocks = np.argsort(lower, axis=1, kind="stable")[:, :n_blocks]
            idx = (blocks[:, :, None] * m + np.arange(m)).reshape(q.shape[0], -1)
            past = idx >= n_calc  # the last block may be short
            idx = np.minimum(idx, n_calc - 1)
            pts = calc[s[:, None], idx]
        else:  # few queries (or no pruning possible): all samples
            idx = np.broadcast_to(np.arange(n_calc), (q.shape[0], n_calc))
            past = None
            pts = calc[s]
        d2 = (pts[..., 0] - q[:, 0, None]) ** 2 + (pts[..., 1] - q[:, 1, None]) ** 2
        if past is not None:
            d2[past] = np.inf
        if kq == 1:
            pick = np.argmin(d2, axis=1)[:, None]
        else:
            part = np.argpartition(d2, kq - 1, axis=1)[:, :kq]
            pick = np.take_along_axis(
                part, np.argsort(np.take_along_axis(d2, part, axis=1), axis=1, kind="stable"), 1
            )
        return np.take_along_axis(idx, pick, axis=1)

    def closest_point(
        self,
        slot: ArrayLike,
        points: ArrayLike,
        *,
        candidates: int = 4,
        iterations: int = 8,
        tol: float = 1e-13,
    ) -> tuple[NDArray, NDArray]:
        """Closest curve points, the algorithm of :meth:`Perimeter.closest_point` batched.

        The ``candidates`` nearest calculated samples of the query's perimeter (an exact
        block-pruned search over its calculated samples) start ``iterations`` Newton steps on
        ``(P(u) - q) . P_u(u) = 0``, each limited to one calculated-sample spacing, with
        the same safeguard; the closest result wins. Unlike the method, the iteration stops
        early once every step is below ``tol`` (the remaining steps of the quadratically
        converging iteration would only move ``u`` by rounding).

        Parameters
        ----------
        slot : array_like of int, shape (P,)
        points : array_like, shape (P, 2)
        candidates, iterations : int
            As in :meth:`Perimeter.closest_point` (``iterations`` is the maximum).
        tol : float
            Newton steps (in ``u``) below which the iteration has converged.

        Returns
        -------
        param, distance : ndarray, shape (P,)
            Parameters in ``[0, 1)`` and distances.
        """
        s = np.asarray(slot, dtype=np.intp)
        q = np.asarray(points, dtype=float).reshape(-1, 2)
        n_calc = self._calculated()[0].shape[1]
        idx = self._nearest_samples(s, q, min(candidates, n_calc))
        u = idx / n_calc
        h = 1.0 / n_calc
        qq = q[:, None, :]
        for _ in range(iterations):
            r, d1, d2v = self.frames(s, u)
            e = r - qq
            f = np.einsum("ijk,ijk->ij", e, d1)
            g = np.einsum("ijk,ijk->ij", d1, d1)
            fp = g + np.einsum("ijk,ijk->ij", e, d2v)
            fp = np.where(fp > 1e-3 * g, fp, g)
            step = np.clip(f / fp, -h, h)
            u = u - step
            if not np.any(np.abs(step) > tol):  # converged: further steps change only rounding
                break
        u = np.mod(u, 1.0)
        r = self.frames(s, u)[0]
        dist = np.hypot(r[..., 0] - qq[..., 0], r[..., 1] - qq[..., 1])
        best = np.argmin(dist, axis=1)
        rows = np.arange(q.shape[0])
        return u[rows, best], dist[rows, best]
