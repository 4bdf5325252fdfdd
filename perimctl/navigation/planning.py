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

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .._validate import positive
from ..errors import InputError
from .transit import TransitBase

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
    # interiors meet <=> the segment meets the obstacles shrunk by a hair (a prepared
    # intersects test, several times faster than the DE-9IM pattern on the union)
    union = shapely.union_all([o.buffer(-1e-7, quad_segs=1) for o in obstacles])
    shapely.prepare(union)
    ok = ~shapely.intersects(union, segs)
    w = np.hypot(*(nodes[i[ok]] - nodes[j[ok]]).T)
    graph = coo_matrix((w, (i[ok], j[ok])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    path = [1]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    return nodes[path[::-1]]


def _lazy_path(
    s: NDArray, g: NDArray, tree: shapely.STRtree, obstacle: Any, *, max_rounds: int = 20,
    skip: frozenset[int] = frozenset(),
) -> NDArray[np.float64] | None:  # fmt: skip
    """:func:`shortest_path` over the obstacles ``obstacle(k)`` indexed (by bounding box) by
    ``tree``; ``skip``: indices that are not obstacles. Shapes are asked for lazily."""
    active: set[int] = set()
    for _ in range(max_rounds):
        path = _visibility_path(s, g, [obstacle(k) for k in sorted(active)])
        if path is None:
            return None
        line = shapely.LineString(path)
        hits = {int(k) for k in tree.query(line)} - active - skip
        crossed = {k for k in hits if obstacle(k).relate_pattern(line, "T********")}
        if not crossed:
            return path
        active |= crossed
    return None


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
    return _lazy_path(s, g, tree, obs.__getitem__, max_rounds=max_rounds)


def _path_length(path: NDArray) -> float:
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


@dataclass(frozen=True)
class TransitReport:
    """What the hazard-aware planner noticed for one robot (see :attr:`HazardAwareTransit.reports`).

    Attributes
    ----------
    robot : int
        Team index.
    kind : {"unreachable", "inside", "stalled"}
        ``"unreachable"``: no path to the entry point keeps out of the other regions (it
        is enclosed, or inside another region's clearance); the robot then drives straight.
        ``"inside"``: the robot started its transit inside a region's clearance and left
        it by the shortest way out first. ``"stalled"``: the robot, in transit, stayed
        within 5 cm of one place for ``stall_time`` (the region constraint of
        :meth:`HazardAwareTransit.keep_out` or collision avoidance held it); its path was
        replanned from where it stood.
    target : str
        Name of the robot's target perimeter.
    position : tuple of float or None
        Where the robot stood when the report was made (``"stalled"``; None for the other
        kinds). Not compared: a robot's report of a kind and target is kept once.
    time : float or None
        The planner's simulated time (s, the sum of the steps it commanded since its last
        reset) when the report was made; not compared.
    """

    robot: int
    kind: str
    target: str
    position: tuple[float, float] | None = field(default=None, compare=False)
    time: float | None = field(default=None, compare=False)


class _Regions:
    """The current perimeters' bounding boxes (inflated by the clearance) in an STRtree."""

    __slots__ = ("index", "pers", "tree", "version")

    def __init__(self, pers: tuple[Any, ...], boxes: NDArray, version: int) -> None:
        self.pers = pers
        self.index = {p.name: j for j, p in enumerate(pers)}
        self.tree = shapely.STRtree(shapely.box(*boxes.T))
        self.version = version


@dataclass(frozen=True)
class HazardAwareTransit(TransitBase):
    """A :class:`TransitPlanner` whose paths keep out of every hazard region.

    For each robot in transit it plans the shortest path (:func:`shortest_path`) from its
    position to its entry point that keeps ``clearance`` from every *other* region and
    out of the interior of its own target, and follows it with a pure-pursuit law
    (``v = speed max(cos alpha, 0)``, ``w = heading_gain alpha`` towards the point
    ``lookahead`` ahead on the path) that the vehicle saturates to its limits. A robot
    that starts inside another region's clearance first leaves it by the shortest way out
    (reported, :attr:`reports`). A target no path reaches is reported and driven at
    straight. Paths are replanned when the entry point moved by more than
    ``replan_distance``, when the target changed (reallocation, swap) and when a refit,
    merge or split made what is left of a path cross a region; the bounding boxes of the
    regions are indexed once per perimeter update and a region's outline is built only
    when a path comes near it.

    Parameters
    ----------
    clearance : float
        How far (m) the path keeps from every region other than the target: the robot's
        radius plus a margin (default 0.35 m = 0.2 m radius + 0.15 m). A team whose
        collision avoidance only slows robots needs at least :meth:`passing_clearance`
        (:meth:`for_team`), or a robot passing one that tracks a region is held by it.
    lookahead : float
        Pure-pursuit lookahead distance along the path (m).
    speed : float or None
        Cruise speed (None: the vehicle's ``v_max``, which the World passes).
    heading_gain : float
        Steering gain (1/s) towards the lookahead point.
    tolerance : float
        Simplification tolerance of the region outlines (m; the clearance absorbs it).
    replan_distance : float
        The path is replanned when the entry point moved farther than this (m) plus 5 %
        of the distance still to go, when the target changed, or when a refit, merge or
        split made the remaining path cross a region.
    recheck_interval : float
        How often (s) the paths are checked against the regions as they move (at once
        after a merge or split), each over its next 10 m. Between checks the region
        constraint of :meth:`keep_out` still stops a robot whose next step would enter a
        region.
    travel_candidates : int
        :meth:`travel_distances` plans, per robot, the paths to its this many nearest
        perimeters (by straight distance) where the straight line is blocked; farther ones
        keep the straight distance, a lower bound of the path's (default 4).
    stall_time : float
        A robot in transit that stays within 5 cm of one place this long (s) is reported
        (``"stalled"``, :attr:`reports`) and its path is replanned from where it stands
        (leaving a region's clearance first); again after each further ``stall_time``.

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
    travel_candidates: int = 4
    recheck_interval: float = 1.0
    stall_time: float = 5.0
    _state: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("clearance", "lookahead", "heading_gain", "tolerance", "replan_distance",
                     "recheck_interval", "stall_time"):  # fmt: skip
            object.__setattr__(self, name, positive(f"transit.{name}", getattr(self, name)))
        if self.speed is not None:
            object.__setattr__(self, "speed", positive("transit.speed", self.speed))
        if self.tolerance >= self.clearance:
            raise InputError("transit.tolerance", "must be below the clearance")
        k = self.travel_candidates
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise InputError("transit.travel_candidates", f"must be an integer >= 0, got {k!r}")
        self.reset()

    # ---------------------------------------------------------------- team

    def passing_clearance(self, radii: Sequence[float], margin: float) -> float:
        """The clearance a path needs for its robot to pass one tracking the region.

        A robot tracking a region drives on its outline; collision avoidance keeps the
        centres of two robots ``i``, ``j`` at least ``r_i + r_j + margin`` apart. A path
        closer to the outline than that meets the tracker at a lateral offset the avoidance
        cannot accept: the two close head-on until it slows both, and a layer that only
        slows (:class:`perimctl.FootprintAvoidance`, the drones' and cars') holds them there
        for good. Hence, with the team's largest footprint ``r`` and the outlines'
        simplification ``tolerance``, ``2 r + margin + tolerance``.

        Parameters
        ----------
        radii : sequence of float
            Every robot's footprint radius (m).
        margin : float
            The collision avoidance's clearance beyond the two footprints (m).

        Examples
        --------
        >>> import perimctl as pc
        >>> round(pc.HazardAwareTransit().passing_clearance((0.2, 0.25), 0.02), 3)
        0.57
        """
        r = max((float(x) for x in radii), default=0.0)
        return 2.0 * r + float(margin) + self.tolerance

    def for_team(self, radii: Sequence[float], margin: float) -> HazardAwareTransit:
        """This planner, or a copy of it whose ``clearance`` is :meth:`passing_clearance`
        where its own is smaller (a team whose collision avoidance only slows robots).

        Examples
        --------
        >>> import perimctl as pc
        >>> plan = pc.HazardAwareTransit()
        >>> plan.for_team((0.25, 0.25), 0.02).clearance, plan.for_team((0.1,), 0.02) is plan
        (0.57, True)
        """
        need = self.passing_clearance(radii, margin)
        if self.clearance >= need:
            return self
        return dataclasses.replace(self, clearance=round(need, 12))

    # ---------------------------------------------------------------- state

    def reset(self) -> None:
        """Forget paths and reports (a :class:`perimctl.World` calls it at every run)."""
        self._state.clear()
        # robot -> (target name, goal at planning, waypoints (None: straight), version)
        self._state["paths"] = {}
        # perimeter -> (perimeter, box, region, obstacle, target interior): keyed by the
        # object's id while the entry holds the object itself (so the id cannot be reused)
        self._state["shapes"] = {}
        self._state["reports"] = []
        self._state["planned"] = 0
        self._state["regions"] = None
        self._state["version"] = 0
        self._state["kept_out"] = 0
        self._state["kept_out_avoidance"] = 0
        # robots on their way out of a region's clearance -> the clearances they leave
        self._state["exiting"] = {}
        self._state["clock"] = 0.0  # simulated time of the commands (sum of dt)
        self._state["checked_at"] = -math.inf  # when the paths were last checked
        self._state["names"] = frozenset()
        self._state["still"] = {}  # robot in transit -> (x, y, clock) where it stood since

    @property
    def reports(self) -> tuple[TransitReport, ...]:
        """Unreachable targets, starts inside a region and stalls, in the order met."""
        return tuple(self._state["reports"])

    @property
    def n_plans(self) -> int:
        """Paths planned since the last reset (replans included)."""
        return int(self._state["planned"])

    @property
    def n_kept_out(self) -> int:
        """Commands :meth:`keep_out` stopped since the last reset (see there)."""
        return int(self._state["kept_out"])

    @property
    def n_kept_out_avoidance(self) -> int:
        """Of :attr:`n_kept_out`, the commands collision avoidance had changed."""
        return int(self._state["kept_out_avoidance"])

    def _report(
        self, robot: int, kind: str, target: str, position: tuple[float, float] | None = None
    ) -> None:
        rep = TransitReport(robot, kind, target, position, round(self._state["clock"], 9))
        if rep not in self._state["reports"]:
            self._state["reports"].append(rep)

    def _stalled(self, robots: list[int], poses: NDArray) -> set[int]:
        """The robots that stood within :data:`_STALL_MOVE` of one place for ``stall_time``
        (their clock restarts; robots no longer in transit are forgotten)."""
        still, clock = self._state["still"], self._state["clock"]
        for r in still.keys() - set(robots):
            del still[r]
        out: set[int] = set()
        for r, (x, y) in zip(robots, poses[:, :2].tolist(), strict=True):
            since = still.get(r)
            if since is None or math.hypot(x - since[0], y - since[1]) > _STALL_MOVE:
                still[r] = (x, y, clock)
            elif clock - since[2] >= self.stall_time - 1e-9:
                still[r] = (x, y, clock)
                out.add(r)
        return out

    def _entry(self, per: Any) -> list[Any]:
        """The cache entry of a perimeter:
        ``[per, box, region, obstacle, interior, core, simplified]``."""
        cache = self._state["shapes"]
        entry = cache.get(id(per))
        if entry is None or entry[0] is not per:
            box = bounding_boxes([per], self.clearance + 2 * self.tolerance)[0]
            entry = cache[id(per)] = [per, box, None, None, None, None, None]
        return entry

    def _region(self, per: Any) -> shapely.Polygon:
        """The region's outline (calculated samples, thinned within the tolerance)."""
        entry = self._entry(per)
        if entry[2] is None:
            region = shapely.Polygon(thinned_samples(per))
            if not region.is_valid:
                region = shapely.make_valid(region).buffer(0)
            entry[2] = region
        return entry[2]

    def _simplified(self, per: Any) -> shapely.Polygon:
        """The outline simplified within the tolerance (the few vertices the rest buffer)."""
        entry = self._entry(per)
        if entry[6] is None:
            entry[6] = self._region(per).simplify(self.tolerance)
        return entry[6]

    def _obstacle(self, per: Any) -> shapely.Polygon:
        """The region inflated by the clearance (from the simplified outline)."""
        entry = self._entry(per)
        if entry[3] is None:
            d = self.clearance + self.tolerance
            entry[3] = _offset(self._simplified(per), d)
        return entry[3]

    def _core(self, per: Any) -> shapely.Polygon:
        """The region inflated by ``clearance - tolerance``: what a planned path is checked
        against when the regions change (hysteresis: a robot that follows its path a
        little inside the clearance does not replan at every update)."""
        entry = self._entry(per)
        if entry[5] is None:
            d = self.clearance - self.tolerance
            entry[5] = _offset(self._simplified(per), d)
        return entry[5]

    def _interior(self, per: Any) -> shapely.Polygon:
        """The target's interior, at least a tolerance inside it (the robot stays outside)."""
        entry = self._entry(per)
        if entry[4] is None:
            entry[4] = self._simplified(per).buffer(-2 * self.tolerance, quad_segs=3)
        return entry[4]

    def _regions(self, perimeters: Sequence[Any]) -> _Regions:
        reg = self._state["regions"]
        pers = tuple(perimeters)
        if reg is not None and _same(reg.pers, pers):
            return reg
        shapes = self._state["shapes"]
        if len(shapes) > 2 * len(pers):  # forget the outlines of replaced perimeters
            keep = {id(q) for q in pers}
            for key in [k for k in shapes if k not in keep]:
                del shapes[key]
        self._state["version"] += 1
        new = [q for q in pers if (e := shapes.get(id(q))) is None or e[0] is not q]
        pad = self.clearance + 2 * self.tolerance
        for q, box in zip(new, bounding_boxes(new, pad), strict=True):
            shapes[id(q)] = [q, box, None, None, None, None, None]
        boxes = np.array([self._entry(q)[1] for q in pers]).reshape(-1, 4)
        reg = self._state["regions"] = _Regions(pers, boxes, self._state["version"])
        return reg

    # ---------------------------------------------------------------- planning

    def _target(self, reg: _Regions, goal: NDArray, hint: str | None) -> int:
        """Index of the perimeter the goal (an entry point) lies on."""
        if hint is not None and hint in reg.index:
            j = reg.index[hint]
            if float(reg.pers[j].closest_point(goal[None]).distance[0]) < 1e-6:
                return j
        cand = reg.tree.query(shapely.Point(goal)).tolist() or list(range(len(reg.pers)))
        if len(cand) == 1:
            return int(cand[0])
        d = [float(reg.pers[k].closest_point(goal[None]).distance[0]) for k in cand]
        return int(cand[int(np.argmin(d))])

    def _plan(
        self, robot: int, pos: NDArray, goal: NDArray, reg: _Regions, j: int, *, new: bool
    ) -> NDArray[np.float64] | None:
        """Waypoints after ``pos`` (None: straight at the goal)."""
        self._state["planned"] += 1
        target = reg.pers[j]
        start, inside = self._way_out(pos, reg, j)
        prefix = None
        if inside:  # leave by the shortest way out first
            if new:  # (later, a robot within the margin of its path is not "inside")
                self._report(robot, "inside", target.name)
            prefix = start
        interior = self._interior(target)
        n = len(reg.pers)

        def obstacle(k: int) -> shapely.Polygon:
            return interior if k == j else self._obstacle(reg.pers[k])

        # the regions left are obstacles again from the exit point on (skipping them
        # would let the rest of the path cut back through the clearance just left)
        skip = frozenset([j]) if interior.is_empty else frozenset()
        path = _lazy_path(start, goal, reg.tree, obstacle, skip=skip) if n else None
        if path is None:
            self._report(robot, "unreachable", target.name)
            path = np.array([start, goal])
        way = path[1:]
        if prefix is not None:
            way = np.vstack([prefix, way])
            # the exit point is reached (or the clearances left), never cut
            self._state["exiting"][robot] = shapely.union_all(
                [self._obstacle(reg.pers[k]) for k in sorted(inside)]
            )
        else:
            self._state["exiting"].pop(robot, None)
        return None if len(way) == 1 else way

    def _way_out(
        self, pos: NDArray, reg: _Regions, j: int
    ) -> tuple[NDArray[np.float64], frozenset[int]]:
        """Where a path from ``pos`` starts: ``pos`` itself when it is outside every region's
        clearance but the target's, else the closest point outside them.

        The way out leaves the union of the clearances (inflated regions) that contain
        ``pos``, together with any other clearance the exit point would fall into (two
        regions closer than twice the clearance), and ends 2 cm beyond the union's outline.
        Returns that start and the indices of the regions left (empty: ``pos`` is outside).
        """
        point = shapely.Point(pos)
        inside = frozenset(
            int(k) for k in reg.tree.query(point)
            if k != j and self._obstacle(reg.pers[k]).contains(point)
        )  # fmt: skip
        start = np.asarray(pos, dtype=float)
        left = inside
        for _ in range(len(reg.pers)):
            if not left:
                break
            union = shapely.union_all([self._obstacle(reg.pers[k]) for k in sorted(left)])
            parts = getattr(union, "geoms", [union])
            piece = next((g for g in parts if g.contains(point)), parts[0])
            ring = piece.exterior
            exit_pt = np.asarray(ring.interpolate(ring.project(point)).coords[0])
            step = exit_pt - pos
            start = exit_pt + 0.02 * step / max(float(np.hypot(*step)), 1e-12)
            there = shapely.Point(start)
            more = frozenset(
                int(k) for k in reg.tree.query(there)
                if k != j and k not in left and self._obstacle(reg.pers[k]).contains(there)
            )  # fmt: skip
            if not more:
                break
            left = left | more
        return start, left

    def _blocked(
        self, reg: _Regions, lines: Any, targets: NDArray, *, target_interior: bool = False
    ) -> NDArray[np.bool_]:
        """Which of the ``lines`` cross a region other than their target (inflated by
        ``clearance - tolerance``), or, with ``target_interior``, the target's interior.

        Without it the target is skipped: a line to the closest point of a curve never
        crosses the curve first.
        """
        out = np.zeros(len(lines), dtype=bool)
        if not len(lines):
            return out
        li, pj = reg.tree.query(lines)
        tg = np.asarray(targets)[li]
        keep = (pj != tg) | target_interior
        li, pj, tg = li[keep], pj[keep], tg[keep]
        if not li.size:
            return out
        geoms = np.array(
            [self._interior(reg.pers[k]) if k == t else self._core(reg.pers[k])
             for k, t in zip(pj.tolist(), tg.tolist(), strict=True)],
            dtype=object,
        )  # fmt: skip
        hit = shapely.relate_pattern(geoms, np.asarray(lines, dtype=object)[li], "T********")
        out[li[hit]] = True
        return out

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
        """Commands ``(v, w)`` that follow each robot's planned path to its entry point.

        The unicycle's pure-pursuit law towards :meth:`aims` (a vehicle of another kind
        follows the same points with its own law, :class:`perimctl.HazardAwareFleetTransit`).
        """
        p = np.asarray(poses, dtype=float)
        aims = self.aims(p, goals, dt=dt, perimeters=perimeters, robots=robots)
        speed = v_max if self.speed is None else min(self.speed, v_max)
        heading = np.arctan2(aims[:, 1] - p[:, 1], aims[:, 0] - p[:, 0])
        alpha = (heading - p[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
        return np.column_stack([speed * np.maximum(np.cos(alpha), 0.0), self.heading_gain * alpha])

    def aims(
        self,
        poses: NDArray[np.float64],
        goals: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        robots: NDArray[np.int64] | None = None,
    ) -> NDArray[np.float64]:
        """``(k, 2)`` pure-pursuit points: where each robot in transit steers this step.

        The point ``lookahead`` ahead on the robot's planned path (the exit point while it
        leaves a region's clearance, the entry point on its last ``lookahead`` and where
        the straight line is clear). Plans, replans and reports as :meth:`command` does
        (which calls it once per step: call one of the two per step).
        """
        p = np.asarray(poses, dtype=float)
        g = np.asarray(goals, dtype=float)
        ids = (np.arange(len(p)) if robots is None else np.asarray(robots)).tolist()
        aims = np.array(g[:, :2], dtype=float)
        if perimeters and len(p):
            reg = self._regions(perimeters)
            paths = self._state["paths"]
            st = self._state
            st["clock"] += dt
            names = frozenset(reg.index)
            due = st["clock"] - st["checked_at"] >= self.recheck_interval - 1e-9
            if names != st["names"]:  # a merge or split: every path is checked now
                due, st["names"] = True, names
            # robots whose path is checked: the regions changed since it was planned
            check = [
                row for row, r in enumerate(ids)
                if r in paths and paths[r][3] != reg.version and paths[r][0] in reg.index
                and not self._moved(paths[r][1], g[row, :2], p[row, :2])
            ] if due else []  # fmt: skip
            if due:
                st["checked_at"] = st["clock"]
            if check:
                lines = [
                    shapely.LineString(_ahead(
                        np.vstack([p[row, :2], g[row, :2]] if paths[ids[row]][2] is None
                                  else [p[row, :2], paths[ids[row]][2]]), _CHECK_AHEAD))
                    for row in check
                ]  # fmt: skip
                tgt = np.array([reg.index[paths[ids[row]][0]] for row in check])
                bad = self._blocked(reg, lines, tgt)
                for row, b in zip(check, bad.tolist(), strict=True):
                    r = ids[row]
                    if b:
                        del paths[r]  # replanned below
                    else:
                        paths[r] = (*paths[r][:3], reg.version)
            for r in self._stalled(ids, p):  # held in place: reported, replanned below
                entry = paths.pop(r, None)
                name = "" if entry is None else entry[0]
                self._report(r, "stalled", name, (float(p[ids.index(r), 0]),
                                                  float(p[ids.index(r), 1])))  # fmt: skip
            for row, r in enumerate(ids):
                pos, goal = p[row, :2], g[row, :2]
                old = paths.get(r)
                stale = old is None or old[0] not in reg.index
                if stale or self._moved(old[1], goal, pos):
                    j = self._target(reg, goal, None if old is None else old[0])
                    name = reg.pers[j].name
                    new = old is None or old[0] != name
                    way = self._plan(r, pos, goal, reg, j, new=new)
                    old = paths[r] = (name, goal.copy(), way, reg.version)
                way = old[2]
                if way is not None:
                    aims[row] = self._pursue(r, pos, way, goal)
        return aims

    def _moved(self, planned: NDArray, goal: NDArray, pos: NDArray) -> bool:
        """The entry point moved too far from where the path was planned to: more than
        ``replan_distance`` plus 5 % of the straight distance still to go (far away, the
        closest point of a perimeter slides along it as the robot goes round things)."""
        d = math.hypot(goal[0] - planned[0], goal[1] - planned[1])
        if d <= self.replan_distance:
            return False
        return d > self.replan_distance + 0.05 * math.hypot(goal[0] - pos[0], goal[1] - pos[1])

    def _pursue(self, robot: int, pos: NDArray, way: NDArray, goal: NDArray) -> NDArray:
        """The pure-pursuit point: ``lookahead`` ahead along the rest of the path.

        Waypoints the robot has passed (its projection on the next leg lies beyond them)
        are dropped; the last waypoint is the entry point as planned, the current one
        replaces it. A robot leaving a region's clearance aims at the exit point itself
        until it is there or out of the clearance (a car, which cannot turn on the spot,
        may not pass within the tolerance of a point that close).
        """
        px, py = float(pos[0]), float(pos[1])
        pts = [(float(x), float(y)) for x, y in way[:-1]]
        pts.append((float(goal[0]), float(goal[1])))
        leaving = self._state["exiting"].get(robot)
        exiting = leaving is not None
        drop = 0
        while drop < len(pts) - 1:
            (ax, ay), (bx, by) = pts[drop], pts[drop + 1]
            reached = math.hypot(px - ax, py - ay) < 2 * self.tolerance or (
                exiting and not leaving.contains(shapely.Point(px, py))
            )
            passed = not exiting and (px - ax) * (bx - ax) + (py - ay) * (by - ay) >= 0.0
            if not (reached or passed):
                break
            drop += 1
            exiting = False
        if not exiting:
            self._state["exiting"].pop(robot, None)
        if drop:
            entry = self._state["paths"][robot]
            kept = None if drop >= len(way) - 1 else way[drop:]
            self._state["paths"][robot] = (entry[0], entry[1], kept, entry[3])
        rest = pts[drop:]
        if exiting:
            return np.array(rest[0])
        left, (qx, qy) = self.lookahead, (px, py)
        for nx, ny in rest:
            seg = math.hypot(nx - qx, ny - qy)
            if seg >= left:
                f = left / seg
                return np.array([qx + f * (nx - qx), qy + f * (ny - qy)])
            left -= seg
            qx, qy = nx, ny
        return np.array(rest[-1])

    # ---------------------------------------------------------------- allocation

    def travel_distances(
        self, positions: NDArray[np.float64], entry_points: NDArray[np.float64],
        perimeters: Sequence[Any],
    ) -> NDArray[np.float64]:  # fmt: skip
        """Path lengths from each robot to each perimeter's entry point (allocation's t_t).

        A :class:`perimctl.allocation.efficiency.TravelDistance`: the straight distance
        where the straight line keeps out of the other regions (inflated by the
        clearance), else the planned path's length, for each robot's
        ``travel_candidates`` nearest perimeters (farther ones keep the straight
        distance, a lower bound). A target no path reaches gets 1e9 m.

        Examples
        --------
        >>> import numpy as np, perimctl as pc
        >>> a = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(0.0, 0.0)), name="A", degree=5)
        >>> b = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(4.0, 0.0)), name="B", degree=5)
        >>> x = np.array([[-3.0, 0.0]])
        >>> e = np.stack([[p.closest_point(x).point[0] for p in (a, b)]])
        >>> d = pc.HazardAwareTransit().travel_distances(x, e, [a, b])
        >>> bool(np.isclose(d[0, 0], 2.0)), bool(d[0, 1] > 6.0)   # B lies behind A
        (True, True)
        """
        x = np.asarray(positions, dtype=float).reshape(-1, 2)
        e = np.asarray(entry_points, dtype=float).reshape(len(x), -1, 2)
        d = np.hypot(e[..., 0] - x[:, None, 0], e[..., 1] - x[:, None, 1])
        R, P = d.shape
        if not (R and P) or self.travel_candidates == 0:
            return d
        reg = self._regions(perimeters)
        k = min(self.travel_candidates, P)
        near = np.argsort(d, axis=1, kind="stable")[:, :k]  # each robot's nearest perimeters
        rr = np.repeat(np.arange(R), k)
        pp = near.reshape(-1)
        lines = shapely.linestrings(np.stack([x[rr], e[rr, pp]], axis=1))
        bad = self._blocked(reg, lines, pp)
        for r, j in zip(rr[bad].tolist(), pp[bad].tolist(), strict=True):
            way = self._plan_quiet(x[r], e[r, j], reg, int(j))
            d[r, j] = 1e9 if way is None else _path_length(way)
        return d

    def _plan_quiet(
        self, pos: NDArray, goal: NDArray, reg: _Regions, j: int
    ) -> NDArray[np.float64] | None:
        """The path of :meth:`_plan` (leaving a region first), without reports or counts."""
        point = shapely.Point(pos)
        inside = frozenset(
            int(k) for k in reg.tree.query(point)
            if k != j and self._obstacle(reg.pers[k]).contains(point)
        )  # fmt: skip
        interior = self._interior(reg.pers[j])

        def obstacle(k: int) -> shapely.Polygon:
            return interior if k == j else self._obstacle(reg.pers[k])

        skip = inside | (frozenset([j]) if interior.is_empty else frozenset())
        path = _lazy_path(pos, goal, reg.tree, obstacle, skip=skip)
        return path

    def allocation_distances(self) -> Callable[..., NDArray[np.float64]]:
        """:meth:`travel_distances`: the default allocation ranks robots by path lengths."""
        return self.travel_distances

    # ---------------------------------------------------------------- safety

    def keep_out(
        self,
        poses: NDArray[np.float64],
        planned: NDArray[np.float64],
        adjusted: NDArray[np.float64],
        *,
        dt: float,
        perimeters: Sequence[Any],
        radius: float,
        robots: NDArray[np.int64] | None = None,
    ) -> NDArray[np.float64]:
        """The region constraint of the safety layer: avoidance never pushes a robot in.

        ``planned`` are this planner's commands of the robots in transit, ``adjusted``
        the same after collision avoidance. Where the adjusted command would move the
        robot's footprint (a disc of ``radius``) into a region other than its target
        within the step (the unicycle's midpoint step of ``dt``) while it is not in one
        now, the robot stops instead (``v = 0``, its turn rate kept): stopping keeps it
        out of every static region and never brings it closer to another robot. The
        check covers every robot in transit, not only those whose command avoidance
        changed: a robot that avoidance pushed off its path comes back to it under the
        pursuit law, whose turning radius could carry it in first.
        :attr:`n_kept_out` counts the stops, :attr:`n_kept_out_avoidance` those of
        commands avoidance had changed.
        """
        out = np.array(adjusted, dtype=float)
        p = np.asarray(poses, dtype=float)
        changed = np.flatnonzero(out[:, 0] != 0.0)
        if not changed.size or not perimeters:
            return out
        v, w = out[changed, 0], out[changed, 1]
        th = p[changed, 2] + 0.5 * w * dt
        nxt = p[changed, :2] + (v * dt)[:, None] * np.column_stack([np.cos(th), np.sin(th)])
        by_avoid = np.any(out != np.asarray(planned), axis=1)
        stop = self.keep_out_stops(p, nxt, changed, by_avoid, perimeters=perimeters,
                                   radius=radius, robots=robots)  # fmt: skip
        out[stop, 0] = 0.0
        return out

    def keep_out_stops(
        self,
        poses: NDArray[np.float64],
        reached: NDArray[np.float64],
        moving: NDArray[np.int64],
        by_avoid: NDArray[np.bool_],
        *,
        perimeters: Sequence[Any],
        radius: float,
        robots: NDArray[np.int64] | None = None,
    ) -> NDArray[np.int64]:
        """The rows :meth:`keep_out` stops, for any vehicle: those of the ``moving`` rows whose
        footprint would be within ``radius`` of a region other than its target at the
        position ``reached`` over the step (one row per ``moving`` row) and is not now.

        ``by_avoid`` flags the rows whose command collision avoidance changed (counted in
        :attr:`n_kept_out_avoidance`). Returns the rows, in increasing order.
        """
        p = np.asarray(poses, dtype=float)
        changed = np.asarray(moving, dtype=np.int64)
        nxt = np.asarray(reached, dtype=float).reshape(-1, 2)
        if not changed.size or not perimeters:
            return np.zeros(0, dtype=np.int64)
        reg = self._regions(perimeters)
        paths = self._state["paths"]
        ids = np.arange(len(p)) if robots is None else np.asarray(robots)
        li, pj = reg.tree.query(shapely.points(nxt), predicate="dwithin", distance=radius)
        stop: set[int] = set()
        for i, k in zip(li.tolist(), pj.tolist(), strict=True):
            row = int(changed[i])
            entry = paths.get(int(ids[row]))
            if i in stop or (entry is not None and entry[0] == reg.pers[k].name):
                continue
            region = self._region(reg.pers[k])
            if region.distance(shapely.Point(nxt[i])) < radius and \
                    region.distance(shapely.Point(p[row, :2])) >= radius:  # fmt: skip
                stop.add(i)
        self._state["kept_out"] += len(stop)
        self._state["kept_out_avoidance"] += int(sum(bool(by_avoid[changed[i]]) for i in stop))
        return np.sort(changed[sorted(stop)]).astype(np.int64)


#: How far (m) a robot in transit may move and still count as standing in one place.
_STALL_MOVE = 0.05

#: How far ahead (m) a path is rechecked against the moving regions (the rest is
#: checked as the robot gets there, or replanned with a sliding entry point).
_CHECK_AHEAD = 10.0


def _ahead(path: NDArray, horizon: float) -> NDArray:
    """The first ``horizon`` metres of a polyline."""
    seg = np.hypot(*np.diff(path, axis=0).T)
    run = np.cumsum(seg)
    k = int(np.searchsorted(run, horizon))
    if k >= len(seg):
        return path
    back = run[k] - horizon
    cut = path[k + 1] - back * (path[k + 1] - path[k]) / max(seg[k], 1e-12)
    return np.vstack([path[: k + 1], cut])


def bounding_boxes(pers: Sequence[Any], pad: float) -> NDArray[np.float64]:
    """``(P, 4)`` bounding boxes (x_min, y_min, x_max, y_max) of the perimeters' calculated
    samples grown by ``pad`` (a :class:`perimctl.Perimeter` has them from its refit)."""
    boxes = [getattr(q, "_bounds", None) for q in pers]
    for i, box in enumerate(boxes):
        if box is None:
            c = np.asarray(pers[i].calculated_samples)
            boxes[i] = (*c.min(axis=0), *c.max(axis=0))
    out = np.array(boxes, dtype=float).reshape(len(pers), 4)
    out[:, :2] -= pad
    out[:, 2:] += pad
    return out


def thinned_samples(per: Any) -> NDArray[np.float64]:
    """The calculated samples thinned to about 200 (their chords stay within a millimetre
    of the curve for the curvatures of the scenes; the tolerances absorb them)."""
    c = np.asarray(per.calculated_samples)
    return c[:: max(1, len(c) // 200)]


def _offset(poly: shapely.Polygon, d: float) -> shapely.Polygon:
    """``poly`` grown by ``d`` with mitred corners (bevelled beyond twice ``d``): it contains
    the round offset and has no more vertices than ``poly``, which keeps the visibility
    graph small (a quarter of the segments of a round offset)."""
    return poly.buffer(d, join_style="mitre", mitre_limit=2.0)


def _same(a: Sequence[Any], b: Sequence[Any]) -> bool:
    """The same perimeter objects (a refit, merge or split makes new ones)."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))
