"""Hazard-aware transit: shortest paths that keep a robot out of every hazard region.

The thesis's robots drive straight to their entry point (:class:`StraightLineTransit`) and
so cross any region on the way (its Sec. 5.2 names avoiding that as the first future
work). :class:`HazardAwareTransit` plans instead, for each robot in transit, the shortest
path from its position to its entry point that keeps out of every *other* region inflated
by ``clearance`` (the robot's radius plus a margin) and out of the interior of its own
target, and follows it with a pure-pursuit law within the unicycle's limits.

Paths come from a **visibility graph** (:func:`shortest_path`): in the plane with polygonal
obstacles a shortest path is a polyline through obstacle vertices, so the graph of mutually
visible vertices (shapely's vectorised ``relate_pattern`` over all candidate segments, one
call) searched with Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) gives it exactly for
the polygons. The regions are simplified and inflated polygons (shapely ``buffer``), only
their convex vertices are nodes (a reflex vertex is never on a shortest path), and only the
obstacles the path meets are added, one round at a time (most transits meet none or a few
regions, so the graph stays small).

Examples
--------
A disc of radius 1 between start and goal: the path goes round it.

>>> import numpy as np, shapely
>>> from perimctl.navigation.planning import shortest_path
>>> disc = shapely.Point(0.0, 0.0).buffer(1.0, quad_segs=16)
>>> path = shortest_path((-3.0, 0.0), (3.0, 0.0), [disc])
>>> length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
>>> exact = 2 * np.sqrt(8.0) + 2 * (np.pi / 2 - np.arccos(1 / 3))   # tangent, arc, tangent
>>> bool(abs(length - exact) / exact < 0.01), bool(length >= 6.0)
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .._validate import positive
from ..errors import InputError

__all__ = ["HazardAwareTransit", "TransitReport", "shortest_path"]


def _convex_vertices(poly: shapely.Polygon) -> NDArray[np.float64]:
    """Vertices of ``poly``'s exterior where the interior angle is below 180 degrees."""
    ring = shapely.orient_polygons(poly).exterior if hasattr(shapely, "orient_polygons") \
        else shapely.geometry.polygon.orient(poly, 1.0).exterior  # fmt: skip
    p = np.asarray(ring.coords)[:-1]
    if len(p) < 3:
        return p
    a, b = np.roll(p, 1, axis=0) - p, np.roll(p, -1, axis=0) - p
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return p[cross < 0.0]  # counter-clockwise ring: a left turn is convex


