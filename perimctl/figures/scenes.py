"""Scene geometry shared by the Chapter 4 scenario files and the interpolation figures.

* :func:`smooth_blob` -- the large non-convex perimeter of Experiments 5-7 (a body
  with two bumps, a side lobe and a narrow neck ending in a bulb at the bottom),
  built with shapely and smoothed by a morphological closing and opening of
  radius ``rounding`` so that its curvature stays below ``1 / rounding``
  (the robots, limited to ``w_max / v`` of curvature, can follow it). The
  samples in ``exp5_static_top.toml`` and the other files are its output
  (``tests/test_experiments.py`` checks that they still agree).
* :func:`scene_perimeters` -- the initial perimeters of a built-in scenario,
  fitted, **without** building its motion models (the interpolation figures
  only need the geometry).

Examples
--------
>>> import perimctl.figures as pf
>>> p = pf.smooth_blob(n=160)
>>> p.shape
(160, 2)
"""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np
import shapely
from shapely import affinity

__all__ = ["scenario_text", "scene_perimeters", "smooth_blob", "toml_samples"]


def smooth_blob(*, n: int = 160, rounding: float = 1.3) -> np.ndarray:
    """Samples of the large perimeter of Experiments 5-7, counter-clockwise.

    Parameters
    ----------
    n : int
        Number of samples, equally spaced in arc length.
    rounding : float
        Radius (m) of the closing and opening that round every corner.

    Returns
    -------
    ndarray, shape (n, 2)
        Samples in metres, centred near the origin (about 17 m wide, 17 m tall).
    """
    q = 64
    body = affinity.scale(shapely.Point(0, 0).buffer(1.0, quad_segs=q), 7.0, 4.2)
    parts = [
        body,
        shapely.Point(-4.5, 3.2).buffer(2.6, quad_segs=q),
        shapely.Point(4.0, 3.0).buffer(2.4, quad_segs=q),
        shapely.box(-2.3, -8.0, 0.3, -2.0),  # the narrow neck at the bottom
        shapely.Point(-1.0, -8.6).buffer(2.6, quad_segs=q),
        shapely.Point(6.8, -1.5).buffer(2.0, quad_segs=q),
    ]
    s = shapely.union_all(parts)
    s = s.buffer(rounding, quad_segs=q).buffer(-rounding, quad_segs=q)
    s = s.buffer(-rounding, quad_segs=q).buffer(rounding, quad_segs=q)
    s = shapely.orient_polygons(s) if hasattr(shapely, "orient_polygons") else s
    ring = shapely.LineString(shapely.get_coordinates(s.exterior))
    pts = shapely.get_coordinates(
        shapely.line_interpolate_point(ring, ring.length * np.arange(n) / n)
    )
    x, y = pts[:, 0], pts[:, 1]
    if np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) < 0:
        pts = np.concatenate((pts[:1], pts[:0:-1]))
    return pts


def toml_samples(samples: np.ndarray, *, per_line: int = 4, decimals: int = 4) -> str:
    """Format samples as a TOML array value ``[[x, y], ...]`` (for scenario files).

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.figures import toml_samples
    >>> print(toml_samples(np.array([[0.0, 1.0], [2.5, -1.0]])))
    [
      [0.0, 1.0], [2.5, -1.0],
    ]
    """
    p = np.round(np.asarray(samples, dtype=float), decimals) + 0.0
    items = [f"[{x!r}, {y!r}]" for x, y in p.tolist()]
    lines = [", ".join(items[i : i + per_line]) + "," for i in range(0, len(items), per_line)]
    return "[\n" + "\n".join("  " + s for s in lines) + "\n]"


def scenario_text(name: str) -> str:
    """Text of a built-in scenario file ``perimctl/sim/scenarios/<name>.toml``."""
    entry = resources.files("perimctl.sim") / "scenarios" / f"{name}.toml"
    return entry.read_text(encoding="utf-8")


def scene_perimeters(name: str) -> tuple:
    """The initial perimeters of a built-in scenario, fitted with its degree and
    calculated samples, without building its motion models.

    Returns
    -------
    tuple of perimctl.Perimeter

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> [p.name for p in pf.scene_perimeters("single_circle")]
    ['circle']
    """
    from ..sim.scenario import scenario_from_dict

    data = tomllib.loads(scenario_text(name))
    for tbl in data.get("perimeters", []):
        tbl.pop("motion", None)
    sc = scenario_from_dict(data, source=f"{name}.toml", name=name, check_paths=False)
    return sc.initial_perimeters
