"""perimctl.figures: figure names, interpolation helpers, claims, report and the driver."""

from __future__ import annotations

import json

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.figures._cli import main
from perimctl.sim.result import _example_result

EXPECTED = (
    "fig1-03b-degrees.png",
    "fig4-01-interpolation.png",
    "fig4-02-interpolation-reduced.png",
    "fig4-03-exp1-trajectories.png",
    "fig4-04-exp1-actuators.png",
    "fig4-05-exp1-tracking-errors.png",
    "fig4-06-exp2-trajectories.png",
    "fig4-07-exp2-actuators.png",
    "fig4-08-exp2-tracking-errors.png",
    "fig4-09-exp3-trajectories.png",
    "fig4-10-exp3-actuators.png",
    "fig4-11-exp3-tracking-errors.png",
    "fig4-12-exp4-trajectories.png",
    "fig4-13-exp4-actuators.png",
    "fig4-14-exp4-tracking-errors.png",
    "fig4-15-exp5-trajectories.png",
    "fig4-16-exp5-actuators.png",
    "fig4-17-exp5-tracking-errors.png",
    "fig4-18-exp6-trajectories.png",
    "fig4-19-exp6-actuators.png",
    "fig4-20-exp6-tracking-errors.png",
    "fig4-21-exp7-trajectories.png",
    "fig4-22-exp7-actuators.png",
    "fig4-23-exp7-tracking-errors.png",
    "fig4-24-coverage.png",
)


def test_figure_names_are_the_expected_list():
    assert pf.FIGURE_NAMES == EXPECTED
    assert pf.figure_names() == EXPECTED


@pytest.mark.parametrize(
    ("keys", "has_coverage"), [(["exp1"], False), (["exp3"], True), (["exp2", "exp4"], False)]
)
def test_figure_names_of_a_subset(keys, has_coverage):
    names = pf.figure_names(keys)
    assert names[:3] == EXPECTED[:3]
    assert ("fig4-24-coverage.png" in names) is has_coverage
    assert len(names) == 3 + 3 * len(keys) + has_coverage


def test_unknown_experiment_is_an_input_error():
    with pytest.raises(pc.InputError, match=r"experiment 'exp9': is unknown"):
        pf.figure_names(["exp9"])


def test_reduce_samples_keeps_order_and_is_seeded():
    p = np.c_[np.arange(40.0), np.zeros(40)]
    a = pf.reduce_samples(p, fraction=0.15, seed=7)
    assert a.shape == (34, 2)
    assert np.all(np.diff(a[:, 0]) > 0)  # ring order kept
    np.testing.assert_array_equal(a, pf.reduce_samples(p, fraction=0.15, seed=7))
    assert not np.array_equal(a, pf.reduce_samples(p, fraction=0.15, seed=8))
    with pytest.raises(pc.InputError, match="fraction"):
        pf.reduce_samples(p, fraction=1.0)


def test_timings_table_shows_thesis_and_ratio():
    row = pf.InterpolationTiming(pf.INTERPOLATION_SCENES[0], 100, 85, 0.0605, 0.0411)
    full = pf.timings_markdown([row], reduced=False).splitlines()
    red = pf.timings_markdown([row], reduced=True).splitlines()
    assert full[2] == "| Experiment 1 and 3 | 100 | 0.121 | 0.060 | 0.50 |"
    assert red[2] == "| Experiment 1 and 3 | 85 | 0.083 | 0.041 | 0.50 |"


def test_thesis_table_values():
    assert [s.thesis_full_s for s in pf.INTERPOLATION_SCENES] == [0.121, 0.112, 0.130, 0.141]
    assert [s.thesis_reduced_s for s in pf.INTERPOLATION_SCENES] == [0.083, 0.092, 0.097, 0.101]


