"""Tests of perimctl.navigation.cbf: the CBF safety filter against an independent solver,
its safety over many steps, degenerate inputs, the dense baseline and the configuration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import minimize
from scipy.spatial.distance import pdist

import perimctl as pc
from perimctl.errors import InputError
from perimctl.navigation.cbf import CBFConfig, CBFSafetyFilter, CBFStats, cbf_filter

ROBOT = pc.RobotParams()
DT = 0.05


# ------------------------------------------------------------------------- helpers ----


def lookahead(poses, l):
    return poses[:, :2] + l * np.column_stack((np.cos(poses[:, 2]), np.sin(poses[:, 2])))


def barrier_rows(poses, parked, cfg, robot=ROBOT, dt=DT):
    """Every pair's row ``a . (u_i, u_j) >= b`` written from the equations (explicit J)."""
    l = cfg.lookahead
    big_d = 2 * (robot.radius + l) + cfg.margin
    s = math.hypot(robot.v_max, l * robot.w_max)
    p = lookahead(poses, l)
    out = []
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            ji, jj = (
                np.array([[math.cos(t), -l * math.sin(t)], [math.sin(t), l * math.cos(t)]])
                for t in (poses[i, 2], poses[j, 2])
            )
            r = p[i] - p[j]
            h = r @ r - big_d**2
            a = np.concatenate((2 * r @ ji, -2 * r @ jj))
            b = -cfg.gamma * h
            if cfg.tighten:  # E_ij / dt of the module notes
                s_ij = s * ((not parked[i]) + (not parked[j]))
                b += dt * (math.sqrt(r @ r) + s_ij * dt) * s_ij * robot.w_max
            out.append((i, j, a, b))
    return out


def slsqp_reference(poses, u_nom, parked, cfg, robot=ROBOT, dt=DT):
    """The filter's QP over all pairs, solved by scipy's generic SLSQP."""
    n = len(poses)
    w2 = np.tile(np.asarray(cfg.weights) ** 2, n)
    target = u_nom.ravel()
    ub = np.tile([robot.v_max, robot.w_max], n) * np.repeat(~parked, 2)
    cons = []
    for i, j, a, b in barrier_rows(poses, parked, cfg, robot, dt):
        idx = [2 * i, 2 * i + 1, 2 * j, 2 * j + 1]
        grad = np.zeros(2 * n)
        grad[idx] = a

        def fun(x, a=a, b=b, idx=idx):
            return a @ x[idx] - b

        cons.append({"type": "ineq", "fun": fun, "jac": lambda x, g=grad: g})
    res = minimize(
        lambda x: float(w2 @ (x - target) ** 2),
        np.zeros(2 * n),
        jac=lambda x: 2 * w2 * (x - target),
        method="SLSQP",
        bounds=list(zip(-ub, ub, strict=True)),
        constraints=cons,
        options={"ftol": 1e-14, "maxiter": 1000},
    )
    assert res.success, res.message
    return res.x.reshape(n, 2)


def random_team(rng, n, cfg, *, spread=(1.0, 1.5), robot=ROBOT):
    """``n`` robots whose closest look-ahead points are ``D * U(spread)`` apart (in the safe
    set), random headings."""
    big_d = cfg.safe_distance(robot)
    pts = rng.uniform(0.0, 1.0, (n, 2))
    pts *= big_d * rng.uniform(*spread) / pdist(pts).min()
    theta = rng.uniform(-math.pi, math.pi, n)
    xy = pts - cfg.lookahead * np.column_stack((np.cos(theta), np.sin(theta)))
    return np.column_stack((xy, theta))


def go_to_goal(poses, goals, robot=ROBOT):
    """A plain go-to-goal law, blind to the other robots."""
    d = goals - poses[:, :2]
    rho = np.hypot(d[:, 0], d[:, 1])
    err = pc.wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - poses[:, 2])
    v = np.minimum(robot.v_max, rho) * np.maximum(np.cos(err), 0.0)
    return np.column_stack(robot.saturate(v, 2.0 * err))


def within_limits(u, parked=None, robot=ROBOT):
    ok = np.all(np.abs(u[:, 0]) <= robot.v_max) and np.all(np.abs(u[:, 1]) <= robot.w_max)
    return bool(ok and np.isfinite(u).all() and (parked is None or np.all(u[parked] == 0.0)))


