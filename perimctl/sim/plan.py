"""The step plan of a world: which part serves which robots, compiled or in Python.

:class:`perimctl.World` decides once, at construction, how each step is computed and
records it in a :class:`StepPlan` (``world.plan``); the running engine reads the plan and
nothing else of the world's construction. Every part is held as its declared interface
(:class:`perimctl.ControllerBase`, :class:`perimctl.TransitBase`,
:class:`perimctl.AvoidanceBase`, :class:`perimctl.AllocationBase`,
:class:`perimctl.VehicleBase`), so a part given with only its protocol's required methods
gets the default hooks and a built-in part is called through the same methods.

The compiled kernel (:mod:`perimctl._kernels.team`) serves a part when it is one of the
thesis's built-ins on a unicycle team: the tangent-linear or De Luca law with the world's
schedule, straight-line transit, Algorithm 6's avoidance. At every step the compiled
navigation decides each robot's phase and reference first; the commands of a step then
come from the kernel alone when every part the step needs is compiled (a user's transit
planner is not needed in a step nobody is in transit), else from the parts in Python.

Examples
--------
>>> import perimctl as pc
>>> plan = pc.World.from_scenario(pc.load_scenario("single_circle")).plan
>>> plan.fused, plan.controller.compiled, plan.controller.name
(True, True, 'TangentLinearController')
>>> print(plan)  # doctest: +NORMALIZE_WHITESPACE
part        type                     runs      robots
vehicle     Unicycle                 compiled  1
controller  TangentLinearController  compiled  1
transit     StraightLineTransit      compiled  1
avoidance   AvoidanceConfig          compiled  1
allocation  GreedyAllocation         python    1
step: one compiled kernel call
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._kernels.team import StepParams

__all__ = ["PartPlan", "StepPlan", "WorldStart"]


@dataclasses.dataclass(frozen=True)
class PartPlan:
    """How one part of the loop runs.

    Attributes
    ----------
    kind : str
        ``"vehicle"``, ``"controller"``, ``"transit"``, ``"avoidance"`` or
        ``"allocation"``.
    part : object
        The part as the world was given it (or its default).
    hooks : object
        The part as its declared interface (the base class of its kind; ``part`` itself
        when it derives from it).
    compiled : bool
        Whether the compiled kernel computes what this part would (the part's Python
        methods are then not called for it).
    robots : ndarray of int
        The team indices the part serves.
    kernel_robots : ndarray of int
        Of those, the ones whose part the compiled kernel computes (all of them when
        ``compiled``; a mixed team's unicycles, whose law is the thesis's, for its
        controller).
    """

    kind: str
    part: Any
    hooks: Any
    compiled: bool
    robots: NDArray[np.int64]
    kernel_robots: NDArray[np.int64] = dataclasses.field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )

    def __post_init__(self) -> None:
        if self.compiled:
            object.__setattr__(self, "kernel_robots", self.robots)

    @property
    def runs(self) -> str:
        """``"compiled"``, ``"python"``, or ``"compiled k, python m"`` for a part split."""
        k = int(self.kernel_robots.size)
        if self.compiled or k == self.robots.size:
            return "compiled"
        return "python" if k == 0 else f"compiled {k}, python {self.robots.size - k}"

    @property
    def name(self) -> str:
        """The part's type name."""
        return type(self.part).__name__


@dataclasses.dataclass(frozen=True)
class StepPlan:
    """What a world computes at each step, and where (see the module docstring).

    Attributes
    ----------
    vehicle, controller, transit, allocation : PartPlan
    avoidance : PartPlan or None
        None: no collision avoidance.
    fused : bool
        Every part is compiled: a step is one kernel call for the whole team.
    compiled_without_transit : bool
        Every part but the transit planner is compiled: a step in which nobody is in
        transit is taken by the kernel (the phases are decided first, so this is known
        before any command is computed).
    swaps : bool
        Whether the allocation is asked about exit-point swaps (Sec. 3.3.5).
    records : StepParams
        The compiled kernel's parameter record (tracker, gain schedule, avoidance).
    robot : RobotParams or None
        The unicycle limits and body the built-in parts use (None: not a unicycle team).
    avoid_config : AvoidanceConfig or None
        Algorithm 6's tuning when the built-in avoidance is on.
    neighbour_grid : bool
        Neighbour pairs of the built-in avoidance come from a grid of cells (large teams).
    update_every, idle_every, snapshot_every : int
        Steps between perimeter updates, idleness observations (0: not measured) and
        stored snapshots.
    """

    vehicle: PartPlan
    controller: PartPlan
    transit: PartPlan
    avoidance: PartPlan | None
    allocation: PartPlan
    fused: bool
    compiled_without_transit: bool
    swaps: bool
    records: StepParams
    robot: Any
    avoid_config: Any
    neighbour_grid: bool
    update_every: int
    idle_every: int
    snapshot_every: int

    @property
    def parts(self) -> tuple[PartPlan, ...]:
        """The plans of the parts present, in loop order."""
        return tuple(
            p for p in (self.vehicle, self.controller, self.transit, self.avoidance,
                        self.allocation) if p is not None
        )  # fmt: skip

    def to_dataframe(self) -> Any:
        """One row per part: kind, type, compiled, number of robots (a pandas DataFrame).

        Examples
        --------
        >>> import perimctl as pc
        >>> df = pc.World.from_scenario(pc.load_scenario("exp7_mixed")).plan.to_dataframe()
        >>> df.loc["controller", "type"], bool(df.loc["controller", "compiled"])
        ('FleetController', False)
        """
        import pandas as pd

        return pd.DataFrame(
            {
                "type": [p.name for p in self.parts],
                "compiled": [p.compiled for p in self.parts],
                "kernel_robots": [int(p.kernel_robots.size) for p in self.parts],
                "robots": [int(p.robots.size) for p in self.parts],
            },
            index=pd.Index([p.kind for p in self.parts], name="part"),
        )

    def __str__(self) -> str:
        rows = [("part", "type", "runs", "robots")] + [
            (p.kind, p.name, p.runs, str(p.robots.size))
            for p in self.parts
        ]
        widths = [max(len(r[j]) for r in rows) for j in range(4)]
        lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
                 for r in rows]  # fmt: skip
        if self.fused:
            how = "one compiled kernel call"
        elif self.compiled_without_transit:
            how = "compiled navigation; compiled commands while nobody is in transit"
        else:
            how = "compiled navigation, then the parts in Python"
        return "\n".join([*lines, f"step: {how}"])


@dataclasses.dataclass(frozen=True)
class WorldStart:
    """The start of every run of a world, computed once at construction.

    Attributes
    ----------
    perimeters : PerimeterSet
        The set every run starts from (each run steps a copy).
    allocation : Allocation
        The allocation policy's answer at the start poses.
    exits : ExitPointTable or None
        Exit points of the initial perimeters (None: no exit-point swaps, or one
        perimeter).
    tables : SplineTables
        Polynomial forms of the initial curves (each run starts from a copy).
    """

    perimeters: Any
    allocation: Any
    exits: Any
    tables: Any
