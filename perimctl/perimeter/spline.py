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
  fixed by the parametrisation (:mod:`perimctl.perimeter.basis`): the inverse of
  the collocation matrix gives the coefficients, the local power form of every
  knot interval follows from them, and the calculated samples from it by Horner's
  rule: one compiled kernel per refit (:mod:`perimctl._kernels.refit`).
  :class:`~perimctl.PerimeterSet` refits all its moving perimeters of a step in
  one compiled call (:func:`_refit_many`, :mod:`perimctl.perimeter.refit`;
  bit-identical to one refit each).
* **Simple curves.** :attr:`Perimeter.is_simple` (the calculated-sample polygon
  is valid) is decided by a compiled monotone-chain test with certified
  floating-point predicates (:mod:`perimctl._kernels.rings`); the few rings it
  leaves undecided (touching, collinear or repeated points) go to GEOS.

Sample validation (:func:`validate_samples`) lives in
:mod:`perimctl.perimeter.samples`, the curve-loop repair (:func:`fit_simple`) in
:mod:`perimctl.perimeter.simple`; both are re-exported here.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
>>> per = pc.Perimeter(np.c_[np.cos(th), np.sin(th)], name="A", degree=5)
>>> round(per.area, 4), round(per.length, 4)   # unit circle: pi, 2 pi
(3.1416, 6.2832)
>>> bool(per.contains(np.array([0.0, 0.0])))
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline

from .._kernels.frames import FrameTables, _closest_many, _closest_near_many, _frames_many
from .._kernels.power import _horner_calc, _partial_lengths, _power_kernel, _span_lengths
from .._kernels.rings import _box, _simple_ring_code
from ..errors import InputError
from .basis import _Basis, _first_fit
from .samples import (
    PerimeterError,
    _readonly,
    signed_area,
    validate_samples,
)

if TYPE_CHECKING:
    from .refit import RefitTables

__all__ = ["ClosestPoint", "Perimeter", "PerimeterError"]

