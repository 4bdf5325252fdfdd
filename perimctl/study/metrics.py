"""The summary metrics of one run: the columns a study records per run.

Every metric is a function of a :class:`perimctl.SimulationResult` returning one float
(NaN where it does not apply, e.g. the tracking error of a run where no robot converged),
with its meaning and its unit (:class:`Metric`; the figures' axis labels take the unit
from here).

Examples
--------
>>> import perimctl as pc
>>> from perimctl.study import METRICS, run_metrics
>>> res = pc.World.from_scenario(pc.load_scenario("single_circle")).run(duration=20.0)
>>> m = run_metrics(res)
>>> set(m) == set(METRICS), m["n_robots"], m["converged_fraction"]
(True, 1.0, 1.0)
>>> METRICS["tracking_rms_mean"].unit
'm'
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

__all__ = ["METRICS", "Metric", "run_metrics"]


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


def _idleness(res: Any, what: str) -> float:
    """A run figure of the boundary idleness log, at full precision (NaN if not measured)."""
    log = res.idleness
    if log is None:
        return float("nan")
    if what == "seen_fraction":
        return float(np.mean(log.perimeter_seen)) if log.perimeter_seen.size else float("nan")
    return float(getattr(log, what))


def _ratio(res: Any, col: int, limit: float) -> float:
    return float(np.max(np.abs(res.commands[..., col])) / limit)


class Metric(NamedTuple):
    """A per-run metric: what it means, how it is computed, its unit.

    Attributes
    ----------
    meaning : str
        One phrase, without the unit.
    function : callable(SimulationResult) -> float
    unit : str
        The unit of the value: an SI symbol (``"m"``, ``"s"``), a multiple of a
        reference quantity (``"robot radii"``, ``"× v_max"``), or ``"count"`` or
        ``"fraction"`` (from 0 to 1) for a dimensionless value.
    """

    meaning: str
    function: Callable[[Any], float]
    unit: str


#: name -> :class:`Metric` (meaning, function of a SimulationResult, unit)
METRICS: dict[str, Metric] = {
    "n_robots": Metric("robots in the team", lambda r: float(r.n_robots), "count"),
    "tracking_rms_mean": Metric(
        "mean over robots of the RMS tracking error after convergence",
        lambda r: _rms(r, "mean"),
        "m",
    ),
    "tracking_rms_max": Metric(
        "largest RMS tracking error of a robot", lambda r: _rms(r, "max"), "m"
    ),
    "converged_fraction": Metric(
        "robots that reached their reference within 0.2 m",
        lambda r: _converge(r, "fraction"),
        "fraction",
    ),
    "time_to_converge_max": Metric(
        "time until the last robot converged (NaN if one never did)",
        lambda r: _converge(r, "max"),
        "s",
    ),
    "coverage_mean": Metric(
        "mean over seconds of the fraction of perimeters with a robot tracking them",
        _coverage,
        "fraction",
    ),
    "n_events": Metric("merges and splits", lambda r: _events(r, None), "count"),
    "n_merges": Metric("merges", lambda r: _events(r, "merge"), "count"),
    "n_splits": Metric("splits", lambda r: _events(r, "split"), "count"),
    "n_swaps": Metric("exit-point swaps", lambda r: float(len(r.swaps)), "count"),
    "min_distance": Metric("smallest centre distance of two robots", _min_distance, "m"),
    "min_distance_radii": Metric(
        "smallest centre distance of two robots (>= 2: no collision)",
        lambda r: _min_distance(r) / r.robot_radius,
        "robot radii",
    ),
    "max_v_ratio": Metric(
        "largest |v| over v_max", lambda r: _ratio(r, 0, r.v_max), "\u00d7 v_max"
    ),
    "max_w_ratio": Metric(
        "largest |w| over w_max", lambda r: _ratio(r, 1, r.w_max), "\u00d7 w_max"
    ),
    "sim_duration": Metric("simulated time", lambda r: float(r.duration), "s"),
    "mean_idleness": Metric(
        "run mean boundary idleness (perimctl.sim.idleness; NaN if not measured)",
        lambda r: _idleness(r, "run_mean"),
        "s",
    ),
    "worst_idleness": Metric(
        "run worst boundary idleness (a point never seen counts from its perimeter's "
        "appearance, where summary.json has null; NaN if not measured)",
        lambda r: _idleness(r, "run_worst"),
        "s",
    ),
    "seen_fraction": Metric(
        "mean over perimeters of the fraction of the boundary ever seen (NaN if not measured)",
        lambda r: _idleness(r, "seen_fraction"),
        "fraction",
    ),
}


def run_metrics(res: Any, names: Sequence[str] | None = None) -> dict[str, float]:
    """The metrics ``names`` (default: all of :data:`METRICS`) of one run."""
    run = _Run(res)
    return {n: METRICS[n].function(run) for n in (names or METRICS)}
