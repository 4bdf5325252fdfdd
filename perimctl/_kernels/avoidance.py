"""Collision-avoidance kernels: neighbour pairs and the three layers of Algorithm 6.

Called by :mod:`perimctl.navigation.avoidance` (validated API and the proof) and the team kernel.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from . import njit
from .unicycle import _saturate_core

__all__ = [
    "AvoidParams", "_avoid_core", "_pairs_brute", "_pairs_grid", "avoid_params", "neighbour_pairs",
    "pair_radius",
]  # fmt: skip

#: A request below this fraction of ``v_max`` that the safety layer cuts is not "stopped".
STOP_SPEED = 0.05


class AvoidParams(NamedTuple):
    """Constant parameters of :func:`_avoid_core` (built by :func:`avoid_params`)."""

    v_max: float
    w_max: float
    scale: bool  #: "scale" saturation (else "clip")
    d_safe: float  #: clearance 2 radius + margin
    distance: float
    repel_speed: float
    turn_gain: float
    keep_right: float
    attraction_gain: float
    slow_speed: float
    yield_larger: bool
    vector: bool
    closing_only: bool
    priority: bool
    safety: bool
    unblock: bool  #: right-hand rule for robots the safety layer stopped


@njit
def _pairs_brute(xy, radius):  # pragma: no cover - compiled
    """All pairs ``i < j`` (row-major order) at most ``radius`` apart."""
    n = xy.shape[0]
    out = np.empty((n * (n - 1) // 2, 2), dtype=np.int64)
    r2 = radius * radius
    m = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
            if dx * dx + dy * dy <= r2:
                out[m, 0], out[m, 1] = i, j
                m += 1
    return out[:m]


@njit
def _block_pairs(xs, ys, order, a0, a1, b0, b1, r2, lo, hi, m):  # pragma: no cover
    """Pairs between sorted points ``a0 .. a1 - 1`` and ``b0 .. b1 - 1`` (the same cell
    when ``a0 == b0``: each pair once) within ``sqrt(r2)``; as :func:`_grid_pairs`."""
    for a in range(a0, a1):
        xi, yi, i = xs[a], ys[a], order[a]
        for b in range(a + 1 if a0 == b0 else b0, b1):
            dx, dy = xi - xs[b], yi - ys[b]
            if dx * dx + dy * dy <= r2:
                if lo.size:
                    j = order[b]
                    lo[m], hi[m] = min(i, j), max(i, j)
                m += 1
    return m


@njit
def _grid_pairs(xs, ys, order, cell, start, ny, radius, lo, hi):  # pragma: no cover
    """The pairs of :func:`_pairs_grid`, unordered, written to ``lo``, ``hi`` (``lo[q] <
    hi[q]``) when given (else only counted); returns how many. ``xs``, ``ys``: the points
    in cell order; ``cell[c]``, ``start[c] .. start[c + 1]``: the occupied cells' keys
    (increasing) and their points."""
    r2 = radius * radius
    nc = cell.size
    # each cell with its own points, then with the four cells after it (up; right and
    # down, level, up): every pair of neighbouring cells once; the four neighbours' keys
    # grow with the cell's, so four pointers walk the cells once
    offsets = (1, ny - 1, ny, ny + 1)
    at = np.zeros(4, dtype=np.int64)
    m = 0
    for c in range(nc):
        c0, c1 = start[c], start[c + 1]
        m = _block_pairs(xs, ys, order, c0, c1, c0, c1, r2, lo, hi, m)
        for t in range(4):
            want = cell[c] + offsets[t]
            while at[t] < nc and cell[at[t]] < want:
                at[t] += 1
            d = at[t]
            if d < nc and cell[d] == want:
                m = _block_pairs(xs, ys, order, c0, c1, start[d], start[d + 1], r2, lo, hi, m)
    return m


@njit
def _pairs_grid(xy, key, order, ny, radius):  # pragma: no cover - compiled
    """:func:`_pairs_brute`'s pairs, in its order, from a grid of cells.

    ``key[i]`` is point ``i``'s cell ``(gx + 1) ny + gy + 1`` (``gx``, ``gy`` the cell
    indices, from 0; cells at least ``radius`` wide, so that two points within
    ``radius`` of each other are in the same or neighbouring cells; ``ny`` at least the
    largest ``gy`` plus 3), ``order`` sorts the points by cell. The points of
    neighbouring cells are tested as :func:`_pairs_brute` tests them (squared distance at
    most ``radius^2``), so the same pairs are found; two stable counting sorts (by the
    larger index, then the smaller) put them in row-major order. Cost ``O(R + W + P)``
    after the sort, for ``W`` tests of points in neighbouring cells and ``P`` pairs.
    """
    n = xy.shape[0]
    xs, ys, ks = np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
    nc = 0
    for a in range(n):
        i = order[a]
        xs[a], ys[a], ks[a] = xy[i, 0], xy[i, 1], key[i]
        nc += a == 0 or ks[a] != ks[a - 1]
    cell, start = np.empty(nc, dtype=np.int64), np.empty(nc + 1, dtype=np.int64)
    c = 0
    for a in range(n):
        if a == 0 or ks[a] != ks[a - 1]:
            cell[c], start[c] = ks[a], a
            c += 1
    start[nc] = n
    none = np.empty(0, dtype=np.int64)
    m = _grid_pairs(xs, ys, order, cell, start, ny, radius, none, none)
    lo, hi = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    _grid_pairs(xs, ys, order, cell, start, ny, radius, lo, hi)
    out = np.empty((m, 2), dtype=np.int64)
    by_hi = np.empty(m, dtype=np.int64)  # pair indices by hi (stable), then by lo
    at = np.zeros(n + 1, dtype=np.int64)
    for q in range(m):
        at[hi[q] + 1] += 1
    for v in range(n):
        at[v + 1] += at[v]
    for q in range(m):
        by_hi[at[hi[q]]] = q
        at[hi[q]] += 1
    at[:] = 0
    for q in range(m):
        at[lo[q] + 1] += 1
    for v in range(n):
        at[v + 1] += at[v]
    for t in range(m):
        q = by_hi[t]
        r = at[lo[q]]
        out[r, 0], out[r, 1] = lo[q], hi[q]
        at[lo[q]] += 1
    return out


@njit
def _avoid_core(
    p, v, w, goals, still, pairs, dt, prm,
    out_v, out_w, repulsion, resultant, slowed, limited, dist,
):  # pragma: no cover - compiled  # fmt: skip
    """The three layers of :func:`perimctl.avoid_collisions` on validated arrays.

    Returns ``violated``. ``goals`` rows with a NaN mean "no goal"; ``pairs`` are the
    neighbour pairs within the avoidance's pair radius; ``prm`` is the :class:`AvoidParams`
    record. Outputs are written into the ``out_*`` and result arrays.
    """
    (
        v_max, w_max, scale, d_safe, distance, repel_speed, turn_gain, keep_right,
        attraction_gain, slow_speed, yield_larger, vector, closing_only, priority, safety,
        unblock,
    ) = prm  # fmt: skip
    n = p.shape[0]
    n_pairs = pairs.shape[0]
    to_goal = np.zeros((n, 2))
    for k in range(n):
        vk, wk = (0.0, 0.0) if still[k] else (v[k], w[k])
        out_v[k], out_w[k] = _saturate_core(vk, wk, v_max, w_max, scale)
        gx, gy = goals[k, 0], goals[k, 1]
        if math.isfinite(gx) and math.isfinite(gy):
            to_goal[k, 0], to_goal[k, 1] = gx - p[k, 0], gy - p[k, 1]
        repulsion[k, 0] = repulsion[k, 1] = 0.0
        slowed[k] = limited[k] = False
    if n_pairs == 0:  # nobody near anybody: nothing to do
        gain = attraction_gain if vector else 1.0
        for k in range(n):
            resultant[k] = gain * math.hypot(to_goal[k, 0], to_goal[k, 1])
        return False
    hx, hy = np.cos(p[:, 2]), np.sin(p[:, 2])
    normal = np.empty((n_pairs, 2))
    close = np.empty(n_pairs, dtype=np.bool_)
    closing = np.empty(n_pairs, dtype=np.bool_)
    takeover = np.zeros(n)
    violated = False
    inv_far = 1.0 / distance
    cb, sb = math.cos(keep_right), math.sin(keep_right)

    # --- 1. potential-field repulsion (Sec. 3.3.3) -------------------------------------
    for q in range(n_pairs):
        i, j = pairs[q, 0], pairs[q, 1]
        dx, dy = p[i, 0] - p[j, 0], p[i, 1] - p[j, 1]
        d = math.hypot(dx, dy)
        dist[q] = d
        if d > 0.0:
            nx, ny = dx / d, dy / d
        else:  # arbitrary but deterministic; reported as violated
            nx, ny = 1.0, 0.0
        normal[q, 0], normal[q, 1] = nx, ny
        violated |= d < d_safe - 1e-9  # 1 nm: rounding at the clearance
        close[q] = d < distance
        # nominal relative velocity
        rvx = out_v[i] * hx[i] - out_v[j] * hx[j]
        rvy = out_v[i] * hy[i] - out_v[j] * hy[j]
        closing[q] = dx * rvx + dy * rvy < 0.0
        level = min(max((1.0 / max(d, d_safe) - inv_far) / (1.0 / d_safe - inv_far), 0.0), 1.0)
        mag = repel_speed * level if close[q] else 0.0
        px, py = (cb * nx - sb * ny) * mag, (sb * nx + cb * ny) * mag
        repulsion[i, 0] += px
        repulsion[i, 1] += py
        repulsion[j, 0] -= px
        repulsion[j, 1] -= py
        if priority and close[q] and closing[q]:
            takeover[i] = max(takeover[i], level)
            takeover[j] = max(takeover[j], level)
    for k in range(n):
        along = repulsion[k, 0] * hx[k] + repulsion[k, 1] * hy[k]
        lateral = hx[k] * repulsion[k, 1] - hy[k] * repulsion[k, 0]
        vk, wk = _saturate_core(
            out_v[k] + along, (1.0 - takeover[k]) * out_w[k] + turn_gain * lateral,
            v_max, w_max, scale,
        )  # fmt: skip
        out_v[k], out_w[k] = (0.0, 0.0) if still[k] else (vk, wk)

    # --- 2. Algorithm 6's slowing rule ----------------------------------------------------
    for k in range(n):
        if vector:
            resultant[k] = math.hypot(
                attraction_gain * to_goal[k, 0] + repulsion[k, 0],
                attraction_gain * to_goal[k, 1] + repulsion[k, 1],
            )
        else:  # Algorithm 6 lines 2-6 as printed: distances added as scalars
            resultant[k] = math.hypot(to_goal[k, 0], to_goal[k, 1])
    for q in range(n_pairs):
        if not close[q] or (closing_only and not closing[q]):
            continue
        i, j = pairs[q, 0], pairs[q, 1]
        r_i, r_j = resultant[i], resultant[j]
        if not vector:
            r_i, r_j = r_i + dist[q], r_j + dist[q]
        # printed: if r_i < r_j then slow j else slow i  (ties slow i)
        slow_j = r_i < r_j if yield_larger else r_j < r_i
        slowed[j if slow_j else i] = True
    for k in range(n):
        slowed[k] &= not still[k]
        if slowed[k]:
            out_v[k] = min(max(out_v[k], -slow_speed), slow_speed)

    # --- 3. safety layer (proof: avoid_collisions, Notes) ---------------------------------
    if not safety:
        return violated
    want = out_v.copy()  # the speeds the layer is asked for
    _clearance(p, out_v, out_w, pairs, dist, normal, dt, d_safe, limited)
    # --- 4. right-hand rule for robots the layer stopped (no cluster deadlock) -----------
    if unblock and _unblock(want, out_v, out_w, still, limited, v_max, w_max, slow_speed):
        out_v[:] = want  # the whole layer again on the new requests: still proven
        _clearance(p, out_v, out_w, pairs, dist, normal, dt, d_safe, limited)
    return violated


@njit
def _clearance(p, out_v, out_w, pairs, dist, normal, dt, d_safe, limited):  # pragma: no cover
    """The safety layer: clip each ``out_v`` into its proven interval (keeps ``out_w``)."""
    n = p.shape[0]
    n_pairs = pairs.shape[0]
    cx, cy = np.empty(n), np.empty(n)
    for k in range(n):
        half = 0.5 * out_w[k] * dt
        chord = dt * (math.sin(half) / half if half != 0.0 else 1.0)
        cx[k], cy[k] = chord * math.cos(p[k, 2] + half), chord * math.sin(p[k, 2] + half)
    hi = np.full(n, np.inf)
    lo = np.full(n, -np.inf)
    for q in range(n_pairs):
        i, j = pairs[q, 0], pairs[q, 1]
        gap = max(dist[q] - d_safe, 0.0)
        a_i = normal[q, 0] * cx[i] + normal[q, 1] * cy[i]
        a_j = -(normal[q, 0] * cx[j] + normal[q, 1] * cy[j])
        # split the gap in proportion to each robot's intended approach (any split works)
        s_i = max(-out_v[i] * a_i, 0.0)
        s_j = max(-out_v[j] * a_j, 0.0)
        total = s_i + s_j
        share = s_i / total if total > 0.0 else 0.5
        # constraint v_k * a >= -b:  a < 0 -> v_k <= b/(-a);  a > 0 -> v_k >= -b/a
        for k, a, b in ((i, a_i, gap * share), (j, a_j, gap * (1.0 - share))):
            if a < 0.0:
                hi[k] = min(hi[k], b / -a)
            elif a > 0.0:
                lo[k] = max(lo[k], -b / a)
    for k in range(n):
        v_safe = min(max(out_v[k], lo[k]), hi[k]) + 0.0  # (+0.0 turns -0.0 into 0.0)
        limited[k] = v_safe != out_v[k]
        out_v[k] = v_safe


@njit
def _unblock(want, out_v, out_w, still, limited, v_max, w_max, slow_speed):  # pragma: no cover
    """Right-hand rule: a robot the clearance layer stopped turns right and creeps forward.

    A robot is *stopped* when the layer cut a request of at least ``STOP_SPEED`` to less
    than a tenth of it: a neighbour (or several, or a parked robot) stands in its way.
    Its request becomes a clockwise turn at ``w_max`` with a forward creep of
    ``max(slow_speed, v_max / 10)`` (the caller runs the clearance layer again, which
    cuts the creep while the way ahead is still closed): it turns on the spot until its
    heading leaves the blocking neighbours behind and then drives around them on their
    right, the side ``keep_right`` also passes on. Without it, repulsion forces that
    cancel in a cluster (likeliest with ``keep_right`` near pi/2, where the repulsion is
    almost tangential) and the faded nominal steering of the priority rule can leave
    robots pressed at the clearance, stopped for good. ``want`` is overwritten with the
    new requests (the old ones for the others). Returns whether any robot was stopped.
    """
    n = want.shape[0]
    creep = min(v_max, max(slow_speed, 0.1 * v_max))
    stopped = False
    for k in range(n):
        if still[k] or not limited[k]:
            continue
        if abs(want[k]) >= STOP_SPEED * v_max and abs(out_v[k]) < 0.1 * abs(want[k]):
            want[k] = creep
            out_w[k] = -w_max
            stopped = True
    return stopped


def avoid_params(robot: Any, config: Any) -> AvoidParams:
    """The :class:`AvoidParams` record of a robot record and an avoidance configuration.

    The one place the record is built (``robot``: a :class:`perimctl.RobotParams`,
    ``config``: a :class:`perimctl.AvoidanceConfig`).
    """
    return AvoidParams(
        float(robot.v_max),
        float(robot.w_max),
        robot.saturation == "scale",
        robot.min_separation + config.margin,
        config.distance,
        config.repel_speed,
        config.turn_gain,
        config.keep_right,
        config.attraction_gain,
        config.slow_speed,
        config.yield_rule == "larger",
        config.resultant == "vector",
        bool(config.closing_only),
        bool(config.priority),
        bool(config.safety),
        bool(getattr(config, "unblock", True)),
    )


def pair_radius(robot: Any, config: Any, dt: float) -> float:
    """Neighbour radius: repulsion range, or what two robots can close in one step."""
    reach = robot.min_separation + config.margin + 2.0 * robot.v_max * dt
    return max(config.distance, reach) * (1.0 + 1e-9)


def neighbour_pairs(xy: np.ndarray, radius: float, *, brute_max: int = 48) -> np.ndarray:
    """Pairs ``i < j`` of robots at most ``radius`` apart, shape (P, 2), int64, in row-major
    order (by ``i``, then ``j``) whatever the team size.

    For at most ``brute_max`` robots all ``R (R - 1) / 2`` distances (:func:`_pairs_brute`);
    for larger teams the same pairs in the same order from a grid of cells a little wider
    than ``radius`` (:func:`_pairs_grid`, numpy sorting the cells), unless the radius or a
    position is not finite or a coordinate exceeds ``1e9`` radii (then all distances).
    The order matters: the avoidance adds each robot's repulsions in the order of its
    pairs, so a team's commands do not depend on which search found them.
    """
    n = xy.shape[0]
    if n < 2:
        return np.empty((0, 2), dtype=np.int64)
    xy = np.ascontiguousarray(xy, dtype=np.float64)
    radius = float(radius)
    if n > brute_max and radius > 0 and math.isfinite(radius) and np.isfinite(xy).all():
        if float(np.abs(xy).max()) <= 1e9 * radius:
            # (cells 0.1 % wider than the radius: with coordinates up to 1e9 radii the
            # rounding of the cell indices is below 1e-6 of a cell, so a pair within the
            # radius is never two cells apart)
            low = xy.min(axis=0)
            g = np.floor((xy - low) / (1.001 * radius)).astype(np.int64)
            ny = int(g[:, 1].max()) + 3
            key = (g[:, 0] + 1) * ny + (g[:, 1] + 1)
            order = np.argsort(key, kind="stable")
            return _pairs_grid(xy, key, order, np.int64(ny), radius)
    return _pairs_brute(xy, radius)
