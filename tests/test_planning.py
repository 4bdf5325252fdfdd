"""Hazard-aware transit: shortest paths around regions, and the planner in the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.navigation.planning import shortest_path


def _length(path):
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def _tangent_arc_tangent(s, g, c, r):
    """Exact shortest length from s to g outside the disc (c, r)."""
    d = g - s
    t = np.clip(np.dot(c - s, d) / np.dot(d, d), 0.0, 1.0)
    if np.hypot(*(s + t * d - c)) >= r:  # the segment misses the disc: straight
        return float(np.hypot(*d))
    ds, dg = np.hypot(*(s - c)), np.hypot(*(g - c))
    ang = math.acos(np.clip(np.dot(s - c, g - c) / (ds * dg), -1, 1))
    arc = ang - math.acos(r / ds) - math.acos(r / dg)
    return math.sqrt(ds**2 - r**2) + math.sqrt(dg**2 - r**2) + r * max(arc, 0.0)


@settings(max_examples=40, deadline=None)
@given(
    st.floats(1.3, 4.0), st.floats(-math.pi, math.pi), st.floats(1.3, 4.0),
    st.floats(2.6, 3.6), st.floats(0.5, 2.0),
)  # fmt: skip
def test_around_a_disc_the_path_is_tangent_arc_tangent(rs, phi, rg, dphi, radius):
    s = rs * radius * np.array([math.cos(phi), math.sin(phi)])
    g = rg * radius * np.array([math.cos(phi + dphi), math.sin(phi + dphi)])
    disc = shapely.Point(0.0, 0.0).buffer(radius, quad_segs=16)
    path = shortest_path(s, g, [disc])
    assert path is not None
    assert_allclose(path[0], s, rtol=0, atol=0)
    assert_allclose(path[-1], g, rtol=0, atol=0)
    line = shapely.LineString(path)
    assert not disc.relate_pattern(line, "T********")  # never inside the obstacle
    # the inscribed 64-gon makes the path at most ~0.1 % shorter than round the circle
    # (and never longer than the exact path: the polygon lies inside the circle)
    exact = _tangent_arc_tangent(s, g, np.zeros(2), radius)
    assert exact * (1 - 2e-3) <= _length(path) <= exact * (1 + 1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_random_scenes_paths_keep_out_of_every_obstacle(seed):
    rng = np.random.default_rng(seed)
    obstacles = []
    while len(obstacles) < 5:
        c, r = rng.uniform(-8, 8, 2), rng.uniform(0.5, 2.0)
        disc = shapely.Point(*c).buffer(r, quad_segs=4)
        if all(not disc.buffer(0.3).intersects(o) for o in obstacles):
            obstacles.append(disc)
    union = shapely.union_all(obstacles)
    ends = []
    while len(ends) < 2:
        p = rng.uniform(-10, 10, 2)
        if union.distance(shapely.Point(*p)) > 0.1:
            ends.append(p)
    path = shortest_path(ends[0], ends[1], obstacles)
    assert path is not None
    assert not union.relate_pattern(shapely.LineString(path), "T********")
    assert _length(path) >= float(np.hypot(*(ends[1] - ends[0]))) - 1e-9


def test_no_path_to_an_enclosed_goal():
    ring = shapely.Point(0, 0).buffer(3.0).difference(shapely.Point(0, 0).buffer(2.0))
    assert shortest_path((5.0, 0.0), (0.0, 0.0), [ring]) is None
    assert shortest_path((0.0, 0.0), (0.5, 0.0), [ring]) is not None  # both inside the hole


def _scene(*discs, robots):
    pers = [pc.Perimeter(pc.circle(n=48, radius=r, center=c), name=n, degree=5)
            for n, c, r in discs]  # fmt: skip
    return pc.PerimeterSet(pers, merge_distance=0.5, split_delta=0.5, fov_area=math.pi), \
        pc.Team(robots)  # fmt: skip


def _exposure(res, pset, robot=0):
    """Seconds robot ``robot`` spends in transit with its body inside a region's outline."""
    inside = 0.0
    for per in pset.perimeters.values():
        region = shapely.Polygon(per.calculated_samples).buffer(res.robot_radius)
        transit = res.phase[:, robot] == 1
        pts = shapely.points(res.poses[transit, robot, :2])
        inside += float(shapely.contains(region, pts).sum()) * res.dt
    return inside


