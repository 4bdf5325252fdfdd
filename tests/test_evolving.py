"""Tests of the evolving perimeter set (Sec. 3.1.3.2-3.1.4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import shapely
from numpy.testing import assert_allclose

import perimctl as pc


def circle_per(name, center, radius=1.0, n=40):
    return pc.Perimeter(pc.circle(n=n, radius=radius, center=center), name=name, degree=3)


def run(s, steps, dt):
    return [e for _ in range(steps) for e in s.step(dt)]


def test_two_growing_circles_merge_exactly_once():
    a, b = circle_per("A", (-1.5, 0.0)), circle_per("B", (1.5, 0.0))
    grow = pc.RadialMotion(rate=0.1, stop_radius=1.45)
    s = pc.PerimeterSet(
        [a, b], motions={"A": grow, "B": grow}, merge_distance=0.2, split_delta=0.6, fov_area=0.5
    )
    events = run(s, 100, 0.1)
    assert [(e.kind, e.before, e.after) for e in events] == [("merge", ("A", "B"), ("A+B",))]
    # gap 1 - 0.2 t reaches the merge distance 0.2 at t = 4 (curve polygons are
    # inscribed in the circles, so never later)
    assert 3.9 - 1e-9 <= events[0].t <= 4.0 + 1e-9
    m = s.perimeters["A+B"]
    assert m.is_simple and shapely.Polygon(m.samples).is_valid
    assert list(s.perimeters) == ["A+B"]
    assert s.motions["A+B"] is grow
    assert_allclose(s.t, 10.0)


def test_pinched_ellipse_splits_exactly_once():
    e = pc.Perimeter(pc.ellipse(n=80, a=2.5, b=1.0), name="E", degree=3)
    pinch = pc.PinchMotion(speed=0.2, squeeze=0.1, width=0.5)
    s = pc.PerimeterSet(
        [e], motions={"E": pinch}, merge_distance=0.3, split_delta=0.6, fov_area=0.5
    )
    events = run(s, 100, 0.1)
    assert [(ev.kind, ev.before, ev.after) for ev in events] == [("split", ("E",), ("E.1", "E.2"))]
    left, right = (s.perimeters[k] for k in ("E.1", "E.2"))
    assert left.polygon.centroid.x < 0 < right.polygon.centroid.x
    assert not left.polygon.intersects(right.polygon)
    assert min(left.area, right.area) > 0.5
    # the simulator can find the piece nearest to a robot among the new ids
    name, cp = s.nearest([3.0, 0.0], among=events[0].after)
    assert name == "E.2" and cp.distance.shape == ()


def test_circle_to_ellipse_to_dumbbell_to_split():
    """Morph circle -> ellipse -> pinched ellipse (composed time windows), then pinch apart."""
    c = pc.Perimeter(pc.circle(n=80, radius=1.5), name="C", degree=3)
    model = (
        pc.MorphMotion(pc.ellipse(n=200, a=2.5, b=1.0), start=0.0, end=4.0)
        + pc.MorphMotion(pc.dumbbell(n=200, a=2.5, b=1.0, pinch=0.5), start=4.0, end=8.0)
        + pc.PinchMotion(speed=0.25, squeeze=0.05, width=0.5, start=8.0)
    )
    s = pc.PerimeterSet(
        [c], motions={"C": model}, merge_distance=0.3, split_delta=0.6, fov_area=0.5
    )
    events = run(s, 160, 0.1)
    assert [ev.kind for ev in events] == ["split"]
    assert events[0].t > 8.0
    assert len(s.perimeters) == 2


def test_static_perimeters_are_not_refitted_and_ids_stable():
    a, b = circle_per("A", (-3.0, 0.0)), circle_per("B", (3.0, 0.0))
    s = pc.PerimeterSet(
        [a, b],
        motions={"B": pc.RandomWalkMotion(speed=0.01, smooth=2.0)},
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
    )
    assert run(s, 20, 0.1) == []
    assert s.perimeters["A"] is a
    assert s.perimeters["B"] is not b
    assert s.perimeters["B"].knot_params is b.knot_params  # refit kept the parametrisation
    assert list(s.perimeters) == ["A", "B"]
    assert s.motion_stats.moves == 20
    with pytest.raises(TypeError):
        s.perimeters["C"] = a  # read-only view


def test_same_seed_same_run():
    def final(seed):
        p = circle_per("A", (0.0, 0.0))
        s = pc.PerimeterSet(
            [p],
            motions={"A": pc.RandomWalkMotion(speed=0.05, smooth=1.5)},
            merge_distance=0.1,
            split_delta=0.6,
            fov_area=0.5,
            seed=seed,
        )
        run(s, 10, 0.1)
        return s.perimeters["A"].samples

    assert_allclose(final(3), final(3), atol=0)
    assert not np.allclose(final(3), final(4))


def test_three_merge_at_once_and_names_stay_unique():
    pers = [circle_per(f"P{k}", (2.1 * k, 0.0)) for k in range(3)]
    s = pc.PerimeterSet(pers, merge_distance=0.2, split_delta=0.6, fov_area=0.5)
    ev = s.step(0.0)  # dt = 0 settles the input
    assert [(e.kind, e.before, e.after) for e in ev] == [
        ("merge", ("P0", "P1", "P2"), ("P0+P1+P2",))
    ]
    assert s.t == 0.0
    s2 = pc.PerimeterSet(
        [
            circle_per("A+B", (0.0, 5.0)),
            circle_per("A", (-1.05, 0.0)),
            circle_per("B", (1.05, 0.0)),
        ],
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
    )
    (e,) = s2.step(0.1)
    assert e.after == ("A+B~2",)
    assert list(s2.perimeters) == ["A+B", "A+B~2"]


@dataclass(frozen=True)
class Twister(pc.MotionModel):
    """Moves sample 0 across the whole ring: always unsafe."""

    def displace(self, samples, t, dt, rng):
        d = np.zeros_like(samples)
        d[0] = -2.0 * samples[0]
        return d


def test_unsafe_steps_are_shrunk_or_rejected_and_counted():
    def make(halvings):
        p = circle_per("A", (0.0, 0.0), n=20)
        return pc.PerimeterSet(
            [p],
            motions={"A": Twister()},
            merge_distance=0.1,
            split_delta=0.6,
            fov_area=0.5,
            max_halvings=halvings,
        )

    s = make(0)  # the full step mirrors sample 0 through the centre: always rejected
    run(s, 5, 0.1)
    assert s.motion_stats == pc.MotionStats(moves=5, shrunk=0, rejected=5)
    assert_allclose(s.perimeters["A"].samples, pc.circle(n=20), atol=1e-15)
    s = make(2)  # half the step pulls sample 0 to the centre: a valid dent
    run(s, 1, 0.1)
    assert s.motion_stats == pc.MotionStats(moves=1, shrunk=1, rejected=0)
    assert_allclose(s.perimeters["A"].samples[0], [0.0, 0.0], atol=1e-15)
    assert shapely.LinearRing(s.perimeters["A"].samples).is_simple


def test_eq_3_2_speed_bound_reported():
    s = pc.PerimeterSet(
        [circle_per("A", (0.0, 0.0))],
        motions={"A": pc.RandomWalkMotion(speed=0.05) + pc.RadialMotion(rate=0.02)},
        merge_distance=0.1,
        split_delta=0.6,
        fov_area=0.5,
    )
    assert s.max_boundary_speed == pytest.approx(0.07)


@pytest.mark.parametrize(
    ("make", "err", "match"),
    [
        (
            lambda: pc.PerimeterSet(
                [circle_per("Out", (0, 0), radius=3.0), circle_per("In", (0.5, 0))],
                merge_distance=0.1,
                split_delta=0.6,
                fov_area=0.5,
            ),
            pc.PerimeterError,
            r"perimeter 'In': lies totally inside perimeter 'Out'",
        ),
        (
            lambda: pc.PerimeterSet(
                [circle_per("A", (0, 0)), circle_per("A", (5, 0))],
                merge_distance=0.1,
                split_delta=0.6,
                fov_area=0.5,
            ),
            pc.InputError,
            "duplicate names",
        ),
        (
            lambda: pc.PerimeterSet(
                [circle_per("A", (0, 0))],
                motions={"Z": pc.StaticMotion()},
                merge_distance=0.1,
                split_delta=0.6,
                fov_area=0.5,
            ),
            pc.InputError,
            "not perimeters",
        ),
        (
            lambda: pc.PerimeterSet(
                [circle_per("A", (0, 0))], merge_distance=1.0, split_delta=0.6, fov_area=0.5
            ),
            pc.InputError,
            "must not exceed split_delta",
        ),
        (
            lambda: pc.PerimeterSet(
                [circle_per("A", (0, 0))], merge_distance=0.1, split_delta=0.6, fov_area=-1
            ),
            pc.InputError,
            "fov_area",
        ),
        (
            lambda: pc.PerimeterSet(
                [circle_per("A", (0, 0))], merge_distance=0.1, split_delta=0.6, fov_area=1
            ).step(-0.1),
            pc.InputError,
            "dt",
        ),
    ],
)
def test_bad_set_input(make, err, match):
    with pytest.raises(err, match=match):
        make()


@dataclass(frozen=True)
class Squeezer(pc.MotionModel):
    """Moves sample 0 most of the way toward sample 1 (uneven spacing)."""

    def displace(self, samples, t, dt, rng):
        d = np.zeros_like(samples)
        d[0] = 0.9 * (samples[1] - samples[0])
        return d


def test_looping_refit_is_reparametrised():
    per = pc.Perimeter(pc.circle(n=40), name="A", degree=20)
    moved = per.samples.copy()
    moved[0] += 0.9 * (moved[1] - moved[0])
    assert not per.refit(moved).is_simple  # the fixed parametrisation loops at degree 20
    s = pc.PerimeterSet(
        [per], motions={"A": Squeezer()}, merge_distance=0.01, split_delta=0.6, fov_area=0.5
    )
    s.step(0.1)
    new = s.perimeters["A"]
    assert new.is_simple and new.knot_params is not per.knot_params
    assert s.motion_stats == pc.MotionStats(moves=1, shrunk=0, rejected=0, reparametrised=1)
    assert_allclose(new.samples[0], moved[0], atol=1e-15)


def test_merge_closing_a_ring_absorbs_the_enclosed_perimeter():
    outer = shapely.Point(0, 0).buffer(3.0, quad_segs=16)
    ring = outer.difference(shapely.Point(0, 0).buffer(2.0, quad_segs=16))
    c_shape = ring.difference(shapely.box(2.5 - 1.0, -0.3, 3.5, 0.3))  # cut a gap at angle 0
    c_ring = shapely.get_coordinates(shapely.segmentize(c_shape.exterior, 0.3))[:-1]
    bar = np.array([[1.9, -0.2], [3.1, -0.2], [3.1, 0.2], [1.9, 0.2]])  # fills the gap
    bar = np.vstack([np.linspace(bar[k], bar[(k + 1) % 4], 4, endpoint=False) for k in range(4)])
    inner = pc.circle(n=30, radius=0.5)
    pers = [
        pc.Perimeter(c_ring, name="C", degree=3),
        pc.Perimeter(inner, name="I", degree=3),
        pc.Perimeter(bar, name="B", degree=1),
    ]
    s = pc.PerimeterSet(pers, merge_distance=0.2, split_delta=0.6, fov_area=0.5)
    (e,) = s.step(0.0)
    assert e.kind == "merge" and set(e.before) == {"C", "I", "B"}
    assert e.before == ("C", "I", "B") and e.after == ("C+I+B",)
    assert list(s.perimeters) == ["C+I+B"]
    assert s.perimeters["C+I+B"].contains(np.zeros(2))


@pytest.mark.parametrize(("excess", "t_merge"), [(1e-12, 9.0), (-1e-12, 9.25)])
def test_merge_at_the_threshold(excess, t_merge):
    # radius 1.5 + 0.05 t, centres 4.4 apart: the gap 1.4 - 0.1 t is 0.5 at t = 9 (up to
    # the rounding of the motion and of GEOS, far below 1e-12): a threshold just above
    # it merges at t = 9, one just below at the next step
    g = pc.RadialMotion(rate=0.05)
    pers = [
        pc.Perimeter(pc.circle(n=40, radius=1.5, center=(x, 0.0)), name=k, degree=20)
        for k, x in (("L", -2.2), ("R", 2.2))
    ]
    s = pc.PerimeterSet(
        pers,
        motions={"L": g, "R": g},
        merge_distance=0.5 + excess,
        split_delta=1.0,
        fov_area=0.5,
    )
    events = run(s, 40, 0.25)
    assert [(e.t, e.kind, e.after) for e in events][:1] == [(t_merge, "merge", ("L+R",))]


@pytest.mark.parametrize(("dt", "steps"), [(0.05, 181), (0.1, 90), (0.25, 36)])
def test_time_does_not_accumulate_rounding(dt, steps):
    s = pc.PerimeterSet(
        [circle_per("A", (0.0, 0.0))], merge_distance=0.1, split_delta=0.5, fov_area=0.1
    )
    run(s, steps, dt)
    assert s.t == steps * dt  # one rounding, not `steps` of them
    s.step(0.0)
    assert s.t == steps * dt
    s.step(0.5)
    assert s.t == steps * dt + 0.5


def test_growing_merged_circles_do_not_flap():
    # the merged peanut keeps growing: gaps open in its waist, but the lobes grow
    # towards each other, so a split would be merged back at once (it was: split at
    # t = 20.0, merge at 20.25, split at 36.25, ...). Exactly one event: the merge.
    g = pc.RadialMotion(rate=0.05)
    pers = [
        pc.Perimeter(pc.circle(n=40, radius=1.5, center=(x, 0.0)), name=k, degree=20)
        for k, x in (("L", -2.23), ("R", 2.23))
    ]
    s = pc.PerimeterSet(
        pers, motions={"L": g, "R": g}, merge_distance=0.5, split_delta=0.5, fov_area=np.pi
    )
    events = run(s, 160, 0.25)
    assert [(e.t, e.kind, e.before, e.after) for e in events] == [
        (9.75, "merge", ("L", "R"), ("L+R",))
    ]
    assert len(pc.find_gaps(s.perimeters["L+R"].samples, delta=0.5)) >= 2  # gaps did open


def test_initial_perimeter_with_looping_curve_is_rejected(looping_box_ring):
    ring = looping_box_ring
    per = pc.Perimeter(ring, name="Box", degree=20)
    assert not per.is_simple
    with pytest.raises(pc.PerimeterError, match=r"'Box'.*curve self-intersects"):
        pc.PerimeterSet([per], merge_distance=0.1, split_delta=0.5, fov_area=0.1)


@pytest.mark.parametrize(
    ("max_refine", "events", "refined", "vetoed"), [(4, 1, 1, 0), (0, 0, 0, 1)]
)
def test_looping_split_piece_is_refined_or_the_split_vetoed(max_refine, events, refined, vetoed):
    from test_split import lobes

    per = pc.Perimeter(lobes([(-1.6, 0.0), (1.6, 0.0)], n=40), name="P", degree=20)
    assert per.is_simple
    plain = pc.split_perimeter(per, delta=0.8, fov_area=1.0, fill_spacing=0.1)
    assert not all(q.is_simple for q in plain)  # a degree-20 piece loops
    s = pc.PerimeterSet(
        [per],
        merge_distance=0.3,
        split_delta=0.8,
        fov_area=1.0,
        fill_spacing=0.1,
        max_refine=max_refine,
    )
    assert len(s.step(0.0)) == events
    assert (s.motion_stats.refined, s.motion_stats.vetoed) == (refined, vetoed)
    assert all(q.is_simple for q in s.perimeters.values())


# ------------------------------------------------------------------ copy
def _noisy_pair(seed=5):
    a, b = circle_per("A", (-1.25, 0.0)), circle_per("B", (1.25, 0.0))
    walk = pc.RandomWalkMotion(speed=0.05, smooth=1.5) + pc.RadialMotion(rate=0.1)
    noise = pc.NoisyMotion(pc.RadialMotion(rate=0.1), sigma=0.01, smooth=2.0)
    return pc.PerimeterSet(
        [a, b],
        motions={"A": walk, "B": noise},
        merge_distance=0.2,
        split_delta=0.6,
        fov_area=0.5,
        seed=seed,
    )


def _state(s):
    return (
        s.t,
        s.events,
        s.motion_stats,
        {n: p.samples.tobytes() for n, p in s.perimeters.items()},
        dict(s.motions),
    )


def test_copy_evolves_exactly_like_the_original_and_is_independent():
    s = _noisy_pair()
    run(s, 3, 0.1)
    c = s.copy()
    assert _state(c) == _state(s)
    ref = _noisy_pair()
    run(ref, 3, 0.1)
    run(c, 40, 0.1)  # the copy advances; the original must not
    assert _state(s) == _state(ref)
    run(s, 40, 0.1)
    assert _state(c) == _state(s)
    assert [e.kind for e in s.events] == ["merge"]
    assert (c.merge_distance, c.split_delta, c.fov_area) == (0.2, 0.6, 0.5)


def test_containment_needs_nested_bounding_boxes_and_the_exact_test():
    # a C-shaped perimeter whose bounding box holds a circle that lies outside it
    th = np.linspace(0.35 * np.pi, 1.65 * np.pi, 60)
    outer = np.c_[3 * np.cos(th), 3 * np.sin(th)]
    inner = np.c_[2 * np.cos(th[::-1]), 2 * np.sin(th[::-1])]
    c_shape = pc.Perimeter(np.vstack((outer, inner)), name="C", degree=1)
    small = circle_per("S", (2.0, 0.0), radius=0.4)
    s = pc.PerimeterSet([c_shape, small], merge_distance=0.1, split_delta=0.5, fov_area=0.1)
    assert list(s.perimeters) == ["C", "S"]
    inside = circle_per("I", (-2.5, 0.0), radius=0.2)
    with pytest.raises(pc.PerimeterError, match=r"'I': lies totally inside perimeter 'C'"):
        pc.PerimeterSet([c_shape, inside], merge_distance=0.1, split_delta=0.5, fov_area=0.01)


def test_a_non_finite_motion_step_raises_a_named_error():
    """A model that returns NaN must not be counted as a 'rejected' step silently."""

    class Broken(pc.RandomWalkMotion):
        def displace(self, samples, t, dt, rng):
            d = super().displace(samples, t, dt, rng)
            if t >= 0.2:
                d = d.copy()
                d[3, 0] = np.nan
            return d

    a = pc.Perimeter(pc.circle(n=30), name="A", degree=3)
    s = pc.PerimeterSet(
        [a], motions={"A": Broken(speed=0.1)}, merge_distance=0.1, split_delta=0.5, fov_area=0.1
    )
    s.step(0.1)
    s.step(0.1)
    with pytest.raises(pc.PerimeterError, match=r"perimeter 'A'.*non-finite displacement"):
        s.step(0.1)
    assert s.motion_stats.rejected == 0


def test_nonzero_displacements_equal_np_any_per_perimeter():
    from perimctl.perimeter.evolving import _nonzero

    per = pc.Perimeter(pc.circle(n=12), degree=3)
    z = np.zeros((12, 2))
    one = z.copy()
    one[11, 1] = -1e-300
    nan = z.copy()
    nan[0, 0] = np.nan
    ds = [z, one, nan, z, 0.5 + z]
    drawn = [("P", per, d) for d in ds]
    want = [bool(np.any(d)) for d in ds]
    assert want == [False, True, True, False, True]
    assert _nonzero(drawn) == want
    assert _nonzero([*drawn, ("P", per, z.tolist())]) == [*want, False]  # (not an array)
    assert _nonzero([]) == []


def test_stacked_moves_equal_the_sums_and_tests_of_each_ring():
    from perimctl.perimeter.evolving import _nonzero, _stacked

    pers = [pc.Perimeter(pc.circle(n=n, center=(3.0 * n, 0.0)), degree=3) for n in (12, 9, 15)]
    rng = np.random.default_rng(4)
    ds = [rng.normal(size=(12, 2)), np.zeros((9, 2)), rng.normal(size=(15, 2)).astype(np.float32)]
    drawn = [("P", p, d) for p, d in zip(pers, ds, strict=True)]
    moved, starts, nonzero, finite = _stacked(drawn)
    assert starts == [0, 12, 21, 36] and finite
    assert nonzero == _nonzero(drawn) == [True, False, True]
    for k, (p, d) in enumerate(zip(pers, ds, strict=True)):
        np.testing.assert_array_equal(moved[starts[k] : starts[k + 1]], p.samples + d)
    ds[1][4, 1] = np.inf
    assert _stacked(drawn)[2:] == ([True, True, True], False)
    assert _stacked([*drawn, ("P", pers[0], ds[0].tolist())]) is None  # (not all arrays)
    assert _stacked([]) is None


class _StillOrBroken(pc.RandomWalkMotion):
    """A walk that stands still at t = 0.1 s and is non-finite from t = 0.3 s."""

    def displace(self, samples, t, dt, rng):
        d = super().displace(samples, t, dt, rng)
        if abs(t - 0.1) < 1e-9:
            return np.zeros_like(d)
        if t > 0.25:
            d = d.copy()
            d[0, 0] = np.nan
        return d


@pytest.mark.parametrize("stacked", [True, False])
def test_a_step_of_stacked_rings_equals_the_step_ring_by_ring(monkeypatch, stacked):
    """Every ring moving, some standing still, a non-finite step: the stacked sums give
    the same sets as the sums of each ring (the path without them)."""
    from perimctl.perimeter import evolving

    def make():
        pers = [circle_per(f"P{i}", (3.0 * i, 0.0)) for i in range(3)]
        motions = {"P0": pc.RandomWalkMotion(speed=0.1), "P1": _StillOrBroken(speed=0.1),
                   "P2": pc.RadialMotion(rate=0.05)}  # fmt: skip
        return pc.PerimeterSet(
            pers, motions=motions, merge_distance=0.1, split_delta=0.5, fov_area=0.1, seed=3
        )

    ref = make()
    with monkeypatch.context() as m:
        m.setattr(evolving, "_stacked", lambda drawn: None)
        ref_steps = [ref.step(0.1) for _ in range(3)]
    s = make()
    if not stacked:
        monkeypatch.setattr(evolving, "_stacked", lambda drawn: None)
    steps = [s.step(0.1) for _ in range(3)]
    assert steps == ref_steps
    for name, per in s.perimeters.items():
        np.testing.assert_array_equal(per.samples, ref.perimeters[name].samples)
        np.testing.assert_array_equal(
            per.calculated_samples, ref.perimeters[name].calculated_samples
        )
    assert s.motion_stats == ref.motion_stats
    with pytest.raises(pc.PerimeterError, match=r"perimeter 'P1'.*non-finite displacement"):
        s.step(0.1)


@pytest.mark.parametrize("max_refine", [0, 4])
def test_looping_merge_is_refined_or_raises(max_refine):
    """A dense and a sparse circle bridged by sparse fill samples: the degree-20 fit of the
    merged ring loops. With refinement rounds it is refitted with intermediate samples
    (counted); without, the merge can be neither made nor skipped, so it raises."""
    a = pc.Perimeter(pc.circle(n=200, radius=1.0, center=(-1.125, 0.0)), name="A", degree=20)
    b = pc.Perimeter(pc.circle(n=30, radius=1.0, center=(1.125, 0.0)), name="B", degree=20)
    s = pc.PerimeterSet(
        [a, b],
        merge_distance=0.3,
        split_delta=2.0,
        fov_area=0.1,
        fill_spacing=2.0,
        max_refine=max_refine,
    )
    if max_refine == 0:
        with pytest.raises(pc.PerimeterError, match=r"'A\+B'.*self-intersects even after 0"):
            s.step(0.0)
        return
    events = s.step(0.0)
    assert [(e.kind, e.before, e.after) for e in events] == [("merge", ("A", "B"), ("A+B",))]
    assert s.motion_stats.refined == 1
    assert s.perimeters["A+B"].is_simple


@pytest.mark.parametrize("threads", [1, 2])
def test_refit_threads_give_bit_identical_sets(threads):
    # 40 moving perimeters: the automatic setting is threaded; 1 is serial, 2 threaded
    pers = [
        pc.Perimeter(pc.circle(n=30, radius=0.5, center=(2.0 * (i % 8), 2.0 * (i // 8))),
                     name=f"P{i}", degree=7)
        for i in range(40)
    ]  # fmt: skip
    walk = pc.RandomWalkMotion(speed=0.05)
    kw = dict(merge_distance=0.1, split_delta=0.5, fov_area=0.05, seed=3)
    auto = pc.PerimeterSet(pers, motions={p.name: walk for p in pers}, **kw)
    fixed = pc.PerimeterSet(
        pers, motions={p.name: walk for p in pers}, refit_threads=threads, **kw
    ).copy()
    assert auto.refit_threads is None and fixed.refit_threads == threads  # copy keeps it
    for _ in range(4):
        auto.step(0.2)
        fixed.step(0.2)
    for name, p in auto.perimeters.items():
        q = fixed.perimeters[name]
        assert (p.samples == q.samples).all() and (p.spline.c == q.spline.c).all()
        assert (p.calculated_samples == q.calculated_samples).all()


@pytest.mark.parametrize("bad", [0, 1.5, "2"])
def test_refit_threads_must_be_a_positive_integer(bad):
    a = pc.Perimeter(pc.circle(n=30), name="A", degree=3)
    with pytest.raises(pc.InputError, match="refit_threads"):
        pc.PerimeterSet([a], merge_distance=0.1, split_delta=0.5, fov_area=0.1, refit_threads=bad)


def test_a_prepared_refit_pack_serves_the_first_update_of_every_copy():
    def make():
        pers = [circle_per(f"P{i}", (3.0 * i, 0.0)) for i in range(3)]
        motions = {"P0": pc.RandomWalkMotion(speed=0.1), "P2": pc.RadialMotion(rate=0.05)}
        return pc.PerimeterSet(
            pers, motions=motions, merge_distance=0.1, split_delta=0.5, fov_area=0.1, seed=2
        )

    s = make()
    s._prepare_refit()
    pack = s._refit_pack
    assert pack is not None and list(pack.bases) == [
        s.perimeters[n]._basis for n in ("P0", "P2")
    ]  # the moving perimeters, in set order (P1 is static)
    ref = make()  # (packs at its first update)
    for c in (s.copy(), s.copy()):
        c.step(0.1)
        assert c._refit_pack is pack  # reused, not rebuilt
    s.step(0.1)
    ref.step(0.1)
    for name, per in s.perimeters.items():
        np.testing.assert_array_equal(per.samples, ref.perimeters[name].samples)
        np.testing.assert_array_equal(
            per.calculated_samples, ref.perimeters[name].calculated_samples
        )
