"""The standard figure of a study: a metric against a parameter, spread over seeds.

Examples
--------
>>> import pandas as pd
>>> from perimctl.study import plot_study
>>> t = pd.DataFrame({"scenario": ["a"] * 4, "controller.wn": [1.0, 1.0, 2.0, 2.0],
...                   "seed": [0, 1, 0, 1], "tracking_rms_mean": [0.1, 0.2, 0.05, 0.07],
...                   "status": ["ok"] * 4})
>>> ax = plot_study(t, "tracking_rms_mean", "controller.wn")
>>> ax.get_xlabel(), len(ax.lines)
('controller.wn', 1)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["plot_study"]


def plot_study(table: Any, metric: str, parameter: str | None = None, *, ax: Any = None) -> Any:
    """Median of ``metric`` against ``parameter`` per scenario, with the seeds' range.

    Parameters
    ----------
    table : pandas.DataFrame
        A study table (:attr:`StudyResult.table` or ``pandas.read_parquet``).
    metric : str
        A metric column.
    parameter : str, optional
        A parameter column (default: the seed, i.e. the metric over seeds).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt

    x = parameter or "seed"
    for col in (metric, x):
        if col not in table.columns:
            raise InputError("plot", f"the table has no column {col!r}")
    ok = table[table["status"] == "ok"] if "status" in table.columns else table
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.5))
    for name, grp in ok.groupby("scenario", sort=True):
        stats = grp.groupby(x, sort=True)[metric].agg(["median", "min", "max"])
        xs = np.arange(len(stats)) if stats.index.dtype == object else stats.index.to_numpy()
        (line,) = ax.plot(xs, stats["median"], marker="o", label=str(name))
        ax.fill_between(xs, stats["min"], stats["max"], alpha=0.2, color=line.get_color())
        if stats.index.dtype == object:
            ax.set_xticks(xs, [str(v) for v in stats.index])
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    ax.legend(fontsize=7)
    return ax
