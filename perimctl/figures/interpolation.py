"""Sec. 4.1: B-spline interpolation of every scene, its cost, and Fig. 1.3b.

* :func:`reduce_samples` removes a seeded random 15 % of a scene's samples (Fig. 4.2).
* :func:`time_interpolation` measures what Tables 4.1/4.2 report: the wall time to
  fit every perimeter of a scene with a degree-20 B-spline and compute its 1000
  calculated samples (median of ``repeats`` runs, after one warm-up).
* :func:`interpolation_timings` builds both tables for all scenes;
  :func:`timings_markdown` renders them beside the thesis's values.
* :func:`plot_interpolation` draws Fig. 4.1 / 4.2; :func:`plot_degrees` draws
  Fig. 1.3: one sample ring interpolated at several degrees.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> import perimctl.figures as pf
>>> p = pc.circle(n=100)
>>> pf.reduce_samples(p, fraction=0.15, seed=1).shape
(85, 2)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..perimeter import Perimeter
from .names import INTERPOLATION_SCENES, InterpolationScene
from .scenes import scene_perimeters, smooth_blob

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "InterpolationTiming",
    "interpolation_timings",
    "plot_degrees",
    "plot_interpolation",
    "reduce_samples",
    "scene_samples",
    "time_interpolation",
    "timings_markdown",
]


def reduce_samples(samples: ArrayLike, *, fraction: float = 0.15, seed: int = 0) -> np.ndarray:
    """Remove ``round(fraction * n)`` samples chosen at random (seeded); order is kept.

    Parameters
    ----------
    samples : array_like, shape (n, 2)
    fraction : float
        Fraction removed, in [0, 1).
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    ndarray, shape (n - round(fraction n), 2)

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl.figures as pf
    >>> p = np.arange(40.0).reshape(20, 2)
    >>> bool(np.array_equal(pf.reduce_samples(p, seed=3), pf.reduce_samples(p, seed=3)))
    True
    """
    p = np.asarray(samples, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError("samples", f"must have shape (n, 2), got {p.shape}")
    if not 0 <= fraction < 1:
        raise InputError("fraction", f"must be in [0, 1), got {fraction!r}")
    n = p.shape[0]
    drop = round(fraction * n)
    rng = np.random.default_rng(seed)
    keep = np.sort(rng.choice(n, size=n - drop, replace=False))
    return p[keep]


def scene_samples(scene: InterpolationScene) -> tuple[tuple[str, np.ndarray], ...]:
    """(name, samples) of every initial perimeter of a scene (from its scenario file).

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> [(n, len(s)) for n, s in pf.scene_samples(pf.INTERPOLATION_SCENES[2])]
    [('left', 80), ('right', 80)]
    """
    return tuple((p.name, np.asarray(p.samples)) for p in scene_perimeters(scene.scenario))


def _fit_all(rings: Sequence[np.ndarray], degree: int, n_calculated: int) -> list[Perimeter]:
    out = []
    for i, s in enumerate(rings):
        per = Perimeter(s, name=f"P{i}", degree=degree, n_calculated=n_calculated)
        per.calculated_samples  # noqa: B018  (part of the cost: the robot's waypoints)
        out.append(per)
    return out


def time_interpolation(
    rings: Sequence[ArrayLike], *, degree: int = 20, n_calculated: int = 1000, repeats: int = 5
) -> float:
    """Median wall time (s) to interpolate every ring of a scene (Tables 4.1-4.2).

    One run fits each ring with a closed periodic B-spline of ``degree`` and
    evaluates its ``n_calculated`` calculated samples; one warm-up run is not timed.

    Examples
    --------
    >>> import perimctl as pc
    >>> import perimctl.figures as pf
    >>> t = pf.time_interpolation([pc.circle(n=50)], degree=5, n_calculated=100, repeats=2)
    >>> t > 0
    True
    """
    if repeats < 1:
        raise InputError("repeats", f"must be >= 1, got {repeats!r}")
    arrays = [np.asarray(r, dtype=float) for r in rings]
    _fit_all(arrays, degree, n_calculated)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _fit_all(arrays, degree, n_calculated)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


@dataclass(frozen=True)
class InterpolationTiming:
    """One row of Tables 4.1 and 4.2.

    Attributes
    ----------
    scene : InterpolationScene
    n_samples, n_reduced : int
        Total knot samples of the scene, full and with 15 % removed.
    full_s, reduced_s : float
        Measured interpolation time (s), full and reduced sample sets.
    max_curvature_full, max_curvature_reduced : float
        Largest |curvature| (1/m) of the scene's curves, full and reduced sets
        ("rough and sharp edges" of Fig. 4.2 would show as a larger value).
    max_deviation : float
        Largest distance (m) from the full-set curves to the reduced-set curves.
    """

    scene: InterpolationScene
    n_samples: int
    n_reduced: int
    full_s: float
    reduced_s: float
    max_curvature_full: float = float("nan")
    max_curvature_reduced: float = float("nan")
    max_deviation: float = float("nan")


def interpolation_timings(
    scenes: Sequence[InterpolationScene] = INTERPOLATION_SCENES,
    *,
    degree: int = 20,
    n_calculated: int = 1000,
    fraction: float = 0.15,
    seed: int = 0,
    repeats: int = 5,
) -> tuple[InterpolationTiming, ...]:
    """Measure Tables 4.1 (all samples) and 4.2 (``fraction`` removed) for every scene.

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> row = pf.interpolation_timings(pf.INTERPOLATION_SCENES[:1], repeats=1)[0]
    >>> row.scene.label, row.n_samples, row.n_reduced
    ('Experiment 1 and 3', 100, 85)
    """
    rows = []
    for sc in scenes:
        full = [s for _, s in scene_samples(sc)]
        red = [reduce_samples(s, fraction=fraction, seed=seed + i) for i, s in enumerate(full)]
        pf, pr = _fit_all(full, degree, n_calculated), _fit_all(red, degree, n_calculated)
        kf = max(float(np.abs(p.curvature(p.calculated_params)).max()) for p in pf)
        kr = max(float(np.abs(p.curvature(p.calculated_params)).max()) for p in pr)
        dev = max(
            float(b.closest_point(a.calculated_samples).distance.max())
            for a, b in zip(pf, pr, strict=True)
        )
        rows.append(
            InterpolationTiming(
                scene=sc,
                n_samples=sum(len(s) for s in full),
                n_reduced=sum(len(s) for s in red),
                full_s=time_interpolation(
                    full, degree=degree, n_calculated=n_calculated, repeats=repeats
                ),
                reduced_s=time_interpolation(
                    red, degree=degree, n_calculated=n_calculated, repeats=repeats
                ),
                max_curvature_full=kf,
                max_curvature_reduced=kr,
                max_deviation=dev,
            )
        )
    return tuple(rows)


def timings_markdown(rows: Sequence[InterpolationTiming], *, reduced: bool) -> str:
    """Table 4.1 (``reduced=False``) or 4.2 (``reduced=True``) as Markdown.

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> row = pf.InterpolationTiming(pf.INTERPOLATION_SCENES[1], 100, 85, 0.02, 0.015)
    >>> print(pf.timings_markdown([row], reduced=True).splitlines()[2])
    | Experiment 2 | 85 | 0.092 | 0.015 | 0.16 |
    """
    lines = [
        "| Scene | samples | thesis (s) | measured here (s) | measured / thesis |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        thesis = r.scene.thesis_reduced_s if reduced else r.scene.thesis_full_s
        meas = r.reduced_s if reduced else r.full_s
        n = r.n_reduced if reduced else r.n_samples
        lines.append(f"| {r.scene.label} | {n} | {thesis:.3f} | {meas:.3f} | {meas / thesis:.2f} |")
    return "\n".join(lines)


def _draw_ring(ax: Axes, per: Perimeter | None, samples: np.ndarray, *, curve: bool) -> None:
    if curve and per is not None:
        c = np.vstack((per.calculated_samples, per.calculated_samples[:1]))
        ax.plot(c[:, 0], c[:, 1], color="tab:blue", lw=1.2)
    else:
        ax.plot(samples[:, 0], samples[:, 1], ".", color="tab:blue", ms=3)


def plot_interpolation(
    scenes: Sequence[InterpolationScene] = INTERPOLATION_SCENES,
    *,
    reduced: bool = False,
    fraction: float = 0.15,
    seed: int = 0,
    degree: int = 20,
    n_calculated: int = 1000,
) -> Figure:
    """Fig. 4.1 (or 4.2 with ``reduced=True``): samples and interpolation of every scene.

    Returns
    -------
    matplotlib.figure.Figure
        ``len(scenes)`` rows of two panels: (a) the samples, (b) the degree-20
        B-spline through them; a perimeter whose spline self-intersects is titled so.

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> fig = pf.plot_interpolation(pf.INTERPOLATION_SCENES[:1], reduced=True)
    >>> fig.axes[0].get_title()
    '(a) Experiment 1 and 3: reduced set of samples (85)'
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(scenes), 2, figsize=(8.5, 4.0 * len(scenes)), squeeze=False)
    letters = "abcdefghijklmnopqrstuvwxyz"
    for i, sc in enumerate(scenes):
        rings = [s for _, s in scene_samples(sc)]
        if reduced:
            rings = [
                reduce_samples(s, fraction=fraction, seed=seed + j) for j, s in enumerate(rings)
            ]
        pers = _fit_all(rings, degree, n_calculated)
        loops = [p.name for p in pers if not p.is_simple]
        ax_s, ax_c = axes[i]
        for per, s in zip(pers, rings, strict=True):
            _draw_ring(ax_s, per, s, curve=False)
            _draw_ring(ax_c, per, s, curve=True)
        what = "reduced set of samples" if reduced else "initial samples"
        ax_s.set_title(
            f"({letters[2 * i]}) {sc.label}: {what} ({sum(map(len, rings))})", fontsize=9
        )
        note = " - self-intersecting!" if loops else ""
        ax_c.set_title(f"({letters[2 * i + 1]}) {sc.label}: degree {degree}{note}", fontsize=9)
        for ax in (ax_s, ax_c):
            ax.set_aspect("equal", adjustable="datalim")
            ax.tick_params(labelsize=7)
            ax.set_xlabel("x (m)", fontsize=8)
            ax.set_ylabel("y (m)", fontsize=8)
    pct = f", {round(100 * fraction)} % of the samples removed (seed {seed})" if reduced else ""
    fig.suptitle(f"B-spline interpolation of every scene{pct}", fontsize=11)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.45 / fig.get_figheight()))  # (title room)
    return fig


