"""Tests of perimctl.navigation.robot: limits, saturation, exact unicycle integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc


def test_defaults_are_the_thesis_limits():
    r = pc.RobotParams()
    assert r.v_max == 0.5
    assert_allclose(r.w_max, math.pi / 8, rtol=0, atol=0)
    assert r.min_separation == 2 * r.radius


@pytest.mark.parametrize("name", ["v_max", "w_max", "radius", "fov_radius"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "fast"])
def test_params_reject_bad(name, value):
    with pytest.raises(pc.InputError, match=rf"robot\.{name}"):
        pc.RobotParams(**{name: value})


def test_params_reject_bad_saturation_mode():
    with pytest.raises(pc.InputError, match=r"robot\.saturation"):
        pc.RobotParams(saturation="squash")


finite = st.floats(-20, 20, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.tuples(finite, finite), min_size=1, max_size=20), st.sampled_from(["scale", "clip"])
)
def test_saturation_never_exceeds_limits(cmds, mode):
    v, w = np.array(cmds).T
    vs, ws = pc.saturate_commands(v, w, v_max=0.5, w_max=math.pi / 8, mode=mode)
    assert np.all(np.abs(vs) <= 0.5)
    assert np.all(np.abs(ws) <= math.pi / 8)
    # never amplifies, never flips a sign
    assert np.all(np.abs(vs) <= np.abs(v)) and np.all(np.abs(ws) <= np.abs(w))
    assert np.all(vs * v >= 0) and np.all(ws * w >= 0)
    inside = (np.abs(v) <= 0.5) & (np.abs(w) <= math.pi / 8)
    assert_allclose(vs[inside], v[inside], rtol=0, atol=0)


@settings(max_examples=50, deadline=None)
@given(st.floats(0.01, 10), st.floats(-10, 10, allow_subnormal=False))
def test_scale_mode_keeps_curvature(v, w):
    # (subnormal w has too few significant bits for a 1e-12 relative check of w / v)
    vs, ws = pc.saturate_commands([v], [w], v_max=0.5, w_max=0.4)
    assert_allclose(ws[0] / vs[0], w / v, rtol=1e-12)
    # and one of the limits is active (or the command was inside)
    if abs(v) > 0.5 or abs(w) > 0.4:
        assert math.isclose(abs(vs[0]), 0.5) or math.isclose(abs(ws[0]), 0.4)


def test_saturation_rejects_nan_and_bad_mode():
    with pytest.raises(pc.InputError, match="NaN"):
        pc.saturate_commands([np.nan], [0.0], v_max=1, w_max=1)
    with pytest.raises(pc.InputError, match="mode"):
        pc.saturate_commands([0.0], [0.0], v_max=1, w_max=1, mode="x")


def test_circle_exact_over_many_steps():
    """Integrating a full circle in steps returns exactly to the start (analytic circle)."""
    v, w, dt = 0.4, 0.3, 0.05
    pose = np.array([[1.0, -2.0, 0.7]])
    n = 400
    for _ in range(n):
        pose = pc.unicycle_step(pose, [v], [w], dt)
    t = n * dt
    rho = v / w
    th0 = 0.7
    cx, cy = 1.0 - rho * math.sin(th0), -2.0 + rho * math.cos(th0)
    expect = [cx + rho * math.sin(th0 + w * t), cy - rho * math.cos(th0 + w * t)]
    assert_allclose(pose[0, :2], expect, rtol=0, atol=1e-12)
    assert_allclose(pose[0, 2], pc.wrap_angle(th0 + w * t), rtol=0, atol=1e-12)


@pytest.mark.parametrize("w", [0.0, 1e-12, -1e-9])
def test_straight_line_limit(w):
    pose = pc.unicycle_step(np.array([[0.0, 0.0, math.pi / 3]]), [0.5], [w], 2.0)
    assert_allclose(pose[0, :2], [0.5, 0.5 * math.sqrt(3)], rtol=0, atol=1e-9)


def test_turn_in_place_and_backwards():
    poses = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    out = pc.unicycle_step(poses, [0.0, -0.5], [1.0, 0.0], 1.0)
    assert_allclose(out, [[1.0, 1.0, 1.0], [-0.5, 0.0, 0.0]], rtol=0, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-1.0, 1.0), st.floats(0.001, 1.0), st.floats(-4, 4))
def test_chord_is_bounded_by_arc(v, w, dt, th):
    out = pc.unicycle_step(np.array([[0.0, 0.0, th]]), [v], [w], dt)
    assert math.hypot(out[0, 0], out[0, 1]) <= abs(v) * dt + 1e-15
    assert -math.pi <= out[0, 2] < math.pi


def test_matches_fine_rk4_reference():
    """The closed form equals a fine numerical integration of Eq. 3.9."""
    rng = np.random.default_rng(3)
    poses = rng.uniform(-1, 1, (5, 3))
    v = rng.uniform(-0.5, 0.5, 5)
    w = rng.uniform(-0.4, 0.4, 5)
    dt, n = 0.5, 2000
    x = poses.copy()
    h = dt / n

    def f(s):
        return np.column_stack((v * np.cos(s[:, 2]), v * np.sin(s[:, 2]), w))

    for _ in range(n):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    out = pc.unicycle_step(poses, v, w, dt)
    assert_allclose(out[:, :2], x[:, :2], rtol=0, atol=1e-12)
    assert_allclose(out[:, 2], pc.wrap_angle(x[:, 2]), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("poses", "v", "w", "dt", "match"),
    [
        (np.zeros((2, 2)), [0, 0], [0, 0], 0.1, "shape"),
        (np.zeros((2, 3)), [0], [0, 0], 0.1, "shape"),
        (np.zeros((1, 3)), [np.nan], [0], 0.1, "NaN"),
        (np.zeros((1, 3)), [0], [0], 0.0, "dt"),
        (np.zeros((1, 3)), [0], [0], -0.1, "dt"),
    ],
)
def test_step_rejects_bad_input(poses, v, w, dt, match):
    with pytest.raises(pc.InputError, match=match):
        pc.unicycle_step(poses, v, w, dt)


def test_wrap_angle_range():
    a = np.linspace(-20, 20, 1001)
    wa = pc.wrap_angle(a)
    assert np.all((wa >= -math.pi) & (wa < math.pi))
    assert_allclose(np.cos(wa), np.cos(a), atol=1e-12)
    assert_allclose(np.sin(wa), np.sin(a), atol=1e-12)
