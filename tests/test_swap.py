"""The exit-point swap decision (Sec. 3.3.5): one pair, a robot at a knot, Experiment 3."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
from allocation_scenes import pieces, random_circles, spline_scene
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation._cache import _AllocationCache
from perimctl.allocation.swap import _decide_swap
from perimctl.allocation.testing import AnalyticCircle as C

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
    L, R = pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=5)
    assert pc.decide_swap(v, L.samples[5], [L, R], t, {"L": 3, "R": 1}, v_max=0.5) is None
    v0 = v.advance(0)
    d = pc.decide_swap(v0, L.samples[0], [L, R], t, {"L": 3, "R": 1}, v_max=0.5)
    assert d.swap and d.other_perimeter == "R" and d.entry_index == 18
    assert_allclose(d.other_distance, 0.3, atol=1e-12)


# -- Experiment 3: scripted swap sequence ---------------------------------------------------------


def _run_experiment3(start, team, steps=240):
    L, R = pieces()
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


# -- the fast paths decide as the plain call ---------------------------------------------------


def _fast(v, pos, pers, table, counts, cache, *, team="divide", unvisited=True):
    """The memoised decision the policies take."""
    return _decide_swap(
        v, pos, pers, table, counts, v_max=0.5, team=team, rule="arc", cache=cache,
        unvisited=unvisited,
    )  # fmt: skip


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
                    _fast(v, pos, arg, table, counts, cache, unvisited=unvisited),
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
    pers = random_circles(seed, n)
    table = pc.exit_points(pers)
    counts = {p.name: int(rng.integers(1, 4)) for p in pers if rng.random() < 0.8}  # 1..3 or none
    cache = _AllocationCache()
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


def test_decide_swap_without_unvisited_length_still_checks_the_visited_set():
    L, R = pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 20, index=0)  # wrong knot count for L (24)
    with pytest.raises(pc.AllocationError, match=r"has 24 knot samples, the visited set has 20"):
        _fast(v, L.samples[0], [L, R], t, {"L": 3}, None, unvisited=False)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_control_polygon_bounds_the_polyline_length(seed):
    from perimctl.allocation.swap import _polyline_bound

    for p in spline_scene(seed, 6):
        for q in (p, p.refit(p.samples * 1.05)):
            U = _polyline_bound(q)
            assert q.polyline_length <= U  # Eq. 3.4 <= arc length <= control polygon
            assert U < 1.1 * q.polyline_length  # and tight enough to prune
    assert _polyline_bound(C("a")) == np.inf  # no spline: no bound, always scored


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), team=st.sampled_from(["shared", "printed"]))
def test_pruned_candidates_decide_like_scoring_all(seed, team):
    rng = np.random.default_rng(seed)
    pers = spline_scene(seed, 9)
    table = pc.exit_points(pers)
    counts = {p.name: int(rng.integers(1, 4)) for p in pers}
    cache = _AllocationCache()
    by_name = {p.name: p for p in pers}
    for p in pers:
        for j in range(len(p.samples)):
            here = table.exits_at(p.name, j)
            if len(here) < 2:
                continue
            v = pc.VisitedSamples.start(p.name, len(p.samples), index=j)
            pos = p.samples[j] + rng.normal(0, 0.1, 2)
            plain = pc.decide_swap(v, pos, list(pers), table, counts, v_max=0.5, team=team)
            fast = _fast(v, pos, by_name, table, counts, cache, team=team)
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
    L, R = pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    counts = {"L": n_own, "R": n_other}
    da = pc.decide_swap(v, L.samples[0], [L, R], t, counts, v_max=0.5, team=alias)
    db = pc.decide_swap(v, L.samples[0], [L, R], t, counts, v_max=0.5, team=name)
    assert da == db


def test_swap_ruled_out_rejects_an_unknown_team():
    with pytest.raises(pc.AllocationError, match="team"):
        pc.swap_ruled_out(1, [0], team="bigger")


def test_reward_reading_lets_a_lone_robot_leave():
    # alone on its perimeter, 3/4 of it visited; the other side has 2 robots at 0.3 m
    printed = pc.swap_decision(2.5, 3 * np.pi, 0.3, n_own=1, n_other=2, v_max=0.5)
    reward = pc.swap_decision(2.5, 3 * np.pi, 0.3, n_own=1, n_other=2, v_max=0.5, own_length=10.0)
    assert not printed.swap  # Eq. 3.27 cancels: alone, it never leaves
    assert_allclose(reward.own_efficiency, 0.5 * 2.5 / 10.0, rtol=1e-14)
    assert_allclose(reward.other_efficiency, 0.5 / 3 * 3 * np.pi / (0.3 + 3 * np.pi), rtol=1e-14)
    assert reward.swap  # what is left of its own perimeter is worth less than a third share
    fresh = pc.swap_decision(10.0, 3 * np.pi, 0.3, n_own=1, n_other=2, v_max=0.5, own_length=10.0)
    assert not fresh.swap and fresh.own_efficiency == printed.own_efficiency
    with pytest.raises(pc.AllocationError, match="own_length: must be finite and > 0"):
        pc.swap_decision(1.0, 3.0, 0.3, n_own=1, n_other=0, v_max=0.5, own_length=0.0)


def test_policy_reward_reading_computes_the_unvisited_length():
    from perimctl.allocation.testing import AnalyticCircle as C

    L, R = C("L", (-1.2, 0), 1.0, n_knots=24), C("R", (1.6, 0), 1.5, n_knots=36)
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=23).advance(0)
    for unvisited in ("everywhere", "reward"):
        p = pc.GreedyAllocation(unvisited=unvisited)
        d = p.decide_swap(v, L.samples[0], {"L": L, "R": R}, t, {"L": 1, "R": 1}, v_max=0.5)
        if unvisited == "everywhere":
            assert d is None  # alone: ruled out by the team sizes
        else:
            assert d is not None and d.own_unvisited_length is not None
            assert_allclose(d.own_efficiency, 0.5 / 1 * d.own_unvisited_length / L.polyline_length)
    with pytest.raises(pc.AllocationError, match="unvisited: must be 'reward' or 'everywhere'"):
        pc.GreedyAllocation(unvisited="half")
