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
it (``kind="input"``, e.g. the event times), whether it follows from the start poses or
a scene laid out for it (``kind="designed"``) or whether the pipeline predicts it
(``kind="prediction"``); :mod:`perimctl.figures.claim_kinds` classifies every claim, with
the argument, and groups the claims that hinge on one event.

The checks are in three modules: :mod:`perimctl.figures.claims_base` (the :class:`Claim`
record, its verdicts, the :class:`Evidence` and the readings of a run every check takes),
this module (the claims every experiment is checked for, and :func:`assess_experiment`)
and :mod:`perimctl.figures.claims_experiments` (the claims of one experiment each).

Examples
--------
>>> import perimctl.figures as pf
>>> from perimctl.sim.result import _example_result
>>> claims = pf.assess_experiment("exp1", _example_result())
>>> [(c.id, c.verdict) for c in claims[:2]]   # 1 s: nobody tracks long enough to judge
[('limits', 'not testable'), ('collision', 'not testable')]
>>> claims[1].note
'no run without the potential field to compare with'
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from ..sim.result import SimulationResult
from .claims_base import (
    DIFFERS,
    NOT_TESTABLE,
    REPRODUCED,
    SPIKE,
    VERDICTS,
    Claim,
    Evidence,
    _pos_err,
    _settled,
    _tracking,
    _verdict,
    claims_from_dicts,
    evidence_for,
    tracking_demand,
)
from .claims_experiments import _SPECIFIC
from .windows import window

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


# ------------------------------------------------------------------ common claims


def _limits(res: SimulationResult, ev: Evidence, *, after: float | None = None) -> Claim:
    after = window("settle") if after is None else after
    tol = window("limit_tol")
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
    ok = fw <= tol and fv <= tol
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
        f"demand exceeds a limit in at most {100 * tol:g} % of the steps; the logged "
        "commands are saturated, so they cannot show it",
        id="limits",
    )


def _collision(res: SimulationResult, ev: Evidence) -> Claim:
    """The potential field keeps robots apart that would otherwise come into contact.

    The counterfactual is the run without the field, the safety layer still on: a pair
    the field kept apart then comes to the safety layer's clearance (2 radii + margin),
    where only that layer stops the collision. Reproduced when the pair reaches the
    clearance (within the window ``contact_tol``) without the field and stays farther
    with it; not testable when it stays away without the field too.
    """
    two_r = 2 * res.robot_radius
    hold = two_r + ev.clearance_margin
    tol = window("contact_tol")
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
            "no run without the potential field to compare with",
            id="collision",
        )
    d2 = off.interrobot_distance()
    d_off = float(d2.min()) if np.isfinite(d2).any() else float("inf")
    meas = (
        f"min inter-robot distance {d_on:.3f} m with the potential field, {d_off:.3f} m "
        f"without it (safety layer on in both, holding a pair at {hold:.2f} m; 2 radii = "
        f"{two_r:.2f} m)"
    )
    if d_on < two_r:
        return Claim(text, thesis, meas, DIFFERS, "they collide although avoidance is on",
                     id="collision")  # fmt: skip
    if d_off > hold + tol:
        return Claim(
            text,
            thesis,
            meas,
            NOT_TESTABLE,
            f"without the field the robots stay farther than {hold + tol:.2f} m apart too: "
            "the potential field is not what keeps them apart in this run",
            id="collision",
        )
    ok = d_on > hold + tol
    return Claim(
        text,
        thesis,
        meas,
        _verdict(ok),
        "without the field a pair comes to the safety layer's clearance (it would collide; "
        "only the safety layer stops it); with the field it keeps farther apart"
        if ok
        else "with the field too a pair comes to the safety layer's clearance: the safety "
        "layer, not the field, keeps them apart",
        id="collision",
    )


