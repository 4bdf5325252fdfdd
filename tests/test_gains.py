"""Runtime gain schedule, tracking error and control law (perimctl.control.gains)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.control.gains import ControlDesignError, Gains, GainSchedule


def _closed_loop(vd: float, wd: float, g: Gains) -> np.ndarray:
    """A - B K of Eq. 3.16 with K of Eq. 3.15, written out by hand."""
    k1, k2, k3 = float(g.k1), float(g.k2), float(g.k3)
    return np.array([[-k1, wd, 0.0], [-wd, 0.0, vd], [0.0, -k2, -k3]])


def _desired(xi: float, wn: float) -> np.ndarray:
    wd = wn * np.sqrt(1 - xi**2)
    return np.sort_complex(np.array([-2 * xi * wn, -xi * wn + 1j * wd, -xi * wn - 1j * wd]))


@pytest.mark.parametrize("xi,wn", [(0.7, 1.0), (0.3, 0.6), (0.9, 2.0)])
@pytest.mark.parametrize("vd", [0.5, 0.2, -0.3, -0.5])
@pytest.mark.parametrize("wd", [0.0, 0.1, -0.39])
def test_corrected_schedule_places_design_poles(xi, wn, vd, wd):
    g = GainSchedule(xi=xi, wn=wn)(vd, wd)
    eig = np.sort_complex(np.linalg.eigvals(_closed_loop(vd, wd, g)))
    assert_allclose(eig, _desired(xi, wn), atol=1e-9)


def test_gain_values_match_eq_3_21_3_22():
    g = GainSchedule(xi=0.7, wn=1.0)(0.4, 0.1)
    assert_allclose([g.k1, g.k2, g.k3], [1.4, 0.99 / 0.4, 1.4], rtol=1e-14)


def test_thesis_form_is_unstable_backwards():
    """Eq. 3.22's |v_d|: for v_d < 0 the closed loop has a right-half-plane pole."""
    vd, wd = -0.4, 0.1
    g = GainSchedule(xi=0.7, wn=1.0, form="thesis")(vd, wd)
    assert float(g.k2) > 0
    eig = np.linalg.eigvals(_closed_loop(vd, wd, g))
    assert eig.real.max() > 0.1
    # forward, the two forms agree
    g_t = GainSchedule(form="thesis")(0.4, 0.1)
    g_c = GainSchedule(form="corrected")(0.4, 0.1)
    assert_allclose(g_t.k2, g_c.k2, rtol=1e-15)


def test_vectorised_shapes_and_broadcast():
    sched = GainSchedule(xi=0.6, wn=1.2)
    vd = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    g = sched(vd, 0.2)
    assert g.k1.shape == g.k2.shape == g.k3.shape == (3, 4)
    assert g.matrix.shape == (3, 4, 2, 3)
    assert np.all(np.isfinite(g.k2))


def test_floor_on_vd_keeps_k2_bounded_and_flags():
    sched = GainSchedule(xi=0.7, wn=1.0, vd_min=0.05)
    g = sched(np.array([0.0, 1e-9, -1e-9, 0.05, 0.3]), 0.0)
    assert_allclose(g.k2, [20.0, 20.0, -20.0, 20.0, 1 / 0.3], rtol=1e-12)
    assert g.vd_floored.tolist() == [True, True, True, False, False]
    assert g.n_adjusted == 3


def test_wd_beyond_design_is_clipped_and_flagged():
    sched = GainSchedule(xi=0.7, wn=1.0, wd_clip=0.9)
    g = sched(0.4, np.array([0.5, 1.0, -3.0]))
    assert np.all(g.k2 > 0)
    assert_allclose(g.k2, [0.75 / 0.4, 0.19 / 0.4, 0.19 / 0.4], rtol=1e-12)
    assert g.wd_clipped.tolist() == [False, True, True]


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"xi": 0.0}, "xi: must lie in"),
        ({"xi": 1.0}, "xi: must lie in"),
        ({"wn": 0.0}, "wn: must be > 0"),
        ({"wn": float("nan")}, "wn: must be finite"),
        ({"vd_min": -1.0}, "vd_min"),
        ({"form": "abs"}, "form: must be one of"),
        ({"wd_clip": 1.0}, "wd_clip"),
        ({"xi": "0.7"}, "xi: must be a number"),
    ],
)
def test_invalid_schedule_parameters(kwargs, match):
    with pytest.raises(ControlDesignError, match=match):
        GainSchedule(**kwargs)


def test_schedule_is_keyword_only_and_an_input_error():
    with pytest.raises(TypeError):
        GainSchedule(0.7, 1.0)  # type: ignore[misc]
    assert issubclass(ControlDesignError, pc.InputError)