def simulate(poses, goals, cfg, steps):
    """Step a team driving to its goals through the filter; (end, min body distance,
    min look-ahead distance, filter)."""
    av = CBFSafetyFilter(cfg, ROBOT)
    still = np.zeros(len(poses), dtype=bool)
    dmin = pmin = math.inf
    for _ in range(steps):
        u = av.adjust(poses, go_to_goal(poses, goals), goals, still, DT)
        assert within_limits(u)
        poses = pc.unicycle_step(poses, u[:, 0], u[:, 1], DT)
        dmin = min(dmin, pdist(poses[:, :2]).min())
        pmin = min(pmin, pdist(lookahead(poses, cfg.lookahead)).min())
    return poses, dmin, pmin, av


# ---------------------------------------------------------- the QP, independently ----


@pytest.mark.parametrize("tighten", [True, False])
def test_matches_slsqp_on_random_small_teams(tighten):
    cfg = CBFConfig(tighten=tighten)
    rng = np.random.default_rng(7 + tighten)
    statuses = []
    for _ in range(60):
        n = int(rng.integers(2, 7))
        poses = random_team(rng, n, cfg)
        u_nom = np.column_stack((rng.uniform(-0.5, 0.5, n), rng.uniform(-0.4, 0.4, n)))
        parked = rng.uniform(size=n) < 0.2
        out = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, parked=parked, dt=DT)
        assert not out.fallback.any() and out.relaxed == 0
        ref = slsqp_reference(poses, u_nom, parked, cfg)
        assert_allclose(out.commands, ref, atol=1e-4, rtol=0)
        statuses.append(out.status)
    # the draw exercised every path: solver, closed form and untouched nominal commands
    assert {"solved", "closed_form", "nominal"} <= set(statuses), statuses


def test_closed_form_equals_the_solver():
    """Lone pairs within the bounds: the closed form (sparse path) is the QP's answer."""
    cfg = CBFConfig()
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(400):
        poses = random_team(rng, 2, cfg, spread=(1.0, 2.0))
        d = poses[1, :2] - poses[0, :2]
        facing = math.atan2(d[1], d[0]) + rng.uniform(-0.6, 0.6, 2)
        poses[:, 2] = facing + np.array([0.0, math.pi])  # roughly towards each other
        u_nom = np.column_stack((rng.uniform(0.1, 0.5, 2), rng.uniform(-0.3, 0.3, 2)))
        out = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, dt=DT)
        if out.status != "closed_form":
            continue
        found += 1
        qp = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, dt=DT, dense=True)
        assert qp.status == "solved" and qp.qp_robots == 2
        assert_allclose(out.commands, qp.commands, atol=1e-6, rtol=0)
    assert found >= 20


def test_safe_commands_come_back_unchanged():
    """No row active at the nominal commands (checked from the equations) => u = u_nominal."""
    cfg = CBFConfig()
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(300):
        n = int(rng.integers(2, 7))
        poses = random_team(rng, n, cfg, spread=(1.0, 2.5))
        u_nom = np.column_stack((rng.uniform(-0.5, 0.5, n), rng.uniform(-0.39, 0.39, n)))
        parked = np.zeros(n, dtype=bool)
        rows = barrier_rows(poses, parked, cfg)
        if not all(a @ np.r_[u_nom[i], u_nom[j]] > b + 1e-9 for i, j, a, b in rows):
            continue
        checked += 1
        out = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, dt=DT)
        assert_allclose(out.commands, u_nom, atol=1e-6, rtol=0)
        assert out.status == "nominal" and not out.fallback.any()
    assert checked >= 30


def test_sparse_and_dense_agree_on_random_teams():
    cfg = CBFConfig()
    rng = np.random.default_rng(5)
    for _ in range(8):
        n = int(rng.integers(6, 25))
        poses = random_team(rng, n, cfg, spread=(1.0, 1.2))
        u_nom = np.column_stack((rng.uniform(-0.5, 0.5, n), rng.uniform(-0.39, 0.39, n)))
        parked = rng.uniform(size=n) < 0.15
        a = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, parked=parked, dt=DT)
        b = cbf_filter(poses, u_nom, robot=ROBOT, config=cfg, parked=parked, dt=DT, dense=True)
        assert b.rows == n * (n - 1) // 2 and b.pairs.shape[0] == b.rows
        assert a.rows <= b.rows
        assert_allclose(a.commands, b.commands, atol=1e-5, rtol=0)


# ------------------------------------------------------------------- safety, over time --


