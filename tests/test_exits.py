"""Exit points, visited samples, Eq. 3.27 and the Experiment 3 swap sequence."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.distance import cdist

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle as C


def _pieces():
    # Experiment 3 after the split: a smaller left piece, a larger right piece, 0.3 m apart
    return C("L", (-1.2, 0.0), 1.0, n_knots=24), C("R", (1.6, 0.0), 1.5, n_knots=36)


# -- exit points ------------------------------------------------------------------------------


def test_exit_points_of_two_circles():
    L, R = _pieces()
    t = pc.exit_points([L, R])
    (e,) = t.pairs
    assert (e.perimeter_a, e.index_a, e.perimeter_b, e.index_b) == ("L", 0, "R", 18)
    assert_allclose(e.distance, 0.3, atol=1e-12)
    assert_allclose(t.coordinates([L, R])[0], [[-0.2, 0.0], [0.1, 0.0]], atol=1e-12)
    assert e.other("L") == "R" and t.exits_at("R", 18) == (e,) and t.exits_at("R", 17) == ()
    assert t.between("R", "L") is e


def test_three_perimeters_give_three_pairs_matching_brute_force():
    pers = [C("a", (0, 0), 1.0, 20), C("b", (3.5, 0.5), 1.2, 30), C("c", (1.0, 4.0), 0.8, 16)]
    t = pc.exit_points(pers)
    assert [(e.perimeter_a, e.perimeter_b) for e in t.pairs] == [("a", "b"), ("a", "c"), ("b", "c")]
    for e in t.pairs:
        sa = next(p for p in pers if p.name == e.perimeter_a).samples
        sb = next(p for p in pers if p.name == e.perimeter_b).samples
        D = cdist(sa, sb)
        assert_allclose(e.distance, D.min(), rtol=1e-12)
        assert_allclose(D[e.index_a, e.index_b], D.min(), rtol=1e-12)
    assert len(t.of("b")) == 2


def test_coordinates_follow_the_deformation_and_refuse_new_knot_vectors():
    L, R = _pieces()
    t = pc.exit_points([L, R])
    # same knot count, perimeters moved and rotated: stored indices still used
    L2 = C("L", (-1.5, 0.3), 1.1, n_knots=24, phase=0.01)
    R2 = C("R", (1.9, -0.2), 1.4, n_knots=36, phase=-0.02)
    xy = t.coordinates([L2, R2])
    assert_allclose(xy[0], [L2.samples[0], R2.samples[18]], atol=1e-12)
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': has 30 knot samples.*for 36"):
        t.coordinates([L2, C("R", (1.9, 0), 1.4, n_knots=30)])
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is gone; recompute"):
        t.coordinates([L2])
    with pytest.raises(pc.AllocationError, match=r"perimeter 'Q': is not in this exit-point"):
        t.of("Q")
    assert t.updated([L2, R2]) is t
    fresh = t.updated([L2, C("R", (1.9, 0), 1.4, n_knots=30)])
    assert fresh is not t and fresh.sample_counts == (("L", 24), ("R", 30))


def test_plot_returns_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    L, R = _pieces()
    ax = pc.exit_points([L, R]).plot([L, R])
    assert ax.get_title() == "exit points" and len(ax.lines) == 3
    plt.close(ax.figure)


@settings(max_examples=30, deadline=None)
@given(
    a=st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=30),
    b=st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=30),
)
def test_closest_sample_pair_is_the_global_minimum(a, b):
    i, j, dist = pc.closest_sample_pair(a, b)
    D = cdist(np.array(a), np.array(b))
    assert_allclose(dist, D.min(), rtol=1e-12, atol=1e-12)
    assert_allclose(D[i, j], D.min(), rtol=1e-12, atol=1e-12)


def test_real_perimeters_if_available():
    Perimeter = getattr(pc, "Perimeter", None)
    if Perimeter is None:
        pytest.skip("perimctl.Perimeter not available yet")
    L = Perimeter(pc.circle(n=24, radius=1.0, center=(-1.2, 0.0)), name="L", degree=3)
    R = Perimeter(pc.circle(n=36, radius=1.5, center=(1.6, 0.0)), name="R", degree=3)
    t = pc.exit_points([L, R])
    (e,) = t.pairs
    assert_allclose(e.distance, 0.3, atol=1e-9)
    assert_allclose(t.coordinates([L, R])[0], [L.samples[e.index_a], R.samples[e.index_b]])


# -- visited samples and Eq. 3.27 ---------------------------------------------------------------


def test_visiting_marks_the_arc_and_a_full_lap_resets():
    v = pc.VisitedSamples.start("A", 8, index=6)
    v = v.advance(1)  # 6, 7, 0, 1
    assert v.visited_indices == (0, 1, 6, 7) and v.last == 1
    v = v.advance(5)  # 1..5 -> all visited -> lap
    assert v.laps == 1 and v.visited_indices == (5,)
    back = v.advance(4)  # one step backwards (7 forward steps > max_jump): only 4 marked
    assert back.visited_indices == (4, 5)
    cw = v.advance(3, direction=-1)  # clockwise 5, 4, 3
    assert cw.visited_indices == (3, 4, 5)
    with pytest.raises(pc.AllocationError, match=r"perimeter 'A': has no knot sample 8"):
        v.advance(8)
    assert not v.mask.flags.writeable


def test_unvisited_length_arc_form_and_printed_form():
    c = C("A", radius=1.0, n_knots=8)
    seg = 2 * np.pi / 8
    chord = lambda k: 2 * np.sin(k * np.pi / 8)  # noqa: E731
    v = pc.VisitedSamples.start("A", 8, index=0).advance(2)  # 0, 1, 2 contiguous
    assert_allclose(v.unvisited_length(c), 2 * np.pi - 2 * seg, rtol=1e-12)
    assert_allclose(v.unvisited_length(c, rule="printed"), c.polyline_length - 2 * chord(1))
    # non-contiguous {0, 1, 4}: the arc form counts only 0-1; printed also the 1-4 jump
    gap = pc.VisitedSamples("A", np.isin(np.arange(8), [0, 1, 4]), last=4)
    assert_allclose(gap.unvisited_length(c), 2 * np.pi - seg, rtol=1e-12)
    printed = gap.unvisited_length(c, rule="printed")
    assert_allclose(printed, c.polyline_length - chord(1) - chord(3), rtol=1e-12)
    assert printed < gap.unvisited_length(c) - 1.0  # the jump (1.85 m) is wrongly subtracted
    with pytest.raises(pc.AllocationError, match=r"perimeter 'B': is not the tracked 'A'"):
        v.unvisited_length(C("B", n_knots=8))
    with pytest.raises(pc.AllocationError, match=r"has 6 knot samples, the visited set has 8"):
        v.unvisited_length(C("A", n_knots=6))


def test_unvisited_length_pure_function():
    assert pc.unvisited_length([1.0] * 6, [1, 1, 1, 0, 1, 0]) == 4.0
    assert pc.unvisited_length([1.0] * 4, [1, 1, 1, 1]) == 0.0
    assert pc.unvisited_length([2.0, 1.0], [1, 0], total=3.0) == 3.0
    with pytest.raises(pc.AllocationError, match=r"visited: must have the shape"):
        pc.unvisited_length([1.0, 1.0], [1, 0, 1])


# -- swap decision --------------------------------------------------------------------------------


@pytest.mark.parametrize("Lu", [0.0, 0.5, 3.0, 6.0])
def test_own_value_does_not_depend_on_the_unvisited_length(Lu):
    d = pc.swap_decision(Lu, 10.0, 1.0, n_own=2, n_other=0, v_max=0.5)
    assert d.own_efficiency == 0.5 / 2  # t_t = 0: v / N, whatever L_unvisited is
    assert_allclose(d.other_efficiency, 0.5 * 10 / 11, rtol=1e-14)
    assert d.swap


@pytest.mark.parametrize(
    ("n_own", "n_other", "team", "swap"),
    [
        (3, 1, "shared", True),
        (2, 2, "shared", False),
        (4, 0, "shared", True),
        (1, 3, "shared", False),
        (3, 1, "printed", False),  # printed: C_e grows with N, the crowded side keeps robots
        (1, 3, "printed", True),  # ... and the lone robot joins the crowd
    ],
)
def test_swap_rule_by_team_sizes(n_own, n_other, team, swap):
    d = pc.swap_decision(4.0, 3 * np.pi, 0.3, n_own=n_own, n_other=n_other, v_max=0.5, team=team)
    assert d.swap is swap


def test_swap_decision_bad_input():
    with pytest.raises(pc.AllocationError, match=r"n_own: must be an integer >= 1"):
        pc.swap_decision(1.0, 2.0, 0.1, n_own=0, n_other=0, v_max=1.0)
    with pytest.raises(pc.AllocationError, match=r"n_other: must be an integer >= 0"):
        pc.swap_decision(1.0, 2.0, 0.1, n_own=1, n_other=-1, v_max=1.0)
    with pytest.raises(pc.AllocationError, match=r"own_unvisited_length: must be finite"):
        pc.swap_decision(np.nan, 2.0, 0.1, n_own=1, n_other=0, v_max=1.0)
    with pytest.raises(pc.AllocationError, match=r"v_max: must be a finite positive"):
        pc.swap_decision(1.0, 2.0, 0.1, n_own=1, n_other=0, v_max=-1.0)


def test_decide_swap_only_at_exit_points():
    L, R = _pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=5)
    assert pc.decide_swap(v, L.samples[5], [L, R], t, {"L": 3, "R": 1}, v_max=0.5) is None
    v0 = v.advance(0)
    d = pc.decide_swap(v0, L.samples[0], [L, R], t, {"L": 3, "R": 1}, v_max=0.5)
    assert d.swap and d.other_perimeter == "R" and d.entry_index == 18
    assert_allclose(d.other_distance, 0.3, atol=1e-12)


# -- Experiment 3: scripted swap sequence ---------------------------------------------------------


def _run_experiment3(start, team, steps=240):
    L, R = _pieces()
    pers = [L, R]
    by_id = {"L": L, "R": R}
    table = pc.exit_points(pers)
    robots = [pc.VisitedSamples.start(p, len(by_id[p].samples), index=i) for p, i in start]
    history, swaps = [], []
    for step in range(steps):
        for k, v in enumerate(robots):
            v = robots[k] = v.advance((v.last + 1) % v.n_samples)  # one knot CCW per step
            counts = Counter(r.perimeter for r in robots)
            pos = by_id[v.perimeter].samples[v.last]
            dec = pc.decide_swap(v, pos, pers, table, dict(counts), v_max=0.5, team=team)
            if dec is not None and dec.swap:
                n_new = len(by_id[dec.other_perimeter].samples)
                v = pc.VisitedSamples.start(dec.other_perimeter, n_new, index=dec.entry_index)
                swaps.append((step, k, dec.own_perimeter, dec.other_perimeter))
            robots[k] = v
        history.append(Counter(r.perimeter for r in robots))
    return history, swaps


@pytest.mark.parametrize(
    "start",
    [
        [("L", 3), ("L", 11), ("L", 19), ("R", 5)],  # three on the left piece, one on the right
        [("R", 2), ("R", 11), ("R", 20), ("R", 29)],  # all four on the right piece
        [("L", 1), ("L", 7), ("L", 13), ("L", 20)],  # all four on the left piece
    ],
)
def test_experiment_3_robots_end_two_per_piece(start):
    history, swaps = _run_experiment3(start, "shared")
    assert history[-1] == Counter({"L": 2, "R": 2})
    # it settles: no swap in the last 3/4 of the run, and never more than needed
    assert all(h == Counter({"L": 2, "R": 2}) for h in history[60:])
    n_left = sum(p == "L" for p, _ in start)
    assert len(swaps) == abs(n_left - 2)


def test_experiment_3_with_printed_eq_3_7_everybody_crowds_one_piece():
    history, swaps = _run_experiment3([("L", 3), ("L", 11), ("L", 19), ("R", 5)], "printed")
    assert history[-1] == Counter({"L": 4})
    assert swaps and swaps[0][2:] == ("R", "L")


# -- fast paths: indexed table, batched exit points, AllocationCache ------------------------------


def _reference_exit_points(pers):
    """The per-pair definition: one k-d tree query of a's samples per pair (a, b), a < b."""
    from scipy.spatial import cKDTree

    out = []
    for a in range(len(pers)):
        for b in range(a + 1, len(pers)):
            dist, j = cKDTree(pers[b].samples).query(pers[a].samples)
            i = int(np.argmin(dist))
            out.append((pers[a].name, i, pers[b].name, int(j[i]), float(dist[i])))
    return out


