"""Drawing a run log: :meth:`perimctl.SimulationResult.plot`, the trajectory overview, and
:meth:`~perimctl.SimulationResult.mark_swaps`, the exit-point swaps on any axes.

Examples
--------
>>> import matplotlib.pyplot as plt
>>> from perimctl.sim.result import _example_result
>>> ax = _example_result().plot()
>>> ax.get_title(), len(ax.lines)
('example (seed 0, 1 s)', 4)
>>> plt.close(ax.figure)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .result import SimulationResult

__all__: list[str] = []


def _mark_swaps(res: SimulationResult, ax: Axes, *, until: float | None = None) -> None:
    """Mark the swaps of ``res`` on ``ax`` (:meth:`SimulationResult.mark_swaps`)."""
    for sw in res.swaps:
        if (until is not None and sw.t > until + 1e-9) or sw.robot not in res.robot_names:
            continue
        k = int(np.clip(np.searchsorted(res.time, sw.t - 1e-9), 0, len(res.time) - 1))
        r = res.robot_names.index(sw.robot)
        x, y = res.poses[k, r, :2]
        col = res.robot_colours[r]
        ax.plot(x, y, "D", ms=6, mfc="none", mec=col, mew=1.5)
        ax.annotate(
            f"swap {sw.t:.1f} s",
            (x, y),
            textcoords="offset points",
            xytext=(4, -10),
            fontsize=7,
            color=col,
        )


def _plot(res: SimulationResult, ax: Axes | None = None, *, n_instants: int = 3) -> Axes:
    """The trajectory overview of ``res`` (:meth:`SimulationResult.plot`)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    snaps = [s for s in res.snapshots]
    if snaps:
        pick = np.unique(np.linspace(0, len(snaps) - 1, max(1, n_instants)).round().astype(int))
        for n, i in enumerate(pick):
            snap = snaps[i]
            alpha = 0.25 + 0.75 * (n + 1) / len(pick)
            snap.plot(
                ax, color="0.3", lw=1.0, alpha=alpha, label=f"perimeters at t = {snap.t:.0f} s"
            )
    for r in range(res.n_robots):
        col = res.robot_colours[r]
        p = res.poses[:, r]
        ax.plot(p[:, 0], p[:, 1], ls="--", lw=1.0, color=col, label=res.robot_names[r])
        x, y, th = p[-1]
        ax.plot(x, y, marker=(3, 0, math.degrees(th) - 90), ms=11, color=col, ls="none")
        ax.plot(p[0, 0], p[0, 1], marker="o", ms=4, color=col, ls="none")
    for ev in res.events:
        snap = next((s for s in snaps if s.t >= ev.t - 1e-9), None)
        if snap is None:
            continue
        for pid in ev.after:
            if pid in snap.samples:
                cx, cy = np.asarray(snap.samples[pid]).mean(axis=0)
                ax.plot(cx, cy, marker="*", ms=12, color="k", ls="none")
                ax.annotate(
                    f"{ev.kind} {ev.t:.1f} s",
                    (cx, cy),
                    textcoords="offset points",
                    xytext=(6, 6),
                    fontsize=8,
                )
    res.mark_swaps(ax)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{res.scenario} (seed {res.seed}, {res.duration:.0f} s)")
    ax.legend(loc="best", fontsize=8)
    return ax
