"""The observable state of a :class:`perimctl.World` between two steps.

Examples
--------
>>> import perimctl as pc
>>> world = pc.World.from_scenario(pc.load_scenario("single_circle"))
>>> s = world.step()
>>> s.step, round(s.t, 3), s.poses.shape, s.assignment
(1, 0.05, (1, 3), ('circle',))
>>> s.phase_names
('transit',)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..navigation import NavigationPhase
from .result import EventRecord, SwapRecord

__all__ = ["WorldState"]


@dataclass(frozen=True)
class WorldState:
    """What a :class:`perimctl.World` looks like at time ``t`` (read-only copies).

    Attributes
    ----------
    t : float
        Simulated time (s), ``step * dt``.
    step : int
        Number of steps taken since the last :meth:`perimctl.World.reset`.
    robot_names : tuple of str
        Team order of every per-robot array.
    poses : (R, 3) array
        Poses ``(x, y, theta)`` at ``t``.
    commands : (R, 2) array
        The commands held during the last step (NaN before the first step).
    phase : (R,) int8 array
        :class:`perimctl.NavigationPhase` codes of the next step (idle, transit, tracking).
    params : (R,) array
        Reference parameters on the assigned perimeters (NaN when not tracking).
    assignment : tuple of (str or None)
        Assigned perimeter id of each robot.
    perimeters : mapping of str to Perimeter
        The current perimeters.
    events : tuple of EventRecord
        Merges and splits of the last step.
    swaps : tuple of SwapRecord
        Exit-point swaps of the last step.
    errors : (R, 3) array
        Tracking errors ``(e_x, e_y, e_theta)`` in the robot's frame at the start of the
        last step (thesis Eq. 3.10; NaN before the first step and for robots not tracking).
    """

    t: float
    step: int
    robot_names: tuple[str, ...]
    poses: NDArray[np.float64] = field(repr=False)
    commands: NDArray[np.float64] = field(repr=False)
    phase: NDArray[np.int8] = field(repr=False)
    params: NDArray[np.float64] = field(repr=False)
    assignment: tuple[str | None, ...]
    perimeters: Mapping[str, Any] = field(repr=False)
    events: tuple[EventRecord, ...] = ()
    swaps: tuple[SwapRecord, ...] = ()
    errors: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)), repr=False)

    def __post_init__(self) -> None:
        for name in ("poses", "commands", "phase", "params", "errors"):
            a = np.array(getattr(self, name))
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def phase_names(self) -> tuple[str, ...]:
        """Phase of each robot as a lower-case name (``idle``, ``transit``, ``tracking``)."""
        return tuple(NavigationPhase(int(c)).name.lower() for c in self.phase)

    def plot(self, ax: Any = None) -> Any:
        """Perimeters and robots (triangles in their heading) on ``ax`` (new axes if None)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5, 5))
        for per in self.perimeters.values():
            per.plot(ax=ax, samples=False, color="0.3", lw=1)
        for i, name in enumerate(self.robot_names):
            x, y, th = self.poses[i]
            ax.plot(x, y, marker=(3, 0, np.degrees(th) - 90), ms=9, color=f"C{i % 10}")
            ax.annotate(name, (x, y), textcoords="offset points", xytext=(5, 5), fontsize=7)
        ax.set_aspect("equal")
        ax.set_title(f"t = {self.t:.2f} s")
        return ax