def _random_circles(seed, n, *, grid=False):
    rng = np.random.default_rng(seed)
    pers = []
    for k in range(n):
        c = (10.0 * (k % 4), 10.0 * (k // 4)) if grid else tuple(rng.uniform(-20, 20, 2))
        pers.append(
            C(
                f"P{k}",
                c,
                float(rng.uniform(0.5, 3.0)),
                int(rng.integers(3, 40)),
                phase=float(rng.uniform(0, 1)),
            )
        )
    return pers


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 9), grid=st.booleans())
def test_batched_exit_points_equal_the_per_pair_definition(seed, n, grid):
    pers = _random_circles(seed, n, grid=grid)
    t = pc.exit_points(pers)
    got = [(e.perimeter_a, e.index_a, e.perimeter_b, e.index_b, e.distance) for e in t.pairs]
    assert got == _reference_exit_points(pers)  # identical, distances bit for bit


def test_batched_exit_points_break_ties_like_the_definition():
    # equal circles on a grid with equal phases: many exactly tied sample distances
    pers = [C(f"Q{k}", (4.0 * (k % 3), 4.0 * (k // 3)), 1.0, 8) for k in range(6)]
    got = [
        (e.perimeter_a, e.index_a, e.perimeter_b, e.index_b, e.distance)
        for e in pc.exit_points(pers).pairs
    ]
    assert got == _reference_exit_points(pers)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 8))
def test_table_lookups_equal_the_linear_scans(seed, n):
    pers = _random_circles(seed, n)
    t = pc.exit_points(pers)
    for p in pers:
        name = p.name
        scan = tuple(e for e in t.pairs if name in (e.perimeter_a, e.perimeter_b))
        assert t.of(name) == scan
        for i in range(len(p.samples)):
            at = tuple(e for e in scan if e.index_on(name) == i)
            assert t.exits_at(name, i) == at
            assert t.is_exit(name, i) is bool(at)
        for q in pers:
            if q is not p:
                e = t.between(name, q.name)
                assert {e.perimeter_a, e.perimeter_b} == {name, q.name}


def _decisions(pers, table, counts, cache, *, as_mapping, unvisited, rng):
    out = []
    by_name = {p.name: p for p in pers}
    for p in pers:
        n = len(p.samples)
        for j in range(n):
            if not table.is_exit(p.name, j):
                continue
            v = pc.VisitedSamples.start(p.name, n, index=int(rng.integers(n))).advance(j)
            pos = p.samples[j] + rng.normal(0, 0.05, 2)
            arg = by_name if as_mapping else list(pers)
            out.append(
                (
                    pc.decide_swap(v, pos, list(pers), table, counts, v_max=0.5),
                    pc.decide_swap(
                        v, pos, arg, table, counts, v_max=0.5, cache=cache, unvisited=unvisited
                    ),
                )
            )
    return out


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 7),
    as_mapping=st.booleans(),
    unvisited=st.booleans(),
)
def test_cached_decide_swap_equals_the_plain_call(seed, n, as_mapping, unvisited):
    rng = np.random.default_rng(seed)
    pers = _random_circles(seed, n)
    table = pc.exit_points(pers)
    counts = {p.name: int(rng.integers(1, 4)) for p in pers if rng.random() < 0.8}  # 1..3 or none
    cache = pc.AllocationCache()
    for _ in range(2):  # second round: everything from the cache
        for plain, fast in _decisions(
            pers, table, counts, cache, as_mapping=as_mapping, unvisited=unvisited, rng=rng
        ):
            if unvisited:
                assert fast == plain
            else:
                assert fast.own_unvisited_length is None
                assert (
                    dataclasses.replace(fast, own_unvisited_length=plain.own_unvisited_length)
                    == plain
                )


