"""The standard figures of a study: each metric against a parameter, spread over seeds.

* :func:`plot_study` -- one metric against one parameter on one axes: per scenario, the
  median over the seeds (line) and their range (band); the axes' labels carry the units,
  its title says what the metric means;
* :func:`study_figure` -- one figure for one parameter: a panel per metric, the study
  named in the figure's title, one legend, and a note naming the columns left out because
  they are the same in every run (or never measured); what ``perimctl study-plot`` writes.

The units come from where the quantities are defined: a metric's from
:data:`perimctl.study.METRICS` (:attr:`Metric.unit`), a swept scenario key's from
:data:`perimctl.SCENARIO_KEYS`. Labels keep inside the figure (constrained layout); long
key paths wrap at their dots.

Examples
--------
>>> import pandas as pd
>>> from perimctl.study import plot_study, study_figure
>>> t = pd.DataFrame({"scenario": ["a"] * 4, "controller.wn": [1.0, 1.0, 2.0, 2.0],
...                   "seed": [0, 1, 0, 1], "tracking_rms_mean": [0.1, 0.2, 0.05, 0.07],
...                   "n_robots": [1.0] * 4, "status": ["ok"] * 4})
>>> ax = plot_study(t, "tracking_rms_mean", "controller.wn")
>>> ax.get_xlabel(), ax.get_ylabel(), len(ax.lines)
('controller.wn (rad/s)', 'tracking_rms_mean (m)', 1)
>>> fig = study_figure(t, "controller.wn", ["tracking_rms_mean", "n_robots"], study="demo")
>>> len(fig.axes), fig.axes[0].get_title()
(1, 'mean over robots of the RMS tracking error\\nafter convergence')
>>> print(fig.subfigs[1].texts[0].get_text())
same in every run of a scenario, not plotted: n_robots = 1
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from .metrics import METRICS

__all__ = ["plot_study", "study_figure"]

#: Characters of a panel's title line and of its axis labels' lines.
_TITLE_WIDTH = 44
_LABEL_WIDTH = 34
#: Inches of a panel; panels per row.
_PANEL = (4.2, 3.3)
_COLUMNS = 3


def _parameter_unit(key: str) -> str:
    """The unit of a scenario key path ('' for none, an unknown key or an ambiguous one)."""
    from ..sim import SCENARIO_KEYS

    generic = re.sub(r"^robots\[\d+\]", "robots[i]", key)
    generic = re.sub(r"^perimeters\[\d+\]", "perimeters[j]", generic)
    units = {u for k, u, *_ in SCENARIO_KEYS if k == generic or k.startswith(f"{generic} (")}
    return units.pop() if len(units) == 1 and "-" not in units else ""


def _unit(column: str) -> str:
    """The unit of a table column: a metric's, a scenario key's, ``wall_s``'s ('' if none)."""
    if column in METRICS:
        return METRICS[column].unit
    if column == "wall_s":
        return "s"
    if column in ("seed", "run", "scenario"):
        return ""
    return _parameter_unit(column)


def _wrap_key(key: str, width: int) -> list[str]:
    """``key`` in lines of at most ``width`` characters, broken after its dots."""
    lines = [""]
    for part in re.split(r"(?<=\.)", key):
        if lines[-1] and len(lines[-1]) + len(part) > width:
            lines.append("")
        lines[-1] += part
    return lines


def _axis_label(column: str, width: int = _LABEL_WIDTH) -> str:
    """The axis label of a column: its name (wrapped at dots) and its unit in parentheses.

    Examples
    --------
    >>> from perimctl.study.plot import _axis_label
    >>> _axis_label("controller.reference_speed")
    'controller.reference_speed (m/s)'
    >>> print(_axis_label("navigation.avoidance.attraction_gain"))
    navigation.avoidance.
    attraction_gain
    >>> _axis_label("n_swaps"), _axis_label("seed")
    ('n_swaps (count)', 'seed')
    """
    lines = _wrap_key(column, width)
    unit = _unit(column)
    if unit:
        if len(lines[-1]) + len(unit) + 3 <= width:
            lines[-1] += f" ({unit})"
        else:
            lines.append(f"({unit})")
    return "\n".join(lines)


def _title(metric: str) -> str:
    meaning = METRICS[metric].meaning if metric in METRICS else metric
    return textwrap.fill(meaning, _TITLE_WIDTH)


def _categorical(values: Any) -> bool:
    import pandas as pd

    return not pd.api.types.is_numeric_dtype(values) or pd.api.types.is_bool_dtype(values)


