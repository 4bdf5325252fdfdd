"""Tests of the closed periodic B-spline perimeter (Sec. 3.1.3, Eq. 3.1-3.4)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial import cKDTree

import perimctl as pc


def star_polygon(radii: list[float], phase: float = 0.0) -> np.ndarray:
    """A star-shaped sample ring with the given radii at equal angles."""
    n = len(radii)
    th = phase + 2 * np.pi * np.arange(n) / n
    r = np.asarray(radii)
    return np.c_[r * np.cos(th), r * np.sin(th)]


radii_st = st.lists(st.floats(0.6, 1.4), min_size=24, max_size=60)


# ----------------------------------------------------------------- interpolation
@settings(max_examples=30, deadline=None)
@given(radii=radii_st, degree=st.sampled_from([1, 2, 3, 5, 7]))
def test_passes_through_every_sample(radii, degree):
    p = star_polygon(radii)
    per = pc.Perimeter(p, degree=degree, n_calculated=200)
    size = np.ptp(p, axis=0).max()
    assert_allclose(per.evaluate(per.knot_params), per.samples, rtol=0, atol=1e-9 * size)


@settings(max_examples=25, deadline=None)
@given(radii=radii_st)
def test_closed_and_seam_continuity_degree3(radii):
    per = pc.Perimeter(star_polygon(radii), degree=3, n_calculated=200)
    eps = 1e-9
    for der in (0, 1, 2):
        left = per.evaluate(1.0 - eps, der)
        right = per.evaluate(0.0, der)
        scale = np.abs(per.evaluate(np.linspace(0, 1, 50), der)).max()
        assert_allclose(left, right, rtol=0, atol=1e-5 * scale)


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_continuity_is_degree_minus_one(degree):
    """A degree-k spline with simple knots is C^(k-1): derivative k-1 continuous, k jumps."""
    p = pc.rough_circle(n=30, roughness=0.2, seed=1)
    per = pc.Perimeter(p, degree=degree, n_calculated=100)
    t = per.spline.t
    inner = t[(t > 0.05) & (t < 0.95)]
    knot = inner[len(inner) // 2]
    eps = 1e-7
    spl = per.spline
    below = spl(knot - eps, nu=degree - 1)
    above = spl(knot + eps, nu=degree - 1)
    scale = np.abs(spl(np.linspace(0, 1, 200), nu=degree - 1)).max()
    assert np.abs(below - above).max() < 1e-4 * scale
    # the k-th derivative (piecewise constant) does jump at the knot
    jump = np.abs(spl(knot - eps, nu=degree) - spl(knot + eps, nu=degree)).max()
    scale_k = np.abs(spl(np.linspace(0, 1, 200), nu=degree)).max()
    assert jump > 1e-6 * scale_k


# ------------------------------------------------------------ area, length
@settings(max_examples=30, deadline=None)
@given(radii=radii_st)
def test_area_agrees_with_shapely_on_dense_samples(radii):
    per = pc.Perimeter(star_polygon(radii), degree=3, n_calculated=200)
    dense = shapely.Polygon(per.evaluate(np.linspace(0, 1, 20000, endpoint=False)))
    assert_allclose(per.area, dense.area, rtol=5e-3)


@pytest.mark.parametrize(
    ("samples", "area", "length"),
    [
        (pc.circle(n=80, radius=2.0), 4 * np.pi, 4 * np.pi),
        (pc.circle(n=120, radius=0.5, center=(3, -1)), np.pi / 4, np.pi),
        # ellipse perimeter: Ramanujan II, a=2, b=1 -> 9.688448220547...
        (pc.ellipse(n=120, a=2.0, b=1.0), 2 * np.pi, 9.688448220547675),
    ],
)
def test_area_and_length_analytic(samples, area, length):
    per = pc.Perimeter(samples, degree=5)
    assert_allclose(per.area, area, rtol=1e-7)
    assert_allclose(per.length, length, rtol=1e-7)
    # Eq. 3.4 polyline underestimates but is close with 1000 samples
    assert per.polyline_length < per.length
    assert_allclose(per.polyline_length, length, rtol=1e-4)


def test_length_converges_with_sampling():
    exact = 9.688448220547675
    errs = [
        abs(pc.Perimeter(pc.ellipse(n=n, a=2.0, b=1.0), degree=3).length - exact)
        for n in (10, 20, 40, 80)
    ]
    assert all(e2 < e1 / 4 for e1, e2 in itertools.pairwise(errs))


def test_square_degree1_exact():
    per = pc.Perimeter([[0, 0], [3, 0], [3, 1], [0, 1]], degree=1, n_calculated=16)
    assert_allclose(per.area, 3.0, rtol=1e-14)
    assert_allclose(per.length, 8.0, rtol=1e-14)
    assert_allclose(per.knot_params, [0, 3 / 8, 4 / 8, 7 / 8], rtol=1e-14)
    assert_allclose(per.evaluate([0.1875, 1.1875, -0.8125]), [[1.5, 0]] * 3, atol=1e-14)


def test_orientation_normalised_to_ccw():
    p = pc.circle(n=30)
    cw = p[::-1]
    per = pc.Perimeter(cw, degree=3)
    assert_allclose(per.samples[0], cw[0])
    assert_allclose(per.samples[1:], cw[1:][::-1])
    assert per.area > 0
    assert_allclose(per.curvature(np.linspace(0, 1, 7)), 1.0, rtol=1e-2)  # > 0: turns left


def test_arrays_read_only():
    per = pc.Perimeter(pc.circle(n=30), degree=3)
    for arr in (per.samples, per.knot_params, per.calculated_samples, per.calculated_params):
        with pytest.raises(ValueError):
            arr[0] = 0


# --------------------------------------------------------------- arclength
def test_arclength_inverse_and_circle():
    per = pc.Perimeter(pc.circle(n=64, radius=3.0), degree=7)
    u = np.linspace(0, 1, 37, endpoint=False)
    s = per.arclength(u)
    assert_allclose(s, 2 * np.pi * 3 * u, atol=1e-6)
    assert_allclose(per.param_at_arclength(s), u, atol=1e-10)
    assert_allclose(per.param_at_arclength(s + per.length), u, atol=1e-10)
    assert np.all(np.diff(s) > 0)


def test_derivatives_match_finite_differences():
    per = pc.Perimeter(pc.star(n=60), degree=5)
    u = np.linspace(0.01, 0.99, 9)
    h = 1e-6
    fd1 = (per.evaluate(u + h) - per.evaluate(u - h)) / (2 * h)
    fd2 = (per.evaluate(u + h, 1) - per.evaluate(u - h, 1)) / (2 * h)
    assert_allclose(per.evaluate(u, 1), fd1, rtol=1e-5, atol=1e-5)
    assert_allclose(per.evaluate(u, 2), fd2, rtol=1e-4, atol=1e-3)
    assert per.evaluate(np.zeros((3, 4)), 2).shape == (3, 4, 2)


# ------------------------------------------------------------- closest point
@pytest.mark.parametrize("degree", [3, 20])
def test_closest_point_circle_analytic(degree):
    R = 2.0
    per = pc.Perimeter(pc.circle(n=100, radius=R), degree=degree)
    rng = np.random.default_rng(4)
    q = rng.uniform(-4, 4, size=(300, 2))
    q = q[np.hypot(*q.T) > 0.1]
    cp = per.closest_point(q)
    # the interpolant of a circle is a circle up to the interpolation error
    tol = 1e-7 * R if degree == 3 else 1e-12 * R
    assert_allclose(cp.distance, np.abs(np.hypot(*q.T) - R), rtol=0, atol=tol)
    ang = np.mod(np.arctan2(q[:, 1], q[:, 0]), 2 * np.pi)
    expected = R * np.c_[np.cos(ang), np.sin(ang)]
    assert_allclose(cp.point, expected, atol=1e-4 if degree == 3 else 1e-10)


def test_closest_point_matches_brute_force_on_star():
    per = pc.Perimeter(pc.star(n=80, points=6, inner=0.5), degree=20)
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.5, 1.5, size=(200, 2))
    cp = per.closest_point(q)
    dense = per.evaluate(np.linspace(0, 1, 200001))
    brute = cKDTree(dense).query(q)[0]
    assert np.all(cp.distance <= brute + 1e-12)
    assert_allclose(cp.distance, brute, atol=1e-7)
    # the closest point lies on the curve at its parameter, and the residual is normal
    assert_allclose(per.evaluate(cp.param), cp.point, atol=1e-14)
    t = per.evaluate(cp.param, 1)
    e = q - cp.point
    assert np.abs(np.sum(t * e, axis=1)).max() < 1e-9 * np.abs(t).max()


def test_closest_point_near_is_local():
    per = pc.Perimeter(pc.circle(n=100), degree=5)
    # a point at the centre is equidistant; `near` keeps the answer next to the guess
    cp = per.closest_point(np.zeros((3, 2)), near=np.array([0.1, 0.5, 0.93]))
    assert_allclose(cp.param, [0.1, 0.5, 0.93], atol=0.051)
    cp2 = per.closest_point([[1.5, 0.0]], near=[0.99])
    assert_allclose(cp2.distance, [0.5], rtol=1e-10)
    assert cp2.param.shape == (1,)


# -------------------------------------------------------------- containment
def test_contains_near_boundary_exact():
    per = pc.Perimeter(pc.circle(n=12, radius=1.0), degree=3, n_calculated=24)
    u = np.linspace(0, 1, 50, endpoint=False)
    on = per.evaluate(u)
    n = np.c_[per.tangent(u)[:, 1], -per.tangent(u)[:, 0]]  # outward normal for CCW
    assert per.contains(on - 1e-7 * n).all()
    assert not per.contains(on + 1e-7 * n).any()
    assert per.contains(np.zeros((2, 3, 2))).shape == (2, 3)


def test_polygon_valid():
    per = pc.Perimeter(pc.complex_shape(n=150), degree=20)
    assert per.polygon.is_valid and per.is_simple
    assert_allclose(per.polygon.area, per.area, rtol=1e-3)


# ------------------------------------------------------------------- refit
def test_refit_reuses_parametrisation_and_matches_fresh_fit():
    """A smooth drift (rough circle morphing into an ellipse) keeps the refit within
    1e-5 of the size of a fresh chord-length fit."""
    per = pc.Perimeter(pc.rough_circle(n=100, seed=2), degree=20)
    target = pc.ellipse(n=100, a=1.6, b=0.8)
    cur = per
    for i in range(1, 41):
        a = i / 40
        cur = cur.refit((1 - a) * per.samples + a * target)
        assert cur.knot_params is per.knot_params
        if i % 10 == 0:
            fresh = pc.Perimeter(cur.samples, degree=20)
            d = fresh.closest_point(cur.calculated_samples).distance
            assert d.max() < 1e-5 * 3.2
    assert_allclose(cur.evaluate(cur.knot_params), cur.samples, atol=1e-9)
    assert_allclose(cur.area, fresh.area, rtol=1e-6)
    # calculated samples of a refit use the cached evaluation matrix: same as evaluating
    assert_allclose(cur.calculated_samples, cur.evaluate(cur.calculated_params), atol=1e-10)


def test_refit_fresh_when_count_changes_or_drift_large():
    per = pc.Perimeter(pc.circle(n=40), degree=3)
    other = per.refit(pc.circle(n=41))
    assert other.knot_params.size == 41 and other.name == per.name
    squashed = pc.ellipse(n=40, a=5.0, b=0.3)
    ref = per.refit(squashed, max_param_drift=0.0)
    assert ref.knot_params is not per.knot_params
    assert_allclose(ref.knot_params, pc.Perimeter(squashed, degree=3).knot_params)


# --------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("samples", "kw", "match"),
    [
        (
            pc.circle(n=3),
            {"degree": 20},
            r"perimeter 'B': has 3 samples; degree 20 needs at least 21",
        ),
        ([[0, 0], [1, np.nan], [1, 1], [0, 1]], {"degree": 1}, r"'B'.*sample 1.*NaN or infinite"),
        ([[0, 0], [1, np.inf], [1, 1], [0, 1]], {"degree": 1}, r"'B'.*NaN or infinite"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], {"degree": 1}, r"'B'.*samples 1 and 2 are repeated"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], {"degree": 1}, r"'B'.*self-intersecting"),
        ([[0, 0, 0], [1, 1, 1], [1, 0, 0]], {"degree": 1}, r"'B'.*shape \(n, 2\)"),
        (pc.circle(n=30), {"degree": 0}, r"'B'.*degree must be an integer >= 1"),
        (pc.circle(n=30), {"n_calculated": 2}, r"'B'.*n_calculated"),
        ([["a", "b"], [1, 2], [3, 4]], {"degree": 1}, r"'B'.*not numeric"),
    ],
)
def test_bad_input(samples, kw, match):
    with pytest.raises(pc.PerimeterError, match=match):
        pc.Perimeter(samples, name="B", **kw)


def test_perimeter_error_is_input_error():
    assert issubclass(pc.PerimeterError, pc.InputError)
    assert issubclass(pc.PerimeterError, ValueError)
    with pytest.raises(pc.InputError, match="der"):
        pc.Perimeter(pc.circle(n=30), degree=3).evaluate(0.1, der=3)


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_seam_continuity_is_degree_minus_one(degree):
    """Erratum PER-C2: at the seam u = 0 (a knot) derivatives up to k-1 match and the
    k-th jumps, so C2 needs degree >= 3 (order >= 4), not order >= 2."""
    per = pc.Perimeter(pc.rough_circle(n=30, roughness=0.2, seed=1), degree=degree)
    spl, eps = per.spline, 1e-8
    grid = np.linspace(0, 1, 500)
    for nu in range(degree + 1):
        jump = np.abs(spl(1 - eps, nu=nu) - spl(eps, nu=nu)).max()
        scale = np.abs(spl(grid, nu=nu)).max()
        if nu < degree:
            assert jump < 1e-5 * scale
        elif degree % 2 == 1:  # odd degree: the seam is a knot, the k-th derivative jumps
            assert jump > 1e-3 * scale


def test_boundary_speed_factor_is_the_lebesgue_constant():
    """Erratum PER-EQ3.2: the curve moves up to Lambda times faster than its knots."""
    assert_allclose(pc.Perimeter(pc.circle(n=50), degree=1).boundary_speed_factor, 1.0)
    # Lebesgue constant of uniform cubic spline interpolation (Marsden): (1 + 3 sqrt 3) / 4
    cubic = pc.Perimeter(pc.circle(n=100), degree=3).boundary_speed_factor
    assert_allclose(cubic, (1 + 3 * np.sqrt(3)) / 4, rtol=1e-9)
    assert pc.Perimeter(pc.circle(n=100), degree=20).boundary_speed_factor > 2.0
    # moving every knot by at most v moves the curve (fixed u) by at most Lambda v
    per = pc.Perimeter(pc.rough_circle(n=60, seed=2), degree=20)
    rng = np.random.default_rng(1)
    step = rng.choice([-1.0, 1.0], size=per.samples.shape) * 1e-3 / np.sqrt(2)
    moved = per.refit(per.samples + step)
    disp = np.linalg.norm(moved.calculated_samples - per.calculated_samples, axis=1)
    assert disp.max() <= per.boundary_speed_factor * 1e-3 * (1 + 1e-9)
    assert disp.max() > 1e-3  # and does exceed the knot speed somewhere


def test_degree20_oscillates_on_uneven_sampling():
    """Erratum PER-DEG20: uniform-in-angle samples of a pinched ellipse (spacing ratio
    ~7) make the degree-20 chord-length interpolant loop; equal arc spacing does not."""
    th = 2 * np.pi * np.arange(100) / 100
    re = 2.0 / np.sqrt(np.cos(th) ** 2 + (2.0 * np.sin(th)) ** 2)
    r = re * (1 - 0.8 * np.sin(th) ** 8)
    uneven = np.c_[r * np.cos(th), r * np.sin(th)]
    cubic = pc.Perimeter(uneven, degree=3)
    deg20 = pc.Perimeter(uneven, degree=20)
    assert cubic.is_simple and deg20.length > 5 * cubic.length and not deg20.is_simple
    even = pc.Perimeter(pc.dumbbell(n=100, a=2.0, b=1.0, pinch=0.8), degree=20)
    assert even.is_simple
    assert_allclose(even.length, cubic.length, rtol=2e-3)


@pytest.mark.parametrize("degree", [2, 3, 4, 5, 20])
def test_same_curve_as_scipy_make_interp_spline(degree):
    """The directly built periodic system reproduces scipy's periodic interpolant."""
    from scipy.interpolate import make_interp_spline

    per = pc.Perimeter(pc.rough_circle(n=60, seed=4), degree=degree)
    x = np.r_[per.knot_params, 1.0]
    y = np.vstack((per.samples, per.samples[:1]))
    ref = make_interp_spline(x, y, k=degree, bc_type="periodic")
    u = np.linspace(0, 1, 997)
    assert_allclose(per.spline.t, ref.t, rtol=0, atol=1e-15)
    for der in (0, 1, 2):
        scale = np.abs(ref(u, nu=der)).max()
        assert_allclose(per.evaluate(u, der), ref(u, nu=der), rtol=0, atol=1e-11 * scale)


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(["complex", "rough"]),
    seed=st.integers(0, 1000),
    neck=st.floats(0.08, 0.3),
    n=st.integers(60, 160),
)
def test_degree20_interpolates_non_convex_shapes(kind, seed, neck, n):
    if kind == "complex":
        p = pc.complex_shape(n=n, size=10.0, neck=neck)
    else:
        p = pc.rough_circle(n=n, roughness=0.3, seed=seed)
    per = pc.Perimeter(p, degree=20)
    size = np.ptp(p, axis=0).max()
    assert_allclose(per.evaluate(per.knot_params), per.samples, rtol=0, atol=1e-9 * size)
    dense = shapely.Polygon(per.evaluate(np.linspace(0, 1, 20000, endpoint=False)))
    assert_allclose(per.area, dense.area, rtol=5e-3)