@st.composite
def dense_teams(draw):
    cfg = CBFConfig(
        gamma=draw(st.floats(0.5, 10.0)),
        lookahead=draw(st.floats(0.05, 0.3)),
        margin=draw(st.floats(0.0, 0.05)),
        weights=(1.0, draw(st.floats(0.05, 2.0))),
        tighten=draw(st.booleans()),
    )
    n = draw(st.integers(2, 9))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    poses = random_team(rng, n, cfg, spread=(1.0, 1.3))
    centre = poses[:, :2].mean(axis=0)
    goals = centre + rng.uniform(-1.0, 1.0, (n, 2))  # through the crowd
    parked = rng.uniform(size=n) < draw(st.floats(0.0, 0.4))
    dt = draw(st.sampled_from([0.05, 0.1]))
    return cfg, poses, goals, parked, dt


@settings(max_examples=40, deadline=None)
@given(dense_teams())
def test_random_dense_teams_never_leave_the_safe_set(team):
    cfg, poses, goals, parked, dt = team
    l, big_d = cfg.lookahead, cfg.safe_distance(ROBOT)
    av = CBFSafetyFilter(cfg, ROBOT)
    for _ in range(30):
        h0 = pdist(lookahead(poses, l)) ** 2 - big_d**2
        u = av.adjust(poses, go_to_goal(poses, goals), goals, parked, dt)
        assert within_limits(u, parked)
        poses = pc.unicycle_step(poses, u[:, 0], u[:, 1], dt)
        h1 = pdist(lookahead(poses, l)) ** 2 - big_d**2
        assert h1.min() >= -1e-12  # the safe set is invariant ...
        assert pdist(poses[:, :2]).min() >= 2 * ROBOT.radius + cfg.margin - 1e-9  # ... so
        last = av.last
        assert last is not None
        if cfg.tighten and not last.fallback.any() and last.relaxed == 0:
            # the tightened rows alone give the discrete-time decay bound (all pairs)
            assert np.all(h1 >= (1 - cfg.gamma * dt) * h0 - 1e-9)
    assert av.stats.steps == 30 and av.stats.outside == 0


def test_head_on_pairs():
    """Exactly head-on, the filter stops both robots short (the symmetric deadlock of a
    CBF, no sideways force); a 5 cm offset lets them pass. Progress is reported."""
    cfg = CBFConfig()
    big_d = cfg.safe_distance(ROBOT)
    goals = np.array([[6.0, 0.0], [0.0, 0.0]])
    for offset in (0.0, 0.05):
        poses = np.array([[0.0, 0.0, 0.0], [6.0, offset, math.pi]])
        end, dmin, pmin, av = simulate(poses, goals, cfg, steps=800)
        assert dmin >= 2 * ROBOT.radius + cfg.margin - 1e-9
        assert pmin >= big_d - 1e-9
        assert av.stats.infeasible == 0
        left = np.hypot(*(end[:, :2] - goals).T)
        print(f"head-on, offset {offset} m: distance to goal {left.round(3)} m, {av.stats}")


def test_antipodal_swap_of_eight():
    cfg = CBFConfig()
    n = 8
    ang = np.arange(n) * 2 * math.pi / n
    start = 2.0 * np.column_stack((np.cos(ang), np.sin(ang)))
    poses = np.column_stack((start, ang + math.pi))
    end, dmin, pmin, av = simulate(poses, -start, cfg, steps=1200)
    assert dmin >= 2 * ROBOT.radius + cfg.margin - 1e-9
    assert pmin >= cfg.safe_distance(ROBOT) - 1e-9
    left = np.hypot(*(end[:, :2] + start).T)
    print(f"antipodal swap of 8: distance to goal max {left.max():.3f} m, mean "
          f"{left.mean():.3f} m (from 4 m), {av.stats}")  # fmt: skip


# ------------------------------------------------------------- degenerate and failing --


def no_pair_worse(before, after, cfg):
    """No pair leaves the safe set, none outside it gets worse, no body pair closes below
    the clearance (the filter's discrete-time condition)."""
    l, big_d = cfg.lookahead, cfg.safe_distance(ROBOT)
    h0 = pdist(lookahead(before, l)) ** 2 - big_d**2
    h1 = pdist(lookahead(after, l)) ** 2 - big_d**2
    d0, d1 = pdist(before[:, :2]), pdist(after[:, :2])
    return bool(
        np.all(h1 >= np.minimum(h0, 0.0) - 1e-12)
        and np.all(d1 >= np.minimum(d0, 2 * ROBOT.radius + cfg.margin) - 1e-12)
    )