def plot_study(
    table: Any, metric: str, parameter: str | None = None, *, ax: Any = None,
    legend: bool = True,
) -> Any:  # fmt: skip
    """Median of ``metric`` against ``parameter`` per scenario, with the seeds' range.

    Parameters
    ----------
    table : pandas.DataFrame
        A study table (:attr:`StudyResult.table` or ``pandas.read_parquet``); rows whose
        ``status`` is not ``ok`` are left out.
    metric : str
        A metric column.
    parameter : str, optional
        A parameter column (default: the seed, i.e. the metric over seeds).
    ax : matplotlib Axes, optional
    legend : bool
        Draw the scenarios' legend on the axes.

    Returns
    -------
    matplotlib Axes
        Labelled with the columns and their units, titled with the metric's meaning.

    Raises
    ------
    InputError
        If the table has no column ``metric`` or ``parameter``.
    """
    import matplotlib.pyplot as plt

    x = parameter or "seed"
    for col in (metric, x):
        if col not in table.columns:
            raise InputError("plot", f"the table has no column {col!r}")
    ok = table[table["status"] == "ok"] if "status" in table.columns else table
    if ax is None:
        _, ax = plt.subplots(figsize=_PANEL, layout="constrained")
    categorical = _categorical(ok[x])
    levels = sorted(ok[x].dropna().unique(), key=lambda v: (str(type(v)), v))
    where = {v: i for i, v in enumerate(levels)}
    for name, grp in ok.groupby("scenario", sort=True):
        stats = grp.groupby(x, sort=True)[metric].agg(["median", "min", "max"])
        xs = [where[v] for v in stats.index] if categorical else stats.index.to_numpy(float)
        (line,) = ax.plot(xs, stats["median"], marker="o", label=str(name))
        ax.fill_between(xs, stats["min"], stats["max"], alpha=0.2, color=line.get_color())
    if categorical:
        ax.set_xticks(range(len(levels)), [str(v) for v in levels])
    elif 1 < len(levels) <= 8:
        ax.set_xticks([float(v) for v in levels])
    ax.set_xlabel(_axis_label(x))
    ax.set_ylabel(_axis_label(metric))
    ax.set_title(_title(metric), fontsize=9)
    if legend:
        ax.legend(fontsize=7)
    return ax


def _value(v: Any, unit: str) -> str:
    text = f"{v:g}" if isinstance(v, float | int | np.floating | np.integer) else str(v)
    return f"{text} {unit}" if unit and unit not in ("count", "fraction") else text


def _constant_columns(
    table: Any, columns: Sequence[str], *, by: str | None = None
) -> tuple[dict[str, Any], list[str]]:
    """The ``columns`` with one value in every ``ok`` row, and those never measured.

    With ``by`` (a column, e.g. ``"scenario"``), a column counts as constant when it has one
    value within every group of ``by``: it then says nothing about the parameters either
    (a scenario's team size), and its value is a dict of group -> value when the groups
    differ.

    Returns
    -------
    constant : dict
        Column -> its one value (or, with ``by``, group -> value).
    unmeasured : list of str
        Columns that are NaN in every row.

    Examples
    --------
    >>> import pandas as pd
    >>> from perimctl.study.plot import _constant_columns
    >>> t = pd.DataFrame({"a": [1.0, 1.0], "b": [1.0, 2.0], "c": [float("nan")] * 2})
    >>> _constant_columns(t, ["a", "b", "c"])
    ({'a': 1.0}, ['c'])
    >>> t["scenario"] = ["x", "y"]
    >>> _constant_columns(t, ["a", "b"], by="scenario")
    ({'a': 1.0, 'b': {'x': 1.0, 'y': 2.0}}, [])
    """
    ok = table[table["status"] == "ok"] if "status" in table.columns else table

    def one(frame: Any, col: str) -> tuple[bool, Any]:
        values = frame[col].dropna().unique()
        if len(values) == 1 and not frame[col].isna().any():
            return True, values[0].item() if hasattr(values[0], "item") else values[0]
        return False, None

    constant: dict[str, Any] = {}
    unmeasured: list[str] = []
    for col in columns:
        if len(ok[col].dropna()) == 0:
            unmeasured.append(col)
            continue
        same, value = one(ok, col)
        if same:
            constant[col] = value
        elif by is not None and by in ok.columns and by != col:
            groups = {str(g): one(frame, col) for g, frame in ok.groupby(by, sort=True)}
            if all(flag for flag, _ in groups.values()):
                constant[col] = {g: v for g, (_, v) in groups.items()}
    return constant, unmeasured


