"""Motion models for the knot samples of a dynamic perimeter (thesis Sec. 3.1.4, Eq. 3.2).

A :class:`MotionModel` maps the current knot samples of one perimeter to their
**displacement** over ``[t, t + dt]``::

    delta = model.displace(samples, t, dt, rng)     # (n, 2) -> (n, 2)

It works for any sample count (merged and split perimeters change counts), is
stateless (everything it needs comes from the samples, the time and the
random generator the owning :class:`~perimctl.PerimeterSet` seeds), and is
composable: :class:`ComposedMotion` adds the displacements of several models
computed from the same samples (superposition of velocities) and
:class:`NoisyMotion` adds seeded Gaussian noise. ``a + b`` composes.

Every model reports ``max_speed`` (an upper bound on a knot sample's speed,
``inf`` when unbounded, e.g. Gaussian noise) so the assumption of Eq. 3.2
(boundary much slower than the robots) can be checked before a run.

Geometric safety (no self-intersection, no duplicate samples) is enforced by
:func:`safe_displacement`, used by the perimeter set: a step that would break
the ring is halved up to ``max_halvings`` times and, if still bad, the
perimeter does not move during that step; the set counts both cases.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> rng = np.random.default_rng(0)
>>> m = pc.RadialMotion(rate=0.1) + pc.StaticMotion()
>>> d = m.displace(pc.circle(n=8, radius=2.0), t=0.0, dt=1.0, rng=rng)
>>> np.round(np.linalg.norm(d, axis=1), 12).tolist() == [0.1] * 8
True
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from .._jit import njit
from ..errors import InputError
from .spline import _simple_ring_code

__all__ = [
    "ComposedMotion",
    "MorphMotion",
    "MotionModel",
    "MotionStep",
    "NoisyMotion",
    "PinchMotion",
    "RadialMotion",
    "RandomWalkMotion",
    "StaticMotion",
    "centroid",
    "rings_ok",
    "safe_displacement",
]


@njit
def _smooth_ring(x, sigma):  # pragma: no cover
    """Periodic Gaussian smoothing of the rows of ``x (n, 2)`` along the ring (compiled).

    The filter of ``scipy.ndimage.gaussian_filter1d(x, sigma, axis=0, mode="wrap")``
    (truncated at ``4 sigma``: radius ``int(4 sigma + 0.5)``, weights ``exp(-j^2 / 2
    sigma^2)`` normalised to sum 1), applied as a circular correlation (any radius, also
    beyond the ring size).
    """
    n = x.shape[0]
    r = int(4.0 * sigma + 0.5)
    w = np.empty(2 * r + 1)
    tot = 0.0
    for j in range(-r, r + 1):
        w[j + r] = np.exp(-0.5 / (sigma * sigma) * (j * j))
        tot += w[j + r]
    for j in range(2 * r + 1):
        w[j] /= tot
    ex = np.empty(n + 2 * r)  # the ring extended periodically by r samples each side
    ey = np.empty(n + 2 * r)
    for i in range(n + 2 * r):
        k = (i - r) % n
        ex[i] = x[k, 0]
        ey[i] = x[k, 1]
    sx = np.zeros(n)
    sy = np.zeros(n)
    for j in range(2 * r + 1):
        wj = w[j]
        for i in range(n):
            sx[i] += wj * ex[i + j]
            sy[i] += wj * ey[i + j]
    out = np.empty((n, 2))
    for i in range(n):
        out[i, 0] = sx[i]
        out[i, 1] = sy[i]
    return out


@njit
def _walk_kernel(ang, rad, step, sigma):  # pragma: no cover
    """The displacement of :class:`RandomWalkMotion` from its random draws (compiled)."""
    n = ang.size
    d = np.empty((n, 2))
    for i in range(n):
        a = step * rad[i]
        d[i, 0] = a * np.cos(ang[i])
        d[i, 1] = a * np.sin(ang[i])
    if sigma > 0:
        d = _smooth_ring(d, sigma)
        m = 0.0
        for i in range(n):
            m = max(m, np.sqrt(d[i, 0] * d[i, 0] + d[i, 1] * d[i, 1]))
        if m > 0:
            f = step / m
            for i in range(n):
                d[i, 0] *= f
                d[i, 1] *= f
    return d


@njit
def _radial_kernel(p, cx, cy, step, stop_radius, rate):  # pragma: no cover
    """The displacement of :class:`RadialMotion` about ``(cx, cy)`` (compiled).

    ``step = rate * active time``; ``stop_radius`` is ``nan`` for none.
    """
    n = p.shape[0]
    out = np.zeros((n, 2))
    for i in range(n):
        vx = p[i, 0] - cx
        vy = p[i, 1] - cy
        r = np.sqrt(vx * vx + vy * vy)
        s = step
        if not np.isnan(stop_radius):
            if rate > 0:
                s = max(min(s, stop_radius - r), 0.0)
            else:
                s = min(max(s, stop_radius - r), 0.0)
        if r > 0:
            out[i, 0] = vx / r * s
            out[i, 1] = vy / r * s
    return out


@njit
def _centroid_sums(p):  # pragma: no cover
    """Shoelace area and the two first-moment sums of the polygon ``p`` (compiled)."""
    n = p.shape[0]
    a = 0.0
    sx = 0.0
    sy = 0.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        cr = p[i, 0] * p[j, 1] - p[j, 0] * p[i, 1]
        a += cr
        sx += (p[i, 0] + p[j, 0]) * cr
        sy += (p[i, 1] + p[j, 1]) * cr
    return 0.5 * a, sx, sy


def centroid(samples: np.ndarray) -> np.ndarray:
    """Area centroid of the sample polygon (falls back to the mean if degenerate).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.centroid(pc.circle(n=12, center=(1.0, -2.0))).round(12).tolist()
    [1.0, -2.0]
    """
    p = np.ascontiguousarray(samples, dtype=float)
    a, sx, sy = _centroid_sums(p)
    if abs(a) <= 1e-300:
        return p.mean(axis=0)
    return np.array([sx, sy]) / (6.0 * a)


def _check_point(name: str, value: ArrayLike) -> None:
    v = np.asarray(value, dtype=float)
    if v.shape != (2,) or not np.isfinite(v).all():
        raise InputError(name, f"must be 2 finite numbers, got {value!r}")


class MotionModel(ABC):
    """Protocol of a knot-sample motion model (see the module docstring)."""

    @abstractmethod
    def displace(
        self, samples: np.ndarray, t: float, dt: float, rng: np.random.Generator
    ) -> np.ndarray:
        """Displacement ``(n, 2)`` of the ``(n, 2)`` samples over ``[t, t + dt]``."""

    @property
    def max_speed(self) -> float:
        """Upper bound of a knot sample's speed (m/s); ``inf`` if unbounded."""
        return float("inf")

    @property
    def is_static(self) -> bool:
        """True when the model never moves a sample (the set then skips the refit)."""
        return False

    def __add__(self, other: MotionModel) -> ComposedMotion:
        if not isinstance(other, MotionModel):
            return NotImplemented
        return ComposedMotion((self, other))


