"""The summary metrics of one run: the columns a study records per run.

Every metric is a function of a :class:`perimctl.SimulationResult` returning one float
(NaN where it does not apply, e.g. the tracking error of a run where no robot converged).

Examples
--------
>>> import perimctl as pc
>>> from perimctl.study import METRICS, run_metrics
>>> res = pc.World(pc.load_scenario("single_circle")).run(duration=20.0)
>>> m = run_metrics(res)
>>> set(m) == set(METRICS), m["n_robots"], m["converged_fraction"]
(True, 1.0, 1.0)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["METRICS", "run_metrics"]


class _Run:
    """A result with its summary computed once (the metrics share it)."""

    def __init__(self, res: Any) -> None:
        self.res = res
        self.summary = res.summary()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.res, name)


def _summary_robots(res: Any) -> list[dict[str, Any]]:
    return res.summary["robots"]


def _rms(res: Any, how: str) -> float:
    vals = [r["rms_tracking_error"] for r in _summary_robots(res)]
    vals = [v for v in vals if v is not None]
    if not vals:
        return float("nan")
    return float(np.mean(vals) if how == "mean" else np.max(vals))


def _converge(res: Any, how: str) -> float:
    t = [r["time_to_converge"] for r in _summary_robots(res)]
    if how == "fraction":
        return float(np.mean([x is not None for x in t]))
    return float(max(t)) if t and all(x is not None for x in t) else float("nan")


def _coverage(res: Any) -> float:
    cov = res.summary["coverage"]
    fr = [c["n_covered"] / c["n_perimeters"] for c in cov if c["n_perimeters"] > 0]
    return float(np.mean(fr)) if fr else float("nan")


def _events(res: Any, kind: str | None) -> float:
    return float(sum(1 for e in res.events if kind is None or e.kind == kind))


def _min_distance(res: Any) -> float:
    return float(res.interrobot_distance().min()) if res.n_robots > 1 else float("nan")


def _ratio(res: Any, col: int, limit: float) -> float:
    return float(np.max(np.abs(res.commands[..., col])) / limit)


#: name -> (meaning, function of a SimulationResult)
METRICS: dict[str, tuple[str, Callable[[Any], float]]] = {
    "n_robots": ("robots in the team", lambda r: float(r.n_robots)),
    "tracking_rms_mean": (
        "mean over robots of the RMS tracking error after convergence (m)",
        lambda r: _rms(r, "mean"),
    ),
    "tracking_rms_max": ("largest RMS tracking error of a robot (m)", lambda r: _rms(r, "max")),
    "converged_fraction": (
        "robots that reached their reference within 0.2 m",
        lambda r: _converge(r, "fraction"),
    ),
    "time_to_converge_max": (
        "time until the last robot converged (s; NaN if one never did)",
        lambda r: _converge(r, "max"),
    ),
    "coverage_mean": (
        "mean over seconds of the fraction of perimeters with a robot tracking them",
        _coverage,
    ),
    "n_events": ("merges and splits", lambda r: _events(r, None)),
    "n_merges": ("merges", lambda r: _events(r, "merge")),
    "n_splits": ("splits", lambda r: _events(r, "split")),
    "n_swaps": ("exit-point swaps", lambda r: float(len(r.swaps))),
    "min_distance": ("smallest centre distance of two robots (m)", _min_distance),
    "min_distance_radii": (
        "smallest centre distance in robot radii (>= 2: no collision)",
        lambda r: _min_distance(r) / r.robot_radius,
    ),
    "max_v_ratio": ("largest |v| over v_max", lambda r: _ratio(r, 0, r.v_max)),
    "max_w_ratio": ("largest |w| over w_max", lambda r: _ratio(r, 1, r.w_max)),
    "sim_duration": ("simulated time (s)", lambda r: float(r.duration)),
    "mean_idleness": (
        "run mean boundary idleness (s; perimctl.sim.idleness; NaN if not measured)",
        lambda r: float(r.summary.get("mean_idleness", float("nan"))),
    ),
    "worst_idleness": (
        "run worst boundary idleness (s; NaN if not measured)",
        lambda r: float(r.summary.get("worst_idleness", float("nan"))),
    ),
    "seen_fraction": (
        "mean over perimeters of the fraction of the boundary ever seen (NaN if not measured)",
        lambda r: float(np.mean([p["seen_fraction"] for p in r.summary["perimeters"]]))
        if r.summary.get("perimeters") else float("nan"),
    ),
}


def run_metrics(res: Any, names: Sequence[str] | None = None) -> dict[str, float]:
    """The metrics ``names`` (default: all of :data:`METRICS`) of one run."""
    run = _Run(res)
    return {n: METRICS[n][1](run) for n in (names or METRICS)}
