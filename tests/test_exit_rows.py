"""Exit points computed per perimeter on demand, and the team-size gate of the swaps."""

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.allocation.exit_table import RowExitPointTable
from perimctl.allocation.testing import AnalyticCircle as C


def _scene(seed: int, n: int):
    rng = np.random.default_rng(seed)
    return [
        C(f"P{j}", tuple(rng.uniform(0, 30, 2)), float(rng.uniform(0.5, 2.0)),
          n_knots=int(rng.integers(6, 40)))
        for j in range(n)
    ]  # fmt: skip


def _key(e):
    return (e.perimeter_a, e.index_a, e.perimeter_b, e.index_b)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 12), first=st.integers(0, 11))
def test_rows_equal_the_full_table(seed, n, first):
    pers = _scene(seed, n)
    full = pc.exit_points(pers)
    lazy = RowExitPointTable.of_perimeters(pers)
    name = pers[first % n].name
    # one perimeter's lookups compute one row only
    for j in range(len(pers[first % n].samples)):
        assert lazy.is_exit(name, j) == full.is_exit(name, j)
        assert [_key(e) for e in lazy.exits_at(name, j)] == [
            _key(e) for e in full.exits_at(name, j)
        ]
    assert lazy.rows_computed == 1
    assert [_key(e) for e in lazy.pairs] == [_key(e) for e in full.pairs]
    np.testing.assert_allclose([e.distance for e in lazy.pairs],
                               [e.distance for e in full.pairs], rtol=1e-15)  # fmt: skip
    for a, b in itertools.combinations([p.name for p in pers], 2):
        assert _key(lazy.between(a, b)) == _key(full.between(a, b))


def test_successor_keeps_the_valid_pairs():
    pers = _scene(5, 6)
    t = RowExitPointTable.of_perimeters(pers)
    t.of("P0")
    assert t.rows_computed == 1
    moved = [*pers[:5], C("P5", (50.0, 50.0), 1.0, n_knots=7)]  # another sample count
    s = t.successor(moved)
    known = s._state["pairs"]
    assert ("P0", "P1") in known and ("P0", "P5") not in known
    assert [_key(e) for e in s.pairs] == [_key(e) for e in pc.exit_points(moved).pairs]
    assert t.updated(pers) is t


@settings(max_examples=60, deadline=None)
@given(
    counts=st.lists(st.integers(0, 4), min_size=2, max_size=6),
    team=st.sampled_from(["divide", "multiply"]),
)
def test_may_swap_is_the_team_size_rule(counts, team):
    names = [f"P{j}" for j in range(len(counts))]
    policy = pc.GreedyAllocation(swap_team=team)
    own = names[0]
    c = {n: k for n, k in zip(names, counts, strict=True) if k > 0}
    c[own] = max(1, counts[0])
    others = [c.get(n, 0) for n in names[1:]]
    ruled_out = pc.swap_ruled_out(c[own], others, team=team)
    assert policy.may_swap(own, c, dict.fromkeys(names)) == (not ruled_out)
    assert not pc.GreedyAllocation(exit_swaps=False).may_swap(own, c, dict.fromkeys(names))