def test_cache_is_not_stale_after_a_refit():
    Perimeter = pc.Perimeter
    a = Perimeter(pc.circle(n=30, radius=1.0, center=(0.0, 0.0)), name="A", degree=5)
    b = Perimeter(pc.circle(n=30, radius=1.0, center=(3.0, 0.0)), name="B", degree=5)
    table = pc.exit_points([a, b])
    cache = pc.AllocationCache()
    seg = cache.knot_segment_lengths(a)
    assert_allclose(seg, pc.knot_segment_lengths(a), rtol=0, atol=0)
    v = pc.VisitedSamples.start("A", 30, index=28).advance(2)
    j = table.between("A", "B").index_a
    v = v.advance(j)
    first = pc.decide_swap(
        v, a.samples[j], {"A": a, "B": b}, table, {"A": 2}, v_max=0.5, cache=cache
    )
    # a refit: a NEW object under the same name, 20 % larger
    a2 = a.refit(a.samples * 1.2)
    assert a2.name == "A" and a2 is not a
    seg2 = cache.knot_segment_lengths(a2)
    assert_allclose(seg2, pc.knot_segment_lengths(a2), rtol=0, atol=0)
    assert_allclose(seg2, 1.2 * seg, rtol=1e-9)  # not the old object's lengths
    after = pc.decide_swap(
        v, a2.samples[j], {"A": a2, "B": b}, table, {"A": 2}, v_max=0.5, cache=cache
    )
    plain = pc.decide_swap(v, a2.samples[j], [a2, b], table, {"A": 2}, v_max=0.5)
    assert after == plain and after != first
    assert_allclose(after.own_unvisited_length, v.unvisited_length(a2), rtol=0, atol=0)
    # the check follows the objects too: a refit with another knot count is refused
    bad = Perimeter(pc.circle(n=24, radius=1.0, center=(3.0, 0.0)), name="B", degree=5)
    with pytest.raises(pc.AllocationError, match=r"perimeter 'B': has 24 knot samples"):
        pc.decide_swap(
            v, a2.samples[j], {"A": a2, "B": bad}, table, {"A": 2}, v_max=0.5, cache=cache
        )


