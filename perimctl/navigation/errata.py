"""Errata of the navigation part (Sec. 3.1.3.1, 3.3.2-3.3.4, Algorithm 6, Eq. 3.8-3.24).

Examples
--------
>>> from perimctl.navigation.errata import ERRATA
>>> all(e.id.startswith("NAV-") for e in ERRATA)
True
"""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="NAV-A6-RULE",
        where="Algorithm 6, lines 7-11 (Sec. 3.3.2)",
        printed=(
            "if R_i.resultantForce < R_j.resultantForce then V_j.linVel <- MIN_SPEED else "
            "V_i.linVel <- MIN_SPEED, i.e. the robot with the LARGER resultant slows; it is "
            "easily paraphrased the other way, as 'slowing the robot with the smaller "
            "resultant'."
        ),
        correct=(
            "Default yield_rule='larger' (Algorithm 6 as printed): the robot with the larger "
            "resultant -- farther from its goal, typically in transit -- yields, so a robot "
            "already tracking keeps patrolling; ties slow R_i as the printed else-branch. "
            "yield_rule='smaller' implements that paraphrase. The slowing rule is "
            "applied only to closing pairs by default (closing_only=True); the printed "
            "algorithm slows any pair within delta."
        ),
        evidence=(
            "The two texts contradict each other; the algorithm is the primary source. "
            "tests/test_avoidance.py::test_larger_resultant_yields_by_default and "
            "::test_smaller_resultant_rule_option show which robot each rule slows (a "
            "tracking robot near its goal vs a transit robot); safety does not depend on the "
            "choice (hypothesis test runs both rules)."
        ),
        status="both",
    ),
    Erratum(
        id="NAV-A6-SUM",
        where="Algorithm 6, lines 2-6 (Sec. 3.3.2)",
        printed=(
            "attractionForce <- distance(position, goal); repelForce <- distance(R_i, R_j); "
            "resultantForce <- attractionForce + repelForce (scalar distances added)."
        ),
        correct=(
            "Forces are vectors (Sec. 3.3.3, Fig. 3.7): resultant = |k_att (goal - p) + sum "
            "F_R| with a repulsion that grows as the distance shrinks. resultant='scalar' "
            "keeps the printed form."
        ),
        evidence=(
            "A repulsion equal to the distance grows with separation, the opposite of a "
            "repulsion; and since repelForce is common to both robots of the pair it cancels "
            "in the comparison of line 7, which then only compares distances to the goals. "
            "Both forms are tested in tests/test_avoidance.py (parametrised on resultant)."
        ),
        status="both",
    ),
    Erratum(
        id="NAV-A6-MAX",
        where="Algorithm 6, lines 14-16 (Sec. 3.3.2)",
        printed="pair farther than delta: V_i.linVel <- MAX_SPEED, V_j.linVel <- MAX_SPEED",
        correct=(
            "Pairs farther than delta leave the tracker's (saturated) commands unchanged; "
            "forcing MAX_SPEED would override the tracking law's v = v_d cos(e_theta) + k1 e_x."
        ),
        evidence=(
            "With v forced to v_max the closed loop of Eq. 3.13-3.15 is broken and the "
            "along-track error cannot be regulated; Sec. 3.3.4 designs v, not a constant."
        ),
        status="clarified",
    ),
    Erratum(
        id="NAV-A6-DELTA",
        where="Algorithm 6 input (Sec. 3.3.2) and Sec. 3.3.3",
        printed="a threshold value for collision distance delta (with delta > 1); d in Sec. 3.3.3",
        correct=(
            "delta (= d, AvoidanceConfig.distance, metres, default 1.0 m) must exceed the "
            "clearance 2 radius + margin; the dimensionless 'delta > 1' is replaced by that check."
        ),
        evidence="'delta > 1' has no unit; the only physical bound is the robots' own size.",
        status="clarified",
    ),
    Erratum(
        id="NAV-SAFETY",
        where="Sec. 3.3.2-3.3.3 (potential fields)",
        printed="collision avoidance by potential-field repulsion plus the slowing rule",
        correct=(
            "A safety layer bounds each robot's v so that, with exact unicycle integration, "
            "the projection of every close pair's separation onto its current line of centres "
            "stays >= 2 radius + margin (proof in avoid_collisions); the potential field only "
            "shapes the motion, and a keep-right rotation of the repulsion breaks head-on "
            "deadlocks."
        ),
        evidence=(
            "A potential field bounds nothing: test_potential_field_alone_gives_no_guarantee "
            "shows a head-on pair colliding with a weak field and no safety layer; "
            "test_one_step_never_breaches_clearance (hypothesis) and the head-on / 8-robot "
            "swap tests show the layer holds."
        ),
        status="corrected",
        kind="design",
    ),
    Erratum(
        id="NAV-DEADLOCK",
        where="Algorithm 6 and Sec. 3.3.3 (potential fields)",
        printed=(
            "robots avoid each other by potential-field repulsion and by slowing one robot of "
            "each close pair; nothing is said about robots that block each other"
        ),
        correct=(
            "Repulsions can cancel in a cluster and the slowing and clearance rules then hold "
            "robots pressed together for good (a local minimum of the field). A right-hand "
            "rule (AvoidanceConfig.unblock, default on) lets a robot the clearance layer "
            "stopped turn clockwise and creep around what blocks it, the clearance layer "
            "running again on the new commands (the guarantee is kept)."
        ),
        evidence=(
            "tests/test_deadlock.py: a 6-robot cluster with keep_right = 1.5 keeps 5 robots "
            "still without the rule and none with it; random clusters over the documented "
            "ranges (hypothesis) all untangle; the built-in scenarios give identical logs "
            "with the rule (it never triggers there)."
        ),
        status="corrected",
    ),
    Erratum(
        id="NAV-FF",
        where="Eq. 3.23-3.24 (Sec. 3.3.4)",
        printed=(
            "v_d = +-sqrt(xd'^2 + yd'^2), w_d = (yd'' xd' - xd'' yd')/(xd'^2 + yd'^2) with time "
            "derivatives of 'the trajectory defined by the B-spline set of points'"
        ),
        correct=(
            "The spline is parametrised by u, not time: with u' = s/|p_u| (reference speed s "
            "along the curve), xd' = x_u u', xd'' = x_uu u'^2 + x_u u'' and the u'' terms "
            "cancel in Eq. 3.24, so w_d = kappa(u) s exactly and v_d = s (sign = direction; "
            "the reference runs in the spline's CCW orientation with v_d > 0)."
        ),
        evidence=(
            "Derivation above; tests/test_reference.py checks w_d from Eq. 3.24 evaluated "
            "with the chain rule against kappa * s on a non-uniformly parametrised curve."
        ),
        status="clarified",
    ),
    Erratum(
        id="NAV-INIT",
        where="Sec. 3.1.3.1 (initial goal)",
        printed=(
            "the calculated sample at the shortest distance from the robot is the initial "
            "goal; the following samples i+1, i+2, ... (circularly) are the next goals"
        ),
        correct=(
            "The entry point is the exact closest point of the spline (the nearest calculated "
            "sample refined by Newton steps once the robot is within d_out; the nearest sample "
            "alone while farther), and the reference then moves continuously in u at a "
            "commanded speed, not from sample to sample."
        ),
        evidence=(
            "The nearest sample is off the closest point by up to half a sample spacing and a "
            "sample-to-sample goal has no defined feed-forward (Eq. 3.23-3.24 need a smooth "
            "reference); tests/test_reference.py::test_initial_goal_is_closest_point compares "
            "with a dense brute-force search."
        ),
        status="clarified",
    ),
    Erratum(
        id="NAV-GOV",
        where="Sec. 3.3.4 (reference trajectory x_d(t), y_d(t))",
        printed=(
            "the reference is a given time trajectory along the B-spline; nothing says what "
            "happens when the robot cannot keep up (saturation, collision avoidance)"
        ),
        correct=(
            "A documented governor slows the reference when the along-track lag exceeds "
            "governor_free and stops it at governor_stop, and a tracking robot farther than "
            "d_out from its reference re-acquires the closest point (transit)."
        ),
        evidence=(
            "Without it a held-back robot's reference runs away without bound and the "
            "linearisation of Eq. 3.16 (small errors) no longer applies; "
            "tests/test_tracker.py::test_reference_waits_for_a_stuck_robot."
        ),
        status="clarified",
        kind="design",
    ),
    Erratum(
        id="NAV-MOVING",
        where="Eq. 3.23-3.24 on moving perimeters (Sec. 3.3.4, Ch. 4)",
        printed="feed-forward from the spline's derivatives only",
        correct=(
            "Kept (the perimeter's own velocity is not in the feed-forward); the reference is "
            "carried onto each refitted curve by projecting its point, so the curve motion "
            "enters as a small disturbance the feedback rejects."
        ),
        evidence=(
            "A moving curve adds its normal velocity to the reference velocity; the thesis "
            "does not model it. tests/test_reference.py::"
            "test_reference_continuity_through_growing_perimeter bounds the per-step jump."
        ),
        status="clarified",
    ),
)
