"""Tests of the scenario shapes (sample rings)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from numpy.testing import assert_allclose

import perimctl as pc


def signed_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - y * np.roll(x, -1))


ALL = {
    "circle": lambda: pc.circle(n=50, radius=2.0, center=(1.0, -1.0)),
    "ellipse": lambda: pc.ellipse(n=60, a=3.0, b=1.0, center=(0.5, 0.5), angle=0.3),
    "star": lambda: pc.star(n=80, points=5, inner=0.5, outer=1.5),
    "polystar": lambda: pc.star(n=80, points=4, inner=0.5, outer=1.5, smooth=False),
    "rough": lambda: pc.rough_circle(n=70, roughness=0.2, seed=7),
    "dumbbell": lambda: pc.dumbbell(n=90, a=2.0, b=1.0, pinch=0.7),
    "complex": lambda: pc.complex_shape(n=150, size=10.0),
}


@pytest.mark.parametrize("name", list(ALL))
def test_rings_are_ccw_simple_unique_and_evenly_spaced(name):
    p = ALL[name]()
    assert p.ndim == 2 and p.shape[1] == 2
    assert signed_area(p) > 0
    assert shapely.LinearRing(p).is_simple
    assert len(np.unique(p.round(12), axis=0)) == len(p)
    seg = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    # equal arc-length spacing: chords of equal arcs differ little (corners shorten them)
    assert seg.max() / seg.min() < (1.5 if name in ("polystar", "complex", "dumbbell") else 1.05)


def test_circle_exact():
    p = pc.circle(n=37, radius=2.5, center=(1.0, -3.0))
    assert_allclose(np.hypot(p[:, 0] - 1.0, p[:, 1] + 3.0), 2.5, rtol=1e-14)
    assert_allclose(p[0], [3.5, -3.0], atol=1e-14)


def test_ellipse_on_curve():
    a, b, ang = 3.0, 1.0, 0.3
    p = pc.ellipse(n=64, a=a, b=b, center=(0.5, 0.5), angle=ang) - 0.5
    c, s = np.cos(ang), np.sin(ang)
    q = p @ np.array([[c, -s], [s, c]])  # back to the axis frame
    assert_allclose((q[:, 0] / a) ** 2 + (q[:, 1] / b) ** 2, 1.0, rtol=1e-12)


@pytest.mark.parametrize("smooth", [True, False])
def test_star_radii(smooth):
    p = pc.star(n=200, points=5, inner=0.4, outer=1.2, smooth=smooth)
    r = np.hypot(*p.T)
    assert r.min() >= 0.4 - 1e-12 and r.max() <= 1.2 + 1e-12
    assert_allclose([r.min(), r.max()], [0.4, 1.2], atol=2e-2)
    poly = shapely.Polygon(p)
    assert poly.convex_hull.area > 1.2 * poly.area  # non-convex


def test_rough_circle_seeded():
    a = pc.rough_circle(n=50, seed=3)
    assert_allclose(a, pc.rough_circle(n=50, seed=3), rtol=0, atol=0)
    assert not np.allclose(a, pc.rough_circle(n=50, seed=4))
    r = np.hypot(*pc.rough_circle(n=400, roughness=0.15, seed=3).T)
    assert np.abs(r - 1).max() <= 0.15 + 1e-12
    assert np.abs(r - 1).max() > 0.12


def test_dumbbell_waist():
    p = pc.dumbbell(n=400, a=2.0, b=1.0, pinch=0.6)
    top = p[np.argmin(np.abs(p[:, 0]) + 10 * (p[:, 1] < 0))]
    assert_allclose(top[1], 0.4, rtol=1e-2)
    assert_allclose(np.abs(p[:, 0]).max(), 2.0, rtol=1e-6)


def test_complex_shape_has_narrow_neck():
    size, neck = 10.0, 0.15
    poly = shapely.Polygon(pc.complex_shape(n=200, size=size, neck=neck))
    assert poly.is_valid
    assert poly.convex_hull.area > 1.3 * poly.area
    # a vertical line through the corridor cuts the shape in a segment of the neck width
    cut = poly.intersection(shapely.LineString([(1.0, -10), (1.0, 10)]))
    assert_allclose(cut.length, neck * size, rtol=0.05)


@pytest.mark.parametrize(
    ("fn", "kw", "match"),
    [
        (pc.circle, {"n": 2}, r"n: must be an integer in \[3, 100000\], got 2"),
        (pc.circle, {"n": 10**9}, r"n: must be an integer in \[3, 100000\]"),
        (pc.circle, {"radius": 1e300}, r"^radius: must be a finite number in \(0, 1e\+06\]"),
        (pc.circle, {"center": (1e300, 0.0)}, r"^center: must be 2 numbers in \[-1e\+06, 1e\+06\]"),
        (pc.circle, {"radius": True}, r"^radius: must be a number, got True"),
        (pc.ellipse, {"angle": "x"}, r"^angle: must be a number, got 'x'"),
        (pc.star, {"smooth": "no"}, r"^smooth: must be true or false, got 'no'"),
        (pc.star, {"points": "5"}, r"^points: must be an integer"),
        (pc.rough_circle, {"modes": -1}, r"^modes: must be an integer in \[0, 1000\]"),
        (pc.rough_circle, {"seed": "a"}, r"^seed: must be an integer >= 0, got 'a'"),
        (pc.dumbbell, {"a": [1.0]}, r"^a: must be a number"),
        (pc.circle, {"radius": -1.0}, "radius"),
        (pc.circle, {"center": (0, np.nan)}, "center"),
        (pc.ellipse, {"b": 0.0}, "b"),
        (pc.star, {"inner": 2.0, "outer": 1.0}, "inner"),
        (pc.rough_circle, {"roughness": 1.5}, "roughness"),
        (pc.dumbbell, {"pinch": 1.0}, "pinch"),
        (pc.complex_shape, {"neck": 0.5}, "neck"),
        (pc.circle, {"radius": "big"}, r"^radius: must be a number, got 'big'$"),
        (pc.circle, {"radius": np.inf}, r"^radius: must be a finite number in \(0, 1e\+06\]"),
        (pc.ellipse, {"center": (1.0, 2.0, 3.0)}, r"^center: must be 2 finite numbers"),
        (pc.star, {"points": 1}, "points"),
        (pc.complex_shape, {"size": 0.0}, r"^size: must be a finite number in \(0, 1e\+06\]"),
        (pc.complex_shape, {"n": 2.5}, "n: must be an integer"),
    ],
)
def test_bad_shape_parameters(fn, kw, match):
    with pytest.raises(pc.InputError, match=match):
        fn(**kw)


def test_radial_shape_rejects_bad_radii():
    with pytest.raises(pc.InputError, match=r"^radius_fn: must return positive finite radii"):
        pc.radial_shape(lambda th: np.cos(th), n=10)


@pytest.mark.parametrize("center", [(0.0, 0.0), (3.0, -1.0)])
@pytest.mark.parametrize("size", [1.0, 10.0])
def test_complex_shape_extent_and_centre(center, size):
    # the documented extent: 1.3 size by 0.7 size, its bounding box centred on center
    p = pc.complex_shape(n=400, size=size, center=center)
    lo, hi = p.min(axis=0), p.max(axis=0)
    assert_allclose(hi - lo, [1.3 * size, 0.7 * size], rtol=2e-3)
    assert_allclose(0.5 * (lo + hi), center, atol=2e-3 * size)


@pytest.mark.parametrize("name", ["circle", "complex_shape", "dumbbell", "ellipse", "star"])
def test_every_scenario_kind_is_a_generator_of_this_module(name):
    from perimctl.perimeter import shapes

    assert name in shapes.__all__ and getattr(pc, name) is getattr(shapes, name)
    assert getattr(shapes, name)(n=12).shape == (12, 2)