def test_a_robot_whose_straight_line_crosses_two_regions_keeps_out_of_both():
    # robot 0 is allocated to T, far to the right; A and B lie on its straight line
    pset, team = _scene(("A", (-3.0, 0.0), 1.0), ("B", (1.0, 0.3), 0.8), ("T", (8.0, 0.0), 2.5),
                        robots=[[-7.0, 0.0, 0.0], [-3.0, -2.5, 0.0], [1.0, 2.5, 0.0]])
    straight = pc.World(pset, team).run(duration=45.0)
    plan = pc.HazardAwareTransit()
    planned = pc.World(pset, team, transit=plan).run(duration=45.0)
    assert straight.assigned_id(0, 0) == planned.assigned_id(0, 0) == "T"
    others = pc.PerimeterSet([pset.perimeters["A"], pset.perimeters["B"]], merge_distance=0.5,
                             split_delta=0.5, fov_area=math.pi)  # fmt: skip
    assert _exposure(straight, others) > 1.0  # the thesis's transit drives through them
    assert _exposure(planned, others) == 0.0
    assert planned.phase[-1, 0] == 2  # and still reaches its target
    assert np.all(np.abs(planned.commands[..., 0]) <= planned.v_max * (1 + 1e-12))
    assert np.all(np.abs(planned.commands[..., 1]) <= planned.w_max * (1 + 1e-12))
    assert plan.reports == ()


def test_an_enclosed_target_is_reported():
    ring = [(f"R{k}", (3.2 * math.cos(a), 3.2 * math.sin(a)), 1.4)
            for k, a in enumerate(np.linspace(0, 2 * np.pi, 8, endpoint=False))]  # fmt: skip
    pers = [pc.Perimeter(pc.circle(n=40, radius=r, center=c), name=n, degree=5)
            for n, c, r in [*ring, ("T", (0.0, 0.0), 0.8)]]  # fmt: skip
    plan = pc.HazardAwareTransit()
    goal = pers[-1].closest_point(np.array([[9.0, 0.0]])).point
    out = plan.command(np.array([[9.0, 0.0, np.pi]]), np.c_[goal, [0.0]], dt=0.05,
                       perimeters=pers, robots=np.array([3]))  # fmt: skip
    assert out.shape == (1, 2) and np.isfinite(out).all()
    assert [(r.robot, r.kind, r.target) for r in plan.reports] == [(3, "unreachable", "T")]


def test_a_region_moving_across_the_path_triggers_a_replan():
    pset, team = _scene(("T", (8.0, 0.0), 1.5), robots=[[-6.0, 0.0, 0.0]])
    block = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(0.0, 6.0)), name="M", degree=5)
    moving = pc.PerimeterSet([*pset.perimeters.values(), block], merge_distance=0.5,
                             split_delta=0.5, fov_area=math.pi,
                             motions={"M": pc.RandomWalkMotion(speed=0.0)})  # fmt: skip
    plan = pc.HazardAwareTransit()
    still = pc.World(moving, team, transit=plan).run(duration=4.0)
    n_still = plan.n_plans
    assert n_still == 1 and still.phase[-1, 0] == 1

    class Down:
        max_speed, is_static = 1.5, False

        def displace(self, samples, t, dt, rng):
            return np.tile([0.0, -1.5 * dt], (len(samples), 1))  # 1.5 m/s down the y axis

    falling = pc.PerimeterSet([*pset.perimeters.values(), block], merge_distance=0.5,
                              split_delta=0.5, fov_area=math.pi, motions={"M": Down()})
    plan2 = pc.HazardAwareTransit()
    pc.World(falling, team, transit=plan2).run(duration=4.0)
    assert plan2.n_plans > n_still  # the region crossed the planned path: replanned


