"""python-control verification of the design (perimctl.control.verify)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.control.gains import ControlDesignError

POINTS = [
    (0.7, 1.0, 0.4, 0.1),
    (0.3, 0.5, -0.5, 0.39),
    (0.9, 2.0, 0.05, -0.39),
    (0.5, 1.0, -0.2, 0.0),
]


@pytest.mark.parametrize("xi,wn,vd,wd", POINTS)
def test_design_poles_recovered(xi, wn, vd, wd):
    r = pc.verify_design(xi=xi, wn=wn, vd=vd, wd=wd)
    assert r.passed, r.checks
    wdamp = wn * np.sqrt(1 - xi**2)
    expected = np.array([-2 * xi * wn, -xi * wn + 1j * wdamp, -xi * wn - 1j * wdamp])
    assert_allclose(np.sort_complex(r.eigenvalues), np.sort_complex(expected), atol=1e-9)
    assert_allclose(np.sort_complex(r.place_eigenvalues), np.sort_complex(expected), atol=1e-8)
    assert_allclose(r.margin, xi * wn, rtol=1e-9)
    assert_allclose(np.sort(r.damping_zeta), np.sort([xi, xi, 1.0]), atol=1e-7)
    assert ("place_entries_agree" in r.checks) == (wd == 0.0)


def test_place_entries_where_decoupled():
    r = pc.verify_design(xi=0.6, wn=1.5, vd=0.3, wd=0.0)
    assert r.checks["place_entries_agree"]
    # ct.place on the full 2-input system gives a valid but different full gain
    assert_allclose(np.sort_complex(np.linalg.eigvals(r.design.A - r.design.B @ r.place_K)),
                    np.sort_complex(r.desired_poles), atol=1e-8)  # fmt: skip


def test_json_dict_keys_and_types():
    d = pc.verify_design(xi=0.7, wn=1.0, vd=0.4, wd=0.1).to_dict()
    for key in ("k1", "k2", "k3", "desired_poles", "eigenvalues", "margin", "checks"):
        assert key in d
    assert all(len(p) == 2 for p in d["eigenvalues"])
    assert all(isinstance(v, bool) for v in d["checks"].values())
    assert_allclose(d["k2"], 2.475, rtol=1e-12)


def test_verify_rejects_invalid():
    with pytest.raises(ControlDesignError, match="wn"):
        pc.verify_design(xi=0.7, wn=0.3, vd=0.4, wd=0.3)


def test_envelope_all_checks_hold_where_design_is_exact():
    env = pc.verify_envelope(xi_values=(0.2, 0.7, 0.95), wn_values=(0.5, 1.0, 3.0), n_vd=21,
                             n_wd=11)  # fmt: skip
    exact = env.design_defined & ~env.vd_floored & ~env.wd_clipped
    assert exact.sum() > 0.8 * exact.size
    assert env.ok[exact].all()
    XI, WN = np.meshgrid(env.xi, env.wn, indexing="ij")
    assert (env.margin[exact] >= np.broadcast_to((XI * WN)[..., None, None], exact.shape)[exact]
            - 1e-9).all()  # fmt: skip
    assert env.gains_positive.all()
    # the floor keeps the runtime gain bounded: |k2| <= wn^2 / vd_min
    assert np.abs(env.k2).max() <= 3.0**2 / 0.05 + 1e-9


def test_envelope_reports_breaks():
    env = pc.verify_envelope(xi_values=(0.7,), wn_values=(0.3, 1.0), n_vd=21, n_wd=11)
    reasons = {(b["wn"], b["reason"].split(" (")[0]) for b in env.breaks()}
    assert (0.3, "wn <= |w_d|") in reasons
    assert (1.0, "|v_d| < vd_min") in reasons
    assert not any(b["wn"] == 1.0 and b["reason"].startswith("wn") for b in env.breaks())
    # wn = 0.3 < pi/8: clipping keeps k2 of the right sign, still stable, poles off design
    clipped = env.wd_clipped[0, 0]  # (n_vd, n_wd) for wn = 0.3
    no_design = np.broadcast_to(np.abs(env.wd)[None, :] >= 0.3, clipped.shape)
    assert clipped[no_design].all()
    assert env.stable[0, 0][no_design & ~env.vd_floored[0, 0]].all()
    assert np.isfinite(env.k2).all()
    s = env.summary()
    assert s["points"] == 2 * 21 * 11 and s["all_ok_where_exact"]


def test_thesis_form_fails_backwards():
    env = pc.verify_envelope(xi_values=(0.7,), wn_values=(1.0,), n_vd=21, n_wd=5, form="thesis")
    back = env.vd < -0.05
    assert not env.stable[0, 0][back].any()
    fwd = env.vd >= 0.05
    assert env.ok[0, 0][fwd].all()


def test_controllability_lost_at_standstill():
    lin = pc.linearize()
    A, B = lin.numeric(0.0, 0.0)
    assert np.linalg.matrix_rank(ct.ctrb(A, B)) == 2
    A, B = lin.numeric(0.01, 0.0)
    assert np.linalg.matrix_rank(ct.ctrb(A, B)) == 3


def test_plots_return_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = pc.verify_design(xi=0.7, wn=1.0, vd=0.4, wd=0.1).plot()
    assert hasattr(ax, "plot")
    ax2 = pc.verify_envelope(xi_values=(0.7,), wn_values=(0.3,), n_vd=5, n_wd=5).plot()
    assert hasattr(ax2, "pcolormesh")
    plt.close("all")


def test_envelope_rejects_invalid():
    with pytest.raises(ControlDesignError, match="xi"):
        pc.verify_envelope(xi_values=(1.2,))
    with pytest.raises(ControlDesignError, match="grid sizes"):
        pc.verify_envelope(n_vd=1)
