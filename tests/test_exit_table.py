"""The exit-point table: pairs, indices, lookups and the check against current perimeters."""

from __future__ import annotations

import numpy as np
import pytest
from allocation_scenes import pieces, random_circles
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.distance import cdist

import perimctl as pc
from perimctl.allocation._cache import _AllocationCache
from perimctl.allocation.testing import AnalyticCircle as C

# -- exit points ------------------------------------------------------------------------------


def test_exit_points_of_two_circles():
    L, R = pieces()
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
    L, R = pieces()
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

    L, R = pieces()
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


# -- the batched search and the indexed lookups ---------------------------------------------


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


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 9), grid=st.booleans())
def test_batched_exit_points_equal_the_per_pair_definition(seed, n, grid):
    pers = random_circles(seed, n, grid=grid)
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
    pers = random_circles(seed, n)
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


def test_check_accepts_a_mapping_and_rejects_a_wrong_key():
    L, R = pieces()
    t = pc.exit_points([L, R])
    assert t.check({"L": L, "R": R}) == t.check([L, R]) == {"L": L, "R": R}
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is stored under the key 'X'"):
        t.check({"L": L, "X": R})
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is stored under the key 'X'"):
        t._checked({"L": L, "X": R}, _AllocationCache())
    with pytest.raises(pc.AllocationError, match=r"perimeter 'R': is gone"):
        t._checked({"L": L}, _AllocationCache())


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