def _visibility_path(
    start: NDArray, goal: NDArray, obstacles: Sequence[shapely.Polygon]
) -> NDArray[np.float64] | None:
    """Shortest polyline from ``start`` to ``goal`` avoiding the obstacles' interiors."""
    if not obstacles:
        return np.array([start, goal])
    nodes = np.vstack([start, goal, *[_convex_vertices(o) for o in obstacles]])
    n = len(nodes)
    i, j = np.triu_indices(n, 1)
    segs = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    union = shapely.union_all(list(obstacles))
    shapely.prepare(union)
    blocked = shapely.relate_pattern(union, segs, "T********")  # interiors meet
    ok = ~blocked
    w = np.hypot(*(nodes[i[ok]] - nodes[j[ok]]).T)
    graph = coo_matrix((w, (i[ok], j[ok])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    path = [1]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    return nodes[path[::-1]]


def shortest_path(
    start: Sequence[float] | NDArray,
    goal: Sequence[float] | NDArray,
    obstacles: Sequence[shapely.Polygon],
    *,
    max_rounds: int = 20,
) -> NDArray[np.float64] | None:
    """Shortest path from ``start`` to ``goal`` that does not enter any obstacle's interior.

    Obstacles are added lazily: the path is planned around the obstacles met so far, then
    checked against all of them; any it crosses joins the set and the path is replanned.

    Parameters
    ----------
    start, goal : (2,) array_like
        Outside every obstacle's interior (on a boundary is allowed).
    obstacles : sequence of shapely.Polygon
    max_rounds : int
        Rounds of the lazy inclusion before giving up.

    Returns
    -------
    (k, 2) array or None
        The waypoints from ``start`` to ``goal``; None when no path exists (the goal is
        enclosed, or ``start``/``goal`` is inside an obstacle).
    """
    s = np.asarray(start, dtype=float).reshape(2)
    g = np.asarray(goal, dtype=float).reshape(2)
    obs = list(obstacles)
    if not obs:
        return np.array([s, g])
    tree = shapely.STRtree(obs)
    for point in (s, g):
        hit = tree.query(shapely.Point(point), predicate="intersects")
        if any(obs[k].contains_properly(shapely.Point(point)) for k in hit):
            return None
    active: set[int] = set()
    for _ in range(max_rounds):
        path = _visibility_path(s, g, [obs[k] for k in sorted(active)])
        if path is None:
            return None
        line = shapely.LineString(path)
        hits = {int(k) for k in tree.query(line, predicate="intersects")} - active
        crossed = {k for k in hits if obs[k].relate_pattern(line, "T********")}
        if not crossed:
            return path
        active |= crossed
    return None


def _same(a: Sequence[Any], b: Sequence[Any]) -> bool:
    """The same perimeter objects (a refit, merge or split makes new ones)."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


@dataclass(frozen=True)
class TransitReport:
    """What the hazard-aware planner noticed for one robot (see :attr:`HazardAwareTransit.reports`).

    Attributes
    ----------
    robot : int
        Team index.
    kind : {"unreachable", "inside"}
        ``"unreachable"``: no path to the entry point keeps out of the other regions (it
        is enclosed, or inside another region's clearance); the robot then drives straight.
        ``"inside"``: the robot started its transit inside a region's clearance and left
        it by the shortest way out first.
    target : str
        Name of the robot's target perimeter.
    """

    robot: int
    kind: str
    target: str


@dataclass(frozen=True)
class HazardAwareTransit:
    """A :class:`TransitPlanner` whose paths keep out of every hazard region.

    Parameters
    ----------
    clearance : float
        How far (m) the path keeps from every region other than the target: the robot's
        radius plus a margin (default 0.35 m = 0.2 m radius + 0.15 m).
    lookahead : float
        Pure-pursuit lookahead distance along the path (m).
    speed : float or None
        Cruise speed (None: the vehicle's, ``v_max`` of the call; 0.5 m/s by default).
    heading_gain : float
        Steering gain (1/s) towards the lookahead point.
    tolerance : float
        Simplification tolerance of the region outlines (m; the clearance absorbs it).
    replan_distance : float
        The path is replanned when the entry point moved farther than this (m), when the
        target changed, or when a refit, merge or split made the remaining path cross a
        region.

    Examples
    --------
    >>> import numpy as np, perimctl as pc
    >>> plan = pc.HazardAwareTransit()
    >>> isinstance(plan, pc.TransitPlanner)
    True
    """

    clearance: float = 0.35
    lookahead: float = 0.6
    speed: float | None = None
    heading_gain: float = 1.5
    tolerance: float = 0.05
    replan_distance: float = 0.3
    _state: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("clearance", "lookahead", "heading_gain", "tolerance", "replan_distance"):
            object.__setattr__(self, name, positive(f"transit.{name}", getattr(self, name)))
        if self.speed is not None:
            object.__setattr__(self, "speed", positive("transit.speed", self.speed))
        if self.tolerance >= self.clearance:
            raise InputError("transit.tolerance", "must be below the clearance")
        self.reset()

    # ---------------------------------------------------------------- state

    def reset(self) -> None:
        """Forget paths and reports (a :class:`perimctl.World` calls it at every run)."""
        self._state.clear()
        self._state["paths"] = {}  # robot -> (target name, goal, waypoints, perimeters)
        # perimeter -> (obstacle, target): keyed by the object's id while the entry holds the
        # object itself (so the id cannot be reused), pruned to the current perimeters
        self._state["shapes"] = {}
        self._state["reports"] = []
        self._state["planned"] = 0

    @property
    def reports(self) -> tuple[TransitReport, ...]:
        """Unreachable targets and starts inside a region, in the order met."""
        return tuple(self._state["reports"])

    @property
    def n_plans(self) -> int:
        """Paths planned since the last reset (replans included)."""
        return int(self._state["planned"])

    def _report(self, robot: int, kind: str, target: str) -> None:
        rep = TransitReport(robot, kind, target)
        if rep not in self._state["reports"]:
            self._state["reports"].append(rep)

    def _shapes(self, per: Any) -> tuple[shapely.Polygon, shapely.Polygon]:
        """(inflated obstacle, target interior) polygons of a perimeter (cached by object)."""
        cache = self._state["shapes"]
        entry = cache.get(id(per))
        got = entry[1] if entry is not None and entry[0] is per else None
        if got is None:
            region = shapely.Polygon(per.calculated_samples)
            if not region.is_valid:
                region = shapely.make_valid(region).buffer(0)
            tol = self.tolerance
            obstacle = region.simplify(tol).buffer(self.clearance + tol, quad_segs=3)
            inner = region.buffer(-2 * tol).simplify(tol)
            got = (obstacle, inner)
            cache[id(per)] = (per, got)
        return got

    # ---------------------------------------------------------------- planning

    def _plan(
        self, robot: int, pos: NDArray, goal: NDArray, target: Any, perimeters: Sequence[Any],
        *, new: bool,
    ) -> NDArray[np.float64]:  # fmt: skip
        self._state["planned"] += 1
        others = [self._shapes(p)[0] for p in perimeters if p is not target]
        inner = self._shapes(target)[1]
        obstacles = [*others, *([inner] if not inner.is_empty else [])]
        start = pos
        prefix: list[NDArray] = []
        point = shapely.Point(pos)
        inside = [o for o in others if o.contains(point)]
        if inside:  # leave by the shortest way out first
            if new:  # (later, a robot within the margin of its path is not "inside")
                self._report(robot, "inside", target.name)
            ring = shapely.union_all(inside).exterior
            exit_pt = np.asarray(ring.interpolate(ring.project(point)).coords[0])
            out = exit_pt + 0.02 * (exit_pt - pos) / max(np.hypot(*(exit_pt - pos)), 1e-12)
            prefix, start = [pos], out
        path = shortest_path(start, goal, obstacles)
        if path is None:
            self._report(robot, "unreachable", target.name)
            path = np.array([start, goal])
        return np.vstack([*prefix, path]) if prefix else path

    def _path(
        self, robot: int, pos: NDArray, goal: NDArray, perimeters: Sequence[Any]
    ) -> NDArray[np.float64]:
        paths = self._state["paths"]
        old = paths.get(robot)
        # the target is the perimeter the goal (its entry point) lies on: the previous one
        # while the goal still does (one closest-point query), else the nearest of all
        target = None
        if old is not None:
            last = next((p for p in perimeters if p.name == old[0]), None)
            if last is not None and float(last.closest_point(goal[None]).distance[0]) < 1e-6:
                target = last
        if target is None:
            target = min(perimeters, key=lambda p: float(p.closest_point(goal[None]).distance[0]))
        new = old is None or old[0] != target.name
        fresh = new or float(np.hypot(*(old[1] - goal))) > self.replan_distance
        if not fresh and not _same(old[3], perimeters):
            # the regions moved: keep the path while what is left of it stays clear
            rest = np.vstack([pos, old[2]])
            others = [self._shapes(p)[0] for p in perimeters if p is not target]
            if others:
                line = shapely.LineString(rest) if len(rest) > 1 else shapely.Point(pos)
                union = shapely.union_all(others)
                fresh = bool(union.relate_pattern(line, "T********"))
            if not fresh:
                paths[robot] = (old[0], old[1], old[2], tuple(perimeters))
        if fresh:
            waypoints = self._plan(robot, pos, goal, target, perimeters, new=new)[1:]
            paths[robot] = (target.name, goal.copy(), waypoints, tuple(perimeters))
        return paths[robot][2]

    def _pursue(self, robot: int, pos: NDArray, waypoints: NDArray) -> NDArray:
        """The lookahead point; waypoints already reached are dropped."""
        k = 0
        while k < len(waypoints) - 1 and np.hypot(*(waypoints[k] - pos)) < self.lookahead:
            k += 1
        if k:
            entry = self._state["paths"][robot]
            self._state["paths"][robot] = (entry[0], entry[1], waypoints[k:], entry[3])
        return waypoints[k]

    def command(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        robots: NDArray[np.int64] | None = None,
        v_max: float = 0.5,
    ) -> NDArray[np.float64]:
        """Commands ``(v, w)`` that follow each robot's planned path to its entry point."""
        p = np.asarray(poses, dtype=float)
        g = np.asarray(goals, dtype=float)
        ids = np.arange(len(p)) if robots is None else np.asarray(robots)
        speed = v_max if self.speed is None else min(self.speed, v_max)
        shapes = self._state["shapes"]
        if len(shapes) > 2 * len(perimeters):  # forget the outlines of replaced perimeters
            keep = {id(q) for q in perimeters}
            for key in [k for k in shapes if k not in keep]:
                del shapes[key]
        out = np.empty((len(p), 2))
        for row, (pose, goal, robot) in enumerate(zip(p, g, ids, strict=True)):
            pos = pose[:2]
            waypoints = self._path(int(robot), pos, goal[:2], perimeters) if perimeters \
                else goal[None, :2]  # fmt: skip
            aim = self._pursue(int(robot), pos, waypoints)
            heading = math.atan2(aim[1] - pos[1], aim[0] - pos[0])
            alpha = (heading - pose[2] + math.pi) % (2.0 * math.pi) - math.pi
            out[row, 0] = speed * max(math.cos(alpha), 0.0)
            out[row, 1] = self.heading_gain * alpha
        return out
