"""The sparse rank-rule allocation equals the dense one (perimctl.allocation.sparse)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.allocation import sparse
from perimctl.allocation.efficiency import _efficiency_inputs
from perimctl.perimeter.fasteval import SplineTables


def _scene(seed: int, n_per: int, n_rob: int, spread: float):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, spread, size=(n_per, 2))
    radii = rng.uniform(0.5, 3.0, size=n_per)
    pers = [
        pc.Perimeter(pc.circle(n=30, radius=float(r), center=tuple(c)), name=f"P{j}", degree=3,
                     n_calculated=120)
        for j, (c, r) in enumerate(zip(centres, radii, strict=True))
    ]  # fmt: skip
    x = rng.uniform(-5, spread + 5, size=(n_rob, 2))
    return pers, x


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n_per=st.integers(1, 14),
    n_rob=st.integers(1, 20),
    team=st.sampled_from(["multiply", "divide"]),
    k0=st.integers(1, 4),
    batched=st.booleans(),
    phase_two=st.sampled_from(["frozen", "sequential"]),
)
def test_same_assignment_as_dense(seed, n_per, n_rob, team, k0, batched, phase_two):
    pers, x = _scene(seed, n_per, n_rob, 30.0)
    v = np.random.default_rng(seed).uniform(0.3, 1.0, size=n_rob)
    if batched:  # the distances of the policies' reallocation: one batched query
        inp = _efficiency_inputs(x, pers, length="polyline", tables=SplineTables())
        dense = pc.greedy_allocation(inp.lengths, inp.distances, v_max=v, team=team,
                                     perimeter_ids=inp.perimeter_ids,
                                     phase_two=phase_two)  # fmt: skip
    else:  # those of allocate_robots: each perimeter's own query
        dense = pc.allocate_robots(x, pers, v_max=v, team=team, phase_two=phase_two)
    got = sparse.sparse_greedy(x, pers, v_max=v, robot_ids=None, team=team, k0=k0,
                               tables=SplineTables() if batched else None,
                               phase_two=phase_two)  # fmt: skip
    assert got.phase_two == dense.phase_two == phase_two
    assert got.assignment == dense.assignment
    assert got.slot == dense.slot
    np.testing.assert_allclose(got.utility, dense.utility, rtol=0, atol=0)
    assert got.uncovered == dense.uncovered
    # the stored visiting orders are prefixes of the full ones, the efficiencies exact
    for mine, full in zip(got.visiting_order, dense.visiting_order, strict=True):
        assert tuple(full[: len(mine)]) == mine
    eff = got.efficiency.toarray()
    mask = eff != 0
    np.testing.assert_allclose(eff[mask], dense.efficiency[mask], rtol=1e-12)


def test_ties_and_incumbents_match_dense():
    # a symmetric row of equal circles: every pick is a tie broken by the rule's order
    pers = [pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0 * j, 0.0)), name=f"P{j}",
                         degree=3) for j in range(6)]  # fmt: skip
    x = np.array([[4.0 * j + 2.0, 3.0] for j in range(9)])
    cur = [None, "P3", None, "P1", None, None, "P0", None, None]
    dense = pc.greedy_allocation(
        [p.polyline_length for p in pers],
        pc.efficiency_inputs(x, pers).distances, v_max=0.5, current=cur,
        perimeter_ids=[p.name for p in pers],
    )  # fmt: skip
    got = sparse.sparse_greedy(x, pers, v_max=0.5, robot_ids=None, tables=None,
                               current=cur, k0=1)  # fmt: skip
    assert got.assignment == dense.assignment
    assert got.slot == dense.slot


def test_policy_uses_it_for_many_pairs(monkeypatch):
    pers, x = _scene(3, 12, 16, 40.0)
    policy = pc.GreedyAllocation()
    dense = policy.allocate(x, pers, robot_ids=None, v_max=0.5)
    monkeypatch.setattr(sparse, "SPARSE_PAIRS", 10)
    got = policy.allocate(x, pers, robot_ids=None, v_max=0.5)
    assert isinstance(dense.efficiency, np.ndarray)
    assert not isinstance(got.efficiency, np.ndarray)  # the sparse path was taken
    assert got.assignment == dense.assignment
    # reallocation after a (no-op) update goes the same way
    r_d = pc.GreedyAllocation().reallocate(dense, x + 1.0, pers, (), v_max=0.5)
    r_s = policy.reallocate(got, x + 1.0, pers, (), v_max=0.5)
    assert r_s.allocation.assignment == r_d.allocation.assignment
    assert r_s.robot_successor == r_d.robot_successor
    assert [o is pc.ReallocationOutcome.DIFFERENT_TASK for o in r_s.outcomes] == [
        o is pc.ReallocationOutcome.DIFFERENT_TASK for o in r_d.outcomes
    ]


@pytest.mark.parametrize("method", ["list"])
def test_not_for_the_list_rule(method):
    pers, _ = _scene(1, 3, 1, 10.0)
    assert not sparse.prefer_sparse(10**6, pers, method)