def test_cache_stays_small_and_prunes():
    cache = pc.AllocationCache()
    pers = _random_circles(3, 4)
    table = pc.exit_points(pers)
    for k in range(30):  # thirty "updates": new objects every time
        moved = [
            C(p.name, p.center, p.radius * (1 + 0.001 * k), p.n_knots, phase=p.phase) for p in pers
        ]
        table.check({p.name: p for p in moved}, cache=cache)
        for p in moved:
            cache.knot_segment_lengths(p)
        assert len(cache) <= 2 * len(pers) + 16 + len(pers)
    cache.prune(moved[:1])
    assert len(cache) == 1
    cache.clear()
    assert len(cache) == 0


def test_check_accepts_a_mapping_and_rejects_a_wrong_key():
    L, R = _pieces()
    t = pc.exit_points([L, R])
    assert t.check({"L": L, "R": R}) == t.check([L, R]) == {"L": L, "R": R}
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is stored under the key 'X'"):
        t.check({"L": L, "X": R})
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is stored under the key 'X'"):
        t.check({"L": L, "X": R}, cache=pc.AllocationCache())
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is gone"):
        t.check({"L": L}, cache=pc.AllocationCache())


def test_decide_swap_without_unvisited_length_still_checks_the_visited_set():
    L, R = _pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 20, index=0)  # wrong knot count for L (24)
    with pytest.raises(pc.AllocationError, match=r"has 24 knot samples, the visited set has 20"):
        pc.decide_swap(v, L.samples[0], [L, R], t, {"L": 3}, v_max=0.5, unvisited=False)


