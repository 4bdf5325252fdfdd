"""
A transit planner of your own
=============================

Any object with ``command(poses, goals, *, dt, perimeters)`` is a transit planner. This one
keeps out of every hazard region on the way: it steers at the entry point but adds a push
away from any perimeter the robot is about to cross (a crude potential field). The thesis's
straight-line transit drives through the other region.

Run it with ``python examples/07_custom_transit.py [OUT_DIR]``.
"""

from __future__ import annotations

import math

import numpy as np
from _common import check, out_dir, save

import perimctl as pc


class AvoidRegions:
    def __init__(self, speed=0.5, gain=1.5, margin=0.8):
        self.speed, self.gain, self.margin = speed, gain, margin

    def command(self, poses, goals, *, dt, perimeters):
        heading = np.arctan2(goals[:, 1] - poses[:, 1], goals[:, 0] - poses[:, 0])
        for per in perimeters:  # bend the heading away from regions we are close to
            cp = per.closest_point(poses[:, :2])
            near_goal = np.hypot(*(cp.point - goals[:, :2]).T) < 1.5
            close = (cp.distance < self.margin) & ~near_goal
            away = np.arctan2(poses[:, 1] - cp.point[:, 1], poses[:, 0] - cp.point[:, 0])
            tangent = away + np.pi / 2
            heading = np.where(close, tangent, heading)
        alpha = (heading - poses[:, 2] + math.pi) % (2 * math.pi) - math.pi
        return np.column_stack([self.speed * np.maximum(np.cos(alpha), 0.0), self.gain * alpha])


def crossed(res, name):
    """Simulated seconds that robot 0 spent inside perimeter ``name``."""
    per = pc.Perimeter(res.snapshots[0].samples[name], degree=5)
    return float(per.contains(res.poses[:, 0, :2]).sum() * res.dt)


out = out_dir()
# robot 0 is allocated to the long perimeter B, on the far side of A
a = pc.Perimeter(pc.circle(n=50, radius=1.5, center=(0.0, 0.0)), name="A", degree=5)
b = pc.Perimeter(pc.circle(n=80, radius=4.0, center=(9.0, 0.0)), name="B", degree=5)
hazards = pc.PerimeterSet([a, b], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
team = pc.Team([[-3.0, 0.1, 0.0], [0.0, -2.6, 0.0]])
straight = pc.World(hazards, team).run(duration=40.0)
detour = pc.World(hazards, team, transit=AvoidRegions()).run(duration=40.0)
save(detour.plot().figure, out / "07_detour.png")
print(f"robot 0 goes to {straight.assigned_id(0, 0)}: inside A for "
      f"{crossed(straight, 'A'):.1f} s straight, {crossed(detour, 'A'):.1f} s with the planner")
check(crossed(detour, "A") < crossed(straight, "A"), "the planner keeps out of region A")
