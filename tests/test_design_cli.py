"""The ``perimctl design`` command (perimctl.control._cli)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from perimctl.cli import main

ARGS = ["design", "--xi", "0.7", "--wn", "1.0", "--vd", "0.4", "--wd", "0.1"]


def test_json_output(capsys):
    assert main([*ARGS, "--json"]) == 0
    out = capsys.readouterr().out
    assert len(out.strip().splitlines()) == 1
    d = json.loads(out)
    assert {"k1", "k2", "k3", "desired_poles", "eigenvalues", "margin", "checks"} <= d.keys()
    assert_allclose([d["k1"], d["k2"], d["k3"]], [1.4, 0.99 / 0.4, 1.4], rtol=1e-12)
    wdamp = np.sqrt(1 - 0.49)
    expected = [[-1.4, 0.0], [-0.7, -wdamp], [-0.7, wdamp]]
    assert_allclose(d["desired_poles"], expected, atol=1e-12)
    assert_allclose(d["eigenvalues"], expected, atol=1e-9)
    assert_allclose(d["margin"], 0.7, rtol=1e-9)
    assert d["checks"] and all(v is True for v in d["checks"].values())


def test_text_output(capsys):
    assert main(ARGS) == 0
    out = capsys.readouterr().out
    assert "k1=1.4 k2=2.475 k3=1.4" in out
    assert "stability margin: 0.7" in out
    assert "FAIL" not in out and out.count("PASS") >= 6


@pytest.mark.parametrize(
    "argv,match",
    [
        (["design", "--xi", "1.0", "--vd", "0.4", "--wd", "0.1"], "xi: must lie in (0, 1)"),
        (["design", "--xi", "0", "--vd", "0.4", "--wd", "0.1"], "xi: must lie in (0, 1)"),
        (["design", "--wn", "0.2", "--vd", "0.4", "--wd", "-0.3"], "wn: 0.2 must exceed"),
        (["design", "--wn", "0.1", "--vd", "0.4", "--wd", "0.1"], "wn: 0.1 must exceed"),
        (["design", "--vd", "0", "--wd", "0.1"], "vd: must be non-zero"),
        (["design", "--vd", "nan", "--wd", "0.1"], "vd: must be finite"),
    ],
)
def test_invalid_parameters_exit_2_with_one_line(capsys, argv, match):
    assert main([*argv, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("perimctl design: error: ")
    assert match in lines[0]


@pytest.mark.parametrize("given", [["--vd", "0.4"], ["--wd", "0.1"]])
def test_half_an_operating_point_exits_2(capsys, given):
    assert main(["design", "--xi", "0.7", *given]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--vd/--wd: give both" in err[0]


def test_no_arguments_design_the_thesis_unicycle_over_its_envelope(capsys):
    # what `design` alone prints is the --model unicycle design with the thesis's limits
    assert main(["design", "--json", "--no-simulate"]) == 0
    bare = json.loads(capsys.readouterr().out)
    assert main(["design", "--model", "unicycle", "--v-max", "0.5", "--w-max",
                 str(np.pi / 8), "--json", "--no-simulate"]) == 0  # fmt: skip
    explicit = json.loads(capsys.readouterr().out)
    assert bare == explicit
    assert bare["model"] == "unicycle" and all(bare["checks"].values())
    # the thesis's gains (Eq. 3.21): k1 = k3 = 2 xi wn at the default xi = 0.7, wn = 1
    K = np.asarray(bare["gains_at"]["K"])
    assert_allclose([K[0, 0], K[1, 2]], [1.4, 1.4], rtol=1e-12)


def test_console_script_subprocess():
    exe = Path(sys.executable).with_name("perimctl")
    assert exe.exists(), exe
    ok = subprocess.run([str(exe), *ARGS, "--json"], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert_allclose(json.loads(ok.stdout)["k2"], 2.475, rtol=1e-12)
    bad = subprocess.run([str(exe), "design", "--xi", "1.5", "--vd", "0.4", "--wd", "0.1"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert bad.returncode == 2
    expected = "perimctl design: error: xi: must lie in (0, 1) (Eq. 3.17), got 1.5"
    assert bad.stderr.strip() == expected


def test_model_drone_json_alone(capsys):
    assert main(["design", "--model", "drone", "--nodes", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["model"] == "drone" and d["method"] == "control.place"
    assert {"poles", "gains_at", "margins", "checks", "decay_rates"} <= d.keys()
    assert d["checks"] and all(v is True for v in d["checks"].values())
    assert_allclose(d["margins"]["stability_margin_nodes"], 0.7, rtol=1e-9)
    for r in d["decay_rates"]:
        assert abs(r["measured"] - 0.7) <= 0.07


def test_model_car_wheelbase(capsys):
    assert main(["design", "--model", "car", "--wheelbase", "0.4", "--nodes", "4",
                 "--no-simulate", "--json"]) == 0  # fmt: skip
    d = json.loads(capsys.readouterr().out)
    assert d["states"] == ["x", "y", "theta", "delta"] and len(d["poles"]) == 4
    assert all(d["checks"].values()) and "decay_rate_matches" not in d["checks"]


def test_model_unicycle_closed_form(capsys):
    assert main(["design", "--model", "unicycle", "--nodes", "3", "--no-simulate", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "closed form" and set(d["closed_form"]) == {"k1", "k2"}
    s = d["gains_at"]["s"]
    assert_allclose(d["gains_at"]["K"], [[1.4, 0, 0], [0, 1.0 / s, 1.4]], rtol=1e-12)


@pytest.mark.parametrize(
    "argv,match",
    [
        (["--model", "unicycle", "--wheelbase", "0.3"], "wheelbase: is not a parameter"),
        (["--model", "car", "--steer-max", "2"], "--steer-max: must be a finite number in [0.01"),
        (["--model", "drone", "--nodes", "1"], "--nodes: must be an integer in [2, 101]"),
        (["--wheelbase", "0.3"], "--wheelbase: needs --model"),
        (["--model", "drone", "--vd", "0.3"], "--vd/--wd: apply without --model"),
        (["--vd", "0.4", "--wd", "0.0", "--wn", "1e200"], "wn: must lie in [0.01, 100]"),
        (["--vd", "1e-300", "--wd", "0.0"], "vd: |v_d| must lie in [0.001, 100]"),
        (["--vd", "1e-3", "--wd", "0.0", "--wn", "100"], "vd: with wn = 100 rad/s"),
    ],
)
def test_bad_parameters_exit_2_one_line(capsys, argv, match):
    assert main(["design", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err and "Traceback" not in err


@pytest.mark.parametrize(
    "argv,option",
    [
        # model parameters: checked before any design
        (["--model", "drone", "--v-max", "1e300"], "--v-max"),
        (["--model", "unicycle", "--v-max", "1e300"], "--v-max"),
        (["--model", "car", "--v-max", "-1"], "--v-max"),
        (["--model", "unicycle", "--v-max", "nan"], "--v-max"),
        (["--model", "unicycle", "--w-max", "inf"], "--w-max"),
        (["--model", "unicycle", "--w-max", "1e-300"], "--w-max"),
        (["--model", "drone", "--lag", "1e300"], "--lag"),
        (["--model", "drone", "--lag", "1e-300"], "--lag"),
        (["--model", "drone", "--lag", "-0.1"], "--lag"),
        (["--model", "car", "--wheelbase", "1e-300"], "--wheelbase"),
        (["--model", "car", "--wheelbase", "1e300"], "--wheelbase"),
        (["--model", "car", "--steer-max", "1.5707"], "--steer-max"),
        (["--model", "car", "--steer-max", "0"], "--steer-max"),
        (["--model", "car", "--steer-rate-max", "1e300"], "--steer-rate-max"),
        (["--model", "car", "--steer-rate-max", "nan"], "--steer-rate-max"),
        # envelope options: checked before any design
        (["--model", "car", "--kappa-max", "1e300"], "--kappa-max"),
        (["--model", "car", "--kappa-max", "-1"], "--kappa-max"),
        (["--model", "unicycle", "--s-min", "1e-300"], "--s-min"),
        (["--model", "unicycle", "--s-min", "0.6"], "--s-min"),
        (["--model", "unicycle", "--s-max", "1e300"], "--s-max"),
        (["--model", "drone", "--s-max", "-1"], "--s-max"),  # (was named --s-min)
        (["--model", "drone", "--wn", "1e300"], "--wn"),
        (["--model", "drone", "--wn", "1e-300"], "--wn"),
        (["--model", "drone", "--xi", "1"], "--xi"),
        (["--model", "drone", "--nodes", "1000"], "--nodes"),
        # inside the bounds, the numerics fail: one line naming the options given
        (["--model", "unicycle", "--xi", "1e-300", "--nodes", "2"], "--xi"),
        (["--model", "car", "--wheelbase", "0.01", "--kappa-max", "100", "--nodes", "2"],
         "--wheelbase/--kappa-max"),
    ],
)
def test_model_malformed_input_one_line_naming_the_option(capsys, argv, option):
    assert main(["design", *argv, "--no-simulate", "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err  # no warning, no traceback: stderr is the one line
    assert lines[0].startswith("perimctl design: error: "), lines[0]
    named = lines[0].removeprefix("perimctl design: error: ").split(": ")[0].split("/")
    assert set(option.split("/")) <= set(named), lines[0]


def test_model_the_car_cannot_follow_is_a_failed_check_not_an_error(capsys):
    # a curvature the car cannot follow: its loop runs off in the simulated check, which
    # reports the growth as a negative rate (the integrator's failure was an exit-2 line)
    assert main(["design", "--model", "car", "--kappa-max", "100", "--nodes", "2", "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.err == ""
    d = json.loads(captured.out)
    assert d["checks"]["decay_rate_matches"] is False and d["checks"]["controllable"] is True
    assert min(r["measured"] for r in d["decay_rates"]) < 0.0


def test_model_lagged_drone_with_a_short_lag_is_controllable(capsys):
    # a 1 ms lag was refused as "not controllable (rank 2 < 4)": the Kalman matrix of the
    # unscaled pair spans 1e3 .. 1e12; the design now runs and its checks speak
    argv = ["design", "--model", "drone", "--lag", "0.001", "--wn", "0.01", "--nodes", "2"]
    assert main([*argv, "--no-simulate", "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["checks"]["controllable"] is True and d["checks"]["poles_match"] is True


def _run_cli(*argv: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """``perimctl design ARGV`` in a subprocess; the timeout only guards against a hang
    (the cases below ran for minutes before the fix), it is not a timing claim."""
    exe = Path(sys.executable).with_name("perimctl")
    return subprocess.run([str(exe), "design", *argv], capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


@pytest.mark.parametrize(
    "argv",
    [
        # ran for more than 200 s in the simulated check (the rounding floor of F at 100 m/s)
        ["--model", "drone", "--v-max", "100", "--kappa-max", "100"],
        ["--model", "unicycle", "--v-max", "1000", "--w-max", "100", "--kappa-max", "0.1"],
        ["--model", "car", "--v-max", "100"],
    ],
)
def test_model_huge_envelopes_finish_in_bounded_time(argv):
    proc = _run_cli(*argv, "--json")
    assert proc.returncode == 1, proc.stderr  # checks fail; nothing is printed on stderr
    assert proc.stderr == ""
    d = json.loads(proc.stdout)
    assert d["checks"]["controllable"] is True and not all(d["checks"].values())


@pytest.mark.parametrize("xi", ["0.009"])
def test_model_damping_the_simulated_check_cannot_resolve_is_one_line_before_any_work(xi):
    proc = _run_cli("--model", "drone", "--xi", xi)
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("perimctl design: error: --xi: ")
    assert "too lightly damped for the simulated decay check" in lines[0]
    assert "xi >= 0.0095" in lines[0]
    # without the simulated check the same design runs (its checks fail: margins)
    ok = _run_cli("--model", "drone", "--xi", xi, "--nodes", "2", "--no-simulate", "--json")
    assert ok.returncode == 1 and ok.stderr == ""
    assert json.loads(ok.stdout)["checks"]["poles_match"] is True
