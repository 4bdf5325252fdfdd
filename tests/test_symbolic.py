"""CasADi derivation of Sec. 3.3.4 (perimctl.control.symbolic) against hand-written forms."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.control.gains import ControlDesignError, GainSchedule


@pytest.fixture(scope="module")
def dyn():
    return pc.derive_error_dynamics()


@pytest.fixture(scope="module")
def lin(dyn):
    return pc.linearize(dyn)


def _np(x) -> np.ndarray:
    return np.asarray(x, dtype=float).ravel()


def _rand_points(n=25, seed=0):
    rng = np.random.default_rng(seed)
    e = rng.uniform(-1.5, 1.5, (n, 3))
    u = rng.uniform(-1, 1, (n, 2))
    vw = rng.uniform(-1, 1, (n, 2))
    vd = rng.uniform(-0.5, 0.5, n)
    wd = rng.uniform(-0.4, 0.4, n)
    return e, u, vw, vd, wd


def _eq_3_11_hand(e, v, w, vd, wd):
    ex, ey, eth = e
    return np.array([w * ey - v + vd * np.cos(eth), vd * np.sin(eth) - w * ex, wd - w])


def test_error_function_matches_runtime_tracking_error(dyn):
    rng = np.random.default_rng(1)
    for _ in range(20):
        pose, ref = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        sym = _np(dyn.error_fn(pose, ref))
        num = pc.tracking_error(pose, ref)
        assert_allclose(sym[:2], num[:2], atol=1e-12)
        assert_allclose(np.cos(sym[2] - num[2]), 1.0, atol=1e-12)


def test_eq_3_11_derived_equals_hand_form(dyn):
    e, _, vw, vd, wd = _rand_points()
    for i in range(len(vd)):
        got = _np(dyn.edot_vw_fn(e[i], vw[i, 0], vw[i, 1], vd[i], wd[i]))
        assert_allclose(got, _eq_3_11_hand(e[i], vw[i, 0], vw[i, 1], vd[i], wd[i]), atol=1e-12)


def test_world_frame_derivative_is_invariant_and_matches_finite_differences(dyn):
    """edot_world (chain rule) equals edot_vw in the robot frame and d e / dt numerically."""
    rng = np.random.default_rng(2)
    h = 1e-5
    for _ in range(10):
        pose, ref = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        v, w, vd, wd = rng.uniform(-0.5, 0.5, 4)
        world = _np(dyn.edot_world_fn(pose, ref, v, w, vd, wd))
        e = _np(dyn.error_fn(pose, ref))
        assert_allclose(world, _np(dyn.edot_vw_fn(e, v, w, vd, wd)), atol=1e-12)

        def at(dt, pose=pose, ref=ref, v=v, w=w, vd=vd, wd=wd):
            p = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
            r = ref + dt * np.array([vd * np.cos(ref[2]), vd * np.sin(ref[2]), wd])
            return _np(dyn.error_fn(p, r))

        assert_allclose((at(h) - at(-h)) / (2 * h), world, atol=1e-8)


def test_eq_3_11_needs_v_w_not_u(dyn):
    """Printed Eq. 3.11 with [u1, u2] as the second input vector is wrong; with [v, w] right."""
    e, vd, wd = np.array([0.3, -0.2, 0.5]), 0.4, 0.1
    u1, u2 = 0.1, 0.2
    v, w = vd * np.cos(e[2]) - u1, wd - u2  # Eq. 3.13
    true = _np(dyn.edot_vw_fn(e, v, w, vd, wd))
    ex, ey, eth = e
    G1 = np.array([[np.cos(eth), 0], [np.sin(eth), 0], [0, 1]])
    G2 = np.array([[-1, ey], [0, -ex], [0, -1]])
    printed_with_u = G1 @ [vd, wd] + G2 @ [u1, u2]
    printed_with_vw = G1 @ [vd, wd] + G2 @ [v, w]
    assert_allclose(printed_with_vw, true, atol=1e-12)
    assert np.abs(printed_with_u - true).max() > 0.1


def test_eq_3_14_printed_differs_corrected_holds(dyn):
    e, u, _, vd, wd = _rand_points(seed=3)
    for i in range(len(vd)):
        eth = e[i, 2]
        u1, u2 = u[i]
        f = _np(dyn.f_fn(e[i], u[i], vd[i], wd[i]))
        w = wd[i] - u2
        corrected = (
            np.array([[0, w, 0], [-w, 0, 0], [0, 0, 0]]) @ e[i]
            + np.array([0, np.sin(eth), 0]) * vd[i]
            + np.array([[1, 0], [0, 0], [0, 1]]) @ u[i]
        )
        assert_allclose(f, corrected, atol=1e-12)
        v = vd[i] * np.cos(eth) - u1
        printed = (
            np.array([[0, u2, 0], [-u2, 0, 0], [0, 0, 0]]) @ e[i]
            + np.array([0, np.sin(eth), 0]) * vd[i]
            + np.array([[1, 0], [0, 0], [0, 1]]) @ [v, wd[i] - u2]
        )
        assert np.abs(printed - f).max() > 1e-3


@pytest.mark.parametrize("vd,wd", [(0.4, 0.1), (-0.3, -0.2), (0.05, 0.39), (0.5, 0.0)])
def test_linearization(lin, dyn, vd, wd):
    A, B = lin.numeric(vd, wd)
    assert_allclose(A, [[0, wd, 0], [-wd, 0, vd], [0, 0, 0]], atol=0)  # Eq. 3.16
    assert_allclose(B, [[1, 0], [0, 0], [0, 1]], atol=0)
    # finite-difference Jacobian of f at e = 0, u = 0
    h = 1e-6
    fd = np.stack(
        [(_np(dyn.f_fn(h * ei, [0, 0], vd, wd)) - _np(dyn.f_fn(-h * ei, [0, 0], vd, wd))) / (2 * h)
         for ei in np.eye(3)], axis=1)  # fmt: skip
    assert_allclose(fd, A, atol=1e-8)
    # the text's "v, w = 0" gives a different linearisation (erratum CTL-3.16)
    A0, B0 = pc.linearize(dyn, about="zero_velocity").numeric(vd, wd)
    assert_allclose(A0, [[0, 0, 0], [0, 0, vd], [0, 0, 0]], atol=0)
    assert_allclose(B0, [[-1, 0], [0, 0], [0, -1]], atol=0)


def test_linearize_rejects_unknown_point(dyn):
    with pytest.raises(ControlDesignError, match="about"):
        pc.linearize(dyn, about="origin")


def test_characteristic_polynomial_eq_3_19(lin):
    cp = pc.characteristic_polynomial(lin)
    rng = np.random.default_rng(4)
    for _ in range(20):
        k1, k2, k3 = rng.uniform(0.1, 5, 3)
        vd, wd = rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4)
        got = _np(cp.g_fn([k1, k2, k3], vd, wd))
        hand = [1, k1 + k3, k1 * k3 + k2 * vd + wd**2, k1 * k2 * vd + k3 * wd**2]  # Eq. 3.19
        assert_allclose(got, hand, rtol=1e-12, atol=1e-14)
        A, B = lin.numeric(vd, wd)
        K = np.array([[k1, 0, 0], [0, k2, k3]])
        assert_allclose(got, np.poly(A - B @ K), rtol=1e-9, atol=1e-12)
    xi, wn = 0.6, 1.3
    assert_allclose(
        _np(cp.f_fn(xi, wn)),
        [1, 4 * xi * wn, 4 * xi**2 * wn**2 + wn**2, 2 * xi * wn**3],  # Eq. 3.17/3.20 left
        rtol=1e-14,
    )


def test_printed_eq_3_20_fails_corrected_holds():
    sol = pc.solve_gains()
    for xi, wn, vd, wd in [(0.7, 1.0, 0.4, 0.1), (0.5, 2.0, -0.3, -0.35), (0.9, 0.8, 0.2, 0.3)]:
        k1, k2, k3 = _np(sol.fn(xi, wn, vd, wd))
        corrected = k1 * k2 * vd + k3 * wd**2 - 2 * xi * wn**3
        printed = k1 * k2 * vd + k3 * wd - 2 * xi * wn**3
        assert abs(corrected) < 1e-12
        assert_allclose(printed, 2 * xi * wn * (wd - wd**2), rtol=1e-9)
        assert abs(printed) > 1e-2
        assert_allclose(_np(sol.residual_fn(xi, wn, vd, wd)), 0, atol=1e-12)


def test_symbolic_gains_equal_runtime_schedule_on_grid():
    """The casadi gain Function equals the numpy closed form of GainSchedule to 1e-12."""
    sol = pc.solve_gains()
    for xi in (0.2, 0.7, 0.95):
        for wn in (0.5, 1.0, 3.0):
            sched = GainSchedule(xi=xi, wn=wn)
            vd = np.r_[np.linspace(-0.5, -0.05, 6), np.linspace(0.05, 0.5, 6)]
            wd = np.linspace(-0.9 * 0.95 * wn, 0.9 * 0.95 * wn, 7)
            VD, WD = np.meshgrid(vd, wd)
            g = sched(VD, WD)
            mapped = sol.fn.map(VD.size)
            sym = np.asarray(mapped(xi, wn, VD.ravel()[None, :], WD.ravel()[None, :]))
            assert_allclose(sym[0], g.k1.ravel(), rtol=1e-12)
            assert_allclose(sym[1], g.k2.ravel(), rtol=1e-12)
            assert_allclose(sym[2], g.k3.ravel(), rtol=1e-12)


def test_design_gains_values():
    d = pc.design_gains(xi=0.7, wn=1.0, vd=0.4, wd=0.1)
    assert_allclose([d.k1, d.k2, d.k3], [1.4, 0.99 / 0.4, 1.4], rtol=1e-12)
    assert_allclose(np.sort_complex(np.linalg.eigvals(d.A_cl)), np.sort_complex(d.desired_poles),
                    atol=1e-12)  # fmt: skip


def test_eq_3_15_printed_signs_unstable():
    """u = [[-k1, 0, 0], [0, k2, k3]] e (Eq. 3.15 read literally) destabilises the loop."""
    d = pc.design_gains(xi=0.7, wn=1.0, vd=0.4, wd=0.1)
    M = np.array([[-d.k1, 0, 0], [0, d.k2, d.k3]])
    eig = np.linalg.eigvals(d.A + d.B @ M)
    assert eig.real.max() > 1.0
    assert np.linalg.eigvals(d.A_cl).real.max() < 0


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"xi": 1.0, "wn": 1.0, "vd": 0.4, "wd": 0.1}, "xi: must lie in"),
        ({"xi": 0.7, "wn": 0.1, "vd": 0.4, "wd": 0.1}, "wn: 0.1 must exceed"),
        ({"xi": 0.7, "wn": 1.0, "vd": 0.0, "wd": 0.1}, "vd: must be non-zero"),
        ({"xi": 0.7, "wn": float("inf"), "vd": 0.4, "wd": 0.1}, "wn: must be finite"),
    ],
)
def test_design_gains_rejects_invalid(kwargs, match):
    with pytest.raises(ControlDesignError, match=match):
        pc.design_gains(**kwargs)


def test_every_control_erratum_cites_an_existing_test():
    import re
    from pathlib import Path

    from perimctl.control.errata import ERRATA

    root = Path(__file__).resolve().parents[1]
    assert len({e.id for e in ERRATA}) == len(ERRATA)
    for e in ERRATA:
        assert e.id.startswith("CTL-") and "Sec. 3.3.4" in e.where
        assert e.status in {"corrected", "clarified", "both"}
        cited = re.findall(r"(tests/test_\w+\.py)(?:::(\w+))?", e.evidence)
        assert cited, f"{e.id} cites no test"
        for path, name in cited:
            text = (root / path).read_text()
            assert not name or f"def {name}(" in text, f"{e.id}: {path}::{name} missing"
