"""The generic tracking-controller design pipeline (perimctl.control.design)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.control.design import (
    NotControllableError,
    VehicleSpec,
    car_spec,
    design_tracking,
    drone_spec,
    model_spec,
    path_error_dynamics,
    unicycle_spec,
)

MODELS = {  # spec, top speed of the envelope
    "unicycle": (lambda: unicycle_spec(), 0.5),
    "drone": (lambda: drone_spec(), 0.5),
    # a lagged drone needs s sqrt(1 + (kappa s lag)^2) > s on curves: envelope below v_max
    "drone_lag": (lambda: drone_spec(lag=0.2), 0.45),
    "car": (lambda: car_spec(wheelbase=0.3), 0.5),
}


@pytest.fixture(scope="module")
def designs():
    return {k: design_tracking(f(), s_max=s, n_s=4, n_kappa=5) for k, (f, s) in MODELS.items()}


@pytest.fixture(scope="module")
def checks(designs):
    return {k: d.verify() for k, d in designs.items()}


def test_unicycle_equals_the_closed_form_of_today(designs):
    d = designs["unicycle"]
    assert d.how == "closed form" and d.closed_form.names == ("k1", "k2")
    rng = np.random.default_rng(3)
    s = rng.uniform(0.05, 0.5, 50)
    kappa = rng.uniform(-0.5, 0.5, 50)
    for xi, wn in ((0.7, 1.0), (0.4, 2.0)):
        dd = design_tracking(unicycle_spec(), xi=xi, wn=wn, n_s=2, n_kappa=2)
        K = dd.gains(s, kappa)
        g = pc.GainSchedule(xi=xi, wn=wn)(s, kappa * s)  # today's runtime schedule
        assert_allclose(K[:, 0, 0], g.k1, rtol=1e-13)
        assert_allclose(K[:, 1, 1], g.k2, rtol=1e-12)
        assert_allclose(K[:, 1, 2], g.k3, rtol=1e-13)
        assert_allclose(K[:, 0, 1:], 0.0, atol=0)
        assert_allclose(K[:, 1, 0], 0.0, atol=0)
    # the linearisation is Eq. 3.16 (symbolic.linearize) at w_d = kappa v_d
    lin = pc.linearize()
    for sv, kv in ((0.4, 0.25), (0.1, -0.5)):
        A, B = d.linearized.numeric(sv, kv)
        A0, B0 = lin.numeric(sv, kv * sv)
        assert_allclose(A, A0, atol=1e-15)
        assert_allclose(B, B0, atol=0)
    # and the s^0 matching equation holds identically (Eq. 3.19 with the k3 w_d^2 term)
    r = ca.Function("r", [d.closed_form.xi, d.closed_form.wn, d.dynamics.s, d.dynamics.kappa],
                    [d.closed_form.residual])  # fmt: skip
    assert float(np.abs(np.array(r(0.3, 1.7, 0.2, 0.4))).max()) < 1e-12


@pytest.mark.parametrize("model", list(MODELS))
def test_gains_place_the_design_poles(designs, model):
    d = designs[model]
    rng = np.random.default_rng(1)
    if d.closed_form is not None:  # anywhere in the envelope
        pts = zip(rng.uniform(0.05, 0.5, 12), rng.uniform(-0.5, 0.5, 12), strict=True)
    elif model == "drone":  # between the nodes too: the gains keep the poles exactly
        pts = zip(rng.uniform(0.05, 0.5, 12), rng.uniform(-0.5, 0.5, 12), strict=True)
    else:  # the schedule's nodes
        pts = ((s, k) for s in d.s_grid for k in d.kappa_grid)
    for s, k in pts:
        eig = np.linalg.eigvals(d.closed_loop(s, k))
        dist = np.abs(eig[:, None] - d.poles[None, :])
        assert max(dist.min(0).max(), dist.min(1).max()) <= 1e-9, (model, s, k)


@pytest.mark.parametrize("model", list(MODELS))
def test_margins_lyapunov_and_decay_pass_over_the_envelope(checks, model):
    r = checks[model]
    assert r.passed, {k: v for k, v in r.checks.items() if not v}
    assert r.min_margin_nodes >= 0.7 - 1e-9
    assert np.all(r.phase_margin >= 30.0)
    assert r.lyapunov_min_eig > 0
    for rate in r.decay_rates:  # simulated nonlinear decay within 10 % of xi wn
        assert rate["measured"] == pytest.approx(0.7, rel=0.1)


def test_decay_check_can_fail(designs):
    """A loop whose gains are halved decays visibly slower than designed: the check sees it."""
    d = designs["drone"]
    half = design_tracking(drone_spec(), xi=0.7, wn=0.5, n_s=2, n_kappa=2)
    measured = half.simulate_decay()[0]["measured"]
    assert abs(measured - d.decay_rate) > 0.1 * d.decay_rate


def test_model_defined_here_goes_through_the_pipeline():
    """An acceleration-commanded unicycle (not built in): x, y, theta, v; inputs a, w."""
    x, y, th, v, a, w = (ca.SX.sym(n) for n in ("x", "y", "theta", "v", "a", "w"))
    spec = VehicleSpec(
        "accel_unicycle",
        state=ca.vertcat(x, y, th, v),
        inputs=ca.vertcat(a, w),
        f=ca.vertcat(v * ca.cos(th), v * ca.sin(th), w, a),
        state_roles=("x", "y", "heading", "speed"),
        input_roles=("other", "other"),
        tracked=ca.vertcat(x, y),
        input_bounds=((-1.0, 1.0), (-1.0, 1.0)),
        v_max=0.5,
    )
    d = design_tracking(spec, n_s=3, n_kappa=3)
    r = d.verify()
    assert r.passed, r.checks
    assert r.pole_error <= 1e-9
    # the runtime law tracks a circle of radius 2 m at 0.3 m/s on the model itself
    R, s, dt = 2.0, 0.3, 0.02
    state = np.array([R + 0.15, -0.1, np.pi / 2 + 0.1, 0.0])
    f = ca.Function("f", [spec.state, spec.inputs], [spec.f])

    def rk4(xk, u):
        k1 = np.array(f(xk, u)).ravel()
        k2 = np.array(f(xk + 0.5 * dt * k1, u)).ravel()
        k3 = np.array(f(xk + 0.5 * dt * k2, u)).ravel()
        k4 = np.array(f(xk + dt * k3, u)).ravel()
        return xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    errs = []
    for k in range(1200):
        ang = s * k * dt / R
        ref = np.array([[R * np.cos(ang), R * np.sin(ang), ang + np.pi / 2, s, s / R]])
        errs.append(np.hypot(state[0] - ref[0, 0], state[1] - ref[0, 1]))
        state = rk4(state, d.command(state[None, :], ref)[0])
    assert errs[0] > 0.1 and max(errs[-200:]) < 1e-3


def test_uncontrollable_model_is_refused_with_the_reason():
    x, y, th, b, v, w = (ca.SX.sym(n) for n in ("x", "y", "theta", "b", "v", "w"))
    spec = VehicleSpec(
        "with_dead_state",
        state=ca.vertcat(x, y, th, b),
        inputs=ca.vertcat(v, w),
        f=ca.vertcat(v * ca.cos(th), v * ca.sin(th), w, 0 * b),
        state_roles=("x", "y", "heading", "other"),
        input_roles=("speed", "other"),
        tracked=ca.vertcat(x, y),
        input_bounds=((-1, 1), (-1, 1)),
        v_max=0.5,
    )
    with pytest.raises(NotControllableError, match=r"not controllable .*z_b.* cannot be moved"):
        design_tracking(spec, n_s=2, n_kappa=2)


def test_model_that_is_not_invariant_is_refused():
    x, y, th, v, w = (ca.SX.sym(n) for n in ("x", "y", "theta", "v", "w"))
    spec = VehicleSpec(
        "world_fixed",
        state=ca.vertcat(x, y, th),
        inputs=ca.vertcat(v, w),
        f=ca.vertcat(v, 0 * x, w),  # drives along world x whatever the heading
        state_roles=("x", "y", "heading"),
        input_roles=("speed", "other"),
        tracked=ca.vertcat(x, y),
        input_bounds=((-1, 1), (-1, 1)),
        v_max=0.5,
    )
    with pytest.raises(pc.InputError, match="not invariant under planar rotations"):
        path_error_dynamics(spec)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"xi": 1.0}, "xi: must lie in"),
        ({"wn": 1e9}, "wn: must lie in"),
        ({"s_min": 0.0}, "s_min: must lie in"),
        ({"n_s": 1}, "n_s: must be an integer"),
        ({"kappa_max": float("nan")}, "kappa_max: must be finite"),
    ],
)
def test_bad_design_parameters(kw, match):
    with pytest.raises(pc.InputError, match=match):
        design_tracking(unicycle_spec(), **kw)


def test_model_spec_parameters():
    assert model_spec("car", wheelbase=0.5).f.shape == (4, 1)
    with pytest.raises(pc.InputError, match="wheelbase: is not a parameter of the drone"):
        model_spec("drone", wheelbase=0.3)
    with pytest.raises(pc.InputError, match="lag: must be a finite number >= 0"):
        drone_spec(lag=-1.0)


@pytest.mark.parametrize(
    "spec,kw",
    [
        # the decay check once chased the rounding floor of F (about eps s): minutes at 100 m/s
        (lambda: drone_spec(v_max=100.0), {"kappa_max": 100.0}),
        (lambda: drone_spec(v_max=1000.0), {"kappa_max": 0.0}),
        (lambda: unicycle_spec(v_max=1000.0, w_max=100.0), {"kappa_max": 0.0}),
    ],
)
def test_simulated_decay_at_huge_speeds_is_fast_and_exact(spec, kw):
    import time

    d = design_tracking(spec(), n_s=3, n_kappa=3, **kw)
    t0 = time.perf_counter()
    rates = d.simulate_decay()
    assert time.perf_counter() - t0 < 20.0  # (was > 200 s for the first)
    for r in rates:
        assert r["measured"] == pytest.approx(0.7, rel=0.05), r


def test_simulated_decay_of_a_loop_that_leaves_its_neighbourhood_is_finite_and_fails():
    # a unicycle at 1000 m/s on kappa = 0.1 (turning at w_max = 100 rad/s, 100 wn): the
    # linearised loop is stable, the nonlinear one runs off; the run stops once the loop's
    # Lyapunov form has grown fourfold and reports the growth as a negative rate
    import time

    d = design_tracking(unicycle_spec(v_max=1000.0, w_max=100.0), kappa_max=0.1, n_s=3, n_kappa=3)
    t0 = time.perf_counter()
    top = d.simulate_decay([(1000.0, 0.1)])[0]
    assert time.perf_counter() - t0 < 10.0  # (ran the whole horizon at 100 rad/s: ~20 s)
    assert np.isfinite(top["measured"]) and top["measured"] < 0.0


def test_simulated_decay_of_a_car_driven_off_its_model_is_finite():
    # on kappa = 100 1/m the car's loop drives the steering towards pi/2: the integrator
    # cannot continue (it raised a TypeError from an empty solution); the rate is the ends'
    d = design_tracking(car_spec(), kappa_max=100.0, n_s=2, n_kappa=2)
    rates = d.simulate_decay()
    assert all(np.isfinite(r["measured"]) for r in rates)
    assert any(abs(r["measured"] - 0.7) > 0.07 for r in rates)


def test_stiff_lagged_drone_decays_as_designed_with_the_implicit_solver():
    # a 1 ms lag under the default design: poles -1000, -1010 beside -0.7 +/- 0.71j
    d = design_tracking(drone_spec(lag=1e-3), s_max=0.45, n_s=3, n_kappa=3)
    for r in d.simulate_decay():
        assert r["measured"] == pytest.approx(0.7, rel=0.05), r


@pytest.mark.parametrize("xi", [1e-6, 1e-3, 0.0095])
def test_simulated_decay_refuses_a_damping_its_fit_cannot_resolve(xi):
    d = design_tracking(drone_spec(), xi=xi, n_s=2, n_kappa=2)  # (the design itself is fine)
    with pytest.raises(pc.InputError, match=r"^xi: .* too lightly damped .* xi >= 0\.0095"):
        d.simulate_decay()
    with pytest.raises(pc.InputError, match=r"^xi: "):
        d.verify()
    assert d.verify(simulate=False).checks["poles_match"]


def test_lightest_damping_the_fit_resolves_is_simulated():
    d = design_tracking(drone_spec(), xi=0.0096, n_s=2, n_kappa=2)
    assert d.simulate_decay([(0.3, 0.0)])[0]["measured"] == pytest.approx(0.0096, rel=0.1)


@pytest.mark.parametrize(
    "spec,s,kappa",
    [
        (lambda: drone_spec(lag=1e-3), 0.05, -0.5),  # was "rank 2 < 4": a 1 ms lag
        (lambda: unicycle_spec(v_max=1000.0, w_max=100.0), 375.0, -100.0),  # "rank 2 < 3"
        (lambda: car_spec(v_max=100.0), 25.0, -100.0),  # "rank 3 < 4"
    ],
)
def test_controllability_is_decided_on_the_scaled_pair(spec, s, kappa):
    from perimctl.control.design import check_controllable

    sp = spec()
    A, B = path_error_dynamics(sp).linearize().numeric(s, kappa)
    import control as ct

    C = np.asarray(ct.ctrb(A, B))
    sv = np.linalg.svd(C, compute_uv=False)
    assert np.sum(sv > 1e-9 * sv[0]) < sp.n  # the unscaled Kalman test calls it uncontrollable
    check_controllable(A, B, state_names=sp.state_names, where="here")  # it is controllable


@pytest.mark.parametrize(
    ("s_max", "match"),
    [
        (-1.0, r"^s_max: must lie in \(0\.001, v_max = 0\.5\]"),
        (0.6, r"^s_max: must lie in"),
        (1e-3, r"^s_max: must lie in"),
    ],
)
def test_a_bad_s_max_is_named_before_the_s_min_it_bounds(s_max, match):
    # s_max = -1 was reported as "s_min: must lie in [0.001, s_max = -1)"
    with pytest.raises(pc.InputError, match=match):
        design_tracking(drone_spec(), s_max=s_max)
