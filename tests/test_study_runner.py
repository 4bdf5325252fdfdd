"""Running studies: the table, Dask workers, resuming, failures, the command line."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal

import perimctl as pc
import perimctl.study.runner as runner
from perimctl.cli import main
from perimctl.study import expand_runs, run_metrics, run_study, scenario_of, study_from_toml

TINY = """
scenarios = ["single_circle", "collision_course"]
seeds = 2
duration = 6.0
[grid]
"controller.reference_speed" = [0.25, 0.35]
"""


@pytest.fixture(scope="module")
def spec():
    return study_from_toml(TINY, source="tiny.toml", name="tiny")


@pytest.fixture(scope="module")
def local(spec, tmp_path_factory):
    return run_study(spec, tmp_path_factory.mktemp("local"), workers=0, progress=None)


def _no_wall(df):
    return df.drop(columns=["wall_s"])


def test_one_row_per_run_with_the_documented_columns(spec, local):
    t = local.table
    assert len(t) == spec.n_runs == 8 and local.ran == 8 and local.failed == 0
    assert list(t.columns) == [
        "study", "run", "run_id", "scenario", "controller.reference_speed", "seed",
        *spec.metrics, "wall_s", "status", "error",
    ]  # fmt: skip
    assert t["run"].tolist() == list(range(8)) and (t["status"] == "ok").all()
    assert_frame_equal(pd.read_parquet(local.path), t)


def test_the_table_equals_running_the_runs_directly(spec, local):
    for run in expand_runs(spec)[::3]:
        res = pc.World.from_scenario(scenario_of(run)).run()
        want = run_metrics(res, spec.metrics)
        got = local.table.loc[run.index, list(spec.metrics)].to_dict()
        for k, v in want.items():
            assert (math.isnan(v) and math.isnan(got[k])) or got[k] == v, k


@pytest.mark.parametrize("workers", [1, 2])
def test_dask_workers_give_the_same_table(spec, local, tmp_path, workers):
    res = run_study(spec, tmp_path, workers=workers, progress=None, batch_size=3)
    assert_frame_equal(_no_wall(res.table), _no_wall(local.table))


def test_an_interrupted_study_resumes_with_only_the_missing_runs(spec, local, tmp_path):
    calls = []

    def stop_after_two_batches(done, total, failed, eta):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(spec, tmp_path, workers=0, batch_size=3, progress=stop_after_two_batches)
    assert not (tmp_path / "results.parquet").exists()
    assert len(list((tmp_path / "parts").glob("part-*.parquet"))) == 2
    again = run_study(spec, tmp_path, workers=0, batch_size=3, progress=None)
    assert (again.ran, again.resumed) == (2, 6)
    assert_frame_equal(_no_wall(again.table), _no_wall(local.table))
    done = run_study(spec, tmp_path, workers=0, progress=None)
    assert (done.ran, done.resumed) == (0, 8)


def test_a_failing_run_is_a_row_not_the_end(spec, tmp_path, monkeypatch):
    real = runner.scenario_of

    def flaky(run, **kw):
        if run.seed == 1 and kw.get("check_paths") is False:
            raise RuntimeError("motor fault\nsecond line")
        return real(run, **kw)

    monkeypatch.setattr(runner, "scenario_of", flaky)
    res = run_study(spec, tmp_path, workers=0, progress=None)
    bad = res.table[res.table["seed"] == 1]
    assert res.failed == len(bad) == 4
    assert (bad["status"] == "error").all()
    assert (bad["error"] == "RuntimeError: motor fault second line").all()
    assert bad["tracking_rms_mean"].isna().all()
    assert (res.table[res.table["seed"] == 0]["status"] == "ok").all()


def test_a_folder_of_another_study_is_refused(spec, tmp_path):
    run_study(spec, tmp_path, workers=0, progress=None)
    other = study_from_toml(TINY.replace("seeds = 2", "seeds = 3"), source="tiny.toml",
                            name="tiny")  # fmt: skip
    with pytest.raises(pc.InputError, match="holds another study's table"):
        run_study(other, tmp_path, workers=0, progress=None)


def test_csv_tables(spec, local, tmp_path):
    res = run_study(spec, tmp_path, workers=0, progress=None, table_format="csv")
    back = pd.read_csv(res.path, keep_default_na=False, na_values=[""])
    assert back.shape == local.table.shape
    np.testing.assert_allclose(back["max_v_ratio"], local.table["max_v_ratio"], rtol=1e-12)


# ----------------------------------------------------------------- command line


def test_cli_runs_a_study_and_plots_it(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(TINY)
    out = tmp_path / "out"
    assert main(["study", str(study), "--out", str(out), "--workers", "0"]) == 0
    assert "8 runs (8 run now, 0 resumed, 0 failed)" in capsys.readouterr().out
    assert main(["study-plot", str(out), "--metric", "tracking_rms_mean"]) == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["controller_reference_speed.png"]


@pytest.mark.parametrize(
    ("study", "args", "match"),
    [
        ('scenarios = ["nope"]\n', [], r"scenarios\[0\]: 'nope' is neither"),
        ('scenarios = ["single_circle"]\nrepeats = 3\n', [], r"s.toml: repeats: unknown key"),
        ('scenarios = ["single_circle"]\n[grid]\n"controller.wn" = []\n', [],
         r"grid.controller.wn: must be a non-empty list"),
        ('scenarios = ["single_circle"]\n[grid]\n"controller.xi" = [3.0]\n', [],
         r"controller.xi = 3.0: controller.xi"),
        ('scenarios = ["single_circle"]\nduration = 2.0\n', ["--scheduler", "tcp://127.0.0.1:9"],
         r"--scheduler: no Dask scheduler answers at 'tcp://127.0.0.1:9'"),
    ],
)  # fmt: skip
def test_cli_bad_input_exits_2_with_one_line_and_writes_nothing(study, args, match, tmp_path,
                                                                capsys):  # fmt: skip
    (tmp_path / "s.toml").write_text(study)
    out = tmp_path / "out"
    assert main(["study", str(tmp_path / "s.toml"), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("perimctl study: error: ")
    import re

    assert re.search(match, err), err
    assert not out.exists()


def test_cli_lists_the_built_in_studies(capsys):
    assert main(["studies"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == sorted(pc.study.list_studies()) and "smoke" in names


def test_a_missing_extra_is_one_line_not_a_traceback(tmp_path, monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "pyarrow" else real(name, *a))  # fmt: skip
    (tmp_path / "s.toml").write_text('scenarios = ["single_circle"]\n')
    out = tmp_path / "out"
    assert main(["study", str(tmp_path / "s.toml"), "--out", str(out), "--workers", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("perimctl study: error: perimctl study: needs pyarrow: install the study "
                   "extra (pip install 'perimctl[study]')")  # fmt: skip
    assert not out.exists()