def test_bad_planner_settings_are_named():
    with pytest.raises(pc.InputError, match=r"transit\.clearance: must be a finite number > 0"):
        pc.HazardAwareTransit(clearance=0.0)
    with pytest.raises(pc.InputError, match=r"transit\.tolerance: must be below the clearance"):
        pc.HazardAwareTransit(clearance=0.1, tolerance=0.2)


def _drive(plan, pose, goal, pers, *, seconds, dt=0.05, v_max=0.5, w_max=np.pi / 2):
    """The unicycle poses under ``plan``'s commands towards a fixed entry point, until it is
    within 5 cm of it (then it would track)."""
    pose, out = np.array(pose, dtype=float), []
    g = np.array([[*goal, 0.0]])
    for _ in range(round(seconds / dt)):
        if math.hypot(pose[0] - goal[0], pose[1] - goal[1]) < 0.05:
            break
        v, w = plan.command(pose[None], g, dt=dt, perimeters=pers, robots=np.array([0]))[0]
        v, w = min(max(v, 0.0), v_max), min(max(w, -w_max), w_max)
        th = pose[2] + 0.5 * w * dt
        pose = pose + np.array([v * dt * math.cos(th), v * dt * math.sin(th), w * dt])
        out.append(pose.copy())
    return np.array(out)


def test_a_robot_leaving_a_region_goes_round_it_not_back_through_it():
    # a robot on the far side of H (it tracked H) leaves for T beyond H: it first leaves
    # H's clearance by the shortest way out (to the left), and the rest of its path goes
    # round H; H is not left out of the obstacles once the robot is out of its clearance
    h = pc.Perimeter(pc.circle(n=48, radius=1.5, center=(0.0, 0.0)), name="H", degree=5)
    t = pc.Perimeter(pc.circle(n=48, radius=1.5, center=(8.0, 0.0)), name="T", degree=5)
    plan = pc.HazardAwareTransit(clearance=0.45)
    goal = t.closest_point(np.array([[0.0, 0.0]])).point[0]
    poses = _drive(plan, (-1.5, 0.0, math.pi / 2), goal, [h, t], seconds=40.0)
    region = shapely.Polygon(h.calculated_samples)
    d = shapely.distance(region, shapely.points(poses[:, :2]))
    out = int(np.argmax(d >= plan.clearance))  # out of H's clearance, then round H
    assert d[out] >= plan.clearance and d[out:].min() > 0.2
    assert np.hypot(*(poses[-1, :2] - goal)) < 0.1
    assert [(r.kind, r.target) for r in plan.reports] == [("inside", "T")]


def test_the_way_out_leaves_every_clearance_it_would_end_in():
    # two regions 0.3 m apart (closer than twice the clearance): a robot inside the gap
    # leaves both clearances, not just the one it stands in
    a = pc.Perimeter(pc.circle(n=48, radius=1.0, center=(0.0, 0.0)), name="A", degree=5)
    b = pc.Perimeter(pc.circle(n=48, radius=1.0, center=(2.3, 0.0)), name="B", degree=5)
    t = pc.Perimeter(pc.circle(n=48, radius=1.0, center=(1.15, 8.0)), name="T", degree=5)
    plan = pc.HazardAwareTransit(clearance=0.45)
    goal = t.closest_point(np.array([[1.15, 0.0]])).point[0]
    poses = _drive(plan, (1.05, -0.3, 0.0), goal, [a, b, t], seconds=40.0)
    regions = [shapely.Polygon(p.calculated_samples) for p in (a, b)]
    pts = shapely.points(poses[:, :2])
    d = np.minimum(*(shapely.distance(r, pts) for r in regions))
    assert d.min() > 0.0  # never inside either
    assert np.hypot(*(poses[-1, :2] - goal)) < 0.1