@pytest.mark.parametrize(
    ("case", "poses", "u", "parked", "cfg"),
    [
        # robot 1 faces robot 0 0.2 m away: the look-ahead points coincide (a = 0)
        ("coincident look-ahead", [[0, 0, 0], [0.2, 0, math.pi]], [[0.5, 0.2], [0.5, -0.1]],
         None, CBFConfig()),
        ("identical poses", [[0, 0, 0], [0, 0, 0]], [[0.5, 0.2], [0.5, -0.1]], None,
         CBFConfig()),
        # bodies overlap (0.3 m < 2r) and gamma asks for more separation than the limits give
        ("overlapping", [[0, 0, 0], [0.3, 0, math.pi]], [[0.5, 0.0], [0.5, 0.0]], None,
         CBFConfig(gamma=10.0)),
        # a robot wedged between two parked ones, too close to both: jointly infeasible
        ("wedged", [[0, 0, 0], [0.45, 0, 0], [-0.45, 0, 0]], [[0.5, 0.3], [0, 0], [0, 0]],
         [False, True, True], CBFConfig()),
    ],
)  # fmt: skip
def test_infeasible_and_degenerate_inputs(case, poses, u, parked, cfg):
    poses = np.asarray(poses, dtype=float)
    u = np.asarray(u, dtype=float)
    still = np.zeros(len(poses), bool) if parked is None else np.asarray(parked)
    av = CBFSafetyFilter(cfg, ROBOT)
    for _ in range(10):
        out = av.adjust(poses, u, np.zeros((len(poses), 2)), still, DT)
        assert within_limits(out, still), case
        nxt = pc.unicycle_step(poses, out[:, 0], out[:, 1], DT)
        assert no_pair_worse(poses, nxt, cfg), case
        poses = nxt
    st_ = av.stats
    assert st_.fallbacks >= 1 and st_.infeasible >= 1, (case, st_)
    assert st_.outside >= 1 and math.isfinite(st_.max_violation)


def test_solver_failure_falls_back_safely(monkeypatch):
    import qpsolvers

    def broken(*args, **kwargs):
        raise RuntimeError("solver crashed")

    monkeypatch.setattr(qpsolvers, "solve_problem", broken)
    cfg = CBFConfig()
    rng = np.random.default_rng(2)
    poses = random_team(rng, 12, cfg, spread=(1.0, 1.1))
    u = np.column_stack((np.full(12, 0.5), rng.uniform(-0.39, 0.39, 12)))
    av = CBFSafetyFilter(cfg, ROBOT)
    out = av.adjust(poses, u, np.zeros((12, 2)), np.zeros(12, bool), DT)
    assert av.last is not None and av.last.status == "failed" and av.last.fallback.any()
    assert within_limits(out)
    assert no_pair_worse(poses, pc.unicycle_step(poses, out[:, 0], out[:, 1], DT), cfg)
    assert av.stats.infeasible == 1 and av.stats.fallbacks == 1
    assert av.stats.fallback_robots == int(av.last.fallback.sum())


@pytest.mark.parametrize("tighten", [False, True])
def test_the_step_dips_below_the_continuous_condition(tighten):
    """A robot at its safe distance from a parked one, its look-ahead point moving along the
    tangent while it turns towards it: ``dh/dt = 0`` (the continuous row holds), but the arc
    of the step enters the unsafe set. Without ``tighten`` the discrete-time check catches
    it (a counted fallback); with it the QP's answer is safe by itself."""
    cfg = CBFConfig(tighten=tighten)
    l, big_d = cfg.lookahead, cfg.safe_distance(ROBOT)
    v, w = 0.1, ROBOT.w_max  # the look-ahead point's path bends more than the circle h = 0
    th = math.atan2(-l * w, v)  # the look-ahead point moves along +x
    poses = np.array([[-l * math.cos(th), -l * math.sin(th), th], [0.0, big_d - l, math.pi / 2]])
    assert_allclose(lookahead(poses, l), [[0.0, 0.0], [0.0, big_d]], atol=1e-15)
    u = np.array([[v, w], [0.0, 0.0]])
    still = np.array([False, True])

    def h_after(cmd):
        nxt = pc.unicycle_step(poses, cmd[:, 0], cmd[:, 1], DT)
        return float(pdist(lookahead(nxt, l))[0] ** 2 - big_d**2)

    assert h_after(u) < -1e-6  # the nominal step leaves the safe set
    av = CBFSafetyFilter(cfg, ROBOT)
    out = av.adjust(poses, u, np.zeros((2, 2)), still, DT)
    assert h_after(out) >= 0.0
    assert av.last is not None
    if tighten:
        assert av.last.status == "closed_form" and av.stats.fallbacks == 0
    else:
        # the continuous row holds at the nominal commands (up to rounding: h = 0 here) ...
        assert av.last.violation < 1e-12 and av.last.relaxed == 0
        # ... so only the check scaled them
        assert av.stats.fallbacks == 1 and av.stats.fallback_robots == 1
        assert 0.0 <= av.last.scale[0] < 1.0 and av.last.scale[1] == 1.0
        assert_allclose(out[0], av.last.scale[0] * u[0], atol=1e-9)