@dataclass(frozen=True)
class StaticMotion(MotionModel):
    """Samples do not move.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.StaticMotion().displace(np.ones((3, 2)), 0.0, 1.0, None).tolist()
    [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    """

    def displace(self, samples, t, dt, rng):
        return np.zeros_like(np.asarray(samples, dtype=float))

    @property
    def max_speed(self) -> float:
        return 0.0

    @property
    def is_static(self) -> bool:
        return True


@dataclass(frozen=True)
class ComposedMotion(MotionModel):
    """Sum of the displacements of several models (all from the same samples).

    Examples
    --------
    >>> import perimctl as pc
    >>> m = pc.ComposedMotion((pc.RadialMotion(rate=0.1), pc.RadialMotion(rate=0.2)))
    >>> round(m.max_speed, 12)
    0.3
    """

    models: tuple[MotionModel, ...]

    def __post_init__(self) -> None:
        if not all(isinstance(m, MotionModel) for m in self.models):
            raise InputError("ComposedMotion.models", "must all be MotionModel instances")

    def displace(self, samples, t, dt, rng):
        d = np.zeros_like(np.asarray(samples, dtype=float))
        for m in self.models:
            d = d + m.displace(samples, t, dt, rng)
        return d

    @property
    def max_speed(self) -> float:
        return float(sum(m.max_speed for m in self.models))

    @property
    def is_static(self) -> bool:
        return all(m.is_static for m in self.models)