def _synthetic(commands_scale: float = 1.0):
    """Two robots, 5 rows, two perimeters; robot 0 tracks P0 from row 1, robot 1 P1 from row 3."""
    T, R = 5, 2
    ex = _example_result()
    theta = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    ring = np.c_[np.cos(theta), np.sin(theta)]
    phase = np.array([[0, 0], [1, 0], [1, 0], [1, 1], [1, 1]], dtype=np.int8)
    assigned = np.array([[0, 1], [0, 1], [0, 1], [0, 1], [0, 0]], dtype=np.int16)
    poses = np.zeros((T, R, 3))
    poses[:, 1, 0] = 5.0
    cmd = np.zeros((T, R, 2))
    cmd[:, :, 0] = 0.4 * commands_scale
    return pc.SimulationResult(
        scenario="synthetic",
        seed=0,
        dt=1.0,
        robot_names=("red", "blue"),
        robot_colours=("red", "blue"),
        robot_radius=0.2,
        v_max=0.5,
        w_max=np.pi / 8,
        time=np.arange(T, dtype=float),
        poses=poses,
        commands=cmd,
        references=np.zeros((T, R, 5)),
        errors=np.zeros((T, R, 3)),
        assigned=assigned,
        perimeter_ids=("P0", "P1"),
        phase=phase,
        phase_names=("transit", "tracking"),
        n_perimeters=np.full(T, 2, dtype=np.int16),
        snapshots=(pc.PerimeterSnapshot(0.0, {"P0": ring}, {"P0": ring}),),
        wall_time=ex.wall_time,
    )


def test_coverage_series_counts_by_hand():
    cs = pf.coverage_series(_synthetic())
    assert cs.n_tracking.tolist() == [0, 1, 1, 2, 2]
    assert cs.n_covered.tolist() == [0, 1, 1, 2, 1]  # both on P0 in the last row
    assert cs.first_full_coverage() == 3.0


def test_panel_times_start_with_an_early_panel_then_the_events():
    res = _example_result()
    ev = (pc.EventRecord(0.8, "split", ("P0",), ("P0.1", "P0.2")),)
    import dataclasses

    res = dataclasses.replace(res, events=ev)
    np.testing.assert_allclose(pf.panel_times(res, n_panels=4), [0.4, 0.8, 0.9, 1.0])
    np.testing.assert_allclose(pf.panel_times(res, n_panels=2), [0.8, 1.0])


def test_report_lists_claims_and_verdicts(tmp_path):
    run = tmp_path / "runs" / "exp1"
    run.mkdir(parents=True)
    summary = _example_result().summary()
    summary["scenario"] = "exp1_expanding"
    (run / "summary.json").write_text(json.dumps(summary))
    claim = pf.Claim("limits hold", "within", "max 0.5", "differs", "because", id="limits")
    other = pf.Claim("no collision", "none", "far apart", "not testable", "no cause", id="col")
    (run / "claims.json").write_text(json.dumps([claim.as_dict(), other.as_dict()]))
    seeds = [
        {"index": i, "seed": i, "claims": [dict(claim.as_dict(), verdict=v), other.as_dict()]}
        for i, v in enumerate(["differs", "reproduced", "reproduced"])
    ]
    (run / "seeds.json").write_text(json.dumps(seeds))
    text = pf.build_report(tmp_path)
    assert (
        "| limits hold | prediction | within | max 0.5 | **differs**: because | 2 / 3 of 3 |"
        in text
    )
    assert "| **not testable**: no cause | 0 / 0 (3 not testable) of 3 |" in text
    row = "| [exp1: expanding perimeter, severe perturbation](#exp1) | 4.2 | 0 / 0 | 0 / 0 |"
    assert row + " 0 / 1 | 1 | 3 |" in text
    assert "**Total (reference seed): 2 claims: 0 reproduced, 1 differ, 1 not testable.**" in text
    assert "## Errata" in text and "## Conventions" in text
    assert "wall time" not in text


def test_driver_writes_the_names_of_its_subset(tmp_path, capsys):
    status = main(
        [
            "--out",
            str(tmp_path),
            "--only",
            "exp5,interpolation",
            "--short",
            "4",
            "--jobs",
            "1",
            "--repeats",
            "1",
            "--seeds",
            "2",
        ]
    )
    assert status == 0
    written = tuple(sorted(p.name for p in (tmp_path / "figures").glob("*.png")))
    assert written == tuple(sorted(pf.figure_names(["exp5"])))
    summary = json.loads((tmp_path / "runs" / "exp5" / "summary.json").read_text())
    assert summary["scenario"] == "exp5_static_top" and summary["duration"] == pytest.approx(4.0)
    assert (tmp_path / "REPORT.md").read_text().startswith("# Reproduction of thesis Chapter 4")
    out, err = capsys.readouterr()
    assert "total time" in out
    assert err == ""  # stderr is not a terminal: no progress bar
    seeds = json.loads((tmp_path / "runs" / "exp5" / "seeds.json").read_text())
    assert [v["index"] for v in seeds] == [0, 1] and seeds[1]["seed"] == 5 + 1000
    assert "| job | time (s) |" in (tmp_path / "runs" / "timings.md").read_text()
    assert not list(tmp_path.rglob(".*"))  # atomic writes leave no (hidden) temp files