def test_fit_simple_adds_edge_samples_until_the_curve_is_simple(looping_box_ring):
    ring = looping_box_ring
    assert not pc.Perimeter(ring, degree=20).is_simple
    fit = pc.fit_simple(ring, name="B", degree=20)
    per = fit.perimeter
    assert per.is_simple and fit.rounds >= 1 and fit.added == len(per.samples) - len(ring)
    # every original sample is still a knot sample, the added ones lie on the box edges
    d = np.linalg.norm(per.samples[:, None] - ring[None], axis=-1).min(axis=0)
    assert_allclose(d, 0.0, atol=1e-12)
    on_edge = np.isclose(per.samples[:, 0] % 4, 0) | np.isclose(per.samples[:, 1] % 1, 0)
    assert on_edge.all()
    simple = pc.fit_simple(pc.circle(n=40), degree=20)
    assert (simple.rounds, simple.added) == (0, 0)
    with pytest.raises(pc.PerimeterError, match=r"'B'.*self-intersects"):
        pc.fit_simple(ring, name="B", degree=20, max_rounds=0)


# ------------------------------------------------------- compiled refit kernel
@pytest.mark.parametrize(("n", "degree", "n_calc"), [(60, 20, 1000), (12, 3, 50), (5, 1, 7)])
def test_refit_kernel_equals_the_dense_evaluation(n, degree, n_calc):
    per = pc.Perimeter(pc.circle(n=n), degree=degree, n_calculated=n_calc)
    rng = np.random.default_rng(n)
    q = per.samples + rng.normal(scale=0.002, size=per.samples.shape)
    new = per.refit(q)
    b = new._basis
    assert b is per._basis
    coef = b._wrap(b.inverse @ q)
    assert_allclose(new.spline.c, coef, rtol=0, atol=1e-12)
    assert_allclose(new.calculated_samples, b.calc_map @ coef, rtol=0, atol=1e-12)
    assert_allclose(new.calculated_samples, new.spline(b.calc_params), rtol=0, atol=1e-12)
    assert not new.calculated_samples.flags.writeable