def test_index_of_a_hand_built_table_with_repeats_and_a_self_pair():
    E = pc.ExitPoint
    pairs = (
        E("a", 1, "b", 2, 1.0),
        E("a", 1, "a", 3, 0.0),  # a pair of a perimeter with itself: counted once, on index_a
        E("b", 2, "a", 1, 0.5),  # the same two perimeters again (between keeps the first)
        E("c", 0, "b", 2, 2.0),
    )
    t = pc.ExitPointTable(pairs, (("a", 4), ("b", 4), ("c", 4)))
    for name in "abc":
        scan = tuple(e for e in pairs if name in (e.perimeter_a, e.perimeter_b))
        assert t.of(name) == scan
        for i in range(4):
            assert t.exits_at(name, i) == tuple(e for e in scan if e.index_on(name) == i)
    assert t.between("a", "b") is pairs[0] and t.between("b", "a") is pairs[0]
    assert t.exits_at("a", 3) == () and t.exits_at("a", 1) == pairs[:3]
    with pytest.raises(pc.AllocationError, match=r"perimeter 'a': has no exit pair with 'a'"):
        t.between("a", "a")


def _spline_scene(seed, n):
    rng = np.random.default_rng(seed)
    pers = []
    for k in range(n):
        c = (7.0 * (k % 3) + rng.uniform(-1, 1), 7.0 * (k // 3) + rng.uniform(-1, 1))
        if k % 2:
            shape = pc.circle(n=int(rng.integers(16, 40)), radius=float(rng.uniform(1, 2.5)))
        else:
            shape = pc.ellipse(n=int(rng.integers(16, 40)), a=float(rng.uniform(1.5, 3)), b=1.0)
        pers.append(
            pc.Perimeter(shape + np.asarray(c), name=f"S{k}", degree=int(rng.integers(3, 9)))
        )
    return pers


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_control_polygon_bounds_the_polyline_length(seed):
    from perimctl.allocation.exits import _polyline_bound

    for p in _spline_scene(seed, 6):
        for q in (p, p.refit(p.samples * 1.05)):
            U = _polyline_bound(q)
            assert q.polyline_length <= U  # Eq. 3.4 <= arc length <= control polygon
            assert U < 1.1 * q.polyline_length  # and tight enough to prune
    assert _polyline_bound(C("a")) == np.inf  # no spline: no bound, always scored


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), team=st.sampled_from(["shared", "printed"]))
def test_pruned_candidates_decide_like_scoring_all(seed, team):
    rng = np.random.default_rng(seed)
    pers = _spline_scene(seed, 9)
    table = pc.exit_points(pers)
    counts = {p.name: int(rng.integers(1, 4)) for p in pers}
    cache = pc.AllocationCache()
    by_name = {p.name: p for p in pers}
    for p in pers:
        for j in range(len(p.samples)):
            here = table.exits_at(p.name, j)
            if len(here) < 2:
                continue
            v = pc.VisitedSamples.start(p.name, len(p.samples), index=j)
            pos = p.samples[j] + rng.normal(0, 0.1, 2)
            plain = pc.decide_swap(v, pos, list(pers), table, counts, v_max=0.5, team=team)
            fast = pc.decide_swap(v, pos, by_name, table, counts, v_max=0.5, team=team, cache=cache)
            assert fast == plain