def _note(constant: dict[str, Any], unmeasured: Sequence[str], n_failed: int) -> str:
    parts = []
    if constant:
        def shown(c: str, v: Any) -> str:
            if isinstance(v, dict):  # one value per scenario
                return f"{c} = " + ", ".join(f"{_value(x, _unit(c))} ({g})" for g, x in v.items())
            return f"{c} = {_value(v, _unit(c))}"

        same = ", ".join(shown(c, v) for c, v in constant.items())
        parts.append(f"same in every run of a scenario, not plotted: {same}")
    if unmeasured:
        parts.append(f"never measured (NaN), not plotted: {', '.join(unmeasured)}")
    if n_failed:
        parts.append(f"{n_failed} failed run{'s' * (n_failed > 1)} left out")
    return "; ".join(parts)


def study_figure(
    table: Any, parameter: str | None = None, metrics: Sequence[str] | None = None, *,
    study: str | None = None, skip: Sequence[str] = (),
) -> Any:  # fmt: skip
    """One figure of a study: a panel per metric against ``parameter``.

    Metrics with the same value in every run, or never measured, get no panel; a note at
    the bottom of the figure names them (with the value), together with ``skip`` (other
    columns the caller left out because they are constant, e.g. parameter axes).

    Parameters
    ----------
    table : pandas.DataFrame
        A study table.
    parameter : str, optional
        The x axis of every panel (default: the seed).
    metrics : sequence of str, optional
        The metric columns (default: every column of :data:`METRICS` in the table).
    study : str, optional
        The study's name for the figure's title (default: the table's ``study`` column).
    skip : sequence of str
        Constant columns to name in the note besides the metrics.

    Returns
    -------
    matplotlib Figure

    Raises
    ------
    InputError
        If a column is missing or every metric is the same in every run.
    """
    import matplotlib.pyplot as plt

    if metrics is None:
        metrics = [m for m in METRICS if m in table.columns]
    for col in [*metrics, parameter or "seed"]:
        if col not in table.columns:
            raise InputError("plot", f"the table has no column {col!r}")
    constant, unmeasured = _constant_columns(table, metrics, by="scenario")
    skipped, _ = _constant_columns(table, skip)
    shown = [m for m in metrics if m not in constant and m not in unmeasured]
    if not shown:
        raise InputError("plot", "every metric is the same in every run: nothing to plot")
    if study is None and "study" in table.columns and len(table):
        study = str(table["study"].iloc[0])
    ok = table[table["status"] == "ok"] if "status" in table.columns else table
    n_failed = len(table) - len(ok)

    ncols = min(_COLUMNS, len(shown))
    nrows = math.ceil(len(shown) / ncols)
    width = _PANEL[0] * ncols
    chars = int(width * 11)  # characters of an 11 pt line across the figure
    note = _note({**skipped, **constant}, unmeasured, n_failed)
    note = textwrap.fill(note, int(chars * 1.3)) if note else ""  # 8 pt lines
    foot = 0.55 + (0.16 * (note.count("\n") + 1) if note else 0.0)  # inches: legend, note
    fig = plt.figure(figsize=(width, _PANEL[1] * nrows + 0.6 + foot), layout="constrained")
    subfigs: Any = fig.subfigures(2, 1, height_ratios=(_PANEL[1] * nrows + 0.6, foot))
    top, bottom = subfigs  # the panels; the legend and the note
    axes = top.subplots(nrows, ncols, squeeze=False)
    for ax, metric in zip(axes.flat, shown, strict=False):
        plot_study(ok, metric, parameter, ax=ax, legend=False)
    for ax in axes.flat[len(shown) :]:
        ax.remove()

    x = parameter or "seed"
    counts = [f"{ok['scenario'].nunique()} scenarios"] if "scenario" in ok.columns else []
    if x != "seed":
        counts.append(f"{ok[x].nunique()} values")
    if "seed" in ok.columns:
        counts.append(f"{ok['seed'].nunique()} seeds")
    what = ", ".join(shown) if len(shown) <= 2 else "metrics"
    lines = [f"Study {study or '(unnamed)'}: {what} against {x}",
             f"{len(ok)} runs ({', '.join(counts)}); line: median over the seeds, "
             "band: their range"]  # fmt: skip
    fig.suptitle("\n".join(textwrap.fill(line, chars) for line in lines), fontsize=11)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    bottom.legend(handles, labels, loc="upper center", ncols=min(len(labels), 6), fontsize=8,
                  title="scenario", title_fontsize=8, frameon=False)  # fmt: skip
    if note:  # the figure's caption
        bottom.text(0.5, 0.02, note, ha="center", va="bottom", fontsize=8, style="italic")
    return fig
