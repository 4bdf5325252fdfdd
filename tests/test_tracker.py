"""Tests of perimctl.navigation.tracker: the closed loop of navigation_step + unicycle_step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.distance import pdist

import perimctl as pc

ROBOT = pc.RobotParams()
TRACKING = int(pc.NavigationPhase.TRACKING)
TRANSIT = int(pc.NavigationPhase.TRANSIT)
IDLE = int(pc.NavigationPhase.IDLE)


@pytest.fixture(scope="module")
def circle():
    return pc.Perimeter(pc.circle(n=100, radius=2.0), degree=20, name="C")


def run(poses, perimeters, *, duration, dt=0.05, schedule=None, config=None, hold=None):
    """Closed loop; ``hold`` (robot indices) are robots that do not move (a stuck robot)."""
    schedule = schedule or pc.GainSchedule()
    config = config or pc.TrackerConfig()
    n = poses.shape[0]
    u = np.full(n, np.nan)
    ph = np.zeros(n, dtype=int)
    log = {"t": [], "pose": [], "error": [], "phase": [], "v": [], "w": [], "ref": []}
    for k in range(round(duration / dt)):
        out = pc.navigation_step(
            poses, perimeters, u, ph, schedule=schedule, robot=ROBOT, config=config, dt=dt,
        )  # fmt: skip
        for key, val in (
            ("t", k * dt),
            ("pose", poses),
            ("error", out.error),
            ("phase", out.phase),
            ("v", out.v),
            ("w", out.w),
            ("ref", out.reference),
        ):
            log[key].append(np.copy(val))
        v, w = out.v.copy(), out.w.copy()
        if hold is not None:
            v[hold] = 0.0
            w[hold] = 0.0
        poses = pc.unicycle_step(poses, v, w, dt)
        u, ph = out.params, out.phase
    return {key: np.array(val) for key, val in log.items()}


def test_single_robot_converges_on_static_circle(circle):
    log = run(np.array([[5.0, 1.0, 2.0]]), [circle], duration=60.0)
    t = log["t"]
    pe = np.hypot(log["error"][:, 0, 0], log["error"][:, 0, 1])
    phase = log["phase"][:, 0]
    assert phase[-1] == TRACKING
    converged = t[np.argmax((pe < 0.2) & (phase == TRACKING))]
    assert converged < 30.0
    steady = t > 30.0
    rms = math.sqrt(np.mean(pe[steady] ** 2))
    assert rms < 0.05
    # the robot really is on the circle, not just near its reference
    r = np.hypot(log["pose"][steady, 0, 0], log["pose"][steady, 0, 1])
    assert_allclose(r, 2.0, atol=0.01)
    # one transit -> tracking switch, no chattering
    assert np.count_nonzero(np.diff(phase)) == 1


@pytest.mark.parametrize(("xi", "wn"), [(0.7, 1.0), (0.5, 0.8), (0.8, 1.5)])
def test_small_error_decays_at_the_designed_rate(circle, xi, wn):
    """On a circle at constant v_d, w_d the error envelope is exp(-xi wn t) within 20 %."""
    config = pc.TrackerConfig(avoidance=None)
    sched = pc.GainSchedule(xi=xi, wn=wn)
    poses = np.array([[2.05, 0.0, np.pi / 2 + 0.05]])
    dt = 0.05
    u, ph = np.array([0.0]), np.array([TRACKING])
    norms, wd = [], []
    for _ in range(int(12 / dt)):
        out = pc.navigation_step(
            poses, [circle], u, ph, schedule=sched, robot=ROBOT, config=config, dt=dt,
        )  # fmt: skip
        norms.append(np.linalg.norm(out.error[0]))
        wd.append(out.reference[0, 4])
        poses = pc.unicycle_step(poses, out.v, out.w, dt)
        u, ph = out.params, out.phase
    t = np.arange(len(norms)) * dt
    assert_allclose(wd, 0.3 / 2.0, rtol=1e-3)  # constant feed-forward
    window = (t >= 1.0) & (t <= 10.0)
    slope = np.polyfit(t[window], np.log(np.array(norms)[window]), 1)[0]
    assert_allclose(slope, -xi * wn, rtol=0.2)


def test_limits_never_exceeded_in_a_busy_team(circle):
    other = pc.Perimeter(pc.ellipse(n=80, a=1.5, b=1.0, center=(6.0, 0.0)), degree=20)
    poses = np.array(
        [[0.0, 0.0, 0.0], [3.0, 3.0, -2.0], [6.0, 0.0, 1.0], [9.0, -2.0, 3.0], [-4.0, 0.0, 0.0]]
    )
    log = run(poses, [circle, circle, other, other, None], duration=40.0)
    assert np.all(np.abs(log["v"]) <= ROBOT.v_max)
    assert np.all(np.abs(log["w"]) <= ROBOT.w_max)
    dmin = min(pdist(p[:, :2]).min() for p in log["pose"])
    assert dmin >= 2 * ROBOT.radius
    assert np.all(log["phase"][-1, :4] == TRACKING)
    # the unassigned robot never moves and has no reference / error
    assert_allclose(log["pose"][:, 4], np.broadcast_to(poses[4], (len(log["t"]), 3)), atol=0)
    assert np.all(log["phase"][:, 4] == IDLE)
    assert np.all(np.isnan(log["error"][:, 4]))


def test_two_robots_on_a_collision_course(circle):
    """Both head for the same entry point from opposite sides: never closer than 2 radii."""
    poses = np.array([[4.5, 0.05, math.pi], [0.5, -0.05, 0.0]])
    log = run(poses, [circle, circle], duration=60.0)
    d = np.array([pdist(p[:, :2])[0] for p in log["pose"]])
    assert d.min() >= 2 * ROBOT.radius
    assert np.all(log["phase"][-1] == TRACKING)
    # and it really is a collision course: without avoidance they come closer than 2 radii
    blind = run(poses, [circle, circle], duration=30.0, config=pc.TrackerConfig(avoidance=None))
    assert min(pdist(p[:, :2])[0] for p in blind["pose"]) < 2 * ROBOT.radius


def test_robot_through_a_tracking_robot(circle):
    """A robot in transit crosses the circle where another one is tracking."""
    poses = np.array([[0.0, -2.0, 0.0], [2.0, 3.5, -math.pi / 2]])
    other = pc.Perimeter(pc.circle(n=60, radius=1.0, center=(2.0, -4.0)), degree=20)
    log = run(poses, [circle, other], duration=40.0)
    d = np.array([pdist(p[:, :2])[0] for p in log["pose"]])
    assert d.min() >= 2 * ROBOT.radius


def test_reference_waits_for_a_stuck_robot(circle):
    """Governor: a robot that cannot move keeps its reference close instead of losing it."""
    log = run(np.array([[2.0, 0.0, np.pi / 2]]), [circle], duration=20.0, hold=[0])
    ref0 = log["ref"][0, 0, :2]
    lag = np.linalg.norm(log["ref"][:, 0, :2] - ref0, axis=1)
    assert lag.max() <= pc.TrackerConfig().governor_stop + 0.05
    assert np.all(log["phase"][:, 0] == TRACKING)


def test_hysteresis_band(circle):
    cfg = pc.TrackerConfig()
    sched = pc.GainSchedule()

    def step(pose, u, ph):
        return pc.navigation_step(
            np.array([pose]), [circle], [u], [ph], schedule=sched, robot=ROBOT, config=cfg, dt=0.05
        )

    # 0.6 m outside the circle: in the band (d_in, d_out): each phase keeps itself
    assert step([2.6, 0.0, np.pi / 2], 0.0, TRANSIT).phase[0] == TRANSIT
    assert step([2.6, 0.0, np.pi / 2], 0.0, TRACKING).phase[0] == TRACKING
    # inside d_in: transit -> tracking; beyond d_out: tracking -> transit
    assert step([2.2, 0.0, np.pi / 2], 0.0, TRANSIT).phase[0] == TRACKING
    out = step([3.5, 0.0, np.pi / 2], 0.0, TRACKING)
    assert out.phase[0] == TRANSIT
    assert_allclose(out.reference[0, :2], [2.0, 0.0], atol=1e-6)  # re-acquired entry point
    # tracking robot far behind its reference along the curve, but on the curve: re-acquires
    out = step([2.0, 0.0, np.pi / 2], 0.25, TRACKING)
    assert out.phase[0] == TRACKING
    assert_allclose(out.reference[0, :2], [2.0, 0.0], atol=1e-6)


def test_idle_robot_becomes_active_when_assigned(circle):
    sched = pc.GainSchedule()
    cfg = pc.TrackerConfig()
    pose = np.array([[2.1, 0.0, np.pi / 2]])
    out = pc.navigation_step(
        pose, [None], [np.nan], [IDLE], schedule=sched, robot=ROBOT, config=cfg, dt=0.05
    )
    assert out.phase[0] == IDLE and out.v[0] == 0 and out.w[0] == 0
    out = pc.navigation_step(
        pose, [circle], out.params, out.phase, schedule=sched, robot=ROBOT, config=cfg, dt=0.05
    )
    assert out.phase[0] == TRACKING
    assert out.params[0] > 0  # already advanced
    assert out.avoidance is not None


def test_schedule_adjustment_is_flagged(circle):
    """A stopped reference (v_d = 0) makes the schedule floor v_d: flagged, not hidden."""
    out = pc.navigation_step(
        np.array([[2.0, -0.8, np.pi / 2]]),
        [circle],
        [0.0],
        [TRACKING],
        schedule=pc.GainSchedule(),
        robot=ROBOT,
        config=pc.TrackerConfig(),
        dt=0.05,
    )
    assert out.reference[0, 3] == 0.0
    assert out.gains_adjusted[0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"speed": 0.0}, "speed"),
        ({"d_in": -1.0}, "d_in"),
        ({"d_in": 1.0, "d_out": 1.0}, "d_out"),
        ({"governor_free": 0.7}, "governor_free"),
        ({"avoidance": "yes"}, "avoidance"),
    ],
)
def test_config_rejects_bad(kwargs, match):
    with pytest.raises(pc.InputError, match=match):
        pc.TrackerConfig(**kwargs)


@pytest.mark.parametrize(
    ("poses", "pers", "u", "ph", "cfg", "match"),
    [
        (np.zeros((2, 3)), [None], [0, 0], [0, 0], {}, "perimeters"),
        (np.zeros((1, 3)), [None], [0, 0], [0], {}, "params"),
        (np.zeros((1, 3)), [None], [0], [3], {}, "phase"),
        (np.zeros((1, 3)), [None], [0], [0.5], {}, "phase"),
        (np.zeros((1, 3)), ["C"], [0], [0], {}, r"perimeters\[0\]"),
        (np.full((1, 3), np.nan), [None], [0], [0], {}, "poses"),
        (np.zeros((1, 3)), [None], [0], [0], {"speed": 0.6}, "v_max"),
    ],
)
def test_step_rejects_bad_input(poses, pers, u, ph, cfg, match):
    with pytest.raises(pc.InputError, match=match):
        pc.navigation_step(
            poses,
            pers,
            u,
            ph,
            schedule=pc.GainSchedule(),
            robot=ROBOT,
            config=pc.TrackerConfig(**cfg),
            dt=0.05,
        )


def test_empty_team_and_unassignment(circle):
    kw = {
        "schedule": pc.GainSchedule(),
        "robot": ROBOT,
        "config": pc.TrackerConfig(),
        "dt": 0.05,
    }
    out = pc.navigation_step(np.zeros((0, 3)), [], [], [], **kw)
    assert out.v.shape == (0,) and out.phase.shape == (0,)
    # a tracking robot that loses its assignment stops and forgets its reference
    out = pc.navigation_step(np.array([[2.0, 0.0, 1.5]]), [None], [0.1], [TRACKING], **kw)
    assert out.phase[0] == IDLE and np.isnan(out.params[0])
    assert out.v[0] == 0.0 and out.w[0] == 0.0


def test_nonlinear_law_option_converges(circle):
    cfg = pc.TrackerConfig(nonlinear=True)
    log = run(np.array([[3.5, -1.0, 0.5]]), [circle], duration=40.0, config=cfg)
    pe = np.hypot(log["error"][-200:, 0, 0], log["error"][-200:, 0, 1])
    assert math.sqrt(np.mean(pe**2)) < 0.05
