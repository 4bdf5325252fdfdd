"""The integrated simulator (thesis Sec. 3.3, Ch. 4): scenario files, the world
that joins perimeters, allocation and navigation at a fixed step, and the run log.

* :mod:`~perimctl.sim.scenario` -- TOML scenario files -> validated :class:`Scenario`;
* :mod:`~perimctl.sim.result` -- :class:`SimulationResult`: arrays, ``.npz`` I/O, summary, plot;
* :mod:`~perimctl.sim.team` -- :class:`Team`: start poses, names, body and vehicle;
* :mod:`~perimctl.sim.world` -- :class:`World`: the simulator built from parts, with
  ``step()``, ``state``, ``reset()`` and ``run()``;
* :mod:`~perimctl.sim.state` -- :class:`WorldState`: what a world looks like between steps;

Examples
--------
>>> import perimctl as pc
>>> "single_circle" in pc.list_scenarios()
True
"""

from __future__ import annotations

from . import idleness, result, scenario, spacing, state, team, world
from .idleness import *  # noqa: F403
from .result import *  # noqa: F403
from .scenario import *  # noqa: F403
from .spacing import *  # noqa: F403
from .state import *  # noqa: F403
from .team import *  # noqa: F403
from .world import *  # noqa: F403

__all__: list[str] = [
    *scenario.__all__, *result.__all__, *team.__all__, *state.__all__, *world.__all__,
    *idleness.__all__, *spacing.__all__,
]
