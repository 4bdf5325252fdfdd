"""
Run a built-in scenario
=======================

Load a built-in scenario file (``dynamic_demo``: four robots, three moving perimeters), build
its world with ``World.from_scenario``, simulate 30 s and plot the run. The script checks
that at least three robots are tracking their perimeter with a position error below 0.2 m.

Run it from the repository root with ``python examples/01_run_a_scenario.py [OUT_DIR]``.
"""

from __future__ import annotations

import numpy as np
from _common import check, out_dir, save

import perimctl as pc

out = out_dir()
world = pc.World.from_scenario(pc.load_scenario("dynamic_demo"))
res = world.run(duration=30.0)
summary = res.summary()
print(f"{res.n_robots} robots, {len(res.events)} events, {len(res.swaps)} swaps")
save(res.plot().figure, out / "01_dynamic_demo.png")
tracking = res.phase[-1] == int(pc.NavigationPhase.TRACKING)
pe = np.hypot(res.errors[-1, tracking, 0], res.errors[-1, tracking, 1])
check(tracking.sum() >= 3 and pe.max() < 0.2,
      f"{tracking.sum()} of 4 robots tracking after 30 s, worst error {pe.max():.3f} m")
