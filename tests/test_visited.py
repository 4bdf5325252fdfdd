"""Visited samples of a perimeter and its unvisited length (Eq. 3.27)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle as C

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


@settings(max_examples=80, deadline=None)
@given(
    n=st.integers(1, 40),
    moves=st.lists(st.tuples(st.integers(0, 10**6), st.sampled_from([1, -1])), max_size=30),
    max_jump=st.one_of(st.none(), st.integers(0, 40)),
)
def test_advance_marks_the_knots_passed_as_a_set_of_indices_would(n, moves, max_jump):
    """Short steps (marked one by one) and long ones (marked at once) alike: the visited
    indices, the last index and the laps of a plain set-of-indices bookkeeping."""
    v = pc.VisitedSamples.start("A", n, max_jump=max_jump)
    seen: set[int] = set()
    last, laps = -1, 0
    for raw, direction in moves:
        i = raw % n
        v = v.advance(i, direction=direction)
        if last < 0:
            seen.add(i)
        else:
            steps = (direction * (i - last)) % n
            if steps > (n // 2 if max_jump is None else max_jump):
                steps = 0
                seen.add(i)
            seen |= {(last + direction * s) % n for s in range(steps + 1)}
        if len(seen) == n:
            laps, seen = laps + 1, {i}
        last = i
        assert set(v.visited_indices) == seen
        assert (v.last, v.laps) == (last, laps)
        assert not v.mask.flags.writeable