#: a batched refit's reference to its stacked outputs (not pickled: it holds the batch)
_BATCH_KEYS = ("_refit_tables", "_refit_ring")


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

    __slots__ = ("__dict__", "_basis", "_coef", "_name", "_refitted", "_samples")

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
        # (a refit's coefficients are a slice of its read-only output: kept as they are)
        kept = not coef.flags.writeable and coef.flags.c_contiguous and coef.dtype == np.float64
        self._coef = coef if kept else _readonly(coef)
        self._refitted = refitted

    @cached_property
    def _spline(self) -> BSpline:
        # built when first evaluated (a refit at every update of a swarm's perimeters
        # need not build one); knots and coefficients are valid by construction: no checks
        b = self._basis
        return BSpline.construct_fast(b.knots, self._coef, b.degree, extrapolate="periodic")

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
        # (a writable copy of the coefficients: the refit kernel passes writable ones, so
        # the power kernel is compiled for one argument type)
        _power_kernel(pf.matrix_t, np.array(self._coef), a)
        return _readonly(a)

    def __getstate__(self) -> tuple[dict, dict]:
        # a refit's reference to the stacked outputs of its batch (for the frame tables
        # of a batch of the same perimeters) is not pickled: it holds the whole batch
        d = {k: v for k, v in self.__dict__.items() if k not in _BATCH_KEYS}
        return d, {k: getattr(self, k) for k in self.__slots__ if k != "__dict__"}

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
        uu = np.mod(np.asarray(u, dtype=float), 1.0)
        pf = self._basis.power_form
        flat = np.ascontiguousarray(uu).reshape(-1)
        s = np.empty(flat.size)
        _partial_lengths(self._power_table, pf.left, pf.mid, pf.half, cum, xg, wg, flat, s)
        s = s.reshape(uu.shape)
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
        sm = np.mod(np.asarray(s, dtype=float), L)
        u = np.interp(sm, cum, b)
        for _ in range(iterations):
            si = self.arclength(u)
            # unwrap s(u) near the seam so the residual is continuous
            si = np.where(si - sm > 0.5 * L, si - L, si)
            si = np.where(sm - si > 0.5 * L, si + L, si)
            speed = np.linalg.norm(self.evaluate(u, 1), axis=-1)
            u = u - (si - sm) / speed
        return np.mod(u, 1.0)

    # ------------------------------------------------------------ proximity
    @cached_property
    def _frame_tables(self) -> FrameTables:
        """The kernel record of this curve alone (slot 0; the batched evaluation's form)."""
        from .fasteval import SplineTables  # (it builds on this module)

        return SplineTables().batch([self]).kernel_tables()

    def closest_point(
        self,
        points: ArrayLike,
        *,
        near: ArrayLike | None = None,
        window: float = 0.05,
        candidates: int = 4,
        iterations: int = 8,
        tol: float = 1e-13,
    ) -> ClosestPoint:
        """Closest points on the curve to many query points (compiled).

        Coarse search on the calculated samples (the ``candidates`` nearest, or, with
        ``near``, the nearest within ``+-window`` in ``u`` of the guess), then
        safeguarded Newton steps on ``(r(u) - p) . r'(u) = 0`` (each at most one
        calculated-sample spacing, stopping once a step is at most ``tol``); the closest
        result wins. The one algorithm of the package
        (:func:`perimctl._kernels.frames._polish`), also that of
        :meth:`~perimctl.perimeter.fasteval.PerimeterBatch.closest_point`.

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
            Maximum number of Newton steps per start point.
        tol : float
            Newton steps (in ``u``) below which the iteration has converged.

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
        q = np.ascontiguousarray(pts.reshape(-1, 2))
        m = q.shape[0]
        tab = self._frame_tables
        slot = np.zeros(m, dtype=np.int64)
        u, dist = np.empty(m), np.empty(m)
        if near is None:
            _closest_many(tab, slot, q, int(candidates), int(iterations), float(tol), u, dist)
        else:
            u0 = np.ascontiguousarray(np.broadcast_to(np.asarray(near, dtype=float), shape))
            _closest_near_many(
                tab, slot, q, u0.reshape(-1), float(window), int(iterations), float(tol), u, dist
            )
        frames = np.empty((m, 3, 2))
        _frames_many(tab, slot, u, frames)
        return ClosestPoint(
            param=u.reshape(shape),
            point=frames[:, 0].reshape((*shape, 2)),
            distance=dist.reshape(shape),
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
        out = self._basis.refit(p, max_param_drift)
        if out is None:
            return None
        coef, power, calc, box, code = out
        return self._with_refit(p, coef, _readonly(power), _readonly(calc), box.tolist(), code)

    def _with_refit(
        self,
        p: np.ndarray,
        coef: np.ndarray,
        power: np.ndarray,
        calc: np.ndarray,
        box: Sequence[float],
        code: int,
        tables: RefitTables | None = None,
        ring: int = -1,
    ) -> Perimeter:
        """The perimeter of a refit of this one with its parametrisation, from the refit
        kernel's outputs (samples ``p``, coefficients, power table, read-only calculated
        samples, their bounding box and simplicity code; -1: undecided, GEOS decides
        when :attr:`is_simple` is asked). ``tables``, ``ring``: the stacked outputs of a
        batched refit and this ring's index in them
        (:func:`~perimctl.perimeter.refit._refit_many`; two entries, no tuple: one object
        fewer for the garbage collector per refit).

        """
        new = object.__new__(Perimeter)
        new._init(p, self._basis, self._name, coef, refitted=True)
        d = new.__dict__
        d["_power_table"] = power
        d["calculated_samples"] = calc
        d["_bounds"] = tuple(box)
        if code >= 0:
            d["is_simple"] = bool(code)
        if tables is not None:
            d["_refit_tables"] = tables
            d["_refit_ring"] = ring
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
        flipped = signed_area(np.asarray(samples, dtype=float)) < 0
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

