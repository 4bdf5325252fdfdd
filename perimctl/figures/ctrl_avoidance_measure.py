"""One run of the collision study (:mod:`perimctl.figures.ctrl_avoidance`): a crossing
scene (:mod:`perimctl.figures.ctrl_avoidance_scene`) driven with one avoidance variant,
and what the run measures (:func:`run_scene`, one row of the study's table).

**Measures** (per run):

* ``collisions`` -- :func:`count_collisions`: the number of *pair entries* into contact,
  i.e. of (pair, row) with the body distance ``d_ij < 2 r`` at row ``k`` and ``d_ij >= 2 r``
  at row ``k - 1`` (a pair in contact at the first row counts once); rows are the logged
  poses every ``dt``. ``contact_s`` is the time the pairs spend in contact (pair-seconds).
  A pair's relative position moves at most ``2 v_max dt`` = 5 cm between two rows, so
  a contact deeper than about 1 mm (a closest approach below ``2 r - 0.025^2 / (4 r)``)
  shows at some row; only grazing contacts can fall between rows.
* ``min_distance`` -- the smallest body distance of any pair at any row.
* ``infeasible`` and ``fallback`` -- fractions of filter steps that were infeasible (a row
  relaxed, or a failed solve) or fell back (:class:`perimctl.CBFStats`); NaN for the other
  variants.
* ``demand_w`` and ``demand_v`` -- what the report measures as the controller's demand
  before saturation (:func:`perimctl.figures.claims.tracking_demand`, recomputed from the
  logged tracking errors and feed-forward), on the rows of *settled* tracking as the
  report's actuator claim (a robot tracking for more than 5 s without a break): the
  fraction of those robot-steps whose demanded ``|w|`` exceeds ``w_max`` = pi/8 rad/s
  (``|v|`` beyond ``v_max`` = 0.5 m/s); NaN if no robot settled. Collision avoidance acts
  on the applied commands, not on the demand: what it changes shows as tracking errors,
  hence as demand.
* ``arrived`` -- the fraction of (robot, period) whose robot reached its target perimeter
  (entered tracking) within the period; ``arrival_s`` the median time it took;
  ``tracking`` the fraction of robot-steps spent tracking; ``mean_speed`` the mean ``|v|``
  (m/s). These show a run that is safe because it is frozen.

Examples
--------
Two robots driving through each other count one collision:

>>> import numpy as np
>>> from perimctl.figures.ctrl_avoidance_measure import count_collisions
>>> x = np.linspace(-1.0, 1.0, 5)
>>> traj = np.stack([np.column_stack((x, 0 * x)), np.column_stack((-x, 0 * x))], 1)
>>> count_collisions(traj, 0.4).collisions
1
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from .ctrl_avoidance_scene import DT, PERIOD, CrossingScene, _positive_number

__all__ = ["VARIANTS", "CollisionCount", "count_collisions", "run_scene"]

#: The avoidance variants, in table order.
VARIANTS: tuple[str, ...] = ("none", "field", "field+safety", "cbf")

_CENTRE_DISC = 2.0  # radius (m) of the disc whose crowd peak_centre_density counts


@dataclass(frozen=True)
class CollisionCount:
    """What :func:`count_collisions` found.

    Attributes
    ----------
    collisions : int
        Pair entries into contact (``d_ij < threshold`` at a row, not at the row before; a
        pair in contact at the first row counts once).
    contact_steps : int
        (pair, row) in contact.
    min_distance : float
        Smallest distance of any pair at any row (``inf`` with fewer than two robots).
    """

    collisions: int
    contact_steps: int
    min_distance: float


def count_collisions(positions: ArrayLike, threshold: float) -> CollisionCount:
    """Count pair entries into contact along a trajectory array.

    Parameters
    ----------
    positions : array_like, shape (T, R, 2) or (T, R, 3)
        Robot positions (the first two columns are used) at ``T`` instants.
    threshold : float
        Contact distance (m, > 0), e.g. two body radii: a pair is in contact at an instant
        when its distance is strictly below it.

    Returns
    -------
    CollisionCount

    Raises
    ------
    InputError
        On a bad shape, non-finite positions or a threshold that is not a number > 0.

    Examples
    --------
    Two robots driving through each other along the x axis, 0.1 m apart sideways:

    >>> import numpy as np
    >>> from perimctl.figures.ctrl_avoidance import count_collisions
    >>> x = np.linspace(-2.0, 2.0, 81)
    >>> traj = np.stack([np.column_stack((x, 0 * x)), np.column_stack((-x, 0 * x + 0.1))], 1)
    >>> c = count_collisions(traj, 0.4)
    >>> c.collisions, c.contact_steps, round(c.min_distance, 3)
    (1, 7, 0.1)
    """
    p = np.asarray(positions, dtype=float)
    if p.ndim != 3 or p.shape[2] not in (2, 3):
        raise InputError("positions", f"must have shape (T, R, 2) or (T, R, 3), got {p.shape}")
    if not np.isfinite(p[..., :2]).all():
        raise InputError("positions", "contain NaN or infinite values")
    thr = _positive_number("threshold", threshold)
    n_t, n_r = p.shape[0], p.shape[1]
    if n_r < 2 or n_t == 0:
        return CollisionCount(0, 0, math.inf)
    ii, jj = np.triu_indices(n_r, 1)
    chunk = max(1, 2_000_000 // len(ii))
    prev = np.zeros(len(ii), dtype=bool)
    entries = contact = 0
    d_min = math.inf
    for s in range(0, n_t, chunk):
        xy = p[s : s + chunk, :, :2]
        d = np.hypot(xy[:, ii, 0] - xy[:, jj, 0], xy[:, ii, 1] - xy[:, jj, 1])
        on = d < thr
        before = np.vstack((prev[None, :], on[:-1]))
        entries += int(np.count_nonzero(on & ~before))
        contact += int(np.count_nonzero(on))
        d_min = min(d_min, float(d.min()))
        prev = on[-1]
    return CollisionCount(entries, contact, d_min)


def _avoidance(variant: str) -> Any:
    from ..navigation.avoidance import AvoidanceConfig
    from ..navigation.cbf import CBFConfig

    if variant == "none":
        return None
    if variant == "field":
        return AvoidanceConfig(safety=False)
    if variant == "field+safety":
        return AvoidanceConfig()
    if variant == "cbf":
        return CBFConfig()
    raise InputError("variant", f"must be one of {', '.join(map(repr, VARIANTS))}, got {variant!r}")


def run_scene(
    variant: str, scene: CrossingScene, *, duration: float, period: float = PERIOD
) -> dict[str, Any]:
    """Run one scene with one avoidance variant; the row of the study's table.

    Parameters
    ----------
    variant : str
        One of :data:`VARIANTS`.
    scene : CrossingScene
    duration : float
        Simulated time (s, at least one step).
    period : float
        Seconds between two reassignments of the team (a whole number of steps).

    Returns
    -------
    dict
        The measures of the module notes, with ``variant, robots, seed, density,
        duration_s`` and ``wall_s`` (the run's wall time, not part of the table).

    Raises
    ------
    InputError
        On an unknown variant or a bad duration or period.
    """
    from ..allocation.policy import GreedyAllocation
    from ..navigation.cbf import CBFSafetyFilter
    from ..sim.world import World
    from .claims_base import _settled, tracking_demand

    avoidance = _avoidance(variant)
    if not isinstance(scene, CrossingScene):
        raise InputError("scene", "must be a CrossingScene (crossing_scene())")
    duration = _positive_number("duration", duration)
    period = _positive_number("period", period)
    steps = round(duration / DT)
    every = round(period / DT)
    if steps < 1 or abs(steps * DT - duration) > 1e-9 * max(1.0, duration):
        raise InputError("duration", f"{duration:g} s must be a whole number (>= 1) of steps")
    if every < 1 or abs(every * DT - period) > 1e-9 * max(1.0, period):
        raise InputError("period", f"{period:g} s must be a whole number (>= 1) of steps")
    t0 = time.perf_counter()
    world = World(
        scene.perimeter_set(), scene.team(), avoidance=avoidance, dt=DT, duration=duration,
        allocation=GreedyAllocation(exit_swaps=False), idleness=None,
        name=f"crossing{scene.n_robots}",
    )  # fmt: skip
    n_periods = -(-steps // every)
    targets = scene.targets(n_periods)
    world.reset()
    for k in range(steps):
        if k % every == 0:
            world.assign_many({i: f"P{int(t)}" for i, t in enumerate(targets[k // every])})
        world.step()
    res = world.result()
    wall = time.perf_counter() - t0

    two_r = 2.0 * res.robot_radius
    col = count_collisions(res.poses, two_r)
    tracking = res.phase == res.phase_code("tracking")
    # arrival: the robot entered tracking within each period (rows of the period's steps)
    arrived, times = [], []
    for p in range(n_periods):
        rows = tracking[p * every : min((p + 1) * every, steps)]
        hit = rows.any(axis=0)
        arrived.append(hit)
        times.extend((np.argmax(rows[:, hit], axis=0) * DT).tolist())
    # the report's measure: settled tracking (more than 5 s since the robot entered)
    full = tracking_demand(res)
    dem = full[_settled(res, tracking, 5.0) & np.isfinite(full).all(axis=2)]
    demand_w = demand_v = math.nan
    if dem.size:
        demand_w = float(np.mean(np.abs(dem[:, 1]) > res.w_max * (1 + 1e-9)))
        demand_v = float(np.mean(np.abs(dem[:, 0]) > res.v_max * (1 + 1e-9)))
    near = np.hypot(res.poses[..., 0], res.poses[..., 1]) < _CENTRE_DISC
    infeasible = fallback = math.nan
    av = world.avoidance
    if isinstance(av, CBFSafetyFilter):
        st = av.stats
        infeasible = st.infeasible / max(1, st.steps)
        fallback = st.fallbacks / max(1, st.steps)
    return {
        "variant": variant,
        "robots": scene.n_robots,
        "seed": scene.seed,
        "density": scene.density,
        "duration_s": steps * DT,
        "collisions": col.collisions,
        "contact_s": col.contact_steps * DT,
        "min_distance": col.min_distance,
        "infeasible": infeasible,
        "fallback": fallback,
        "demand_w": demand_w,
        "demand_v": demand_v,
        "arrived": float(np.mean(arrived)),
        "arrival_s": float(np.median(times)) if times else math.nan,
        "tracking": float(tracking[:-1].mean()),
        "mean_speed": float(np.abs(res.commands[:-1, :, 0]).mean()),
        "peak_centre_density": float(near.sum(axis=1).max()) / (math.pi * _CENTRE_DISC**2),
        "wall_s": wall,
    }
