"""Tests of perimctl.perimeter.containment: the one test of a perimeter inside another."""

from __future__ import annotations

import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc


def _circle(name, r, c=(0.0, 0.0)):
    return pc.Perimeter(pc.circle(n=30, radius=r, center=c), name=name, degree=3)


@pytest.mark.parametrize(
    ("specs", "want"),
    [
        ([(3.0, (0, 0)), (1.0, (0, 0))], [(1, 0)]),
        ([(1.0, (0, 0)), (3.0, (0, 0))], [(0, 1)]),
        ([(1.0, (0, 0)), (1.0, (5, 0))], []),
        ([(2.0, (0, 0)), (2.0, (3, 0))], []),  # overlapping, neither inside
        ([(5.0, (0, 0)), (3.0, (0, 0)), (1.0, (0, 0))], [(1, 0), (2, 0), (2, 1)]),
    ],
)
def test_nested_pairs(specs, want):
    pers = [_circle(f"P{i}", r, c) for i, (r, c) in enumerate(specs)]
    assert sorted(pc.nested_pairs(pers)) == want


def test_fewer_than_two_perimeters_nest_nowhere():
    assert pc.nested_pairs([]) == [] and pc.nested_pairs([_circle("A", 1.0)]) == []


@settings(max_examples=30, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_nested_pairs_equals_geos_within_of_every_pair(r, x, y):
    pers = [_circle("A", 2.0), _circle("B", r, (x, y))]
    want = [
        (i, j)
        for i in range(2)
        for j in range(2)
        if i != j and shapely.within(pers[i].polygon, pers[j].polygon)
    ]
    assert sorted(pc.nested_pairs(pers)) == want


def test_perimeter_set_rejects_nested_initial_perimeters():
    with pytest.raises(pc.PerimeterError, match=r"'small'.*inside perimeter 'big'"):
        pc.PerimeterSet(
            [_circle("big", 3.0), _circle("small", 1.0)],
            merge_distance=0.1,
            split_delta=0.5,
            fov_area=0.1,
        )