def _errors(res: SimulationResult, *, settle: float | None = None) -> Claim:
    settle = window("rms_window") if settle is None else settle
    tol = window("tracking_tol")
    tr = _tracking(res)
    e = _pos_err(res)
    t_end = float(res.time[-1])
    last = res.time >= t_end - settle
    parts, ok, spikes = [], True, []
    settled = _settled(res, tr, window("settle"))
    for r, name in enumerate(res.robot_names):
        sel = last & tr[:, r]
        if not sel.any():
            ok = False
            parts.append(f"{name} not tracking")
            continue
        rms = float(np.sqrt(np.mean(e[sel, r] ** 2)))
        ok &= rms < tol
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
        f"criterion: every robot tracking at the end with RMS < {100 * tol:g} cm",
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
    if vmax == 0.0 and snaps:
        return Claim(
            "the boundary moves much slower than the robots (Eq. 3.2)",
            "||dx/dt|| >> ||dB/dt||",
            "no sample moves (static perimeters)",
            NOT_TESTABLE,
            "the perimeters are static: Eq. 3.2 holds trivially and tests nothing",
            id="eq3.2",
            kind="input",
        )
    return Claim(
        "the boundary moves much slower than the robots (Eq. 3.2)",
        "||dx/dt|| >> ||dB/dt||",
        f"fastest knot sample {vmax:.3f} m/s = {ratio:.2f} v_max (mean speed between "
        "consecutive snapshots)",
        _verdict(ratio <= window("boundary_ratio")),
        f"criterion: at most {window('boundary_ratio'):g} v_max; the scenario's motion sets it",
        id="eq3.2",
        kind="input",
    )


def settled_rms(res: SimulationResult, *, after: float | None = None) -> float:
    """RMS position error (m) over every robot-step of settled tracking (nan if none).

    ``after``: the settle time, s (default: the window ``settle``).
    """
    st = _settled(res, _tracking(res), window("settle") if after is None else after)
    if not st.any():
        return float("nan")
    return float(np.sqrt(np.mean(_pos_err(res)[st] ** 2)))


def reduced_tracking_claim(
    full: Mapping[str, SimulationResult], reduced: Mapping[str, SimulationResult]
) -> Claim:
    """Sec. 4.1: with 15 % of the samples removed the tracking errors should be larger.

    ``full`` and ``reduced`` map an experiment key to its run with all samples and with
    the reduced set; reproduced when the settled-tracking RMS error grows by at least
    the window ``reduced_growth`` (20 %) in every experiment given.
    """
    parts, ok = [], bool(full)
    need = window("reduced_growth")
    for key, a in full.items():
        b = reduced[key]
        ea, eb = settled_rms(a), settled_rms(b)
        grow = eb / ea if ea > 0 else float("inf")
        ok &= bool(np.isfinite(eb)) and grow >= need
        parts.append(f"{key}: {100 * ea:.2f} cm -> {100 * eb:.2f} cm ({grow:.2f}x)")
    return Claim(
        "with 15 % of the samples removed the tracking errors are larger",
        "'most likely ... a bigger tracking error on the x and y positions' (Sec. 4.1)",
        "RMS position error in settled tracking, all samples -> reduced set: " + "; ".join(parts),
        _verdict(ok),
        f"criterion: at least {100 * (need - 1):.0f} % larger in every experiment run",
        id="reduced-tracking",
    )


def _common(res: SimulationResult, ev: Evidence) -> list[Claim]:
    return [_limits(res, ev), _collision(res, ev), _errors(res), _boundary_speed(res)]


# ------------------------------------------------------------------ the assessment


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
        The run without the potential field and the controller's gain schedule; without it the
        collision and push claims are ``"not testable"`` and the demand uses the default
        schedule.

    Returns
    -------
    tuple of Claim
    """
    from .claim_kinds import classify

    ev = evidence or Evidence()
    out = _common(res, ev)
    fn = _SPECIFIC.get(key)
    if fn is not None and len(res.time) > 1:
        out += fn(res, ev)
    return tuple(classify(key, c) for c in out)
