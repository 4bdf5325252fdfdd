"""Random scenes for studies: a layout drawn from each run's seed.

A study's ``scenarios`` entry ``"random:RxP"`` (``R`` robots, ``P`` perimeters, e.g.
``"random:6x4"``) is a scene drawn anew for every seed: ``P`` rough circles and ellipses of
random size and orientation at random, well-separated places in a square field, each
drifting by a smoothed bounded random walk, and ``R`` robots at random poses outside every
region. The same seed gives the same scene; the scene is then validated as any scenario
file.

Examples
--------
>>> from perimctl.study.scenes import random_scene
>>> doc = random_scene(4, 3, seed=5)
>>> len(doc["robots"]), len(doc["perimeters"]), doc["simulation"]["seed"]
(4, 3, 5)
>>> random_scene(4, 3, seed=5) == doc, random_scene(4, 3, seed=6) == doc
(True, False)
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

__all__ = ["parse_random", "random_scene"]

_RANDOM = re.compile(r"^random:(\d+)x(\d+)$")


def parse_random(ref: str) -> tuple[int, int] | None:
    """``(robots, perimeters)`` of a ``"random:RxP"`` reference, else None."""
    m = _RANDOM.match(ref)
    if m is None:
        return None
    return int(m.group(1)), int(m.group(2))


def random_scene(n_robots: int, n_perimeters: int, *, seed: int) -> dict[str, Any]:
    """A scenario document (the dict a TOML file parses to) drawn from ``seed``.

    The field is square, sized so that the regions cover about a tenth of it; regions keep
    at least 3 m between their bounding circles (no merge at the start), robots at least
    1 m from every region and 1 m from each other.
    """
    rng = np.random.default_rng(seed)
    radii = rng.uniform(1.2, 3.0, n_perimeters)
    side = math.sqrt(10.0 * math.pi * float(np.sum(radii**2)))
    centres: list[np.ndarray] = []
    perimeters: list[dict[str, Any]] = []
    for j, r in enumerate(radii):
        for _ in range(1000):
            c = rng.uniform(-side / 2, side / 2, 2)
            if all(np.hypot(*(c - d)) > r + radii[k] + 3.0 for k, d in enumerate(centres)):
                break
        else:  # pragma: no cover - the field is ten times the regions' area
            raise RuntimeError("no room for the regions")
        centres.append(c)
        centre = [round(float(c[0]), 3), round(float(c[1]), 3)]
        if rng.uniform() < 0.5:
            shape = {"kind": "rough_circle", "radius": round(float(r), 3), "roughness": 0.1,
                     "modes": 4, "n": 60, "center": centre, "seed": int(rng.integers(1000))}
        else:
            shape = {"kind": "ellipse", "a": round(float(r), 3),
                     "b": round(float(r * rng.uniform(0.5, 0.9)), 3), "n": 60,
                     "center": centre}  # fmt: skip
        perimeters.append({"name": f"P{j}", "shape": shape,
                           "motion": {"kind": "random_walk", "speed": 0.03, "smooth": 3.0}})
    robots: list[dict[str, Any]] = []
    poses: list[np.ndarray] = []
    while len(robots) < n_robots:
        p = rng.uniform(-side / 2 - 3.0, side / 2 + 3.0, 2)
        clear = all(np.hypot(*(p - c)) > radii[k] + 1.0 for k, c in enumerate(centres))
        if clear and all(np.hypot(*(p - q)) > 1.0 for q in poses):
            poses.append(p)
            theta = round(float(rng.uniform(-math.pi, math.pi)), 4)
            robots.append({"name": f"r{len(robots)}",
                           "pose": [round(float(p[0]), 3), round(float(p[1]), 3), theta]})
    return {
        "format": "perimctl-scenario/1",
        "simulation": {"duration": 60.0, "dt": 0.05, "seed": int(seed)},
        "robots": robots,
        "perimeters": perimeters,
    }
