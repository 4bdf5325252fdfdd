"""The collision study (perimctl.figures.ctrl_avoidance): the quick study, its table, plot
and verdicts, and bad arguments of the study.

The scene, the run's measures and the filter's cost are tested in
test_ctrl_avoidance_scene.py, test_ctrl_avoidance_measure.py and test_ctrl_avoidance_cost.py."""

from __future__ import annotations

import pandas as pd
import pytest
from matplotlib.figure import Figure

from perimctl.errors import InputError
from perimctl.figures.ctrl_avoidance import VARIANTS, run_avoidance_study


@pytest.fixture(scope="module")
def quick():
    return run_avoidance_study(quick=True)


def test_quick_study_is_deterministic(quick):
    """Same seeds, same table (a second, smaller study against the rows of the first)."""
    again = run_avoidance_study(quick=True, seeds=1, variants=("none", "cbf"))
    a = quick.to_dataframe()
    a = a[(a["seed"] == 0) & a["variant"].isin(["none", "cbf"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(a, again.to_dataframe())
    assert len(quick.rows) == len(VARIANTS) * 2 and quick.jobs == 1


def test_cbf_does_not_collide_where_no_avoidance_does(quick):
    df = quick.to_dataframe().set_index(["variant", "seed"])
    for seed in range(quick.seeds):
        none = df.loc[("none", seed)]
        assert none["collisions"] > 0 and none["min_distance"] < 0.4  # the scene is dense
        cbf = df.loc[("cbf", seed)]
        assert cbf["collisions"] == 0 and cbf["min_distance"] >= 0.4
        assert cbf["contact_s"] == 0.0 and cbf["infeasible"] >= 0.0
        assert df.loc[("field+safety", seed)]["collisions"] == 0  # the proven layer
    v = quick.verdicts()
    assert v["cbf_safe"] and v["dense_enough"] and v["cbf_failures"] == []
    md = quick.markdown()
    assert "| cbf | 16 |" in md and "**zero collisions**" in md
    assert "collides in 2/2 seeds" in md


def test_study_table_plot_and_summary(quick):
    s = quick.summary()
    assert list(s["variant"]) == list(VARIANTS)
    assert (s["simulated_s"] == 80.0).all()
    df = quick.to_dataframe()
    assert df["infeasible"].isna().sum() == 3 * quick.seeds  # CBF only
    assert ((df["arrived"] >= 0) & (df["arrived"] <= 1)).all()
    a_col, a_dist = quick.plot()
    assert isinstance(a_col.figure, Figure) and a_col.figure is a_dist.figure
    assert len(a_col.lines) == len(VARIANTS)
    fig = Figure()
    one = fig.add_subplot()
    c, d = quick.plot(one)
    assert c is one and d is not one  # (the distance on the twin axes)


# ------------------------------------------------------------------------ bad input ----


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seeds": 0}, r"^seeds: must be an integer in 1\.\.1000, got 0$"),
        ({"seeds": 2.5}, r"^seeds: must be an integer"),
        ({"densities": (1,)}, r"^densities: must be an integer in 2\.\.32, got 1$"),
        ({"densities": (8, 8)}, r"^densities: must be distinct team sizes"),
        ({"densities": "8"}, r"^densities: must be team sizes \(integers\)"),
        ({"densities": ()}, r"^densities: must be distinct team sizes"),
        ({"duration": -1.0}, r"^duration: must be a finite number > 0, got -1\.0$"),
        ({"duration": 0.07}, r"^duration: 0\.07 s must be a whole number"),
        ({"duration": "long"}, r"^duration: must be a number, got 'long'$"),
        ({"period": 0.0}, r"^period: must be a finite number > 0"),
        ({"jobs": 0}, r"^jobs: must be an integer in 1\.\.64, got 0$"),
        ({"quick": "yes"}, r"^quick: must be True or False, got 'yes'$"),
        ({"variants": ("cbff",)}, r"^variants: must be among 'none', .*, got 'cbff'$"),
        ({"variants": "cbf"}, r"^variants: must be a sequence of variant names"),
        ({"variants": ()}, r"^variants: must name at least one variant$"),
    ],
)
def test_bad_study_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        run_avoidance_study(**kwargs)
