"""Tests of perimctl.perimeter.samples: validation, orientation, shoelace, knots."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.interpolate import make_interp_spline

import perimctl as pc
from perimctl.perimeter.samples import periodic_knots, signed_area, validate_samples


@settings(max_examples=50, deadline=None)
@given(st.integers(3, 40), st.integers(0, 10_000), st.booleans())
def test_signed_area_is_shapely_area_with_orientation_sign(n, seed, clockwise):
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    ring = rng.uniform(0.5, 2.0, n)[:, None] * np.c_[np.cos(th), np.sin(th)]
    if clockwise:
        ring = ring[::-1]
    # samples in angular order form a simple ring only while no angular gap exceeds pi (a
    # wider gap can make two edges cross; orientation and area then have no meaning)
    assume(shapely.Polygon(ring).is_valid)
    sign = 1.0 if shapely.LinearRing(ring).is_ccw else -1.0
    want = sign * shapely.Polygon(ring).area
    assert_allclose(signed_area(ring), want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize(
    ("samples", "match"),
    [
        ([[0, 0], [1, 0]], r"'T'.*has 2 samples; degree 1 needs at least 3"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"shape \(n, 2\)"),
        ([[0, 0], [1, np.nan], [0, 1]], "sample 1 has a NaN"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "samples 1 and 2 are repeated"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
        ([[1, 1], [1, 1], [1, 1]], "all samples coincide"),
        ([["a", "b"], [1, 0], [0, 1]], "not numeric"),
    ],
)
def test_validate_samples_names_the_problem(samples, match):
    with pytest.raises(pc.PerimeterError, match=match):
        validate_samples(samples, name="T", degree=1)


def test_validate_samples_returns_the_ring_counter_clockwise_first_sample_kept():
    cw = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    got = validate_samples(cw, name="S", degree=3)
    assert signed_area(got) > 0
    assert got.tolist() == [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    ccw = got.copy()
    assert (validate_samples(ccw, name="S", degree=3) == ccw).all()


@pytest.mark.parametrize("degree", [2, 3, 4, 7])
def test_periodic_knots_equal_make_interp_spline(degree):
    rng = np.random.default_rng(degree)
    params = np.concatenate(([0.0], np.sort(rng.uniform(0.0, 1.0, 11))))
    x = np.concatenate((params, [1.0]))
    y = np.sin(2 * np.pi * x)
    y[-1] = y[0]
    want = make_interp_spline(x, y, k=degree, bc_type="periodic").t
    assert_allclose(periodic_knots(params, degree), want, rtol=0, atol=1e-14)
