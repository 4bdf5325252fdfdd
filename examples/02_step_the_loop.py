"""
Step the loop from outside
==========================

Build a world from parts and drive it one step at a time, as a notebook or an external
simulator would: read the state, apply the commands elsewhere (here: the world's own
prediction plus a little slip), report the poses back with ``World.step(poses=...)``. The
script checks that both robots track their moving perimeter despite the slip.

Run it with ``python examples/02_step_the_loop.py [OUT_DIR]``.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from _common import check, out_dir, save

import perimctl as pc

out = out_dir()
rng = np.random.default_rng(7)  # the "external simulator": slips a little at every step

leak = pc.Perimeter(pc.ellipse(n=60, a=4.0, b=2.5), name="leak", degree=5)
hazards = pc.PerimeterSet(
    [leak], motions={"leak": pc.RadialMotion(rate=0.02)},
    merge_distance=0.5, split_delta=0.5, fov_area=math.pi, seed=1,
)
team = pc.Team([[7.0, 0.0, np.pi], [-7.0, 1.0, 0.0]], names=("red", "blue"))
world = pc.World(hazards, team, dt=0.05)

poses = world.state.poses
for _ in range(600):  # 30 s
    state = world.step(poses=poses)  # the commands of this step are state.commands
    # an external simulator applies them (here: the world's own prediction plus slip)
    poses = state.poses + rng.normal(scale=[0.002, 0.002, 0.001], size=state.poses.shape)

fig, ax = plt.subplots(figsize=(5, 5))
state.plot(ax=ax)
save(fig, out / "02_step_loop.png")
err = np.hypot(*world.result().errors[-100:, :, :2].transpose(2, 0, 1))
check(state.phase_names == ("tracking", "tracking") and np.nanmax(err) < 0.1,
      f"both robots tracking at t = {state.t:.0f} s despite the slip, "
      f"worst error over the last 5 s {np.nanmax(err):.3f} m")