def test_refit_kernel_refuses_drift_and_clockwise_rings():
    per = pc.Perimeter(pc.circle(n=40), degree=5)
    b = per._basis
    assert b.refit(per.samples * 1.5, 0.05) is not None  # scaling keeps chord parameters
    assert b.refit(per.samples[::-1].copy(), 0.05) is None  # clockwise
    th = 2 * np.pi * np.arange(40) / 40
    th[1:5] = th[5] - 0.01 * np.arange(4, 0, -1)  # samples 1-4 bunched up next to 5
    warped = np.c_[np.cos(th), np.sin(th)]
    assert b.refit(warped, 0.05) is None
    assert b.refit(per.samples[:-1].copy(), 0.05) is None  # another sample count
    fresh = per._refit_valid(warped)  # falls back to a fresh chord-length fit
    assert fresh._basis is not b


# ------------------------------------------------- compiled simplicity test
def _ring_code(ring):
    from perimctl._kernels.rings import _simple_ring_code

    return _simple_ring_code(np.ascontiguousarray(ring, dtype=float))


def _check_against_geos(ring):
    code = _ring_code(ring)
    if code >= 0:
        assert bool(code) == shapely.Polygon(ring).is_valid
    return code


_TOUCH = np.array([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], dtype=float)  # vertex on an edge
_EIGHT = np.array([[0, 0], [1, 1], [2, 0], [2, 1], [1, 0], [0, 1]], dtype=float)


