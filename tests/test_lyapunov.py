"""Lyapunov analysis (perimctl.control.lyapunov): Eq. 3.25-3.26."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.control.gains import ControlDesignError


@pytest.mark.parametrize("xi,wn,vd,wd", [(0.7, 1.0, 0.4, 0.1), (0.3, 0.6, -0.5, -0.39)])
def test_linear_lyapunov_positive_definite(xi, wn, vd, wd):
    r = pc.lyapunov_linear(xi=xi, wn=wn, vd=vd, wd=wd)
    assert r.positive_definite
    assert r.residual < 1e-10
    assert_allclose(r.A_cl.T @ r.P + r.P @ r.A_cl, -np.eye(3), atol=1e-10)
    assert r.eigvals_P.min() > 0


def test_linear_lyapunov_rejects_bad_q():
    with pytest.raises(ControlDesignError, match="Q"):
        pc.lyapunov_linear(xi=0.7, wn=1.0, vd=0.4, wd=0.1, Q=-np.eye(3))


@pytest.fixture(scope="module")
def ly():
    return pc.lyapunov_vdot()


def _points(n=30, seed=0):
    rng = np.random.default_rng(seed)
    e = rng.uniform(-1, 1, (n, 3))
    e[:, 2] = np.where(np.abs(e[:, 2]) < 1e-3, 0.5, e[:, 2])
    k = rng.uniform(0.1, 5, (n, 3))
    return e, k, rng.uniform(-0.5, 0.5, n), rng.uniform(-0.4, 0.4, n)


def test_vdot_nonlinear_law_equals_eq_3_26(ly):
    e, k, vd, wd = _points()
    for i in range(len(vd)):
        got = float(ly.vdot_nonlinear_fn(e[i], k[i], vd[i], wd[i]))
        ex, _, eth = e[i]
        assert_allclose(got, -k[i, 0] * k[i, 1] * ex**2 - k[i, 2] * eth**2, rtol=1e-11,
                        atol=1e-12)  # fmt: skip


def test_vdot_linear_law_on_linearised_model_is_not_eq_3_26(ly):
    e, k, vd, wd = _points(seed=1)
    diffs = []
    for i in range(len(vd)):
        got = float(ly.vdot_linearized_fn(e[i], k[i], vd[i], wd[i]))
        ex, ey, eth = e[i]
        k1, k2, k3 = k[i]
        hand = -k1 * k2 * ex**2 + k2 * (vd[i] - 1) * ey * eth - k3 * eth**2
        assert_allclose(got, hand, rtol=1e-11, atol=1e-12)
        diffs.append(abs(got - float(ly.eq_3_26_fn(e[i], k[i], vd[i], wd[i]))))
    assert max(diffs) > 0.1
    # ... and it is sign-indefinite: positive somewhere
    val = float(ly.vdot_linearized_fn([0.0, 1.0, -0.1], [1.0, 5.0, 0.1], 0.2, 0.0))
    assert val > 0


def test_nonlinear_closed_loop_200_runs():
    r = pc.lyapunov_nonlinear(n=200, seed=0)
    assert r.errors.shape == (200, r.t.size, 3)
    assert r.checks["vdot_matches_eq_3_26"]
    assert r.max_increase <= 1e-6
    assert (np.diff(r.V, axis=1) <= 1e-6 * r.V[:, :1]).all()
    assert r.final_error.max() < 1e-3
    assert (r.vd < 0).any() and (r.vd > 0).any()
    assert (r.b > 0).all()
    assert r.passed


def test_linear_law_converges_but_thesis_v_can_increase():
    """Erratum CTL-3.26: Eq. 3.25 is not a Lyapunov function of the (runtime) linear law."""
    r = pc.lyapunov_nonlinear(n=200, seed=0, nonlinear=False)
    assert r.checks["converged"]
    assert not r.checks["V_nonincreasing"]
    assert r.max_increase > 1e-3
    assert not r.checks["vdot_matches_eq_3_26"]


def test_eq_3_26_on_linearised_model_with_b_equal_k2_over_vd():
    """With V's constant b = k2 / v_d the linear law gives Eq. 3.26 on the model Eq. 3.16."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        vd, wd = rng.choice([-1, 1]) * rng.uniform(0.1, 0.5), rng.uniform(-0.39, 0.39)
        g = pc.GainSchedule(xi=0.7, wn=1.0)(vd, wd)
        k1, k2, k3 = float(g.k1), float(g.k2), float(g.k3)
        b = k2 / vd
        e = rng.uniform(-1, 1, 3)
        A = np.array([[0, wd, 0], [-wd, 0, vd], [0, 0, 0]])
        u = np.array([-k1 * e[0], -k2 * e[1] - k3 * e[2]])
        edot = A @ e + np.array([u[0], 0.0, u[1]])
        vdot = b * e[0] * edot[0] + b * e[1] * edot[1] + e[2] * edot[2]
        assert b > 0
        assert_allclose(vdot, -k1 * b * e[0] ** 2 - k3 * e[2] ** 2, rtol=1e-12, atol=1e-14)


def test_nonlinear_check_is_seeded():
    a = pc.lyapunov_nonlinear(n=5, seed=3, horizon=5.0)
    b = pc.lyapunov_nonlinear(n=5, seed=3, horizon=5.0)
    c = pc.lyapunov_nonlinear(n=5, seed=4, horizon=5.0)
    assert_allclose(a.errors, b.errors, rtol=0, atol=0)
    assert not np.allclose(a.errors[:, 0], c.errors[:, 0])


def test_nonlinear_check_rejects_wn_below_path_rate():
    with pytest.raises(ControlDesignError, match="must exceed"):
        pc.lyapunov_nonlinear(n=3, wn=0.3, wd_max=0.39)


def test_runtime_control_law_equals_symbolic_laws(ly):
    """pc.control_law (numpy) equals the CasADi laws of lyapunov_vdot via Eq. 3.13."""
    import casadi as ca

    f_lin = ca.Function("ul", [ly.e, ly.k, ly.vd], [ly.u_linear])
    f_nl = ca.Function("un", [ly.e, ly.k, ly.vd], [ly.u_nonlinear])
    e, _, vd, wd = _points(n=40, seed=7)
    vd = np.where(np.abs(vd) < 0.05, 0.3, vd)
    g = pc.GainSchedule(xi=0.6, wn=1.2)(vd, wd)
    for nonlinear, fn in ((False, f_lin), (True, f_nl)):
        v, w = pc.control_law(e, vd, wd, g, nonlinear=nonlinear)
        for i in range(len(vd)):
            k2 = g.k2[i] / vd[i] if nonlinear else g.k2[i]
            u = np.asarray(fn(e[i], [g.k1[i], k2, g.k3[i]], vd[i])).ravel()
            assert_allclose(v[i], vd[i] * np.cos(e[i, 2]) - u[0], rtol=1e-12, atol=1e-13)
            assert_allclose(w[i], wd[i] - u[1], rtol=1e-12, atol=1e-13)
