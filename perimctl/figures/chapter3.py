"""Chapter 3's method figures, computed by the package (Figs. 3.4, 3.5, 3.6, 3.7, 3.9).

Each figure runs the code it illustrates on a small scene; nothing is drawn by hand:

* **Fig. 3.4** (merge): two overlapping perimeters, the knot samples the merge discards
  (black) and the merged perimeter (:func:`perimctl.merge_samples`);
* **Fig. 3.5** (split): a pinched perimeter, its gaps wider than delta
  (:func:`perimctl.find_gaps`) and the two pieces (:func:`perimctl.split_samples`);
* **Fig. 3.6** (allocation): coverage efficiency of every robot for every perimeter,
  the allocation (:func:`perimctl.allocate_robots`), a merge, and the reallocation
  (:func:`perimctl.reallocate`);
* **Fig. 3.7** (forces): the attraction of a robot to its goal, the repulsion of a
  close robot and their resultant, from :func:`perimctl.avoid_collisions`;
* **Fig. 3.9** (exit points): the closest pair of knot samples of every two perimeters
  (:func:`perimctl.exit_points`).

Examples
--------
>>> import perimctl.figures as pf
>>> fig = pf.plot_exit_points()
>>> len(fig.axes)
1
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "CHAPTER3_FIGURES",
    "plot_allocation_example",
    "plot_exit_points",
    "plot_forces",
    "plot_merge_example",
    "plot_split_example",
    "write_chapter3_figures",
]

#: File names of the Chapter 3 figures, in thesis order.
CHAPTER3_FIGURES: tuple[str, ...] = (
    "fig3-04-merge.png",
    "fig3-05-split.png",
    "fig3-06-allocation.png",
    "fig3-07-forces.png",
    "fig3-09-exit-points.png",
)


def _api() -> SimpleNamespace:
    """The package functions the figures run (imported lazily: matplotlib-only callers)."""
    from ..allocation import allocate_robots, exit_points, reallocate
    from ..navigation import AvoidanceConfig, RobotParams, avoid_collisions
    from ..perimeter import (
        Perimeter,
        PerimeterEvent,
        circle,
        find_gaps,
        merge_samples,
        split_samples,
    )

    return SimpleNamespace(**{f.__name__: f for f in (
        allocate_robots, exit_points, reallocate, AvoidanceConfig, RobotParams, avoid_collisions,
        Perimeter, PerimeterEvent, circle, find_gaps, merge_samples, split_samples,
    )})  # fmt: skip


def _closed(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy)
    return np.vstack((xy, xy[:1]))


def _axes_style(ax: Axes, title: str) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)


def _perimeter(points: np.ndarray, name: str):
    pc = _api()

    return pc.Perimeter(points, name=name, degree=3, n_calculated=200)


def plot_merge_example() -> Figure:
    """Fig. 3.4: two regions before, during and after the merge."""
    import matplotlib.pyplot as plt

    pc = _api()

    a = _perimeter(pc.circle(n=24, radius=1.5, center=(-1.2, 0.0)), "A")
    b = _perimeter(pc.circle(n=24, radius=1.5, center=(1.2, 0.0)), "B")
    m = pc.merge_samples([a, b], merge_distance=0.3)
    merged = _perimeter(m.samples, "A+B")
    kept = {tuple(row) for row in np.round(np.asarray(m.samples, dtype=float), 12).tolist()}
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
    for ax, step in zip(axes, ("before", "during", "after"), strict=True):
        if step != "after":
            for p in (a, b):
                c = np.asarray(p.calculated_samples)
                ax.plot(*_closed(c).T, "-", color="tab:red", lw=0.8)
                ax.plot(c[::4, 0], c[::4, 1], ".", color="tab:red", ms=2)
                s = np.asarray(p.samples)
                gone = np.array([tuple(row) not in kept for row in np.round(s, 12).tolist()])
                if step == "before":
                    ax.plot(s[:, 0], s[:, 1], "o", color="tab:blue", ms=4)
                else:
                    ax.plot(s[~gone, 0], s[~gone, 1], "o", color="tab:blue", ms=4)
                    ax.plot(s[gone, 0], s[gone, 1], "o", color="black", ms=5)
        else:
            c = np.asarray(merged.calculated_samples)
            ax.plot(*_closed(c).T, "-", color="tab:red", lw=0.8)
            ax.plot(c[::4, 0], c[::4, 1], ".", color="tab:red", ms=2)
            ax.plot(m.samples[:, 0], m.samples[:, 1], "o", color="tab:blue", ms=4)
        _axes_style(ax, f"({'abc'[('before', 'during', 'after').index(step)]}) {step} the merge")
    h = [
        plt.Line2D([], [], color="tab:blue", marker="o", ls="none", label="knot samples"),
        plt.Line2D([], [], color="tab:red", marker=".", ls="-", label="calculated samples"),
        plt.Line2D([], [], color="black", marker="o", ls="none", label="samples removed"),
    ]
    fig.legend(handles=h, loc="lower center", ncol=3, frameon=False)
    fig.suptitle(
        f"Fig. 3.4: merge (merge_samples, merge distance 0.3 m): {m.dropped} knot samples "
        "discarded",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def _dumbbell(n: int = 60, waist: float = 0.25) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    x = 3.0 * np.cos(t)
    y = 1.4 * np.sin(t) * (waist + (1 - waist) * np.abs(np.cos(t)))
    return np.column_stack([x, y])


def plot_split_example() -> Figure:
    """Fig. 3.5: one perimeter that splits into two (gaps wider than delta)."""
    import matplotlib.pyplot as plt

    pc = _api()

    before = _dumbbell()
    # the two lobes drift apart: the waist opens two gaps (top and bottom)
    after = before.copy()
    after[:, 0] += 0.6 * np.sign(after[:, 0])
    delta = 0.9
    gaps = pc.find_gaps(after, delta=delta)
    pieces = pc.split_samples(after, delta=delta, min_area=0.5)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.0))
    p0 = _perimeter(before, "P")
    axes[0].plot(*_closed(np.asarray(p0.calculated_samples)).T, "-", color="tab:red", lw=0.8)
    axes[0].plot(before[:, 0], before[:, 1], "o", color="tab:blue", ms=3)
    _axes_style(axes[0], "(a) samples close enough: no split")
    axes[1].plot(*_closed(after).T, "-", color="0.7", lw=0.8)
    axes[1].plot(after[:, 0], after[:, 1], "o", color="tab:blue", ms=3)
    for g in gaps:
        i, j = int(g), (int(g) + 1) % len(after)
        axes[1].plot(*after[[i, j]].T, "-", color="tab:orange", lw=2.5)
    _axes_style(axes[1], f"(b) {len(gaps)} gaps wider than delta = {delta:g} m")
    for k, piece in enumerate(pieces):
        p = _perimeter(piece, f"P.{k + 1}")
        axes[2].plot(*_closed(np.asarray(p.calculated_samples)).T, "-", color=f"C{k + 3}", lw=1.0)
        axes[2].plot(piece[:, 0], piece[:, 1], "o", color="tab:blue", ms=3)
    _axes_style(axes[2], f"(c) {len(pieces)} perimeters after the split")
    h = [
        plt.Line2D([], [], color="tab:blue", marker="o", ls="none", label="knot samples"),
        plt.Line2D([], [], color="tab:red", ls="-", label="interpolated curve"),
        plt.Line2D([], [], color="tab:orange", lw=2.5, label="gap > delta"),
    ]
    fig.legend(handles=h, loc="lower center", ncol=3, frameon=False)
    fig.suptitle("Fig. 3.5: split (find_gaps, split_samples)", fontsize=11)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def _allocation_panel(ax: Axes, perims, robots, alloc, title: str, colours) -> None:
    for p in perims:
        c = np.asarray(p.calculated_samples)
        ax.plot(*_closed(c).T, "-", color="tab:blue", lw=1.0)
        cx, cy = c.mean(axis=0)
        ax.annotate(p.name, (cx, cy), ha="center", va="center", fontsize=9, color="tab:blue")
    ce = alloc.efficiency
    for r, (x, y) in enumerate(robots):
        ax.plot(x, y, "^", color=colours[r], ms=9)
        target = alloc.target(r)
        if target is not None:
            ax.annotate("", target, (x, y), arrowprops={"arrowstyle": "->", "color": colours[r]})
        j = list(alloc.perimeter_ids).index(alloc.assignment[r]) if alloc.assignment[r] else -1
        if j >= 0:
            ax.annotate(
                f"C_e={ce[r, j]:.2f}", (x, y), xytext=(4, -12), textcoords="offset points",
                fontsize=7, color=colours[r],
            )  # fmt: skip
    _axes_style(ax, title)


def plot_allocation_example() -> Figure:
    """Fig. 3.6: coverage efficiency, allocation, a merge, and the reallocation."""
    import matplotlib.pyplot as plt

    pc = _api()

    perims = [
        _perimeter(pc.circle(n=30, radius=2.0, center=(0.0, 0.0)), "1"),
        _perimeter(pc.circle(n=30, radius=1.2, center=(6.0, 0.5)), "2"),
        _perimeter(pc.circle(n=30, radius=1.4, center=(2.6, 4.2)), "3"),
    ]
    robots = np.array([[-1.0, 5.0], [4.0, 6.5], [6.5, 3.0], [3.5, -3.0]])
    names = ("red", "green", "blue", "black")
    colours = ("tab:red", "tab:green", "navy", "black")
    a0 = pc.allocate_robots(robots, perims, v_max=0.5, robot_ids=names)
    m = pc.merge_samples([perims[0], perims[2]], merge_distance=2.0)
    merged = _perimeter(m.samples, "1+3")
    after = [merged, perims[1]]
    ev = [pc.PerimeterEvent(0.0, "merge", ("1", "3"), ("1+3",))]
    r = pc.reallocate(a0, robots, after, ev, v_max=0.5)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.8))
    ax = axes[0]
    im = ax.imshow(a0.efficiency, cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(perims)), [f"perimeter {p.name}" for p in perims])
    ax.set_yticks(range(len(names)), names)
    for i in range(len(names)):
        for j in range(len(perims)):
            ax.text(j, i, f"{a0.efficiency[i, j]:.3f}", ha="center", va="center", fontsize=8,
                    color="w")  # fmt: skip
    ax.set_title("(a) coverage efficiency C_e (m/s), N = 1", fontsize=10)
    fig.colorbar(im, ax=ax, label="C_e (m/s)")
    _allocation_panel(axes[1], perims, robots, a0, "(b) allocation (Algorithm 5)", colours)
    _allocation_panel(axes[2], after, robots, r.allocation, "(c)-(d) 1 and 3 merge: reallocation",
                      colours)  # fmt: skip
    h = [
        plt.Line2D([], [], color=c, marker="^", ls="none", label=n)
        for n, c in zip(names, colours, strict=True)
    ]
    h.append(plt.Line2D([], [], color="tab:blue", label="perimeters"))
    fig.legend(handles=h, loc="lower center", ncol=5, frameon=False)
    fig.suptitle("Fig. 3.6: task assignment by coverage efficiency (arrows: to the entry point)",
                 fontsize=11)  # fmt: skip
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def plot_forces() -> Figure:
    """Fig. 3.7: attraction, repulsion and resultant on the red robot (avoid_collisions)."""
    import matplotlib.pyplot as plt

    pc = _api()

    curve = _perimeter(pc.circle(n=30, radius=3.0), "P")
    c = np.asarray(curve.calculated_samples)
    poses = np.array([[0.0, -3.0, 0.0], [0.3, -2.6, 2.4]])  # red on the curve, yellow close
    goal = c[np.argmin(np.hypot(c[:, 0] - 0.8, c[:, 1] + 2.9))]
    cfg = pc.AvoidanceConfig()
    res = pc.avoid_collisions(
        poses, np.array([0.3, 0.3]), np.array([0.0, 0.0]),
        goals=np.array([goal, [np.nan, np.nan]]), robot=pc.RobotParams(), config=cfg, dt=0.05,
    )  # fmt: skip
    p = poses[0, :2]
    fa = cfg.attraction_gain * (goal - p)
    fr = res.repulsion[0]
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    ax.plot(*_closed(c).T, "-", color="0.6", lw=0.8)
    ax.plot(c[::5, 0], c[::5, 1], ".", color="black", ms=4, label="curve samples")
    ax.plot(*p, "^", color="tab:red", ms=11, label="red robot")
    ax.plot(*poses[1, :2], "^", color="gold", ms=11, mec="0.4", label="yellow robot")
    ax.add_patch(plt.Circle(tuple(p), cfg.distance, fill=False, ls=":", color="0.5"))
    for vec, col, lab in ((fa, "tab:green", "attraction F_A (to the next sample)"),
                          (fr, "tab:blue", "repulsion F_R (from yellow)"),
                          (fa + fr, "tab:red", "resultant F_res")):  # fmt: skip
        ax.annotate("", tuple(p + vec), tuple(p), arrowprops={"arrowstyle": "->", "color": col,
                                                             "lw": 2})  # fmt: skip
        ax.plot([], [], color=col, lw=2, label=lab)
    ax.set_xlim(p[0] - 1.5, p[0] + 2.0)
    ax.set_ylim(p[1] - 1.2, p[1] + 1.8)
    _axes_style(ax, "Fig. 3.7: forces on the red robot (avoid_collisions; dotted: distance d)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def plot_exit_points() -> Figure:
    """Fig. 3.9: the exit-point pair of every two of three perimeters."""
    import matplotlib.pyplot as plt

    pc = _api()

    perims = [
        _perimeter(pc.circle(n=40, radius=2.5, center=(0.0, 0.0)), "A"),
        _perimeter(pc.circle(n=40, radius=2.0, center=(6.0, 0.5)), "B"),
        _perimeter(pc.circle(n=30, radius=1.2, center=(2.5, 5.0)), "C"),
    ]
    table = pc.exit_points(perims)
    by = {p.name: np.asarray(p.samples) for p in perims}
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    for p in perims:
        ax.plot(*_closed(np.asarray(p.calculated_samples)).T, "-", color="tab:blue", lw=1.0)
        ax.plot(*by[p.name].T, ".", color="0.5", ms=3)
    for e, col in zip(table.pairs, ("tab:blue", "tab:red", "black"), strict=False):
        a, b = by[e.perimeter_a][e.index_a], by[e.perimeter_b][e.index_b]
        ax.plot(*np.array([a, b]).T, "o--", color=col, ms=7,
                label=f"{e.perimeter_a}-{e.perimeter_b}: {e.distance:.2f} m")  # fmt: skip
    ax.plot([], [], ".", color="0.5", label="knot samples")
    _axes_style(ax, "Fig. 3.9: exit points (exit_points: closest knot samples of each pair)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_chapter3_figures(out: Path) -> None:
    """Write :data:`CHAPTER3_FIGURES` under ``out / "figures"`` (a ``make figures`` job)."""
    from ._io import save_figure

    figs = Path(out) / "figures"
    makers = (plot_merge_example, plot_split_example, plot_allocation_example, plot_forces,
              plot_exit_points)  # fmt: skip
    for name, make in zip(CHAPTER3_FIGURES, makers, strict=True):
        save_figure(make(), figs / name)
