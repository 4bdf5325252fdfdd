"""Every claim check of perimctl.figures.claims can fail: remove its cause, see "differs".

Each test takes a real reference run (or its counterfactual without collision avoidance),
removes or perturbs what the claim is about, and checks that the verdict changes; where
the reference run itself differs, it checks that the cause restored gives "reproduced".
The checks are those of perimctl.figures.claims and perimctl.figures.claims_experiments;
what they share (perimctl.figures.claims_base) is tested in test_claims_base.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.figures.claims import Evidence, evidence_for
from perimctl.figures.conventions import with_reading
from perimctl.sim.result import _example_result

REPRODUCED, DIFFERS, NOT_TESTABLE = pf.REPRODUCED, pf.DIFFERS, pf.NOT_TESTABLE


def _run(key: str, *, avoidance: bool = True) -> pc.SimulationResult:
    # The checks are tested on the runs under the per-robot share of Eq. 3.7 (the reading
    # "divide" of perimctl.figures.conventions), where the allocation claims reproduce,
    # so that removing a cause can be seen to flip them; the report's runs use the
    # pre-registered readings (tests/test_conventions.py).
    sc = with_reading(pc.load_scenario(pf.experiment_by_key(key).scenario), "divide")
    if not avoidance:
        sc = pf.without_field(sc)  # the potential field off, the safety layer on
    return pc.World.from_scenario(sc).run()


@pytest.fixture(scope="module")
def runs():
    """Reference runs (full length) and Experiment 4 without the potential field."""
    out = {k: _run(k) for k in ("exp3", "exp4", "exp5", "exp6", "exp7")}
    out["exp4-off"] = _run("exp4", avoidance=False)
    return out


def _ev(key: str, off=None) -> Evidence:
    return evidence_for(pc.load_scenario(pf.experiment_by_key(key).scenario), off)


def _claim(key, res, cid, ev=None):
    got = {c.id: c for c in pf.assess_experiment(key, res, ev or _ev(key))}
    assert cid in got, f"{cid} not stated; have {sorted(got)}"
    return got[cid]


def _with(res, **arrays):
    """A copy of ``res`` with writable copies of the named arrays passed to ``edit``."""
    return dataclasses.replace(res, **arrays)


def _copy(res, name):
    return np.array(getattr(res, name), copy=True)


def _rows(res, t0, t1=None):
    t1 = res.time[-1] + 1 if t1 is None else t1
    return (res.time >= t0) & (res.time <= t1)


# ---------------------------------------------------------------- common claims


def test_limit_claim_fails_when_the_limits_shrink(runs):
    res = runs["exp6"]
    assert _claim("exp6", res, "limits").verdict == REPRODUCED
    tight = dataclasses.replace(res, w_max=res.w_max / 4)
    c = _claim("exp6", tight, "limits")
    assert c.verdict == DIFFERS and "beyond the |w| limit" in c.measured


def test_collision_claim_needs_a_counterfactual_where_robots_would_collide(runs):
    res, off = runs["exp4"], runs["exp4-off"]
    assert _claim("exp4", res, "collision", Evidence()).verdict == NOT_TESTABLE
    # the real counterfactual: the robots stay apart without the field too
    assert _claim("exp4", res, "collision", _ev("exp4", off)).verdict == NOT_TESTABLE
    # a counterfactual in which red runs into blue
    poses = _copy(off, "poses")
    k = len(off.time) // 2
    poses[k, 0, :2] = poses[k, 2, :2] + 0.1
    crash = _with(off, poses=poses)
    assert _claim("exp4", res, "collision", _ev("exp4", crash)).verdict == REPRODUCED
    # ... and a run that collides although avoidance was on
    assert _claim("exp4", crash, "collision", _ev("exp4", crash)).verdict == DIFFERS
    # a counterfactual the safety layer holds at its clearance (2 radii + margin): the
    # pair would touch but for it, so the field is what kept them apart
    held = _copy(off, "poses")
    held[k, 0, :2] = held[k, 2, :2] + [0.425, 0.0]
    held = _with(off, poses=held)
    c = _claim("exp4", res, "collision", _ev("exp4", held))
    assert c.verdict == REPRODUCED and "0.425 m without it" in c.measured
    # the field removed from the run itself: it too comes to the clearance
    assert _claim("exp4", held, "collision", _ev("exp4", held)).verdict == DIFFERS


def test_error_claim_fails_with_a_persistent_offset(runs):
    res = runs["exp4"]
    assert _claim("exp4", res, "errors").verdict == REPRODUCED
    err = _copy(res, "errors")
    err[_rows(res, res.time[-1] - 10), 1, 1] += 0.06
    c = _claim("exp4", _with(res, errors=err), "errors")
    assert c.verdict == DIFFERS and "green 6.0 cm" in c.measured


def test_boundary_speed_claim_fails_when_the_boundary_jumps(runs):
    res = runs["exp4"]
    assert _claim("exp4", res, "eq3.2").verdict == REPRODUCED
    snaps = list(res.snapshots)
    last = snaps[-1]
    moved = {p: np.asarray(s) + np.array([3.0, 0.0]) for p, s in last.samples.items()}
    snaps[-1] = pc.PerimeterSnapshot(last.t, moved, last.calculated)
    c = _claim("exp4", _with(res, snapshots=tuple(snaps)), "eq3.2")
    assert c.verdict == DIFFERS and c.kind == "input"


# ---------------------------------------------------------------- Experiments 1 and 2


def _circle(r, n=200, k=0, amp=0.0):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rr = r * (1 + amp * np.cos(k * a))
    return np.column_stack([rr * np.cos(a), rr * np.sin(a)])


@pytest.mark.parametrize(
    ("key", "first", "last", "verdict"),
    [
        ("exp1", (4.0, 0.0), (6.0, 0.25), REPRODUCED),
        ("exp1", (4.0, 0.0), (4.0, 0.0), DIFFERS),  # no star: the motion removed
        ("exp2", (6.0, 0.25), (4.0, 0.0), REPRODUCED),
        ("exp2", (6.0, 0.25), (6.0, 0.25), DIFFERS),
    ],
)
def test_shape_claims_follow_the_shape(key, first, last, verdict):
    res = _example_result()
    c0, c1 = _circle(first[0], k=5, amp=first[1]), _circle(last[0], k=5, amp=last[1])
    snaps = (pc.PerimeterSnapshot(0.0, {"P0": c0}, {"P0": c0}),
             pc.PerimeterSnapshot(1.0, {"P0": c1}, {"P0": c1}))  # fmt: skip
    assert _claim(key, _with(res, snapshots=snaps), "shape", Evidence()).verdict == verdict


def test_oscillation_claim_follows_the_feedback(runs):
    res = runs["exp6"]  # a static scene: Black on its circle hardly corrects at all
    ev = _ev("exp6")
    assert pf.claims_experiments._oscillations(res, ev).verdict == DIFFERS
    err = _copy(res, "errors")
    err[..., 1] += 0.01 * np.sin(2 * np.pi * res.time / 4.0)[:, None]  # a 4 s wobble in e_y
    assert pf.claims_experiments._oscillations(_with(res, errors=err), ev).verdict == REPRODUCED
    quiet = _with(res, errors=np.zeros_like(res.errors))  # no error: no feedback to oscillate
    assert pf.claims_experiments._oscillations(quiet, ev).verdict == DIFFERS


def test_all_track_fails_when_a_robot_is_not_tracking_at_the_end(runs):
    res = runs["exp4"]
    assert _claim("exp4", res, "all-track").verdict == REPRODUCED
    phase = _copy(res, "phase")
    phase[-1, 2] = res.phase_code("transit")
    assert _claim("exp4", _with(res, phase=phase), "all-track").verdict == DIFFERS


# ---------------------------------------------------------------- Experiment 3


def _assign(res, robot, pid, t0, t1=None):
    a = _copy(res, "assigned")
    a[_rows(res, t0, t1), res.robot_names.index(robot)] = res.perimeter_ids.index(pid)
    return _with(res, assigned=a)


def test_exp3_event_claims_fail_without_the_split(runs):
    res = runs["exp3"]
    assert _claim("exp3", res, "split").verdict == REPRODUCED
    late = tuple(dataclasses.replace(e, t=e.t + 20) for e in res.events)
    assert _claim("exp3", _with(res, events=late), "split").verdict == DIFFERS
    got = {c.id for c in pf.assess_experiment("exp3", _with(res, events=()), _ev("exp3"))}
    assert "two-per-piece" not in got  # no piece to speak of: the seed study counts it


def test_exp3_ellipse_claim_fails_on_a_circle(runs):
    res = runs["exp3"]
    assert _claim("exp3", res, "ellipse").verdict == REPRODUCED
    c = _circle(4.0)
    snaps = tuple(
        pc.PerimeterSnapshot(s.t, {"P": c}, {"P": c}) if s.t < res.events[0].t else s
        for s in res.snapshots
    )
    assert _claim("exp3", _with(res, snapshots=snaps), "ellipse").verdict == DIFFERS


def test_exp3_right_piece_claim_fails_mirrored(runs):
    res = runs["exp3"]
    assert _claim("exp3", res, "right-larger").verdict == REPRODUCED
    flip = lambda m: {p: np.asarray(s) * [-1.0, 1.0] for p, s in m.items()}  # noqa: E731
    snaps = tuple(pc.PerimeterSnapshot(s.t, flip(s.samples), flip(s.calculated))
                  for s in res.snapshots)  # fmt: skip
    assert _claim("exp3", _with(res, snapshots=snaps), "right-larger").verdict == DIFFERS


def test_exp3_end_state_and_swap_direction(runs):
    res = runs["exp3"]
    split = res.events[0]
    final = [res.assigned_id(len(res.time) - 1, r) for r in range(4)]
    assert _claim("exp3", res, "two-per-piece").verdict == REPRODUCED
    # one robot moved to the other piece for the last 10 s: 3 + 1
    r0 = final[0]
    other = next(p for p in split.after if p != r0)
    moved = _assign(res, "red", other, res.time[-1] - 10)
    assert _claim("exp3", moved, "two-per-piece").verdict == DIFFERS
    # swaps: the thesis's directions reproduce, the opposite one differs
    polys = pf.claims_base._polys(pf.claims_base._snap_at(res, split.t))
    left, right = sorted(split.after, key=lambda p: polys[p].centroid.x)
    good = (pc.SwapRecord(50.0, "green", left, right), pc.SwapRecord(60.0, "red", right, left))
    assert _claim("exp3", _with(res, swaps=good), "swaps").verdict == REPRODUCED
    bad = (pc.SwapRecord(50.0, "green", right, left),)
    assert _claim("exp3", _with(res, swaps=bad), "swaps").verdict == DIFFERS
    assert _claim("exp3", _with(res, swaps=()), "swaps").verdict == DIFFERS


def test_exp3_story_claims_follow_the_assignment(runs):
    res = runs["exp3"]
    split = res.events[0]
    polys = pf.claims_base._polys(pf.claims_base._snap_at(res, split.t))
    left, right = sorted(split.after, key=lambda p: polys[p].centroid.x)
    t = split.t - 1e-6
    story = _assign(_assign(res, "green", left, t, 50.0), "green", right, 50.0)
    assert _claim("exp3", story, "story-green").verdict == REPRODUCED
    flat = _assign(res, "green", left, t)
    assert _claim("exp3", flat, "story-green").verdict == DIFFERS


def test_exp3_black_goes_to_the_nearest_piece(runs):
    res = runs["exp3"]
    split = res.events[0]
    c = _claim("exp3", res, "black-nearest")
    near = "right" if "nearest piece right" in c.measured else "left"
    polys = pf.claims_base._polys(pf.claims_base._snap_at(res, split.t))
    left, right = sorted(split.after, key=lambda p: polys[p].centroid.x)
    far = left if near == "right" else right
    wrong = _assign(res, "black", far, split.t - 1, split.t + 1)
    c2 = _claim("exp3", wrong, "black-nearest")
    assert c2.verdict == DIFFERS and f"black assigned to {'left' if far == left else 'right'}" in (
        c2.measured
    )


# ---------------------------------------------------------------- Experiment 4


def test_exp4_two_per_circle_before_the_merge(runs):
    res = runs["exp4"]
    merge = res.events[0]
    assert _claim("exp4", res, "own-circle").verdict == REPRODUCED
    crowd = _assign(res, "black", merge.before[0], merge.t - 5, merge.t - 0.01)
    assert _claim("exp4", crowd, "own-circle").verdict == DIFFERS


def test_exp4_waist_entry_counts_robots_inside_at_the_waist(runs):
    res = runs["exp4"]
    merge = res.events[0]
    c = _claim("exp4", res, "enter-waist")
    poly = pf.claims_base._polys(pf.claims_base._snap_at(res, res.time[-1]))[merge.after[0]]
    minx, miny, maxx, maxy = poly.bounds
    xm, ym = (minx + maxx) / 2, (miny + maxy) / 2
    poses = _copy(res, "poses")
    k = int(np.searchsorted(res.time, merge.t)) + 10
    poses[k, :, :2] = [xm, ym]  # every robot at the middle of the waist for one step
    inside = _with(res, poses=poses)
    assert _claim("exp4", inside, "enter-waist").verdict == REPRODUCED
    assert c.verdict in (REPRODUCED, DIFFERS)
    out = _copy(res, "poses")
    near = np.abs(out[k:, :, 0] - xm) < 2.0
    out[k:, :, 1] = np.where(near, maxy + 3.0, out[k:, :, 1])  # nobody near the waist inside
    assert _claim("exp4", _with(res, poses=out), "enter-waist").verdict == DIFFERS


def test_exp4_push_is_measured_against_the_run_without_avoidance(runs):
    res, off = runs["exp4"], runs["exp4-off"]
    assert _claim("exp4", res, "push", Evidence()).verdict == NOT_TESTABLE
    same = _claim("exp4", res, "push", _ev("exp4", res))  # no repulsion: no push
    assert same.verdict == DIFFERS
    # a counterfactual where red would have stayed on the boundary: the repulsion pushed it
    merge = res.events[0]
    poly = pf.claims_base._polys(pf.claims_base._snap_at(res, res.time[-1]))[merge.after[0]]
    poses = _copy(res, "poses")
    win = _rows(res, merge.t, merge.t + 30)
    c = np.array(poly.centroid.coords[0])
    push = _copy(res, "poses")
    # red 0.3 m further inside than it was, toward the centroid, in the real run
    v = c - poses[win, 0, :2]
    push[win, 0, :2] += 0.3 * v / np.linalg.norm(v, axis=1, keepdims=True)
    pushed = _with(res, poses=push)
    got = _claim("exp4", pushed, "push", _ev("exp4", off))
    close = float(np.hypot(*(push[win, 0, :2] - push[win, 2, :2]).T).min())
    assert got.verdict == (REPRODUCED if close < 1.0 else DIFFERS)


# ---------------------------------------------------------------- Experiments 5 and 6


def test_static_allocation_claims(runs):
    res = runs["exp6"]
    for cid in ("allocation", "covered", "monotone", "cross"):
        assert _claim("exp6", res, cid).verdict == REPRODUCED, cid
    t_end = res.time[-1]
    swapped = _assign(_assign(res, "blue", "circle", t_end - 1), "black", "rough", t_end - 1)
    assert _claim("exp6", swapped, "allocation").verdict == DIFFERS
    crowd = _assign(res, "black", "large", t_end - 1)
    assert _claim("exp6", crowd, "covered").verdict == DIFFERS
    phase = _copy(res, "phase")
    phase[len(res.time) // 2, 0] = res.phase_code("transit")
    assert _claim("exp6", _with(res, phase=phase), "monotone").verdict == DIFFERS
    far = _copy(res, "poses")
    far[:, 2:, :2] = [-100.0, -100.0]  # blue and black never near the largest perimeter
    assert _claim("exp6", _with(res, poses=far), "cross").verdict == DIFFERS


def test_never_inside_fails_when_a_robot_cuts_in(runs):
    res = runs["exp6"]
    def never_inside(r):
        got = {c.id: c for c in pf.claims_experiments._exp5(r, _ev("exp6"))}
        return got["never-inside"].verdict

    assert never_inside(res) == REPRODUCED
    big = pf.claims_base._polys(pf.claims_base._snap_at(res, res.time[-1]))["circle"]
    poses = _copy(res, "poses")
    poses[-50:, 3, :2] = big.centroid.coords[0]
    assert never_inside(_with(res, poses=poses)) == DIFFERS


# ---------------------------------------------------------------- Experiment 7


def test_exp7_claims_follow_their_causes(runs):
    res = runs["exp7"]
    ev = _ev("exp7")
    base = {c.id: c for c in pf.assess_experiment("exp7", res, ev)}
    for cid in ("initial-allocation", "merge", "split", "order", "merge-tracking",
                "blue-reassigned", "covered"):  # fmt: skip
        assert base[cid].verdict == REPRODUCED, cid
    merge = next(e for e in res.events if e.kind == "merge")
    split = next(e for e in res.events if e.kind == "split")
    # events moved away from the thesis's times, and in the other order
    moved = tuple(
        dataclasses.replace(e, t=split.t if e is merge else merge.t) for e in res.events
    )
    got = {c.id: c for c in pf.assess_experiment("exp7", _with(res, events=moved), ev)}
    assert got["order"].verdict == DIFFERS
    late = tuple(dataclasses.replace(e, t=e.t + 30) for e in res.events)
    got = {c.id: c for c in pf.assess_experiment("exp7", _with(res, events=late), ev)}
    assert got["merge"].verdict == DIFFERS and got["split"].verdict == DIFFERS
    # the initial allocation with blue and black exchanged
    t1 = res.time[int(np.argmax((res.assigned >= 0).all(axis=1)))]
    sw = _assign(_assign(res, "blue", "circle", 0, t1 + 1), "black", "rough", 0, t1 + 1)
    assert _claim("exp7", sw, "initial-allocation").verdict == DIFFERS
    # a robot leaves tracking at the merge
    phase = _copy(res, "phase")
    k = int(np.searchsorted(res.time, merge.t))
    phase[k : k + 40, 0] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=phase), "merge-tracking").verdict == DIFFERS
    # blue sent to black's piece instead of the uncovered one
    black_piece = res.assigned_id(min(k + 200, len(res.time) - 1), 3)
    other = next(p for p in split.after if p != black_piece)
    crowd = _assign(res, "blue", black_piece if black_piece in split.after else other,
                    split.t - 0.01)  # fmt: skip
    assert _claim("exp7", crowd, "blue-reassigned").verdict == DIFFERS


def test_exp7_arrival_and_coverage_claims(runs):
    res = runs["exp7"]
    split = next(e for e in res.events if e.kind == "split")
    c = _claim("exp7", res, "blue-arrival")
    # blue arrives ~109 s: before the thesis's window of 120 +- 10 s
    assert c.verdict == DIFFERS and "110-130 s" in c.note
    phase = _copy(res, "phase")
    arr = float(c.measured.split("from ")[1].split(" s")[0])
    # held in transit 12 s longer it lands in the window; 40 s longer, past it
    phase[_rows(res, split.t, arr + 12), 2] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=phase), "blue-arrival").verdict == REPRODUCED
    phase = _copy(res, "phase")
    phase[_rows(res, split.t, arr + 40), 2] = res.phase_code("transit")
    late = _with(res, phase=phase)
    assert _claim("exp7", late, "blue-arrival").verdict == DIFFERS
    # two robots lose tracking between the split and blue's arrival
    phase2 = _copy(res, "phase")
    phase2[_rows(res, split.t, arr - 0.5), 0] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=phase2), "three-tracking").verdict == DIFFERS
    # coverage lost near the end
    phase3 = _copy(res, "phase")
    phase3[-40:, 3] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=phase3), "full-to-end").verdict == DIFFERS
    assert _claim("exp7", _with(res, phase=phase3), "covered").verdict == DIFFERS
    # blue's path kept out of every other perimeter
    far = _copy(res, "poses")
    far[_rows(res, split.t, arr), 2, :2] = [-100.0, -100.0]
    assert _claim("exp7", _with(res, poses=far), "blue-crosses").verdict == DIFFERS
    # coverage later than 30 s
    ph = _copy(res, "phase")
    ph[_rows(res, 0, 45), :] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=ph), "covered-20").verdict == DIFFERS


def test_exp7_who_keeps_what_after_the_events(runs):
    res = runs["exp7"]
    for cid in ("blue-stays", "black-keeps", "merged-kept"):
        assert _claim("exp7", res, cid).verdict == REPRODUCED, cid
    merge = next(e for e in res.events if e.kind == "merge")
    split = next(e for e in res.events if e.kind == "split")
    # blue leaves tracking between the merge and the split
    phase = _copy(res, "phase")
    phase[_rows(res, merge.t + 1, merge.t + 3), 2] = res.phase_code("transit")
    assert _claim("exp7", _with(res, phase=phase), "blue-stays").verdict == DIFFERS
    # black moved to the other piece halfway to the end
    k = _row_of(res, split.t + 1)
    mine = res.assigned_id(k, 3)
    other = next(p for p in split.after if p != mine)
    moved = _assign(res, "black", other, (split.t + res.time[-1]) / 2)
    assert _claim("exp7", moved, "black-keeps").verdict == DIFFERS
    # green sent to a split piece after the merge
    gone = _assign(res, "green", other, split.t + 5)
    assert _claim("exp7", gone, "merged-kept").verdict == DIFFERS
    # the coverage claims no longer hinge on blue: another robot covering the piece is fine
    assert _claim("exp7", res, "full-to-end").verdict == REPRODUCED


def _row_of(res, t):
    return int(np.searchsorted(res.time, t))


def test_exp3_black_is_not_lost_at_the_split(runs):
    res = runs["exp3"]
    split = next(e for e in res.events if e.kind == "split")
    assert _claim("exp3", res, "black-lost").verdict == DIFFERS  # it keeps tracking
    phase = _copy(res, "phase")
    phase[_rows(res, split.t, split.t + 1), 3] = res.phase_code("transit")
    assert _claim("exp3", _with(res, phase=phase), "black-lost").verdict == REPRODUCED


def test_exp4_same_route_fails_when_a_robot_runs_wide(runs):
    res = runs["exp4"]
    assert _claim("exp4", res, "same-route").verdict == REPRODUCED
    merge = next(e for e in res.events if e.kind == "merge")
    poses = _copy(res, "poses")
    sel = _rows(res, merge.t + 10)
    # every robot shifted outwards by a different amount: their offsets differ by 0.3-0.9 m
    for r in range(res.n_robots):
        xy = poses[sel, r, :2]
        poses[sel, r, :2] = xy + 0.3 * (r + 1) * xy / np.linalg.norm(xy, axis=1)[:, None]
    c = _claim("exp4", _with(res, poses=poses), "same-route")
    assert c.verdict == DIFFERS, c.measured


def test_exp5_red_and_green_stay_on_the_boundary(runs):
    res = runs["exp5"]
    assert _claim("exp5", res, "on-boundary").verdict == REPRODUCED
    poses = _copy(res, "poses")
    poses[_rows(res, 60), 0, 1] += 0.3  # red 30 cm off for the last minute
    assert _claim("exp5", _with(res, poses=poses), "on-boundary").verdict == DIFFERS


# ---------------------------------------------------------------- seeds


def test_variants_change_seed_and_start_poses_only():
    sc = pc.load_scenario("exp3_split")
    v = pf.scenario_variant(sc, 2)
    assert v.simulation.seed == sc.simulation.seed + 2000
    d = np.abs(v.start_poses - sc.start_poses)
    assert 0 < d[:, :2].max() <= pf.POSE_JITTER and 0 < d[:, 2].max() <= pf.HEADING_JITTER
    assert v.perimeters == sc.perimeters and v.allocation == sc.allocation
    np.testing.assert_array_equal(pf.scenario_variant(sc, 2).start_poses, v.start_poses)


def test_every_claim_has_a_stable_id_and_a_known_verdict(runs):
    for key in ("exp3", "exp4", "exp6", "exp7"):
        claims = pf.assess_experiment(key, runs[key], _ev(key, runs.get(f"{key}-off")))
        ids = [c.id for c in claims]
        assert all(ids) and len(set(ids)) == len(ids), key
        assert {c.verdict for c in claims} <= set(pf.VERDICTS)
        assert {c.kind for c in claims} <= {"input", "designed", "prediction"}
        for c in claims:
            if c.verdict == NOT_TESTABLE:
                assert c.note, c.id  # the reason is given


def test_a_run_where_avoidance_never_acts_is_its_own_counterfactual():
    sc = pc.load_scenario("exp2_shrinking").with_overrides(duration=15.0)
    on = pc.World.from_scenario(sc).run()
    assert pf.avoidance_idle(sc, on)
    off = pc.World.from_scenario(pf.without_avoidance(sc)).run()
    np.testing.assert_array_equal(on.poses, off.poses)
    np.testing.assert_array_equal(on.commands, off.commands)


def test_reduced_tracking_claim_needs_larger_errors(runs):
    res = runs["exp6"]
    same = pf.reduced_tracking_claim({"exp6": res}, {"exp6": res})
    assert same.verdict == DIFFERS and "1.00x" in same.measured
    err = _copy(res, "errors")
    err[..., :2] *= 1.5
    worse = pf.reduced_tracking_claim({"exp6": res}, {"exp6": _with(res, errors=err)})
    assert worse.verdict == REPRODUCED and "1.50x" in worse.measured


def test_reduced_samples_keeps_the_scenario_but_the_samples():
    sc = pc.load_scenario("exp5_static_top")
    red = pf.reduced_samples(sc)
    for a, b in zip(sc.perimeters, red.perimeters, strict=True):
        assert len(b.samples) == round(0.85 * len(a.samples)) and b.motion == a.motion
    assert red.robots == sc.robots and red.simulation == sc.simulation


def test_exp3_layout_claim_fails_with_red_and_green_exchanged(runs):
    res = runs["exp3"]
    c = _claim("exp3", res, "layout")
    assert c.verdict == REPRODUCED and c.measured == "red right, green left, blue left"
    # the layout of the scenario before it followed Sec. 4.3: Red and Green exchanged
    names = ("green", "red", "blue", "black")
    assert _claim("exp3", _with(res, robot_names=names), "layout").verdict == DIFFERS
