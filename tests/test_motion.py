"""Tests of the knot-sample motion models (Sec. 3.1.4, Eq. 3.2)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc


def run(model, p, *, steps, dt, seed=0):
    rng = np.random.default_rng(seed)
    t = 0.0
    for _ in range(steps):
        p = p + model.displace(p, t, dt, rng)
        t += dt
    return p


def test_static():
    p = pc.circle(n=20)
    assert_allclose(run(pc.StaticMotion(), p, steps=5, dt=1.0), p, atol=0)
    assert pc.StaticMotion().is_static and pc.StaticMotion().max_speed == 0


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(5, 120),
    speed=st.floats(0.01, 2.0),
    dt=st.floats(0.01, 1.0),
    smooth=st.sampled_from([0.0, 1.0, 3.0]),
    seed=st.integers(0, 10_000),
)
def test_random_walk_respects_speed_bound_for_any_count(n, speed, dt, smooth, seed):
    m = pc.RandomWalkMotion(speed=speed, smooth=smooth)
    d = m.displace(pc.circle(n=n), 0.0, dt, np.random.default_rng(seed))
    assert d.shape == (n, 2)
    assert np.linalg.norm(d, axis=1).max() <= speed * dt * (1 + 1e-12)
    assert m.max_speed == speed


def test_random_walk_seeded():
    m = pc.RandomWalkMotion(speed=0.1)
    a = run(m, pc.circle(n=30), steps=3, dt=0.5, seed=9)
    b = run(m, pc.circle(n=30), steps=3, dt=0.5, seed=9)
    c = run(m, pc.circle(n=30), steps=3, dt=0.5, seed=10)
    assert_allclose(a, b, atol=0)
    assert not np.allclose(a, c)


def test_radial_expansion_and_stop_radius():
    m = pc.RadialMotion(rate=0.2, stop_radius=1.5)
    p = run(m, pc.circle(n=16, center=(3.0, 4.0)), steps=10, dt=0.1)
    assert_allclose(np.hypot(p[:, 0] - 3, p[:, 1] - 4), 1.2, rtol=1e-12)
    p = run(m, p, steps=30, dt=0.1)
    assert_allclose(np.hypot(p[:, 0] - 3, p[:, 1] - 4), 1.5, rtol=1e-12)


def test_radial_shrink_time_window_and_fixed_center():
    m = pc.RadialMotion(rate=-0.5, center=(0.0, 0.0), start=1.0, stop=2.0)
    p = run(m, pc.circle(n=10, radius=2.0), steps=40, dt=0.1)
    assert_allclose(np.hypot(*p.T), 1.5, rtol=1e-12)  # only 1 s of shrinking at 0.5 m/s


@pytest.mark.parametrize(
    ("start", "target"),
    [
        (pc.circle(n=60), pc.star(n=60, inner=0.6, outer=1.2)),  # circle -> star
        (pc.star(n=60, inner=0.6, outer=1.2), pc.circle(n=60, radius=0.8)),  # star -> circle
        (pc.circle(n=60), pc.ellipse(n=60, a=1.8, b=0.7)),  # circle -> ellipse
        (pc.ellipse(n=60, a=1.8, b=0.7), pc.dumbbell(n=60, a=1.8, b=0.7, pinch=0.5)),
    ],
)
def test_morph_to_polygon_target_arrives_at_end(start, target):
    m = pc.MorphMotion(target, start=1.0, end=5.0)
    p = run(m, start, steps=70, dt=0.1)
    # every sample lies on the target polygon's boundary at the end
    d = shapely.distance(shapely.LinearRing(target), shapely.points(p))
    assert d.max() < 1e-9
    assert shapely.LinearRing(p).is_simple


def test_morph_any_count_and_radial_function():
    m = pc.MorphMotion(lambda th: 1.0 + 0.3 * np.cos(3 * th), start=0.0, end=2.0)
    for n in (7, 31, 200):
        p = run(m, pc.circle(n=n, radius=0.5), steps=25, dt=0.1)
        th = np.arctan2(p[:, 1], p[:, 0])
        assert_allclose(np.hypot(*p.T), 1.0 + 0.3 * np.cos(3 * th), rtol=1e-12)


def test_morph_halfway_is_linear():
    m = pc.MorphMotion(lambda th: 2.0 + 0 * th, start=0.0, end=10.0)
    p = run(m, pc.circle(n=12), steps=50, dt=0.1)  # t = 5: half way from 1 to 2
    assert_allclose(np.hypot(*p.T), 1.5, rtol=1e-12)


def test_composition_and_noise():
    a, b = pc.RadialMotion(rate=0.1), pc.RadialMotion(rate=0.3)
    p = pc.circle(n=10)
    d = (a + b).displace(p, 0.0, 1.0, None)
    assert_allclose(np.linalg.norm(d, axis=1), 0.4, rtol=1e-12)
    assert (a + b).max_speed == pytest.approx(0.4)
    noisy = pc.NoisyMotion(pc.StaticMotion(), sigma=0.1)
    d = np.vstack([noisy.displace(p, 0.0, 0.25, np.random.default_rng(k)) for k in range(400)])
    assert_allclose(d.std(), 0.1 * np.sqrt(0.25), rtol=0.05)
    assert noisy.max_speed == np.inf


def test_pinch_moves_halves_apart():
    m = pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5, angle=np.pi / 2)
    d = m.displace(np.array([[0.0, 3.0], [0.0, -3.0]]), 0.0, 1.0, None)
    v = 0.2 * np.tanh(3.0 / 0.5)
    assert_allclose(d, [[0.0, v], [0.0, -v]], atol=1e-15)
    assert m.max_speed == pytest.approx(np.hypot(0.2, 0.1))


def test_safe_displacement_rejects_crossing_and_duplicates():
    p = pc.circle(n=8)
    cross = np.zeros_like(p)
    cross[0] = [-2.0, 0.0]  # sample 0 jumps across the ring
    st_ = pc.safe_displacement(p, cross, min_distance=1e-9)
    assert st_.shrunk and st_.scale == 0.5
    assert shapely.LinearRing(st_.samples).is_simple
    dup = np.zeros_like(p)
    dup[0] = p[1] - p[0]  # would coincide with sample 1 (all halvings are fine)
    assert pc.safe_displacement(p, dup, min_distance=1e-9).scale == 0.5
    swap = np.zeros_like(p)
    swap[0], swap[4] = p[4] - p[0], p[0] - p[4]  # swapping two samples twists the ring
    res = pc.safe_displacement(p, swap, min_distance=1e-9, max_halvings=0)
    assert res.rejected
    assert_allclose(res.samples, p, atol=0)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: pc.RandomWalkMotion(speed=-1.0), "speed"),
        (lambda: pc.RadialMotion(rate=np.nan), "rate"),
        (lambda: pc.RadialMotion(rate=1.0, center=(0.0,)), "center"),
        (lambda: pc.MorphMotion(pc.circle(n=10), start=2.0, end=1.0), "end"),
        (lambda: pc.MorphMotion(np.ones((2, 2))), "target"),
        (lambda: pc.NoisyMotion(pc.StaticMotion(), sigma=-0.1), "sigma"),
        (lambda: pc.PinchMotion(speed=0.1, width=0.0), "width"),
    ],
)
def test_bad_motion_parameters(make, match):
    with pytest.raises(pc.InputError, match=match):
        make()


def test_rings_ok_agrees_with_safe_displacement_ring_by_ring():
    rng = np.random.default_rng(3)
    rings = []
    for k in range(40):
        p = pc.circle(n=12, radius=1.0, center=(3.0 * (k % 5), 0.0))  # rings overlap
        p = p + rng.normal(scale=0.25 if k % 2 else 0.02, size=p.shape)
        if k % 7 == 3:
            p[4] = p[5] + 1e-4  # two samples closer than min_distance
        if k % 11 == 5:
            p[2, 0] = np.nan
        rings.append(p)
    ok, size = pc.rings_ok(rings, min_distance=1e-3)
    for p, good, sz in zip(rings, ok, size, strict=True):
        # safe_displacement(p - d0, d0) tests exactly the ring p at full scale
        d0 = np.full_like(p, 1e-3)
        step = pc.safe_displacement(p - d0, d0, min_distance=1e-3, max_halvings=0)
        assert bool(good) == (step.scale == 1.0)
        if np.isfinite(p).all():
            assert_allclose(sz, np.ptp(p, axis=0).max(), rtol=1e-12)
    assert 0 < ok.sum() < len(rings)
    assert pc.rings_ok([], min_distance=1e-3)[0].shape == (0,)


# ------------------------------------------------------- compiled kernels
@pytest.mark.parametrize("n", [3, 7, 40, 100])
@pytest.mark.parametrize("sigma", [0.3, 1.5, 4.0, 30.0])
def test_smooth_ring_equals_scipy_wrap_filter(n, sigma):
    from scipy.ndimage import gaussian_filter1d

    from perimctl.perimeter.motion import _smooth_ring

    x = np.random.default_rng(n).normal(size=(n, 2))
    ref = gaussian_filter1d(x, sigma, axis=0, mode="wrap")
    np.testing.assert_allclose(_smooth_ring(x, sigma), ref, rtol=1e-12, atol=1e-15)


def _old_walk(p, dt, rng, speed, smooth):
    from scipy.ndimage import gaussian_filter1d

    n = p.shape[0]
    ang = rng.uniform(0.0, 2.0 * np.pi, size=n)
    rad = np.sqrt(rng.uniform(0.0, 1.0, size=n))
    d = (speed * dt * rad)[:, None] * np.c_[np.cos(ang), np.sin(ang)]
    if smooth > 0:
        d = gaussian_filter1d(d, smooth, axis=0, mode="wrap")
        m = np.linalg.norm(d, axis=1).max()
        if m > 0:
            d = d * (speed * dt / m)
    return d


def _old_radial(p, c, step, rate, stop_radius):
    v = p - c
    r = np.linalg.norm(v, axis=1)
    u = np.divide(v, r[:, None], out=np.zeros_like(v), where=r[:, None] > 0)
    s = np.full(r.shape, step)
    if stop_radius is not None:
        if rate > 0:
            s = np.clip(np.minimum(s, stop_radius - r), 0.0, None)
        else:
            s = np.clip(np.maximum(s, stop_radius - r), None, 0.0)
    return u * s[:, None]


@pytest.mark.parametrize("smooth", [0.0, 3.0])
def test_random_walk_kernel_equals_the_numpy_model_and_draws_the_same(smooth):
    p = pc.circle(n=60)
    m = pc.RandomWalkMotion(speed=0.03, smooth=smooth)
    r1, r2 = np.random.default_rng(7), np.random.default_rng(7)
    for _ in range(3):
        np.testing.assert_allclose(
            m.displace(p, 0.0, 0.25, r1),
            _old_walk(p, 0.25, r2, 0.03, smooth),
            rtol=1e-12,
            atol=1e-17,
        )
    assert r1.random() == r2.random()  # the same number of draws


@pytest.mark.parametrize(
    ("rate", "stop_radius", "center"),
    [(0.1, None, None), (0.5, 1.2, (0.0, 0.0)), (-0.5, 0.9, None), (0.2, 1.0, (1.0, 0.0))],
)
def test_radial_kernel_equals_the_numpy_model(rate, stop_radius, center):
    p = pc.circle(n=30, radius=1.1)
    p = np.vstack((p, [[1.0, 0.0]]))  # a sample at the centre (1, 0) when given
    m = pc.RadialMotion(rate=rate, center=center, stop_radius=stop_radius)
    c = pc.centroid(p) if center is None else np.asarray(center)
    ref = _old_radial(p, c, rate * 0.5, rate, stop_radius)
    np.testing.assert_allclose(m.displace(p, 0.0, 0.5, None), ref, rtol=1e-14, atol=1e-16)


def _codes(rings, min_distance):
    from perimctl.perimeter.motion import _ring_certificates

    lens = [len(r) for r in rings]
    offsets = np.concatenate(([0], np.cumsum(lens))).astype(np.int64)
    pts = np.ascontiguousarray(np.concatenate(rings), dtype=float)
    codes, sizes = np.empty(len(rings), dtype=np.int64), np.empty(len(rings))
    _ring_certificates(pts, offsets, float(min_distance), codes, sizes)
    return codes, sizes


def _assert_same_as_exact(rings, min_distance):
    from perimctl.perimeter.motion import _rings_ok_exact

    ok, size = pc.rings_ok(rings, min_distance=min_distance)
    ok_x, size_x = _rings_ok_exact(rings, min_distance)
    assert ok.tolist() == ok_x.tolist()
    np.testing.assert_array_equal(size, size_x)
    codes, _ = _codes(rings, min_distance)
    decided = codes >= 0
    assert (codes[decided] == 1).tolist() == ok_x[decided].tolist()
    return codes


_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [0.0, 2.0]])
_ADVERSARIAL = {
    "bowtie": (np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]), 0),
    "collinear square": (_SQUARE, 1),
    "vertex on an edge": (np.array([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], dtype=float), -1),
    "spike": (np.array([[0, 0], [2, 0], [1, 0], [1, 1]], dtype=float), -1),
    "duplicate": (np.array([[0, 0], [1, 0], [1, 0], [1, 1]], dtype=float), 0),
    "close pair": (np.array([[0, 0], [1, 0], [1, 1e-10], [0, 1]], dtype=float), 0),
    "pair at the distance": (np.array([[0, 0], [1, 0], [1, 1e-6], [0, 1]], dtype=float), -1),
    "nan": (np.array([[0, 0], [1, 0], [np.nan, 1], [0, 1]], dtype=float), 0),
    "all collinear": (np.array([[0, 0], [1, 0], [2, 0]], dtype=float), -1),
    "triangle": (np.array([[0, 0], [1, 0], [0, 1]], dtype=float), 1),
    "sliver": (np.array([[0, 0], [1, 0], [2, 1e-12]], dtype=float), -1),
}


@pytest.mark.parametrize("case", sorted(_ADVERSARIAL))
def test_ring_certificates_on_adversarial_rings(case):
    ring, code = _ADVERSARIAL[case]
    codes = _assert_same_as_exact([ring, pc.circle(n=12)], 1e-6)
    assert codes.tolist() == [code, 1]


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=3, max_size=9),
    st.sampled_from([0.0, 1e-9, 1.0, 1.5]),
)
def test_ring_certificates_agree_with_geos_on_grid_rings(points, min_distance):
    # small integer grids: many touching, collinear and coincident configurations
    ring = np.array(points, dtype=float)
    _assert_same_as_exact([ring], min_distance)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 80), st.floats(0.0, 0.6))
def test_ring_certificates_agree_with_geos_on_random_rings(seed, n, jitter):
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = 1.0 + jitter * rng.uniform(-1, 1, n)
    ring = np.c_[r * np.cos(th), r * np.sin(th)] + jitter * rng.normal(size=(n, 2))
    _assert_same_as_exact([ring, pc.circle(n=n)], 1e-3)


def _pair_code_all_pairs(ring, min_distance):
    """The sample-pair part of the certificate by visiting every pair (the reference)."""
    r2 = min_distance * min_distance
    code = 1
    for i in range(len(ring)):
        for j in range(i + 1, len(ring)):
            dx, dy = ring[j] - ring[i]
            d2 = dx * dx + dy * dy
            if (dx == 0.0 and dy == 0.0) or d2 < r2 * (1.0 - 1e-9):
                return 0
            if d2 <= r2 * (1.0 + 1e-9):
                code = -1
    return code


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 60), st.sampled_from([1e-6, 0.05, 0.3]))
def test_ring_certificates_sample_pairs_sweep_equals_all_pairs(seed, n, min_distance):
    # rings with pairs well inside, at about and just beyond min_distance (x ties too)
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, n))
    ring = np.round(np.c_[np.cos(th), np.sin(th)], 2)
    k = rng.integers(0, n)
    ring[k] = ring[k - 1] + min_distance * np.array([0.0, 1.0 + rng.choice([-1e-6, 0, 1e-12])])
    codes, _ = _codes([ring], min_distance)
    want = _pair_code_all_pairs(ring, min_distance)
    # the edges and the area can only make it worse (pass -> undecided -> fails)
    rank = {0: 0, -1: 1, 1: 2}
    assert rank[int(codes[0])] <= rank[want]
    if want == 0:
        assert codes[0] == 0
    from perimctl.perimeter.spline import _simple_ring_code

    if _simple_ring_code(np.ascontiguousarray(ring)) == 1:  # edges certainly fine: equal
        assert codes[0] == want
