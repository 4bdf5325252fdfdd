"""Sec. 4.1 and Fig. 1.3: the interpolation claims that do not depend on timings.

* :func:`fit_quality` measures, for every scene of Fig. 4.1, how well its degree-20
  curve fits the samples and whether it adds wiggles the samples do not have;
  :func:`smooth_fit_claim` judges the thesis's 'smooth and well fit curves'.
* :func:`degree_comparison` interpolates Fig. 1.3's sample ring at several degrees;
  :func:`degree_claim` judges the figure's point: every degree interpolates the same
  points, yet the curves differ.

Both measurements are deterministic (no timing), so their verdicts go into the
byte-stable report; the timing claims of Tables 4.1-4.2 are on the timings page.

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.figures.fit_claims import fit_quality, smooth_fit_claim
>>> rows = fit_quality(pf.INTERPOLATION_SCENES[:1])
>>> rows[0]["simple"], rows[0]["max_sample_distance"] < 0.01
(True, True)
>>> smooth_fit_claim(rows).verdict
'reproduced'
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..perimeter import Perimeter
from .claims_base import Claim, _verdict
from .names import INTERPOLATION_SCENES, InterpolationScene
from .windows import window, window_by_name

__all__ = [
    "DEGREES",
    "FIT_TOL",
    "WIGGLE_RATIO",
    "degree_claim",
    "degree_comparison",
    "fit_quality",
    "smooth_fit_claim",
]

#: m: a "well fit" curve passes within this of every sample (the default of the window
#: ``fit_tol``; the checks read :func:`perimctl.figures.windows.window`).
FIT_TOL = window_by_name("fit_tol").value
#: A "smooth" curve's largest |curvature| is at most this times the largest discrete
#: curvature of the sample polygon (circles through three consecutive samples): the
#: spline adds no wiggle the samples do not have (the default of ``wiggle_ratio``).
WIGGLE_RATIO = window_by_name("wiggle_ratio").value
#: Degrees drawn in Fig. 1.3 (the thesis does not list them).
DEGREES: tuple[int, ...] = (1, 2, 3, 5, 10, 20)
#: m: two degrees' curves "differ" when they are this far apart somewhere (the default of
#: ``degree_diff``).
DEGREE_DIFF = window_by_name("degree_diff").value


def _discrete_curvature(p: np.ndarray) -> float:
    """Largest curvature of the circles through three consecutive samples of a ring."""
    a, b, c = np.roll(p, 1, axis=0), p, np.roll(p, -1, axis=0)
    ab, bc, ca = (np.linalg.norm(x, axis=1) for x in (b - a, c - b, a - c))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        k = 2 * cross / (ab * bc * ca)
    return float(np.nanmax(k))


def _quality(samples: np.ndarray, degree: int, n_calculated: int) -> dict[str, Any]:
    per = Perimeter(samples, name="P", degree=degree, n_calculated=n_calculated)
    dist = float(per.closest_point(samples).distance.max())
    kappa = float(np.abs(per.curvature(per.calculated_params)).max())
    return {
        "max_sample_distance": dist,
        "max_curvature": kappa,
        "max_sample_curvature": _discrete_curvature(samples),
        "simple": bool(per.is_simple),
    }


def fit_quality(
    scenes: Sequence[InterpolationScene] = INTERPOLATION_SCENES,
    *,
    degree: int = 20,
    n_calculated: int = 1000,
) -> list[dict[str, Any]]:
    """Per scene: the worst fit, curvature ratio and simplicity over its perimeters."""
    from .interpolation import scene_samples

    rows = []
    for sc in scenes:
        qs = [_quality(np.asarray(s, float), degree, n_calculated) for _, s in scene_samples(sc)]
        rows.append(
            {
                "key": sc.key,
                "label": sc.label,
                "max_sample_distance": max(q["max_sample_distance"] for q in qs),
                "curvature_ratio": max(q["max_curvature"] / q["max_sample_curvature"] for q in qs),
                "simple": all(q["simple"] for q in qs),
            }
        )
    return rows


def smooth_fit_claim(rows: Sequence[dict[str, Any]]) -> Claim:
    """Sec. 4.1 / Fig. 4.1: 'B-Splines provide smooth and well fit curves'."""
    fit_tol, wiggle = window("fit_tol"), window("wiggle_ratio")
    ok = bool(rows) and all(
        r["simple"] and r["max_sample_distance"] <= fit_tol
        and r["curvature_ratio"] <= wiggle
        for r in rows
    )  # fmt: skip
    parts = [
        f"{r['label']}: {1000 * r['max_sample_distance']:.2f} mm, curvature ratio "
        f"{r['curvature_ratio']:.2f}{'' if r['simple'] else ', self-intersecting'}"
        for r in rows
    ]
    return Claim(
        "the degree-20 B-splines are smooth, well-fit curves (Fig. 4.1)",
        "'B-Splines provide smooth and well fit curves' (Sec. 4.1)",
        "largest sample-to-curve distance and largest curve curvature over the samples' own: "
        + "; ".join(parts),
        _verdict(ok),
        f"criterion: every curve simple, within {1000 * fit_tol:g} mm of every sample, and "
        f"its curvature at most {wiggle:g} times the sample polygon's",
        id="smooth-fit",
    )


def degree_comparison(
    samples: np.ndarray | None = None,
    *,
    degrees: Sequence[int] = DEGREES,
    n_calculated: int = 1000,
) -> list[dict[str, Any]]:
    """Fig. 1.3: per degree, its fit to the samples and its distance from the others."""
    from .scenes import smooth_blob

    p = smooth_blob(n=24) if samples is None else np.asarray(samples, dtype=float)
    pers = {k: Perimeter(p, name=f"k{k}", degree=int(k), n_calculated=n_calculated)
            for k in degrees}  # fmt: skip
    ks = sorted(pers)
    rows = []
    for i, k in enumerate(ks):
        per = pers[k]
        nxt = pers[ks[i + 1]] if i + 1 < len(ks) else None
        rows.append(
            {
                "degree": int(k),
                "max_sample_distance": float(per.closest_point(p).distance.max()),
                "distance_to_next": float(nxt.closest_point(per.calculated_samples).distance.max())
                if nxt is not None
                else None,
            }
        )
    return rows


def degree_claim(rows: Sequence[dict[str, Any]]) -> Claim:
    """Fig. 1.3b: every degree interpolates the same points; the curves differ by degree."""
    fit_tol, diff = window("fit_tol"), window("degree_diff")
    fit = all(r["max_sample_distance"] <= fit_tol for r in rows)
    low = [r for r in rows if r["distance_to_next"] is not None]
    differ = bool(low) and all(r["distance_to_next"] >= diff for r in low)
    parts = [
        f"degree {r['degree']}: {1000 * r['max_sample_distance']:.1f} mm from the samples"
        + ("" if r["distance_to_next"] is None
           else f", {100 * r['distance_to_next']:.1f} cm from the next degree")
        for r in rows
    ]  # fmt: skip
    return Claim(
        "the same points interpolated at several degrees give different curves (Fig. 1.3b)",
        "'Basis Spline using multiple interpolation degrees to interpolate the planar points'",
        "; ".join(parts),
        _verdict(fit and differ),
        f"criterion: every degree within {1000 * fit_tol:g} mm of every sample and each "
        f"curve at least {100 * diff:g} cm from the next degree's somewhere",
        id="degrees",
    )
