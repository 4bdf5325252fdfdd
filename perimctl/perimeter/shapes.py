"""The test and scenario shapes: sample rings of circles, ellipses, stars, dumbbells, ...

These generators make the ordered knot samples a :class:`~perimctl.Perimeter` is fitted
through (thesis Sec. 3.1.2): the Chapter 4 scenarios name them in their files
(``shape = { kind = "circle", radius = 3.0 }`` calls :func:`circle` with those keywords:
every name of ``__all__`` but :func:`radial_shape` is a part of kind ``"shape"`` of
:data:`perimctl.REGISTRY`, registered with the record of its keys, ``CircleKeys``, ...), a
:class:`~perimctl.MorphMotion` can take one as its target, and the tests and examples
use them as reference geometry.

They stay here, beside the perimeter they feed, rather than in the simulator: they
depend on nothing but numpy and shapely, the perimeter tests and examples use them
without loading scenarios, and the scenario loader needs only their names.

Every function returns an ``(n, 2)`` float array of unique samples in
**counter-clockwise** order, **equally spaced in arc length** along the
shape's boundary (so that high-degree chord-length interpolation is well
conditioned: see erratum PER-DEG20), starting at polar angle 0 about
``center`` (for the non-star-shaped :func:`complex_shape`, at its lobe tip).
All tuning parameters are keyword-only; bad values raise
:class:`~perimctl.InputError` naming the parameter.

Examples
--------
>>> import perimctl as pc
>>> pc.circle(n=4, radius=2.0).round(12).tolist()
[[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [-0.0, -2.0]]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike

from .._settings import setting
from .._validate import (
    MAX_LENGTH,
    MAX_MODES,
    MAX_POINTS,
    MAX_SAMPLES,
    boolean,
    bounded,
    finite,
    integer,
    point2,
)
from ..errors import InputError
from ..registry import register

__all__ = [
    "circle",
    "complex_shape",
    "dumbbell",
    "ellipse",
    "radial_shape",
    "rough_circle",
    "star",
]

# --------------------------------------------------------------------------- scenario keys
# One record per generator: the keys of a ``shape = {kind = ..., ...}`` table, with the
# generator's defaults and ranges. The scenario reader checks a table against its record
# before calling the generator (which checks the same ranges itself, for callers of the API);
# tests check that both agree and that the defaults are the signatures' defaults.

_CENTER: dict[str, Any] = {"unit": "m", "ge": -MAX_LENGTH, "le": MAX_LENGTH}
_N: dict[str, Any] = {"ge": 3, "le": MAX_SAMPLES}


@dataclass(frozen=True)
class CircleKeys:
    """``shape = {kind = "circle", ...}`` (:func:`perimctl.circle`)."""

    n: int = setting(100, "number of samples", **_N)
    radius: float = setting(1.0, "radius", unit="m", gt=0, le=MAX_LENGTH)
    center: tuple[float, float] = setting((0.0, 0.0), "centre [x, y]", **_CENTER)


@dataclass(frozen=True)
class EllipseKeys:
    """``shape = {kind = "ellipse", ...}`` (:func:`perimctl.ellipse`)."""

    n: int = setting(100, "number of samples", **_N)
    a: float = setting(2.0, "semi-axis along angle", unit="m", gt=0, le=MAX_LENGTH)
    b: float = setting(1.0, "semi-axis across angle", unit="m", gt=0, le=MAX_LENGTH)
    center: tuple[float, float] = setting((0.0, 0.0), "centre [x, y]", **_CENTER)
    angle: float = setting(0.0, "direction of the a axis", unit="rad")


@dataclass(frozen=True)
class StarKeys:
    """``shape = {kind = "star", ...}`` (:func:`perimctl.star`)."""

    n: int = setting(100, "number of samples", **_N)
    points: int = setting(5, "number of tips", ge=2, le=MAX_POINTS)
    inner: float = setting(
        0.5, "radius of the notches", unit="m", gt=0, le=MAX_LENGTH, also="< outer"
    )
    outer: float = setting(1.0, "radius of the tips", unit="m", gt=0, le=MAX_LENGTH)
    center: tuple[float, float] = setting((0.0, 0.0), "centre [x, y]", **_CENTER)
    smooth: bool = setting(True, "cosine radius (true) or the polygonal star (false)")


@dataclass(frozen=True)
class RoughCircleKeys:
    """``shape = {kind = "rough_circle", ...}`` (:func:`perimctl.rough_circle`)."""

    n: int = setting(100, "number of samples", **_N)
    radius: float = setting(1.0, "mean radius", unit="m", gt=0, le=MAX_LENGTH)
    roughness: float = setting(0.1, "largest relative deviation of the radius", ge=0, lt=1)
    modes: int = setting(8, "number of random Fourier modes", ge=0, le=MAX_MODES)
    center: tuple[float, float] = setting((0.0, 0.0), "centre [x, y]", **_CENTER)
    seed: int = setting(0, "seed of the amplitudes and phases", ge=0)


@dataclass(frozen=True)
class DumbbellKeys:
    """``shape = {kind = "dumbbell", ...}`` (:func:`perimctl.dumbbell`)."""

    n: int = setting(100, "number of samples", **_N)
    a: float = setting(2.0, "semi-axis along x", unit="m", gt=0, le=MAX_LENGTH)
    b: float = setting(1.0, "semi-axis along y", unit="m", gt=0, le=MAX_LENGTH)
    pinch: float = setting(0.5, "relative narrowing of the waist", ge=0, lt=1)
    center: tuple[float, float] = setting((0.0, 0.0), "centre [x, y]", **_CENTER)


@dataclass(frozen=True)
class ComplexShapeKeys:
    """``shape = {kind = "complex_shape", ...}`` (:func:`perimctl.complex_shape`)."""

    n: int = setting(150, "number of samples", **_N)
    size: float = setting(10.0, "scale (spans 1.3 size x 0.7 size)", unit="m", gt=0, le=MAX_LENGTH)
    neck: float = setting(0.15, "corridor width relative to size", gt=0, lt=0.4)
    center: tuple[float, float] = setting((0.0, 0.0), "centre of the bounding box", **_CENTER)


def _count(n: object) -> int:
    """The sample count ``n``: an integer in ``[3, MAX_SAMPLES]``."""
    return integer("n", n, ge=3, le=MAX_SAMPLES)


def _length(field: str, value: object) -> float:
    """A length in ``(0, MAX_LENGTH]`` m."""
    return bounded(field, value, gt=0.0, le=MAX_LENGTH)


def _angles(n: int, phase: float = 0.0) -> np.ndarray:
    n = _count(n)
    return phase + 2.0 * np.pi * np.arange(n) / n


def _equal_arc_params(
    curve: Callable[[np.ndarray], np.ndarray], n: int, t0: float = 0.0
) -> np.ndarray:
    """Parameters in ``[t0, t0 + 2 pi)`` of ``n`` points of the closed parametric
    ``curve(t)`` equally spaced in arc length (dense-polyline arc length, then
    the exact curve is evaluated at the interpolated parameters)."""
    m = max(64 * n, 8192)
    t = t0 + 2.0 * np.pi * np.arange(m + 1) / m
    pts = curve(t)
    s = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    return np.interp(s[-1] * np.arange(n) / n, s, t)


def radial_shape(
    radius_fn: Callable[[np.ndarray], ArrayLike],
    *,
    n: int = 100,
    center: ArrayLike = (0.0, 0.0),
    phase: float = 0.0,
) -> np.ndarray:
    """Samples of the star-shaped curve ``r = radius_fn(theta)`` about ``center``,
    equally spaced in arc length, the first at polar angle ``phase``.

    The generator behind the star-shaped ones below (not a scenario ``kind``: a file
    cannot hold a function).

    Parameters
    ----------
    radius_fn : callable
        ``theta (m,) -> r (m,)``, positive finite radii for polar angles ``theta``.
    n : int, optional
        Number of samples (>= 3).
    center : (2,) array_like, optional
        The pole of the polar curve.
    phase : float, optional
        Polar angle (rad) of the first sample.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> p = pc.radial_shape(lambda th: 1 + 0 * th, n=6)
    >>> bool(np.allclose(np.hypot(*p.T), 1.0))
    True
    """
    n = _count(n)
    phase = finite("phase", phase)
    c = point2("center", center)

    def curve(th: np.ndarray) -> np.ndarray:
        r = np.broadcast_to(np.asarray(radius_fn(th), dtype=float), th.shape)
        if not (np.isfinite(r).all() and (r > 0).all()):
            raise InputError("radius_fn", "must return positive finite radii")
        return r[:, None] * np.c_[np.cos(th), np.sin(th)]

    return c + curve(_equal_arc_params(curve, n, phase))


@register("shape", "circle", keys=CircleKeys, summary="a circle")
def circle(*, n: int = 100, radius: float = 1.0, center: ArrayLike = (0.0, 0.0)) -> np.ndarray:
    """``n`` equally spaced samples of a circle of ``radius`` about ``center``.

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    radius : float, optional
        Radius (> 0).
    center : (2,) array_like, optional
        Centre.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.circle(n=50, radius=3.0, center=(1.0, 2.0)).shape
    (50, 2)
    """
    r = _length("radius", radius)
    return radial_shape(lambda th: np.full_like(th, r), n=n, center=center)


@register("shape", "ellipse", keys=EllipseKeys, summary="an ellipse")
def ellipse(
    *,
    n: int = 100,
    a: float = 2.0,
    b: float = 1.0,
    center: ArrayLike = (0.0, 0.0),
    angle: float = 0.0,
) -> np.ndarray:
    """Ellipse with semi-axes ``a`` (along ``angle``) and ``b``.

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    a, b : float, optional
        Semi-axes (> 0): ``a`` along the direction ``angle``, ``b`` across it.
    center : (2,) array_like, optional
        Centre.
    angle : float, optional
        Direction of the ``a`` axis (rad, counter-clockwise from the x axis).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.ellipse(n=4, a=2.0, b=1.0).round(6).tolist()
    [[2.0, 0.0], [0.0, 1.0], [-2.0, 0.0], [0.0, -1.0]]
    """
    a, b = _length("a", a), _length("b", b)
    n = _count(n)
    angle = finite("angle", angle)
    origin = point2("center", center)

    def curve(t: np.ndarray) -> np.ndarray:
        return np.c_[a * np.cos(t), b * np.sin(t)]

    xy = curve(_equal_arc_params(curve, n))
    c, s = np.cos(angle), np.sin(angle)
    return origin + xy @ np.array([[c, s], [-s, c]])


@register("shape", "star", keys=StarKeys, summary="a star of smooth or straight tips")
def star(
    *,
    n: int = 100,
    points: int = 5,
    inner: float = 0.5,
    outer: float = 1.0,
    center: ArrayLike = (0.0, 0.0),
    smooth: bool = True,
) -> np.ndarray:
    """Star with ``points`` tips between radii ``inner`` and ``outer``.

    With ``smooth=True`` the radius is ``r(theta) = m + h cos(points theta)``
    (a smooth star); otherwise the polygonal star: the radius goes linearly in
    angle between tips and notches.

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    points : int, optional
        Number of tips (>= 2).
    inner, outer : float, optional
        Radii of the notches and of the tips (``0 < inner < outer``).
    center : (2,) array_like, optional
        Centre.
    smooth : bool, optional
        Cosine radius (True) or the polygonal star (False).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> r = np.hypot(*pc.star(n=100, inner=0.5, outer=1.0).T)
    >>> float(r.min()), float(r.max())
    (0.5, 1.0)
    """
    inner, outer = _length("inner", inner), _length("outer", outer)
    if inner >= outer:
        raise InputError("inner", f"must be smaller than outer ({inner:g} >= {outer:g})")
    points = integer("points", points, ge=2, le=MAX_POINTS)
    smooth = boolean("smooth", smooth)
    m, h = 0.5 * (inner + outer), 0.5 * (outer - inner)

    def fn(th: np.ndarray) -> np.ndarray:
        if smooth:
            return m + h * np.cos(points * th)
        frac = np.mod(th * points / (2.0 * np.pi), 1.0)
        return inner + (outer - inner) * np.abs(1.0 - 2.0 * frac)

    return radial_shape(fn, n=n, center=center)


@register(
    "shape",
    "rough_circle",
    keys=RoughCircleKeys,
    summary="a circle with a seeded random rough edge",
)
def rough_circle(
    *,
    n: int = 100,
    radius: float = 1.0,
    roughness: float = 0.1,
    modes: int = 8,
    center: ArrayLike = (0.0, 0.0),
    seed: int = 0,
) -> np.ndarray:
    """Circle whose radius carries ``modes`` random Fourier modes (seeded).

    ``r(theta) = radius (1 + sum_k a_k cos(k theta + phi_k))`` with the
    amplitudes scaled so that ``max |r / radius - 1| = roughness`` (< 1).

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    radius : float, optional
        Mean radius (> 0).
    roughness : float, optional
        Largest relative deviation of the radius, in ``[0, 1)``.
    modes : int, optional
        Number of Fourier modes (wave numbers ``2 .. modes + 1``).
    center : (2,) array_like, optional
        Centre.
    seed : int, optional
        Seed of the amplitudes and phases (the same seed gives the same shape).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> r = np.hypot(*pc.rough_circle(n=200, roughness=0.2, seed=3).T)
    >>> bool(np.abs(r - 1).max() <= 0.2 + 1e-12)
    True
    """
    radius = _length("radius", radius)
    roughness = bounded("roughness", roughness, ge=0.0, lt=1.0)
    modes = integer("modes", modes, ge=0, le=MAX_MODES)
    seed = integer("seed", seed, ge=0)
    n = _count(n)
    rng = np.random.default_rng(seed)
    k = np.arange(2, modes + 2)
    amp = rng.normal(size=k.size) / k
    phi = rng.uniform(0, 2 * np.pi, size=k.size)

    def wiggle(t: np.ndarray) -> np.ndarray:
        return (amp[:, None] * np.cos(k[:, None] * t + phi[:, None])).sum(axis=0)

    peak = np.abs(wiggle(_angles(n))).max()
    scale = roughness / peak if peak > 0 else 0.0

    def fn(t: np.ndarray) -> np.ndarray:
        return radius * (1.0 + scale * wiggle(t))

    return radial_shape(fn, n=n, center=center)


@register("shape", "dumbbell", keys=DumbbellKeys, summary="an ellipse pinched at its waist")
def dumbbell(
    *,
    n: int = 100,
    a: float = 2.0,
    b: float = 1.0,
    pinch: float = 0.5,
    center: ArrayLike = (0.0, 0.0),
) -> np.ndarray:
    """Pinched ellipse: an ellipse whose waist (``x = 0``) is narrowed.

    ``r(theta) = r_ellipse(theta) (1 - pinch sin^8(theta))`` (polar radius of the ellipse
    times a waist factor): the half-width
    at the waist is ``b (1 - pinch)``; ``pinch = 0`` is the ellipse, ``pinch -> 1``
    closes the waist (a dumbbell about to split).

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    a, b : float, optional
        Semi-axes of the ellipse (> 0), ``a`` along x.
    pinch : float, optional
        Relative narrowing of the waist, in ``[0, 1)``.
    center : (2,) array_like, optional
        Centre.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> p = pc.dumbbell(n=8, a=2.0, b=1.0, pinch=0.5)
    >>> bool(np.isclose(p[2, 1], 0.5))  # waist half-width b (1 - pinch)
    True
    """
    a, b = _length("a", a), _length("b", b)
    pinch = bounded("pinch", pinch, ge=0.0, lt=1.0)

    def fn(th: np.ndarray) -> np.ndarray:
        re = a * b / np.sqrt((b * np.cos(th)) ** 2 + (a * np.sin(th)) ** 2)
        return re * (1.0 - pinch * np.sin(th) ** 8)

    return radial_shape(fn, n=n, center=center)


@register(
    "shape",
    "complex_shape",
    keys=ComplexShapeKeys,
    summary="two lobes joined by a narrow neck (not star-shaped)",
)
def complex_shape(
    *, n: int = 150, size: float = 10.0, neck: float = 0.15, center: ArrayLike = (0.0, 0.0)
) -> np.ndarray:
    """A non-convex, non-star-shaped region with a narrow neck.

    Two lobes (a big one and a C-shaped small one) joined by a corridor of
    width ``neck * size``, like the largest perimeter of Experiments 5-7.
    Built as a shapely polygon and resampled at ``n`` equally spaced
    (arc-length) points of its boundary, counter-clockwise.

    Parameters
    ----------
    n : int, optional
        Number of samples (>= 3).
    size : float, optional
        Scale (m, > 0): the shape spans ``1.3 size`` along x and ``0.7 size`` along y.
    neck : float, optional
        Width of the corridor relative to ``size``, in ``(0, 0.4)``.
    center : (2,) array_like, optional
        Centre of the bounding box; the big lobe is centred ``0.3 size`` to its
        left, the corridor and the small lobe lie to its right.

    Examples
    --------
    >>> import shapely
    >>> import perimctl as pc
    >>> p = pc.complex_shape(n=120)
    >>> poly = shapely.Polygon(p)
    >>> poly.is_valid, poly.convex_hull.area > 1.2 * poly.area
    (True, True)
    """
    size = _length("size", size)
    neck = bounded("neck", neck, gt=0.0, lt=0.4)
    n = _count(n)
    origin = point2("center", center)
    big = shapely.Point(0.0, 0.0).buffer(0.35, quad_segs=32)
    small = shapely.box(0.55, -0.3, 0.95, 0.3).difference(shapely.box(0.7, -0.15, 1.0, 0.15))
    corridor = shapely.box(0.2, -0.5 * neck, 0.6, 0.5 * neck)
    shape = shapely.union_all([big, small, corridor]).simplify(1e-4)
    ring = shapely.LineString(shapely.get_coordinates(shape.exterior))
    d = ring.length * np.arange(n) / n
    pts = shapely.get_coordinates(shapely.line_interpolate_point(ring, d))
    pts = pts - np.array([0.3, 0.0])
    area = 0.5 * np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - pts[:, 1] * np.roll(pts[:, 0], -1))
    if area < 0:
        pts = np.concatenate((pts[:1], pts[:0:-1]))
    return origin + size * pts