# ------------------------------------------------------------------ the filter object --


def test_filter_is_a_collision_avoidance_and_resets():
    av = CBFSafetyFilter(CBFConfig(), ROBOT)
    assert isinstance(av, pc.CollisionAvoidance)
    poses = np.array([[0.0, 0.0, 0.0], [0.9, 0.0, math.pi]])
    for _ in range(3):
        av.adjust(poses, np.array([[0.5, 0.0], [0.5, 0.0]]), np.zeros((2, 2)),
                  np.zeros(2, bool), DT)  # fmt: skip
    assert av.stats.steps == 3 and av.stats.direct == 3
    av.reset()
    assert av.stats == CBFStats() and av.last is None


def test_world_runs_with_the_filter_and_resets_it():
    av = CBFSafetyFilter(CBFConfig(), ROBOT)
    world = pc.World.from_scenario(pc.grid_scenario(4, duration=1.0), avoidance=av)
    world.run()
    steps = av.stats.steps
    assert steps >= round(1.0 / world.dt)
    world.run()  # every run starts with fresh counters
    assert av.stats.steps == steps


# ----------------------------------------------------------------------- bad input ----


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gamma": 0.0}, r"^avoidance\.gamma: must be a finite number > 0, got 0\.0$"),
        ({"gamma": math.nan}, r"^avoidance\.gamma: must be a finite number > 0, got nan$"),
        ({"gamma": "2"}, r"^avoidance\.gamma: must be a number, got '2'$"),
        ({"gamma": True}, r"^avoidance\.gamma: must be a number, got True$"),
        ({"margin": -0.01}, r"^avoidance\.margin: must be a finite number >= 0, got -0\.01$"),
        ({"lookahead": 0}, r"^avoidance\.lookahead: must be a finite number > 0, got 0\.0$"),
        ({"lookahead": math.inf}, r"^avoidance\.lookahead: must be a finite number > 0"),
        ({"distance": -1.0}, r"^avoidance\.distance: must be a finite number > 0"),
        ({"weights": (1.0,)}, r"^avoidance\.weights: must be two numbers \(v, w\)"),
        ({"weights": "ab"}, r"^avoidance\.weights: must be two numbers \(v, w\)"),
        ({"weights": (1.0, 0.0)}, r"^avoidance\.weights: must be a finite number > 0"),
        ({"solver": "cvxopt"}, r"^avoidance\.solver: must be one of 'osqp', got 'cvxopt'$"),
        ({"tighten": "yes"}, r"^avoidance\.tighten: must be true or false, got 'yes'$"),
    ],
)
def test_bad_config_values(kwargs, match):
    with pytest.raises(InputError, match=match) as err:
        CBFConfig(**kwargs)
    assert "\n" not in str(err.value)


def test_run_time_checks_name_the_field():
    with pytest.raises(InputError, match=r"^avoidance\.distance: 0\.5 m must exceed the safe"):
        CBFSafetyFilter(CBFConfig(distance=0.5), ROBOT)
    with pytest.raises(InputError, match=r"^avoidance\.gamma: gamma \* dt = 2 must be <= 1"):
        cbf_filter(np.zeros((1, 3)), np.zeros((1, 2)), robot=ROBOT,
                   config=CBFConfig(gamma=20.0), dt=0.1)  # fmt: skip
    with pytest.raises(TypeError):
        CBFConfig(2.0)  # type: ignore[misc]  # keyword-only


@pytest.mark.parametrize(
    ("poses", "u", "dt", "match"),
    [
        (np.zeros((2, 2)), np.zeros((2, 2)), DT, r"^poses: must have shape \(R, 3\)"),
        (np.zeros((2, 3)), np.zeros((3, 2)), DT, r"^commands: must have shape \(2, 2\)"),
        (np.zeros((2, 3)), np.full((2, 2), np.nan), DT, r"^poses/commands: contain NaN"),
        (np.zeros((2, 3)), np.zeros((2, 2)), 0.0, r"^dt: must be a finite number > 0"),
    ],
)
def test_bad_filter_input(poses, u, dt, match):
    with pytest.raises(InputError, match=match):
        cbf_filter(poses, u, robot=ROBOT, config=CBFConfig(), dt=dt)