@pytest.mark.parametrize(
    ("ring", "code"),
    [
        (np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float), 1),  # axis-parallel edges
        (np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float), 0),  # bow tie
        (_TOUCH, -1),
        (_EIGHT, 0),
        (np.array([[0, 0], [2, 0], [1, 0], [1, 1]], dtype=float), -1),  # spike
        (np.array([[0, 0], [1, 0], [1, 0], [1, 1]], dtype=float), -1),  # repeated point
        (np.array([[0, 0], [1, 0], [2, 0], [2, 1]], dtype=float), 1),  # collinear samples
        (np.array([[0, 0], [1, 0], [np.nan, 1]], dtype=float), -1),
    ],
)
def test_simple_ring_code_on_adversarial_rings(ring, code):
    assert _check_against_geos(ring) == code


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=3, max_size=10))
def test_simple_ring_code_agrees_with_geos_on_grid_rings(points):
    _check_against_geos(np.array(points, dtype=float))


@settings(max_examples=25, deadline=None)
@given(radii_st, st.integers(1, 20))
def test_simple_ring_code_decides_curves_like_geos(radii, degree):
    # smooth curves, and high-degree curves of uneven samples that loop
    per = pc.Perimeter(star_polygon(radii), degree=min(degree, len(radii) - 1), n_calculated=400)
    c = per.calculated_samples
    assert _check_against_geos(c) >= 0
    assert per.is_simple == shapely.Polygon(c).is_valid


