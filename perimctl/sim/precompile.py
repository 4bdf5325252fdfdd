"""Compile and cache every kernel ahead of the first simulation (``perimctl warmup``).

numba compiles a kernel the first time it is called with a new combination of argument
types and caches the machine code on disk (:mod:`perimctl._kernels`). Without a warm-up the
user's first simulation pays for every compile it meets (most of a minute); after one, every
later process loads the cached code. :func:`warmup` runs each built-in scenario for a few
simulated seconds (which reaches the simulator's kernels with the types a simulation passes
them), then the public array functions that call kernels outside the simulator (gain
schedule, tracking error and control law, reference advance and governor, arclength,
closest point near a guess), and reports which entry kernels are still uncompiled.

``make venv`` (so ``make test`` and ``make figures``) runs it after installing.

Examples
--------
>>> import perimctl as pc
>>> report = pc.warmup(scenarios=["single_circle"], duration=0.5, api=False)
>>> report.scenarios
('single_circle',)
>>> "team.team_step" in report.compiled
True
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["WarmupReport", "warmup"]


@dataclass(frozen=True)
class WarmupReport:
    """What :func:`warmup` compiled (or loaded from the cache).

    Attributes
    ----------
    scenarios : tuple of str
        The built-in scenarios simulated.
    duration : float
        Simulated seconds of each (at most the scenario's own duration), s.
    compiled : tuple of str
        Entry kernels (``"module.name"`` in :mod:`perimctl._kernels`) compiled or loaded.
    uncompiled : tuple of str
        Entry kernels still uncompiled (empty after a full warm-up).
    seconds : float
        Wall time of the warm-up, s.
    """

    scenarios: tuple[str, ...]
    duration: float
    compiled: tuple[str, ...]
    uncompiled: tuple[str, ...]
    seconds: float

    def __str__(self) -> str:
        n = len(self.compiled) + len(self.uncompiled)
        text = (
            f"{len(self.compiled)} of {n} kernels compiled or loaded from the cache "
            f"({len(self.scenarios)} scenarios, {self.seconds:.1f} s)"
        )
        if self.uncompiled:
            text += "; not reached: " + ", ".join(self.uncompiled)
        return text


def _exercise_api() -> None:
    """Call the public array functions that run kernels outside the simulator loop."""
    from ..allocation import VisitedSamples, decide_swap, exit_points
    from ..control import GainSchedule, control_law, tracking_error
    from ..navigation.reference import advance_reference_params, governed_speed
    from ..perimeter import Perimeter, circle

    per = Perimeter(circle(n=40, radius=2.0), degree=5)
    u = np.linspace(0.0, 1.0, 8, endpoint=False)
    per.arclength(u)
    q = per.evaluate(u) * 1.05
    per.closest_point(q, near=u)
    advance_reference_params(per, u, speed=np.full(u.size, 0.4), dt=0.05)
    governed_speed(0.4, np.linspace(-0.5, 0.5, u.size), free=0.2, stop=1.0)
    vd, wd = np.full(u.size, 0.4), np.full(u.size, 0.1)
    gains = GainSchedule()(vd, wd)
    poses = np.column_stack([q, np.zeros(u.size)])
    refs = np.column_stack([per.evaluate(u), np.full(u.size, 0.1)])
    err = tracking_error(poses, refs)
    control_law(err, vd, wd, gains)
    # an exit point shared by two pairs: the swap ranks its candidates by a length bound
    own = Perimeter(circle(n=8, radius=1.0), degree=3, name="L")
    right = Perimeter(circle(n=24, center=(2.8, -0.9)), name="R")
    up = Perimeter(circle(n=24, center=(2.8, 0.9)), name="U")
    table = exit_points([own, right, up])
    visited = VisitedSamples.start("L", 8, index=7).advance(0)
    decide_swap(
        visited, own.samples[0], {"L": own, "R": right, "U": up}, table,
        {"L": 3, "R": 1, "U": 1}, v_max=0.5,
    )  # fmt: skip
    # a step of a world whose only own part is its planner, with nobody in transit: the
    # kernel's remainder of a step after the navigation (team_finish)
    from ..navigation import HazardAwareTransit
    from ..perimeter import PerimeterSet
    from .team import Team
    from .world import World

    ring = Perimeter(circle(n=40, radius=2.0), name="ring", degree=3)
    on_curve = np.array([[2.0, 0.0, np.pi / 2]])
    World(
        PerimeterSet([ring], merge_distance=0.5, split_delta=0.5, fov_area=1.0),
        Team(on_curve), transit=HazardAwareTransit(), idleness=None,
    ).run(duration=0.2)  # fmt: skip
    # the observations of the learning environments (their kernels need no rl extra)
    from ..envs.observation import ObservationConfig, PerimeterGeometry, observe

    pers = {p.name: p for p in (own, right, up)}
    observe(
        ObservationConfig(perimeters=2, sectors=4), PerimeterGeometry(64), poses=poses[:3],
        phase=np.array([0, 1, 2], dtype=np.int8), errors=np.zeros((3, 3)), params=u[:3],
        assignment=["L", None, "R"], perimeters=pers, idleness={n: np.zeros(64) for n in pers},
    )  # fmt: skip


def warmup(
    *,
    scenarios: Sequence[str] | None = None,
    duration: float = 3.0,
    api: bool = True,
    progress: Callable[[str], None] | None = None,
) -> WarmupReport:
    """Compile (or load from the on-disk cache) every kernel a simulation uses.

    Parameters
    ----------
    scenarios : sequence of str, optional
        Built-in scenarios to simulate (default: all of :func:`perimctl.list_scenarios`).
    duration : float, default 3.0
        Simulated seconds of each scenario (at most its own duration), s; long enough for
        every kernel of a step (refits, avoidance, allocation, exit points) to run.
    api : bool, default True
        Also call the public array functions that run kernels outside the simulator.
    progress : callable(str), optional
        Called with each scenario's name before it runs (``"api"`` for the last part).

    Returns
    -------
    WarmupReport
    """
    if not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
        raise InputError("duration", f"must be a finite number > 0, got {duration!r}")
    from .._kernels._inventory import compiled, entry_kernels
    from .scenario import list_scenarios, load_scenario
    from .world import World

    names = tuple(list_scenarios()) if scenarios is None else tuple(scenarios)
    start = time.perf_counter()
    for name in names:
        if progress is not None:
            progress(name)
        sc = load_scenario(name)
        World.from_scenario(sc).run(duration=min(float(duration), sc.simulation.duration))
    if api:
        if progress is not None:
            progress("api")
        _exercise_api()
    entries = entry_kernels()
    return WarmupReport(
        scenarios=names,
        duration=float(duration),
        compiled=tuple(k for k, d in entries.items() if compiled(d)),
        uncompiled=tuple(k for k, d in entries.items() if not compiled(d)),
        seconds=time.perf_counter() - start,
    )
