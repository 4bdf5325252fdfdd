"""What a run of a scenario will cost, estimated before anything is allocated.

:func:`estimate_run` reads the memory a run of a validated scenario needs from its
keys alone: the log the engine preallocates (one row per step for every robot: pose,
command, reference, error, assignment and phase, ``LOG_BYTES_PER_ROBOT_STEP`` bytes),
the perimeter snapshots (every ``snapshot_interval``: knot and calculated samples of
every perimeter, 16 bytes a point) and the perimeters themselves (their basis and
calculated samples); the result and its saved log copy the log once more, so the log
counts twice. :func:`check_run` refuses a scenario whose estimate exceeds the memory
this machine has available, with the numbers and the key to change, instead of
letting the run allocate until the system kills it.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.limits import estimate_run
>>> est = estimate_run(pc.load_scenario("exp3_split"))
>>> est.steps, est.robots, est.snapshots
(1800.0, 4, 19.0)
>>> est.total_bytes < 50e6
True
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import ScenarioError

if TYPE_CHECKING:
    from .schema import Scenario

__all__ = [
    "LOG_BYTES_PER_ROBOT_STEP",
    "RunEstimate",
    "available_memory",
    "check_run",
    "estimate_run",
]

#: Bytes the engine's log holds per robot and step: pose 3 + command 2 + reference 5 +
#: error 3 float64, assignment int16, phase int8.
LOG_BYTES_PER_ROBOT_STEP = 8 * (3 + 2 + 5 + 3) + 2 + 1
#: Bytes per step not per robot: the time (float64) and the perimeter count (int16).
_LOG_BYTES_PER_STEP = 8 + 2
#: A refusal leaves this share of the available memory to everything else.
_SHARE = 0.8


@dataclass(frozen=True)
class RunEstimate:
    """The size of a run, from its scenario (see :func:`estimate_run`).

    Attributes
    ----------
    steps, robots, perimeters : float
        Simulation steps (``duration / dt``, a float: it may be astronomically large),
        robots and initial perimeters.
    samples, calculated : int
        Knot samples and calculated samples of all initial perimeters.
    snapshots : float
        Perimeter snapshots stored on schedule (``duration / max(snapshot_interval, dt)
        + 1``; events add one each).
    log_bytes, snapshot_bytes, perimeter_bytes : float
        Memory of the log (counted twice: engine and result), of the snapshots and of the
        perimeters' fits.
    """

    steps: float
    robots: int
    perimeters: int
    samples: int
    calculated: int
    snapshots: float
    log_bytes: float
    snapshot_bytes: float
    perimeter_bytes: float

    @property
    def total_bytes(self) -> float:
        """All of it."""
        return self.log_bytes + self.snapshot_bytes + self.perimeter_bytes


def estimate_run(sc: Scenario) -> RunEstimate:
    """The :class:`RunEstimate` of a run of ``sc`` (nothing is fitted or allocated).

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.sim.scenario.limits import estimate_run
    >>> sc = pc.load_scenario("single_circle")
    >>> e = estimate_run(sc)
    >>> e.steps, e.samples, e.calculated
    (1200.0, 40, 1000)
    """
    sim = sc.simulation
    steps = max(1.0, sim.duration / sim.dt)
    robots = len(sc.robots)
    samples = sum(len(p.samples) for p in sc.perimeters)
    calc = sc.perimeter.n_calculated * len(sc.perimeters)
    snaps = sim.duration / max(sim.snapshot_interval, sim.dt) + 1.0  # at most one a step
    log = 2.0 * (steps + 1.0) * (robots * LOG_BYTES_PER_ROBOT_STEP + _LOG_BYTES_PER_STEP)
    snap = snaps * 16.0 * (samples + calc)
    # a fit holds the calculated points, their basis rows (degree + 1 each) and the samples
    per = 8.0 * (calc * (sc.perimeter.degree + 1 + 4) + 4 * samples)
    return RunEstimate(
        steps=steps,
        robots=robots,
        perimeters=len(sc.perimeters),
        samples=samples,
        calculated=calc,
        snapshots=snaps,
        log_bytes=log,
        snapshot_bytes=snap,
        perimeter_bytes=per,
    )


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation on this machine (None: unknown).

    ``MemAvailable`` of ``/proc/meminfo`` where there is one (Linux), else the physical
    memory (``os.sysconf``).
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} B"


def check_run(sc: Scenario, *, available: int | None = -1) -> RunEstimate:
    """Refuse a scenario whose run needs more memory than ``available`` (bytes).

    Parameters
    ----------
    sc : Scenario
    available : int or None
        Bytes that may be used; ``-1`` (default): :func:`available_memory` of this
        machine; None: no limit. The run may take 80 % of it.

    Returns
    -------
    RunEstimate

    Raises
    ------
    ScenarioError
        Naming the key that drives the cost (``simulation.duration`` for the log,
        ``simulation.snapshot_interval`` for the snapshots, ``perimeter.n_calculated``
        for the fits), the estimate with its factors, and the memory available.

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.sim.scenario.limits import check_run
    >>> sc = pc.load_scenario("single_circle").with_overrides(duration=1e5)
    >>> try:
    ...     check_run(sc, available=10**8)
    ... except pc.ScenarioError as err:
    ...     print(err)  # doctest: +NORMALIZE_WHITESPACE
    single_circle.toml: simulation.duration: a run needs about 635 MB of memory
    (log: 2e+06 steps x 1 robots x 107 B, twice), more than the 80 MB (80 % of 100 MB)
    available; shorten simulation.duration or use a longer simulation.dt
    """
    est = estimate_run(sc)
    limit = available_memory() if available == -1 else available
    if limit is None or est.total_bytes <= _SHARE * limit:
        return est
    parts = {
        "simulation.duration": (
            est.log_bytes,
            f"log: {est.steps:.3g} steps x {est.robots} robots x {LOG_BYTES_PER_ROBOT_STEP} B, "
            "twice",
            "shorten simulation.duration or use a longer simulation.dt",
        ),
        "simulation.snapshot_interval": (
            est.snapshot_bytes,
            f"snapshots: {est.snapshots:.3g} x {est.samples + est.calculated} points x 16 B",
            "use a longer simulation.snapshot_interval or fewer perimeter samples",
        ),
        "perimeter.n_calculated": (
            est.perimeter_bytes,
            f"fits: {est.perimeters} perimeters x {sc.perimeter.n_calculated} calculated "
            f"samples x degree {sc.perimeter.degree}",
            "use fewer perimeter.n_calculated or a lower perimeter.degree",
        ),
    }
    key = max(parts, key=lambda k: parts[k][0])
    _, factors, fix = parts[key]
    total = est.total_bytes
    shown = f"about {_size(total)} of" if math.isfinite(total) else "unbounded"
    raise ScenarioError(
        sc.source,
        key,
        f"a run needs {shown} memory ({factors}), more than the "
        f"{_size(_SHARE * limit)} ({100 * _SHARE:.0f} % of {_size(limit)}) available; {fix}",
    )