def plot_degrees(
    samples: ArrayLike | None = None,
    *,
    degrees: Sequence[int] = (1, 2, 3, 5, 10, 20),
    n_calculated: int = 1000,
) -> Figure:
    """Fig. 1.3: (a) the samples of a perimeter, (b) its B-spline at several degrees.

    Parameters
    ----------
    samples : array_like, shape (n, 2), optional
        Default: :func:`~perimctl.figures.smooth_blob` with 24 samples (few
        samples make the differences between degrees visible).
    degrees : sequence of int
        Spline degrees drawn, one colour each.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> fig = pf.plot_degrees(degrees=(1, 3))
    >>> len(fig.axes)
    2
    """
    import matplotlib.pyplot as plt

    p = smooth_blob(n=24) if samples is None else np.asarray(samples, dtype=float)
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 5.2))
    ax_a.plot(p[:, 0], p[:, 1], "k.", ms=6)
    ax_a.set_title("(a) Points that define a perimeter", fontsize=10)
    cmap = plt.get_cmap("viridis")
    for i, k in enumerate(degrees):
        per = Perimeter(p, name=f"k{k}", degree=int(k), n_calculated=n_calculated)
        c = np.vstack((per.calculated_samples, per.calculated_samples[:1]))
        col = cmap(i / max(1, len(degrees) - 1))
        ax_b.plot(c[:, 0], c[:, 1], color=col, lw=1.2, label=f"degree {k}")
    ax_b.plot(p[:, 0], p[:, 1], "k.", ms=4)
    ax_b.set_title("(b) B-spline at several interpolation degrees", fontsize=10)
    ax_b.legend(fontsize=8, loc="upper right")
    for ax in (ax_a, ax_b):
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.tight_layout()
    return fig
