"""What the thesis reports for each experiment, checked against a run (Sec. 4.2-4.7).

:func:`assess_experiment` turns a :class:`perimctl.SimulationResult` into a
tuple of :class:`Claim` -- the thesis's statement, what the thesis reports,
what the run measured, and a verdict:

``"reproduced"``
    the measurement meets the stated criterion;
``"differs"``
    it does not (the note says how);
``"not testable"``
    the run cannot show the claim either way (the note says why: e.g. the thesis
    gives no value, or the claim's cause is not exercised).

Every check measures the claim's *cause*, so that removing the cause turns the verdict
into ``"differs"`` (the tests do exactly that): the actuator claim looks at the
tracking controller's *demand* (the applied commands are saturated before they are
logged, so they are within range by construction); the collision claim compares the
run with a run of the same scenario without collision avoidance (:class:`Evidence`);
Experiment 4's push is Red's displacement into the region caused by the repulsion, the
same comparison. Each claim also says whether the scenario's motion was tuned to produce
it (``kind="input"``, e.g. the event times) or whether the pipeline predicts it
(``kind="prediction"``).

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> claims = pf.assess_experiment("exp1", _example_result())
>>> [(c.id, c.verdict) for c in claims[:2]]   # 1 s: nobody tracks long enough to judge
[('limits', 'not testable'), ('collision', 'not testable')]
>>> claims[1].note
'no run without avoidance to compare with'
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from shapely.ops import nearest_points

from ..sim.result import EventRecord, PerimeterSnapshot, SimulationResult
from .summary import coverage_series

if TYPE_CHECKING:
    from ..control.gains import GainSchedule
    from ..sim.scenario.schema import Scenario

__all__ = [
    "DIFFERS",
    "NOT_TESTABLE",
    "REPRODUCED",
    "THESIS_REPORTS",
    "VERDICTS",
    "Claim",
    "Evidence",
    "assess_experiment",
    "claims_from_dicts",
    "evidence_for",
    "reduced_tracking_claim",
    "settled_rms",
    "tracking_demand",
]

REPRODUCED, DIFFERS, NOT_TESTABLE = "reproduced", "differs", "not testable"
#: The three verdicts a claim can get.
VERDICTS: tuple[str, ...] = (REPRODUCED, DIFFERS, NOT_TESTABLE)

#: Tolerances of the checks (the thesis gives no numbers; these are stated in the report).
TRACKING_TOL = 0.05  #: m, per-robot RMS position error over the last 10 s while tracking
SPIKE = 0.10  #: m, a position error above this while tracking counts as a spike
LIMIT_TOL = 0.01  #: fraction of tracking robot-steps a demand may exceed a limit
BOUNDARY_RATIO = 0.2  #: "much slower" of Eq. 3.2: boundary speed at most this times v_max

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
        "piece for the right one at its exit point; Black loses its curve, goes to the closest "
        "sample (the exit point of the right piece), briefly tracks the right piece, then goes "
        "left; two robots per piece at the end (Figs. 4.9-4.11).",
        "exp4": "Two circles growing at the same rate merge into one hippopede-like perimeter with "
        "a narrow waist; before the merge each robot follows its own circle; all robots keep "
        "tracking the merged perimeter, entering the region at the waist because of the "
        "angular-speed limit; Red is pushed by Blue through the potential field "
        "(Figs. 4.12-4.14).",
        "exp5": "Three static perimeters; the team starts together at the top; Red and Green are "
        "allocated to the largest (complex, narrow part at the bottom), Black to the simple "
        "circle and Blue to the rough one; every perimeter covered, no collision; Blue and "
        "Black never step inside their perimeters (Figs. 4.15-4.17, 4.24b).",
        "exp6": "The scene of Experiment 5 with the team starting at the bottom: same allocation; "
        "Blue and Black cross the largest perimeter on their way (Figs. 4.18-4.20, 4.24c).",
        "exp7": "The scene made dynamic: Red and Green on the largest perimeter, Blue and Black "
        "one each on the others; all perimeters covered by about t = 20 s; the two close "
        "perimeters merge at about t = 80 s; the isolated one expands and splits at about "
        "t = 90 s; Blue is reassigned to the uncovered piece (crossing a perimeter) and reaches "
        "it at about t = 120 s, three robots tracking until then; every perimeter covered from "
        "then to the end (Figs. 4.21-4.23, 4.24d).",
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
        ``"reproduced"``, ``"differs"`` or ``"not testable"`` (:data:`VERDICTS`).
    note : str
        Why it differs or is not testable, or how it was measured.
    id : str
        Stable key of the claim within its experiment (the seed study counts verdicts
        per id).
    kind : str
        ``"prediction"`` (the pipeline produces it) or ``"input"`` (the scenario's motion
        or geometry was designed to produce it, e.g. an event time).
    """

    claim: str
    thesis: str
    measured: str
    verdict: str
    note: str = ""
    id: str = ""
    kind: str = "prediction"

    def as_dict(self) -> dict[str, str]:
        """Plain dict (for ``claims.json``)."""
        return asdict(self)


