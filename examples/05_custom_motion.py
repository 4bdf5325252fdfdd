"""
A perimeter motion of your own
==============================

Any object with ``displace(samples, t, dt, rng)``, ``max_speed`` and ``is_static`` moves a
perimeter's knot samples. Here a fire front drifts with a rotating wind, and the script
checks that the robots keep tracking it.

Run it with ``python examples/05_custom_motion.py [OUT_DIR]``.
"""

from __future__ import annotations

import math

import numpy as np
from _common import check, out_dir, save

import perimctl as pc


class RotatingWind:
    """Every sample moves at ``speed`` in a direction turning at ``omega`` rad/s."""

    is_static = False

    def __init__(self, speed=0.05, omega=0.1):
        self.max_speed, self.omega = speed, omega

    def displace(self, samples, t, dt, rng):
        heading = self.omega * t
        step = self.max_speed * dt * np.array([math.cos(heading), math.sin(heading)])
        return np.broadcast_to(step, samples.shape).copy()


out = out_dir()
fire = pc.Perimeter(pc.rough_circle(n=60, radius=3.0, seed=3), name="fire", degree=5)
hazards = pc.PerimeterSet([fire], motions={"fire": RotatingWind()},
                          merge_distance=0.5, split_delta=0.5, fov_area=math.pi, seed=2)
world = pc.World(hazards, pc.Team([[6.0, 0.0, np.pi], [-6.0, 0.0, 0.0]]))
res = world.run(duration=40.0)
save(res.plot().figure, out / "05_rotating_wind.png")
centre0 = res.snapshots[0].samples["fire"].mean(axis=0)
centre1 = res.snapshots[-1].samples["fire"].mean(axis=0)
moved = float(np.hypot(*(centre1 - centre0)))
pe = np.hypot(res.errors[-100:, :, 0], res.errors[-100:, :, 1])
check(moved > 0.5 and float(pe.max()) < 0.2,
      f"the front drifted {moved:.2f} m and both robots follow it (worst error "
      f"{pe.max() * 100:.1f} cm)")
