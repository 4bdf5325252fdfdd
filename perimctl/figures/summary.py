"""Sec. 4.7, Fig. 4.24: number of perimeters and of robots tracking over time.

:func:`coverage_series` derives, at every logged step of a run, the number of
perimeters in existence, the number of them *covered* (at least one robot
tracking it) and the number of robots tracking; :func:`plot_coverage` draws one
panel per experiment (Experiments 3, 5, 6 and 7 in the thesis) with the merges
and splits marked.

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> cs = pf.coverage_series(_example_result())
>>> cs.n_perimeters.tolist(), cs.n_covered.tolist(), cs.n_tracking.tolist()
([1, 1, 1], [0, 0, 0], [0, 0, 0])
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim.result import SimulationResult

__all__ = ["CoverageSeries", "coverage_series", "plot_coverage"]


@dataclass(frozen=True)
class CoverageSeries:
    """Coverage of one run at every logged step.

    Attributes
    ----------
    time : ndarray (T,)
    n_perimeters : ndarray (T,) of int
        Perimeters in existence.
    n_covered : ndarray (T,) of int
        Perimeters with at least one robot tracking them.
    n_tracking : ndarray (T,) of int
        Robots tracking a perimeter.
    events : tuple of (t, kind)
        Merges and splits.
    """

    time: np.ndarray
    n_perimeters: np.ndarray
    n_covered: np.ndarray
    n_tracking: np.ndarray
    events: tuple[tuple[float, str], ...] = ()

    def first_full_coverage(self) -> float | None:
        """First time every perimeter is covered (None if never)."""
        ok = (self.n_covered == self.n_perimeters) & (self.n_perimeters > 0)
        return float(self.time[int(np.argmax(ok))]) if ok.any() else None


def coverage_series(res: SimulationResult) -> CoverageSeries:
    """Coverage counts of a :class:`perimctl.SimulationResult` at every step (vectorised)."""
    T, R = res.assigned.shape
    if "tracking" in res.phase_names:
        tracking = res.phase == res.phase_code("tracking")
    else:
        tracking = np.zeros((T, R), dtype=bool)
    P = max(1, len(res.perimeter_ids))
    on = tracking & (res.assigned >= 0)
    onehot = np.zeros((T, P), dtype=bool)
    rows = np.broadcast_to(np.arange(T)[:, None], (T, R))
    onehot[rows[on], res.assigned[on]] = True
    return CoverageSeries(
        time=np.asarray(res.time),
        n_perimeters=np.asarray(res.n_perimeters, dtype=int),
        n_covered=onehot.sum(axis=1),
        n_tracking=tracking.sum(axis=1),
        events=tuple((float(e.t), e.kind) for e in sorted(res.events, key=lambda e: e.t)),
    )


def plot_coverage(series: Mapping[str, CoverageSeries]) -> Figure:
    """Fig. 4.24: one panel per experiment (key -> :class:`CoverageSeries`).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> cs = pf.coverage_series(_example_result())
    >>> len(pf.plot_coverage({"exp3": cs, "exp5": cs}).axes)
    2
    """
    import matplotlib.pyplot as plt

    n = max(1, len(series))
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 3.4 * rows), squeeze=False)
    letters = "abcdefgh"
    for i, (key, cs) in enumerate(series.items()):
        ax = axes[i // cols, i % cols]
        # the three counts often coincide: small vertical offsets and distinct dashes keep
        # every line visible (the ticks are the whole numbers)
        ax.step(cs.time, cs.n_perimeters + 0.06, where="post", color="tab:blue", lw=2.0,
                label="perimeters")  # fmt: skip
        ax.step(cs.time, cs.n_covered, where="post", color="tab:green", lw=1.5, ls="--",
                label="perimeters covered")  # fmt: skip
        ax.step(cs.time, cs.n_tracking - 0.06, where="post", color="tab:red", lw=1.2, ls=":",
                label="robots tracking")  # fmt: skip
        top = int(max(cs.n_perimeters.max(initial=0), cs.n_tracking.max(initial=0))) + 1
        for j, (t, kind) in enumerate(cs.events):
            col = "tab:purple" if kind == "merge" else "tab:orange"
            ax.axvline(t, color=col, ls=":", lw=1.2)
            ax.annotate(
                f"{kind} {t:.1f} s",
                (t, top - 0.35 - 0.45 * (j % 2)),
                fontsize=8,
                color=col,
                xytext=(3, 0),
                textcoords="offset points",
            )
        ax.set_ylim(-0.2, top + 0.2)
        ax.set_yticks(range(top + 1))
        ax.set_title(f"({letters[i]}) {key}", fontsize=10)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("count")
        ax.grid(alpha=0.3)
    for j in range(len(series), rows * cols):
        axes[j // cols, j % cols].set_visible(False)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle("Coverage over time: perimeters, perimeters covered, robots tracking", fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig
