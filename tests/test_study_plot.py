"""The study figures: units on the axes, titles, no panel for a constant column, every
label inside the figure; and ``perimctl study-plot`` on a study folder.

The tables are synthetic, in the schema the runner writes (``perimctl.study.runner``).
"""

from __future__ import annotations

import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.text import Text

from perimctl.cli import main
from perimctl.errors import InputError
from perimctl.study import METRICS, plot_study, study_figure

SPEED = "controller.reference_speed"
LONG = "navigation.avoidance.attraction_gain"
VARYING = ["tracking_rms_mean", "time_to_converge_max", "min_distance_radii", "max_v_ratio",
           "n_swaps"]  # fmt: skip
CONSTANT = {"n_robots": 3.0, "sim_duration": 25.0}
UNMEASURED = ["mean_idleness"]


def _table(axes=(SPEED,), study="speeds", failed=0) -> pd.DataFrame:
    """Two scenarios x two values per axis x three seeds, the columns of the runner."""
    rng = np.random.default_rng(1)
    rows = []
    points = [dict(zip(axes, vals, strict=True)) for vals in
              np.array(np.meshgrid(*[[0.25, 0.35]] * len(axes))).reshape(len(axes), -1).T]
    for scenario in ("single_circle", "dynamic_demo"):
        for point in points:
            for seed in range(3):
                i = len(rows)
                row = {"study": study, "run": i, "run_id": f"{i:016x}", "scenario": scenario,
                       **point, "seed": seed}  # fmt: skip
                row.update({m: float(rng.uniform(0.1, 2.0)) for m in VARYING})
                row.update(CONSTANT)
                row.update({m: math.nan for m in UNMEASURED})
                row.update({"wall_s": 0.5, "status": "ok", "error": ""})
                rows.append(row)
    for row in rows[:failed]:
        row.update({m: math.nan for m in VARYING}, status="error", error="RuntimeError: x")
    return pd.DataFrame(rows)


def _metrics() -> list[str]:
    return [*VARYING, *CONSTANT, *UNMEASURED]


def _outside(fig) -> list[str]:
    """The visible non-empty texts of ``fig`` that reach outside the figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    bad = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        e = t.get_window_extent(renderer)
        if e.x0 < box.x0 - 0.5 or e.y0 < box.y0 - 0.5 or e.x1 > box.x1 + 0.5 or \
                e.y1 > box.y1 + 0.5:  # fmt: skip
            bad.append(t.get_text())
    return bad


def _labels(fig) -> list[str]:
    return [t for ax in fig.axes for t in (ax.get_xlabel(), ax.get_ylabel())]


@pytest.fixture
def figure():
    fig = study_figure(_table(), SPEED, _metrics(), study="speeds")
    yield fig
    plt.close(fig)


def test_axis_labels_carry_the_units_of_the_metrics_and_the_parameter(figure):
    assert len(figure.axes) == len(VARYING)
    for ax, metric in zip(figure.axes, VARYING, strict=True):
        unit = METRICS[metric].unit
        assert ax.get_ylabel().replace("\n", " ") == f"{metric} ({unit})"
        assert ax.get_xlabel() == f"{SPEED} (m/s)"  # the scenario key's unit
    assert "min_distance_radii (robot radii)" in [y.replace("\n", " ") for y in
                                                  _labels(figure)]  # fmt: skip


def test_every_metric_has_a_unit():
    assert all(m.unit for m in METRICS.values())


def test_constant_and_unmeasured_columns_get_no_panel_and_are_named(figure):
    plotted = " ".join(_labels(figure))
    for name in [*CONSTANT, *UNMEASURED]:
        assert name not in plotted
    note = figure.subfigs[1].texts[0].get_text().replace("\n", " ")
    assert "same in every run of a scenario, not plotted: n_robots = 3, sim_duration = 25 s" in note
    assert "never measured (NaN), not plotted: mean_idleness" in note


def test_every_label_lies_inside_the_figure(figure):
    checked = [t.get_text() for t in figure.findobj(Text) if t.get_text().strip()]
    assert any(SPEED in t for t in checked) and figure.get_suptitle() in checked
    assert _outside(figure) == []


def _boxes(fig) -> dict[str, object]:
    """The extents of every panel (with its labels and title), the figure's title, the
    legend and the note."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    boxes = {f"panel {i}": ax.get_tightbbox(r) for i, ax in enumerate(fig.axes)}
    (title,) = [t for t in fig.texts if t.get_text() == fig.get_suptitle()]
    boxes["title"] = title.get_window_extent(r)
    boxes["legend"] = fig.subfigs[1].legends[0].get_window_extent(r)
    boxes["note"] = fig.subfigs[1].texts[0].get_window_extent(r)
    return boxes


def test_panels_titles_legend_and_note_do_not_overlap(figure):
    boxes = _boxes(figure)
    names = sorted(boxes)
    hits = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]
            if boxes[a].overlaps(boxes[b])]  # fmt: skip
    assert hits == []


def test_a_label_outside_the_figure_is_caught():
    """The check above can fail: the old layout (no constrained layout, long labels on a
    small axes) cuts the x and y labels."""
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_xlabel(f"{SPEED} {SPEED}")
    ax.set_ylabel("time_to_converge_max (s), a long label")
    try:
        assert set(_outside(fig)) >= {f"{SPEED} {SPEED}", "time_to_converge_max (s), a long label"}
    finally:
        plt.close(fig)