def claims_from_dicts(items: Sequence[dict]) -> tuple[Claim, ...]:
    """Inverse of :meth:`Claim.as_dict` over a list (unknown keys are ignored)."""
    names = {f.name for f in fields(Claim)}
    return tuple(Claim(**{k: v for k, v in d.items() if k in names}) for d in items)


@dataclass(frozen=True)
class Evidence:
    """What some checks need besides the run itself.

    Attributes
    ----------
    without_avoidance : SimulationResult or None
        The same scenario, seed and start poses run with collision avoidance switched
        off: the counterfactual of the collision claim and of Experiment 4's push.
    schedule : GainSchedule or None
        The gain schedule of the run's controller (to recompute the demand,
        :func:`tracking_demand`); ``None``: the default :class:`perimctl.GainSchedule`.
    nonlinear : bool
        Whether the run used the nonlinear control law.
    avoidance_distance : float
        Distance (m) below which the potential field acts.
    """

    without_avoidance: SimulationResult | None = None
    schedule: GainSchedule | None = None
    nonlinear: bool = False
    avoidance_distance: float = 1.0


def evidence_for(scenario: Scenario, without_avoidance: SimulationResult | None) -> Evidence:
    """The :class:`Evidence` of a run of ``scenario`` (its controller and avoidance settings)."""
    from ..control.gains import GainSchedule

    c = scenario.controller
    cfg = scenario.tracker_config()
    dist = 1.0
    if cfg.avoidance is not None:
        dist = float(getattr(cfg.avoidance, "distance", dist))
    return Evidence(
        without_avoidance=without_avoidance,
        schedule=GainSchedule(xi=c.xi, wn=c.wn, vd_min=c.vd_min, form=c.form),
        nonlinear=bool(cfg.nonlinear),
        avoidance_distance=dist,
    )


def _verdict(ok: bool) -> str:
    return REPRODUCED if ok else DIFFERS


def _tracking(res: SimulationResult) -> np.ndarray:
    if "tracking" not in res.phase_names:
        return np.zeros(res.assigned.shape, dtype=bool)
    return res.phase == res.phase_code("tracking")


def _pos_err(res: SimulationResult) -> np.ndarray:
    return np.hypot(res.errors[..., 0], res.errors[..., 1])


def tracking_demand(res: SimulationResult, evidence: Evidence | None = None) -> np.ndarray:
    """What the tracking controller demanded, before saturation and avoidance, (T, R, 2).

    Recomputed from the logged error and feed-forward (Eq. 3.13, 3.15 with the gains of
    Eq. 3.21-3.22): ``v = v_d cos(e_theta) + k1 e_x``, ``w = w_d + k2 e_y + k3 e_theta``.
    NaN where the robot is not tracking. Where neither saturation nor avoidance acted it
    equals the logged command (a test checks it).

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.sim.result import _example_result
    >>> pf.tracking_demand(_example_result()).shape
    (3, 1, 2)
    """
    from ..control.gains import GainSchedule, control_law

    ev = evidence or Evidence()
    sched = ev.schedule if ev.schedule is not None else GainSchedule()
    out = np.full(res.commands.shape, np.nan)
    tr = _tracking(res)
    if not tr.any():
        return out
    ref = res.references[tr]
    vd, wd = ref[:, 3], ref[:, 4]
    g = sched(vd, wd)
    v, w = control_law(res.errors[tr], vd, wd, g, nonlinear=ev.nonlinear)
    out[tr, 0], out[tr, 1] = v, w
    return out


