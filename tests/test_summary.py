"""summary.json: every key documented (with its unit), command peaks by input name,
explicit "never seen", floats rounded when written."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.cli import main
from perimctl.sim.result import (
    SUMMARY_DIGITS,
    SUMMARY_KEYS,
    _example_result,
    _key_paths,
    _keys_table,
)

ROOT = Path(__file__).parents[1]
PAGE = ROOT / "docs" / "guide" / "summary.md"

#: built-in scenarios and durations (s) that together write every key: unicycles, a
#: patrol with perimeters never seen, cars, drones, a mixed team, a split (events)
RUNS = {
    "single_circle": 5.0,
    "patrol_2x6": 5.0,
    "exp7_cars": 2.0,
    "exp7_drones": 2.0,
    "exp7_mixed": 2.0,
    "split_demo": 12.5,
}


def _file_summary(res):
    """What the CLI writes to summary.json, read back."""
    return json.loads(json.dumps(res.json_summary(), indent=2, allow_nan=False))


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name, duration in RUNS.items():
        sc = pc.load_scenario(name).with_overrides(duration=duration)
        out[name] = pc.World.from_scenario(sc).run()
    return out


def _floats(obj):
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _floats(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _floats(v)


def test_every_key_of_the_built_in_runs_is_documented_and_every_documented_key_is_written(
    runs,
):
    seen: set[str] = set()
    for name, res in runs.items():
        paths = _key_paths(_file_summary(res))
        assert not paths - set(SUMMARY_KEYS), f"{name}: undocumented {paths - set(SUMMARY_KEYS)}"
        seen |= paths
    assert not set(SUMMARY_KEYS) - seen, f"documented, never written: {set(SUMMARY_KEYS) - seen}"
    assert runs["split_demo"].events  # the events[] keys came from a real event


def test_the_guide_page_is_the_table_of_summary_keys():
    text = PAGE.read_text(encoding="utf-8")
    m = re.search(r"^% begin summary-keys\n(.*?)^% end summary-keys$", text, re.S | re.M)
    assert m, "docs/guide/summary.md lost its '% begin/end summary-keys' markers"
    assert m.group(1) == _keys_table(), (
        "docs/guide/summary.md is not SUMMARY_KEYS: paste the output of "
        "python -c \"from perimctl.sim.result import _keys_table; print(_keys_table(), end='')\""
    )
    assert "guide/summary" in (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    units = {u for u, _ in SUMMARY_KEYS.values()}
    assert units <= {"", "s", "m", "m/s", "rad", "rad/s", "steps/s", "count", "fraction"}


@pytest.mark.parametrize(
    "vehicle",
    [pc.Unicycle(), pc.Car(), pc.Drone(), (pc.Unicycle(), pc.Car(), pc.Drone(lag=0.2))],
    ids=["unicycle", "car", "drone", "mixed"],
)
def test_command_peaks_are_keyed_by_the_vehicles_input_names(vehicle):
    poses = [[6.0, 0.0, 0.0], [-6.0, 0.0, 0.0], [0.0, 6.0, 0.0]]
    if isinstance(vehicle, tuple):
        vehicles, team = list(vehicle), pc.Team.mixed(poses, list(vehicle))
    else:
        vehicles, team = [vehicle] * 2, pc.Team(poses[:2], vehicle=vehicle)
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    hz = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=math.pi)
    res = pc.World(hz, team, dt=0.05).run(duration=4.0)
    s = res.summary()
    for r, (v, rob) in enumerate(zip(vehicles, s["robots"], strict=True)):
        names = tuple(v.input_names)
        assert rob["inputs"] == list(names) and res.input_names(r) == names
        peaks = {k: rob[k] for k in rob if k.startswith("max_abs_")}
        assert set(peaks) == {f"max_abs_{n}" for n in names}
        want = [np.abs(res.commands[:, r, i]).max() for i in range(2)]
        assert_allclose([peaks[f"max_abs_{n}"] for n in names], want, rtol=0, atol=0)
        assert max(want) > 0
    if isinstance(vehicles[0], pc.Unicycle):
        assert {"max_abs_v", "max_abs_w"} <= set(s["robots"][0])  # the thesis's names kept
    car = [rob for v, rob in zip(vehicles, s["robots"], strict=True) if isinstance(v, pc.Car)]
    for rob in car:  # the steering rate is no longer reported as a turn rate
        assert "max_abs_w" not in rob and rob["max_abs_sigma"] <= rob["limits"]["steer_rate_max"]


def test_input_names_of_models_without_a_built_in_name():
    from dataclasses import replace

    res = _example_result()
    custom = replace(res, robot_models=({"model": "Hovercraft", "limits": {}, "radius": 0.2},))
    assert custom.input_names(0) == ("u1", "u2")
    assert {"max_abs_u1", "max_abs_u2"} <= set(custom.summary()["robots"][0])
    named = replace(res, robot_models=({"model": "Hovercraft", "inputs": ["thrust", "yaw"]},))
    rob = named.summary()["robots"][0]
    assert rob["inputs"] == ["thrust", "yaw"] and {"max_abs_thrust", "max_abs_yaw"} <= set(rob)


def test_never_seen_is_explicit(runs):
    s = _file_summary(runs["patrol_2x6"])
    pts = s["idleness"]["points"]
    never = [p for p in s["perimeters"] if p["seen_fraction"] == 0.0]
    assert never  # 5 s: two robots have not reached every perimeter
    for p in s["perimeters"]:
        assert p["never_seen_points"] == round((1 - p["seen_fraction"]) * pts)
        assert (p["worst_idleness"] is None) == (p["never_seen_points"] > 0)
    assert all(p["never_seen_points"] == pts for p in never)
    assert s["never_seen_points"] == sum(p["never_seen_points"] for p in s["perimeters"])
    assert s["worst_idleness"] is None
    log = runs["patrol_2x6"].idleness
    assert log.run_worst == pytest.approx(5.0)  # the log and the studies keep the number
    series = s["idleness"]["series"]
    assert series[0]["seen_fraction"] < 1 and series[0]["worst_idleness"] is None
    assert all(0 <= e["seen_fraction"] <= 1 and 0 <= e["fresh_fraction"] <= 1 for e in series)
    assert [e["seen_fraction"] for e in series] == sorted(e["seen_fraction"] for e in series)


def test_a_perimeter_seen_everywhere_has_a_worst_idleness():
    sc = pc.load_scenario("single_circle").with_overrides(duration=90.0)
    s = pc.World.from_scenario(sc).run().summary()
    (p,) = s["perimeters"]
    assert p["seen_fraction"] == 1.0 and p["never_seen_points"] == 0
    assert p["worst_idleness"] == s["worst_idleness"] and 0 < p["worst_idleness"] < 90.0
    last = s["idleness"]["series"][-1]
    assert last["seen_fraction"] == 1.0 and last["worst_idleness"] is not None


def test_floats_are_rounded_when_written_and_kept_in_memory():
    res = _example_result()
    s = res.summary()
    s["robots"][0]["rms_tracking_error"] = 11.700000000000001
    s["duration"] = np.float64(1234.56789)
    s["steps_per_second"] = float("nan")
    s["min_interrobot_distance"] = float("inf")
    s["seed"] = np.int64(3)
    s["robots"][0]["started_inside"] = np.bool_(True)
    out = res.json_summary(s)
    assert out["robots"][0]["rms_tracking_error"] == 11.7
    assert json.dumps(out["robots"][0]["rms_tracking_error"]) == "11.7"
    assert out["duration"] == 1234.57 and out["seed"] == 3 and type(out["seed"]) is int
    assert out["steps_per_second"] is None and out["min_interrobot_distance"] is None
    assert out["robots"][0]["started_inside"] is True
    json.dumps(out, allow_nan=False)
    assert s["robots"][0]["rms_tracking_error"] == 11.700000000000001  # not changed
    full = res.json_summary(s, digits=None)
    assert full["robots"][0]["rms_tracking_error"] == 11.700000000000001
    assert res.json_summary(s, digits=3)["duration"] == 1230.0
    with pytest.raises(ValueError, match="digits"):
        res.json_summary(s, digits=0)


def test_the_cli_writes_the_rounded_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "single_circle", "--duration", "3", "--out", str(out)]) == 0
    capsys.readouterr()
    text = (out / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    written = json.loads(text)
    for x in _floats(written):
        assert float(f"{x:.{SUMMARY_DIGITS}g}") == x
    assert written == _file_summary(pc.SimulationResult.load(out / "log.npz"))
