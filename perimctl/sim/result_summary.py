"""The summary of a run log (``summary.json``): what :meth:`perimctl.SimulationResult.summary`
computes from the arrays, its rounded JSON form (:meth:`~perimctl.SimulationResult.json_summary`)
and :data:`SUMMARY_KEYS`, every key it writes with its unit and meaning.

The user guide's page *summary.json* is :data:`SUMMARY_KEYS` as a table
(``tests/test_summary.py`` checks that the two agree).

Examples
--------
>>> from perimctl.sim.result import _example_result
>>> from perimctl.sim.result_summary import SUMMARY_KEYS
>>> s = _example_result().summary()
>>> s["robots"][0]["time_to_converge"], SUMMARY_KEYS["robots[].time_to_converge"][0]
(None, 's')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .result import SimulationResult

__all__ = ["CONVERGENCE_RADIUS", "SUMMARY_DIGITS", "SUMMARY_KEYS"]

#: Position error (m) below which a tracking robot counts as converged (summary).
CONVERGENCE_RADIUS = 0.2

#: Significant digits of the floats written to ``summary.json``
#: (:meth:`SimulationResult.json_summary`; the in-memory summary keeps full precision).
SUMMARY_DIGITS = 6

#: Every key path of the run summary: ``path -> (unit, meaning)``.
#:
#: A path joins the keys of nested objects with ``.``; ``[]`` stands for every element of a
#: list of objects. The unit is ``""`` for text, flags, ids and containers; ``"count"`` and
#: ``"fraction"`` (0 to 1) are dimensionless. ``null`` (None) means "does not apply" as the
#: meaning says. The user guide's page *summary.json* is this table (tests/test_summary.py
#: checks that the two agree and that every key a run writes is here).
#:
#: :meta hide-value:
SUMMARY_KEYS: dict[str, tuple[str, str]] = {
    "scenario": ("", "scenario name"),
    "seed": ("", "random seed of the run"),
    "duration": ("s", "simulated time covered"),
    "dt": ("s", "simulation step"),
    "wall_time_s": ("s", "wall-clock time the run took"),
    "steps_per_second": (
        "steps/s", "simulation steps per wall-clock second; null if the wall time is 0"),
    "min_interrobot_distance": (
        "m", "smallest centre distance of two robots over the run; null with one robot"),
    "robot_radius": ("m", "robot radius of the run"),
    "robots": ("", "one object per robot, in team order"),
    "robots[].name": ("", "robot name"),
    "robots[].inputs": (
        "", "names of the two command components, in order: the vehicle model's input "
        "names (unicycle v, w; car v, sigma; drone vx, vy)"),
    "robots[].max_abs_v": (
        "m/s", "largest absolute commanded speed v (unicycle, car)"),
    "robots[].max_abs_w": ("rad/s", "largest absolute commanded turn rate w (unicycle)"),
    "robots[].max_abs_sigma": (
        "rad/s", "largest absolute commanded steering rate sigma (car)"),
    "robots[].max_abs_vx": (
        "m/s", "largest absolute commanded velocity component vx, world frame (drone)"),
    "robots[].max_abs_vy": (
        "m/s", "largest absolute commanded velocity component vy, world frame (drone)"),
    "robots[].time_to_converge": (
        "s", f"first time the robot is tracking with position error below "
        f"{CONVERGENCE_RADIUS:g} m; null if never"),
    "robots[].rms_tracking_error": (
        "m", "RMS position error over the tracking steps from convergence on; null if the "
        "robot never converged"),
    "robots[].final_perimeter": ("", "id of the perimeter assigned at the end; null if none"),
    "robots[].model": ("", "vehicle model: unicycle, drone, car or a custom model's kind"),
    "robots[].limits": ("", "actuator limits of the vehicle model, by name"),
    "robots[].limits.v_max": ("m/s", "speed limit"),
    "robots[].limits.w_max": ("rad/s", "turn-rate limit (unicycle)"),
    "robots[].limits.lag": ("s", "velocity time constant (drone; 0: none)"),
    "robots[].limits.wheelbase": ("m", "wheelbase (car)"),
    "robots[].limits.steer_max": ("rad", "steering-angle limit (car)"),
    "robots[].limits.steer_rate_max": ("rad/s", "steering-rate limit (car)"),
    "robots[].radius": ("m", "footprint radius"),
    "robots[].hazard_exposure_s": (
        "s", "time with the footprint inside a region other than the assigned perimeter's; "
        "null if not recorded"),
    "robots[].hazard_exposure_m": (
        "m", "path driven with the footprint so; null if not recorded"),
    "robots[].hazard_exposure_transit_s": (
        "s", "the part of hazard_exposure_s in transit, in regions the robot entered "
        "(without time_leaving_s); null if not recorded"),
    "robots[].transit_time_s": ("s", "time in transit"),
    "robots[].started_inside": (
        "", "true if the robot starts the run exposed; null if not recorded"),
    "robots[].time_leaving_s": (
        "s", "exposure time getting out of a region at the start of a transit that starts "
        "exposed (at the start, or sent away from the perimeter it tracked); null if not "
        "recorded"),
    "events": ("", "merges and splits, in time order"),
    "events[].t": ("s", "time of the event"),
    "events[].kind": ("", "merge or split"),
    "events[].before": ("", "ids of the perimeters that disappeared"),
    "events[].after": ("", "ids of the perimeters that replaced them"),
    "coverage": ("", "one object per simulated second"),
    "coverage[].t": ("s", "time of the sample (the step nearest the whole second)"),
    "coverage[].n_perimeters": ("count", "perimeters in existence"),
    "coverage[].n_covered": ("count", "perimeters with at least one robot tracking them"),
    "coverage[].n_tracking": ("count", "robots tracking"),
    "perimeters": (
        "", "boundary idleness of every perimeter that existed, in order of appearance "
        "(this key and the next ones up to idleness.series[].fresh_fraction only when "
        "idleness is measured)"),
    "perimeters[].name": ("", "perimeter id"),
    "perimeters[].length": ("m", "arc length at its last observation"),
    "perimeters[].mean_idleness": (
        "s", "time average over its life of the mean idleness of its points (a point never "
        "seen counts from the perimeter's appearance)"),
    "perimeters[].worst_idleness": (
        "s", "largest idleness of any of its points over its life; null if never_seen_points "
        "is not 0"),
    "perimeters[].seen_fraction": (
        "fraction", "share of its boundary points seen at least once"),
    "perimeters[].never_seen_points": (
        "count", "boundary points (of idleness.points) never seen during its life"),
    "mean_idleness": (
        "s", "mean idleness of the run: the perimeters' mean_idleness weighted by length "
        "times lifetime"),
    "worst_idleness": (
        "s", "largest worst_idleness of the perimeters; null if never_seen_points is not 0"),
    "never_seen_points": ("count", "the perimeters' never_seen_points, summed"),
    "idleness": ("", "idleness settings and time series"),
    "idleness.fov_radius": (
        "m", "field-of-view radius: a point is seen when a robot is this close"),
    "idleness.window": ("s", "the window of fresh_fraction"),
    "idleness.points": ("count", "boundary points per perimeter"),
    "idleness.series": (
        "", "one object per simulated second (the first observation at or after it)"),
    "idleness.series[].t": ("s", "observation time"),
    "idleness.series[].mean_idleness": (
        "s", "mean idleness of the boundary points in existence (a point never seen counts "
        "from its perimeter's appearance)"),
    "idleness.series[].worst_idleness": (
        "s", "largest idleness of a boundary point in existence; null while seen_fraction "
        "is below 1"),
    "idleness.series[].seen_fraction": (
        "fraction", "share of the boundary points in existence seen at least once so far"),
    "idleness.series[].fresh_fraction": (
        "fraction", "share of the boundary points in existence with idleness at most "
        "idleness.window (a point never seen counts from its perimeter's appearance)"),
    "hazard_exposure_s": ("s", "the robots' hazard_exposure_s, summed; null if not recorded"),
    "hazard_exposure_m": ("m", "the robots' hazard_exposure_m, summed; null if not recorded"),
    "hazard_exposure_transit_s": (
        "s", "the robots' hazard_exposure_transit_s, summed; null if not recorded"),
    "transit_time_s": ("s", "the robots' transit_time_s, summed"),
}  # fmt: skip


def _summary(res: SimulationResult) -> dict[str, Any]:
    """The run summary of ``res`` at full precision (:meth:`SimulationResult.summary`)."""
    T, R = res.assigned.shape
    steps = T - 1
    tracking = (
        res.phase == res.phase_code("tracking")
        if "tracking" in res.phase_names
        else np.zeros_like(res.phase, dtype=bool)
    )
    pos_err = np.hypot(res.errors[..., 0], res.errors[..., 1])
    hazard = _hazard_summary(res)
    robots = []
    for r in range(R):
        inputs = res.input_names(r)
        peaks = {
            f"max_abs_{name}": float(np.max(np.abs(res.commands[:, r, i]))) if T else 0.0
            for i, name in enumerate(inputs)
        }
        ok = tracking[:, r] & (pos_err[:, r] < CONVERGENCE_RADIUS)
        if ok.any():
            k0 = int(np.argmax(ok))
            sel = tracking[k0:, r]
            e = pos_err[k0:, r][sel]
            t_conv: float | None = float(res.time[k0])
            rms: float | None = float(np.sqrt(np.mean(e**2)))
        else:
            t_conv = rms = None
        robots.append(
            {
                "name": res.robot_names[r],
                "inputs": list(inputs),
                **peaks,
                "time_to_converge": t_conv,
                "rms_tracking_error": rms,
                "final_perimeter": res.assigned_id(T - 1, r) if T else None,
                **(res.robot_models[r] if r < len(res.robot_models) else {}),
                **hazard[r],
            }
        )
    dmin = float(res.interrobot_distance().min()) if R > 1 and T else None
    totals = {
        k: (None if any(h[k] is None for h in hazard) else float(sum(h[k] for h in hazard)))
        for k in ("hazard_exposure_s", "hazard_exposure_m", "hazard_exposure_transit_s",
                  "transit_time_s")
    }  # fmt: skip
    coverage = []
    if T:
        seconds = np.arange(0.0, res.duration + 0.5 * res.dt, 1.0)
        idx = np.clip(np.searchsorted(res.time, res.time[0] + seconds - 0.5 * res.dt), 0, T - 1)
        for k in idx:
            on = res.assigned[k][tracking[k] & (res.assigned[k] >= 0)]
            coverage.append(
                {
                    "t": float(res.time[k]),
                    "n_perimeters": int(res.n_perimeters[k]),
                    "n_covered": int(np.unique(on).size),
                    "n_tracking": int(tracking[k].sum()),
                }
            )
    return {
        "scenario": res.scenario,
        "seed": int(res.seed),
        "duration": res.duration,
        "dt": float(res.dt),
        "wall_time_s": float(res.wall_time),
        "steps_per_second": float(steps / res.wall_time) if res.wall_time > 0 else None,
        "min_interrobot_distance": dmin,
        "robot_radius": float(res.robot_radius),
        "robots": robots,
        "events": [e.as_dict() for e in res.events],
        "coverage": coverage,
        **({} if res.idleness is None else res.idleness.summary()),
        **totals,
    }


def _hazard_summary(res: SimulationResult) -> list[dict[str, Any]]:
    """Per robot: exposure (s, m; all rows and entered in transit), transit time, leaving."""
    from .exposure import exposure_totals, leaving_rows

    T, R = res.assigned.shape
    transit = (
        res.phase == res.phase_code("transit")
        if "transit" in res.phase_names
        else np.zeros((T, R), dtype=bool)
    )
    n_transit = transit[:-1].sum(axis=0) if T else np.zeros(R, dtype=int)
    out = []
    if res.hazard is None or T == 0:
        for r in range(R):
            out.append({
                "hazard_exposure_s": None, "hazard_exposure_m": None,
                "hazard_exposure_transit_s": None,
                "transit_time_s": float(n_transit[r] * res.dt),
                "started_inside": None, "time_leaving_s": None,
            })  # fmt: skip
        return out
    h = res.hazard
    leaving = leaving_rows(h, transit)
    sec, met = exposure_totals(h, res.poses, res.dt)
    sec_t, _ = exposure_totals(h, res.poses, res.dt, mask=transit & ~leaving)
    sec_l, _ = exposure_totals(h, res.poses, res.dt, mask=leaving)
    for r in range(R):
        out.append(
            {
                "hazard_exposure_s": float(sec[r]),
                "hazard_exposure_m": float(met[r]),
                "hazard_exposure_transit_s": float(sec_t[r]),
                "transit_time_s": float(n_transit[r] * res.dt),
                "started_inside": bool(h[0, r]),
                "time_leaving_s": float(sec_l[r]),
            }
        )
    return out


def _json_ready(obj: Any, digits: int | None) -> Any:
    """``obj`` with floats rounded to ``digits`` significant digits (non-finite: None)."""
    if obj is None or isinstance(obj, str | bool):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        x = float(obj)
        if not math.isfinite(x):
            return None
        return x if digits is None else float(f"{x:.{digits}g}")
    if isinstance(obj, Mapping):
        return {str(k): _json_ready(v, digits) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [_json_ready(v, digits) for v in obj]
    raise TypeError(f"{type(obj).__name__} in a summary is not JSON data")


def _key_paths(obj: Any, prefix: str = "") -> set[str]:
    """Every key path of a summary in the notation of :data:`SUMMARY_KEYS`."""
    out: set[str] = set()
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            out |= {path} | _key_paths(v, path)
    elif isinstance(obj, list | tuple):
        for v in obj:
            if isinstance(v, Mapping):
                out |= _key_paths(v, f"{prefix}[]")
    return out


def _keys_table() -> str:
    """:data:`SUMMARY_KEYS` as the Markdown table of the user guide's page."""
    lines = ["| key | unit | meaning |", "|---|---|---|"]
    for path, (unit, meaning) in SUMMARY_KEYS.items():
        lines.append(f"| `{path}` | {unit or '-'} | {meaning} |")
    return "\n".join(lines) + "\n"
