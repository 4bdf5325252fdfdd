"""Tests of the knot-sample motion models (Sec. 3.1.4, Eq. 3.2)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl._kernels.motion import (
    RadialParams,
    WalkParams,
    radial_displacement,
    smooth_ring,
    walk_displacement,
)
from perimctl.perimeter.motion import MotionBase, MotionModel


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
        (
            lambda: pc.PinchMotion(speed=-0.1),
            r"PinchMotion\.speed: must be a finite number in \[0, 1000\]",
        ),
        (
            lambda: pc.PinchMotion(speed=0.1, start="soon"),
            r"PinchMotion\.start: must be a number, got 'soon'",
        ),
        (lambda: pc.PinchMotion(speed=0.1, angle="x"), r"PinchMotion\.angle: must be a number"),
        (lambda: pc.PinchMotion(speed=0.1, stop=-np.inf), r"PinchMotion\.stop: must be a finite"),
        (
            lambda: pc.PinchMotion(speed=0.1, start=5.0, stop=5.0),
            r"PinchMotion\.stop: must be after start",
        ),
        (lambda: pc.RadialMotion(rate=0.1, start=np.nan), r"RadialMotion\.start: must be a finite"),
        (lambda: pc.RadialMotion(rate=0.1, start="soon"), r"RadialMotion\.start: must be a number"),
        (
            lambda: pc.RadialMotion(rate=1e9),
            r"RadialMotion\.rate: must be a finite number in \[-1000, 1000\]",
        ),
        (
            lambda: pc.RandomWalkMotion(speed=0.1, smooth=[1.0]),
            r"RandomWalkMotion\.smooth: must be a number",
        ),
        (lambda: pc.RandomWalkMotion(speed=0.1, smooth=-1.0), r"RandomWalkMotion\.smooth"),
        (
            lambda: pc.NoisyMotion(pc.StaticMotion(), sigma=True),
            r"NoisyMotion\.sigma: must be a number, got True",
        ),
        (lambda: pc.NoisyMotion(pc.StaticMotion(), sigma=0.1, smooth="x"), r"NoisyMotion\.smooth"),
        (lambda: pc.NoisyMotion(None, sigma=0.1), r"NoisyMotion\.model"),
        (
            lambda: pc.MorphMotion(pc.circle(n=10), end=np.inf),
            r"MorphMotion\.end: must be a finite",
        ),
        (
            lambda: pc.MorphMotion(pc.circle(n=10), start="a"),
            r"MorphMotion\.start: must be a number",
        ),
        (lambda: pc.MorphMotion("abc"), r"MorphMotion\.target"),
        (lambda: pc.PinchMotion(speed=0.1, squeeze=np.inf), r"PinchMotion\.squeeze"),
        (lambda: pc.PinchMotion(speed=0.1, center=(0.0, np.nan)), r"PinchMotion\.center"),
        (lambda: pc.RadialMotion(rate=0.1, stop_radius=0.0), r"RadialMotion\.stop_radius"),
        (lambda: pc.RadialMotion(rate="fast"), r"RadialMotion\.rate: must be a number"),
        (lambda: pc.MorphMotion(pc.circle(n=10), center=(1.0, 2.0, 3.0)), "MorphMotion.center"),
        (lambda: pc.ComposedMotion((pc.StaticMotion(), object())), "ComposedMotion.models"),
    ],
)
def test_bad_motion_parameters(make, match):
    with pytest.raises(pc.InputError, match=match):
        make()


# ------------------------------------------------------- compiled kernels
@pytest.mark.parametrize("n", [3, 7, 40, 100])
@pytest.mark.parametrize("sigma", [0.3, 1.5, 4.0, 30.0])
def test_smooth_ring_equals_scipy_wrap_filter(n, sigma):
    from scipy.ndimage import gaussian_filter1d

    x = np.random.default_rng(n).normal(size=(n, 2))
    ref = gaussian_filter1d(x, sigma, axis=0, mode="wrap")
    np.testing.assert_allclose(smooth_ring(x, sigma), ref, rtol=1e-12, atol=1e-15)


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


_BLOB = pc.rough_circle(n=25, radius=2.0, roughness=0.3, center=(0.3, -0.2), seed=4)


@pytest.mark.parametrize(
    ("center", "about_centroid", "want"),
    [
        ((0.3, -0.2), False, (0.3, -0.2)),
        ((np.nan, np.nan), True, shapely.Polygon(_BLOB).centroid.coords[0]),  # GEOS centroid
    ],
)
def test_radial_kernel_takes_its_centre_from_the_record(center, about_centroid, want):
    p = _BLOB
    par = RadialParams(
        *center, step=0.1, stop_radius=np.nan, rate=0.1, about_centroid=about_centroid
    )
    d = radial_displacement(p, par)
    # every sample moves 0.1 straight away from the centre
    v = p - np.asarray(want)
    assert_allclose(d, 0.1 * v / np.linalg.norm(v, axis=1)[:, None], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n", [3, 8, 41, 1000])
def test_radial_kernel_about_a_degenerate_ring_uses_the_numpy_mean(n):
    # samples on the x axis: the shoelace area is exactly zero, so the centre is their
    # mean (summed in order, bit for bit as numpy's)
    x = np.random.default_rng(n).normal(size=n) * 10.0
    p = np.c_[x, np.zeros(n)]
    par = RadialParams(np.nan, np.nan, step=0.2, stop_radius=np.nan, rate=0.2, about_centroid=True)
    c = p.mean(axis=0)
    ref = radial_displacement(
        p, RadialParams(float(c[0]), float(c[1]), step=0.2, stop_radius=np.nan, rate=0.2)
    )
    np.testing.assert_array_equal(radial_displacement(p, par), ref)
    assert_allclose(np.linalg.norm(ref, axis=1), 0.2, rtol=1e-12)


def test_walk_kernel_without_smoothing_steps_by_the_draws():
    ang = np.array([0.0, np.pi / 2, np.pi])
    u = np.array([1.0, 0.25, 0.0625])  # radii sqrt(u) = 1, 1/2, 1/4 of the step
    d = walk_displacement(ang, u, WalkParams(step=0.2, sigma=0.0))
    assert_allclose(d, [[0.2, 0.0], [0.0, 0.1], [-0.05, 0.0]], atol=1e-16)


# ------------------------------------------------------- the protocol
class UserRadial:
    """RadialMotion about a fixed centre, written without perimctl (numpy only)."""

    def __init__(self, rate, center):
        self.rate, self.center = rate, np.asarray(center, dtype=float)
        self.max_speed = abs(rate)
        self.is_static = rate == 0

    def displace(self, samples, t, dt, rng):
        v = samples - self.center
        r = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])
        return v / r[:, None] * (self.rate * dt)


class UserNoise:
    """NoisyMotion(StaticMotion(), sigma) written without perimctl: draws the same."""

    max_speed = np.inf
    is_static = False

    def __init__(self, sigma):
        self.sigma = sigma

    def displace(self, samples, t, dt, rng):
        return rng.normal(scale=self.sigma * np.sqrt(dt), size=np.shape(samples))


def _two_circles(motion_a, motion_b, *, steps, dt=0.1):
    a = pc.Perimeter(pc.circle(n=40, center=(-1.5, 0.0)), name="A", degree=3)
    b = pc.Perimeter(pc.circle(n=40, center=(1.5, 0.0)), name="B", degree=3)
    s = pc.PerimeterSet(
        [a, b],
        motions={"A": motion_a, "B": motion_b},
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
        seed=5,
    )
    events = [e for _ in range(steps) for e in s.step(dt)]
    return s, events


def test_a_plain_user_class_is_a_motion_model():
    assert isinstance(UserRadial(0.1, (0.0, 0.0)), MotionModel)
    assert not issubclass(UserRadial, MotionBase)


def test_a_plain_user_class_drives_a_perimeter_set_like_the_builtin():
    # growth about fixed centres until the two circles merge (the set's doctest scene)
    user, _ = _two_circles(UserRadial(0.1, (-1.5, 0.0)), UserRadial(0.1, (1.5, 0.0)), steps=30)
    ref, _ = _two_circles(
        pc.RadialMotion(rate=0.1, center=(-1.5, 0.0)),
        pc.RadialMotion(rate=0.1, center=(1.5, 0.0)),
        steps=30,
    )
    assert list(user.perimeters) == list(ref.perimeters) == ["A", "B"]
    for name in ref.perimeters:
        assert_allclose(
            user.perimeters[name].samples, ref.perimeters[name].samples, rtol=0, atol=1e-12
        )
    assert user.max_boundary_speed == ref.max_boundary_speed == pytest.approx(0.1)


def test_a_random_user_class_draws_from_the_set_generator_like_the_builtin():
    user, ev_user = _two_circles(UserNoise(0.02), UserNoise(0.02), steps=20)
    noisy = pc.NoisyMotion(pc.StaticMotion(), sigma=0.02)
    ref, ev_ref = _two_circles(noisy, noisy, steps=20)
    assert ev_user == ev_ref
    for name in ref.perimeters:
        np.testing.assert_array_equal(user.perimeters[name].samples, ref.perimeters[name].samples)
    assert user.motion_stats == ref.motion_stats


def test_a_user_class_keeps_driving_the_merged_perimeter():
    grow = UserRadial(0.1, (0.0, 0.0))
    s, events = _two_circles(
        pc.RadialMotion(rate=0.1, stop_radius=1.45),
        pc.RadialMotion(rate=0.1, stop_radius=1.45),
        steps=45,
    )
    assert [e.kind for e in events] == ["merge"]
    s2 = pc.PerimeterSet(
        list(s.perimeters.values()),
        motions={"A+B": grow},
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
    )
    before = s2.perimeters["A+B"].area
    s2.step(0.5)
    assert s2.perimeters["A+B"].area > before


class NoDisplace:
    max_speed = 0.0
    is_static = False


class NoSpeed:
    is_static = False

    def displace(self, samples, t, dt, rng):
        return np.zeros_like(samples)


@pytest.mark.parametrize("model", [NoDisplace(), NoSpeed(), lambda p, t, dt, rng: p, "radial"])
def test_a_model_missing_a_member_is_rejected_naming_the_key(model):
    a = pc.Perimeter(pc.circle(n=30), name="X", degree=3)
    assert not isinstance(model, MotionModel)
    with pytest.raises(pc.InputError, match=r"^motions\['X'\]: must be a MotionModel") as err:
        pc.PerimeterSet(
            [a], motions={"X": model}, merge_distance=0.1, split_delta=0.5, fov_area=0.1
        )
    assert "\n" not in str(err.value)


def test_motion_base_defaults_and_abstract_displace():
    class Shift(MotionBase):
        def displace(self, samples, t, dt, rng):
            return np.full(np.shape(samples), dt)

    m = Shift()
    assert isinstance(m, MotionModel)
    assert m.max_speed == np.inf and m.is_static is False

    class Nothing(MotionBase):
        pass

    with pytest.raises(TypeError, match="abstract"):
        Nothing()


def test_composition_with_a_user_model_keeps_the_order():
    user = UserRadial(0.2, (0.0, 0.0))
    radial = pc.RadialMotion(rate=0.1, center=(0.0, 0.0))
    right, left = radial + user, user + radial
    assert isinstance(right, pc.ComposedMotion) and isinstance(left, pc.ComposedMotion)
    assert right.models == (radial, user) and left.models == (user, radial)
    assert left.max_speed == pytest.approx(0.3) and not left.is_static
    p = pc.circle(n=9, radius=2.0)
    assert_allclose(np.linalg.norm(left.displace(p, 0.0, 1.0, None), axis=1), 0.3, rtol=1e-12)
    with pytest.raises(TypeError):
        radial + 1.0
    with pytest.raises(TypeError):
        sum([radial, user])


@pytest.mark.parametrize(
    "model",
    [
        pc.StaticMotion(),
        pc.RandomWalkMotion(speed=0.1),
        pc.RadialMotion(rate=0.1),
        pc.NoisyMotion(pc.StaticMotion(), sigma=0.1),
        pc.MorphMotion(lambda th: 1.0 + 0 * th),
        pc.PinchMotion(speed=0.1),
        pc.ComposedMotion((pc.StaticMotion(),)),
    ],
)
def test_every_builtin_is_a_motion_model(model):
    assert isinstance(model, MotionModel) and isinstance(model, MotionBase)
    d = model.displace(pc.circle(n=11), 0.0, 0.1, np.random.default_rng(0))
    assert d.shape == (11, 2) and np.isfinite(d).all()


class _Shifted(pc.RandomWalkMotion):
    """A subclass that overrides displace: it must be called, not batched."""

    def displace(self, samples, t, dt, rng):
        return super().displace(samples, t, dt, rng) + 0.001


_MIXES = {
    "built-in kinds": [
        pc.RandomWalkMotion(speed=0.05, smooth=3.0),
        pc.NoisyMotion(pc.StaticMotion(), sigma=0.02, smooth=4.0),
        pc.RadialMotion(rate=0.02, stop=30.0),
        pc.RandomWalkMotion(speed=0.03),
        pc.NoisyMotion(pc.StaticMotion(), sigma=0.01),
        pc.RadialMotion(rate=-0.1, center=(1.0, 0.5), stop_radius=0.7, start=0.1),
    ],
    "with models that are called in their turn": [
        pc.NoisyMotion(pc.RandomWalkMotion(speed=0.05), sigma=0.02),
        pc.RandomWalkMotion(speed=0.05, smooth=1.5),
        _Shifted(speed=0.04),
        pc.RadialMotion(rate=0.05) + pc.RandomWalkMotion(speed=0.01),
        pc.PinchMotion(speed=0.1, squeeze=0.05),
        pc.NoisyMotion(pc.StaticMotion(), sigma=0.03, smooth=2.0),
    ],
}


@pytest.mark.parametrize("mix", list(_MIXES), ids=list(_MIXES))
@pytest.mark.parametrize("t", [0.0, 0.5])
def test_batched_displacements_equal_one_call_each_with_the_same_draws(mix, t):
    from perimctl.perimeter.motion import BATCHED_FROM, _displace_all

    models = _MIXES[mix] * 3  # (18 models: batched)
    assert len(models) >= BATCHED_FROM
    rng = np.random.default_rng(11)
    rings = [
        pc.star(n=int(n), center=(3.0 * k, 0.0)) for k, n in enumerate(rng.integers(8, 40, 18))
    ]
    got_rng = np.random.default_rng(5)
    got = _displace_all(models, rings, t, 0.25, got_rng)
    ref_rng = np.random.default_rng(5)
    want = [m.displace(p, t, 0.25, ref_rng) for m, p in zip(models, rings, strict=True)]
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)  # bit-identical, same generator stream
        assert np.signbit(g).tolist() == np.signbit(w).tolist()
    # the generator is left where the one-by-one draws leave it
    assert got_rng.bit_generator.state == ref_rng.bit_generator.state
    assert _displace_all([], [], t, 0.25, np.random.default_rng(5)) == []


@settings(max_examples=40, deadline=None)
@given(
    plan=st.lists(
        st.tuples(
            st.sampled_from([0, 1, 2]),
            st.integers(0, 30),
            st.sampled_from([0.0, 1e-3, 0.05, 2.0]),
        ),
        max_size=12,
    ),
    seed=st.integers(0, 2**32 - 1),
)
def test_compiled_draws_are_numpys_draws_in_order(plan, seed):
    """draw_many from the Generator itself: the numbers and the state NumPy's calls give."""
    from perimctl._kernels.motion import DRAW_NOISE, DRAW_WALK, draw_many

    kinds = np.array([p[0] for p in plan], dtype=np.int64)
    counts = np.array([p[1] for p in plan], dtype=np.int64)
    scales = np.array([p[2] for p in plan])
    n_walk = int(counts[kinds == DRAW_WALK].sum())
    n_noise = int(counts[kinds == DRAW_NOISE].sum())
    ang, u, noise = np.empty(n_walk), np.empty(n_walk), np.empty((n_noise, 2))
    rng = np.random.default_rng(seed)
    draw_many(rng, kinds, counts, scales, ang, u, noise)
    ref = np.random.default_rng(seed)
    want_ang, want_u, want_noise = [], [], []
    for kind, n, sc in plan:  # (the models' own draws, one ring after the other)
        if kind == DRAW_WALK:
            a, r = pc.RandomWalkMotion(speed=1.0)._draw(n, ref)
            want_ang.append(a)
            want_u.append(r)
        elif kind == DRAW_NOISE:
            want_noise.append(ref.normal(scale=sc, size=(n, 2)))
    np.testing.assert_array_equal(ang, np.concatenate([np.empty(0), *want_ang]))
    np.testing.assert_array_equal(u, np.concatenate([np.empty(0), *want_u]))
    np.testing.assert_array_equal(noise, np.concatenate([np.empty((0, 2)), *want_noise]))
    assert rng.bit_generator.state == ref.bit_generator.state
