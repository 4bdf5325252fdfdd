"""
A vehicle model of your own
===========================

A holonomic single integrator (its commands are the velocity ``(v_x, v_y)``), with a
controller and a transit planner for it: the built-in unicycle parts refuse another
vehicle's commands, so a world with this vehicle gets its own parts.

Run it with ``python examples/04_custom_vehicle.py [OUT_DIR]``.
"""

from __future__ import annotations

import math

import numpy as np
from _common import check, out_dir, save

import perimctl as pc


class SingleIntegrator:
    """x' = v_x, y' = v_y; the heading follows the velocity; |v| <= v_max."""

    input_names = ("vx", "vy")

    def __init__(self, v_max=0.5):
        self.v_max = v_max

    def saturate(self, commands):
        speed = np.hypot(commands[:, 0], commands[:, 1])
        return commands * np.minimum(1.0, self.v_max / np.maximum(speed, 1e-300))[:, None]

    def step(self, poses, commands, dt):
        new = poses.copy()
        new[:, :2] += dt * commands
        moving = np.hypot(commands[:, 0], commands[:, 1]) > 1e-9
        new[moving, 2] = np.arctan2(commands[moving, 1], commands[moving, 0])
        return new


class FeedForwardPD:
    """Velocity of the reference along the tangent plus a pull towards it."""

    def command(self, poses, references, dt):
        th = references[:, 2]
        along = references[:, 3:4] * np.column_stack([np.cos(th), np.sin(th)])
        return along + 1.5 * (references[:, :2] - poses[:, :2])


class GoStraight:
    def command(self, poses, goals, *, dt, perimeters):
        return 2.0 * (goals[:, :2] - poses[:, :2])


out = out_dir()
spill = pc.Perimeter(pc.star(n=60, inner=2.0, outer=3.0, points=5), name="spill", degree=5)
hazards = pc.PerimeterSet([spill], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
team = pc.Team([[6.0, 0.0, 0.0], [-6.0, 0.0, 0.0], [0.0, 6.0, 0.0]],
               vehicle=SingleIntegrator())
world = pc.World(hazards, team, controller=FeedForwardPD(), transit=GoStraight(),
                 avoidance=None)
res = world.run(duration=40.0)
save(res.plot().figure, out / "04_single_integrator.png")
pe = np.hypot(res.errors[-100:, :, 0], res.errors[-100:, :, 1])
check(bool((res.phase[-1] == 2).all()) and float(pe.max()) < 0.05,
      f"three single integrators track the star, worst error {pe.max() * 100:.2f} cm")