def _snap_at(res: SimulationResult, t: float) -> PerimeterSnapshot:
    """The snapshot at or right after ``t`` (the last one if none is later)."""
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    if not snaps:
        raise ValueError(f"run {res.scenario!r} stored no perimeter snapshots to check")
    for s in snaps:
        if s.t >= t - 1e-6:
            return s
    return snaps[-1]


def _snap_before(res: SimulationResult, t: float) -> PerimeterSnapshot | None:
    """The last snapshot strictly before ``t``."""
    snaps = [s for s in sorted(res.snapshots, key=lambda s: s.t) if s.t < t - 1e-6]
    return snaps[-1] if snaps else None


def _polys(snap: PerimeterSnapshot) -> dict[str, shapely.Polygon]:
    return {pid: shapely.Polygon(np.asarray(c)) for pid, c in snap.calculated.items()}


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


def _final_ids(res: SimulationResult) -> list[str | None]:
    return [res.assigned_id(len(res.time) - 1, r) for r in range(res.n_robots)]


def _name_index(res: SimulationResult, name: str) -> int | None:
    return res.robot_names.index(name) if name in res.robot_names else None


def _row(res: SimulationResult, t: float) -> int:
    return int(np.clip(np.searchsorted(res.time, t - 1e-9), 0, len(res.time) - 1))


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


def _settled(res: SimulationResult, tr: np.ndarray, after: float) -> np.ndarray:
    """Tracking rows of robots that have been tracking for more than ``after`` s in a row."""
    n = round(after / res.dt)
    k = np.arange(tr.shape[0])[:, None]
    # index of the last row that was not tracking, carried forward
    last_off = np.maximum.accumulate(np.where(tr, -1, k), axis=0)
    return tr & (k - last_off > n)


def _limits(res: SimulationResult, ev: Evidence, *, after: float = 5.0) -> Claim:
    dem = tracking_demand(res, ev)
    tr = _tracking(res)
    st = _settled(res, tr, after)
    cmd = res.commands
    sat_w = np.abs(cmd[..., 1]) >= res.w_max * (1 - 1e-6)
    sat_v = np.abs(cmd[..., 0]) >= res.v_max * (1 - 1e-6)
    text = "the controller's demand stays within the actuator limits while tracking"
    thesis = "v and w always within range (|v| <= 0.5 m/s, |w| <= pi/8 rad/s)"
    if not st.any():
        return Claim(text, thesis, "no robot tracked long enough", NOT_TESTABLE,
                     f"no robot tracked for {after:g} s without a break", id="limits")  # fmt: skip

    def frac(mask: np.ndarray) -> tuple[float, float]:
        if not mask.any():
            return 0.0, 0.0
        fw = float(np.mean(np.abs(dem[mask, 1]) > res.w_max * (1 + 1e-9)))
        fv = float(np.mean(np.abs(dem[mask, 0]) > res.v_max * (1 + 1e-9)))
        return fw, fv

    fw, fv = frac(st)
    aw, av = frac(tr)
    ok = fw <= LIMIT_TOL and fv <= LIMIT_TOL
    return Claim(
        text,
        thesis,
        f"demand beyond the |w| limit in {100 * fw:.1f} % and beyond the |v| limit in "
        f"{100 * fv:.1f} % of the steps of settled tracking ({100 * aw:.1f} % and "
        f"{100 * av:.1f} % counting the first {after:g} s after each entry); the applied "
        f"commands are saturated in {100 * float(sat_w.mean()):.1f} % (w) and "
        f"{100 * float(sat_v.mean()):.1f} % (v) of all robot-steps",
        _verdict(ok),
        f"criterion: in settled tracking (more than {after:g} s since the robot entered) the "
        f"demand exceeds a limit in at most {100 * LIMIT_TOL:g} % of the steps; the logged "
        "commands are saturated, so they cannot show it",
        id="limits",
    )


