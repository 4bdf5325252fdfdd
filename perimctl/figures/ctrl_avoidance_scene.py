"""The crossing scene of the collision study (:mod:`perimctl.figures.ctrl_avoidance`).

**Crossing scene** (:func:`crossing_scene`). Four static circles (radius 1.5 m, 60 samples,
degree 5) centred on the corners of a square, 5 m from the scene centre (centres at
``(+-3.54, +-3.54)`` m). Robot ``i`` starts at perimeter ``i mod 4`` (its *home*), on a ring
of radius 1.8 +- 0.1 m around it, the robots of one home equally spaced in angle after a
random rotation and with +-0.15 rad jitter, headings uniform at random; start poses are
drawn again until every pair of bodies is at least :data:`START_SEPARATION` apart. At
``t = 0`` and then every ``period`` s (default 60 s) every robot is sent
(:meth:`perimctl.World.assign_many`) to the perimeter *diagonally opposite* the one it was
sent to last (first: opposite its home), so that every transit crosses the scene centre
together with the transits of a quarter of the team coming the other way and a half
crossing it at right angles, and a quarter of the team (2 robots of 8 at 8 robots, 8 at 32)
converge on the same target perimeter. The straight-line transit, the tracking controller
and the allocation's exit-point swaps (switched off: the reassignments alone decide) are the
defaults otherwise; ``dt`` = 0.05 s. Density is robots per m^2 of the *scene box*, the
bounding square of the start rings (:attr:`CrossingScene.area`, 118.2 m^2); the crowd at
the centre is far denser than that (column ``peak_centre_density``: the largest number of
robots within 2 m of the centre, per m^2). The seed varies the start poses only.

This module builds the scene (:func:`crossing_scene`) and holds the number checks the
study's modules share; :mod:`perimctl.figures.ctrl_avoidance_measure` runs it with one avoidance
variant and measures the run.

Examples
--------
>>> from perimctl.figures.ctrl_avoidance_scene import crossing_scene
>>> scene = crossing_scene(8, seed=0)
>>> scene.home.tolist(), round(scene.density, 4)
([0, 1, 2, 3, 0, 1, 2, 3], 0.0677)
>>> scene.targets(2)[:, :4].tolist()  # diagonally opposite, then back home
[[2, 3, 0, 1], [0, 1, 2, 3]]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

if TYPE_CHECKING:
    from ..perimeter import PerimeterSet
    from ..sim.team import Team

__all__ = ["START_SEPARATION", "CrossingScene", "crossing_scene"]

#: Smallest body distance (m) between two robots at the start (beyond the CBF's safe set).
START_SEPARATION = 0.85

DT = 0.05
PERIOD = 60.0  #: s between two reassignments of the whole team

_RING = 5.0  # distance (m) of the perimeter centres from the scene centre
_RADIUS = 1.5  # perimeter radius (m)
_START = 1.8  # start ring radius around the home perimeter (m)
_START_JITTER = 0.1  # +- m on the start ring's radius
_ANGLE_JITTER = 0.15  # +- rad on the start angles


@dataclass(frozen=True, eq=False)
class CrossingScene:
    """One crossing scene (see the module notes).

    Attributes
    ----------
    n_robots, seed : int
    centres : ndarray, shape (4, 2)
        Perimeter centres (m); perimeter ``k`` is named ``f"P{k}"``.
    radius : float
        Perimeter radius (m).
    poses : ndarray, shape (R, 3)
        Start poses.
    home : ndarray of int, shape (R,)
        The perimeter each robot starts at.
    box : tuple of 4 floats
        ``(x_min, x_max, y_min, y_max)`` of the scene box (m).
    """

    n_robots: int
    seed: int
    centres: NDArray[np.float64] = field(repr=False)
    radius: float
    poses: NDArray[np.float64] = field(repr=False)
    home: NDArray[np.int64] = field(repr=False)
    box: tuple[float, float, float, float]

    @property
    def area(self) -> float:
        """Area of the scene box (m^2)."""
        x0, x1, y0, y1 = self.box
        return (x1 - x0) * (y1 - y0)

    @property
    def density(self) -> float:
        """Robots per m^2 of the scene box."""
        return self.n_robots / self.area

    def perimeter_set(self) -> PerimeterSet:
        """The four static circles."""
        from ..perimeter import Perimeter, PerimeterSet
        from ..perimeter.shapes import circle

        pers = [
            Perimeter(circle(n=60, radius=self.radius, center=c), name=f"P{k}", degree=5)
            for k, c in enumerate(self.centres)
        ]
        return PerimeterSet(pers, merge_distance=0.5, split_delta=0.5, fov_area=math.pi)

    def team(self) -> Team:
        """The team at its start poses (default unicycles, radius 0.2 m)."""
        from ..sim.team import Team

        return Team(self.poses)

    def targets(self, n_periods: int) -> NDArray[np.int64]:
        """Perimeter index of every robot in each period, shape (n_periods, R)."""
        k = np.arange(n_periods)[:, None]
        return ((self.home[None, :] + 2 * (k + 1)) % 4).astype(np.int64)


def crossing_scene(n_robots: int, seed: int = 0) -> CrossingScene:
    """The crossing scene of ``n_robots`` robots, start poses drawn with ``seed``.

    Parameters
    ----------
    n_robots : int
        Team size, 2 to 32 (the start rings hold at most 8 robots per perimeter at the
        start separation).
    seed : int
        Seed of the start poses (>= 0).

    Returns
    -------
    CrossingScene

    Raises
    ------
    InputError
        On a team size or seed out of range.

    Examples
    --------
    >>> from perimctl.figures.ctrl_avoidance import crossing_scene
    >>> s = crossing_scene(32, seed=3)
    >>> s.poses.shape, round(s.area, 1), round(s.density, 3)
    ((32, 3), 118.2, 0.271)
    >>> crossing_scene(40)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: n_robots: must be an integer in 2..32, got 40
    """
    n = _int_in("n_robots", n_robots, 2, 32)
    seed = _int_in("seed", seed, 0, 2**63 - 1)
    rng = np.random.default_rng(seed)
    ang = math.pi / 4 + np.arange(4) * math.pi / 2
    centres = _RING * np.column_stack((np.cos(ang), np.sin(ang)))
    home = (np.arange(n) % 4).astype(np.int64)
    half = _RING / math.sqrt(2.0) + _START + _START_JITTER
    box = (-half, half, -half, half)
    for _ in range(1000):
        poses = np.empty((n, 3))
        for k in range(4):
            idx = np.flatnonzero(home == k)
            m = len(idx)
            if m == 0:
                continue
            a = rng.uniform(0.0, 2 * math.pi) + 2 * math.pi * np.arange(m) / m
            a = a + rng.uniform(-_ANGLE_JITTER, _ANGLE_JITTER, m)
            r = _START + rng.uniform(-_START_JITTER, _START_JITTER, m)
            poses[idx, 0] = centres[k, 0] + r * np.cos(a)
            poses[idx, 1] = centres[k, 1] + r * np.sin(a)
        poses[:, 2] = rng.uniform(-math.pi, math.pi, n)
        ii, jj = np.triu_indices(n, 1)
        if np.hypot(*(poses[ii, :2] - poses[jj, :2]).T).min() >= START_SEPARATION:
            break
    else:  # pragma: no cover - (32 robots: a draw is accepted within a few tries)
        raise InputError("n_robots", f"no start poses {START_SEPARATION} m apart for {n} robots")
    return CrossingScene(
        n_robots=n, seed=seed, centres=centres, radius=_RADIUS, poses=poses, home=home, box=box
    )


# --------------------------------------------------------------------------- helpers ----


def _positive_number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise InputError(name, f"must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x <= 0.0:
        raise InputError(name, f"must be a finite number > 0, got {x}")
    return x


def _int_in(name: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not lo <= value <= hi:
        raise InputError(name, f"must be an integer in {lo}..{hi}, got {value!r}")
    return int(value)
