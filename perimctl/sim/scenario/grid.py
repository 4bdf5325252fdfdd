"""The scalable benchmark scene: a grid of dynamic perimeters and a team around it.

The team-size cases of ``analysis/bench_simulation.py`` are these scenes; they are
built as a parsed document and validated like a file.

Examples
--------
>>> import perimctl as pc
>>> sc = pc.grid_scenario(4, duration=1.0)
>>> [p.motion[0].kind for p in sc.perimeters]
['random_walk', 'noise', 'radial']
"""

from __future__ import annotations

import math
from typing import Any

from ...errors import InputError
from .files import scenario_from_dict
from .schema import Scenario

__all__ = ["grid_scenario"]


def grid_scenario(
    n_robots: int, *, duration: float, seed: int = 0, spacing: float = 10.0, dynamic: bool = True
) -> Scenario:
    """A scalable scene: ``n_robots`` robots and ``round(0.75 n_robots)`` dynamic perimeters.

    The perimeters sit on a square grid ``spacing`` m apart and cycle through the three
    dynamic kinds of the built-in ``dynamic_demo`` (a rough circle drifting by a smoothed
    bounded random walk, a circle under smoothed noise, an ellipse growing at 2 cm/s until
    t = 30 s; degree 20, 1000 calculated samples). Robot ``i`` starts 4 m below (or, on
    the second pass over the grid, above) perimeter ``i mod P``, heading towards it. All
    else is the scenario defaults (dt = 0.05 s). The team-size cases of
    ``analysis/bench_simulation.py`` are these scenes.

    Parameters
    ----------
    n_robots : int
        Team size (>= 1).
    duration : float
        Simulated time (s).
    seed : int
        Seed of the perimeters' random motion.
    spacing : float
        Grid spacing (m).
    dynamic : bool
        False: the same shapes, static (no motion, no refits).

    Returns
    -------
    Scenario

    Examples
    --------
    >>> import perimctl as pc
    >>> sc = pc.grid_scenario(16, duration=1.0)
    >>> len(sc.robots), len(sc.perimeters), sc.simulation.dt
    (16, 12, 0.05)
    """
    if int(n_robots) != n_robots or n_robots < 1:
        raise InputError("n_robots", f"must be an integer >= 1, got {n_robots!r}")
    n_robots = int(n_robots)
    n_per = max(1, round(0.75 * n_robots))
    cols = math.ceil(math.sqrt(n_per))
    perimeters: list[dict[str, Any]] = []
    centres: list[list[float]] = []
    for j in range(n_per):
        c = [spacing * (j % cols), spacing * (j // cols)]
        shape: dict[str, Any]
        motion: dict[str, Any]
        centres.append(c)
        kind = j % 3
        if kind == 0:
            shape = {"kind": "rough_circle", "radius": 2.5, "roughness": 0.1, "modes": 4,
                     "n": 60, "center": c, "seed": j}  # fmt: skip
            motion = {"kind": "random_walk", "speed": 0.03, "smooth": 3.0}
        elif kind == 1:
            shape = {"kind": "circle", "radius": 2.0, "n": 40, "center": c}
            motion = {"kind": "noise", "sigma": 0.01, "smooth": 4.0}
        else:
            shape = {"kind": "ellipse", "a": 2.5, "b": 1.5, "n": 48, "center": c}
            motion = {"kind": "radial", "rate": 0.02, "stop": 30.0}
        if not dynamic:
            motion = {"kind": "static"}
        perimeters.append({"name": f"P{j}", "shape": shape, "motion": motion})
    robots = []
    for i in range(n_robots):
        cx, cy = centres[i % n_per]
        side = -1.0 if (i // n_per) % 2 == 0 else 1.0
        robots.append({"name": f"r{i}", "pose": [cx, cy + side * 4.0, side * -math.pi / 2]})
    data = {
        "simulation": {"duration": duration, "seed": seed, "snapshot_interval": 10.0},
        "robots": robots,
        "perimeters": perimeters,
    }
    return scenario_from_dict(data, source=f"grid{n_robots}", name=f"grid{n_robots}")