def _collision(res: SimulationResult, ev: Evidence) -> Claim:
    two_r = 2 * res.robot_radius
    d = res.interrobot_distance()
    d_on = float(d.min()) if np.isfinite(d).any() else float("inf")
    text = "robots never collide (potential fields)"
    thesis = "no collision thanks to the potential field"
    off = ev.without_avoidance
    if off is None:
        return Claim(
            text,
            thesis,
            f"min inter-robot distance {d_on:.3f} m",
            NOT_TESTABLE,
            "no run without avoidance to compare with",
            id="collision",
        )
    d2 = off.interrobot_distance()
    d_off = float(d2.min()) if np.isfinite(d2).any() else float("inf")
    meas = (
        f"min inter-robot distance {d_on:.3f} m with avoidance, {d_off:.3f} m without "
        f"(2 radii = {two_r:.2f} m)"
    )
    if d_off >= two_r:
        return Claim(
            text,
            thesis,
            meas,
            NOT_TESTABLE,
            "the robots stay apart even without avoidance: the potential field is not what "
            "keeps them apart in this run",
            id="collision",
        )
    return Claim(
        text,
        thesis,
        meas,
        _verdict(d_on >= two_r),
        "without avoidance they would collide; with it they do not"
        if d_on >= two_r
        else "they collide although avoidance is on",
        id="collision",
    )


def _errors(res: SimulationResult, *, settle: float = 10.0) -> Claim:
    tr = _tracking(res)
    e = _pos_err(res)
    t_end = float(res.time[-1])
    last = res.time >= t_end - settle
    parts, ok, spikes = [], True, []
    settled = _settled(res, tr, 5.0)
    for r, name in enumerate(res.robot_names):
        sel = last & tr[:, r]
        if not sel.any():
            ok = False
            parts.append(f"{name} not tracking")
            continue
        rms = float(np.sqrt(np.mean(e[sel, r] ** 2)))
        ok &= rms < TRACKING_TOL
        parts.append(f"{name} {100 * rms:.1f} cm")
        on = settled[:, r]
        big = on & (e[:, r] > SPIKE)
        if big.any():
            n_sp = int(np.sum(np.diff(np.r_[0, big.astype(np.int8)]) == 1))
            spikes.append(
                f"{name}: {n_sp} above {100 * SPIKE:g} cm (max {100 * e[on, r].max():.0f} cm)"
            )
    return Claim(
        "tracking errors tend to zero",
        "e_x, e_y -> 0 once on the perimeter",
        f"RMS position error over the last {settle:g} s while tracking: {', '.join(parts)}; "
        f"spikes in settled tracking: {'; '.join(spikes) or 'none'}",
        _verdict(ok),
        f"criterion: every robot tracking at the end with RMS < {100 * TRACKING_TOL:g} cm",
        id="errors",
    )


def _boundary_speed(res: SimulationResult) -> Claim:
    snaps = sorted(res.snapshots, key=lambda s: s.t)
    vmax = 0.0
    for a, b in itertools.pairwise(snaps):
        dt = b.t - a.t
        if dt <= 0:
            continue
        for pid, s in b.samples.items():
            s0 = a.samples.get(pid)
            if s0 is None or np.shape(s0) != np.shape(s):
                continue
            sp = np.linalg.norm(np.asarray(s) - np.asarray(s0), axis=1) / dt
            vmax = max(vmax, float(sp.max()))
    ratio = vmax / res.v_max
    return Claim(
        "the boundary moves much slower than the robots (Eq. 3.2)",
        "||dx/dt|| >> ||dB/dt||",
        f"fastest knot sample {vmax:.3f} m/s = {ratio:.2f} v_max (mean speed between "
        "consecutive snapshots)",
        _verdict(ratio <= BOUNDARY_RATIO),
        f"criterion: at most {BOUNDARY_RATIO:g} v_max; the scenario's motion sets it",
        id="eq3.2",
        kind="input",
    )


def settled_rms(res: SimulationResult, *, after: float = 5.0) -> float:
    """RMS position error (m) over every robot-step of settled tracking (nan if none)."""
    st = _settled(res, _tracking(res), after)
    if not st.any():
        return float("nan")
    return float(np.sqrt(np.mean(_pos_err(res)[st] ** 2)))


def reduced_tracking_claim(
    full: Mapping[str, SimulationResult], reduced: Mapping[str, SimulationResult]
) -> Claim:
    """Sec. 4.1: with 15 % of the samples removed the tracking errors should be larger.

    ``full`` and ``reduced`` map an experiment key to its run with all samples and with
    the reduced set; reproduced when the settled-tracking RMS error grows by at least
    20 % in every experiment given.
    """
    parts, ok = [], bool(full)
    for key, a in full.items():
        b = reduced[key]
        ea, eb = settled_rms(a), settled_rms(b)
        grow = eb / ea if ea > 0 else float("inf")
        ok &= bool(np.isfinite(eb)) and grow >= 1.2
        parts.append(f"{key}: {100 * ea:.2f} cm -> {100 * eb:.2f} cm ({grow:.2f}x)")
    return Claim(
        "with 15 % of the samples removed the tracking errors are larger",
        "'most likely ... a bigger tracking error on the x and y positions' (Sec. 4.1)",
        "RMS position error in settled tracking, all samples -> reduced set: " + "; ".join(parts),
        _verdict(ok),
        "criterion: at least 20 % larger in every experiment run",
        id="reduced-tracking",
    )


def _common(res: SimulationResult, ev: Evidence) -> list[Claim]:
    return [_limits(res, ev), _collision(res, ev), _errors(res), _boundary_speed(res)]


