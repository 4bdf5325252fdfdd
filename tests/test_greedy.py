"""Greedy allocation (Sec. 3.2.4, Algorithm 5): hand cases, ties, edge cases, properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle

METHODS = ["rank", "list"]


def test_two_robots_two_circles_hand_computed():
    # L = 2 pi, 4 pi. Robot 0: on circle A, 3 m from B. Robot 1: 1 m from both.
    # C_e = v L / (d + L): r0 -> (0.5, 0.4036), r1 -> (0.4313, 0.4631)
    L = 2 * np.pi * np.array([1.0, 2.0])
    d = np.array([[0.0, 3.0], [1.0, 1.0]])
    for method in METHODS:
        a = pc.greedy_allocation(L, d, v_max=0.5, method=method, perimeter_ids=["A", "B"])
        assert a.assignment == ("A", "B")
        assert a.uncovered == ()
        assert_allclose(a.utility, [0.5, 0.5 * 4 * np.pi / (1 + 4 * np.pi)], rtol=1e-14)
        assert a.visiting_order == (("A", "B"), ("B", "A"))


def test_rank_serves_the_best_pair_first_list_follows_robot_order():
    # robot 1 is much better for A than robot 0 is; robot 0 is indifferent.
    L = np.array([10.0, 10.0])
    d = np.array([[1.0, 2.0], [0.0, 9.0]])
    rank = pc.greedy_allocation(L, d, v_max=1.0, method="rank")
    lst = pc.greedy_allocation(L, d, v_max=1.0, method="list")
    assert rank.assignment == ("P1", "P0")
    assert lst.assignment == ("P0", "P1")  # robot 0 takes A first, robot 1 must travel 9 m
    assert rank.objective > lst.objective
    assert_allclose(rank.objective, 1.0 + 10 / 12, rtol=1e-14)
    assert_allclose(lst.objective, 10 / 11 + 10 / 19, rtol=1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_ties_are_first_come_first_served(method):
    L = np.array([5.0, 5.0])
    d = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    a = pc.greedy_allocation(L, d, v_max=1.0, method=method)
    assert a.assignment == ("P0", "P1", "P0")  # lower robot index, then lower perimeter
    assert a.slot == (0, 0, 1)
    assert a.robots_on("P0") == ("R0", "R2")


@pytest.mark.parametrize("method", METHODS)
def test_current_perimeter_breaks_ties(method):
    L = np.array([5.0, 5.0])
    d = np.array([[1.0, 1.0], [1.0, 1.0]])
    a = pc.greedy_allocation(L, d, v_max=1.0, method=method, current=["P1", None])
    assert a.assignment == ("P1", "P0")


@pytest.mark.parametrize("method", METHODS)
def test_more_perimeters_than_robots_names_the_uncovered(method):
    L = np.array([4.0, 12.0, 8.0])
    d = np.array([[1.0, 1.0, 1.0], [1.0, 5.0, 1.0]])
    a = pc.greedy_allocation(L, d, v_max=1.0, method=method, perimeter_ids=["a", "b", "c"])
    # r0: 4/5, 12/13, 8/9 -> b; r1: 4/5, 12/17, 8/9 -> c; a stays uncovered
    assert a.assignment == ("b", "c")
    assert a.uncovered == ("a",)
    assert (a.counts == [0, 1, 1]).all()


@pytest.mark.parametrize("method", METHODS)
def test_zero_robots_and_zero_perimeters(method):
    a = pc.greedy_allocation([3.0, 4.0], np.zeros((0, 2)), v_max=1.0, method=method)
    assert a.assignment == () and a.uncovered == ("P0", "P1") and a.objective == 0.0
    b = pc.greedy_allocation(np.zeros(0), np.zeros((2, 0)), v_max=1.0, method=method)
    assert b.assignment == (None, None) and b.uncovered == () and b.slot == (-1, -1)
    assert b.visiting_order == ((), ())


def test_phase_two_with_printed_n_snowballs_and_shared_spreads():
    # one perimeter clearly best for the extra robots; 5 robots, 2 perimeters
    L = np.array([20.0, 10.0])
    d = np.array([[0.0, 5.0], [5.0, 0.0], [2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    printed = pc.greedy_allocation(L, d, v_max=1.0, phase_two="sequential")
    shared = pc.greedy_allocation(
        L, d, v_max=1.0, team="shared", count_self=True, phase_two="sequential"
    )
    # printed: C_e grows with N, every extra robot joins the same perimeter
    assert printed.counts.tolist() == [4, 1]
    # shared: per-robot share falls with N, extra robots spread
    assert sorted(shared.counts.tolist()) == [2, 3]
    # utility of the 4th robot on P0 under printed N = max(1, 3) = 3
    r = next(i for i in range(5) if printed.slot[i] == 3)
    assert_allclose(printed.utility[r], 3 * 20 / 22, rtol=1e-14)


@pytest.mark.parametrize("team", ["multiply", "divide"])
@pytest.mark.parametrize("count_self", [False, True])
def test_frozen_phase_two_lets_every_extra_robot_choose_alone(team, count_self):
    # Algorithm 5 as printed: phase two uses the N of phase one (one robot everywhere),
    # so each extra robot takes its own best L / (d + L), whatever the N convention
    L = np.array([20.0, 10.0])
    d = np.array([[0.0, 5.0], [5.0, 0.0], [1.0, 3.0], [3.0, 0.5], [1.0, 3.0], [4.0, 0.2]])
    a = pc.greedy_allocation(L, d, v_max=1.0, team=team, count_self=count_self)
    assert a.phase_two == "frozen"
    assert a.assignment == ("P0", "P1", "P0", "P1", "P0", "P1")
    # the utility is that of phase one's N: N = 1 (as printed) or N = 2 (counting itself)
    n = 2 if count_self else 1
    f = n if team == "multiply" else 1 / n
    assert_allclose(a.utility[2], f * 20 / 21, rtol=1e-14)
    assert_allclose(a.utility[5], f * 10 / 10.2, rtol=1e-14)
    with pytest.raises(pc.AllocationError, match="phase_two: must be 'frozen' or 'sequential'"):
        pc.greedy_allocation(L, d, v_max=1.0, phase_two="later")


@pytest.mark.parametrize(("alias", "name"), [("printed", "multiply"), ("shared", "divide")])
def test_team_aliases_allocate_identically_and_are_stored_canonically(alias, name):
    allocate = pc.greedy_allocation
    L = np.array([20.0, 10.0])
    d = np.array([[0.0, 5.0], [5.0, 0.0], [2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    a = allocate(L, d, v_max=1.0, team=alias, count_self=True)
    b = allocate(L, d, v_max=1.0, team=name, count_self=True)
    assert a.assignment == b.assignment and a.slot == b.slot
    assert np.array_equal(a.utility, b.utility)
    assert a.team == b.team == name
    assert allocate(L, d, v_max=1.0).team == "multiply"  # the default keeps its meaning


def test_unknown_team_lists_the_names_and_the_aliases():
    with pytest.raises(pc.AllocationError, match=r"team: must be 'multiply' or 'divide' \(thesis"):
        pc.greedy_allocation([1.0], [[0.0]], v_max=1.0, team="crowd")


# -- the thesis experiments on analytic circles ----------------------------------------------


def _inputs(robots, circles):
    inp = pc.efficiency_inputs(robots, circles, length="spline")
    return inp.lengths, inp.distances


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("start_y", [7.0, -7.0])  # Experiment 5 (top) and 6 (bottom)
def test_experiment_5_6_every_perimeter_then_largest_gets_the_extra(method, start_y):
    big = AnalyticCircle("big", center=(0.0, 0.0), radius=3.0)
    small1 = AnalyticCircle("s1", center=(6.0, 2.0), radius=1.0)
    small2 = AnalyticCircle("s2", center=(-6.0, -1.0), radius=1.2)
    robots = np.array([[-0.6, start_y], [-0.2, start_y], [0.2, start_y], [0.6, start_y]])
    L, d = _inputs(robots, [big, small1, small2])
    a = pc.greedy_allocation(L, d, v_max=0.5, method=method, perimeter_ids=["big", "s1", "s2"])
    assert a.uncovered == ()
    assert a.counts.tolist() == [2, 1, 1]
    assert sorted(a.slot) == [0, 0, 0, 1]


def _experiment7():
    # after the split: merged perimeter M (red, green, blue on it), pieces A (black on it), B
    M = AnalyticCircle("M", center=(0.0, 0.0), radius=3.0)
    A = AnalyticCircle("A", center=(7.0, -1.0), radius=1.0)
    B = AnalyticCircle("B", center=(6.0, 4.0), radius=1.0)
    ang = np.arctan2(4.0, 6.0)
    robots = np.array([[0.0, 3.0], [-3.0, 0.0], [3 * np.cos(ang), 3 * np.sin(ang)], [8.0, -1.0]])
    return robots, [M, A, B]


def test_experiment_7_rank_moves_only_the_robot_nearest_the_new_piece():
    robots, circles = _experiment7()
    L, d = _inputs(robots, circles)
    ids = ["red", "green", "blue", "black"]
    a = pc.greedy_allocation(L, d, v_max=0.5, robot_ids=ids, perimeter_ids=["M", "A", "B"])
    assert a.assignment == ("M", "M", "B", "A")
    assert a.uncovered == ()


def test_experiment_7_list_order_makes_an_on_curve_robot_leave():
    robots, circles = _experiment7()
    L, d = _inputs(robots, circles)
    a = pc.greedy_allocation(L, d, v_max=0.5, method="list", perimeter_ids=["M", "A", "B"])
    # Algorithm 5 as printed: green (second in the list) grabs a free piece although
    # black already sits on A: two robots move instead of one
    assert a.assignment == ("M", "B", "A", "A")  # green -> B, blue -> A next to black
    assert a.uncovered == ()


# -- properties --------------------------------------------------------------------------------


@st.composite
def _problem(draw):
    R = draw(st.integers(0, 7))
    P = draw(st.integers(0, 5))
    L = draw(st.lists(st.floats(0.5, 50.0), min_size=P, max_size=P))
    d = draw(st.lists(st.floats(0.0, 30.0), min_size=R * P, max_size=R * P))
    return np.array(L, dtype=float), np.array(d, dtype=float).reshape(R, P)


@settings(max_examples=50, deadline=None)
@given(
    prob=_problem(), method=st.sampled_from(METHODS), team=st.sampled_from(["printed", "shared"])
)
def test_every_robot_at_most_one_perimeter_and_coverage(prob, method, team):
    L, d = prob
    R, P = d.shape
    a = pc.greedy_allocation(L, d, v_max=1.0, method=method, team=team)
    assert len(a.assignment) == R
    assert a.counts.sum() == (R if P else 0)
    if P:
        assert all(x is not None for x in a.assignment)
    # with robots >= perimeters every perimeter is covered, else exactly R are covered
    assert len(a.uncovered) == max(P - R, 0)
    assert (a.counts[[a.perimeter_ids.index(u) for u in a.uncovered]] == 0).all()
    # each perimeter's slots are 0..n-1
    for p in a.perimeter_ids:
        slots = sorted(a.slot[a.robot_ids.index(r)] for r in a.robots_on(p))
        assert slots == list(range(len(slots)))
    assert_allclose(a.objective, float(np.sum(a.utility)))


def test_robot_permutation_does_not_change_rank_result_without_ties():
    rng = np.random.default_rng(3)
    L = rng.uniform(2, 20, 4)
    d = rng.uniform(0, 10, (6, 4))
    a = pc.greedy_allocation(L, d, v_max=1.0)
    perm = rng.permutation(6)
    b = pc.greedy_allocation(L, d[perm], v_max=1.0)
    assert tuple(a.assignment[i] for i in perm) == b.assignment


# -- result helpers and errors ----------------------------------------------------------------


def test_helpers_and_errors():
    a = pc.greedy_allocation([5.0], [[1.0], [2.0]], v_max=1.0, robot_ids=["x", "y"])
    assert a.perimeter_of("y") == "P0" and a.perimeter_of(0) == "P0"
    assert a.assignment_index.tolist() == [0, 0]
    with pytest.raises(pc.AllocationError, match=r"robot 'z': is not in this allocation"):
        a.perimeter_of("z")
    with pytest.raises(pc.AllocationError, match=r"robots\[5\]: no such robot"):
        a.perimeter_of(5)
    with pytest.raises(pc.AllocationError, match=r"perimeter 'P9': is not in this allocation"):
        a.robots_on("P9")
    with pytest.raises(pc.AllocationError, match=r"perimeter 'Q': is unknown \(current\[1\]\)"):
        pc.greedy_allocation([5.0], [[1.0], [2.0]], v_max=1.0, current=[None, "Q"])
    with pytest.raises(pc.AllocationError, match=r"robot_ids 'x': appears twice"):
        pc.greedy_allocation([5.0], [[1.0], [2.0]], v_max=1.0, robot_ids=["x", "x"])
    with pytest.raises(pc.AllocationError, match=r"robot_ids: has 1 ids for 2 items"):
        pc.greedy_allocation([5.0], [[1.0], [2.0]], v_max=1.0, robot_ids=["x"])
    with pytest.raises(pc.AllocationError, match=r"method: must be 'rank' or 'list'"):
        pc.greedy_allocation([5.0], [[1.0]], v_max=1.0, method="auction")
    with pytest.raises(pc.AllocationError, match=r"v_max: must be a finite positive"):
        pc.greedy_allocation([5.0], [[1.0]], v_max=-0.5)


def test_plot_returns_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = pc.greedy_allocation([5.0, 3.0], [[1.0, 2.0], [2.0, 1.0]], v_max=1.0)
    ax = a.plot()
    assert ax.get_title() == "coverage efficiency (greedy-rank)"
    plt.close(ax.figure)


def test_visiting_order_is_stable_under_rounding_of_tied_efficiencies():
    from perimctl.allocation.greedy import _visiting_order

    ce = np.array([[0.3, 0.5, 0.5 * (1 + 1e-15), 0.1], [0.2, 0.2, 0.7, 0.2 * (1 - 1e-14)]])
    assert _visiting_order(ce).tolist() == [[1, 2, 0, 3], [2, 0, 1, 3]]
    # without near-ties it is the plain stable descending sort
    rng = np.random.default_rng(0)
    v = rng.uniform(0, 1, (20, 15))
    assert (_visiting_order(v) == np.argsort(-v, axis=1, kind="stable")).all()
    # a symmetric layout: two equal circles either side of the robot, any rounding
    a = pc.greedy_allocation([4.0, 4.0, 4.0], [[1.0, 3.0, 1.0 + 1e-15]], v_max=1.0)
    assert a.visiting_order[0] == ("P0", "P2", "P1")


def _rank_reference(L, d, v, team, count_self, current, tie_rtol=1e-12):
    """The rank rule recomputing the whole masked matrix at every pick (the definition)."""
    L, d = np.asarray(L, float), np.asarray(d, float)
    R, P = d.shape
    ce1 = v * (L[None, :] / (d + L[None, :]))
    base = ce1.copy()
    cur = np.array([-1 if c is None else int(c[1:]) for c in current])
    incumbent = cur[:, None] == np.arange(P)[None, :]

    def pick(vals):
        m = vals.max()
        rr, cc = np.nonzero(vals >= m - tie_rtol * abs(m))
        k = np.lexsort((cc, ~incumbent[rr, cc], rr))[0]
        return int(rr[k]), int(cc[k])

    def factor(n):
        N = (n + 1 if count_self else np.maximum(n, 1)).astype(float)
        return N if team == "printed" else 1.0 / N

    assigned, counts, free = np.full(R, -1), np.zeros(P, dtype=int), np.ones(R, dtype=bool)
    utility = np.zeros(R)
    for _ in range(min(R, P)):
        r, p = pick(np.where(free[:, None] & (counts == 0)[None, :], ce1, -np.inf))
        assigned[r], utility[r], free[r] = p, ce1[r, p], False
        counts[p] += 1
    for _ in range(int(free.sum())):
        vals = np.where(free[:, None], factor(counts) * base, -np.inf)
        r, p = pick(vals)
        assigned[r], utility[r], free[r] = p, vals[r, p], False
        counts[p] += 1
    return assigned, utility


@settings(max_examples=50, deadline=None)
@given(
    R=st.integers(1, 12),
    P=st.integers(1, 8),
    seed=st.integers(0, 10_000),
    team=st.sampled_from(["printed", "shared"]),
    count_self=st.booleans(),
    coarse=st.booleans(),
)
def test_incremental_rank_rule_equals_the_full_recomputation(R, P, seed, team, count_self, coarse):
    rng = np.random.default_rng(seed)
    L = rng.uniform(1, 10, P)
    d = rng.uniform(0, 10, (R, P))
    if coarse:  # many exact ties
        L, d = np.round(L), np.round(d)
    current = [None if rng.random() < 0.3 else f"P{rng.integers(P)}" for _ in range(R)]
    a = pc.greedy_allocation(
        L, d, v_max=0.5, team=team, count_self=count_self, current=current, phase_two="sequential"
    )
    assigned, utility = _rank_reference(L, d, 0.5, team, count_self, current)
    assert a.assignment_index.tolist() == assigned.tolist()
    assert_allclose(a.utility, utility, rtol=0, atol=0)
