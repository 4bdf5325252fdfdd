"""Tests of perimctl.navigation.avoidance: potential field, Algorithm 6 rule, safety layer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.distance import pdist

import perimctl as pc

ROBOT = pc.RobotParams()
D_SAFE = ROBOT.min_separation + pc.AvoidanceConfig().margin


def go_to_goal(poses, goals, robot=ROBOT):
    """A plain go-to-goal law (the attraction), blind to other robots."""
    d = goals - poses[:, :2]
    rho = np.hypot(d[:, 0], d[:, 1])
    err = pc.wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - poses[:, 2])
    v = np.minimum(robot.v_max, rho) * np.maximum(np.cos(err), 0.0)
    w = 2.0 * err
    return robot.saturate(v, w)


def simulate(poses, goals, *, config, dt=0.05, steps=600, robot=ROBOT):
    dmin = math.inf
    vmax = wmax = 0.0
    for _ in range(steps):
        v, w = go_to_goal(poses, goals, robot)
        out = pc.avoid_collisions(poses, v, w, goals=goals, robot=robot, config=config, dt=dt)
        vmax = max(vmax, np.abs(out.v).max())
        wmax = max(wmax, np.abs(out.w).max())
        poses = pc.unicycle_step(poses, out.v, out.w, dt)
        dmin = min(dmin, pdist(poses[:, :2]).min())
    return poses, dmin, vmax, wmax


# ---------------------------------------------------------------- safety guarantee -----


@st.composite
def close_configurations(draw):
    n = draw(st.integers(2, 6))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    # pack robots in a small box so that many pairs are within reach of each other
    # random points scaled so that the closest pair sits just above the clearance
    pts = rng.uniform(0, 1, (n, 2))
    closest = pdist(pts).min()
    assume(closest > 1e-6)
    pts *= D_SAFE * draw(st.floats(1.0, 1.5)) / closest
    theta = rng.uniform(-math.pi, math.pi, n)
    v = rng.uniform(-1.0, 1.0, n)  # some beyond the limit on purpose
    w = rng.uniform(-1.0, 1.0, n)
    dt = draw(st.sampled_from([0.05, 0.2, 1.0]))
    return np.column_stack((pts, theta)), v, w, dt


@settings(max_examples=50, deadline=None)
@given(close_configurations(), st.sampled_from(["larger", "smaller"]), st.integers(0, 63))
def test_one_step_never_breaches_clearance(cfg, rule, parked_bits):
    poses, v, w, dt = cfg
    parked = np.array([(parked_bits >> k) & 1 for k in range(poses.shape[0])], dtype=bool)
    config = pc.AvoidanceConfig(yield_rule=rule)
    out = pc.avoid_collisions(poses, v, w, parked=parked, robot=ROBOT, config=config, dt=dt)
    nxt = pc.unicycle_step(poses, out.v, out.w, dt)
    assert pdist(nxt[:, :2]).min() >= D_SAFE - 1e-12
    assert np.all(np.abs(out.v) <= ROBOT.v_max) and np.all(np.abs(out.w) <= ROBOT.w_max)
    assert not out.violated
    assert np.all(out.v[parked] == 0) and np.all(out.w[parked] == 0)
    assert out.min_distance >= D_SAFE * (1 - 1e-12)


@settings(max_examples=25, deadline=None)
@given(close_configurations())
def test_safety_layer_without_potential_field(cfg):
    """The guarantee does not rely on the repulsion or the slowing rule."""
    poses, v, w, dt = cfg
    config = pc.AvoidanceConfig(repel_speed=0.0, slow_speed=1.0, keep_right=0.0)
    out = pc.avoid_collisions(poses, v, w, robot=ROBOT, config=config, dt=dt)
    nxt = pc.unicycle_step(poses, out.v, out.w, dt)
    assert pdist(nxt[:, :2]).min() >= D_SAFE - 1e-12


def test_head_on_collision_course_many_steps():
    poses = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, math.pi]])
    goals = np.array([[6.0, 0.0], [0.0, 0.0]])
    end, dmin, vmax, wmax = simulate(poses, goals, config=pc.AvoidanceConfig(), steps=1000)
    assert dmin >= 2 * ROBOT.radius
    assert dmin >= D_SAFE - 1e-12
    assert vmax <= ROBOT.v_max and wmax <= ROBOT.w_max
    # keep-right breaks the symmetry: both robots get past each other and arrive
    assert_allclose(end[:, :2], goals, atol=0.05)


def test_crowd_swapping_antipodes():
    """Eight robots on a circle all heading for the opposite point: never closer than 2r."""
    n = 8
    ang = np.arange(n) * 2 * math.pi / n
    start = 2.0 * np.column_stack((np.cos(ang), np.sin(ang)))
    poses = np.column_stack((start, ang + math.pi))
    end, dmin, vmax, wmax = simulate(poses, -start, config=pc.AvoidanceConfig(), steps=1200)
    assert dmin >= D_SAFE - 1e-12
    assert vmax <= ROBOT.v_max and wmax <= ROBOT.w_max
    assert_allclose(end[:, :2], -start, atol=0.1)  # no deadlock: everybody arrives


def test_potential_field_alone_gives_no_guarantee():
    """Without the safety layer a weak field lets a head-on pair collide (why layer 3 exists)."""
    poses = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, math.pi]])
    goals = np.array([[6.0, 0.0], [0.0, 0.0]])
    weak = pc.AvoidanceConfig(safety=False, repel_speed=0.05, keep_right=0.0, slow_speed=0.5)
    _, dmin, _, _ = simulate(poses, goals, config=weak, steps=400)
    assert dmin < 2 * ROBOT.radius


def test_initial_violation_is_reported_and_not_worsened():
    poses = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, math.pi]])  # 0.3 m < 2r
    out = pc.avoid_collisions(
        poses, [0.5, 0.5], [0.0, 0.0], robot=ROBOT, config=pc.AvoidanceConfig(), dt=0.1
    )
    assert out.violated
    nxt = pc.unicycle_step(poses, out.v, out.w, 0.1)
    assert np.hypot(*(nxt[0, :2] - nxt[1, :2])) >= 0.3 - 1e-12


def test_separating_motion_is_not_limited():
    """Robots touching the clearance may drive apart at full speed (no freezing)."""
    poses = np.array([[0.0, 0.0, math.pi], [D_SAFE, 0.0, 0.0]])
    cfg = pc.AvoidanceConfig(repel_speed=0.0)
    out = pc.avoid_collisions(poses, [0.5, 0.5], [0.0, 0.0], robot=ROBOT, config=cfg, dt=0.1)
    assert_allclose(out.v, [0.5, 0.5], rtol=0, atol=0)
    assert not out.limited.any()


# ---------------------------------------------------------------- potential field -------


def test_repulsion_is_zero_beyond_distance_and_symmetric():
    cfg = pc.AvoidanceConfig(distance=1.0, keep_right=0.0)
    far = np.array([[0.0, 0.0, 0.0], [1.2, 0.0, 0.0]])
    out = pc.avoid_collisions(far, [0.0, 0.0], [0.0, 0.0], robot=ROBOT, config=cfg, dt=0.05)
    assert_allclose(out.repulsion, 0.0, atol=0)
    near = np.array([[0.0, 0.0, 0.0], [0.7, 0.0, 0.0]])
    out = pc.avoid_collisions(near, [0.0, 0.0], [0.0, 0.0], robot=ROBOT, config=cfg, dt=0.05)
    assert_allclose(out.repulsion[0], -out.repulsion[1], rtol=0, atol=1e-15)
    level = (1 / 0.7 - 1) / (1 / D_SAFE - 1)
    assert_allclose(out.repulsion[0], [-0.25 * level, 0.0], rtol=1e-12)


def test_head_on_both_veer_right():
    poses = np.array([[0.0, 0.0, 0.0], [0.8, 0.0, math.pi]])
    out = pc.avoid_collisions(
        poses, [0.3, 0.3], [0.0, 0.0], robot=ROBOT, config=pc.AvoidanceConfig(), dt=0.05
    )
    assert np.all(out.w < 0)  # clockwise = to the robot's right


def test_unassigned_robot_still_repels():
    poses = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0]])
    goals = np.array([[5.0, 0.0], [np.nan, np.nan]])
    out = pc.avoid_collisions(
        poses,
        [0.5, 0.0],
        [0.0, 0.0],
        goals=goals,
        robot=ROBOT,
        config=pc.AvoidanceConfig(),
        dt=0.05,
    )
    assert out.repulsion[0, 0] < 0 < out.repulsion[1, 0]
    assert np.all(np.isfinite(out.resultant))


# ---------------------------------------------------------------- Algorithm 6 rule ------


def _rule_case(rule, resultant="vector"):
    # robot 0 is near its goal (tracking), robot 1 far from its goal (transit); they close in
    poses = np.array([[0.0, 0.0, 0.0], [0.9, 0.0, math.pi]])
    goals = np.array([[0.3, 0.0], [-5.0, 0.0]])
    cfg = pc.AvoidanceConfig(yield_rule=rule, resultant=resultant, slow_speed=0.05)
    return pc.avoid_collisions(
        poses, [0.3, 0.3], [0.0, 0.0], goals=goals, robot=ROBOT, config=cfg, dt=0.05
    )


@pytest.mark.parametrize("resultant", ["vector", "scalar"])
def test_larger_resultant_yields_by_default(resultant):
    out = _rule_case("larger", resultant)
    assert out.slowed.tolist() == [False, True]
    assert abs(out.v[1]) <= 0.05


@pytest.mark.parametrize("resultant", ["vector", "scalar"])
def test_smaller_resultant_rule_option(resultant):
    out = _rule_case("smaller", resultant)
    assert out.slowed.tolist() == [True, False]
    assert abs(out.v[0]) <= 0.05


def test_no_slowing_for_parallel_neighbours():
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.8, 0.0]])
    cfg = pc.AvoidanceConfig()
    out = pc.avoid_collisions(poses, [0.4, 0.4], [0.0, 0.0], robot=ROBOT, config=cfg, dt=0.05)
    assert not out.slowed.any()
    thesis = pc.AvoidanceConfig(closing_only=False)
    out = pc.avoid_collisions(poses, [0.4, 0.4], [0.0, 0.0], robot=ROBOT, config=thesis, dt=0.05)
    assert out.slowed.sum() == 1


# ---------------------------------------------------------------- scaling & inputs ------


def test_neighbour_search_is_local():
    """On a sparse grid no pair is examined: cost does not grow with R^2."""
    g = np.arange(30) * 3.0
    xx, yy = np.meshgrid(g, g)
    poses = np.column_stack((xx.ravel(), yy.ravel(), np.zeros(xx.size)))
    n = poses.shape[0]
    out = pc.avoid_collisions(
        poses, np.full(n, 0.5), np.zeros(n), robot=ROBOT, config=pc.AvoidanceConfig(), dt=0.05
    )
    assert out.pairs.shape == (0, 2)
    assert out.min_distance == math.inf
    assert_allclose(out.v, 0.5, rtol=0, atol=0)


def test_min_interrobot_distance():
    assert pc.min_interrobot_distance([[0, 0, 1]]) == math.inf
    assert_allclose(pc.min_interrobot_distance([[0, 0, 0], [1, 1, 2], [4, 4, 0]]), math.sqrt(2))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"distance": 0.0}, "distance"),
        ({"slow_speed": -0.1}, "slow_speed"),
        ({"keep_right": 2.0}, "keep_right"),
        ({"resultant": "sum"}, "resultant"),
        ({"margin": math.nan}, "margin"),
    ],
)
def test_config_rejects_bad(kwargs, match):
    with pytest.raises(pc.InputError, match=match):
        pc.AvoidanceConfig(**kwargs)


def test_distance_must_exceed_clearance():
    with pytest.raises(pc.InputError, match="must exceed"):
        pc.avoid_collisions(
            np.zeros((1, 3)),
            [0.0],
            [0.0],
            robot=ROBOT,
            config=pc.AvoidanceConfig(distance=0.3),
            dt=0.1,
        )


@pytest.mark.parametrize(
    ("poses", "v", "goals", "dt", "match"),
    [
        (np.zeros((2, 2)), [0, 0], None, 0.1, "poses"),
        (np.zeros((2, 3)), [0], None, 0.1, "commands"),
        (np.zeros((2, 3)), [0, 0], np.zeros((3, 2)), 0.1, "goals"),
        (np.zeros((2, 3)), [0, 0], None, 0.0, "dt"),
        (np.zeros((2, 3)), [np.inf, 0], None, 0.1, "NaN"),
    ],
)
def test_avoid_rejects_bad_input(poses, v, goals, dt, match):
    with pytest.raises(pc.InputError, match=match):
        pc.avoid_collisions(
            poses, v, [0.0, 0.0], goals=goals, robot=ROBOT, config=pc.AvoidanceConfig(), dt=dt
        )


def _pairs_by_definition(xy, radius):
    """Every pair i < j, row-major, whose squared distance is at most radius^2 (numpy)."""
    i, j = np.triu_indices(len(xy), 1)
    d = xy[i] - xy[j]
    keep = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= radius * radius
    return np.column_stack([i[keep], j[keep]]).astype(np.int64).reshape(-1, 2)


@pytest.mark.parametrize("n", [0, 1, 2, 7, 40])
def test_brute_force_pairs_are_the_pairs_by_definition(n):
    from perimctl._kernels.avoidance import neighbour_pairs as _neighbour_pairs

    xy = np.random.default_rng(n).uniform(0.0, 4.0, (n, 2))
    brute = _neighbour_pairs(xy, 1.0)
    np.testing.assert_array_equal(brute, _pairs_by_definition(xy, 1.0))
    d = np.hypot(*(xy[brute[:, 0]] - xy[brute[:, 1]]).T)
    assert np.all(d <= 1.0) and np.all(brute[:, 0] < brute[:, 1])


# positions on a lattice of steps of a tenth of the radius (pairs at exactly the radius,
# points on cell edges, duplicates), or anywhere; clustered or spread out
_lattice = st.integers(-40, 40).map(lambda k: 0.1 * k)
_anywhere = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.tuples(_lattice | _anywhere, _lattice | _anywhere), min_size=0, max_size=120),
    st.sampled_from([0.1, 0.5, 1.0, 2.5, 1.0 + 1e-9]),
    st.sampled_from([1.0, 1e-3, 1e3]),
)
def test_grid_pairs_are_the_brute_force_pairs_in_its_order(points, radius, scale):
    # the grid's cells, their neighbours and its two counting sorts against the all-pairs
    # search: the same pairs in the same (row-major) order, which is what keeps a large
    # team's avoidance sums those of a small team
    from perimctl._kernels.avoidance import _pairs_brute, neighbour_pairs

    xy = np.array(points, dtype=float).reshape(-1, 2) * scale
    grid = neighbour_pairs(xy, radius * scale, brute_max=0)
    np.testing.assert_array_equal(grid, _pairs_brute(xy, radius * scale))
    np.testing.assert_array_equal(grid, _pairs_by_definition(xy, radius * scale))


@pytest.mark.parametrize(
    "xy, radius",
    [
        (np.column_stack([np.zeros(300), 0.5 * np.arange(300)]), 1.6),  # a column
        (np.column_stack([0.5 * np.arange(300), np.full(300, 7.0)]), 1.6),  # a row
        (np.zeros((60, 2)), 1.0),  # all in one place
        (np.array([[0.0, 0.0], [1e12, 0.0]] + [[0.5 * k, 0.0] for k in range(60)]), 1.0),
        (5e8 + np.random.default_rng(5).integers(0, 40, (90, 2)) * 0.25, 1.0),  # far out
        (np.random.default_rng(3).uniform(0, 5, (80, 2)), 0.0),  # only coincident points
        (np.random.default_rng(4).uniform(0, 5, (80, 2)), np.inf),  # every pair
    ],
    ids=["column", "row", "one-place", "span-1e12", "far-out", "radius-0", "radius-inf"],
)
def test_neighbour_pairs_of_awkward_teams(xy, radius):
    from perimctl._kernels.avoidance import neighbour_pairs

    np.testing.assert_array_equal(
        neighbour_pairs(xy, radius, brute_max=0), _pairs_by_definition(xy, radius)
    )


def test_grid_pairs_across_every_cell_edge():
    # pairs 0.9999 radii apart along x, their left point swept across two cells in steps
    # of 0.0005 radii (rows 10 radii apart, an anchor at x = 0): with cells even 0.1 %
    # narrower than the radius some pair would span three cells and be missed
    from perimctl._kernels.avoidance import neighbour_pairs

    r = 1.6
    s = np.linspace(0.0, 2.0 * r, 6401)
    rows = 10.0 * r * (np.arange(s.size) + 1.0)
    xy = np.vstack(
        [[0.0, 0.0], np.column_stack([np.repeat(s, 2), np.repeat(rows, 2)])]
    )
    xy[2::2, 0] += 0.9999 * r
    expected = np.column_stack([np.arange(1, xy.shape[0], 2), np.arange(2, xy.shape[0], 2)])
    np.testing.assert_array_equal(neighbour_pairs(xy, r, brute_max=0), expected)
