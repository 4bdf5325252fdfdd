"""Where the thesis's task assignment (Sec. 3.2, 3.3.5, Alg. 4-5) is wrong or ambiguous."""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="ALC-3.4",
        where="Eq. 3.4, Alg. 4 lines 5-8",
        printed="L = sum_{i=0}^{m-1} |s_i - s_{i+1}| over the samples s_0..s_m; Algorithm 4 "
        "loops while i < size - 1",
        correct="For a closed curve the closing segment |s_{m-1} - s_0| must be counted: "
        "L = sum_i |s_i - s_{(i+1) mod m}| over the m calculated samples "
        "(Perimeter.polyline_length, the default length='polyline'; length='spline' uses "
        "the accurate arc length).",
        evidence="For m uniform samples of a circle the open sum is short by one chord, "
        "2 pi r / m (0.1 % at m = 1000); with the closing chord the polyline is within "
        "1.7e-6 relative of 2 pi r (test_efficiency::test_inputs_from_circles_match_the_"
        "analytic_answer).",
        status="clarified",
    ),
    Erratum(
        id="ALC-3.6",
        where="Eq. 3.6",
        printed="t_t = ||x(t_k) - x_d(t_k)|| / v_max with x_d the 'desired pose' at t_k, "
        "while the text speaks of the 'entrance point' of the perimeter",
        correct="x_d is the entry point: the closest point of the target curve to the robot "
        "(PerimeterLike.closest_point); only the position (x, y) enters, not the heading.",
        evidence="Before a task is assigned there is no desired pose; the text defines t_t as "
        "straight-line travel to the entrance point. Distances to circles equal |d - r| "
        "(test_efficiency::test_inputs_from_circles_match_the_analytic_answer).",
        status="clarified",
    ),
    Erratum(
        id="ALC-3.7-N",
        where="Eq. 3.7, Eq. 3.3",
        printed="E_ct = (t_t + ct) / N, so C_e = L / E_ct = N v_max L / (d + L)",
        correct="As printed C_e grows linearly with N: a perimeter that already has robots "
        "attracts more. The scenarios keep the printed form (team = swap_team = 'printed', "
        "alias 'multiply'), the reading pre-registered from the text (formula, prose and "
        "Algorithm 4 agree; perimctl.figures.conventions); the per-robot share E_ct = "
        "N (t_t + ct) (team='divide', alias 'shared', C_e ~ 1/N) is run beside it in the "
        "report's convention-sensitivity table. With phase two of Algorithm 5 as printed "
        "(ALC-ALG5-N) the two forms give the same allocations, so the choice matters only "
        "at exit points: there the printed form sends robots to the crowded perimeter "
        "(Experiments 3, 5 and 7 end with all four robots on one perimeter), which "
        "contradicts the thesis's 'two for each' and 'all perimeters covered'",
        evidence="At an exit point t_t = 0 gives own C_e = f(N_own) v_max and the other side "
        "f(N_other) v_max L_o/(d + L_o) < f(N_other) v_max; with f increasing no counting "
        "of N can make 3+1 swap but keep 2+2, so Experiment 3 (two robots per piece) "
        "contradicts the printed form -- provided the swap counts the robot on both sides "
        "(count-self N) or the split leaves 3 + 1; from a 2 + 2 split neither form makes "
        "anyone swap, so the argument rests on those conditions: scripted in "
        "test_swap::test_experiment_3_with_"
        "printed_eq_3_7_everybody_crowds_one_piece (ends 4+0) vs ..._end_two_per_piece. "
        "The frozen phase two gives identical allocations for both forms "
        "(test_greedy::test_frozen_phase_two_lets_every_extra_robot_choose_alone)",
        status="both",
    ),
    Erratum(
        id="ALC-3.7-SELF",
        where="Eq. 3.7, Alg. 4 line 4",
        printed="N = number of robots already allocated to the perimeter, at least 1",
        correct="Algorithm 4 line 4: N = max(1, allocated) (count_self=False) in the allocation "
        "functions; count_self=True counts the candidate (N = allocated + 1, the team it "
        "would be part of). The exit-point swap counts the robot on both sides (own: the "
        "robots on it, itself included; other: the robots there plus itself). With the "
        "frozen phase two both countings give the same allocations (every perimeter has "
        "one robot after phase one); the exit-point swap's counting has no scenario key "
        "(the text's 'already allocated' on the other side is not run)",
        evidence="team_size([0, 1, 2]) = [1, 1, 2] vs [1, 2, 3] (test_efficiency::"
        "test_count_self_adds_the_candidate); test_greedy::test_frozen_phase_two_lets_"
        "every_extra_robot_choose_alone runs both countings",
        status="both",
    ),
    Erratum(
        id="ALC-ALG5-ORDER",
        where="Sec. 3.2.4, Alg. 5 lines 3-24",
        printed="Text: for each perimeter rank the robots by C_e, then allocate greedily. "
        "Algorithm 5: loop over the robots in list order, each takes its best perimeter "
        "not yet assigned.",
        correct="Both implemented (method='rank' / 'list'); default 'rank': the best open "
        "(robot, perimeter) pair is served first, ties first come first served (lower "
        "robot index, then the robot's current perimeter, then lower perimeter index).",
        evidence="After the Experiment 7 split (3 robots on the merged perimeter, Black on "
        "one piece) 'rank' moves only the robot nearest the new piece, as reported; "
        "'list' sends Green to piece B and Blue to piece A, where Black already is "
        "(two robots travel instead of one; test_greedy::test_experiment_7_*). On a 2x2 "
        "case 'list' is 0.40 below optimal, 'rank' optimal "
        "(test_greedy::test_rank_serves_the_best_pair_first_list_follows_robot_order).",
        status="both",
    ),
    Erratum(
        id="ALC-ALG5-N",
        where="Alg. 5 lines 17, 20, 25-36",
        printed="Only D.isAssigned is set; D.allocatedVehicles is never incremented, so "
        "phase two (line 29) evaluates every perimeter with N = 1. Line 20 assigns "
        "R_unassigned <- R_all[i] instead of appending.",
        correct="Phase two as printed is the default (phase_two='frozen'): the remaining "
        "robots choose with the N that phase one left (one robot everywhere), not updated "
        "while they are assigned, as the text says ('the remaining vehicles will "
        "recalculate their Coverage Efficiency ... and a new allocation round ... goes "
        "on'). phase_two='sequential' updates N after every robot. Line 20's assignment is "
        "read as appending to R_unassigned",
        evidence="With the printed Eq. 3.7 the sequential form snowballs: Experiment 4's two extra "
        "robots both join one circle (3 + 1), against 'each follows its respective "
        "perimeter'; the frozen form gives 2 + 2 (report: claim exp4 own-circle) and keeps "
        "Blue on its perimeter at Experiment 7's merge. Slot utilities by hand: "
        "test_greedy::test_phase_two_with_printed_n_snowballs_and_shared_spreads "
        "(sequential), test_greedy::test_frozen_phase_two_lets_every_extra_robot_choose_"
        "alone (frozen)",
        status="both",
    ),
    Erratum(
        id="ALC-3.2.4-OUT",
        where="Sec. 3.2.4 (three outcomes), future work Sec. 5.2",
        printed="Reallocation leads to 'reorder the visiting sequence', 'a different task' "
        "or 'the same task' (not defined so as to exclude each other); fewer robots than "
        "perimeters left to future work",
        correct="Per robot, in precedence: DIFFERENT_TASK if the new perimeter is not the "
        "successor of the old one (merged perimeter / nearest split piece); "
        "VISITING_ORDER_CHANGED if it is, but the old visiting order mapped through the "
        "successors differs from the new one; else SAME_TASK. With fewer robots than "
        "perimeters phase one decides, and the uncovered ones are listed in the result.",
        evidence="test_reallocation::test_hand_computed_three_outcomes_on_arrays, "
        "test_experiment_7_only_blue_is_reassigned; test_greedy::test_more_perimeters_"
        "than_robots_names_the_uncovered.",
        status="clarified",
    ),
    Erratum(
        id="ALC-3.27-GAP",
        where="Eq. 3.27",
        printed="L = sum_{i<m} |s_i - s_{i+1}| - sum_{i<|V|} |v_i - v_{i+1}| over the visited "
        "samples V",
        correct="Subtract the arc length of every knot interval whose two ends were visited "
        "(spline arc length between consecutive knot parameters): L_unvisited = L - "
        "sum_{i: v_i and v_{i+1} visited} (s(u_{i+1}) - s(u_i)). rule='printed' keeps the "
        "chord form. Also the printed upper limit |V| - 1 would read v_{|V|}, one past the "
        "end.",
        evidence="If V is not contiguous the printed sum also subtracts the chord across "
        "the unvisited gap: visiting knots {0, 1, 4} of an 8-knot unit circle, the printed "
        "form removes 0.765 + 1.848 m, the arc form 0.785 m (test_visited::test_unvisited_"
        "length_arc_form_and_printed_form).",
        status="both",
    ),
    Erratum(
        id="ALC-3.27-MOOT",
        where="Sec. 3.3.5, Eq. 3.27 with Eq. 3.3-3.7",
        printed="At an exit point the robot compares C_e computed with the unvisited length "
        "of its own perimeter",
        correct="On its own perimeter t_t = 0, so C_e = L_u / (L_u / v_max / N) = N v_max "
        "(or v_max / N) for every L_u > 0: the unvisited length cannot affect the "
        "decision, which depends only on the team sizes and L_o / (d + L_o) of the other "
        "side. This reading (the printed one: Eq. 3.27 rewrites Eq. 3.4, so L changes in the "
        "coverage time too) is the one the scenarios use (unvisited='everywhere', "
        "pre-registered from the text). The other reading, L_u in the reward only with the "
        "whole perimeter's coverage time (unvisited='reward': own C_e = f(N) v_max L_u / L, "
        "falling as the robot covers its perimeter), makes Eq. 3.27 matter; its outcomes "
        "are the column 'reward' of the report's convention-sensitivity table",
        evidence="Algebra; test_swap::test_own_value_does_not_depend_on_the_unvisited_"
        "length; test_swap::test_reward_reading_lets_a_lone_robot_leave",
        status="clarified",
    ),
    Erratum(
        id="ALC-4.3-EXP3",
        where="Sec. 4.3 (Experiment 3), Sec. 3.3.5",
        printed="All four robots change piece (Green and Blue left to right, Red right to "
        "left 'as the distance decreases', Black right to left) and end two per piece",
        correct="With the swap rule (own: t_t = 0, N = robots on it; other: N = robots "
        "there + 1; C_e per robot) a robot leaves only a piece with at least two robots "
        "more than the other (n_own L_o/(d + L_o) > n_other + 1): from 3+1 or 4+0 exactly "
        "the needed robots swap and the end state 2+2 is stable. Red's reported swap "
        "('as it approaches the leftmost perimeter ... due to the decrease of the distance') "
        "is its distance d to the OTHER piece, which enters that piece's C_e through "
        "L_o / (d + L_o): it rises towards 1 as Red nears the left piece, but a swap still "
        "needs n_own L_o/(d + L_o) > n_other + 1, which no d meets from 2 + 2 (with the "
        "per-robot share). With Eq. 3.7 as printed (the scenarios' pre-registered reading) "
        "the own side is worth n_own and the other (n_other + 1) L_o/(d + L_o): from 2 + 2 "
        "a robot near its exit point leaves for the other piece, as the thesis's Green and "
        "Blue do (left to right), but then nobody comes back and all four end on one "
        "piece. No reading gives all four of the reported moves and the final 2 + 2. The "
        "layout is the thesis's: at the split Red is on the right piece and Green and Blue "
        "on the left (Sec. 4.3), so the moves differ because of the swap rule, not because "
        "a robot starts on the other piece",
        evidence="Scripted two-circle Experiment 3 (no simulator): 3+1, 4+0 and 0+4 starts "
        "end 2+2 with |n_left - 2| swaps and stay there (test_swap::test_experiment_3_"
        "robots_end_two_per_piece); report: exp3 claims 'swaps', 'story-*' and "
        "'two-per-piece' under every reading (the convention-sensitivity table)",
        status="clarified",
    ),
    Erratum(
        id="ALC-3.3.5-IDX",
        where="Sec. 3.3.5",
        printed="Exit points and visited samples are saved as 'their position on the knot "
        "vector'; 'metric described in Section 3.3.5'",
        correct="They are indices of knot samples (the interpolated points), valid until the "
        "next re-interpolation with a different sample count (merge/split); stale tables "
        "raise AllocationError. The metric is the one of Sec. 3.2.3.",
        evidence="test_exit_table::test_coordinates_follow_the_deformation_and_refuse_new_knot_"
        "vectors.",
        status="clarified",
    ),
)
