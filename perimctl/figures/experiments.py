"""Running the Chapter 4 experiments and drawing their three figures each.

For every experiment the thesis shows (Sec. 4.2-4.6):

* the **trajectories** figure (Figs. 4.3, 4.6, ..., 4.21): the perimeters at
  several instants (solid; earlier instants fainter), every robot's path as a
  dashed line in its colour, the robots as triangles at the panel's instant, and
  merges/splits marked with a star at the new perimeters;
* the **actuators** figure (Figs. 4.4, 4.7, ...): ``w`` (top row) and ``v``
  (bottom row) of every robot over time with the limits drawn;
* the **tracking-error** figure (Figs. 4.5, 4.8, ...): ``e_x`` and ``e_y``
  (robot frame, Eq. 3.10) per robot; shaded where the robot is not tracking.

Event times (merge, split) are dotted vertical lines in the time plots.

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> res = _example_result()
>>> len(pf.plot_actuators(res).axes), len(pf.plot_tracking_errors(res).axes)
(2, 2)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .names import ExperimentSpec

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..sim.result import EventRecord, PerimeterSnapshot, SimulationResult

__all__ = [
    "panel_times",
    "plot_actuators",
    "plot_tracking_errors",
    "plot_trajectories",
    "run_experiment",
]

_EVENT_STYLE = MappingProxyType(
    {"merge": ("tab:purple", "merge"), "split": ("tab:orange", "split")}
)
#: Colour of the perimeters in the trajectory panels: not a robot colour (the blue robot
#: must stay visible on its perimeter).
PERIMETER_COLOUR = "darkcyan"


def event_location(res: SimulationResult, ev: EventRecord) -> np.ndarray | None:
    """Where an event happened: the junction of a merge, the cut of a split.

    The midpoint of the closest points of the perimeters that merged (in the last
    snapshot before the merge) or of the pieces of a split (in the first one after it);
    ``None`` without the snapshots.
    """
    import shapely
    from shapely.ops import nearest_points

    if ev.kind == "merge":
        snaps = [s for s in res.snapshots if s.t < ev.t - 1e-9]
        ids = ev.before
    else:
        snaps = [s for s in res.snapshots if s.t >= ev.t - 1e-6]
        ids = ev.after
    if not snaps or len(ids) < 2:
        return None
    snap = snaps[-1] if ev.kind == "merge" else snaps[0]
    rings = [np.asarray(snap.calculated[i]) for i in ids[:2] if i in snap.calculated]
    if len(rings) < 2:
        return None
    a, b = nearest_points(shapely.LinearRing(rings[0]), shapely.LinearRing(rings[1]))
    return np.array([(a.x + b.x) / 2, (a.y + b.y) / 2])


def run_experiment(
    spec: ExperimentSpec,
    *,
    duration: float | None = None,
    snapshot_interval: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Run one experiment from its built-in scenario (fixed seed) and return the result.

    Parameters
    ----------
    spec : ExperimentSpec
    duration : float, optional
        Override the scenario's duration (short mode for tests), s.
    snapshot_interval : float, optional
        Override how often the perimeters are stored (the animations use 1 s), s.
    progress : callable(k, n), optional
        Passed to :meth:`perimctl.World.run`.

    Returns
    -------
    perimctl.SimulationResult

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> res = pf.run_experiment(pf.experiment_by_key("exp5"), duration=1.0)
    >>> res.robot_names, res.duration
    (('red', 'green', 'blue', 'black'), 1.0)
    """
    from ..sim import World, load_scenario

    sc = load_scenario(spec.scenario)
    if duration is not None:
        sc = sc.with_overrides(duration=duration)
    if snapshot_interval is not None:
        if not snapshot_interval > 0:
            raise InputError("snapshot_interval", f"must be > 0, got {snapshot_interval!r}")
        sim = dataclasses.replace(sc.simulation, snapshot_interval=float(snapshot_interval))
        sc = dataclasses.replace(sc, simulation=sim)
    return World.from_scenario(sc).run(progress=progress)


def _events(res: SimulationResult) -> list[EventRecord]:
    return sorted(res.events, key=lambda e: e.t)


def panel_times(res: SimulationResult, *, n_panels: int = 3) -> tuple[float, ...]:
    """Instants of the trajectory panels: an early one, every event, then to the end.

    Without events: ``n_panels`` instants evenly spaced over ``(0, T]``. With
    events: when the first event comes after a quarter of the run, a panel at
    half its time; then every event (as many as fit), then instants evenly
    spaced between the last event and the end, the end included.

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> pf.panel_times(_example_result())
    (0.3333333333333333, 0.6666666666666666, 1.0)
    """
    T = float(res.time[-1])
    ev = list(dict.fromkeys(round(e.t, 6) for e in _events(res)))
    if not ev:
        return tuple(T * (i + 1) / n_panels for i in range(n_panels))
    head = [0.5 * ev[0]] if ev[0] > 0.25 * T and n_panels > 2 else []
    ev = ev[: max(1, n_panels - 1 - len(head))]
    rest = n_panels - len(head) - len(ev)
    last = ev[-1]
    tail = [last + (T - last) * (i + 1) / rest for i in range(rest)] if rest > 0 else []
    return tuple(head + ev + tail)


