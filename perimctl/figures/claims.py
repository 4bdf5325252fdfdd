"""What the thesis reports for each experiment, checked against a run (Sec. 4.2-4.7).

:func:`assess_experiment` turns a :class:`perimctl.SimulationResult` into a
tuple of :class:`Claim` -- the thesis's statement, what the thesis reports,
what the run measured, and a verdict (``"reproduced"`` or ``"differs"``, with
the reason). Every experiment gets the common claims (limits hold, no
collision, tracking errors tend to zero) plus its own (event times, who goes
where).

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> claims = pf.assess_experiment("exp1", _example_result())
>>> claims[0].claim, claims[0].verdict
('actuator limits hold (|v| <= 0.5 m/s, |w| <= pi/8 rad/s)', 'reproduced')
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from types import MappingProxyType

import numpy as np
import shapely

from ..sim.result import EventRecord, PerimeterSnapshot, SimulationResult
from .summary import coverage_series

__all__ = ["THESIS_REPORTS", "Claim", "assess_experiment", "claims_from_dicts"]

REPRODUCED, DIFFERS = "reproduced", "differs"

#: What the thesis reports for each experiment (one paragraph each, Sec. 4.2-4.6).
THESIS_REPORTS: Mapping[str, str] = MappingProxyType(
    {
        "exp1": "Four robots starting at opposed positions all track one perimeter that expands "
        "under severe perturbation from a circle-like to a star-like shape (Fig. 4.3); the "
        "actuators stay within their limits (Fig. 4.4) and the tracking errors tend to zero "
        "(Fig. 4.5).",
        "exp2": "The reverse of Experiment 1: a star-like perimeter shrinks into a circle and the "
        "four robots keep tracking it (Fig. 4.6); oscillations of w, always within range "
        "(Fig. 4.7); errors tend to zero (Fig. 4.8).",
        "exp3": "A circle stretches into an ellipse and splits in two at about t = 26 s "
        "(Fig. 4.9). "
        "Red stays on the larger right piece and later moves left; Green and Blue leave the left "
        "piece for the right one at its exit point; Black loses its curve, briefly tracks the "
        "right piece, then goes left; two robots per piece at the end (Figs. 4.9-4.11).",
        "exp4": "Two circles growing at the same rate merge into one hippopede-like perimeter with "
        "a narrow waist; all robots keep tracking the merged perimeter, entering the region at "
        "the waist because of the angular-speed limit; Red is pushed by Blue through the "
        "potential field (Figs. 4.12-4.14).",
        "exp5": "Three static perimeters; the team starts together at the top; Red and Green are "
        "allocated to the largest (complex, narrow part at the bottom), Blue and Black one each "
        "to the others; every perimeter covered, no collision; Blue and Black never step inside "
        "their perimeters (Figs. 4.15-4.17, 4.24b).",
        "exp6": "The scene of Experiment 5 with the team starting at the bottom: same allocation; "
        "Blue and Black cross the largest perimeter on their way (Figs. 4.18-4.20, 4.24c).",
        "exp7": "The scene made dynamic: all perimeters covered by about t = 20 s; the two close "
        "perimeters merge at about t = 80 s; the isolated one expands and splits at about "
        "t = 90 s; Blue is reassigned to the uncovered piece (crossing a perimeter) and reaches "
        "it at about t = 120 s; every perimeter covered at the end (Figs. 4.21-4.23, 4.24d).",
    }
)


@dataclass(frozen=True)
class Claim:
    """One statement of the thesis checked against a run.

    Attributes
    ----------
    claim : str
        The statement.
    thesis : str
        What the thesis reports (value or description).
    measured : str
        What the run measured.
    verdict : str
        ``"reproduced"`` or ``"differs"``.
    note : str
        Why it differs, or how it was measured.
    """

    claim: str
    thesis: str
    measured: str
    verdict: str
    note: str = ""

    def as_dict(self) -> dict[str, str]:
        """Plain dict (for ``claims.json``)."""
        return asdict(self)


def claims_from_dicts(items: Sequence[dict]) -> tuple[Claim, ...]:
    """Inverse of :meth:`Claim.as_dict` over a list."""
    return tuple(Claim(**d) for d in items)


def _verdict(ok: bool) -> str:
    return REPRODUCED if ok else DIFFERS


def _tracking(res: SimulationResult) -> np.ndarray:
    if "tracking" not in res.phase_names:
        return np.zeros(res.assigned.shape, dtype=bool)
    return res.phase == res.phase_code("tracking")


def _pos_err(res: SimulationResult) -> np.ndarray:
    return np.hypot(res.errors[..., 0], res.errors[..., 1])


def _snap_at(res: SimulationResult, t: float) -> PerimeterSnapshot:
    """The snapshot at or right after ``t`` (the last one if none is later)."""
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    if not snaps:
        raise ValueError(f"run {res.scenario!r} stored no perimeter snapshots to check")
    for s in snaps:
        if s.t >= t - 1e-6:
            return s
    return snaps[-1]


def _polys(snap: PerimeterSnapshot) -> dict[str, shapely.Polygon]:
    return {pid: shapely.Polygon(np.asarray(c)) for pid, c in snap.calculated.items()}


def _radial_variation(c: np.ndarray) -> float:
    """(r_max - r_min) / r_mean about the polygon centroid: 0 for a circle."""
    poly = shapely.Polygon(c)
    ctr = np.array(poly.centroid.coords[0])
    r = np.linalg.norm(np.asarray(c) - ctr, axis=1)
    return float((r.max() - r.min()) / r.mean())


def _final_ids(res: SimulationResult) -> list[str | None]:
    return [res.assigned_id(len(res.time) - 1, r) for r in range(res.n_robots)]


def _name_index(res: SimulationResult, name: str) -> int | None:
    return res.robot_names.index(name) if name in res.robot_names else None


def _sequence(res: SimulationResult, r: int, k0: int) -> list[str]:
    """Distinct consecutive perimeters robot ``r`` was assigned from row ``k0`` on."""
    ids = res.assigned[k0:, r]
    out: list[str] = []
    for i in ids[np.r_[True, ids[1:] != ids[:-1]]]:
        if i >= 0:
            name = res.perimeter_ids[int(i)]
            if not out or out[-1] != name:
                out.append(name)
    return out


# ------------------------------------------------------------------ common claims


def _common(res: SimulationResult, *, settle: float = 10.0, tol: float = 0.2) -> list[Claim]:
    out = []
    vmax = float(np.max(np.abs(res.commands[..., 0]))) if res.commands.size else 0.0
    wmax = float(np.max(np.abs(res.commands[..., 1]))) if res.commands.size else 0.0
    ok = vmax <= res.v_max * (1 + 1e-9) and wmax <= res.w_max * (1 + 1e-9)
    out.append(
        Claim(
            "actuator limits hold (|v| <= 0.5 m/s, |w| <= pi/8 rad/s)",
            "v and w always within range",
            f"max |v| = {vmax:.3f} m/s, max |w| = {wmax:.4f} rad/s (limit {res.w_max:.4f})",
            _verdict(ok),
        )
    )
    d = res.interrobot_distance()
    dmin = float(d.min()) if np.isfinite(d).any() else float("inf")
    out.append(
        Claim(
            "robots never collide",
            "no collision (potential fields)",
            f"min inter-robot distance {dmin:.3f} m (2 radii = {2 * res.robot_radius:.2f} m)",
            _verdict(dmin >= 2 * res.robot_radius),
        )
    )
    tr = _tracking(res)
    e = _pos_err(res)
    t_end = float(res.time[-1])
    last = res.time >= t_end - settle
    finals = []
    for r in range(res.n_robots):
        sel = last & tr[:, r]
        finals.append(float(np.sqrt(np.mean(e[sel, r] ** 2))) if sel.sum() > 0 else None)
    all_tr = all(f is not None for f in finals)
    ok = all_tr and max(f for f in finals if f is not None) < tol
    meas = ", ".join(
        f"{n} {'-' if f is None else f'{1000 * f:.1f} mm'}"
        for n, f in zip(res.robot_names, finals, strict=True)
    )
    out.append(
        Claim(
            "tracking errors tend to zero",
            "e_x, e_y -> 0 once on the perimeter",
            f"RMS position error over the last {settle:g} s: {meas}",
            _verdict(ok),
            f"criterion: every robot tracking with RMS < {100 * tol:g} cm (the convergence "
            "radius of the summary)"
            if ok
            else f"a robot is not tracking at the end, or its RMS error is >= {100 * tol:g} cm",
        )
    )
    return out


# ------------------------------------------------------------------ per experiment


def _shape_change(res: SimulationResult, *, expanding: bool) -> Claim:
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    if not snaps:
        return Claim("shape change", "", "no snapshots", DIFFERS, "the run stored no snapshots")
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
    )


def _exp1(res: SimulationResult) -> list[Claim]:
    return [_shape_change(res, expanding=True), _all_on_one(res)]


def _exp2(res: SimulationResult) -> list[Claim]:
    return [_shape_change(res, expanding=False), _all_on_one(res)]


def _events_of(res: SimulationResult, kind: str) -> list[EventRecord]:
    return [e for e in sorted(res.events, key=lambda e: e.t) if e.kind == kind]


def _event_claim(
    res: SimulationResult, kind: str, thesis_t: float, lo: float, hi: float
) -> tuple[Claim, EventRecord | None]:
    evs = _events_of(res, kind)
    times = ", ".join(f"{e.t:.1f} s" for e in evs) or "none"
    ok = len(evs) == 1 and lo <= evs[0].t <= hi
    note = ""
    if ok and abs(evs[0].t - thesis_t) > 5:
        note = f"within [{lo:g}, {hi:g}] s but {evs[0].t - thesis_t:+.1f} s from the thesis"
    elif not ok:
        note = f"expected exactly one {kind} in [{lo:g}, {hi:g}] s"
    claim = Claim(
        f"exactly one {kind}, at about t = {thesis_t:g} s",
        f"one {kind} at ~{thesis_t:g} s",
        f"{len(evs)} {kind}(s): {times}",
        _verdict(ok),
        note,
    )
    return claim, (evs[0] if evs else None)


def _exp3(res: SimulationResult) -> list[Claim]:
    out = []
    c, ev = _event_claim(res, "split", 26.0, 15.0, 40.0)
    out.append(c)
    if ev is None or len(ev.after) != 2:
        return out
    snap = _snap_at(res, ev.t)
    polys = _polys(snap)
    a, b = ev.after
    left, right = sorted((a, b), key=lambda p: polys[p].centroid.x if p in polys else 0.0)
    la, ra = polys[left].length, polys[right].length
    out.append(
        Claim(
            "the right piece is the larger",
            "right piece larger",
            f"lengths: left {la:.1f} m, right {ra:.1f} m",
            _verdict(ra > la),
        )
    )
    final = _final_ids(res)
    n_left, n_right = final.count(left), final.count(right)
    out.append(
        Claim(
            "two robots per piece at the end",
            "2 + 2",
            f"left {n_left}, right {n_right} (final: {final})",
            _verdict(n_left == 2 and n_right == 2),
        )
    )
    k0 = int(np.searchsorted(res.time, ev.t - 1e-9))
    side = {left: "left", right: "right"}
    swaps = [w for w in getattr(res, "swaps", ()) if w.t >= ev.t]
    out.append(
        Claim(
            "after the split robots swap pieces at exit points",
            "swaps at exit points (Sec. 3.3.5)",
            "; ".join(
                f"{w.robot} {side.get(w.before, w.before)} -> {side.get(w.after, w.after)} at "
                f"{w.t:.1f} s"
                for w in swaps
            )
            or "no swap",
            _verdict(bool(swaps)),
        )
    )
    story = {
        "red": (["right", "left"], "stays on the right piece, later moves left"),
        "green": (["left", "right"], "leaves the left piece for the right"),
        "blue": (["left", "right"], "leaves the left piece for the right"),
        "black": (["right", "left"], "briefly tracks the right piece, then goes left"),
    }
    for name, (want, text) in story.items():
        r = _name_index(res, name)
        if r is None:
            continue
        seq = [side.get(p, p) for p in _sequence(res, r, k0)]
        out.append(
            Claim(
                f"{name} {text}",
                " -> ".join(want),
                " -> ".join(seq) or "unassigned",
                _verdict(seq == want),
                ""
                if seq == want
                else "different swap sequence; the swap rule lets a robot leave only a piece "
                "with two robots more than the other, so the thesis's four swaps cannot all "
                "happen (erratum ALC-4.3-EXP3)",
            )
        )
    return out


def _exp4(res: SimulationResult, *, avoidance_distance: float = 1.0) -> list[Claim]:
    out = []
    c, ev = _event_claim(res, "merge", float("nan"), 0.0, float(res.time[-1]))
    c = Claim("the two circles merge into one perimeter", "one merge", c.measured, c.verdict)
    out.append(c)
    if ev is None:
        return out
    final = _final_ids(res)
    tr = _tracking(res)[-1]
    ok = len(set(final)) == 1 and final[0] == ev.after[0] and bool(tr.all())
    out.append(
        Claim(
            "every robot keeps tracking the merged perimeter",
            "all four on the merged perimeter",
            f"final perimeters {final}, tracking {tr.tolist()}",
            _verdict(ok),
        )
    )
    snap = _snap_at(res, float(res.time[-1]))
    poly = _polys(snap).get(ev.after[0])
    if poly is not None:
        # waist: narrowest width across the line joining the two original centres (x = mid)
        minx, miny, maxx, maxy = poly.bounds
        cut = poly.intersection(
            shapely.LineString([((minx + maxx) / 2, miny - 1), ((minx + maxx) / 2, maxy + 1)])
        )
        width, height = cut.length, maxy - miny
        k = int(np.searchsorted(res.time, ev.t))
        sat = np.abs(res.commands[k:, :, 1]) >= res.w_max * (1 - 1e-6)
        out.append(
            Claim(
                "the merged perimeter has a narrow waist that the angular limit makes hard to "
                "follow",
                "narrow waist; robots saturate w and cut inside",
                f"waist width {width:.2f} m vs height {height:.2f} m; |w| saturated "
                f"{100 * sat.mean():.1f} % of robot-steps after the merge",
                _verdict(width < 0.6 * height and bool(sat.any())),
            )
        )
    red, blue = _name_index(res, "red"), _name_index(res, "blue")
    if red is not None and blue is not None:
        k = int(np.searchsorted(res.time, ev.t))
        d = np.hypot(*(res.poses[k:, red, :2] - res.poses[k:, blue, :2]).T)
        dmin = float(d.min()) if d.size else float("inf")
        ok = dmin < avoidance_distance
        out.append(
            Claim(
                "after the merge Red is pushed away by Blue (potential field)",
                "red and blue come very close; the repulsion pushes red inside",
                f"min red-blue distance after the merge {dmin:.2f} m (avoidance acts below "
                f"{avoidance_distance:g} m)",
                _verdict(ok),
                "" if ok else "red and blue never come within the avoidance distance here",
            )
        )
    return out


def _largest(snap: PerimeterSnapshot) -> str:
    polys = _polys(snap)
    return max(polys, key=lambda p: polys[p].area)


def _static_allocation(res: SimulationResult) -> list[Claim]:
    out = []
    snap = _snap_at(res, float(res.time[-1]))
    big = _largest(snap)
    final = dict(zip(res.robot_names, _final_ids(res), strict=True))
    on_big = sorted(n for n, p in final.items() if p == big)
    others = {n: p for n, p in final.items() if p != big}
    ok = on_big == ["green", "red"] and len(set(others.values())) == len(others) == 2
    out.append(
        Claim(
            "Red and Green on the largest perimeter, Blue and Black one each on the others",
            "red, green -> largest; blue, black -> one each",
            f"final: {final} (largest: {big!r})",
            _verdict(ok),
        )
    )
    cs = coverage_series(res)
    n_p = int(cs.n_perimeters[-1])
    out.append(
        Claim(
            "every perimeter covered at the end",
            f"{n_p} of {n_p}",
            f"{int(cs.n_covered[-1])} of {n_p} covered; all covered from "
            f"t = {cs.first_full_coverage()} s",
            _verdict(int(cs.n_covered[-1]) == n_p),
        )
    )
    mono = bool(np.all(np.diff(cs.n_tracking) >= 0))
    out.append(
        Claim(
            "the number of robots tracking only increases (Fig. 4.24b/c)",
            "non-decreasing until all track",
            f"robots tracking {'never decreases' if mono else 'decreases at some step'}; "
            f"final {int(cs.n_tracking[-1])}",
            _verdict(mono),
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


def _exp5(res: SimulationResult) -> list[Claim]:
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
        )
    )
    return out


def _exp6(res: SimulationResult) -> list[Claim]:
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
        )
    )
    return out


def _exp7(res: SimulationResult) -> list[Claim]:
    out = []
    cs = coverage_series(res)
    t_full = cs.first_full_coverage()
    out.append(
        Claim(
            "all perimeters covered by about t = 20 s",
            "~20 s",
            f"first full coverage at {t_full} s",
            _verdict(t_full is not None and t_full <= 30.0),
            "" if t_full is not None and abs(t_full - 20) <= 10 else "more than 10 s off",
        )
    )
    cm, merge = _event_claim(res, "merge", 80.0, 60.0, 100.0)
    cspl, split = _event_claim(res, "split", 90.0, 70.0, 110.0)
    out += [cm, cspl]
    if merge is not None:
        k = int(np.searchsorted(res.time, merge.t))
        before = int(cs.n_tracking[max(k - 1, 0)])
        after = int(cs.n_tracking[min(k + 20, len(cs.time) - 1)])
        out.append(
            Claim(
                "at the merge the number of robots tracking stays the same",
                "unchanged",
                f"{before} before, {after} one second after",
                _verdict(before == after),
            )
        )
    blue = _name_index(res, "blue")
    if split is not None and blue is not None:
        k = int(np.searchsorted(res.time, split.t - 1e-9))
        ids = [
            res.assigned_id(k + 1 if k + 1 < len(res.time) else k, r) for r in range(res.n_robots)
        ]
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
            )
        )
        tr = _tracking(res)[:, blue]
        on = tr & (
            res.assigned[:, blue]
            == (res.perimeter_ids.index(new_blue) if new_blue in res.perimeter_ids else -2)
        )
        later = np.flatnonzero(on & (res.time > split.t))
        t_reach = float(res.time[later[0]]) if later.size else None
        k1 = int(later[0]) if later.size else len(res.time)
        polys = _polys(_snap_at(res, split.t))
        others_p = [p for pid, p in polys.items() if pid != new_blue]
        path = res.poses[k : k1 + 1, blue, :2]
        crossed = [
            pid
            for pid, p in polys.items()
            if pid != new_blue
            and len(path)
            and shapely.contains_xy(p.buffer(-0.1), path[:, 0], path[:, 1]).any()
        ]
        out.append(
            Claim(
                "Blue passes through a perimeter on its way to the new piece",
                "crosses a perimeter (undesired, out of scope)",
                f"blue's path from the split to its new piece crosses: {crossed or 'none'}",
                _verdict(bool(crossed)),
                ""
                if crossed
                else f"blue was already next to the new piece (the {len(others_p)} other "
                "perimeters are not in its way)",
            )
        )
        out.append(
            Claim(
                "Blue reaches its new perimeter at about t = 120 s",
                "~120 s",
                f"blue tracking its new perimeter from {t_reach} s",
                _verdict(t_reach is not None and abs(t_reach - 120) <= 15),
                ""
                if t_reach is not None and abs(t_reach - 120) <= 15
                else "more than 15 s off (depends on where blue is at the split)",
            )
        )
    n_p = int(cs.n_perimeters[-1])
    out.append(
        Claim(
            "every perimeter covered at the end",
            "all covered",
            f"{int(cs.n_covered[-1])} of {n_p} covered at t = {cs.time[-1]:.0f} s",
            _verdict(int(cs.n_covered[-1]) == n_p),
        )
    )
    return out


_SPECIFIC = MappingProxyType(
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


def assess_experiment(key: str, res: SimulationResult) -> tuple[Claim, ...]:
    """The claims of experiment ``key`` checked against ``res`` (common ones first).

    Parameters
    ----------
    key : str
        ``"exp1"`` ... ``"exp7"``.
    res : perimctl.SimulationResult

    Returns
    -------
    tuple of Claim
    """
    out = _common(res)
    fn = _SPECIFIC.get(key)
    if fn is not None and len(res.time) > 1:
        out += fn(res)
    return tuple(out)
