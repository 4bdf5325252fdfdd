"""Tests of perimctl.navigation.reference: initial goal, feed-forward, advance, carry, governor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc


@pytest.fixture(scope="module")
def circle():
    return pc.Perimeter(pc.circle(n=80, radius=2.0), degree=7, name="C")


@pytest.fixture(scope="module")
def ellipse():
    # samples equally spaced in the ellipse angle: far from uniform in arc length
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    return pc.Perimeter(np.c_[2.5 * np.cos(t), 1.0 * np.sin(t)], degree=7, name="E")


def test_initial_goal_is_closest_point(ellipse):
    rng = np.random.default_rng(0)
    pts = rng.uniform(-4, 4, (30, 2))
    u = pc.initial_reference_params(ellipse, pts)
    dense = ellipse.evaluate(np.linspace(0, 1, 50_000, endpoint=False))
    brute = np.min(np.linalg.norm(dense[None] - pts[:, None], axis=2), axis=1)
    got = np.linalg.norm(ellipse.evaluate(u) - pts, axis=1)
    assert np.all(got <= brute + 1e-9)  # never worse than the dense brute force
    assert_allclose(got, brute, rtol=0, atol=1e-5)


def test_states_on_circle(circle):
    u = np.linspace(0, 1, 7, endpoint=False)
    ref = pc.reference_states(circle, u, speed=0.4)
    phi = np.arctan2(ref[:, 1], ref[:, 0])
    assert_allclose(np.hypot(ref[:, 0], ref[:, 1]), 2.0, atol=1e-6)
    # counter-clockwise tangent: heading = polar angle + pi/2
    assert_allclose(np.cos(ref[:, 2] - phi - np.pi / 2), 1.0, atol=1e-9)
    assert_allclose(ref[:, 3], 0.4, rtol=0, atol=0)
    assert_allclose(ref[:, 4], 0.4 / 2.0, rtol=1e-5)


def test_feedforward_chain_rule_equals_kappa_s(ellipse):
    """Eq. 3.24 with time derivatives by the chain rule (u'' included) equals kappa * s."""
    s = 0.35
    u = np.linspace(0, 1, 41, endpoint=False)
    d1 = ellipse.evaluate(u, 1)
    d2 = ellipse.evaluate(u, 2)
    g = np.linalg.norm(d1, axis=1)
    ud = s / g  # du/dt
    udd = -(s**2) * np.einsum("ij,ij->i", d1, d2) / g**4  # d2u/dt2 (non-uniform |P_u|)
    xd = d1 * ud[:, None]
    xdd = d2 * ud[:, None] ** 2 + d1 * udd[:, None]
    v_eq323 = np.hypot(xd[:, 0], xd[:, 1])
    w_eq324 = (xdd[:, 1] * xd[:, 0] - xdd[:, 0] * xd[:, 1]) / (xd[:, 0] ** 2 + xd[:, 1] ** 2)
    ref = pc.reference_states(ellipse, u, speed=s)
    assert_allclose(ref[:, 3], v_eq323, rtol=1e-12)
    assert_allclose(ref[:, 4], w_eq324, rtol=1e-10, atol=1e-14)
    assert_allclose(ref[:, 4], ellipse.curvature(u) * s, rtol=1e-12)


def test_feedforward_identity_on_strongly_nonuniform_parametrisation():
    """The cancellation of the u'' terms does not need a near-arclength parametrisation:
    analytic ellipse x = a cos t, y = b sin t (speed varies 2.5:1 along t)."""
    a, b, s = 2.5, 1.0, 0.35
    t = np.linspace(0, 2 * np.pi, 50)
    d1 = np.c_[-a * np.sin(t), b * np.cos(t)]
    d2 = np.c_[-a * np.cos(t), -b * np.sin(t)]
    g = np.linalg.norm(d1, axis=1)
    ud = s / g
    udd = -(s**2) * np.einsum("ij,ij->i", d1, d2) / g**4
    xd = d1 * ud[:, None]
    xdd = d2 * ud[:, None] ** 2 + d1 * udd[:, None]
    w_eq324 = (xdd[:, 1] * xd[:, 0] - xdd[:, 0] * xd[:, 1]) / np.sum(xd**2, axis=1)
    kappa = a * b / (a**2 * np.sin(t) ** 2 + b**2 * np.cos(t) ** 2) ** 1.5
    assert np.ptp(g) > 1.0
    assert_allclose(w_eq324, kappa * s, rtol=1e-12)


def test_feedforward_matches_the_moving_reference(ellipse):
    """Finite differences of the actually advanced reference reproduce v_d, w_d and theta_d."""
    s, dt = 0.3, 1e-3
    u = np.array([0.13])
    traj, head = [], []
    for _ in range(5):
        ref = pc.reference_states(ellipse, u, speed=s)[0]
        traj.append(ref[:2])
        head.append(ref)
        u = pc.advance_reference_params(ellipse, u, speed=s, dt=dt)
    x = np.array(traj)
    xd = (x[3] - x[1]) / (2 * dt)
    xdd = (x[3] - 2 * x[2] + x[1]) / dt**2
    w_fd = (xdd[1] * xd[0] - xdd[0] * xd[1]) / (xd @ xd)
    mid = head[2]
    assert_allclose(np.hypot(*xd), mid[3], rtol=1e-5)
    assert_allclose(w_fd, mid[4], rtol=1e-3)
    assert_allclose(math.atan2(xd[1], xd[0]), mid[2], atol=1e-6)


@pytest.mark.parametrize("dt", [0.05, 0.2])
def test_advance_travels_the_commanded_arclength(ellipse, dt):
    s = 0.4
    u0 = np.array([0.0, 0.37, 0.81])
    u = u0.copy()
    n = 200
    for _ in range(n):
        u = pc.advance_reference_params(ellipse, u, speed=s, dt=dt)
    L = ellipse.length
    travelled = np.mod(ellipse.arclength(u) - ellipse.arclength(u0), L)
    assert_allclose(travelled, np.mod(s * dt * n, L), rtol=2e-4)


def test_advance_zero_speed_stays(ellipse):
    u = np.array([0.2, 0.9])
    assert_allclose(pc.advance_reference_params(ellipse, u, speed=0.0, dt=0.1), u, atol=0)


_BASE_ELLIPSE = pc.Perimeter(pc.ellipse(n=60, a=2.0, b=1.2), degree=7)


@settings(max_examples=25, deadline=None)
@given(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(0.97, 1.03), st.floats(0, 1))
def test_carry_across_refit_is_continuous(dx, dy, scale, u0):
    """After a refit the reference point moves by at most how much the curve moved there.

    (The bound is the displacement of the curve point of the same parameter, which the
    local search sees; the knot samples' displacement is not a bound: between samples the
    interpolant can move a little more than they do.)
    """
    per = _BASE_ELLIPSE
    moved_samples = per.samples * scale + np.array([dx, dy])
    moved = per.refit(moved_samples)
    u = np.array([u0])
    old = per.evaluate(u)
    u2 = pc.carry_reference_params(moved, old, near=u)
    jump = np.linalg.norm(moved.evaluate(u2) - old, axis=1)
    curve_motion = np.linalg.norm(moved.evaluate(u) - old, axis=1)
    assert jump[0] <= curve_motion[0] + 1e-12
    # and it is the closest point (never beaten by a dense search) without a hop along u
    dense = moved.evaluate(np.linspace(0, 1, 20_000, endpoint=False))
    assert jump[0] <= np.min(np.linalg.norm(dense - old, axis=1)) + 1e-9
    assert abs((u2[0] - u0 + 0.5) % 1.0 - 0.5) < 0.05


def test_carry_across_merge_uses_global_projection():
    """A new curve with unrelated parametrisation: project globally (no ``near``)."""
    a = pc.Perimeter(pc.circle(n=60, radius=1.0), degree=5)
    merged = pc.Perimeter(pc.ellipse(n=90, a=1.1, b=1.05), degree=5)  # new sample count
    u = np.array([0.1, 0.45, 0.7])
    old = a.evaluate(u)
    u2 = pc.carry_reference_params(merged, old)
    jump = np.linalg.norm(merged.evaluate(u2) - old, axis=1)
    assert np.all(jump <= 0.1 + 1e-6)  # the curves are within 0.1 m of each other
    dense = merged.evaluate(np.linspace(0, 1, 30_000, endpoint=False))
    brute = np.min(np.linalg.norm(dense[None] - old[:, None], axis=2), axis=1)
    assert np.all(jump <= brute + 1e-9)


def test_reference_continuity_through_growing_perimeter():
    """Reference followed over many refits of an expanding curve: no jump bigger than
    the curve's own motion plus the commanded advance in any step."""
    per = pc.Perimeter(pc.circle(n=80, radius=1.5), degree=7)
    u = np.array([0.3])
    s, dt, grow = 0.3, 0.05, 1.002
    point = per.evaluate(u)
    worst = 0.0
    for _ in range(200):
        u = pc.advance_reference_params(per, u, speed=s, dt=dt)
        advanced = per.evaluate(u)
        new = per.refit(per.samples * grow)
        u = pc.carry_reference_params(new, advanced, near=u)
        motion = np.max(np.linalg.norm(new.samples - per.samples, axis=1))
        nxt = new.evaluate(u)
        step = np.linalg.norm(nxt - point)
        worst = max(worst, step / (s * dt + motion))
        point, per = nxt, new
    assert worst <= 1.0 + 1e-6


def test_governor():
    e = np.array([-1.0, 0.0, 0.2, 0.3, 0.6, 5.0])
    assert_allclose(
        pc.governed_speed(0.4, e, free=0.2, stop=0.6), [0.4, 0.4, 0.4, 0.3, 0.0, 0.0], atol=1e-15
    )
    with pytest.raises(pc.InputError, match="governor"):
        pc.governed_speed(0.4, e, free=0.6, stop=0.6)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda per: pc.reference_states(per, [np.nan], speed=0.3), "params"),
        (lambda per: pc.reference_states(per, [0.1], speed=-0.3), "speed"),
        (lambda per: pc.advance_reference_params(per, [0.1], speed=0.3, dt=0.0), "dt"),
        (lambda per: pc.initial_reference_params(per, [[np.inf, 0.0]]), "positions"),
        (lambda per: pc.carry_reference_params(per, [[0.0, 0.0]], near=[0.1, 0.2]), "params"),
    ],
)
def test_bad_input(circle, call, match):
    with pytest.raises(pc.InputError, match=match):
        call(circle)
