"""Optimal baseline: hand cases, brute force, and never worse than greedy."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc

CONVENTIONS = [("printed", False), ("printed", True), ("shared", False), ("shared", True)]


def _factor(k, team, count_self):
    N = k + 1 if count_self else max(1, k)
    return N if team == "printed" else 1.0 / N


def _brute_force(L, d, v, team, count_self):
    """Best objective over every feasible assignment and every join order."""
    R, P = d.shape
    base = v * L[None, :] / (d + L[None, :])
    best = -np.inf
    for assign in itertools.product(range(P), repeat=R):
        counts = np.bincount(assign, minlength=P)
        if R >= P and (counts == 0).any():
            continue
        if R < P and (counts > 1).any():
            continue
        total = 0.0
        for p in range(P):
            on = [r for r in range(R) if assign[r] == p]
            total += max(
                (
                    sum(_factor(k, team, count_self) * base[r, p] for k, r in enumerate(order))
                    for order in itertools.permutations(on)
                ),
                default=0.0,
            )
        best = max(best, total)
    return best


def test_hand_case_beats_list_order():
    L, d = [10.0, 10.0], [[1.0, 2.0], [0.0, 9.0]]
    o = pc.optimal_allocation(L, d, v_max=1.0)
    assert o.assignment == ("P1", "P0")
    assert o.strategy == "optimal"
    assert_allclose(o.objective, 1.0 + 10 / 12, rtol=1e-14)


def test_three_robots_two_perimeters_printed_hand_computed():
    # base = L/(d+L): r0 (1, .5), r1 (.5, 1), r2 (.8, .9). printed, N = max(1, k):
    # slot 1 has N = 1, so r2 joins where its base is largest: P1 -> 1 + 1 + 0.9
    L = np.array([4.0, 9.0])
    d = np.array([[0.0, 9.0], [4.0, 0.0], [1.0, 1.0]])
    o = pc.optimal_allocation(L, d, v_max=1.0)
    assert o.assignment == ("P0", "P1", "P1")
    assert_allclose(o.objective, 1 + 1 + 0.9, rtol=1e-14)
    # count_self: slot 1 has N = 2, so the better robot (r1, base 1) takes slot 1 and
    # r2 slot 0: 1 + 0.9 + 2 * 1 (beats 1 + 1 + 2 * 0.9)
    o2 = pc.optimal_allocation(L, d, v_max=1.0, count_self=True)
    assert o2.assignment == ("P0", "P1", "P1") and o2.slot == (0, 1, 0)
    assert_allclose(o2.objective, 1 + 0.9 + 2.0, rtol=1e-14)


def test_fewer_robots_than_perimeters():
    L = np.array([4.0, 12.0, 8.0])
    d = np.array([[1.0, 1.0, 1.0], [1.0, 5.0, 1.0]])
    o = pc.optimal_allocation(L, d, v_max=1.0, perimeter_ids=["a", "b", "c"])
    assert o.assignment == ("b", "c") and o.uncovered == ("a",)


def test_zero_robots_and_zero_perimeters():
    a = pc.optimal_allocation([3.0], np.zeros((0, 1)), v_max=1.0)
    assert a.assignment == () and a.uncovered == ("P0",)
    b = pc.optimal_allocation(np.zeros(0), np.zeros((2, 0)), v_max=1.0)
    assert b.assignment == (None, None)


def test_too_many_team_splits_is_an_error():
    L = np.ones(6)
    d = np.zeros((30, 6))
    with pytest.raises(pc.AllocationError, match=r"max_team_vectors: 30 robots over 6"):
        pc.optimal_allocation(L, d, v_max=1.0, max_team_vectors=10)
    # the shared form needs no enumeration
    assert pc.optimal_allocation(L, d, v_max=1.0, team="shared").counts.tolist() == [5] * 6


@st.composite
def _problem(draw, max_r=5, max_p=3):
    R = draw(st.integers(0, max_r))
    P = draw(st.integers(1, max_p))
    L = draw(st.lists(st.floats(0.5, 40.0), min_size=P, max_size=P))
    d = draw(st.lists(st.floats(0.0, 30.0), min_size=R * P, max_size=R * P))
    return np.array(L), np.array(d).reshape(R, P)


@settings(max_examples=30, deadline=None)
@given(prob=_problem(), conv=st.sampled_from(CONVENTIONS))
def test_matches_brute_force(prob, conv):
    L, d = prob
    team, count_self = conv
    o = pc.optimal_allocation(L, d, v_max=0.5, team=team, count_self=count_self)
    assert_allclose(o.objective, _brute_force(L, d, 0.5, team, count_self), rtol=1e-10)
    assert len(o.uncovered) == max(d.shape[1] - d.shape[0], 0)


@settings(max_examples=40, deadline=None)
@given(
    prob=_problem(max_r=8, max_p=4),
    conv=st.sampled_from(CONVENTIONS),
    method=st.sampled_from(["rank", "list"]),
)
def test_never_worse_than_greedy(prob, conv, method):
    L, d = prob
    team, count_self = conv
    kw = dict(v_max=1.0, team=team, count_self=count_self)
    # the optimal baseline maximises the slot utilities, the model of the sequential phase two
    g = pc.greedy_allocation(L, d, method=method, phase_two="sequential", **kw)
    o = pc.optimal_allocation(L, d, **kw)
    assert o.objective >= g.objective - 1e-9 * max(1.0, abs(g.objective))
    assert o.uncovered == () or len(o.uncovered) == len(g.uncovered)
    assert (o.counts >= 1).all() or d.shape[0] < d.shape[1]


@pytest.mark.parametrize(("alias", "name"), [("printed", "multiply"), ("shared", "divide")])
def test_team_aliases_allocate_identically_and_are_stored_canonically(alias, name):
    L = np.array([20.0, 10.0])
    d = np.array([[0.0, 5.0], [5.0, 0.0], [2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    a = pc.optimal_allocation(L, d, v_max=1.0, team=alias, count_self=True)
    b = pc.optimal_allocation(L, d, v_max=1.0, team=name, count_self=True)
    assert a.assignment == b.assignment and a.slot == b.slot
    assert np.array_equal(a.utility, b.utility)
    assert a.team == b.team == name
    assert pc.optimal_allocation(L, d, v_max=1.0).team == "multiply"


def test_unknown_team_lists_the_names_and_the_aliases():
    with pytest.raises(pc.AllocationError, match=r"team: must be 'multiply' or 'divide' \(thesis"):
        pc.optimal_allocation([1.0], [[0.0]], v_max=1.0, team="crowd")
