"""The integrated simulator (thesis Sec. 3.3, Ch. 4): scenario files, the world
that joins perimeters, allocation and navigation at a fixed step, and the run log.

* :mod:`~perimctl.sim.scenario` -- TOML scenario files -> validated :class:`Scenario`;
* :mod:`~perimctl.sim.result` -- :class:`SimulationResult`: arrays, ``.npz`` I/O, summary, plot
  (their code in :mod:`~perimctl.sim.result_records`, :mod:`~perimctl.sim.result_summary`,
  :mod:`~perimctl.sim.result_io` and :mod:`~perimctl.sim.result_plot`);
* :mod:`~perimctl.sim.team` -- :class:`Team`: start poses, names, body and vehicle;
* :mod:`~perimctl.sim.world` -- :class:`World`: the simulator built from parts, with
  ``step()``, ``state``, ``reset()`` and ``run()``;
* :mod:`~perimctl.sim.plan` -- :class:`StepPlan`: which part serves which robots, compiled
  or in Python (``world.plan``);
* :mod:`~perimctl.sim.state` -- :class:`WorldState`: what a world looks like between steps;
* :mod:`~perimctl.sim.progress` -- progress bars of long runs on a terminal;
* :mod:`~perimctl.sim.precompile` -- :func:`warmup`: compile and cache every kernel ahead of use;

Examples
--------
>>> import perimctl as pc
>>> "single_circle" in pc.list_scenarios()
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (  # noqa: F401
        _engine,
        exposure,
        idleness,
        plan,
        precompile,
        progress,
        result,
        result_io,
        result_plot,
        result_records,
        result_summary,
        scenario,
        spacing,
        state,
        team,
        world,
    )
    from .idleness import *  # noqa: F403
    from .plan import *  # noqa: F403
    from .precompile import *  # noqa: F403
    from .result import *  # noqa: F403
    from .scenario import *  # noqa: F403
    from .spacing import *  # noqa: F403
    from .state import *  # noqa: F403
    from .team import *  # noqa: F403
    from .world import *  # noqa: F403

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        (
            "_engine", "exposure", "idleness", "plan", "precompile", "progress", "result",
            "result_io", "result_plot", "result_records", "result_summary", "scenario", "spacing",
            "state", "team", "world",
        ),
        ("scenario", "result", "team", "state", "world", "plan", "idleness", "spacing",
         "precompile"),
    )  # fmt: skip
