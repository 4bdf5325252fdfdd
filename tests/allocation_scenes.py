"""Perimeter scenes shared by the allocation tests (analytic circles and fitted splines)."""

from __future__ import annotations

import numpy as np

import perimctl as pc
from perimctl.allocation.testing import AnalyticCircle as C


def pieces():
    """Experiment 3 after the split: a smaller left piece, a larger right piece, 0.3 m apart."""
    return C("L", (-1.2, 0.0), 1.0, n_knots=24), C("R", (1.6, 0.0), 1.5, n_knots=36)


def random_circles(seed, n, *, grid=False):
    rng = np.random.default_rng(seed)
    pers = []
    for k in range(n):
        c = (10.0 * (k % 4), 10.0 * (k // 4)) if grid else tuple(rng.uniform(-20, 20, 2))
        pers.append(
            C(
                f"P{k}",
                c,
                float(rng.uniform(0.5, 3.0)),
                int(rng.integers(3, 40)),
                phase=float(rng.uniform(0, 1)),
            )
        )
    return pers


def spline_scene(seed, n):
    rng = np.random.default_rng(seed)
    pers = []
    for k in range(n):
        c = (7.0 * (k % 3) + rng.uniform(-1, 1), 7.0 * (k // 3) + rng.uniform(-1, 1))
        if k % 2:
            shape = pc.circle(n=int(rng.integers(16, 40)), radius=float(rng.uniform(1, 2.5)))
        else:
            shape = pc.ellipse(n=int(rng.integers(16, 40)), a=float(rng.uniform(1.5, 3)), b=1.0)
        pers.append(
            pc.Perimeter(shape + np.asarray(c), name=f"S{k}", degree=int(rng.integers(3, 9)))
        )
    return pers