@dataclass(frozen=True)
class NoisyMotion(MotionModel):
    """A model plus additive isotropic Gaussian noise of ``sigma`` metres per
    ``sqrt(second)`` (a Brownian increment, std ``sigma sqrt(dt)`` per axis).

    The noise can be smoothed along the ring over ``smooth`` samples (a
    Gaussian kernel, periodic) so neighbouring samples move coherently.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.NoisyMotion(pc.StaticMotion(), sigma=0.01)
    >>> a = m.displace(pc.circle(n=10), 0.0, 1.0, np.random.default_rng(1))
    >>> b = m.displace(pc.circle(n=10), 0.0, 1.0, np.random.default_rng(1))
    >>> bool(np.array_equal(a, b)), m.max_speed
    (True, inf)
    """

    model: MotionModel
    sigma: float
    smooth: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.sigma) and self.sigma >= 0):
            raise InputError("NoisyMotion.sigma", f"must be >= 0, got {self.sigma!r}")

    def displace(self, samples, t, dt, rng):
        p = np.asarray(samples, dtype=float)
        noise = rng.normal(scale=self.sigma * np.sqrt(dt), size=p.shape)
        if self.smooth > 0:
            noise = _smooth_ring(noise, float(self.smooth))
        return self.model.displace(p, t, dt, rng) + noise

    @property
    def max_speed(self) -> float:
        return float("inf") if self.sigma > 0 else self.model.max_speed


@dataclass(frozen=True)
class RandomWalkMotion(MotionModel):
    """Bounded-speed random walk: each sample moves at most ``speed * dt`` per step.

    Random steps are drawn uniformly in the disc of radius ``speed * dt``,
    optionally smoothed along the ring over ``smooth`` samples (periodic
    Gaussian kernel) and rescaled so that no step exceeds ``speed * dt``: the
    per-sample speed bound of Eq. 3.2 holds by construction.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.RandomWalkMotion(speed=0.05, smooth=2.0)
    >>> d = m.displace(pc.circle(n=50), 0.0, 0.1, np.random.default_rng(0))
    >>> bool(np.linalg.norm(d, axis=1).max() <= 0.005 + 1e-15)
    True
    """

    speed: float
    smooth: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.speed) and self.speed >= 0):
            raise InputError("RandomWalkMotion.speed", f"must be >= 0, got {self.speed!r}")

    def displace(self, samples, t, dt, rng):
        p = np.asarray(samples, dtype=float)
        n = p.shape[0]
        ang = rng.uniform(0.0, 2.0 * np.pi, size=n)
        rad = np.sqrt(rng.uniform(0.0, 1.0, size=n))
        return _walk_kernel(ang, rad, float(self.speed * dt), float(self.smooth))

    @property
    def max_speed(self) -> float:
        return float(self.speed)


@dataclass(frozen=True)
class RadialMotion(MotionModel):
    """Radial expansion (``rate > 0``) or shrinking (``rate < 0``) about a centre.

    Each sample moves along the ray from the centre (``center=None``: the
    current area centroid of the samples, so merged or split children expand
    about their own centroid) at ``|rate|`` m/s, during ``[start, stop)``
    (``stop=None``: forever), and stops once its distance to the centre passes
    ``stop_radius`` (beyond it when expanding, below it when shrinking).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.RadialMotion(rate=-0.5, stop_radius=0.8)
    >>> p = pc.circle(n=6, radius=1.0)
    >>> np.round(np.linalg.norm(p + m.displace(p, 0.0, 1.0, None), axis=1), 12).tolist()
    [0.8, 0.8, 0.8, 0.8, 0.8, 0.8]
    """

    rate: float
    center: tuple[float, float] | None = None
    start: float = 0.0
    stop: float | None = None
    stop_radius: float | None = None

    def __post_init__(self) -> None:
        if not np.isfinite(self.rate):
            raise InputError("RadialMotion.rate", f"must be finite, got {self.rate!r}")
        if self.stop_radius is not None and not self.stop_radius > 0:
            raise InputError("RadialMotion.stop_radius", "must be positive")
        if self.center is not None:
            _check_point("RadialMotion.center", self.center)

    def _active_time(self, t: float, dt: float) -> float:
        lo = max(t, self.start)
        hi = t + dt if self.stop is None else min(t + dt, self.stop)
        return max(0.0, hi - lo)

    def displace(self, samples, t, dt, rng):
        p = np.asarray(samples, dtype=float)
        c = centroid(p) if self.center is None else np.asarray(self.center, dtype=float)
        stop = np.nan if self.stop_radius is None else float(self.stop_radius)
        step = float(self.rate * self._active_time(t, dt))
        return _radial_kernel(
            np.ascontiguousarray(p), float(c[0]), float(c[1]), step, stop, float(self.rate)
        )

    @property
    def max_speed(self) -> float:
        return abs(float(self.rate))

    @property
    def is_static(self) -> bool:
        return self.rate == 0


