"""Errata of thesis Sec. 3.1 (perimeter representation, merge, split, dynamics).

Examples
--------
>>> from perimctl.perimeter.errata import ERRATA
>>> all(e.id.startswith("PER-") for e in ERRATA)
True
"""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="PER-C2",
        where="Sec. 3.1.3, 3.1.3.1, 3.1.4",
        printed=(
            "A B-spline of order n has its first n-1 derivatives continuous; 'to guarantee C2 "
            "continuity it is only necessary to choose n >= 2'; Sec. 3.1.4: C2 holds because "
            "the order is always greater than two."
        ),
        correct=(
            "A spline of order n = degree k + 1 with simple knots is C^(k-1) = C^(n-2): its "
            "first n-2 derivatives are continuous (the k-th is piecewise constant and jumps). "
            "C2 needs order n >= 4, i.e. degree k >= 3. Order 2 (degree 1) is only C0, order "
            "3 only C1. The thesis's degree 20 is C19, so its conclusion holds for that choice."
        ),
        evidence=(
            "Numerically, across interior knots and across the seam u = 0 of the periodic "
            "fit: derivative k-1 matches to ~1e-7 relative (finite-difference level) and "
            "derivative k jumps by 0.2-0.5 of its range, for k = 1..5 "
            "(tests/test_spline.py::test_continuity_is_degree_minus_one and "
            "::test_seam_continuity_is_degree_minus_one). Standard result (de Boor, A "
            "Practical Guide to Splines)."
        ),
        status="corrected",
    ),
    Erratum(
        id="PER-ORIENT",
        where="Sec. 3.1, 3.1.1",
        printed="Input sets of points are clockwise-ordered.",
        correct=(
            "Either orientation is accepted; samples are stored counter-clockwise (positive "
            "signed area, curvature > 0 turning left); a clockwise input is reversed keeping "
            "its first sample. Chord-length parametrisation with period 1 is used (the thesis "
            "does not state one)."
        ),
        evidence="tests/test_spline.py::test_orientation_normalised_to_ccw.",
        status="clarified",
    ),
    Erratum(
        id="PER-DEG20",
        where="Sec. 3.1.3.1, 4.1",
        printed="Degree 20 with 1000 calculated samples gives smooth, well-fit curves.",
        correct=(
            "High-degree interpolation with chord-length parameters is only well behaved for "
            "nearly evenly spaced samples. Scenario shapes are therefore sampled at equal arc "
            "length; unevenly spaced input at degree 20 can loop (flagged by "
            "Perimeter.is_simple, never silently repaired). The evolving set never keeps a "
            "looping curve: it rejects such initial perimeters, and refits a looping merge or "
            "split with intermediate samples on the longest edges (fit_simple, counted in "
            "MotionStats.refined); a split whose piece still loops is not made."
        ),
        evidence=(
            "A pinched ellipse sampled uniformly in polar angle (spacing ratio 7.4, 100 "
            "samples): degree 3 gives length 10.75, degree 20 gives 278.4 and a "
            "self-intersecting curve; the same shape at equal arc spacing gives 10.76 at "
            "degree 20 (tests/test_spline.py::test_degree20_oscillates_on_uneven_sampling). "
            "Likewise a refit with the fixed parametrisation loops at degree 20 when one "
            "sample moves 90 % of the way to its neighbour; the evolving set then refits "
            "from scratch (tests/test_evolving.py::test_looping_refit_is_reparametrised). "
            "A 4 x 1 box with 8 samples per side loops at degree 20 and is simple after one "
            "round of edge samples (tests/test_spline.py::test_fit_simple_adds_edge_samples_"
            "until_the_curve_is_simple, tests/test_evolving.py::test_looping_split_piece_is_"
            "refined_or_the_split_vetoed)."
        ),
        status="clarified",
    ),
    Erratum(
        id="PER-EQ3.4",
        where="Sec. 3.2.3, Eq. 3.4",
        printed="L = sum_{i=0}^{m-1} |s_i - s_{i+1}| over m samples (s_0 .. s_m).",
        correct=(
            "With m calculated samples s_0..s_{m-1} of a closed curve the closing segment "
            "|s_{m-1} - s_0| must be included: L = sum_{i=0}^{m-1} |s_i - s_{(i+1) mod m}| "
            "(Perimeter.polyline_length). It underestimates the arc length; Perimeter.length "
            "is the Gauss-Legendre arc length of the spline."
        ),
        evidence=(
            "Index ranges are inconsistent as printed (m+1 samples named, m listed). Circle "
            "and ellipse lengths agree with 2 pi R and Ramanujan's formula to 1e-7; the "
            "polyline is below them (tests/test_spline.py::test_area_and_length_analytic)."
        ),
        status="clarified",
    ),
    Erratum(
        id="PER-EQ3.2",
        where="Sec. 3.1.4, Eq. 3.2",
        printed=(
            "The speed bound is assumed on the knot samples, as they define the boundary "
            "function, so the boundary speed ||dB/dt|| is bounded."
        ),
        correct=(
            "With a fixed parametrisation the curve point r(u) is a linear combination of the "
            "knot samples with Lagrange-like weights, so ||dB(u)/dt|| <= Lambda max_i "
            "||dp_i/dt||, Lambda = max_u sum_i |L_i(u)| the Lebesgue constant of the "
            "interpolation: 1 for degree 1, (1 + 3 sqrt 3)/4 = 1.549 for uniform cubic, ~2.66 "
            "at degree 20 (Perimeter.boundary_speed_factor). Eq. 3.2 must be checked with "
            "that factor."
        ),
        evidence=(
            "Cubic value equals Marsden's closed form to 1e-9; moving every knot by 1e-3 moves "
            "the degree-20 curve by more than 1e-3 and never more than Lambda 1e-3 "
            "(tests/test_spline.py::test_boundary_speed_factor_is_the_lebesgue_constant)."
        ),
        status="clarified",
    ),
    Erratum(
        id="PER-MERGE",
        where="Sec. 3.1.3.3, Algorithm 1",
        printed=(
            "Convex hull of all points, then hull edges joining vertices of the same polygon "
            "are replaced by that polygon's edge sequence; lines 19-24 step a vertex index "
            "up to the current hull vertex and keep polygon point [vertex] when the index is "
            "odd, described as counting how often the vertex intersects the polygon."
        ),
        correct=(
            "Lines 19-24 count vertex indices, not crossings: the parity of a vertex index "
            "says nothing about being inside the other polygon, lines 19-21 only set vertex = "
            "curVertex, and only one point is appended per hull edge. Implemented (shapely): "
            "union of the knot polygons, a bridge (hull of the near samples) for "
            "near-but-disjoint pairs, the original samples of the union's exterior kept in "
            "ring order, crossing points replaced by chords (notch filling); components of "
            "the 'closer than merge distance' graph merge at once. The result is a simple "
            "polygon containing every input and keeping concavities away from the passage."
        ),
        evidence=(
            "Hypothesis properties over random star pairs (overlapping, touching, disjoint "
            "within the merge distance): valid, CCW, only original samples, contains both "
            "inputs; two overlapping circles give a non-convex union with the analytic area "
            "within 0.5 %; three circles in a chain merge at once (tests/test_merge.py)."
        ),
        status="corrected",
    ),
    Erratum(
        id="PER-MERGE-DIST",
        where="Sec. 3.1.3.3",
        printed=(
            "A merge occurs when samples of different perimeters are within a threshold "
            "distance; also: when the robot's circumscribing circle touches both perimeters."
        ),
        correct=(
            "The two readings differ (knot samples vs. curves). The distance is measured "
            "between the curves (calculated-sample polygons), which is what blocks the "
            "robot's passage; merge_distance is the circle's diameter. merge_distance must "
            "not exceed the split delta, or the pieces of a split merge back at once. "
            "'Closer than' is read inclusively (distance <= merge_distance), and the "
            "detection and the bridging of the merge use this one predicate (near_pairs) "
            "on the same curve polygons; otherwise a pair exactly at the threshold is "
            "detected but not bridged."
        ),
        evidence=(
            "Two growing circles merge when the curve gap reaches merge_distance "
            "(tests/test_evolving.py::test_two_growing_circles_merge_exactly_once); a gap "
            "of exactly merge_distance merges at t = 9.0 instead of raising 'not connected' "
            "(tests/test_evolving.py::test_merge_exactly_at_the_threshold); a pair near "
            "only by its curves is bridged "
            "(tests/test_merge.py::test_group_near_only_by_the_curves_is_bridged)."
        ),
        status="clarified",
    ),
    Erratum(
        id="PER-SPLIT-CMP",
        where="Sec. 3.1.3.4, Algorithm 2 line 8",
        printed="if ||sample - neighbour|| < delta then (record a split pair)",
        correct=(
            "> delta, as the text says (|s_k - s_{k+1}| > delta starts the split). With '<' "
            "every ordinary perimeter would split at its first pair of samples."
        ),
        evidence=(
            "Text of Sec. 3.1.3.4 and Fig. 3.5; find_gaps uses a strict '>' "
            "(tests/test_split.py::test_find_gaps_is_strictly_greater)."
        ),
        status="corrected",
    ),
    Erratum(
        id="PER-SPLIT-ARCS",
        where="Sec. 3.1.3.4, Algorithm 2 lines 3-22, Algorithm 3",
        printed=(
            "Stop at the first gap (break), take its two samples fS, sS and assign every "
            "sample to the nearer of them (ties: smaller set, then random)."
        ),
        correct=(
            "A closed ring needs two cuts: a gap pair (i, i+1), (j, j+1) splits it into the "
            "contiguous arcs i+1..j and j+1..i, each closed by a new edge. Nearest-to-fS/sS "
            "assignment can give non-contiguous sets on curled shapes and splits even with a "
            "single gap. Implemented, a changed rule (the thesis starts a split at a single "
            "gap): arcs between two gaps; among admissible pairs the one with the shortest "
            "closing edges; recursive for more gaps; one gap does not split."
        ),
        evidence=(
            "Counter-example with a curled lobe: assign_samples_thesis gives a "
            "non-contiguous set while split_samples gives contiguous arcs "
            "(tests/test_split.py::test_thesis_assignment_is_not_contiguous_on_a_curled_arc, "
            "::test_single_gap_does_not_split, ::test_three_lobes_split_into_three)."
        ),
        status="changed",
    ),
    Erratum(
        id="PER-SPLIT-AREA",
        where="Sec. 3.1.3.4, Algorithm 2 lines 25-27",
        printed=(
            "if firstCurve.area() and secondCurve.area() > lambda; L_out <- L_out - D_out[key]"
        ),
        correct=(
            "Both areas must exceed lambda (as written, the first operand is only tested for "
            "being non-zero); the parent perimeter L_in[key] is removed, not the gap pair "
            "D_out[key]. Piece areas are the sample-polygon areas."
        ),
        evidence=(
            "Sec. 3.1.3.4 text ('both perimeters should be significant'); "
            "tests/test_split.py::test_too_small_pieces_do_not_split."
        ),
        status="corrected",
    ),
    Erratum(
        id="PER-SPLIT-FILL",
        where="Sec. 3.1.3.4, Algorithm 2 lines 28-37",
        printed=(
            "After adding the curves, each calculated sample is kept with probability 1/2 "
            "(firstCurve <- calculatedSample) so the pieces do not split again at once."
        ),
        correct=(
            "As printed the loop overwrites the curve with single samples after it was added "
            "to the output. Implemented deterministically: each piece's closing edge gets "
            "equally spaced intermediate knot samples every fill_spacing (default delta/2) "
            "before fitting, so no closing edge is a gap; merges fill their new edges the "
            "same way in the evolving set."
        ),
        evidence=(
            "Pieces have no edge longer than max(fill_spacing, original spacing) and do not "
            "split again (tests/test_split.py::test_two_lobes_split_into_contiguous_valid_"
            "pieces); a pinched ellipse splits exactly once "
            "(tests/test_evolving.py::test_pinched_ellipse_splits_exactly_once)."
        ),
        status="corrected",
    ),
    Erratum(
        id="PER-SPLIT-SEP",
        where="Sec. 3.1.3.4 (split condition) with Sec. 3.1.3.3 (merge condition)",
        printed=(
            "A perimeter splits when neighbouring samples are farther apart than delta and "
            "both pieces enclose more than the field of view lambda."
        ),
        correct=(
            "Incomplete: the two rules can contradict each other. Samples advected by a "
            "growing perimeter spread apart, so gaps > delta open in the waist of two merged "
            "growing circles; the cut pieces are then barely apart and the merge rule joins "
            "them at the next update (flapping, ids growing to L+R.1+L+R.2.1+...). Added "
            "conditions: (a) the pieces must be farther apart than merge_distance (sample "
            "polygons when choosing the cut, and the fitted curves with the merge predicate "
            "near_pairs itself); (b) hysteresis in the evolving set: moving the pieces one "
            "more step with the motion they would inherit (private seeded generator) must "
            "not bring any two closer. A pinch, whose halves move apart, still splits."
        ),
        evidence=(
            "Two circles (r 1.5, degree 20) growing forever at 0.05 m/s, merge_distance = "
            "delta = 0.5: before, split at t = 20.0 / merge 20.25 / split 36.25 / ...; now "
            "only the merge at 9.75 although gaps open "
            "(tests/test_evolving.py::test_growing_merged_circles_do_not_flap); "
            "tests/test_split.py::test_min_separation_is_the_complement_of_the_merge_"
            "predicate, ::test_split_perimeter_vetoes_pieces_whose_curves_would_merge; the "
            "pinched ellipse still splits exactly once. GEOS dwithin(a, b, distance(a, b)) "
            "can be False, so every merge/separation test goes through near_pairs."
        ),
        status="clarified",
    ),
    Erratum(
        id="PER-ALG2-LOOP",
        where="Sec. 3.1.3.4, Algorithm 2 lines 4-12",
        printed="i <- 0; while i < len(points): sample <- points[i]; neighbour <- "
        "points[i + 1]; ... (i is never incremented)",
        correct="Loop over every pair of neighbours i, i + 1 mod n, the closing pair "
        "(points[n - 1], points[0]) included: as printed the loop never ends (i stays 0) "
        "and, were i incremented, the last iteration would read points[n], past the end, "
        "and a gap between the last and the first sample would never be found.",
        evidence="perimeter.split.find_gaps scans the n cyclic pairs; "
        "tests/test_errata.py::test_a_gap_at_the_closing_pair_is_found.",
        status="corrected",
    ),
    Erratum(
        id="PER-ORIENT-DIR",
        where="Sec. 3.1, 3.1.3.1 (sample order and travel direction)",
        printed="Clockwise-ordered samples; after the initial goal i the robot follows "
        "i + 1, i + 2, ... (so it travels clockwise)",
        correct="A design choice, not a thesis error: Sec. 3.1.3.1 allows either orientation "
        "('imposing a clockwise or counter-clockwise orientation'). The samples are stored "
        "counter-clockwise (PER-ORIENT) and the robots travel in increasing index, so they go "
        "counter-clockwise. Nothing in Chapter 4 depends on the direction except where robots "
        "meet (Experiment 4's Red and Blue at the waist, Experiment 3's exit points), and the "
        "scenarios were laid out for counter-clockwise travel.",
        evidence="tests/test_spline.py::test_orientation_normalised_to_ccw; the Experiment 4 "
        "scenario comment ('all track counter-clockwise').",
        status="clarified",
        kind="design",
    ),
    Erratum(
        id="PER-SPLIT-ORACLE",
        where="Sec. 3.1.4 (unknown motion) with PER-SPLIT-SEP (b)",
        printed="'those movements are random, which makes it impossible to create a model or "
        "to establish a pattern that would define the perimeter movement'",
        correct="The split veto (b) of PER-SPLIT-SEP moves the pieces one step further with "
        "the motion they would inherit: it looks at the perimeter's future motion, which "
        "Sec. 3.1.4 says nobody knows. It is a rule of the simulated world (it decides when "
        "a split exists), not knowledge given to the robots, which only see the pieces "
        "after the event; but it does shape when splits happen, one more reason the event "
        "times of the report are inputs, not predictions.",
        evidence="perimeter.evolving (MotionStats.vetoed); "
        "tests/test_evolving.py::test_growing_merged_circles_do_not_flap.",
        status="clarified",
        kind="design",
    ),
)
