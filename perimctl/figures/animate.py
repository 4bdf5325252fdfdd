"""Animated GIFs of the experiments (``make animations``), with matplotlib's PillowWriter.

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> anim = pf.animate_result(_example_result(), frame_dt=0.5)
>>> anim.frames, len(anim.draw(2)) > 0
(3, True)
>>> import matplotlib.pyplot as plt; plt.close(anim.figure)
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from .._io import atomic_path

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D

    from ..sim.result import SimulationResult

__all__ = ["animate_result", "save_animation"]


def animate_result(
    res: SimulationResult, *, frame_dt: float = 1.0, figsize: tuple[float, float] = (6.0, 6.0)
) -> SimpleNamespace:
    """Build the animation of a run: perimeters (latest snapshot), paths, robots.

    Parameters
    ----------
    res : perimctl.SimulationResult
    frame_dt : float
        Simulated seconds between frames.

    Returns
    -------
    types.SimpleNamespace
        ``figure``, ``draw`` (frame index -> artists, for
        :class:`matplotlib.animation.FuncAnimation`) and ``frames`` (number of frames).
    """
    import matplotlib.pyplot as plt

    stride = max(1, round(frame_dt / res.dt))
    rows = np.arange(0, len(res.time), stride)
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    snap_t = np.array([s.t for s in snaps])
    fig, ax = plt.subplots(figsize=figsize)
    xy = res.poses[..., :2].reshape(-1, 2)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    for s in snaps:
        for c in s.calculated.values():
            c = np.asarray(c)
            lo, hi = np.minimum(lo, c.min(axis=0)), np.maximum(hi, c.max(axis=0))
    pad = 0.05 * float(np.max(hi - lo)) + 0.5
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    per_lines: list[Line2D] = []
    paths = [ax.plot([], [], "--", lw=0.9, color=c)[0] for c in res.robot_colours]
    marks = [ax.plot([], [], ls="none", ms=10, color=c)[0] for c in res.robot_colours]
    title = ax.set_title("")

    def draw(i: int) -> list[Artist]:
        k = int(rows[i])
        t = float(res.time[k])
        for ln in per_lines:
            ln.remove()
        per_lines.clear()
        if snaps:
            j = int(np.searchsorted(snap_t, t + 1e-9, side="right")) - 1
            for c in snaps[max(j, 0)].calculated.values():
                c = np.asarray(c)
                closed = np.vstack([c, c[:1]])
                per_lines.append(ax.plot(closed[:, 0], closed[:, 1], color="tab:blue", lw=1.3)[0])
        for r in range(res.n_robots):
            p = res.poses[: k + 1, r]
            paths[r].set_data(p[:, 0], p[:, 1])
            x, y, th = p[-1]
            marks[r].set_data([x], [y])
            # matplotlib's stub types the rotation of a (numsides, 0, angle) marker as int;
            # matplotlib takes any real angle in degrees
            marks[r].set_marker((3, 0, math.degrees(th) - 90.0))  # type: ignore[arg-type]
        title.set_text(f"{res.scenario}  t = {t:5.1f} s")
        return [*paths, *marks, *per_lines, title]

    return SimpleNamespace(figure=fig, draw=draw, frames=len(rows))


def save_animation(
    res: SimulationResult, path: str | os.PathLike[str], *, frame_dt: float = 1.0, fps: int = 10
) -> Path:
    """Write the animation of ``res`` as a GIF at ``path`` atomically; returns the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = pf.save_animation(_example_result(), pathlib.Path(d) / "a.gif")
    ...     p.stat().st_size > 0
    True
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    a = animate_result(res, frame_dt=frame_dt)
    try:
        anim = FuncAnimation(a.figure, a.draw, frames=a.frames, blit=False)
        with atomic_path(path) as tmp:  # the temporary name keeps ".gif" for Pillow
            anim.save(tmp, writer=PillowWriter(fps=fps), dpi=80)
    finally:
        plt.close(a.figure)
    return path
