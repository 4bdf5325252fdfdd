"""
An allocation policy of your own
================================

Any object with ``allocate`` and ``reallocate`` is an allocation policy. "Nearest perimeter
first" against the thesis's coverage efficiency (Eq. 3.4-3.7), which prefers the long
perimeter even when another is closer.

Run it with ``python examples/06_custom_allocation.py [OUT_DIR]``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from _common import check, out_dir

import perimctl as pc


class NearestFirst:
    """Every robot covers the perimeter closest to it (no exit-point swaps)."""

    def allocate(self, positions, perimeters, *, robot_ids, v_max):
        thesis = pc.allocate_robots(positions, list(perimeters), v_max=v_max,
                                    robot_ids=robot_ids)
        d = np.column_stack([p.closest_point(positions).distance for p in perimeters])
        nearest = tuple(perimeters[j].name for j in d.argmin(axis=1))
        return dataclasses.replace(thesis, assignment=nearest)

    def reallocate(self, previous, positions, perimeters, events, *, v_max):
        # at merges and splits, fall back on the thesis's rule (Sec. 3.2.4)
        return pc.reallocate(previous, positions, list(perimeters), events, v_max=v_max)


out = out_dir()
long_ = pc.Perimeter(pc.circle(n=60, radius=3.0, center=(-6.0, 0.0)), name="long", degree=5)
short = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0, 0.0)), name="short", degree=5)
hazards = pc.PerimeterSet([long_, short], merge_distance=0.5, split_delta=0.5,
                          fov_area=math.pi)
team = pc.Team([[-1.0, 0.0, 0.0], [0.5, 2.0, 0.0], [1.0, -2.0, 0.0]])
for name, policy in (("thesis", None), ("nearest", NearestFirst())):
    res = pc.World(hazards, team, allocation=policy).run(duration=1.0)
    print(f"{name:8s}", [res.assigned_id(0, r) for r in range(3)])
check([res.assigned_id(0, r) for r in range(3)] == ["long", "short", "short"],
      "the user's policy decides who goes where")
