"""The Chapter 4 reproduction: experiment figures, interpolation tables and the report.

``make figures`` runs ``python -m perimctl.figures`` (see :mod:`perimctl.figures.__main__`):

* :mod:`~perimctl.figures.names` -- the experiments and the figure file names;
* :mod:`~perimctl.figures.scenes` -- scene geometry shared with the scenario files;
* :mod:`~perimctl.figures.interpolation` -- Sec. 4.1: Figs. 1.3b, 4.1, 4.2, Tables 4.1-4.2;
* :mod:`~perimctl.figures.experiments` -- running an experiment, its three figures;
* :mod:`~perimctl.figures.summary` -- Sec. 4.7, Fig. 4.24 (coverage over time);
* :mod:`~perimctl.figures.claims` -- the thesis's claims checked against a run (the claim
  record and what the checks share in :mod:`~perimctl.figures.claims_base`, the claims of
  one experiment each in :mod:`~perimctl.figures.claims_experiments`);
* :mod:`~perimctl.figures.seeds` -- the seed and start-pose variants of every experiment;
* :mod:`~perimctl.figures.report` -- ``report/REPORT.md``;
* :mod:`~perimctl.figures.chapter3` -- Chapter 3's method figures (3.4-3.7, 3.9);
* :mod:`~perimctl.figures.animate` -- GIFs (``make animations``).

Examples
--------
>>> import perimctl.figures as pf
>>> pf.FIGURE_NAMES[3]
'fig4-03-exp1-trajectories.png'
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (  # noqa: F401
        animate,
        chapter3,
        claims,
        claims_base,
        claims_experiments,
        experiments,
        interpolation,
        names,
        report,
        scenes,
        seeds,
        summary,
    )
    from .animate import *  # noqa: F403
    from .chapter3 import *  # noqa: F403
    from .claims import *  # noqa: F403
    from .experiments import *  # noqa: F403
    from .interpolation import *  # noqa: F403
    from .names import *  # noqa: F403
    from .report import *  # noqa: F403
    from .scenes import *  # noqa: F403
    from .seeds import *  # noqa: F403
    from .summary import *  # noqa: F403

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        (
            "animate", "chapter3", "claims", "claims_base", "claims_experiments", "experiments",
            "interpolation", "names", "report", "scenes", "seeds", "summary",
        ),
        (
            "names", "scenes", "interpolation", "experiments", "summary", "claims", "seeds",
            "report", "animate", "chapter3",
        ),
    )  # fmt: skip
