"""
A tracking controller of your own
=================================

Any object with ``command(poses, references, dt)`` is a tracking controller. The law below
is a plain proportional controller on the robot-frame error (no feed-forward scheduling):
it tracks, but with a larger error than the thesis's tangent-linearisation controller, which
the script measures side by side.

Run it with ``python examples/03_custom_controller.py [OUT_DIR]``.
"""

from __future__ import annotations

import numpy as np
from _common import check, out_dir

import perimctl as pc


class Proportional:
    """v = v_d + k_x e_x,  w = w_d + k_y e_y + k_th e_theta (fixed gains)."""

    def __init__(self, k_x=0.8, k_y=1.5, k_th=1.5):
        self.k = (k_x, k_y, k_th)

    def command(self, poses, references, dt):
        e = pc.tracking_error(poses, references[:, :3])  # Eq. 3.10
        k_x, k_y, k_th = self.k
        v = references[:, 3] + k_x * e[:, 0]
        w = references[:, 4] + k_y * e[:, 1] + k_th * e[:, 2]
        return np.column_stack([v, w])


out = out_dir()
base = pc.World.from_scenario(pc.load_scenario("exp1_expanding"))


def steady_rms(world):
    res = world.run(duration=40.0)
    late = res.time > 20.0
    tracking = res.phase[late] == int(pc.NavigationPhase.TRACKING)
    pe = np.hypot(res.errors[late, :, 0], res.errors[late, :, 1])[tracking]
    return float(np.sqrt(np.mean(pe**2)))


mine = pc.World(base.perimeters, base.team, controller=Proportional(),
                allocation=base.allocation, tracker=base.tracker, dt=base.dt)
thesis_rms, mine_rms = steady_rms(base), steady_rms(mine)
print(f"steady tracking error RMS: thesis {thesis_rms * 100:.2f} cm, proportional "
      f"{mine_rms * 100:.2f} cm")
check(mine_rms < 0.2, "the user's controller tracks the expanding perimeter")
