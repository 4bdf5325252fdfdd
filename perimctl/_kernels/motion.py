"""Motion kernels: the compiled displacements of the built-in knot-sample motion models.

The models of :mod:`perimctl.perimeter.motion` validate their parameters, draw their
random numbers from the set's generator and call these kernels; each kernel computes
the same floating-point operations, in the same order, as the numpy code it replaced.
Parameters come as records built in one place, by the model that owns them
(:class:`WalkParams` by :class:`~perimctl.RandomWalkMotion`, :class:`RadialParams` by
:class:`~perimctl.RadialMotion`). :func:`walk_many`, :func:`noise_many` and
:func:`radial_many` compute the displacements of many rings of one model kind in one call
(the same arithmetic per ring), for a set's update; :func:`draw_many` makes their draws
beforehand, in the set's order, from the set's generator (numba's ``Generator`` methods
draw the numbers NumPy's do from the same state, and advance it alike).

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.motion import RadialParams, radial_displacement
>>> p = np.array([[2.0, 0.0], [0.0, 3.0]])
>>> par = RadialParams(cx=0.0, cy=0.0, step=0.5, stop_radius=np.nan, rate=0.1)
>>> radial_displacement(p, par).tolist()
[[0.5, 0.0], [0.0, 0.5]]
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import njit

__all__ = [
    "DRAW_NOISE",
    "DRAW_NONE",
    "DRAW_WALK",
    "RadialParams",
    "WalkParams",
    "centroid_sums",
    "draw_many",
    "noise_many",
    "radial_displacement",
    "radial_many",
    "smooth_ring",
    "walk_displacement",
    "walk_many",
]


class WalkParams(NamedTuple):
    """Parameters of :func:`walk_displacement` (built by ``RandomWalkMotion._params``).

    Attributes
    ----------
    step : float
        Largest step of a sample this update, ``speed * dt`` (m).
    sigma : float
        Width (samples) of the periodic Gaussian smoothing along the ring; 0 for none.
    """

    step: float
    sigma: float


class RadialParams(NamedTuple):
    """Parameters of :func:`radial_displacement` (built by ``RadialMotion.displace``).

    Attributes
    ----------
    cx, cy : float
        The centre of the motion (ignored when ``about_centroid``).
    step : float
        Signed radial step ``rate * active time`` (m).
    stop_radius : float
        Distance to the centre where the samples stop; ``nan`` for none.
    rate : float
        Signed radial speed (m/s): its sign says on which side of ``stop_radius`` they stop.
    about_centroid : bool
        Move about the area centroid of the samples (:func:`centroid_sums`; their mean if
        the polygon's area is zero) instead of ``(cx, cy)``.
    """

    cx: float
    cy: float
    step: float
    stop_radius: float
    rate: float
    about_centroid: bool = False


@njit
def smooth_ring(x, sigma):  # pragma: no cover
    """Periodic Gaussian smoothing of the rows of ``x (n, 2)`` along the ring.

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
def walk_displacement(ang, u, par):  # pragma: no cover
    """The displacement of ``RandomWalkMotion`` from its random draws.

    Sample ``i`` steps ``par.step * sqrt(u[i])`` in direction ``ang[i]`` (``u`` uniform in
    ``[0, 1)``: a uniform point of the disc of radius ``par.step``); with
    ``par.sigma > 0`` the steps are smoothed along the ring (:func:`smooth_ring`) and
    rescaled so that the longest is ``par.step`` again (the speed bound of Eq. 3.2).
    """
    n = ang.size
    step = par.step
    sigma = par.sigma
    d = np.empty((n, 2))
    for i in range(n):
        a = step * np.sqrt(u[i])
        d[i, 0] = a * np.cos(ang[i])
        d[i, 1] = a * np.sin(ang[i])
    if sigma > 0:
        d = smooth_ring(d, sigma)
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
def radial_displacement(p, par):  # pragma: no cover
    """The displacement of ``RadialMotion``: each sample of ``p`` moves along the ray
    from the centre by ``par.step``, clipped so it does not pass ``par.stop_radius`` (a
    sample at the centre does not move).

    The centre is ``(par.cx, par.cy)``, or with ``par.about_centroid`` the area
    centroid ``(Sx, Sy) / 6 A`` of :func:`centroid_sums` (the mean of the samples when
    ``|A| <= 1e-300``, summed in order as ``numpy.mean`` does along the rows).
    """
    n = p.shape[0]
    cx = par.cx
    cy = par.cy
    if par.about_centroid:
        a, sx, sy = centroid_sums(p)
        if abs(a) <= 1e-300:
            mx = 0.0
            my = 0.0
            for i in range(n):
                mx += p[i, 0]
                my += p[i, 1]
            cx = mx / n
            cy = my / n
        else:
            a6 = 6.0 * a
            cx = sx / a6
            cy = sy / a6
    stop_radius = par.stop_radius
    rate = par.rate
    out = np.zeros((n, 2))
    for i in range(n):
        vx = p[i, 0] - cx
        vy = p[i, 1] - cy
        r = np.sqrt(vx * vx + vy * vy)
        s = par.step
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
def centroid_sums(p):  # pragma: no cover
    """Shoelace area and the two first-moment sums of the polygon ``p``.

    Returns ``(A, Sx, Sy)`` with ``A`` the signed area and ``Sx = sum (x_i + x_j) c_i``,
    ``Sy = sum (y_i + y_j) c_i``, ``c_i = x_i y_j - x_j y_i`` (``j = i + 1`` cyclically):
    the centroid is ``(Sx, Sy) / 6 A``.
    """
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


@njit
def walk_many(ang, u, starts, step, sigma, out):  # pragma: no cover
    """:func:`walk_displacement` of many rings at once, into ``out (N, 2)``.

    Ring ``r`` has the draws ``ang[a:b]``, ``u[a:b]`` (``a, b = starts[r], starts[r + 1]``)
    and the parameters ``WalkParams(step[r], sigma[r])``; its displacement goes to
    ``out[a:b]``: the same arithmetic as one call per ring.
    """
    for r in range(starts.size - 1):
        a, b = starts[r], starts[r + 1]
        out[a:b] = walk_displacement(ang[a:b], u[a:b], WalkParams(step[r], sigma[r]))


@njit
def noise_many(noise, starts, sigma, out):  # pragma: no cover
    """The displacements of ``NoisyMotion`` about a static model for many rings.

    Ring ``r``'s Gaussian draws ``noise[a:b]`` smoothed along the ring over ``sigma[r]``
    samples (:func:`smooth_ring`; none when 0) and added to the static model's zero
    displacement (``0.0 + x``, as the model adds them), into ``out[a:b]``.
    """
    for r in range(starts.size - 1):
        a, b = starts[r], starts[r + 1]
        x = noise[a:b]
        if sigma[r] > 0:
            x = smooth_ring(x, sigma[r])
        for i in range(b - a):
            out[a + i, 0] = 0.0 + x[i, 0]
            out[a + i, 1] = 0.0 + x[i, 1]


@njit
def radial_many(p, starts, par, out):  # pragma: no cover
    """:func:`radial_displacement` of many rings at once, into ``out (N, 2)``.

    Ring ``r`` is ``p[a:b]`` (``a, b = starts[r], starts[r + 1]``) with the parameters
    ``RadialParams(*par[r, :5], par[r, 5] != 0)`` (rows ``(cx, cy, step, stop_radius,
    rate, about_centroid)``): the same arithmetic as one call per ring.
    """
    for r in range(starts.size - 1):
        a, b = starts[r], starts[r + 1]
        q = RadialParams(par[r, 0], par[r, 1], par[r, 2], par[r, 3], par[r, 4], par[r, 5] != 0)
        out[a:b] = radial_displacement(p[a:b], q)


#: :func:`draw_many`'s kinds: a random walk's directions and radii, Gaussian noise, nothing
DRAW_WALK, DRAW_NOISE, DRAW_NONE = 0, 1, 2


@njit
def draw_many(rng, kinds, counts, scales, ang, u, noise):  # pragma: no cover
    """The generator draws of many rings' built-in models, in their order (compiled).

    Ring ``r`` of kind :data:`DRAW_WALK` draws ``counts[r]`` directions uniform in
    ``[0, 2 pi)`` then ``counts[r]`` radii uniform in ``[0, 1)`` (as
    ``RandomWalkMotion._draw``), written to the next ``counts[r]`` entries of ``ang`` and
    ``u``; kind :data:`DRAW_NOISE` draws ``counts[r]`` rows of two Gaussians of standard
    deviation ``scales[r]`` (as ``NoisyMotion._draw``, row by row), written to the next
    rows of ``noise``; :data:`DRAW_NONE` draws nothing. ``rng`` is the NumPy
    ``Generator`` itself: the numbers, and the state it is left in, are those of the
    NumPy calls one ring after the other.
    """
    two_pi = 2.0 * np.pi
    wa = 0
    na = 0
    for r in range(kinds.size):
        n = counts[r]
        if kinds[r] == DRAW_WALK:
            for i in range(n):
                ang[wa + i] = rng.uniform(0.0, two_pi)
            for i in range(n):
                u[wa + i] = rng.uniform(0.0, 1.0)
            wa += n
        elif kinds[r] == DRAW_NOISE:
            sc = scales[r]
            for i in range(n):
                noise[na + i, 0] = rng.normal(0.0, sc)
                noise[na + i, 1] = rng.normal(0.0, sc)
            na += n