def test_nan_inputs_raise():
    with pytest.raises(ControlDesignError, match="vd: must be finite"):
        GainSchedule()(np.array([0.1, np.nan]), 0.0)
    with pytest.raises(ControlDesignError, match="wd: must be finite"):
        GainSchedule()(0.1, np.inf)


def test_check_path():
    sched = GainSchedule(wn=0.5)
    sched.check_path(0.49)
    sched.check_path(-0.3)
    with pytest.raises(ControlDesignError, match="must exceed the largest"):
        sched.check_path(0.5)
    with pytest.raises(ControlDesignError, match="must exceed the largest"):
        sched.check_path(-0.7)


def test_tracking_error_examples():
    # robot at origin facing +y; reference 1 m ahead: e_x = 1
    assert_allclose(pc.tracking_error([0, 0, np.pi / 2], [0, 1, np.pi / 2]), [1, 0, 0], atol=1e-15)
    # reference to the robot's left: e_y = 1
    assert_allclose(pc.tracking_error([1, 1, 0], [1, 2, 0]), [0, 1, 0], atol=1e-15)
    # angle wrapping to (-pi, pi]
    e = pc.tracking_error([0, 0, 3.0], [0, 0, -3.0])
    assert_allclose(e[2], 2 * np.pi - 6.0, atol=1e-14)
    assert_allclose(pc.tracking_error([0, 0, -np.pi / 2], [0, 0, np.pi / 2])[2], np.pi)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    st.floats(-np.pi, np.pi),
    st.floats(-5, 5),
    st.floats(-5, 5),
)
def test_tracking_error_is_frame_invariant(pose, ref, rot, tx, ty):
    """Rigid motions of the world leave the robot-frame error unchanged, |e_xy| = distance."""
    pose, ref = np.array(pose), np.array(ref)
    e = pc.tracking_error(pose, ref)
    assert_allclose(np.hypot(e[0], e[1]), np.hypot(*(ref[:2] - pose[:2])), atol=1e-9)
    c, s = np.cos(rot), np.sin(rot)
    rmat = np.array([[c, -s], [s, c]])

    def move(q):
        return np.r_[rmat @ q[:2] + [tx, ty], q[2] + rot]

    e2 = pc.tracking_error(move(pose), move(ref))
    assert_allclose(e2[:2], e[:2], atol=1e-9)
    assert_allclose(np.cos(e2[2] - e[2]), 1.0, atol=1e-9)
    assert -np.pi < e[2] <= np.pi


def test_tracking_error_vectorised_and_validated():
    rng = np.random.default_rng(0)
    poses, refs = rng.normal(size=(5, 4, 3)), rng.normal(size=(5, 4, 3))
    e = pc.tracking_error(poses, refs)
    assert e.shape == (5, 4, 3)
    assert_allclose(e[2, 3], pc.tracking_error(poses[2, 3], refs[2, 3]), rtol=1e-15)
    with pytest.raises(pc.InputError, match="pose: last axis"):
        pc.tracking_error(np.zeros((4, 2)), np.zeros((4, 3)))


def test_control_law_zero_error_is_feedforward():
    g = GainSchedule()(np.array([0.3, -0.2]), np.array([0.1, -0.1]))
    for nonlinear in (False, True):
        v, w = pc.control_law(np.zeros((2, 3)), [0.3, -0.2], [0.1, -0.1], g, nonlinear=nonlinear)
        assert_allclose(v, [0.3, -0.2], atol=0)
        assert_allclose(w, [0.1, -0.1], atol=0)


def test_control_law_matches_eq_3_13_by_hand():
    g = Gains(k1=np.array(1.4), k2=np.array(2.5), k3=np.array(1.4))
    e = np.array([0.2, -0.1, 0.3])
    v, w = pc.control_law(e, 0.4, 0.1, g)
    assert_allclose(v, 0.4 * np.cos(0.3) + 1.4 * 0.2, rtol=1e-15)
    assert_allclose(w, 0.1 + 2.5 * -0.1 + 1.4 * 0.3, rtol=1e-15)
    v, w = pc.control_law(e, 0.4, 0.1, g, nonlinear=True)
    assert_allclose(w, 0.1 + 2.5 * np.sin(0.3) / 0.3 * -0.1 + 1.4 * 0.3, rtol=1e-15)
    assert_allclose(v, 0.4 * np.cos(0.3) + 1.4 * 0.2, rtol=1e-15)


def test_scalar_inputs_give_0d_arrays_and_numpy_scalars_accepted():
    g = GainSchedule(xi=np.float64(0.5), wn=np.int64(2))(0.3, 0.1)
    for arr in (g.k1, g.k2, g.k3, g.vd_floored, g.wd_clipped):
        assert isinstance(arr, np.ndarray) and arr.shape == ()
    assert_allclose(g.k2, (4 - 0.01) / 0.3, rtol=1e-14)
