"""Perimeters lying inside other perimeters (thesis Sec. 3.1.1 forbids it).

A perimeter must not lie totally inside another: the region it bounds would be part of
the other's interior. :func:`nested_pairs` is the one test of it (exact GEOS ``within``
of the calculated-sample polygons, no tolerance), used by
:class:`~perimctl.PerimeterSet` to reject its initial perimeters and available to
callers that build perimeters from other input.

Examples
--------
>>> import perimctl as pc
>>> big = pc.Perimeter(pc.circle(n=30, radius=3.0), name="big", degree=3)
>>> small = pc.Perimeter(pc.circle(n=30, radius=1.0), name="small", degree=3)
>>> far = pc.Perimeter(pc.circle(n=30, center=(9.0, 0.0)), name="far", degree=3)
>>> pc.nested_pairs([big, small, far])
[(1, 0)]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from .spline import Perimeter

__all__ = ["nested_pairs"]


def nested_pairs(perimeters: Sequence[Perimeter]) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)``: perimeter ``i``'s polygon lies within perimeter ``j``'s.

    The polygons are those of the calculated samples (:attr:`Perimeter.polygon`);
    "within" is GEOS's exact predicate (every point of ``i`` in ``j``, interiors
    meeting). Only pairs whose bounding boxes nest are tested: ``i`` within ``j``
    implies ``bounds(i)`` within ``bounds(j)``.

    Parameters
    ----------
    perimeters : sequence of Perimeter

    Returns
    -------
    list of (int, int)
        The nested pairs (inner index, outer index), in the order of GEOS's spatial
        index query.
    """
    pers = list(perimeters)
    if len(pers) < 2:
        return []
    polys = np.array([p.polygon for p in pers], dtype=object)
    inner, outer = shapely.STRtree(polys).query(polys)  # bounding boxes intersect
    b = np.array([p._bounds for p in pers])
    bi, bo = b[inner], b[outer]
    nest = (inner != outer) & np.all(bi[:, :2] >= bo[:, :2], axis=1)
    nest &= np.all(bi[:, 2:] <= bo[:, 2:], axis=1)
    inner, outer = inner[nest], outer[nest]
    within = shapely.within(polys[inner], polys[outer])
    return list(zip(inner[within].tolist(), outer[within].tolist(), strict=True))