def test_looping_curve_is_detected_by_the_compiled_test(looping_box_ring):
    ring = looping_box_ring
    per = pc.Perimeter(ring, degree=20)
    assert _ring_code(per.calculated_samples) == 0
    assert not per.is_simple
    assert per._bounds == tuple(shapely.bounds(per.polygon).tolist())


@settings(max_examples=25, deadline=None)
@given(radii_st, st.integers(1, 20), st.floats(0.0, 0.01))
def test_refit_kernel_matches_scipy_on_random_rings(radii, degree, shift):
    k = min(degree, len(radii) - 1)
    per = pc.Perimeter(star_polygon(radii), degree=k, n_calculated=300)
    q = per.samples + shift * np.sin(np.arange(len(radii)))[:, None]
    new = per.refit(q)
    if new._basis is not per._basis:  # the parametrisation drifted: a fresh fit
        return
    b = new._basis
    assert_allclose(new.spline.c, b._wrap(np.linalg.solve(b.collocation, q)), atol=1e-9)
    assert_allclose(new.calculated_samples, new.spline(b.calc_params), atol=1e-10)
    pf = b.power_form
    win = new.spline.c[np.arange(pf.left.size)[:, None] + np.arange(k + 1)]
    assert_allclose(new._power_table, pf.matrix @ win, atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 100_000), st.integers(5, 200), st.floats(0.0, 0.8), st.booleans())