# ------------------------------------------------------------------ per experiment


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
        ok &= rate >= 1.0
        parts.append(f"{name} {rate:.1f}")
    st = _settled(res, tr, 5.0)
    over = np.abs(dem[st, 1]) > res.w_max * (1 + 1e-9) if st.any() else np.zeros(1, bool)
    within = float(over.mean()) <= LIMIT_TOL
    return Claim(
        "w oscillates, always within range",
        "oscillations of w, always within the possible range (Fig. 4.7)",
        f"sign changes of the demanded w's feedback part per {per:g} s of tracking: "
        f"{', '.join(parts)}; demand beyond the limit in {100 * float(over.mean()):.1f} % of "
        "the steps of settled tracking",
        _verdict(ok and within),
        f"criterion: at least one sign change per {per:g} s for every robot and the demand "
        f"beyond the limit in at most {100 * LIMIT_TOL:g} % of the steps of settled tracking",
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
    c, split = _event_claim(res, "split", 26.0, 5.0, "split")
    before = _snap_before(res, split.t) if split is not None else None
    if before is not None and before.calculated:
        c0 = np.asarray(next(iter(before.calculated.values())))
        asp = _aspect(c0)
        out.append(
            Claim(
                "the circle becomes an ellipse before the split",
                "ellipse-like (Fig. 4.9a)",
                f"axis ratio {asp:.2f} at t = {before.t:.0f} s (1 for a circle)",
                _verdict(asp >= 1.3),
                "criterion: ratio of the principal spreads >= 1.3",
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
        ok = goes == nearest and d_exit < 1.5
        out.append(
            Claim(
                "black goes to the closest sample (the exit point of the right piece)",
                "closest sample, on the right piece, at its exit point",
                f"nearest piece {side[nearest]} ({dist[nearest]:.2f} m); black assigned to "
                f"{side.get(goes or '', goes)}; its entry point is {d_exit:.2f} m from that "
                "piece's exit point",
                _verdict(ok and nearest == right),
                "criterion: assigned to the nearest piece, the right one, entry within 1.5 m "
                "of the exit point",
                id="black-nearest",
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
        for r, name in enumerate(res.robot_names):
            xy = res.poses[k:, r, :2]
            near = np.abs(xy[:, 0] - xm) < 1.5
            dep = _depth_inside(poly, xy[near])
            if dep.size and float(dep.max()) > 0.1:
                entered.append(name)
        out.append(
            Claim(
                "all robots enter the region at the waist",
                "all four enter the perimeter zone at the narrow passage",
                f"more than 10 cm inside within 1.5 m of the waist: {entered or 'none'}",
                _verdict(len(entered) == res.n_robots),
                f"{len(entered)} of {res.n_robots}",
                id="enter-waist",
            )
        )
    red, blue = _name_index(res, "red"), _name_index(res, "blue")
    if red is not None and blue is not None and poly is not None:
        text = "after the merge Red is pushed into the region by Blue (potential field)"
        thesis = "red pushed down/inside by blue; the repulsion prevents a collision"
        win = (res.time >= merge.t) & (res.time <= merge.t + 30.0)
        dep_on = _depth_inside(poly, res.poses[win, red, :2])
        d_rb = np.hypot(*(res.poses[win, red, :2] - res.poses[win, blue, :2]).T)
        off = ev.without_avoidance
        if off is None:
            out.append(Claim(text, thesis, f"red's depth inside {dep_on.max(initial=0):.2f} m",
                             NOT_TESTABLE, "no run without avoidance to compare with",
                             id="push"))  # fmt: skip
        else:
            w2 = (off.time >= merge.t) & (off.time <= merge.t + 30.0)
            dep_off = _depth_inside(poly, off.poses[w2, red, :2])
            gain = float(dep_on.max(initial=0) - dep_off.max(initial=0))
            close = float(d_rb.min(initial=np.inf))
            ok = gain >= 0.1 and close < ev.avoidance_distance
            out.append(
                Claim(
                    text,
                    thesis,
                    f"red's deepest point inside in the 30 s after the merge: "
                    f"{dep_on.max(initial=0):.2f} m with avoidance, {dep_off.max(initial=0):.2f} m "
                    f"without; red-blue distance down to {close:.2f} m",
                    _verdict(ok),
                    "criterion: the repulsion pushes red at least 10 cm deeper than without "
                    f"avoidance while blue is within {ev.avoidance_distance:g} m",
                    id="push",
                )
            )
    return out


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
    return out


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
    ok = t_full is not None and abs(t_full - 20.0) <= 10.0
    out.append(
        Claim(
            "all perimeters covered by about t = 20 s",
            "~20 s",
            f"first full coverage at {t_full} s",
            _verdict(ok),
            "window 10-30 s; follows from the start poses and the allocation",
            id="covered-20",
        )
    )
    cm, merge = _event_claim(res, "merge", 80.0, 10.0, "merge")
    cspl, split = _event_claim(res, "split", 90.0, 10.0, "split")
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
        after = int(cs.n_tracking[min(k + 20, len(cs.time) - 1)])
        out.append(
            Claim(
                "at the merge the number of robots tracking stays the same",
                "unchanged",
                f"{before} before, {after} one second after",
                _verdict(before == after),
                id="merge-tracking",
            )
        )
    blue = _name_index(res, "blue")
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
        dt_reach = None if t_reach is None else t_reach - split.t
        ok = dt_reach is not None and abs(dt_reach - 30.0) <= 10.0
        out.append(
            Claim(
                "Blue reaches its new perimeter about 30 s after the split (t ~ 120 s)",
                "split ~90 s -> arrival ~120 s",
                f"blue tracking its new perimeter from {t_reach} s"
                + ("" if dt_reach is None else f", {dt_reach:.1f} s after the split"),
                _verdict(ok),
                "window 20-40 s after the split",
                id="blue-arrival",
            )
        )
        if t_reach is not None:
            seg = cs.n_tracking[k1:kr]
            three = bool(seg.size) and float(np.mean(seg == res.n_robots - 1)) >= 0.9
            tail_full = bool(np.all(cs.n_covered[kr:] == cs.n_perimeters[kr:]))
            out.append(
                Claim(
                    "robots tracking drop to three after the split until Blue arrives",
                    "three robots tracking, one in transit",
                    f"{100 * float(np.mean(seg == res.n_robots - 1)) if seg.size else 0:.0f} % "
                    "of the steps between the split and blue's arrival have three robots tracking",
                    _verdict(three),
                    "criterion: at least 90 % of those steps",
                    id="three-tracking",
                )
            )
            drop = float(t_reach - split.t)
            out.append(
                Claim(
                    "coverage stays full from Blue's arrival to the end",
                    "all perimeters covered until the end of the simulation",
                    f"coverage drop after the split lasted {drop:.1f} s; full from "
                    f"{t_reach:.1f} s to the end: {tail_full}",
                    _verdict(tail_full),
                    id="full-to-end",
                )
            )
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


def assess_experiment(
    key: str, res: SimulationResult, evidence: Evidence | None = None
) -> tuple[Claim, ...]:
    """The claims of experiment ``key`` checked against ``res`` (common ones first).

    Parameters
    ----------
    key : str
        ``"exp1"`` ... ``"exp7"``.
    res : perimctl.SimulationResult
    evidence : Evidence, optional
        The run without avoidance and the controller's gain schedule; without it the
        collision and push claims are ``"not testable"`` and the demand uses the default
        schedule.

    Returns
    -------
    tuple of Claim
    """
    ev = evidence or Evidence()
    out = _common(res, ev)
    fn = _SPECIFIC.get(key)
    if fn is not None and len(res.time) > 1:
        out += fn(res, ev)
    return tuple(out)