def _ray_polygon_radius(poly: np.ndarray, c: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Distance from ``c`` along direction ``theta`` to the far crossing of a closed
    polygon (exact ray-segment intersections, vectorised)."""
    a = poly - c
    b = np.roll(a, -1, axis=0)
    d = np.c_[np.cos(theta), np.sin(theta)]  # (m, 2)
    e = b - a  # (k, 2)
    # solve s d = a + w e for s >= 0, 0 <= w < 1
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    num_s = a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]
    num_w = a[None, :, 0] * d[:, None, 1] - a[None, :, 1] * d[:, None, 0]
    ok = np.abs(den) > 1e-300
    s = np.divide(num_s, den, out=np.full(den.shape, -1.0), where=ok)
    w = np.divide(num_w, den, out=np.full(den.shape, -1.0), where=ok)
    hit = ok & (s > 0) & (w >= 0) & (w < 1)
    r = np.where(hit, s, -np.inf).max(axis=1)
    if not np.isfinite(r).all():
        raise InputError("MorphMotion.target", "polygon is not star-shaped about the centre")
    return r


@dataclass(frozen=True)
class MorphMotion(MotionModel):
    """Scripted morph of the samples toward a target shape during ``[start, end]``.

    Each sample is matched to a target point by its **current polar angle**
    ``theta`` about ``center``, and moves toward it so that it arrives at
    ``end`` (linear interpolation of the remaining way): displacement
    ``(q(theta) - p) * min(1, dt / (end - t))`` for ``t`` in the window. This
    works for any sample count, so merged and split children keep morphing.

    ``target`` may be

    * a callable ``theta -> r`` (radii, shape ``(m,)``): the star-shaped curve
      ``r(theta)`` about ``center`` (samples move radially);
    * a callable ``theta -> points`` (shape ``(m, 2)``, relative to ``center``):
      any target, e.g. two separate lobes to pinch a dumbbell into a split;
    * an ``(k, 2)`` array: a polygon star-shaped about ``center``, converted
      to ``r(theta)`` by exact ray intersection.

    The speed bound ``max_speed`` is not known in closed form (``inf``).
    Matching by polar angle assumes the perimeter stays star-shaped about
    ``center``; pieces of a split usually are not (they lie on one side of
    it), so give them their own model rather than inheriting a morph (use
    :class:`PinchMotion`, a spatial field, to drive a split).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.MorphMotion(lambda th: 2.0 + 0 * th, start=0.0, end=10.0)
    >>> p = pc.circle(n=8)
    >>> for k in range(10):
    ...     p = p + m.displace(p, float(k), 1.0, None)
    >>> bool(np.allclose(np.linalg.norm(p, axis=1), 2.0))
    True
    """

    target: Callable[[np.ndarray], np.ndarray] | np.ndarray
    center: tuple[float, float] = (0.0, 0.0)
    start: float = 0.0
    end: float = 1.0

    def __post_init__(self) -> None:
        if not self.end > self.start:
            raise InputError("MorphMotion.end", f"must be after start ({self.end} <= {self.start})")
        _check_point("MorphMotion.center", self.center)
        if not callable(self.target):
            poly = np.asarray(self.target, dtype=float)
            if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
                raise InputError("MorphMotion.target", "array must have shape (k >= 3, 2)")
            object.__setattr__(self, "target", poly)

    def target_points(self, theta: np.ndarray) -> np.ndarray:
        """Target points (absolute) for polar angles ``theta`` about the centre."""
        c = np.asarray(self.center, dtype=float)
        theta = np.asarray(theta, dtype=float)
        if callable(self.target):
            q = np.asarray(self.target(theta), dtype=float)
            if q.shape == theta.shape:
                return c + q[:, None] * np.c_[np.cos(theta), np.sin(theta)]
            if q.shape == (*theta.shape, 2):
                return c + q
            raise InputError("MorphMotion.target", f"returned shape {q.shape} for {theta.shape}")
        r = _ray_polygon_radius(self.target, c, theta)
        return c + r[:, None] * np.c_[np.cos(theta), np.sin(theta)]

    def displace(self, samples, t, dt, rng):
        p = np.asarray(samples, dtype=float)
        if t + dt <= self.start or t >= self.end:
            return np.zeros_like(p)
        t0 = max(t, self.start)
        frac = min(1.0, (t + dt - t0) / (self.end - t0))
        c = np.asarray(self.center, dtype=float)
        theta = np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0])
        return (self.target_points(theta) - p) * frac


@dataclass(frozen=True)
class PinchMotion(MotionModel):
    """A pinch that pulls the two halves of a shape apart until it splits.

    A spatial velocity field (so it acts the same on any sample count and on
    the pieces after a split): in the frame centred at ``center`` and rotated
    by ``angle``, ``v_x = speed tanh(x / width)`` (halves move apart) and
    ``v_y = -squeeze tanh(y / width) exp(-(x / width)^2)`` (the waist narrows),
    active during ``[start, stop)``. Speeds are bounded by
    ``hypot(speed, squeeze)``.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> m = pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5)
    >>> d = m.displace(np.array([[2.0, 0.0], [-2.0, 0.0], [0.0, 1.0]]), 0.0, 1.0, None)
    >>> np.round(d, 3).tolist()
    [[0.2, -0.0], [-0.2, 0.0], [0.0, -0.096]]
    """

    speed: float
    squeeze: float = 0.0
    width: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0
    start: float = 0.0
    stop: float | None = None

    def __post_init__(self) -> None:
        for k in ("speed", "squeeze"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"PinchMotion.{k}", f"must be >= 0, got {v!r}")
        if not (np.isfinite(self.width) and self.width > 0):
            raise InputError("PinchMotion.width", f"must be positive, got {self.width!r}")
        _check_point("PinchMotion.center", self.center)

    def displace(self, samples, t, dt, rng):
        p = np.asarray(samples, dtype=float)
        lo = max(t, self.start)
        hi = t + dt if self.stop is None else min(t + dt, self.stop)
        tau = max(0.0, hi - lo)
        c, s = np.cos(self.angle), np.sin(self.angle)
        rot = np.array([[c, -s], [s, c]])
        q = (p - np.asarray(self.center, dtype=float)) @ rot
        w = self.width
        v = np.c_[
            self.speed * np.tanh(q[:, 0] / w),
            -self.squeeze * np.tanh(q[:, 1] / w) * np.exp(-((q[:, 0] / w) ** 2)),
        ]
        return tau * (v @ rot.T)

    @property
    def max_speed(self) -> float:
        return float(np.hypot(self.speed, self.squeeze))

    @property
    def is_static(self) -> bool:
        return self.speed == 0 and self.squeeze == 0


@dataclass(frozen=True)
class MotionStep:
    """Outcome of :func:`safe_displacement`.

    Attributes
    ----------
    samples : ndarray, shape (n, 2)
        The new samples (the old ones if the step was rejected).
    scale : float
        Fraction of the proposed displacement that was applied (1, 1/2, ... or 0).
    """

    samples: np.ndarray
    scale: float

    @property
    def shrunk(self) -> bool:
        """The step was applied only partially (0 < scale < 1)."""
        return 0.0 < self.scale < 1.0

    @property
    def rejected(self) -> bool:
        """The step was rejected entirely (the samples did not move)."""
        return self.scale == 0.0


def _ring_ok(p: np.ndarray, min_distance: float) -> bool:
    return bool(rings_ok([p], min_distance=min_distance)[0][0])


@njit
def _ring_certificates(pts, offsets, min_distance, codes, sizes):  # pragma: no cover
    """Decide :func:`rings_ok` for each ring where floating point is certain (compiled).

    Ring ``r`` is ``pts[offsets[r] : offsets[r + 1]]``. ``codes[r]`` becomes 1 (passes),
    0 (fails) or -1 (undecided: the exact test must decide); ``sizes[r]`` its largest
    bounding-box side (``nan`` if not finite). Certified conclusions, each exact:

    * a non-finite coordinate fails;
    * a pair of samples fails when identical or when its squared distance is below
      ``min_distance^2 (1 - 1e-9)``; all pairs pass when every squared distance exceeds
      ``min_distance^2 (1 + 1e-9)`` (the margins exceed the rounding of the squared
      distances, so the KD-tree's ``distance <= min_distance`` agrees);
    * pairs of edges are decided by the monotone-chain test of the curves
      (:func:`perimctl.perimeter.spline._simple_ring_code`: certified orientation signs,
      bounding boxes; touching, collinear overlaps and zero-length edges undecided);
    * a ring whose edges meet only at shared vertices is a simple polygon (Jordan), so
      its area is positive; the shoelace area must also exceed ``1e-9 size^2`` (else
      undecided) so that the float area test of the exact branch agrees.

    Everything else (touching, collinear overlaps, near-coincident samples) is left to
    the exact branch (cKDTree and GEOS).
    """
    m = offsets.size - 1
    r2 = min_distance * min_distance
    r2_lo = r2 * (1.0 - 1e-9)
    r2_hi = r2 * (1.0 + 1e-9)
    tiny = min_distance > 0 and (r2 == 0.0 or r2 > 1e300)
    for r in range(m):
        o0 = offsets[r]
        n = offsets[r + 1] - o0
        sizes[r] = np.nan
        finite = True
        for i in range(o0, o0 + n):
            if not (np.isfinite(pts[i, 0]) and np.isfinite(pts[i, 1])):
                finite = False
        if not finite:
            codes[r] = 0
            continue
        xmin = pts[o0, 0]
        xmax = xmin
        ymin = pts[o0, 1]
        ymax = ymin
        for i in range(o0, o0 + n):
            xmin = min(xmin, pts[i, 0])
            xmax = max(xmax, pts[i, 0])
            ymin = min(ymin, pts[i, 1])
            ymax = max(ymax, pts[i, 1])
        size = max(xmax - xmin, ymax - ymin)
        sizes[r] = size
        if n < 3 or tiny:
            codes[r] = -1
            continue
        code = 1
        # pairs of samples, swept in order of x: once (x_j - x_i)^2 > r2_hi the pair and
        # every later one pass (the rounded d2 >= the rounded dx^2), so only pairs that
        # can fail or be undecided are visited; the outcome (0 if any pair fails, else -1
        # if any is undecided) does not depend on the order they are visited in
        srt = o0 + np.argsort(pts[o0 : o0 + n, 0])
        for a in range(n):
            i = srt[a]
            for b in range(a + 1, n):
                j = srt[b]
                dx = pts[j, 0] - pts[i, 0]
                if dx * dx > r2_hi:
                    break
                dy = pts[j, 1] - pts[i, 1]
                d2 = dx * dx + dy * dy
                if (dx == 0.0 and dy == 0.0) or d2 < r2_lo:
                    code = 0
                    break
                if d2 <= r2_hi:
                    code = -1
            if code == 0:
                break
        if code == 0:
            codes[r] = 0
            continue
        # pairs of edges: the monotone-chain test of the curves (same certificates)
        e = _simple_ring_code(pts[o0 : o0 + n])
        if e == 0:
            codes[r] = 0
            continue
        if e < 0:
            code = -1
        if code == 1:
            area = 0.0
            for i in range(n):
                j = o0 + (i + 1) % n
                area += pts[o0 + i, 0] * pts[j, 1] - pts[o0 + i, 1] * pts[j, 0]
            if not abs(0.5 * area) > 1e-9 * size * size:
                code = -1
        codes[r] = code


def _rings_ok_exact(rings: Sequence[np.ndarray], min_distance: float):
    """:func:`rings_ok` by cKDTree and vectorised GEOS predicates (the exact branch)."""
    m = len(rings)
    ok = np.zeros(m, dtype=bool)
    size = np.full(m, np.nan)
    if m == 0:
        return ok, size
    lens = np.array([len(r) for r in rings])
    allp = np.concatenate([np.asarray(r, dtype=float) for r in rings])
    ids = np.repeat(np.arange(m), lens)
    finite = np.bincount(ids, weights=~np.isfinite(allp).all(axis=1), minlength=m) == 0
    if not finite.any():
        return ok, size
    sel = finite[ids]
    p, pid = allp[sel], ids[sel]
    close = np.zeros(m, dtype=bool)
    pairs = cKDTree(p).query_pairs(min_distance, output_type="ndarray")
    if len(pairs):
        same = pid[pairs[:, 0]] == pid[pairs[:, 1]]
        close[pid[pairs[same, 0]]] = True
    fin = np.flatnonzero(finite)
    lr = shapely.linearrings(p, indices=np.searchsorted(fin, pid))
    area = shapely.area(shapely.polygons(lr))
    ok[fin] = ~close[fin] & shapely.is_simple(lr) & (np.abs(area) > 0)
    b = shapely.bounds(lr)
    size[fin] = np.maximum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1])
    return ok, size


def rings_ok(rings: Sequence[np.ndarray], *, min_distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The check of :func:`safe_displacement` for many sample rings at once.

    A ring passes when it is finite, simple, of non-zero area and has no two
    samples within ``min_distance``. A compiled test decides every ring whose answer
    floating point certifies (:func:`_ring_certificates`: all pairs of samples, and the
    edges by monotone chains); the rest (touching or collinear edges, samples at about
    ``min_distance``) get the exact test: one ``cKDTree`` over those rings (pairs of
    different rings ignored) and vectorised GEOS predicates. Both give the same answers.

    Returns
    -------
    ok : ndarray of bool, shape (m,)
    size : ndarray, shape (m,)
        Largest bounding-box side of each ring (``nan`` for non-finite rings).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    >>> pc.rings_ok([pc.circle(n=8), bow], min_distance=1e-9)[0].tolist()
    [True, False]
    """
    m = len(rings)
    if m == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    arrs = [np.asarray(r, dtype=float) for r in rings]
    if any(a.ndim != 2 or a.shape[1:] != (2,) for a in arrs):
        return _rings_ok_exact(arrs, min_distance)
    lens = np.array([a.shape[0] for a in arrs], dtype=np.int64)
    offsets = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(lens, out=offsets[1:])
    pts = np.ascontiguousarray(np.concatenate(arrs), dtype=float)
    codes = np.empty(m, dtype=np.int64)
    size = np.empty(m)
    _ring_certificates(pts, offsets, float(min_distance), codes, size)
    ok = codes == 1
    todo = np.flatnonzero(codes < 0)
    if todo.size:
        ok[todo], size[todo] = _rings_ok_exact([arrs[k] for k in todo], min_distance)
    return ok, size


def safe_displacement(
    samples: np.ndarray,
    displacement: np.ndarray,
    *,
    min_distance: float,
    max_halvings: int = 4,
) -> MotionStep:
    """Apply a displacement unless it would break the sample ring.

    The step is accepted when the moved ring is simple (no self-intersection)
    and no two samples are closer than ``min_distance``; otherwise it is
    halved up to ``max_halvings`` times, and rejected (samples unchanged) if
    no fraction is safe. The current ring is assumed valid.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> d = np.zeros_like(p); d[1] = [-0.5, 1.5]           # would cross the ring
    >>> pc.safe_displacement(p, d, min_distance=1e-9).scale
    0.5
    """
    p = np.asarray(samples, dtype=float)
    d = np.asarray(displacement, dtype=float)
    if not d.any():
        return MotionStep(p, 1.0)
    scale = 1.0
    for _ in range(max_halvings + 1):
        q = p + scale * d
        if _ring_ok(q, min_distance):
            return MotionStep(q, scale)
        scale *= 0.5
    return MotionStep(p, 0.0)