def test_long_parameter_names_wrap_and_still_fit():
    t = _table(axes=(LONG,))
    fig = study_figure(t, LONG, ["tracking_rms_mean", "min_distance_radii"], study="long")
    try:
        assert fig.axes[0].get_xlabel() == "navigation.avoidance.\nattraction_gain"  # no unit
        assert _outside(fig) == []
        title = fig.get_suptitle()
        assert title.replace("\n", " ").startswith(
            f"Study long: tracking_rms_mean, min_distance_radii against {LONG}"
        )
        assert len(title.splitlines()) == 3  # the first line wrapped to the figure's width
    finally:
        plt.close(fig)


def test_panels_and_the_figure_have_titles(figure):
    for ax, metric in zip(figure.axes, VARYING, strict=True):
        assert ax.get_title().replace("\n", " ") == METRICS[metric].meaning
    title = figure.get_suptitle()
    assert title.startswith(f"Study speeds: metrics against {SPEED}")
    assert "12 runs (2 scenarios, 2 values, 3 seeds)" in title.replace("\n", " ")


def test_one_legend_names_the_scenarios(figure):
    legends = [lg for sub in figure.subfigs for lg in sub.legends]
    assert len(legends) == 1 and not any(ax.get_legend() for ax in figure.axes)
    assert [t.get_text() for t in legends[0].get_texts()] == ["dynamic_demo", "single_circle"]


def test_failed_runs_are_left_out_and_counted():
    fig = study_figure(_table(failed=2), SPEED, _metrics())
    try:
        assert "10 runs" in fig.get_suptitle()
        assert "2 failed runs left out" in fig.subfigs[1].texts[0].get_text().replace("\n", " ")
    finally:
        plt.close(fig)


def test_nothing_to_plot_is_an_input_error():
    with pytest.raises(InputError, match="every metric is the same in every run"):
        study_figure(_table(), SPEED, list(CONSTANT))
    with pytest.raises(InputError, match="no column 'nope'"):
        study_figure(_table(), SPEED, ["nope"])


def test_plot_study_on_one_axes_labels_and_titles_it():
    fig, ax = plt.subplots()
    try:
        plot_study(_table(), "tracking_rms_mean", SPEED, ax=ax)
        assert (ax.get_xlabel(), ax.get_ylabel()) == (f"{SPEED} (m/s)", "tracking_rms_mean (m)")
        assert ax.get_title() and len(ax.lines) == 2 and ax.get_legend() is not None
        assert [float(x) for x in ax.get_xticks()] == [0.25, 0.35]
    finally:
        plt.close(fig)


# ----------------------------------------------------------------- command line


@pytest.fixture
def folder(tmp_path):
    t = _table(axes=(SPEED, "controller.wn"))
    t["controller.wn"] = 1.0  # a swept axis with one value: constant, no figure of its own
    t.to_parquet(tmp_path / "results.parquet", index=False)
    (tmp_path / "study.json").write_text(json.dumps(
        {"study": "speeds", "axes": [SPEED, "controller.wn"], "metrics": _metrics()}))
    return tmp_path


def test_cli_writes_one_figure_per_varying_parameter(folder, capsys):
    assert main(["study-plot", str(folder)]) == 0
    assert sorted(p.name for p in folder.glob("*.png")) == ["controller_reference_speed.png"]
    out = capsys.readouterr().out.strip()
    assert out == (f"{folder}: 1 figure (controller_reference_speed.png); same in every "
                   "run of a scenario, not plotted: controller.wn, n_robots, sim_duration; "
                   "never measured, not plotted: mean_idleness")  # fmt: skip


def test_cli_bad_metric_is_one_line(folder, capsys):
    assert main(["study-plot", str(folder), "--metric", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"perimctl study-plot: error: {folder / 'results.parquet'}: "
                          "--metric: has no column 'nope' (its metrics: ")  # fmt: skip
    assert not list(folder.glob("*.png"))


def test_cli_only_constant_metrics_write_nothing(folder, capsys):
    assert main(["study-plot", str(folder), "--metric", "n_robots"]) == 0
    assert "no figures: every metric is the same in every run" in capsys.readouterr().out
    assert not list(folder.glob("*.png"))


def test_a_column_constant_within_each_scenario_gets_no_panel():
    # the team size differs between the scenarios but never with the parameter or seed
    table = _table()
    table["n_robots"] = np.where(table["scenario"] == "single_circle", 1.0, 4.0)
    fig = study_figure(table, SPEED, _metrics(), study="speeds")
    try:
        assert "n_robots" not in " ".join(_labels(fig))
        note = fig.subfigs[1].texts[0].get_text().replace("\n", " ")
        assert "n_robots = 4 (dynamic_demo), 1 (single_circle)" in note
    finally:
        plt.close(fig)
    # one scenario whose team size changes from seed to seed keeps its panel
    table.loc[table.index[0], "n_robots"] = 2.0
    fig = study_figure(table, SPEED, _metrics(), study="speeds")
    try:
        assert any("n_robots" in label for label in _labels(fig))
    finally:
        plt.close(fig)
