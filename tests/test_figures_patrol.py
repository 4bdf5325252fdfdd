"""The patrol report page (perimctl.figures.patrol) from a study table."""

import pandas as pd
import pytest

from perimctl.figures import patrol


def _table():
    rows = []
    for ratio, scen in ((0.25, "random_2x8"), (2.0, "random_16x8")):
        for strat in ("greedy", "patrol_tour"):
            for spacing in (False, True):
                for seed in range(2):
                    worst = 240.0 if (ratio < 1 and strat == "greedy") else 100.0 + seed
                    rows.append({"scenario": scen, "allocation.strategy": strat,
                                 "allocation.spacing": spacing, "seed": seed,
                                 "worst_idleness": worst - 10.0 * spacing,
                                 "mean_idleness": worst / 3, "seen_fraction": 0.5,
                                 "status": "ok"})  # fmt: skip
    rows.append({**rows[0], "status": "error", "worst_idleness": float("nan")})
    return pd.DataFrame(rows)


def test_aggregate_groups_by_ratio_strategy_and_spacing():
    agg = patrol.aggregate(_table())
    assert len(agg) == 2 * 2 * 2 and set(agg["n"]) == {2}  # the failed run is left out
    r = agg[(agg.ratio == 2.0) & (agg["allocation.strategy"] == "patrol_tour")
            & agg["allocation.spacing"]].iloc[0]  # fmt: skip
    assert r.worst_mean == pytest.approx(90.5) and r.worst_min == 90.0 and r.worst_max == 91.0


def test_page_and_figure(tmp_path, monkeypatch):
    monkeypatch.setattr(patrol, "spacing_section", lambda: ["## spacing", ""])
    path = patrol.write_report(_table(), tmp_path, source="test")
    text = path.read_text()
    assert (tmp_path / "figures" / "patrol-idleness.png").stat().st_size > 0
    assert "| 0.25 | greedy | no | 240.0 (240.0-240.0)" in text
    assert "* 0.25: patrol_tour, 90.5 s" in text  # the lowest worst idleness below ratio 1
    with pytest.raises(ValueError, match="random"):
        patrol.aggregate(_table().assign(scenario="exp3_split"))


def test_cli_without_a_table(tmp_path, capsys):
    assert patrol.main([str(tmp_path)]) == 2
    assert "no results" in capsys.readouterr().out
