"""The reference perimeter of the allocation: closed forms against a fitted B-spline."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle


def test_is_a_perimeter_like_but_not_a_spline():
    c = AnalyticCircle("A")
    assert isinstance(c, pc.PerimeterLike) and not isinstance(c, pc.Perimeter)


@pytest.mark.parametrize("radius", [0.5, 1.0, 3.0])
def test_lengths_match_a_fitted_circle(radius):
    c = AnalyticCircle("A", (1.0, -2.0), radius, n_knots=60)
    p = pc.Perimeter(c.samples, name="A", degree=5)
    assert_allclose(c.length, 2 * np.pi * radius, rtol=1e-15)
    assert_allclose(p.length, c.length, rtol=1e-6)  # interpolant of 60 samples on the circle
    m = c.n_calculated
    assert_allclose(c.polyline_length, 2 * m * radius * np.sin(np.pi / m), rtol=1e-15)
    assert c.polyline_length < c.length


@settings(max_examples=40, deadline=None)
@given(
    x=st.floats(-10, 10),
    y=st.floats(-10, 10),
    radius=st.floats(0.1, 5.0),
    phase=st.floats(0.0, 1.0, exclude_max=True),
)
def test_closest_point_is_on_the_circle_at_the_distance(x, y, radius, phase):
    c = AnalyticCircle("A", (0.5, 0.25), radius, phase=phase)
    q = np.array([[x, y]])
    cp = c.closest_point(q)
    r = np.hypot(x - 0.5, y - 0.25)
    assert_allclose(cp.distance, abs(r - radius), rtol=1e-12, atol=1e-12)
    assert_allclose(np.hypot(*(cp.point[0] - (0.5, 0.25))), radius, rtol=1e-12)
    assert_allclose(c.evaluate(cp.param), cp.point, atol=1e-12)
    assert 0.0 <= cp.param[0] < 1.0


def test_arc_length_is_proportional_to_the_parameter():
    c = AnalyticCircle("A", radius=2.0, n_knots=4)
    assert_allclose(c.arclength(c.knot_params), [0.0, np.pi, 2 * np.pi, 3 * np.pi], rtol=1e-15)
    assert_allclose(pc.knot_segment_lengths(c), [np.pi] * 4, rtol=1e-15)