def _snapshot_at(res: SimulationResult, t: float) -> PerimeterSnapshot | None:
    """The snapshot at or right after ``t`` (the last one if none is later)."""
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    if not snaps:
        return None
    for s in snaps:
        if s.t >= t - 1e-6:
            return s
    return snaps[-1]


def _triangle(ax: Axes, pose: np.ndarray, colour: str, *, ms: float = 10.0) -> None:
    x, y, th = pose
    ax.plot(x, y, marker=(3, 0, math.degrees(th) - 90.0), ms=ms, color=colour, ls="none")


def plot_trajectories(
    res: SimulationResult, *, times: Sequence[float] | None = None, n_panels: int = 3
) -> Figure:
    """Trajectories figure: one panel per instant in ``times`` (default :func:`panel_times`).

    Each panel draws the perimeters at that instant (solid, thick, on top of the
    paths) and at the start and the previous panel instants (faint grey), every robot's
    path from the start to that instant (thin dashes, in its colour, start marked by a
    dot), the robots as triangles at that instant, the events that happened up to it (a
    star at each new perimeter, labelled with the kind and time in the nearest panel
    corner) and the exit-point swaps (an open diamond where the robot left its
    perimeter). Four panels or more, and wide scenes, go two per row.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> fig = pf.plot_trajectories(_example_result(), n_panels=2)
    >>> [ax.get_title() for ax in fig.axes]
    ['(a) t = 0.5 s', '(b) t = 1.0 s']
    """
    import matplotlib.pyplot as plt

    ts = tuple(panel_times(res, n_panels=n_panels) if times is None else times)
    n = len(ts)
    xy = res.poses[..., :2]
    lo = np.nanmin(xy.reshape(-1, 2), axis=0)
    hi = np.nanmax(xy.reshape(-1, 2), axis=0)
    for s in res.snapshots:
        for c in s.calculated.values():
            c = np.asarray(c)
            lo, hi = np.minimum(lo, c.min(axis=0)), np.maximum(hi, c.max(axis=0))
    pad = 0.05 * float(np.max(hi - lo)) + 0.5
    aspect = float((hi[0] - lo[0] + 2 * pad) / (hi[1] - lo[1] + 2 * pad))
    # wide scenes (Experiment 4) get two panels per row, so each stays readable
    # and four or more panels go two per row (small panels hide the perimeters)
    cols = 2 if (aspect > 1.5 and n > 2) or n > 3 else n
    rows = -(-n // cols)
    w = float(np.clip((6.2 if cols == 2 and aspect <= 1.5 else 4.6) * aspect, 3.2, 7.5))
    h = float(np.clip(w / aspect, 3.0, 6.4))
    fig, grid = plt.subplots(rows, cols, figsize=(w * cols + 0.6, h * rows + 1.2), squeeze=False)
    axes = grid.reshape(1, -1)
    for extra in axes[0, n:]:
        extra.set_visible(False)
    letters = "abcdefghij"
    for i, (ax, t) in enumerate(zip(axes[0], ts, strict=False)):
        k = int(np.clip(np.searchsorted(res.time, t - 1e-9), 0, len(res.time) - 1))
        for j, tp in enumerate((0.0, *ts[:i])):
            old = _snapshot_at(res, tp)
            if old is not None:
                lab = "perimeters at the start and earlier panels" if j == 0 else None
                old.plot(ax, color="0.6", alpha=0.6, lw=0.8, label=lab, zorder=2)
        snap = _snapshot_at(res, float(res.time[k]))
        if snap is not None:
            lab = f"perimeters at t = {snap.t:.1f} s"
            # on top of the paths, so a robot tracking a perimeter does not hide it
            snap.plot(ax, color=PERIMETER_COLOUR, alpha=1.0, lw=2.2, label=lab, zorder=3)
        for r in range(res.n_robots):
            col = res.robot_colours[r]
            p = res.poses[: k + 1, r]
            ax.plot(p[:, 0], p[:, 1], ls=(0, (3, 2)), lw=0.9, color=col, alpha=0.8,
                    label=res.robot_names[r], zorder=4)  # fmt: skip
            ax.plot(p[0, 0], p[0, 1], "o", ms=3, color=col, zorder=5)
            _triangle(ax, p[-1], col)
        n_lab = 0
        for ev in _events(res):
            if ev.t > res.time[k] + 1e-9:
                continue
            col, _ = _EVENT_STYLE.get(ev.kind, ("k", ev.kind))
            at = event_location(res, ev)
            if at is None:
                continue
            ax.plot(*at, marker="*", ms=13, color=col, ls="none", mec="white", mew=0.6,
                    zorder=6)  # fmt: skip
            # the label goes in the panel corner nearest the star, tied to it by a thin
            # line, so it never sits on a perimeter (a merge's junction is a waist)
            right = at[0] >= 0.5 * (lo[0] + hi[0])
            dy = 0.07 * n_lab
            up = at[1] > 0.5 * (lo[1] + hi[1])
            ax.annotate(
                f"{ev.kind} at {ev.t:.1f} s",
                tuple(at),
                xytext=(0.97 if right else 0.03, (0.96 - dy) if up else (0.04 + dy)),
                va="top" if up else "bottom",
                textcoords="axes fraction",
                ha="right" if right else "left",
                fontsize=8,
                color=col,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": col, "lw": 0.6},
                arrowprops={"arrowstyle": "-", "color": col, "lw": 0.6, "alpha": 0.6},
                zorder=7,
            )
            n_lab += 1
        res.mark_swaps(ax, until=res.time[k])
        ax.set_title(f"({letters[i]}) t = {res.time[k]:.1f} s", fontsize=10)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.grid(alpha=0.3)
    for ax in axes[0, :n]:
        ax.set_ylabel("y (m)")
    import matplotlib.lines as mlines

    handles, labels = axes[0, n - 1].get_legend_handles_labels()
    labels = [
        "perimeters at the panel instant" if lab.startswith("perimeters at t = ") else lab
        for lab in labels
    ]
    extra = [
        mlines.Line2D([], [], color="0.3", marker="o", ms=3, ls="none", label="start position"),
        mlines.Line2D([], [], color="0.3", marker=(3, 0, 0), ms=8, ls="none",
                      label="robot at the panel instant"),
    ]  # fmt: skip
    for kind, (col, _) in _EVENT_STYLE.items():
        if any(e.kind == kind for e in res.events):
            where = "junction" if kind == "merge" else "cut"
            extra.append(mlines.Line2D([], [], color=col, marker="*", ms=10, ls="none",
                                       label=f"{kind} (at the {where})"))  # fmt: skip
    if res.swaps:
        extra.append(mlines.Line2D([], [], color="0.3", marker="D", mfc="none", ls="none",
                                   label="exit-point swap"))  # fmt: skip
    handles = [*handles, *extra]
    labels = [*labels, *(h.get_label() for h in extra)]
    ncol = min(len(labels), 6, max(2, int(fig.get_figwidth() / 2.4)))
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.suptitle(
        f"{res.scenario}: perimeters (grey: start and earlier panels) and robot trajectories",
        fontsize=11,
    )
    n_leg = -(-len(labels) // ncol)
    # the suptitle takes a fixed height in inches above the panels (a fraction of the
    # figure would overlap the panel titles of a short figure)
    top = 1.0 - 0.45 / fig.get_figheight()
    bottom = min(0.3, (0.18 * n_leg + 0.15) / fig.get_figheight())
    fig.tight_layout(rect=(0, bottom, 1, top), h_pad=2.5)
    return fig


def _mark_events(ax: Axes, res: SimulationResult) -> None:
    for ev in _events(res):
        col, _ = _EVENT_STYLE.get(ev.kind, ("k", ev.kind))
        ax.axvline(ev.t, color=col, ls=":", lw=1.0)


def plot_actuators(res: SimulationResult, demand: np.ndarray | None = None) -> Figure:
    """Actuators figure: ``w`` (top row) and ``v`` (bottom row) per robot, limits dashed.

    ``demand``: what the tracking controller demanded before saturation, ``(T, R, 2)``
    (:func:`perimctl.figures.tracking_demand`, the quantity the limits verdict judges),
    drawn in grey under the applied (saturated) commands; the y range then shows how far
    it goes beyond the limits (up to three times them).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> fig = pf.plot_actuators(_example_result())
    >>> [ax.get_title() for ax in fig.axes]
    ['(a) angular velocity, r', '(b) linear velocity, r']
    """
    import matplotlib.pyplot as plt

    R = res.n_robots
    fig, axes = plt.subplots(2, R, figsize=(3.4 * R + 1, 5.6), squeeze=False, sharex=True)
    letters = "abcdefghijklmnop"
    for r in range(R):
        col, name = res.robot_colours[r], res.robot_names[r]
        for row, (j, lim, what, unit) in enumerate(
            ((1, res.w_max, "angular", "rad/s"), (0, res.v_max, "linear", "m/s"))
        ):
            ax = axes[row, r]
            top = 1.25 * lim
            if demand is not None:
                d = demand[:, r, j]
                ax.plot(res.time, d, color="0.6", lw=0.7, label="demand (before saturation)")
                if np.isfinite(d).any():
                    top = max(top, min(3 * lim, 1.05 * float(np.nanmax(np.abs(d)))))
            ax.plot(res.time, res.commands[:, r, j], color=col, lw=0.8, label="applied")
            for s in (1, -1):
                ax.axhline(s * lim, color="0.4", ls="--", lw=0.8)
            _mark_events(ax, res)
            ax.set_ylim(-top, top)
            if demand is not None and r == 0 and row == 0:
                ax.legend(fontsize=6, loc="lower left")
            ax.set_title(f"({letters[row * R + r]}) {what} velocity, {name}", fontsize=9)
            ax.set_ylabel(f"{'w' if j else 'v'} ({unit})", fontsize=8)
            ax.tick_params(labelsize=7)
            if row == 1:
                ax.set_xlabel("t (s)", fontsize=8)
    fig.suptitle(
        f"{res.scenario}: control actions (limits |v| <= {res.v_max:g} m/s, "
        f"|w| <= {res.w_max:.4g} rad/s dashed)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _shade_not_tracking(ax: Axes, res: SimulationResult, r: int) -> None:
    if "tracking" not in res.phase_names:
        return
    off = res.phase[:, r] != res.phase_code("tracking")
    if not off.any():
        return
    edges = np.flatnonzero(np.diff(np.r_[0, off.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        t1 = res.time[min(b, len(res.time) - 1)]
        ax.axvspan(res.time[a], t1, color="0.85", lw=0)


def plot_tracking_errors(res: SimulationResult, *, clip: float = 2.0) -> Figure:
    """Tracking-error figure: ``e_x`` and ``e_y`` (Eq. 3.10) per robot, one row each.

    Grey bands mark the time a robot is not tracking (transit/idle), when the
    error is measured to a goal rather than to a reference on the curve; the
    vertical axis is limited to ``+-clip`` m so the tracking part stays readable,
    and a panel whose error goes beyond says so (the range it reaches) in its corner.
    Event lines (merge, split) and the grey band are in the legend.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> fig = pf.plot_tracking_errors(_example_result())
    >>> fig.axes[1].get_title()
    '(b) tracking error in y, r'
    """
    import matplotlib.pyplot as plt

    R = res.n_robots
    fig, axes = plt.subplots(R, 2, figsize=(10, 2.0 * R + 1), squeeze=False, sharex=True)
    letters = "abcdefghijklmnop"
    for r in range(R):
        col, name = res.robot_colours[r], res.robot_names[r]
        for j, lab in enumerate(("x", "y")):
            ax = axes[r, j]
            _shade_not_tracking(ax, res, r)
            e = res.errors[:, r, j]
            ax.plot(res.time, e, color=col, lw=0.8)
            ax.axhline(0.0, color="0.3", lw=0.6)
            _mark_events(ax, res)
            fin = e[np.isfinite(e)]
            top = min(clip, 1.1 * float(np.max(np.abs(fin)))) if fin.size else clip
            ax.set_ylim(-max(top, 0.05), max(top, 0.05))
            out = [f"{v:+.2f}" for v in (float(fin.min()), float(fin.max())) if fin.size
                   and abs(v) > clip]  # fmt: skip
            if out:
                ax.text(0.99, 0.04, f"axis clipped at +-{clip:g} m; e_{lab} reaches "
                        f"{' and '.join(out)} m",
                        transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                        color="0.15", bbox={"fc": "white", "ec": "0.6", "lw": 0.5,
                                            "boxstyle": "round,pad=0.2"})  # fmt: skip
            ax.set_title(f"({letters[2 * r + j]}) tracking error in {lab}, {name}", fontsize=9)
            ax.set_ylabel(f"e_{lab} (m)", fontsize=8)
            ax.tick_params(labelsize=7)
    for j in range(2):
        axes[-1, j].set_xlabel("t (s)", fontsize=8)
    import matplotlib.lines as mlines
    import matplotlib.patches as mpatches

    handles: list = [mpatches.Patch(color="0.85", label="not tracking (transit/idle)")]
    for kind, (col, _) in _EVENT_STYLE.items():
        if any(e.kind == kind for e in res.events):
            handles.append(mlines.Line2D([], [], color=col, ls=":", label=kind))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False)  # fmt: skip
    fig.suptitle(f"{res.scenario}: tracking errors (grey: not tracking)", fontsize=10)
    h = fig.get_figheight()
    fig.tight_layout(rect=(0, 0.3 / h, 1, 1.0 - 0.1 / h))
    return fig
