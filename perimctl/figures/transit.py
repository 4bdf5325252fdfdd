"""Hazard-aware transit beside the thesis's straight transit: ``report/TRANSIT.md``.

The thesis's robots drive straight to their entry points and, in Experiments 6 and 7,
through other perimeters on the way (its Sec. 5.2 names avoiding that as the first
future work). This module runs both experiments, and the two built-in transit scenes
(``transit_two_regions``, ``transit_ring_gap``), once with ``navigation.transit =
"straight"`` and once with ``"hazard_aware"`` (:class:`perimctl.HazardAwareTransit`) and
reports, side by side, the hazard exposure (time and path with a robot's footprint
inside a region other than its own, :mod:`perimctl.sim.exposure`; target with the
planner: zero in transit), the arrival times and the coverage. It also measures whether
robot-robot avoidance pushes robots into a region without the planner's region
constraint (:meth:`perimctl.HazardAwareTransit.keep_out`) and with it.

``python -m perimctl.figures --only transit`` writes ``TRANSIT.md``, its two figures
(``figures/transit-trajectories.png``, ``figures/transit-exposure.png``) and the numbers
(``runs/transit.json``).

Examples
--------
>>> from perimctl.figures.transit import TRANSIT_SCENARIOS
>>> TRANSIT_SCENARIOS[:2]
('exp6_static_bottom', 'exp7_dynamic_multi')
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim import SimulationResult

__all__ = [
    "TRANSIT_LINK",
    "TRANSIT_SCENARIOS",
    "TransitRun",
    "avoidance_measurement",
    "plot_transit_exposure",
    "plot_transit_trajectories",
    "run_transit_comparison",
    "transit_markdown",
    "write_transit_report",
]

#: The scenarios run both ways (Experiments 6 and 7, then the two transit scenes).
TRANSIT_SCENARIOS = (
    "exp6_static_bottom",
    "exp7_dynamic_multi",
    "transit_two_regions",
    "transit_ring_gap",
)
_MODES = ("straight", "hazard_aware")

#: One line the main report links with.
TRANSIT_LINK = (
    "Beyond the thesis: straight vs hazard-aware transit in Experiments 6 and 7 (its Sec. 5.2, "
    "first future work): [TRANSIT.md](TRANSIT.md)."
)


@dataclass(frozen=True, eq=False)
class TransitRun:
    """One scenario run with one transit mode.

    Attributes
    ----------
    scenario, transit : str
    result : SimulationResult
    n_plans : int or None
        Paths the planner planned (None: straight transit).
    reports : tuple of str
        The planner's reports as ``"robot kind target"``.
    """

    scenario: str
    transit: str
    result: SimulationResult
    n_plans: int | None
    reports: tuple[str, ...]

    def row(self) -> dict[str, Any]:
        """The table row: exposure, leaving time, arrivals, coverage."""
        res, s = self.result, self.result.summary()
        robots = s["robots"]
        arrive = _last_arrivals(res)
        cov = s["coverage"]
        frac = [c["n_covered"] / c["n_perimeters"] for c in cov if c["n_perimeters"]]
        full = next((c["t"] for c in cov if c["n_covered"] == c["n_perimeters"]), None)
        return {
            "scenario": self.scenario,
            "transit": self.transit,
            "duration_s": res.duration,
            "exposure_transit_s": s["hazard_exposure_transit_s"],
            "exposure_transit_m": float(sum(_entered_m(res, r) for r in range(res.n_robots))),
            "exposure_s": s["hazard_exposure_s"],
            "leaving_s": float(sum(r["time_leaving_s"] for r in robots)),
            "transit_s": s["transit_time_s"],
            "arrival_s": dict(zip(res.robot_names, arrive, strict=True)),
            "last_arrival_s": None if None in arrive else max(a for a in arrive if a is not None),
            "mean_coverage": float(np.mean(frac)) if frac else None,
            "all_covered_at_s": full,
            "n_plans": self.n_plans,
            "reports": list(self.reports),
        }


def _last_arrivals(res: SimulationResult) -> list[float | None]:
    """Per robot: when its last transit ended (it switched to tracking; None: never)."""
    tr, tk = res.phase_code("transit"), res.phase_code("tracking")
    out: list[float | None] = []
    for r in range(res.n_robots):
        k = np.flatnonzero((res.phase[:-1, r] == tr) & (res.phase[1:, r] == tk))
        out.append(float(res.time[k[-1] + 1]) if k.size else None)
    return out


def _entered_m(res: SimulationResult, r: int) -> float:
    """Metres robot ``r`` drove in transit inside regions it entered (not leaving)."""
    from ..sim.exposure import exposure_totals, leaving_rows

    if res.hazard is None:
        return math.nan
    transit = res.phase == res.phase_code("transit")
    mask = transit & ~leaving_rows(res.hazard, transit)
    return float(exposure_totals(res.hazard, res.poses, res.dt, mask=mask)[1][r])


def run_transit_comparison(
    scenarios: tuple[str, ...] = TRANSIT_SCENARIOS, *, duration: float | None = None
) -> list[TransitRun]:
    """Every scenario of ``scenarios`` run with straight and with hazard-aware transit.

    Parameters
    ----------
    scenarios : tuple of str
        Built-in scenario names.
    duration : float, optional
        Override of every scenario's duration (s).

    Returns
    -------
    list of TransitRun
        In the order scenario by scenario, straight first.
    """
    from ..sim import World, load_scenario

    runs = []
    for name in scenarios:
        for mode in _MODES:
            sc = load_scenario(name).with_overrides(transit=mode, duration=duration)
            world = World.from_scenario(sc)
            res = world.run()
            plan = world.transit
            reports = tuple(
                f"{res.robot_names[r.robot]} {r.kind} {r.target}"
                for r in getattr(plan, "reports", ())
            )
            runs.append(TransitRun(name, mode, res, getattr(plan, "n_plans", None), reports))
    return runs


def avoidance_measurement(duration: float = 30.0) -> dict[str, Any]:
    """Does robot-robot avoidance push robots into a region? Without and with the constraint.

    Two robots meet head-on in a 1.5 m wide corridor between two regions (each heading for
    a perimeter beyond the other end); the repulsion turns both to their right, towards a
    wall. Run with the planner whose region constraint is switched off and with the
    planner as it is.

    Returns
    -------
    dict
        Per case: entered exposure in transit (s, m), the minimum distance to the walls,
        the constraint's stops (all, and of commands avoidance had changed).
    """
    import shapely

    from ..allocation import greedy_allocation
    from ..navigation.planning import HazardAwareTransit
    from ..perimeter import Perimeter, PerimeterSet, circle
    from ..sim import Team, World

    def rect(name: str, y0: float, y1: float) -> Perimeter:
        pts = np.array([[-3.0, y0], [3.0, y0], [3.0, y1], [-3.0, y1]])
        return Perimeter(pts, name=name, degree=1)

    walls = [rect("top", 0.75, 2.0), rect("bottom", -2.0, -0.75)]
    ends = [Perimeter(circle(n=40, radius=1.0, center=(x, 0.0)), name=n, degree=5)
            for n, x in (("L", -8.0), ("R", 8.0))]  # fmt: skip
    pset = PerimeterSet([*walls, *ends], merge_distance=0.3, split_delta=0.6,
                           fov_area=math.pi)  # fmt: skip
    team = Team(np.array([[-4.5, 0, 0], [4.5, 0, math.pi], [-8.0, 2.5, 0], [8.0, -2.5, 0]]))
    want = ("R", "L", "top", "bottom")

    class Fixed:
        def allocate(self, positions: Any, perimeters: Any, *, robot_ids: Any, v_max: Any) -> Any:
            ids = [p.name for p in perimeters]
            d = np.full((len(positions), len(ids)), 1e6)
            for i, n in enumerate(want):
                d[i, ids.index(n)] = 0.0
            return greedy_allocation([p.length for p in perimeters], d, v_max=v_max,
                                        robot_ids=robot_ids, perimeter_ids=ids)  # fmt: skip

        def reallocate(self, *args: Any, **kw: Any) -> Any:
            raise RuntimeError("no events in this scene")

    class Unconstrained(HazardAwareTransit):
        def keep_out(self, poses: Any, planned: Any, adjusted: Any, **kw: Any) -> Any:
            return adjusted  # (the default hook: no region constraint)

    wall = shapely.union_all([shapely.Polygon(w.calculated_samples) for w in walls])
    out: dict[str, Any] = {"duration_s": duration, "corridor_m": 1.5}
    cases = (("without constraint", Unconstrained), ("with constraint", HazardAwareTransit))
    for label, cls in cases:
        plan = cls(clearance=0.3, tolerance=0.04)
        res = World(pset, team, transit=plan, allocation=Fixed()).run(duration=duration)
        s = res.summary()
        d = shapely.distance(wall, shapely.points(res.poses[:, :2, :2].reshape(-1, 2)))
        out[label] = {
            "exposure_transit_s": s["hazard_exposure_transit_s"],
            "exposure_transit_m": float(_entered_m(res, 0) + _entered_m(res, 1)),
            "min_wall_distance_m": float(d.min()),
            "robot_radius_m": res.robot_radius,
            "stops": plan.n_kept_out if cls is HazardAwareTransit else 0,
            "stops_of_avoided_commands": (
                plan.n_kept_out_avoidance if cls is HazardAwareTransit else 0
            ),
            "arrival_s": [s["robots"][0]["time_to_converge"], s["robots"][1]["time_to_converge"]],
            "min_interrobot_distance_m": s["min_interrobot_distance"],
        }
    return out


def plot_transit_trajectories(runs: list[TransitRun]) -> Figure:
    """One panel per run: perimeters, robot paths; exposed stretches drawn thick."""
    import matplotlib.pyplot as plt

    n = len(runs)
    cols = 2
    fig, axes = plt.subplots((n + 1) // cols, cols, figsize=(10, 4.6 * ((n + 1) // cols)),
                             squeeze=False)  # fmt: skip
    for ax, run in zip(axes.flat, runs, strict=False):
        res = run.result
        for snap in (res.snapshots[0], res.snapshots[-1]):
            snap.plot(ax, color="0.55" if snap is res.snapshots[0] else "tab:blue", lw=0.9)
        for r in range(res.n_robots):
            col = res.robot_colours[r]
            p = res.poses[:, r, :2]
            ax.plot(p[:, 0], p[:, 1], ls="--", lw=0.9, color=col)
            ax.plot(p[0, 0], p[0, 1], "o", ms=3, color=col)
            if res.hazard is not None and res.hazard[:, r].any():
                hot = np.where(res.hazard[:, r], p[:, 1], np.nan)
                ax.plot(p[:, 0], hot, lw=3.0, color=col, alpha=0.6)
        s = res.summary()
        ax.set_title(f"{run.scenario}, {run.transit}: exposure in transit "
                     f"{s['hazard_exposure_transit_s']:.1f} s", fontsize=9)  # fmt: skip
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Straight vs hazard-aware transit (thick: footprint inside another region)",
                 fontsize=10)  # fmt: skip
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.98))
    return fig


def plot_transit_exposure(runs: list[TransitRun]) -> Figure:
    """Per robot: entered exposure in transit and arrival time, straight vs planner."""
    import matplotlib.pyplot as plt

    by: dict[str, dict[str, TransitRun]] = {}
    for run in runs:
        by.setdefault(run.scenario, {})[run.transit] = run
    names = list(by)
    fig, axes = plt.subplots(2, len(names), figsize=(3.2 * len(names), 5.6), squeeze=False)
    for j, name in enumerate(names):
        for i in range(2):
            ax = axes[i, j]
            for m, mode in enumerate(_MODES):
                got = by[name].get(mode)
                if got is None:
                    continue
                rob = got.result.summary()["robots"]
                raw = (
                    [r["hazard_exposure_transit_s"] for r in rob] if i == 0
                    else _last_arrivals(got.result)
                )  # fmt: skip
                vals = [np.nan if v is None else v for v in raw]
                x = np.arange(len(rob)) + (m - 0.5) * 0.38
                ax.bar(x, vals, width=0.38, label=mode, color=("tab:red", "tab:green")[m])
                ax.set_xticks(np.arange(len(rob)), [r["name"] for r in rob], fontsize=7,
                              rotation=30)  # fmt: skip
            ax.set_ylabel("exposure in transit (s)" if i == 0 else "last transit ends (s)",
                          fontsize=8)  # fmt: skip
            if i == 0:
                ax.set_title(name, fontsize=9)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _fmt(x: Any, spec: str = ".1f") -> str:
    return "-" if x is None else format(x, spec)


def transit_markdown(rows: list[dict[str, Any]], avoidance: dict[str, Any]) -> str:
    """The text of ``TRANSIT.md`` from the table rows and the avoidance measurement."""
    lines = [
        "# Hazard-aware transit beside the thesis's straight transit",
        "",
        "Generated by `python -m perimctl.figures --only transit` "
        "(`perimctl/figures/transit.py`); do not edit by hand. Each scenario runs with "
        '`navigation.transit = "straight"` (the thesis: straight to the entry point) and '
        '`"hazard_aware"` (`perimctl.HazardAwareTransit`: shortest paths keeping '
        "robot radius + 0.15 m from every other region, replanned as the regions move, "
        "allocation by planned path length). *Exposure in transit* is the time (and path) "
        "a robot in transit has its footprint (a disc of its radius) inside a region other "
        "than its target that it entered; *leaving* is the time a transit that starts "
        "inside a region (a reallocated robot leaving the band of the perimeter it "
        "tracked) takes to get out. Arrival is when a robot's last transit ends (it "
        "switches to tracking its perimeter); coverage is the mean over the run "
        "(sampled every second) of the fraction of perimeters with a robot tracking them.",
        "",
        "![trajectories](figures/transit-trajectories.png)",
        "",
        "![exposure and arrival per robot](figures/transit-exposure.png)",
        "",
        "| scenario | transit | exposure in transit s (m) | leaving s | transit s (all robots) "
        "| last arrival s | mean coverage | all covered at s | plans | planner reports |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['transit']} | {_fmt(r['exposure_transit_s'])} "
            f"({_fmt(r['exposure_transit_m'], '.2f')}) | {_fmt(r['leaving_s'])} | "
            f"{_fmt(r['transit_s'])} | {_fmt(r['last_arrival_s'], '.2f')} | "
            f"{_fmt(r['mean_coverage'], '.3f')} | {_fmt(r['all_covered_at_s'])} | "
            f"{'-' if r['n_plans'] is None else r['n_plans']} | "
            f"{'; '.join(r['reports']) or '-'} |"
        )
    lines += ["", "End of each robot's last transit (s):", ""]
    lines.append("| scenario | transit | " + " | ".join(rows[0]["arrival_s"]) + " |")
    lines.append("|---|---|" + "---|" * len(rows[0]["arrival_s"]))
    for r in rows:
        if list(r["arrival_s"]) != list(rows[0]["arrival_s"]):
            continue
        times = " | ".join(_fmt(v, ".2f") for v in r["arrival_s"].values())
        lines.append(f"| {r['scenario']} | {r['transit']} | {times} |")
    a0, a1 = avoidance["without constraint"], avoidance["with constraint"]
    lines += [
        "",
        "## Avoidance and the regions",
        "",
        f"Two robots meet head-on in a {avoidance['corridor_m']} m wide corridor between two "
        f"regions (robot radius {a0['robot_radius_m']} m), both with the planner, "
        f"{avoidance['duration_s']:.0f} s. The potential-field repulsion turns both to "
        "their right, towards a wall. (Neither pair gets past the other within the run in "
        "either case: a head-on deadlock of the avoidance itself, not of the constraint.)",
        "",
        "| | exposure in transit s (m) | min distance to a wall m | stops of the constraint "
        "(of avoided commands) | arrival s (-: not within the run) | "
        "min inter-robot distance m |",
        "|---|---|---|---|---|---|",
    ]
    for label, a in (("without the region constraint", a0), ("with it", a1)):
        lines.append(
            f"| {label} | {_fmt(a['exposure_transit_s'], '.2f')} "
            f"({_fmt(a['exposure_transit_m'], '.3f')}) | {a['min_wall_distance_m']:.3f} | "
            f"{a['stops']} ({a['stops_of_avoided_commands']}) | "
            f"{', '.join(_fmt(v, '.2f') for v in a['arrival_s'])} | "
            f"{_fmt(a['min_interrobot_distance_m'], '.3f')} |"
        )
    lines += [
        "",
        "A robot whose next step would bring its footprint into a region stops (turn rate "
        "kept) instead: `HazardAwareTransit.keep_out`, applied after collision avoidance "
        "to every robot in transit.",
        "",
    ]
    return "\n".join(lines)


def write_transit_report(out: str | os.PathLike[str], *, duration: float | None = None) -> Path:
    """Run the comparison, write ``TRANSIT.md``, its figures and ``runs/transit.json``.

    Returns
    -------
    Path
        The Markdown file written.
    """
    from ._io import save_figure, write_json, write_text

    out = Path(out)
    runs = run_transit_comparison(duration=duration)
    rows = [r.row() for r in runs]
    avoid = avoidance_measurement()
    save_figure(plot_transit_trajectories(runs), out / "figures" / "transit-trajectories.png")
    save_figure(plot_transit_exposure(runs), out / "figures" / "transit-exposure.png")
    write_json(out / "runs" / "transit.json", {"runs": rows, "avoidance": avoid})
    return write_text(out / "TRANSIT.md", transit_markdown(rows, avoid))
