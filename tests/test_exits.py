"""The old home of the exit-point names and the simulator's old keywords keep working."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from allocation_scenes import pieces, random_circles

import perimctl as pc
import perimctl.allocation.exits as exits
from perimctl.allocation import exit_table, swap, visited

MOVED = {
    "ExitPoint": exit_table,
    "ExitPointTable": exit_table,
    "closest_sample_pair": exit_table,
    "exit_points": exit_table,
    "knot_index_at": exit_table,
    "knot_segment_lengths": exit_table,
    "VisitedSamples": visited,
    "unvisited_length": visited,
    "SwapDecision": swap,
    "swap_decision": swap,
    "decide_swap": swap,
    "swap_ruled_out": swap,
    "_polyline_bound": swap,
    "_candidates_to_score": swap,
}


@pytest.mark.parametrize("name", sorted(MOVED))
def test_every_moved_name_is_still_importable_from_exits(name):
    assert getattr(exits, name) is getattr(MOVED[name], name)


def test_public_names_of_exits_are_the_union_of_the_three_modules():
    assert set(exits.__all__) == set(exit_table.__all__) | set(visited.__all__) | set(swap.__all__)
    assert set(exits.__all__) <= set(pc.__all__)


def test_the_memo_is_private_but_importable_where_the_simulator_takes_it():
    from perimctl.allocation import AllocationCache
    from perimctl.allocation._cache import _AllocationCache

    assert AllocationCache is exits.AllocationCache is _AllocationCache
    assert "AllocationCache" not in pc.__all__ and not hasattr(pc, "AllocationCache")


def test_the_kernel_is_importable_from_its_old_home():
    from perimctl._kernels.allocation import control_polygon_length

    assert exits._control_polygon_length is control_polygon_length


@pytest.mark.parametrize("unvisited", [True, False])
def test_decide_swap_still_takes_the_simulators_keywords(unvisited):
    rng = np.random.default_rng(4)
    pers = random_circles(4, 6)
    table = pc.exit_points(pers)
    by_name = {p.name: p for p in pers}
    counts = {p.name: int(rng.integers(1, 4)) for p in pers}
    cache = exits.AllocationCache()
    n = 0
    for p in pers:
        for j in range(len(p.samples)):
            if not table.is_exit(p.name, j):
                continue
            v = pc.VisitedSamples.start(p.name, len(p.samples), index=j)
            plain = pc.decide_swap(v, p.samples[j], pers, table, counts, v_max=0.5)
            old = pc.decide_swap(
                v, p.samples[j], by_name, table, counts, v_max=0.5, cache=cache,
                unvisited=unvisited,
            )  # fmt: skip
            want = plain if unvisited else dataclasses.replace(plain, own_unvisited_length=None)
            assert old == want
            n += 1
    assert n > 0 and len(cache) > 0


def test_decide_swap_rejects_unknown_or_bad_keywords():
    L, R = pieces()
    t = pc.exit_points([L, R])
    v = pc.VisitedSamples.start("L", 24, index=0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'cached'"):
        pc.decide_swap(v, L.samples[0], [L, R], t, {}, v_max=0.5, cached=None)
    with pytest.raises(pc.AllocationError, match=r"^cache: must be the simulator's per-run memo"):
        pc.decide_swap(v, L.samples[0], [L, R], t, {}, v_max=0.5, cache={})
    with pytest.raises(pc.AllocationError, match=r"^unvisited: must be True or False"):
        pc.decide_swap(v, L.samples[0], [L, R], t, {}, v_max=0.5, unvisited="no")
