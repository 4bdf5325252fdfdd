"""The collision study: no avoidance, the potential field and the CBF filter in crowds.

Four collision-avoidance variants drive the same dense *crossing scenes* (same start poses,
same reassignments, paired by seed):

``"none"``
    no avoidance (``World(avoidance=None)``);
``"field"``
    the thesis's potential field and Algorithm 6's slowing rule alone
    (``AvoidanceConfig(safety=False)``);
``"field+safety"``
    the same with the proven clearance layer and the right-hand rule (the default
    :class:`perimctl.AvoidanceConfig`);
``"cbf"``
    the sparse CBF quadratic-program safety filter (the default :class:`perimctl.CBFConfig`;
    :mod:`perimctl.navigation.cbf`).

The study runs each variant on every crossing scene of a few team sizes and seeds
(:func:`run_avoidance_study`) and tabulates, plots and judges the runs
(:class:`AvoidanceStudy`). Its parts are modules of their own:

* :mod:`~perimctl.figures.ctrl_avoidance_scene` -- the crossing scene
  (:func:`crossing_scene`, :class:`CrossingScene`);
* :mod:`~perimctl.figures.ctrl_avoidance_measure` -- one run of a scene with one variant
  and its measures (:func:`run_scene`, :func:`count_collisions`);
* :mod:`~perimctl.figures.ctrl_avoidance_cost` -- the CBF filter's cost per step and its
  share of a simulator step (:func:`run_filter_cost`).

This module re-exports their public names.

Examples
--------
A run of one scene with no avoidance: the crowd collides.

>>> from perimctl.figures.ctrl_avoidance import crossing_scene, run_scene
>>> scene = crossing_scene(8, seed=0)
>>> scene.home.tolist(), round(scene.density, 4)
([0, 1, 2, 3, 0, 1, 2, 3], 0.0677)
>>> row = run_scene("none", scene, duration=30.0)
>>> row["collisions"] > 0, row["min_distance"] < 0.4
(True, True)
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from .ctrl_avoidance_cost import FilterCost, run_filter_cost
from .ctrl_avoidance_measure import VARIANTS, CollisionCount, count_collisions, run_scene
from .ctrl_avoidance_scene import (
    DT,
    PERIOD,
    START_SEPARATION,
    CrossingScene,
    _int_in,
    _positive_number,
    crossing_scene,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "DENSITIES",
    "START_SEPARATION",
    "VARIANTS",
    "AvoidanceStudy",
    "CollisionCount",
    "CrossingScene",
    "FilterCost",
    "count_collisions",
    "crossing_scene",
    "run_avoidance_study",
    "run_filter_cost",
    "run_scene",
]

#: Team sizes of the full study (same scene box: the density grows with them).
DENSITIES: tuple[int, ...] = (4, 8, 16, 32)

FULL_DURATION = 300.0  #: s per run of the full study (5 periods)
QUICK_DURATION = 40.0  #: s per run of the quick study
QUICK_DENSITIES: tuple[int, ...] = (16,)
QUICK_SEEDS = 2
FULL_SEEDS = 10


def _job(args: tuple[str, int, int, float, float]) -> dict[str, Any]:
    variant, n, seed, duration, period = args
    return run_scene(variant, crossing_scene(n, seed), duration=duration, period=period)


# ------------------------------------------------------------------------- the study ----

_TABLE = (
    "variant", "robots", "seed", "density", "duration_s", "collisions", "contact_s",
    "min_distance", "infeasible", "fallback", "demand_w", "demand_v", "arrived", "arrival_s",
    "tracking", "mean_speed", "peak_centre_density",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class AvoidanceStudy:
    """The runs of :func:`run_avoidance_study` (see the module notes).

    Attributes
    ----------
    rows : tuple of dict
        One per run (variant, team size, seed), the columns of :meth:`to_dataframe`.
    densities : tuple of int
        Team sizes.
    seeds : int
        Seeds per team size (0 .. seeds - 1).
    duration, period : float
        Simulated seconds per run and between reassignments.
    quick : bool
    run_wall_s : tuple of float
        Wall time of each run (s; not part of the table: it varies).
    wall_time : float
        Wall time of the whole study (s).
    jobs : int
        Worker processes used (1: in this process).
    """

    rows: tuple[dict[str, Any], ...] = field(repr=False)
    densities: tuple[int, ...]
    seeds: int
    duration: float
    period: float
    quick: bool
    run_wall_s: tuple[float, ...] = field(repr=False)
    wall_time: float
    jobs: int

    def to_dataframe(self) -> Any:
        """One row per run (pandas DataFrame; deterministic: no wall times)."""
        import pandas as pd

        return pd.DataFrame([{k: r[k] for k in _TABLE} for r in self.rows], columns=list(_TABLE))

    def summary(self) -> Any:
        """One row per variant and team size: totals, worst cases and means over the seeds."""
        import pandas as pd

        df = self.to_dataframe()
        out = []
        for (variant, robots), g in df.groupby(["variant", "robots"], sort=False):
            out.append(
                {
                    "variant": variant,
                    "robots": int(robots),
                    "density": float(g["density"].iloc[0]),
                    "runs": len(g),
                    "simulated_s": float(g["duration_s"].sum()),
                    "collisions": int(g["collisions"].sum()),
                    "runs_colliding": int((g["collisions"] > 0).sum()),
                    "collisions_per_run": float(g["collisions"].mean()),
                    "contact_s": float(g["contact_s"].sum()),
                    "min_distance": float(g["min_distance"].min()),
                    "median_min_distance": float(g["min_distance"].median()),
                    "infeasible": float(g["infeasible"].mean()),
                    "fallback": float(g["fallback"].mean()),
                    "demand_w": float(g["demand_w"].mean()),
                    "demand_v": float(g["demand_v"].mean()),
                    "arrived": float(g["arrived"].mean()),
                    "arrival_s": float(g["arrival_s"].median()),
                    "tracking": float(g["tracking"].mean()),
                    "mean_speed": float(g["mean_speed"].mean()),
                    "peak_centre_density": float(g["peak_centre_density"].max()),
                }
            )
        return pd.DataFrame(out)

    def verdicts(self) -> dict[str, Any]:
        """The measured verdicts.

        Returns
        -------
        dict
            ``scenes``: the (team size, seed) scenes run; ``none_colliding``: team size ->
            seeds whose run without avoidance collides; ``dense_enough``: whether that is
            every team size; ``cbf_failures``: the scenes where no avoidance collides and
            the CBF run collides too; ``cbf_safe``: no such scene and at least one scene
            where no avoidance collides; ``field_colliding`` and ``safety_colliding``: the
            scenes where the potential field without (with) its safety layer collides.
        """
        by = {(r["variant"], r["robots"], r["seed"]): r for r in self.rows}
        scenes = sorted({(r["robots"], r["seed"]) for r in self.rows})

        def colliding(variant: str) -> list[tuple[int, int]]:
            return [s for s in scenes if (variant, *s) in by and by[(variant, *s)]["collisions"]]

        none = colliding("none")
        cbf = set(colliding("cbf"))
        per_size = {n: [s for m, s in none if m == n] for n in self.densities}
        return {
            "scenes": scenes,
            "none_colliding": per_size,
            "dense_enough": all(per_size[n] for n in self.densities),
            "cbf_failures": [s for s in none if s in cbf],
            "cbf_safe": bool(none) and not any(s in cbf for s in none),
            "field_colliding": colliding("field"),
            "safety_colliding": colliding("field+safety"),
        }

    def plot(self, ax: Axes | Sequence[Axes] | None = None) -> tuple[Axes, Axes]:
        """Collisions per run and the smallest distance against density, per variant.

        Parameters
        ----------
        ax : Axes, pair of Axes or None
            Two axes (collisions, distance); one axes: collisions on it, distance on its
            twin (dashed); None: a new figure (never shown; the caller saves it).

        Returns
        -------
        (Axes, Axes)
            Collision and distance axes.
        """
        twin = False
        if ax is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(10, 4), layout="constrained")
            a_col, a_dist = fig.subplots(1, 2)
        elif isinstance(ax, Sequence):
            a_col, a_dist = ax
        else:
            a_col, a_dist, twin = ax, ax.twinx(), True
        s = self.summary()
        for c, variant in enumerate(VARIANTS):
            g = s[s["variant"] == variant]
            if g.empty:
                continue
            style: dict[str, Any] = {"color": f"C{c}", "label": variant, "ms": 9 - 2 * c}
            a_col.plot(g["density"], g["collisions_per_run"], "o-", **style)
            a_dist.plot(g["density"], g["min_distance"], "s--" if twin else "s-", **style)
        a_col.set_yscale("symlog", linthresh=1.0)
        a_col.set_xlabel("robots per m$^2$ of the scene box")
        a_col.set_ylabel("collisions per run (pair entries into d < 2r)")
        a_col.legend(fontsize=8)
        a_dist.axhline(0.4, color="0.4", lw=0.8, ls=":")
        a_dist.set_xlabel("robots per m$^2$ of the scene box")
        a_dist.set_ylabel("smallest pair distance over the seeds (m)")
        if not twin:
            a_dist.legend(fontsize=8)
        return a_col, a_dist

    def markdown(self) -> str:
        """A report section: method, the table per variant and team size, the verdicts."""
        s = self.summary()
        v = self.verdicts()
        per_variant = s.groupby("variant", sort=False)["simulated_s"].sum()
        sim = ", ".join(f"{k} {per_variant[k]:.0f} s" for k in VARIANTS if k in per_variant)
        lines = [
            "## Collision avoidance in crowds: none, potential field, CBF filter",
            "",
            "Four static circles (radius 1.5 m) on the corners of a square, 5 m from the scene "
            "centre; robot `i` starts on a ring 1.8 m around circle `i mod 4` (random rotation, "
            f"jitter, headings; bodies at least {START_SEPARATION} m apart). At t = 0 and every "
            f"{self.period:g} s every robot is sent to the circle diagonally opposite its last "
            "target, so all transits cross the centre together and a quarter of the team "
            "converges on each circle. Density: robots per m^2 of the scene box (118.2 m^2). "
            f"{self.seeds} seeds (start poses) per team size, {self.duration:g} s per run, "
            f"dt = {DT} s; simulated per variant: {sim}. A collision is a pair entry into "
            "contact (body distance below 2 r = 0.4 m at a logged row, not at the row before); "
            "`demand w`/`demand v`: fraction of settled tracking robot-steps (> 5 s since "
            "entering) whose controller demand before saturation exceeds w_max = pi/8 "
            "rad/s / v_max = 0.5 m/s; `arrived`: fraction of robot-periods that reached "
            "their target circle; `infeasible`/`fallback`: fraction of CBF filter steps.",
            "",
            "| variant | robots | robots/m^2 | collisions (runs) | per run | contact s | min d (m) "
            "| median min d | infeasible | fallback | demand w | demand v | arrived | arrival s "
            "| tracking | mean speed | peak crowd /m^2 |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for _, r in s.iterrows():
            lines.append(
                f"| {r['variant']} | {r['robots']} | {r['density']:.3f} | {r['collisions']} "
                f"({r['runs_colliding']}/{r['runs']}) | {r['collisions_per_run']:.1f} | "
                f"{r['contact_s']:.1f} | {r['min_distance']:.3f} | "
                f"{r['median_min_distance']:.3f} | {_pct(r['infeasible'])} | "
                f"{_pct(r['fallback'])} | {_pct(r['demand_w'])} | {_pct(r['demand_v'])} | "
                f"{_pct(r['arrived'])} | {r['arrival_s']:.1f} | {_pct(r['tracking'])} | "
                f"{r['mean_speed']:.3f} | {r['peak_centre_density']:.2f} |"
            )
        lines += ["", "Verdicts (measured):", ""]
        for n in self.densities:
            hit = v["none_colliding"][n]
            note = "" if hit else " -- not dense enough: no collision to prevent"
            lines.append(
                f"* {n} robots: the run without avoidance collides in {len(hit)}/{self.seeds} "
                f"seeds{note}."
            )
        n_none = sum(len(x) for x in v["none_colliding"].values())
        if v["cbf_safe"]:
            lines.append(
                f"* CBF: **zero collisions** in all {n_none} scenes where the run without "
                "avoidance collides."
            )
        elif n_none == 0:
            lines.append("* CBF: not testable -- no scene collides without avoidance.")
        else:
            bad = ", ".join(f"{n} robots seed {k}" for n, k in v["cbf_failures"])
            lines.append(
                f"* CBF: **collides** in {len(v['cbf_failures'])} of the {n_none} scenes where "
                f"the run without avoidance collides ({bad})."
            )
        fc, sc = v["field_colliding"], v["safety_colliding"]
        lines.append(
            f"* Potential field without the safety layer: collides in {len(fc)}/"
            f"{len(v['scenes'])} scenes; with it: {len(sc)}/{len(v['scenes'])}."
        )
        arr = s.groupby("variant", sort=False)["arrived"].mean()
        spd = s.groupby("variant", sort=False)["mean_speed"].mean()
        lines.append(
            "* Frozen or moving (mean over team sizes): arrived "
            + ", ".join(f"{k} {100 * arr[k]:.0f} %" for k in VARIANTS if k in arr)
            + "; mean speed "
            + ", ".join(f"{k} {spd[k]:.3f} m/s" for k in VARIANTS if k in spd)
            + "."
        )
        lines += [
            "",
            f"Wall time of the study: {self.wall_time:.0f} s ({self.jobs} process"
            f"{'es' if self.jobs > 1 else ''}); runs {sum(self.run_wall_s):.0f} s in total.",
            "",
        ]
        return "\n".join(lines)


def run_avoidance_study(
    *,
    densities: Iterable[int] | None = None,
    seeds: int | None = None,
    duration: float | None = None,
    quick: bool = False,
    jobs: int | None = None,
    period: float = PERIOD,
    variants: Iterable[str] = VARIANTS,
) -> AvoidanceStudy:
    """Run every variant on every crossing scene (team sizes x seeds).

    Parameters
    ----------
    densities : iterable of int, optional
        Team sizes (2..32) in the same scene box. Default :data:`DENSITIES` (quick:
        ``(16,)``).
    seeds : int, optional
        Seeds per team size (start poses ``0 .. seeds - 1``; default 10, quick: 2).
    duration : float, optional
        Simulated seconds per run (default 300 s, quick: 40 s): the full study simulates
        4 x 10 x 300 s = 12 000 s per variant.
    quick : bool
        The small defaults above (for tests).
    jobs : int, optional
        Worker processes (:class:`concurrent.futures.ProcessPoolExecutor`); 1 runs in this
        process. Default: 1 when quick, else ``min(2, cpu count)``.
    period : float
        Seconds between two reassignments (default 60 s).
    variants : iterable of str
        A subset of :data:`VARIANTS` (default all).

    Returns
    -------
    AvoidanceStudy

    Raises
    ------
    InputError
        On a bad argument (one line naming it).

    Examples
    --------
    >>> from perimctl.figures.ctrl_avoidance import run_avoidance_study
    >>> run_avoidance_study(seeds=0)
    Traceback (most recent call last):
    ...
    perimctl.errors.InputError: seeds: must be an integer in 1..1000, got 0
    """
    if not isinstance(quick, bool):
        raise InputError("quick", f"must be True or False, got {quick!r}")
    if densities is None:
        sizes = QUICK_DENSITIES if quick else DENSITIES
    else:
        if isinstance(densities, str | bytes) or not isinstance(densities, Iterable):
            raise InputError("densities", f"must be team sizes (integers), got {densities!r}")
        sizes = tuple(_int_in("densities", n, 2, 32) for n in densities)
        if not sizes or len(set(sizes)) != len(sizes):
            raise InputError("densities", f"must be distinct team sizes, got {sizes!r}")
    n_seeds = (QUICK_SEEDS if quick else FULL_SEEDS) if seeds is None else seeds
    n_seeds = _int_in("seeds", n_seeds, 1, 1000)
    dur = (QUICK_DURATION if quick else FULL_DURATION) if duration is None else duration
    dur = _positive_number("duration", dur)
    per = _positive_number("period", period)
    if isinstance(variants, str) or not isinstance(variants, Iterable):
        raise InputError("variants", f"must be a sequence of variant names, got {variants!r}")
    names = tuple(variants)
    for v in names:
        if v not in VARIANTS:
            raise InputError(
                "variants", f"must be among {', '.join(map(repr, VARIANTS))}, got {v!r}"
            )
    if not names:
        raise InputError("variants", "must name at least one variant")
    n_jobs = (1 if quick else min(2, os.cpu_count() or 1)) if jobs is None else jobs
    n_jobs = _int_in("jobs", n_jobs, 1, 64)
    crossing_scene(max(sizes), 0)  # (validates before any run)
    _check_steps(dur, per)
    tasks = [
        (v, n, s, dur, per) for v in VARIANTS if v in names for n in sizes for s in range(n_seeds)
    ]
    t0 = time.perf_counter()
    if n_jobs == 1:
        rows = [_job(t) for t in tasks]
    else:  # the CBF runs and the large teams first (they take longest)
        order = sorted(range(len(tasks)), key=lambda i: (tasks[i][0] != "cbf", -tasks[i][1]))
        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            done = dict(zip(order, pool.map(_job, [tasks[i] for i in order]), strict=True))
        rows = [done[i] for i in range(len(tasks))]
    wall = time.perf_counter() - t0
    return AvoidanceStudy(
        rows=tuple({k: r[k] for k in _TABLE} for r in rows),
        densities=sizes,
        seeds=n_seeds,
        duration=dur,
        period=per,
        quick=quick,
        run_wall_s=tuple(float(r["wall_s"]) for r in rows),
        wall_time=wall,
        jobs=n_jobs,
    )


# --------------------------------------------------------------------------- helpers ----


def _pct(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:.1f} %"


def _check_steps(duration: float, period: float) -> None:
    for name, x in (("duration", duration), ("period", period)):
        k = round(x / DT)
        if k < 1 or abs(k * DT - x) > 1e-9 * max(1.0, x):
            raise InputError(name, f"{x:g} s must be a whole number (>= 1) of steps dt = {DT} s")


def main(argv: list[str] | None = None) -> int:
    """``python -m perimctl.figures.ctrl_avoidance [--quick] [--cost] [--jobs N]``."""
    import argparse

    ap = argparse.ArgumentParser(description="The collision study (and the filter's cost).")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--cost", action="store_true", help="also time the filter (run_filter_cost)")
    ap.add_argument("--plot", default=None, help="write the study's figure to this file")
    ap.add_argument("--json", default=None, help="write the runs and the costs to this file")
    args = ap.parse_args(argv)
    study = run_avoidance_study(quick=args.quick, jobs=args.jobs)
    print(study.markdown(), flush=True)
    doc: dict[str, Any] = {"runs": list(study.rows), "wall_time_s": study.wall_time}
    if args.plot:
        from matplotlib.figure import Figure

        fig = study.plot()[0].figure
        if isinstance(fig, Figure):
            fig.savefig(args.plot, dpi=120)
    if args.cost:
        cost = run_filter_cost()
        print(cost.markdown(), flush=True)
        doc["filter_cost"] = {"rows": list(cost.rows), "world": cost.world}
    if args.json:
        import json

        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=1, default=float)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
