"""The integrated simulator (thesis Sec. 3.3, Ch. 4): scenario files, the world
that joins perimeters, allocation and navigation at a fixed step, and the run log.

* :mod:`~perimctl.sim.scenario` -- TOML scenario files -> validated :class:`Scenario`;
* :mod:`~perimctl.sim.result` -- :class:`SimulationResult`: arrays, ``.npz`` I/O, summary, plot;
* :mod:`~perimctl.sim.world` -- :class:`World`: the fixed-step simulator;

Examples
--------
>>> import perimctl as pc
>>> "single_circle" in pc.list_scenarios()
True
"""

from __future__ import annotations

from . import result, scenario, world
from .result import *  # noqa: F403
from .scenario import *  # noqa: F403
from .world import *  # noqa: F403

__all__: list[str] = [*scenario.__all__, *result.__all__, *world.__all__]