def test_simple_ring_code_on_random_polygons(seed, n, jitter, shuffle):
    # jagged star polygons (many monotone chains) and random-order ones (crossings)
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, n))
    ring = (1 + jitter * rng.uniform(-1, 1, n))[:, None] * np.c_[np.cos(th), np.sin(th)]
    if shuffle:
        ring = ring[rng.permutation(n)]
    assert _check_against_geos(ring) >= 0  # general position: always decided


@pytest.mark.parametrize("degree", [3, 4, 20])
def test_arclength_matches_adaptive_quadrature_of_the_speed(degree):
    """s(u) of the power-form Gauss-Legendre equals scipy.integrate.quad of |P_u|."""
    from scipy.integrate import quad

    shape = pc.rough_circle(radius=3.0, roughness=0.1, modes=4, n=60, seed=3)
    per = pc.Perimeter(shape, degree=degree).refit(shape * 1.01)
    kp = per.knot_params

    def speed(u):
        return float(np.linalg.norm(per.spline(u, 1)))

    u = np.array([0.0, 0.137, 0.5, 0.999, kp[7], 0.5 * (kp[20] + kp[21])])
    want = [quad(speed, 0.0, x, points=kp[(kp > 0) & (kp < x)], limit=200)[0] for x in u]
    assert_allclose(per.arclength(u), want, rtol=1e-10, atol=1e-12)
    assert_allclose(per.length, quad(speed, 0.0, 1.0, points=kp[1:], limit=200)[0], rtol=1e-10)


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.5, 3.5), st.floats(-2.5, 2.5), st.floats(0.0, 1.0))
def test_closest_point_entry_points_agree_with_dense_sampling(x, y, guess):
    """Perimeter.closest_point (global and windowed) and PerimeterBatch.closest_point run one
    algorithm: the same answer, the distance of dense sampling refined by Brent's method
    to 1e-10."""
    from scipy.optimize import minimize_scalar

    from perimctl.perimeter.fasteval import SplineTables

    per = _CP_ELLIPSE
    q = np.array([[x, y]])
    grid = np.linspace(0.0, 1.0, 20_000, endpoint=False)
    dense = per.spline(grid)
    j = int(np.argmin(np.hypot(dense[:, 0] - x, dense[:, 1] - y)))

    def dist_at(t):
        return float(np.hypot(*(per.spline(t % 1.0) - [x, y])))

    h = 1.0 / grid.size
    ref = minimize_scalar(dist_at, bounds=(grid[j] - h, grid[j] + h), method="bounded",
                          options={"xatol": 1e-13})  # fmt: skip
    best = min(ref.fun, dist_at(grid[j]))
    cp = per.closest_point(q)
    u, dist = SplineTables().batch([per]).closest_point(np.array([0]), q)
    assert cp.param[0] == u[0] and cp.distance[0] == dist[0]
    assert_allclose(cp.distance[0], best, rtol=0, atol=1e-10)
    assert_allclose(cp.point[0], per.spline(cp.param[0]), rtol=0, atol=1e-12)
    # the windowed search from the exact parameter finds the same point
    near = per.closest_point(q, near=[cp.param[0]])
    assert_allclose(near.distance[0], cp.distance[0], rtol=0, atol=1e-12)
    # and it stays near its guess (the nearest sample within the window starts it)
    local = per.closest_point(q, near=[guess], window=0.02)
    assert abs((local.param[0] - guess + 0.5) % 1.0 - 0.5) <= 0.02 + 9 / per.n_calculated


_CP_ELLIPSE = pc.Perimeter(pc.ellipse(a=2.5, b=1.5, n=48), degree=7)
