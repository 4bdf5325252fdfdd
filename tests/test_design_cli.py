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


def test_missing_argument_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["design", "--xi", "0.7"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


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
