"""Hazard-aware transit under patrol: robots leaving a perimeter reach the next one."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import perimctl as pc

#: A robot in transit that stays within this distance (m) of one place ...
_STILL_M = 0.05
#: ... for longer than this (s) must have been reported by the planner.
_STILL_S = 10.0

_SCENE = """
[simulation]
duration = 465.3
dt = 0.05
seed = 11
[robot]
radius = 0.2
[[robots]]
name = "r0"
pose = [-3.807, 0.551, 2.578]
[[robots]]
name = "r1"
pose = [-3.066, 0.361, 1.908]
[[perimeters]]
name = "P0"
shape = { kind = "ellipse", a = 1.953, b = 1.578, n = 55, center = [-0.0, -0.547], angle = 2.318 }
[[perimeters]]
name = "P1"
shape = { kind = "star", outer = 2.39, inner = 1.83, points = 3, n = 138, center = [8.493, 0.364] }
[[perimeters]]
name = "P2"
shape = { kind = "rough_circle", radius = 1.755, roughness = 0.077, modes = 2, n = 72, center = [17.365, -0.599], seed = 444 }
[[perimeters]]
name = "P3"
shape = { kind = "circle", radius = 1.744, n = 41, center = [25.3, -0.129] }
[[perimeters]]
name = "P4"
shape = { kind = "rough_circle", radius = 1.636, roughness = 0.109, modes = 3, n = 93, center = [33.952, 0.007], seed = 71 }
[navigation]
transit = "hazard_aware"
[navigation.planner]
margin = 0.256
lookahead = 0.585
replan_distance = 0.592
recheck_interval = 1.639
tolerance = 0.068
[allocation]
strategy = "patrol_sequence"
lap_fraction = 1.0
"""  # noqa: E501


def _tracked(res):
    """Names of the perimeters some robot tracked at some time."""
    on = res.phase == res.phase_code("tracking")
    return {res.perimeter_ids[j] for j in np.unique(res.assigned[on])}


def _first_visits(res):
    """Per perimeter name: when a robot first tracked it (s)."""
    on = res.phase == res.phase_code("tracking")
    out = {}
    for k, r in zip(*np.nonzero(on), strict=True):
        out.setdefault(res.perimeter_ids[res.assigned[k, r]], float(res.time[k]))
    return out


def _stands(res, *, still_m=_STILL_M, still_s=_STILL_S):
    """``(robot, x, y)`` of every robot that stood in transit within ``still_m`` of one place
    for longer than ``still_s`` (checked from each whole second)."""
    transit = res.phase == res.phase_code("transit")
    n = round(still_s / res.dt)
    every = max(1, round(1.0 / res.dt))
    out = []
    for r in range(res.n_robots):
        xy = res.poses[:, r, :2]
        for k in range(0, len(xy) - n, every):
            if not transit[k : k + n + 1, r].all():
                continue
            if np.hypot(*(xy[k : k + n + 1] - xy[k]).T).max() <= still_m:
                out.append((r, float(xy[k, 0]), float(xy[k, 1])))
                break
    return out


def _unreported(world, stands):
    """The stands the planner did not report (a "stalled" report of that robot)."""
    stalled = {rep.robot for rep in world.transit.reports if rep.kind == "stalled"}
    return [s for s in stands if s[0] not in stalled]


def test_the_patrol_scene_visits_every_perimeter():
    # the robot leaving P0 for P2 once stopped for good 0.2 m outside P0: the rest of its
    # path, planned from the way out, cut back through the clearance it had just left
    world = pc.World.from_scenario(pc.scenario_from_toml(_SCENE, source="patrol_scene.toml"))
    res = world.run()
    assert _tracked(res) == {"P0", "P1", "P2", "P3", "P4"}
    assert _stands(res) == []
    assert world.transit.n_kept_out == 0
    assert res.summary()["hazard_exposure_transit_s"] == 0.0  # and keeps out of every region


_KINDS = st.sampled_from(["circle", "ellipse", "star", "rough_circle"])


@st.composite
def _patrol_scenes(draw):
    """Two robots west of 3-5 perimeters in a row (the scene above, drawn at random)."""
    n = draw(st.integers(3, 5))
    lines = ["[simulation]", "duration = DURATION", "dt = 0.05", "seed = 3",
             "[robot]", "radius = 0.2"]  # fmt: skip
    for i in range(2):  # (0.6 m apart at least)
        x = draw(st.floats(-4.0, -2.8))
        y = draw(st.floats(0.3, 0.9)) * (1 if i else -1)
        th = draw(st.floats(-3.1, 3.1))
        lines += ["[[robots]]", f'name = "r{i}"', f"pose = [{x:.3f}, {y:.3f}, {th:.3f}]"]
    x = 0.0
    for j in range(n):
        kind = draw(_KINDS)
        size = draw(st.floats(1.4, 2.0))
        y = draw(st.floats(-0.6, 0.6))
        centre = f"center = [{x:.3f}, {y:.3f}]"
        if kind == "circle":
            shape = f'kind = "circle", radius = {size:.3f}, n = 48, {centre}'
        elif kind == "ellipse":
            b = size * draw(st.floats(0.7, 0.95))
            angle = draw(st.floats(0.0, 3.1))
            shape = (f'kind = "ellipse", a = {size:.3f}, b = {b:.3f}, n = 55, {centre}, '
                     f"angle = {angle:.3f}")  # fmt: skip
        elif kind == "star":
            shape = (f'kind = "star", outer = {size:.3f}, inner = {0.78 * size:.3f}, '
                     f"points = 3, n = 120, {centre}")  # fmt: skip
        else:
            seed = draw(st.integers(0, 999))
            shape = (f'kind = "rough_circle", radius = {size:.3f}, roughness = 0.08, '
                     f"modes = 2, n = 72, {centre}, seed = {seed}")  # fmt: skip
        lines += ["[[perimeters]]", f'name = "P{j}"', f"shape = {{ {shape} }}"]
        x += 2.0 * 2.4 + draw(st.floats(1.5, 3.0))
    margin = draw(st.floats(0.1, 0.3))
    lines += [
        "[navigation]", 'transit = "hazard_aware"', "[navigation.planner]",
        f"margin = {margin:.3f}",
        "[allocation]", 'strategy = "patrol_sequence"', "lap_fraction = 1.0",
    ]  # fmt: skip
    # a lap takes about 40 s and a transit to the next perimeter about 20 s: the robot that
    # starts on P0 visits P2..P{n-1} after it
    duration = 60.0 + 60.0 * (n - 1)
    return "\n".join(lines).replace("DURATION", f"{duration:g}"), n


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_patrol_scenes())
def test_random_patrol_scenes_visit_every_perimeter_and_never_stand_still(scene):
    text, n = scene
    world = pc.World.from_scenario(pc.scenario_from_toml(text, source="random_patrol.toml"))
    res = world.run()
    assert _tracked(res) == {f"P{j}" for j in range(n)}, _first_visits(res)
    assert _unreported(world, _stands(res)) == []
