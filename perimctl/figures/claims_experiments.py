"""The claims of one experiment each (Sec. 4.2-4.6), checked against its run.

One check per experiment, ``_exp1`` ... ``_exp7`` (:data:`_SPECIFIC` maps the key to it):
the shape a perimeter takes, the merges and splits and their times, who goes where after
them, which robots step inside a perimeter. :func:`perimctl.figures.assess_experiment`
adds them after the claims every experiment is checked for
(:mod:`perimctl.figures.claims`); the records and the readings of a run they share are in
:mod:`perimctl.figures.claims_base`.

Examples
--------
>>> from perimctl.figures.claims_base import Evidence
>>> from perimctl.figures.claims_experiments import _SPECIFIC
>>> from perimctl.sim.result import _example_result
>>> [(c.id, c.verdict) for c in _SPECIFIC["exp1"](_example_result(), Evidence())]
[('shape', 'differs'), ('all-track', 'differs')]
>>> sorted(_SPECIFIC)
['exp1', 'exp2', 'exp3', 'exp4', 'exp5', 'exp6', 'exp7']
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from shapely.ops import nearest_points

from ..sim.result import EventRecord, PerimeterSnapshot, SimulationResult
from .claims_base import (
    NOT_TESTABLE,
    Claim,
    Evidence,
    _final_ids,
    _name_index,
    _polys,
    _row,
    _sequence,
    _settled,
    _snap_at,
    _snap_before,
    _tracking,
    _verdict,
    tracking_demand,
)
from .summary import coverage_series
from .windows import memo, window

__all__: list[str] = []


def _radial_variation(c: np.ndarray) -> float:
    """(r_max - r_min) / r_mean about the polygon centroid: 0 for a circle."""
    poly = shapely.Polygon(c)
    ctr = np.array(poly.centroid.coords[0])
    r = np.linalg.norm(np.asarray(c) - ctr, axis=1)
    return float((r.max() - r.min()) / r.mean())


def _aspect(c: np.ndarray) -> float:
    """Ratio of the principal axes' spreads of a curve's points (1 for a circle)."""
    x = np.asarray(c, dtype=float)
    ev = np.linalg.eigvalsh(np.cov((x - x.mean(axis=0)).T))
    return float(np.sqrt(ev[-1] / max(ev[0], 1e-12)))


def _shape_change(res: SimulationResult, *, expanding: bool) -> Claim:
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    cid = "shape"
    if not snaps:
        return Claim("shape change", "", "no snapshots", NOT_TESTABLE, "no snapshots", id=cid)
    c0 = np.asarray(next(iter(snaps[0].calculated.values())))
    c1 = np.asarray(next(iter(snaps[-1].calculated.values())))
    a0, a1 = shapely.Polygon(c0).area, shapely.Polygon(c1).area
    v0, v1 = _radial_variation(c0), _radial_variation(c1)
    if expanding:
        ok = a1 > a0 and v1 > 0.2 and v0 < 0.1
        claim, thesis = "the perimeter expands from circle-like to star-like", "circle -> star"
    else:
        ok = a1 < a0 and v1 < 0.1 and v0 > 0.2
        claim, thesis = "the perimeter shrinks from star-like to a circle", "star -> circle"
    return Claim(
        claim,
        thesis,
        f"area {a0:.1f} -> {a1:.1f} m^2; radial variation (r_max - r_min)/r_mean "
        f"{v0:.2f} -> {v1:.2f} (t = {snaps[0].t:.0f} -> {snaps[-1].t:.0f} s)",
        _verdict(ok),
        id=cid,
        kind="input",
    )


def _all_on_one(res: SimulationResult) -> Claim:
    ids = _final_ids(res)
    tr = _tracking(res)[-1]
    ok = len(set(ids)) == 1 and ids[0] is not None and bool(tr.all())
    return Claim(
        "every robot tracks the perimeter at the end",
        "all four track it",
        f"final perimeters {ids}, tracking {tr.tolist()}",
        _verdict(ok),
        id="all-track",
    )


def _exp1(res: SimulationResult, ev: Evidence) -> list[Claim]:
    return [_shape_change(res, expanding=True), _all_on_one(res)]


def _oscillations(res: SimulationResult, ev: Evidence, *, per: float = 10.0) -> Claim:
    """Exp. 2: the demanded w oscillates (its feedback part changes sign) within range."""
    dem = tracking_demand(res, ev)
    tr = _tracking(res)
    parts, ok = [], True
    for r, name in enumerate(res.robot_names):
        sel = tr[:, r]
        if sel.sum() < 2:
            ok = False
            parts.append(f"{name} not tracking")
            continue
        fb = dem[sel, r, 1] - res.references[sel, r, 4]
        changes = int(np.sum(np.diff(np.sign(fb[np.abs(fb) > 1e-3])) != 0))
        span = float(sel.sum() * res.dt)
        rate = changes / span * per
        ok &= rate >= window("w_sign_changes")
        parts.append(f"{name} {rate:.1f}")
    st = _settled(res, tr, window("settle"))
    over = np.abs(dem[st, 1]) > res.w_max * (1 + 1e-9) if st.any() else np.zeros(1, bool)
    tol = window("limit_tol")
    within = float(over.mean()) <= tol
    return Claim(
        "w oscillates, always within range",
        "oscillations of w, always within the possible range (Fig. 4.7)",
        f"sign changes of the demanded w's feedback part per {per:g} s of tracking: "
        f"{', '.join(parts)}; demand beyond the limit in {100 * float(over.mean()):.1f} % of "
        "the steps of settled tracking",
        _verdict(ok and within),
        f"criterion: at least {window('w_sign_changes'):g} sign change(s) per {per:g} s for "
        f"every robot and the demand beyond the limit in at most {100 * tol:g} % of the steps "
        "of settled tracking",
        id="w-oscillations",
    )


def _exp2(res: SimulationResult, ev: Evidence) -> list[Claim]:
    return [_shape_change(res, expanding=False), _all_on_one(res), _oscillations(res, ev)]


def _events_of(res: SimulationResult, kind: str) -> list[EventRecord]:
    return [e for e in sorted(res.events, key=lambda e: e.t) if e.kind == kind]


def _event_claim(
    res: SimulationResult, kind: str, thesis_t: float, half: float, cid: str
) -> tuple[Claim, EventRecord | None]:
    evs = _events_of(res, kind)
    times = ", ".join(f"{e.t:.1f} s" for e in evs) or "none"
    if np.isnan(thesis_t):
        ok = len(evs) == 1
        text, th, note = f"exactly one {kind}", f"one {kind}", ""
    else:
        lo, hi = thesis_t - half, thesis_t + half
        ok = len(evs) == 1 and lo <= evs[0].t <= hi
        text, th = (
            f"exactly one {kind}, at about t = {thesis_t:g} s",
            f"one {kind} at ~{thesis_t:g} s",
        )
        note = f"window [{lo:g}, {hi:g}] s; the scenario's motion is tuned to this time"
    claim = Claim(
        text, th, f"{len(evs)} {kind}(s): {times}", _verdict(ok), note, id=cid, kind="input"
    )
    return claim, (evs[0] if evs else None)


_EXP3_STORY = MappingProxyType(
    {
        "red": (("right", "left"), "stays on the right piece, later moves left"),
        "green": (("left", "right"), "leaves the left piece for the right"),
        "blue": (("left", "right"), "leaves the left piece for the right"),
        "black": (("right", "left"), "briefly tracks the right piece, then goes left"),
    }
)


def _exp3(res: SimulationResult, ev: Evidence) -> list[Claim]:
    out = []
    c, split = _event_claim(res, "split", 26.0, window("exp3_split_half"), "split")
    before = _snap_before(res, split.t) if split is not None else None
    if before is not None and before.calculated:
        c0 = np.asarray(next(iter(before.calculated.values())))
        asp = _aspect(c0)
        out.append(
            Claim(
                "the circle becomes an ellipse before the split",
                "ellipse-like (Fig. 4.9a)",
                f"axis ratio {asp:.2f} at t = {before.t:.0f} s (1 for a circle)",
                _verdict(asp >= window("ellipse_ratio")),
                f"criterion: ratio of the principal spreads >= {window('ellipse_ratio'):g}",
                id="ellipse",
                kind="input",
            )
        )
    out.insert(0, c)
    if split is None or len(split.after) != 2:
        return out
    snap = _snap_at(res, split.t)
    polys = _polys(snap)
    a, b = split.after
    left, right = sorted((a, b), key=lambda p: polys[p].centroid.x if p in polys else 0.0)
    la, ra = polys[left].length, polys[right].length
    out.append(
        Claim(
            "the right piece is the larger",
            "right piece larger",
            f"lengths: left {la:.1f} m, right {ra:.1f} m",
            _verdict(ra > la),
            id="right-larger",
            kind="input",
        )
    )
    k0 = _row(res, split.t)
    side = {left: "left", right: "right"}
    out += _exp3_layout(res, k0, side)
    blk = _name_index(res, "black")
    if blk is not None:
        p = res.poses[k0, blk, :2]
        dist = {pid: float(polys[pid].exterior.distance(shapely.Point(p))) for pid in (left, right)}
        nearest = min(dist, key=lambda k: dist[k])
        goes = res.assigned_id(min(k0 + 1, len(res.time) - 1), blk)
        exit_l, exit_r = nearest_points(polys[left].exterior, polys[right].exterior)
        ex = exit_r if nearest == right else exit_l
        entry = polys[nearest].exterior.interpolate(
            polys[nearest].exterior.project(shapely.Point(p))
        )
        d_exit = float(entry.distance(ex))
        ok = goes == nearest and d_exit < window("exit_dist")
        out.append(
            Claim(
                "black goes to the closest sample (the exit point of the right piece)",
                "closest sample, on the right piece, at its exit point",
                f"nearest piece {side[nearest]} ({dist[nearest]:.2f} m); black assigned to "
                f"{side.get(goes or '', goes)}; its entry point is {d_exit:.2f} m from that "
                "piece's exit point",
                _verdict(ok and nearest == right),
                "criterion: assigned to the nearest piece, the right one, entry within "
                f"{window('exit_dist'):g} m of the exit point",
                id="black-nearest",
            )
        )
    if blk is not None:
        out.append(_black_lost(res, blk, split.t))
    final = _final_ids(res)
    n_left, n_right = final.count(left), final.count(right)
    out.append(
        Claim(
            "two robots per piece at the end",
            "2 + 2",
            f"left {n_left}, right {n_right} (final: {final})",
            _verdict(n_left == 2 and n_right == 2),
            id="two-per-piece",
        )
    )
    swaps = [w for w in getattr(res, "swaps", ()) if w.t >= split.t]
    moves = [
        (w.robot, side.get(w.before, w.before), side.get(w.after, w.after), w.t) for w in swaps
    ]
    want = {n: s for n, (s, _) in _EXP3_STORY.items()}
    good = [m for m in moves if m[0] in want and (m[1], m[2]) == want[m[0]]]
    out.append(
        Claim(
            "after the split robots swap pieces at exit points, in the thesis's directions",
            "red right -> left, green and blue left -> right, black right -> left",
            "; ".join(f"{r} {a} -> {b} at {t:.1f} s" for r, a, b, t in moves) or "no swap",
            _verdict(bool(moves) and len(good) == len(moves)),
            f"{len(good)} of {len(moves)} swaps in the thesis's direction",
            id="swaps",
        )
    )
    for name, (want_seq, text) in _EXP3_STORY.items():
        r = _name_index(res, name)
        if r is None:
            continue
        seq = [side.get(p, p) for p in _sequence(res, r, k0)]
        out.append(
            Claim(
                f"{name} {text}",
                " -> ".join(want_seq),
                " -> ".join(seq) or "unassigned",
                _verdict(tuple(seq) == want_seq),
                id=f"story-{name}",
            )
        )
    return out


#: Where Sec. 4.3 places the robots at the split (Black: on neither, see its own claims).
_EXP3_LAYOUT = MappingProxyType({"red": "right", "green": "left", "blue": "left"})


def _exp3_layout(res: SimulationResult, k0: int, side: dict[str, str]) -> list[Claim]:
    """Exp. 3: the pieces Red, Green and Blue are on at the split (the scene's layout)."""
    k1 = min(k0 + 1, len(res.time) - 1)
    got = {}
    for name in _EXP3_LAYOUT:
        r = _name_index(res, name)
        if r is not None:
            pid = res.assigned_id(k1, r)
            got[name] = side.get(pid or "", str(pid))
    if not got:
        return []
    return [
        Claim(
            "at the split Red is on the right piece, Green and Blue on the left",
            "red right; green, blue left (Sec. 4.3)",
            ", ".join(f"{n} {p}" for n, p in got.items()),
            _verdict(all(got.get(n) == p for n, p in _EXP3_LAYOUT.items())),
            "the piece each robot is assigned right after the split",
            id="layout",
        )
    ]


#: s after the split within which Black must be seen without a perimeter (the default of
#: the window ``lost_window``; the thesis says 'as the split occurs').
LOST_WINDOW = 2.0


def _black_lost(res: SimulationResult, blk: int, t_split: float) -> Claim:
    """Exp. 3: 'as the split occurs, the black robot finds itself not tracking any perimeter'."""
    tr = _tracking(res)
    lw = window("lost_window")
    win = (res.time >= t_split - 1e-9) & (res.time <= t_split + lw)
    off = win & ~tr[:, blk]
    others = [r for r in range(res.n_robots) if r != blk]
    others_on = bool(tr[win][:, others].all()) if others and win.any() else False
    lost = float(off.sum() * res.dt)
    return Claim(
        "as the split occurs Black finds itself not tracking any perimeter",
        "black not tracking (its curve collapsed), the others keep tracking",
        f"black not tracking for {lost:.2f} s of the {lw:g} s after the split; the "
        f"others tracking throughout: {others_on}",
        _verdict(lost > 0 and others_on),
        f"criterion: black out of tracking at some step within {lw:g} s of the split "
        "while the other three track",
        id="black-lost",
    )


def _depth_inside(poly: shapely.Polygon, xy: np.ndarray) -> np.ndarray:
    """Depth (m) of each point inside ``poly`` (0 outside)."""
    if not len(xy):
        return np.zeros(0)
    pts = shapely.points(xy[:, 0], xy[:, 1])
    inside = shapely.contains(poly, pts)
    d = shapely.distance(poly.exterior, pts)
    return np.where(inside, d, 0.0)


def _exp4(res: SimulationResult, ev: Evidence) -> list[Claim]:
    out = []
    c, merge = _event_claim(res, "merge", float("nan"), 0.0, "merge")
    c = Claim(
        "the two circles merge into one perimeter", "one merge", c.measured, c.verdict,
        id="merge", kind="input",
    )  # fmt: skip
    out.append(c)
    if merge is None:
        return out
    k = _row(res, merge.t)
    kb = max(k - 1, 0)
    tr = _tracking(res)
    pre = [res.assigned_id(kb, r) for r in range(res.n_robots)]
    counts = {p: pre.count(p) for p in merge.before}
    ok = all(n == 2 for n in counts.values()) and bool(tr[kb].all())
    out.append(
        Claim(
            "before the merge each robot follows its own circle (two per circle)",
            "2 + 2, all tracking",
            f"just before the merge: {dict(zip(res.robot_names, pre, strict=True))}, tracking "
            f"{tr[kb].tolist()}",
            _verdict(ok),
            id="own-circle",
        )
    )
    final = _final_ids(res)
    ok = len(set(final)) == 1 and final[0] == merge.after[0] and bool(tr[-1].all())
    out.append(
        Claim(
            "every robot keeps tracking the merged perimeter",
            "all four on the merged perimeter",
            f"final perimeters {final}, tracking {tr[-1].tolist()}",
            _verdict(ok),
            id="all-track",
        )
    )
    snap = _snap_at(res, float(res.time[-1]))
    poly = _polys(snap).get(merge.after[0])
    if poly is not None:
        minx, miny, maxx, maxy = poly.bounds
        xm = (minx + maxx) / 2
        cut = poly.intersection(shapely.LineString([(xm, miny - 1), (xm, maxy + 1)]))
        width, height = cut.length, maxy - miny
        sat = np.abs(res.commands[k:, :, 1]) >= res.w_max * (1 - 1e-6)
        out.append(
            Claim(
                "the merged perimeter has a narrow waist that the angular limit makes hard to "
                "follow",
                "narrow waist; robots saturate w and cut inside",
                f"waist width {width:.2f} m vs height {height:.2f} m; |w| saturated "
                f"{100 * sat.mean():.1f} % of robot-steps after the merge",
                _verdict(width < 0.6 * height and bool(sat.any())),
                id="waist",
                kind="input",
            )
        )
        entered = []
        band, depth = window("waist_band"), window("waist_depth")
        for r, name in enumerate(res.robot_names):
            xy = res.poses[k:, r, :2]
            near = np.abs(xy[:, 0] - xm) < band
            dep_all = memo(("depth", id(res), r, k), partial(_depth_inside, poly, xy))
            dep = dep_all[near]
            if dep.size and float(dep.max()) > depth:
                entered.append(name)
        out.append(
            Claim(
                "all robots enter the region at the waist",
                "all four enter the perimeter zone at the narrow passage",
                f"more than {100 * depth:g} cm inside within {band:g} m of the waist: "
                f"{entered or 'none'}",
                _verdict(len(entered) == res.n_robots),
                f"{len(entered)} of {res.n_robots}",
                id="enter-waist",
            )
        )
    if poly is not None:
        out.append(_same_route(res, merge.t, poly))
    red, blue = _name_index(res, "red"), _name_index(res, "blue")
    if red is not None and blue is not None and poly is not None:
        text = "after the merge Red is pushed into the region by Blue (potential field)"
        thesis = "red pushed down/inside by blue; the repulsion prevents a collision"
        pw, pg = window("push_window"), window("push_gain")
        win = (res.time >= merge.t) & (res.time <= merge.t + pw)
        k_m = int(np.argmax(res.time >= merge.t))
        red_depth = memo(
            ("depth", id(res), red, k_m), lambda: _depth_inside(poly, res.poses[k_m:, red, :2])
        )
        dep_on = red_depth[win[k_m:]]
        d_rb = np.hypot(*(res.poses[win, red, :2] - res.poses[win, blue, :2]).T)
        off = ev.without_avoidance
        if off is None:
            out.append(Claim(text, thesis, f"red's depth inside {dep_on.max(initial=0):.2f} m",
                             NOT_TESTABLE, "no run without the potential field to compare with",
                             id="push"))  # fmt: skip
        else:
            w2 = (off.time >= merge.t) & (off.time <= merge.t + pw)
            k2 = int(np.argmax(off.time >= merge.t))
            off_depth = memo(
                ("depth", id(off), red, k2), lambda: _depth_inside(poly, off.poses[k2:, red, :2])
            )
            dep_off = off_depth[w2[k2:]]
            gain = float(dep_on.max(initial=0) - dep_off.max(initial=0))
            close = float(d_rb.min(initial=np.inf))
            ok = gain >= pg and close < ev.avoidance_distance
            out.append(
                Claim(
                    text,
                    thesis,
                    f"red's deepest point inside in the {pw:g} s after the merge: "
                    f"{dep_on.max(initial=0):.2f} m with the potential field, "
                    f"{dep_off.max(initial=0):.2f} m without it; red-blue distance down to "
                    f"{close:.2f} m",
                    _verdict(ok),
                    f"criterion: the repulsion pushes red at least {100 * pg:g} cm deeper than "
                    f"without the potential field while blue is within "
                    f"{ev.avoidance_distance:g} m",
                    id="push",
                )
            )
    return out


#: m: the robots make "the same route" when, where their paths along the merged curve
#: overlap, their offsets from the curve differ on average by at most this (the default of
#: the window ``route_tol``).
ROUTE_TOL = 0.2
#: s after the merge before the routes are compared (the default of ``route_settle``).
ROUTE_SETTLE = 10.0
#: m, the arc-length bins along the merged curve in which the offsets are compared.
ROUTE_BIN = 0.5


def _same_route(res: SimulationResult, t_merge: float, poly: shapely.Polygon) -> Claim:
    """Exp. 4: 'they even make the same route once the merge occurs'.

    Every position from ``route_settle`` s (a window) after the merge on is located along
    the merged curve (arc length, binned by :data:`ROUTE_BIN`) with its signed offset from
    it (positive inside); in every bin two or more robots pass through, the spread of their
    mean offsets says how far their routes differ there.
    """
    settle, tol = window("route_settle"), window("route_tol")
    ring = poly.exterior
    n_bins = max(1, int(ring.length / ROUTE_BIN))
    sel0 = res.time >= t_merge

    def locate() -> list[tuple[np.ndarray, np.ndarray]]:
        out = []
        for r in range(res.n_robots):
            xy = res.poses[sel0, r, :2]
            pts = shapely.points(xy[:, 0], xy[:, 1])
            b = np.minimum((shapely.line_locate_point(ring, pts) / ring.length * n_bins)
                           .astype(int), n_bins - 1)  # fmt: skip
            off = shapely.distance(ring, pts) * np.where(shapely.contains(poly, pts), 1.0, -1.0)
            out.append((b, off))
        return out

    located = memo(("same-route", float(t_merge)), locate)
    keep = res.time[sel0] >= t_merge + settle
    prof = np.full((res.n_robots, n_bins), np.nan)
    for r in range(res.n_robots):
        b, off = located[r][0][keep], located[r][1][keep]
        if not len(b):
            continue
        for k in np.unique(b):
            prof[r, k] = float(off[b == k].mean())
    shared = np.sum(np.isfinite(prof), axis=0) >= 2
    spread = (np.nanmax(prof[:, shared], axis=0) - np.nanmin(prof[:, shared], axis=0)
              if shared.any() else np.zeros(0))  # fmt: skip
    mean = float(spread.mean()) if spread.size else float("nan")
    top = float(spread.max()) if spread.size else float("nan")
    return Claim(
        "after the merge the robots make the same route",
        "'they even make the same route once the merge occurs'",
        f"where two or more robots pass ({100 * float(shared.mean()):.0f} % of the curve, "
        f"from {settle:g} s after the merge): their offsets from the curve differ by "
        f"{100 * mean:.1f} cm on average, at most {100 * top:.1f} cm",
        _verdict(bool(spread.size) and mean <= tol),
        f"criterion: mean spread at most {100 * tol:g} cm",
        id="same-route",
    )


def _largest(snap: PerimeterSnapshot) -> str:
    polys = _polys(snap)
    return max(polys, key=lambda p: polys[p].area)


def _allocation_claim(res: SimulationResult, k: int, cid: str, when: str) -> Claim:
    snap = _snap_at(res, float(res.time[k]))
    big = _largest(snap)
    ids = dict(
        zip(res.robot_names, [res.assigned_id(k, r) for r in range(res.n_robots)], strict=True)
    )
    on_big = sorted(n for n, p in ids.items() if p == big)
    ok = on_big == ["green", "red"] and ids.get("black") == "circle" and ids.get("blue") == "rough"
    return Claim(
        "Red and Green on the largest perimeter, Black on the circle, Blue on the rough one "
        f"({when})",
        "red, green -> largest; black -> circle; blue -> rough",
        f"{ids} (largest: {big!r})",
        _verdict(ok),
        id=cid,
    )


def _static_allocation(res: SimulationResult) -> list[Claim]:
    out = [_allocation_claim(res, len(res.time) - 1, "allocation", "at the end")]
    cs = coverage_series(res)
    n_p = int(cs.n_perimeters[-1])
    out.append(
        Claim(
            "every perimeter covered at the end",
            f"{n_p} of {n_p}",
            f"{int(cs.n_covered[-1])} of {n_p} covered; all covered from "
            f"t = {cs.first_full_coverage()} s",
            _verdict(int(cs.n_covered[-1]) == n_p),
            id="covered",
        )
    )
    mono = bool(np.all(np.diff(cs.n_tracking) >= 0))
    out.append(
        Claim(
            "the number of robots tracking only increases (Fig. 4.24b/c)",
            "non-decreasing until all track",
            f"robots tracking {'never decreases' if mono else 'decreases at some step'}; "
            f"final {int(cs.n_tracking[-1])}",
            _verdict(mono and int(cs.n_tracking[-1]) == res.n_robots),
            id="monotone",
        )
    )
    return out


def _inside_fraction(
    res: SimulationResult, r: int, poly: shapely.Polygon, mask: np.ndarray, *, depth: float = 0.1
) -> float:
    """Fraction of the rows in ``mask`` where robot ``r`` is more than ``depth`` m inside."""
    xy = res.poses[mask, r, :2]
    if not len(xy):
        return 0.0
    core = poly.buffer(-depth)
    return float(shapely.contains_xy(core, xy[:, 0], xy[:, 1]).mean())


def _exp5(res: SimulationResult, ev: Evidence) -> list[Claim]:
    out = _static_allocation(res)
    snap = _snap_at(res, float(res.time[-1]))
    polys = _polys(snap)
    tr = _tracking(res)
    parts = []
    worst = 0.0
    for name in ("blue", "black"):
        r = _name_index(res, name)
        pid = res.assigned_id(len(res.time) - 1, r) if r is not None else None
        if r is None or pid not in polys:
            continue
        f = _inside_fraction(res, r, polys[pid], tr[:, r])
        worst = max(worst, f)
        parts.append(f"{name} {100 * f:.1f} %")
    out.append(
        Claim(
            "Blue and Black never step inside their perimeters",
            "never inside",
            "time more than 10 cm inside while tracking: " + ", ".join(parts),
            _verdict(worst == 0.0),
            "" if worst == 0.0 else "the robot cuts slightly inside (curvature vs w limit)",
            id="never-inside",
        )
    )
    out.append(_on_boundary(res, polys))
    return out


#: m: farther than this from its perimeter's boundary a tracking robot is off it (the
#: default of the window ``off_boundary``).
OFF_BOUNDARY = 0.1


def _on_boundary(res: SimulationResult, polys: dict[str, shapely.Polygon]) -> Claim:
    """Exp. 5: Red and Green on the largest perimeter 'staying on its boundaries every time'."""
    tr = _tracking(res)
    st = _settled(res, tr, window("settle"))
    off_b, tol = window("off_boundary"), window("limit_tol")
    parts, worst = [], 0.0
    for name in ("red", "green"):
        r = _name_index(res, name)
        pid = res.assigned_id(len(res.time) - 1, r) if r is not None else None
        if r is None or pid not in polys:
            parts.append(f"{name} not on a perimeter at the end")
            worst = 1.0
            continue
        if not st[:, r].any():
            parts.append(f"{name} never settled")
            worst = 1.0
            continue
        on = tr[:, r]
        pts = shapely.points(res.poses[on, r, 0], res.poses[on, r, 1])
        ring = polys[pid].exterior
        d_on = memo(("off-boundary", id(res), r, pid), partial(shapely.distance, ring, pts))
        d = d_on[st[on, r]]
        f = float(np.mean(d > off_b))
        worst = max(worst, f)
        parts.append(f"{name} {100 * f:.1f} % (max {100 * float(d.max()):.0f} cm)")
    return Claim(
        "Red and Green stay on the largest perimeter's boundary, the narrow neck included",
        "'staying on its boundaries every time'",
        f"settled tracking steps more than {100 * off_b:g} cm from the boundary: "
        + ", ".join(parts),
        _verdict(worst <= tol),
        f"criterion: at most {100 * tol:g} % of the settled tracking steps",
        id="on-boundary",
    )


def _exp6(res: SimulationResult, ev: Evidence) -> list[Claim]:
    out = _static_allocation(res)
    snap = _snap_at(res, float(res.time[-1]))
    big = _largest(snap)
    poly = _polys(snap)[big]
    parts, ok = [], True
    for name in ("blue", "black"):
        r = _name_index(res, name)
        if r is None:
            continue
        not_big = res.assigned[:, r] != res.perimeter_ids.index(big)
        f = _inside_fraction(res, r, poly, not_big)
        ok &= f > 0
        parts.append(f"{name} {100 * f:.1f} % of its time on other tasks")
    out.append(
        Claim(
            "Blue and Black cross the largest perimeter on their way",
            "both cross it",
            "inside the largest: " + ", ".join(parts),
            _verdict(ok),
            id="cross",
        )
    )
    return out


def _exp7(res: SimulationResult, ev: Evidence) -> list[Claim]:
    out = []
    cs = coverage_series(res)
    tr_all = _tracking(res)
    k_all = int(np.argmax((res.assigned >= 0).all(axis=1)))
    out.append(_allocation_claim(res, k_all, "initial-allocation", "initial allocation"))
    t_full = cs.first_full_coverage()
    ch = window("covered_half")
    ok = t_full is not None and abs(t_full - 20.0) <= ch
    out.append(
        Claim(
            "all perimeters covered by about t = 20 s",
            "~20 s",
            f"first full coverage at {t_full} s",
            _verdict(ok),
            f"window {20 - ch:g}-{20 + ch:g} s; follows from the start poses and the allocation",
            id="covered-20",
        )
    )
    half = window("exp7_event_half")
    cm, merge = _event_claim(res, "merge", 80.0, half, "merge")
    cspl, split = _event_claim(res, "split", 90.0, half, "split")
    out += [cm, cspl]
    if merge is not None and split is not None:
        out.append(
            Claim(
                "the merge comes before the split",
                "merge ~80 s, split ~90 s (Fig. 4.24d; the text says 'simultaneously')",
                f"merge {merge.t:.1f} s, split {split.t:.1f} s",
                _verdict(merge.t < split.t),
                id="order",
                kind="input",
            )
        )
    if merge is not None:
        k = _row(res, merge.t)
        before = int(cs.n_tracking[max(k - 1, 0)])
        k_after = k + round(window("merge_after") / res.dt)
        after = int(cs.n_tracking[min(k_after, len(cs.time) - 1)])
        out.append(
            Claim(
                "at the merge the number of robots tracking stays the same",
                "unchanged",
                f"{before} before, {after} {window('merge_after'):g} s after",
                _verdict(before == after),
                id="merge-tracking",
            )
        )
    blue = _name_index(res, "blue")
    if merge is not None and blue is not None:
        out.append(_blue_stays(res, blue, merge, split))
    if split is not None and blue is not None:
        k = _row(res, split.t)
        k1 = min(k + 1, len(res.time) - 1)
        ids = [res.assigned_id(k1, r) for r in range(res.n_robots)]
        new_blue = ids[blue]
        others = {ids[r] for r in range(res.n_robots) if r != blue}
        reassigned = new_blue in split.after and new_blue not in others
        out.append(
            Claim(
                "Blue is reassigned to the uncovered split piece",
                "blue -> uncovered piece",
                f"after the split blue -> {new_blue!r}; pieces {list(split.after)}; "
                f"assignment {dict(zip(res.robot_names, ids, strict=True))}",
                _verdict(reassigned),
                id="blue-reassigned",
            )
        )
        pid = res.perimeter_ids.index(new_blue) if new_blue in res.perimeter_ids else -2
        on = tr_all[:, blue] & (res.assigned[:, blue] == pid)
        later = np.flatnonzero(on & (res.time > split.t))
        t_reach = float(res.time[later[0]]) if later.size else None
        kr = int(later[0]) if later.size else len(res.time)
        polys = _polys(_snap_at(res, split.t))
        path = res.poses[k : kr + 1, blue, :2]
        crossed = [
            p
            for p, poly in polys.items()
            if p != new_blue
            and len(path)
            and shapely.contains_xy(poly.buffer(-0.1), path[:, 0], path[:, 1]).any()
        ]
        out.append(
            Claim(
                "Blue passes through a perimeter on its way to the new piece",
                "crosses a perimeter (undesired, out of scope)",
                f"blue's path from the split to its new piece crosses: {crossed or 'none'}",
                _verdict(bool(crossed)),
                id="blue-crosses",
            )
        )
        out.append(_blue_arrival(t_reach, split.t))
    if split is not None:
        out += _after_split(res, cs, split, _name_index(res, "black"))
    if merge is not None:
        out.append(_merged_kept(res, merge))
    n_p = int(cs.n_perimeters[-1])
    out.append(
        Claim(
            "every perimeter covered at the end",
            "all covered",
            f"{int(cs.n_covered[-1])} of {n_p} covered at t = {cs.time[-1]:.0f} s",
            _verdict(int(cs.n_covered[-1]) == n_p),
            id="covered",
        )
    )
    return out


#: Sec. 4.7: 'Until the blue vehicle reaches its goal, at approximately second 120.0'.
ARRIVAL_T = 120.0
#: s, half-width of the arrival window (the default of the window ``arrival_half``).
ARRIVAL_HALF = 10.0
#: Sec. 4.7's split time, 'approximately second 90.0': the relative form of the arrival
#: window is the measured split plus ``ARRIVAL_T - SPLIT_T``.
SPLIT_T = 90.0


def _blue_arrival(t_reach: float | None, t_split: float) -> Claim:
    """Exp. 7: Blue's arrival, on the thesis's absolute time scale beside the relative one.

    The window ``arrival_form`` says which decides (0: absolute, ``ARRIVAL_T``; 1: the
    measured split plus ``ARRIVAL_T - SPLIT_T``); the other form's verdict is shown.
    """
    half = window("arrival_half")
    centres = {"absolute": ARRIVAL_T, "relative": t_split + ARRIVAL_T - SPLIT_T}
    ok = {f: t_reach is not None and abs(t_reach - c) <= half for f, c in centres.items()}
    form = "relative" if window("arrival_form") else "absolute"
    other = "absolute" if form == "relative" else "relative"
    c0 = centres[form]
    dt_reach = None if t_reach is None else t_reach - t_split
    return Claim(
        f"Blue reaches its new perimeter at about t = {ARRIVAL_T:g} s",
        f"split ~{SPLIT_T:g} s -> arrival ~{ARRIVAL_T:g} s (Sec. 4.7)",
        f"blue tracking its new perimeter from {t_reach} s"
        + ("" if dt_reach is None else f", {dt_reach:.1f} s after the split")
        + f"; the {other} window ({centres[other]:.1f} +- {half:g} s) gives "
        + ("reproduced" if ok[other] else "differs"),
        _verdict(ok[form]),
        f"window {c0 - half:g}-{c0 + half:g} s ({form}: "
        + (
            "the thesis's own time scale"
            if form == "absolute"
            else f"the measured split plus {ARRIVAL_T - SPLIT_T:g} s"
        )
        + ")",
        id="blue-arrival",
    )


def _blue_stays(
    res: SimulationResult, blue: int, merge: EventRecord, split: EventRecord | None
) -> Claim:
    """Exp. 7: at the merge Blue 'stays tracking' the perimeter it was on (now the merged)."""
    k = _row(res, merge.t)
    k_end = _row(res, split.t) if split is not None and split.t > merge.t else len(res.time) - 1
    pid = res.perimeter_ids.index(merge.after[0]) if merge.after[0] in res.perimeter_ids else -2
    before = res.assigned_id(max(k - 1, 0), blue)
    span = slice(k, max(k_end, k + 1))
    stays = bool(np.all(res.assigned[span, blue] == pid)) and bool(
        _tracking(res)[span, blue].all()
    )
    return Claim(
        "at the merge Blue stays tracking the perimeter it was on (now the merged one)",
        "'as it is too close to the perimeter that it is already tracking it stays tracking it'",
        f"blue on {before!r} before the merge; from the merge to the split assigned to "
        f"{merge.after[0]!r} and tracking throughout: {stays}",
        _verdict(before in merge.before and stays),
        id="blue-stays",
    )


def _after_split(
    res: SimulationResult, cs: Any, split: EventRecord, black: int | None
) -> list[Claim]:
    """Exp. 7 after the split, whichever robot is reassigned: the drop and the recovery."""
    out = []
    k = _row(res, split.t)
    k1 = min(k + 1, len(res.time) - 1)
    full = np.flatnonzero((cs.n_covered == cs.n_perimeters) & (cs.time > split.t))
    kr = int(full[0]) if full.size else len(cs.time)
    seg = cs.n_tracking[k1:kr]
    frac = float(np.mean(seg == res.n_robots - 1)) if seg.size else 0.0
    out.append(
        Claim(
            "robots tracking drop to three after the split until the reassigned robot arrives",
            "three robots tracking, one in transit",
            f"{100 * frac:.0f} % of the steps between the split and full coverage again "
            f"({'never' if not full.size else f'{float(cs.time[kr]):.1f} s'}) have three "
            "robots tracking",
            _verdict(bool(full.size) and frac >= window("three_share")),
            f"criterion: at least {100 * window('three_share'):g} % of those steps",
            id="three-tracking",
        )
    )
    tail = bool(full.size) and bool(np.all(cs.n_covered[kr:] == cs.n_perimeters[kr:]))
    out.append(
        Claim(
            "coverage stays full from the reassigned robot's arrival to the end",
            "all perimeters covered until the end of the simulation",
            "full coverage again "
            + (f"at {float(cs.time[kr]):.1f} s, kept to the end: {tail}" if full.size else "never"),
            _verdict(tail),
            id="full-to-end",
        )
    )
    if black is not None:
        pid = res.assigned_id(k1, black)
        seq = _sequence(res, black, k1)
        ok = pid in split.after and seq == [pid] and bool(_tracking(res)[-1, black])
        out.append(
            Claim(
                "Black keeps one of the split pieces to the end",
                "'the Black vehicle keeps the mission of tracking one of the perimeters that "
                "resulted from the split'",
                f"black after the split: {' -> '.join(seq) or 'unassigned'} (pieces "
                f"{list(split.after)})",
                _verdict(ok),
                id="black-keeps",
            )
        )
    return out


def _merged_kept(res: SimulationResult, merge: EventRecord) -> Claim:
    """Exp. 7: Red and Green keep tracking the region that merged to their perimeter."""
    k = _row(res, merge.t)
    parts, ok = [], True
    for name in ("red", "green"):
        r = _name_index(res, name)
        if r is None:
            ok = False
            continue
        seq = _sequence(res, r, k)
        ok &= seq == [merge.after[0]] and bool(_tracking(res)[-1, r])
        parts.append(f"{name}: {' -> '.join(seq) or 'unassigned'}")
    return Claim(
        "Red and Green keep the merged region to the end",
        "'the Red and Green vehicle keeps on tracking the region that merged'",
        f"from the merge on ({merge.after[0]!r}): " + "; ".join(parts),
        _verdict(ok),
        id="merged-kept",
    )


_SPECIFIC: Mapping[str, Any] = MappingProxyType(
    {
        "exp1": _exp1,
        "exp2": _exp2,
        "exp3": _exp3,
        "exp4": _exp4,
        "exp5": _exp5,
        "exp6": _exp6,
        "exp7": _exp7,
    }
)
