"""Studies: many seeded runs over parameter grids or samples, on Dask, into one tidy table.

* :mod:`~perimctl.study.spec` -- study files (TOML) -> :class:`StudySpec`;
* :mod:`~perimctl.study.runs` -- the runs of a study and their scenarios;
* :mod:`~perimctl.study.scenes` -- random scenes drawn from a run's seed;
* :mod:`~perimctl.study.metrics` -- the per-run metrics (the table's columns);
* :mod:`~perimctl.study.runner` -- :func:`run_study` (LocalCluster by default, an existing
  scheduler by address, resumable, one Parquet or CSV table);
* :mod:`~perimctl.study.plot` -- :func:`plot_study` (a metric against a parameter, spread
  over seeds).

dask.distributed, pandas and pyarrow are imported only when a study runs or a table is read.

Examples
--------
>>> from perimctl.study import list_studies, load_study
>>> spec = load_study("smoke")
>>> spec.n_runs == len(spec.scenarios) * len(spec.points) * len(spec.seeds)
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import metrics, plot, runner, runs, scenes, spec  # noqa: F401
    from .metrics import *  # noqa: F403
    from .plot import *  # noqa: F403
    from .runner import *  # noqa: F403
    from .runs import *  # noqa: F403
    from .scenes import *  # noqa: F403
    from .spec import *  # noqa: F403

    __all__: list[str]  # that of the re-exported submodules below, in their order
else:
    from .._lazy import attach as _attach

    # submodules load on first use; __all__ is that of the re-exported ones (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        ("metrics", "plot", "runner", "runs", "scenes", "spec"),
        ("spec", "runs", "scenes", "metrics", "runner", "plot"),
    )  # fmt: skip
