"""Tests of the shared input validators (perimctl._validate)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import perimctl as pc
from perimctl._validate import boolean, bounded, finite, integer, nonnegative, point2, positive


@pytest.mark.parametrize(
    ("fn", "value", "want"),
    [
        (positive, 2, 2.0),
        (positive, np.float32(0.5), 0.5),
        (nonnegative, 0, 0.0),
        (nonnegative, 3.25, 3.25),
        (finite, -7, -7.0),
        (finite, np.int64(4), 4.0),
    ],
)
def test_valid_scalars_come_back_as_float(fn, value, want):
    out = fn("x", value)
    assert type(out) is float and out == want


@pytest.mark.parametrize(
    ("fn", "value", "message"),
    [
        (positive, 0.0, "x: must be a finite number > 0, got 0.0"),
        (positive, -1, "x: must be a finite number > 0, got -1.0"),  # as converted
        (positive, np.inf, "x: must be a finite number > 0, got inf"),
        (positive, np.nan, "x: must be a finite number > 0, got nan"),
        (nonnegative, -1e-300, "x: must be a finite number >= 0, got -1e-300"),
        (nonnegative, np.inf, "x: must be a finite number >= 0, got inf"),
        (finite, -np.inf, "x: must be a finite number, got -inf"),
        (finite, None, "x: must be a number, got None"),
        (positive, "fast", "x: must be a number, got 'fast'"),
        (nonnegative, [1.0, 2.0], "x: must be a number, got [1.0, 2.0]"),
        (positive, "1.5", "x: must be a number, got '1.5'"),  # float() would convert it
        (finite, "nan", "x: must be a number, got 'nan'"),
        (nonnegative, True, "x: must be a number, got True"),  # a switch is no magnitude
        (positive, np.bool_(True), f"x: must be a number, got {np.bool_(True)!r}"),
    ],
)
def test_bad_scalars_raise_one_line_naming_the_field(fn, value, message):
    with pytest.raises(pc.InputError) as err:
        fn("x", value)
    assert str(err.value) == message
    assert err.value.field == "x"


@pytest.mark.parametrize("value", [(0, 1), [2.5, -1.0], np.array([1e6, -1e6])])
def test_point2_accepts_two_finite_numbers(value):
    out = point2("center", value)
    assert out.shape == (2,) and out.dtype == float
    np.testing.assert_array_equal(out, np.asarray(value, dtype=float))


@pytest.mark.parametrize(
    "value", [(0.0,), (0.0, 1.0, 2.0), (0.0, np.nan), (np.inf, 0.0), "ab", None, [[0, 1]]]
)
def test_point2_rejects_anything_else(value):
    with pytest.raises(pc.InputError, match=r"^center: must be 2 finite numbers, got "):
        point2("center", value)


@pytest.mark.parametrize("value", [(1e300, 0.0), np.array([0.0, -1.000001e6])])
def test_point2_rejects_absurd_magnitudes_with_the_range(value):
    with pytest.raises(pc.InputError, match=r"^center: must be 2 numbers in \[-1e\+06, 1e\+06\] m"):
        point2("center", value)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: bounded("r", 1.0, ge=0, lt=1), "r: must be a finite number in [0, 1), got 1.0"),
        (lambda: bounded("r", -1.0, gt=0), "r: must be a finite number > 0, got -1.0"),
        (lambda: bounded("r", 7.0, le=5), "r: must be a finite number <= 5, got 7.0"),
        (lambda: integer("n", 2, ge=3), "n: must be an integer >= 3, got 2"),
        (lambda: integer("n", True, ge=0), "n: must be an integer >= 0, got True"),
        (lambda: integer("n", 3.0), "n: must be an integer, got 3.0"),
        (lambda: boolean("s", 1), "s: must be true or false, got 1"),
    ],
)
def test_range_type_checks_say_the_range(call, message):
    with pytest.raises(pc.InputError) as err:
        call()
    assert str(err.value) == message


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_positive_agrees_with_its_definition(v):
    ok = bool(np.isfinite(v) and v > 0)
    try:
        assert positive("v", v) == v and ok
    except pc.InputError:
        assert not ok