@settings(max_examples=60, deadline=None)
@given(
    n_own=st.integers(1, 5),
    n_other=st.integers(0, 5),
    d=st.floats(0.0, 5.0),
    length=st.floats(0.5, 20.0),
    team=st.sampled_from(["shared", "printed"]),
)
def test_swap_ruled_out_is_a_necessary_condition(n_own, n_other, d, length, team):
    """Whenever the team sizes rule a swap out, the full decision does not swap."""
    dec = pc.swap_decision(2.0, length, d, n_own=n_own, n_other=n_other, v_max=0.5, team=team)
    if pc.swap_ruled_out(n_own, [n_other], team=team):
        assert not dec.swap


@pytest.mark.parametrize(
    ("n_own", "n_others", "team", "want"),
    [
        (1, [0, 0], "shared", True),
        (2, [0], "shared", False),
        (3, [2, 1], "shared", False),
        (3, [2, 2], "shared", True),
        (1, [0], "printed", True),
        (1, [1], "printed", False),
    ],
)
def test_swap_ruled_out_cases(n_own, n_others, team, want):
    assert pc.swap_ruled_out(n_own, n_others, team=team) is want


@pytest.mark.parametrize(("alias", "name"), [("shared", "divide"), ("printed", "multiply")])
@pytest.mark.parametrize(("n_own", "n_other"), [(3, 1), (1, 3), (2, 2)])
def test_swap_team_aliases_decide_identically(alias, name, n_own, n_other):
    a = pc.swap_decision(4.0, 3 * np.pi, 0.3, n_own=n_own, n_other=n_other, v_max=0.5, team=alias)
    b = pc.swap_decision(4.0, 3 * np.pi, 0.3, n_own=n_own, n_other=n_other, v_max=0.5, team=name)
    assert a == b
    assert pc.swap_ruled_out(n_own, [n_other], team=alias) is pc.swap_ruled_out(
        n_own, [n_other], team=name
    )
    L, R = _pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    counts = {"L": n_own, "R": n_other}
    da = pc.decide_swap(v, L.samples[0], [L, R], t, counts, v_max=0.5, team=alias)
    db = pc.decide_swap(v, L.samples[0], [L, R], t, counts, v_max=0.5, team=name)
    assert da == db


def test_swap_ruled_out_rejects_an_unknown_team():
    with pytest.raises(pc.AllocationError, match="team"):
        pc.swap_ruled_out(1, [0], team="bigger")
