"""The private per-run memo of the swap decisions (never stale, stays small)."""

from __future__ import annotations

import pytest
from allocation_scenes import random_circles
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation._cache import _AllocationCache
from perimctl.allocation.swap import _decide_swap
from perimctl.allocation.testing import AnalyticCircle as C


def _fast(v, pos, pers, table, counts, cache):
    return _decide_swap(
        v, pos, pers, table, counts, v_max=0.5, team="divide", rule="arc", cache=cache,
        unvisited=True,
    )  # fmt: skip


def test_cache_is_not_stale_after_a_refit():
    Perimeter = pc.Perimeter
    a = Perimeter(pc.circle(n=30, radius=1.0, center=(0.0, 0.0)), name="A", degree=5)
    b = Perimeter(pc.circle(n=30, radius=1.0, center=(3.0, 0.0)), name="B", degree=5)
    table = pc.exit_points([a, b])
    cache = _AllocationCache()
    seg = cache.knot_segment_lengths(a)
    assert_allclose(seg, pc.knot_segment_lengths(a), rtol=0, atol=0)
    v = pc.VisitedSamples.start("A", 30, index=28).advance(2)
    j = table.between("A", "B").index_a
    v = v.advance(j)
    first = _fast(v, a.samples[j], {"A": a, "B": b}, table, {"A": 2}, cache)
    # a refit: a NEW object under the same name, 20 % larger
    a2 = a.refit(a.samples * 1.2)
    assert a2.name == "A" and a2 is not a
    seg2 = cache.knot_segment_lengths(a2)
    assert_allclose(seg2, pc.knot_segment_lengths(a2), rtol=0, atol=0)
    assert_allclose(seg2, 1.2 * seg, rtol=1e-9)  # not the old object's lengths
    after = _fast(v, a2.samples[j], {"A": a2, "B": b}, table, {"A": 2}, cache)
    plain = pc.decide_swap(v, a2.samples[j], [a2, b], table, {"A": 2}, v_max=0.5)
    assert after == plain and after != first
    assert_allclose(after.own_unvisited_length, v.unvisited_length(a2), rtol=0, atol=0)
    # the check follows the objects too: a refit with another knot count is refused
    bad = Perimeter(pc.circle(n=24, radius=1.0, center=(3.0, 0.0)), name="B", degree=5)
    with pytest.raises(pc.AllocationError, match=r"perimeter 'B': has 24 knot samples"):
        _fast(v, a2.samples[j], {"A": a2, "B": bad}, table, {"A": 2}, cache)


def test_cache_stays_small_and_prunes():
    cache = _AllocationCache()
    pers = random_circles(3, 4)
    table = pc.exit_points(pers)
    for k in range(30):  # thirty "updates": new objects every time
        moved = [
            C(p.name, p.center, p.radius * (1 + 0.001 * k), p.n_knots, phase=p.phase) for p in pers
        ]
        table._checked({p.name: p for p in moved}, cache)
        for p in moved:
            cache.knot_segment_lengths(p)
        assert len(cache) <= 2 * len(pers) + 16 + len(pers)
    cache.prune(moved[:1])
    assert len(cache) == 1
    cache.clear()
    assert len(cache) == 0
