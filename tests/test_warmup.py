"""perimctl.warmup / ``perimctl warmup``: every kernel compiled ahead of the first run."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

import perimctl as pc
from perimctl._kernels._inventory import entry_kernels, kernels
from perimctl.cli import main


def test_the_inventory_lists_every_kernel_module_and_its_entries() -> None:
    every = kernels()
    entries = entry_kernels()
    modules = {name.split(".")[0] for name in every}
    assert {"team", "refit", "frames", "avoidance", "motion", "power"} <= modules
    assert set(entries) < set(every)
    # an entry is called from Python: the team step is; the frame of one sample is not
    assert "team.team_step" in entries and "frames._frame_at" not in entries


def test_a_partial_warmup_says_what_it_did_not_reach() -> None:
    # the swap's length bound is called only by the api part: in a fresh process, a
    # warm-up without it must name the kernel (the report is measured, not assumed)
    code = textwrap.dedent(
        """
        import json, perimctl as pc
        r = pc.warmup(scenarios=["single_circle"], duration=0.5, api=False)
        print(json.dumps(r.uncompiled))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    missing = json.loads(out.stdout.splitlines()[-1])
    assert "allocation.control_polygon_length" in missing
    assert "control._k2_many" in missing


@pytest.mark.slow
def test_warmup_reaches_every_kernel_and_long_runs_compile_nothing_new() -> None:
    # in a fresh process (nothing compiled or loaded yet): warm up, then run scenes through
    # merges, splits, patrol laps and hazard-aware transit; no kernel may meet a new
    # argument type signature
    code = textwrap.dedent(
        """
        import json, perimctl as pc
        from perimctl._kernels._inventory import kernels
        r = pc.warmup()
        print(json.dumps([r.uncompiled, r.compiled, r.scenarios]))
        def sigs():
            return {(k, str(s)) for k, d in kernels().items() for s in d.signatures}
        before = sigs()
        for name, duration in [("exp7_dynamic_multi", None), ("exp7_mixed", 100.0),
                               ("transit_ring_gap", None), ("patrol_2x6", 120.0)]:
            pc.World.from_scenario(pc.load_scenario(name)).run(duration=duration)
        print(json.dumps(sorted(k for k, _ in sigs() - before)))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=900
    )
    uncompiled, compiled, scenarios = json.loads(out.stdout.splitlines()[-2])
    assert uncompiled == []
    assert set(compiled) == set(entry_kernels())
    assert tuple(scenarios) == tuple(pc.list_scenarios())
    assert json.loads(out.stdout.splitlines()[-1]) == []


def test_warmup_cli_prints_one_report_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["warmup", "--duration", "0.2", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("perimctl warmup: ") and out.count("\n") == 1
    assert err == ""


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "inf"])
def test_warmup_rejects_a_bad_duration(bad: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["warmup", "--duration", bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "duration" in err


def test_warmup_rejects_an_unknown_scenario() -> None:
    with pytest.raises(pc.PerimctlError, match="no_such_scene"):
        pc.warmup(scenarios=["no_such_scene"])
