"""The straight vs hazard-aware transit report (perimctl.figures.transit)."""

from __future__ import annotations

import json

import pytest

from perimctl.figures import transit as ft
from perimctl.figures._cli import _selection


@pytest.fixture(scope="module")
def runs():
    return ft.run_transit_comparison(("transit_two_regions",), duration=30.0)


def test_rows_measure_both_modes(runs):
    assert [(r.scenario, r.transit) for r in runs] == [
        ("transit_two_regions", "straight"), ("transit_two_regions", "hazard_aware")
    ]  # fmt: skip
    straight, planned = (r.row() for r in runs)
    assert straight["exposure_transit_s"] > 1.0 and straight["exposure_transit_m"] > 0.5
    assert planned["exposure_transit_s"] == 0.0 and planned["exposure_transit_m"] == 0.0
    assert straight["n_plans"] is None and planned["n_plans"] >= 1
    assert planned["last_arrival_s"] is not None  # every robot arrives within 30 s
    assert 0.0 < planned["mean_coverage"] <= 1.0


def test_markdown_and_figures(runs, tmp_path):
    rows = [r.row() for r in runs]
    avoid = {
        "duration_s": 1.0, "corridor_m": 1.5,
        **{k: {"exposure_transit_s": 0.0, "exposure_transit_m": 0.0, "min_wall_distance_m": 0.3,
               "robot_radius_m": 0.2, "stops": 0, "stops_of_avoided_commands": 0,
               "arrival_s": [None, None], "min_interrobot_distance_m": 0.5}
           for k in ("without constraint", "with constraint")},
    }  # fmt: skip
    text = ft.transit_markdown(rows, avoid)
    assert text.count("| transit_two_regions |") == 4  # two table rows and two arrival rows
    assert "figures/transit-trajectories.png" in text
    fig = ft.plot_transit_trajectories(runs)
    assert len([a for a in fig.axes if a.get_visible()]) == 2
    fig2 = ft.plot_transit_exposure(runs)
    assert len(fig2.axes) == 2
    json.dumps(rows)


def test_cli_selection_of_the_transit_report():
    assert "transit" in _selection(None)[3]  # a full run writes the page
    assert _selection(["transit"])[::3] == ([], ["transit"])
    keys, _, _, pages = _selection(["exp6,transit"])
    assert keys == ["exp6"] and pages == ["transit"]
    assert _selection(["exp6"])[3] == []