def test_driver_rejects_an_unknown_experiment(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--only", "exp8"]) == 2
    assert "exp8" in capsys.readouterr().err


def test_a_failed_experiment_replaces_its_old_results(tmp_path, monkeypatch, capsys):
    import perimctl.figures.seeds as seeds_mod

    run = tmp_path / "runs" / "exp2"
    run.mkdir(parents=True)
    (run / "summary.json").write_text("{}")
    (tmp_path / "figures").mkdir()
    stale = tmp_path / "figures" / "fig4-06-exp2-trajectories.png"
    stale.write_bytes(b"old")

    def boom(*args, **kwargs):
        raise pc.InputError("scenario 'exp2'", "broken on purpose")

    monkeypatch.setattr(seeds_mod, "assess_variant", boom)
    assert main(["--out", str(tmp_path), "--only", "exp2", "--jobs", "1", "--progress"]) == 1
    err = capsys.readouterr().err
    assert "exp2: FAILED" in err
    # --progress draws the bar of jobs even off a terminal: the reference run and N_SEEDS - 1
    # variants of exp2, all done
    n = pf.N_SEEDS
    assert "figures: 100%" in err and f"{n}/{n}" in err
    assert not (run / "summary.json").exists() and not stale.exists()
    (claim,) = json.loads((run / "claims.json").read_text())
    assert claim["verdict"] == "differs" and "broken on purpose" in claim["measured"]
    assert "broken on purpose" in (tmp_path / "REPORT.md").read_text()


def test_experiment_workers_run_numba_kernels_on_one_thread():
    import numba

    from perimctl.figures._cli import _worker_pool

    default = numba.get_num_threads()
    with _worker_pool(1) as pool:
        in_worker = pool.submit(numba.get_num_threads).result()
    assert in_worker == 1
    assert numba.get_num_threads() == default  # the main process keeps numba's default


def test_claims_on_a_run_without_snapshots_say_so():
    import dataclasses

    bare = dataclasses.replace(_example_result(), snapshots=())
    with pytest.raises(ValueError, match="stored no perimeter snapshots"):
        pf.assess_experiment("exp5", bare)


@pytest.mark.parametrize(
    ("ratios", "verdict"),
    [
        ((0.7, 0.8, 0.75, 0.82), "**reproduced**"),
        ((0.7, 0.8, 0.99, 0.5), "**differs** (3 of 4 scenes)"),
    ],
)
def test_table_4_2_gain_must_show_on_every_scene(ratios, verdict):
    from perimctl.figures.report import _reduced_verdict

    rows = [{"label": f"s{i}", "full_s": 0.01, "reduced_s": 0.01 * r} for i, r in enumerate(ratios)]
    assert verdict in _reduced_verdict(rows)


def test_a_page_alone_keeps_the_experiments_report(tmp_path, monkeypatch, capsys):
    """``--only <page>`` writes the page and links it; REPORT.md's experiments stay."""
    import perimctl.figures._cli as cli_mod

    def page(out, *, duration=None):
        (out / "PAGE.md").write_text("# a page\n")

    targets = {"t:page": page, "t:link": "See [PAGE.md](PAGE.md)."}
    monkeypatch.setattr(cli_mod, "PAGE_JOBS", (("page", "t:page", "t:link", "PAGE.md"),))
    monkeypatch.setattr(cli_mod, "_target", targets.__getitem__)
    monkeypatch.setattr(cli_mod, "OPT_IN_PAGES", ("page",))
    (tmp_path / "REPORT.md").write_text("# Reproduction\n\nthe experiments' numbers\n")
    for _ in range(2):  # the link is added once
        assert main(["--out", str(tmp_path), "--only", "page", "--jobs", "1"]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert text == "# Reproduction\n\nthe experiments' numbers\n\nSee [PAGE.md](PAGE.md).\n"
    assert (tmp_path / "PAGE.md").exists()
    assert cli_mod._selection(None)[3] == []  # an opt-in page is not in the default set
