"""Errata of the tracking-controller section (thesis Sec. 3.3.4 and 3.3.4.1, Eq. 3.10-3.26).

Each entry was checked against the CasADi derivation in :mod:`perimctl.control.symbolic` and
:mod:`perimctl.control.lyapunov`; the evidence names the test that demonstrates it.

Examples
--------
>>> import perimctl as pc
>>> ids = [e.id for e in pc.errata.errata_for("3.3.4")]
>>> "CTL-3.20" in ids and "CTL-3.26" in ids
True
"""

from __future__ import annotations

from perimctl.errata import Erratum

__all__ = ["ERRATA"]

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        id="CTL-3.10",
        where="Eq. 3.10 (Sec. 3.3.4)",
        printed="e_theta = theta_d - theta (no range given)",
        correct="e_theta = wrap(theta_d - theta) in (-pi, pi]",
        evidence=(
            "Without wrapping, theta = pi - 0.1 tracking theta_d = -pi + 0.1 gives "
            "e_theta = -2pi + 0.2 and the law turns the robot almost a full circle; the error "
            "dynamics are 2pi-periodic in e_theta, so wrapping changes nothing else. "
            "tests/test_gains.py::test_tracking_error_examples."
        ),
        status="clarified",
    ),
    Erratum(
        id="CTL-3.11",
        where="Eq. 3.11 (Sec. 3.3.4)",
        printed="e-dot = [[cos e_th, 0], [sin e_th, 0], [0, 1]] [v_d, w_d] "
        "+ [[-1, e_y], [0, -e_x], [0, -1]] [u1, u2]",
        correct="the second vector is the robot's (v, w), not (u1, u2): "
        "e-dot = [v_d cos e_th - v + e_y w, v_d sin e_th - e_x w, w_d - w]",
        evidence=(
            "Chain rule of Eq. 3.10 along both unicycles (casadi jtimes, "
            "derive_error_dynamics().edot_world, equal to edot_vw at random points to 1e-12); "
            "read with (u1, u2) the printed form differs from it by more than 0.1 at "
            "e = (0.3, -0.2, 0.5), u = (0.1, 0.2), v_d = 0.4, w_d = 0.1, read with (v, w) it "
            "is exact. "
            "tests/test_symbolic.py::test_eq_3_11_needs_v_w_not_u."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.14",
        where="Eq. 3.14 (Sec. 3.3.4)",
        printed="e-dot = [[0, u2, 0], [-u2, 0, 0], [0, 0, 0]] e + [0, sin e_th, 0] v_d "
        "+ [[1, 0], [0, 0], [0, 1]] [v, w]",
        correct="e-dot = [[0, w, 0], [-w, 0, 0], [0, 0, 0]] e + [0, sin e_th, 0] v_d "
        "+ [[1, 0], [0, 0], [0, 1]] [u1, u2], with w = w_d - u2 (Eq. 3.13)",
        evidence=(
            "Substituting Eq. 3.13 into the derived Eq. 3.11 (derive_error_dynamics().f); the "
            "printed form mixes the feedback input u2 into the matrix and (v, w) into the "
            "input vector and differs from f at random points. "
            "tests/test_symbolic.py::test_eq_3_14_printed_differs_corrected_holds."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.15",
        where="Eq. 3.15 (Sec. 3.3.4)",
        printed="[v-dot, w-dot] = [[-k1, 0, 0], [0, k2, k3]] [e_x, e_y, e_z]",
        correct="u = (u1, u2) = -K e with K = [[k1, 0, 0], [0, k2, k3]] and e = (e_x, e_y, "
        "e_theta); i.e. v = v_d cos e_th + k1 e_x, w = w_d + k2 e_y + k3 e_th (Eq. 3.13)",
        evidence=(
            "Eq. 3.18 uses A - BK, so u = -Ke; e_z does not exist (the state is e_theta); the "
            "law is static, not on v-dot, w-dot. Read literally as u = [[-k1,0,0],[0,k2,k3]] e "
            "the loop at (xi, wn, v_d, w_d) = (0.7, 1, 0.4, 0.1) has an eigenvalue +1.92. "
            "tests/test_symbolic.py::test_eq_3_15_printed_signs_unstable."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.16",
        where="Eq. 3.16 (Sec. 3.3.4)",
        printed="linearised 'at e_x = e_y = e_theta = 0 and v, w = 0'",
        correct="linearised at e = 0, u = 0 (v = v_d, w = w_d, the nominal trajectory); the "
        "printed A = [[0, w_d, 0], [-w_d, 0, v_d], [0, 0, 0]], B = [[1,0],[0,0],[0,1]] are right",
        evidence=(
            "casadi jacobian of f(e, u) at e = 0, u = 0 reproduces Eq. 3.16; at v = w = 0 "
            "(linearize(about='zero_velocity')) one gets A = [[0,0,0],[0,0,v_d],[0,0,0]], "
            "B = [[-1,0],[0,0],[0,-1]] instead. tests/test_symbolic.py::test_linearization."
        ),
        status="clarified",
    ),
    Erratum(
        id="CTL-3.20",
        where="Eq. 3.20 (Sec. 3.3.4)",
        printed="2 xi wn^3 = k1 k2 v_d + k3 w_d",
        correct="2 xi wn^3 = k1 k2 v_d + k3 w_d^2 (as Eq. 3.19 itself gives)",
        evidence=(
            "casadi poly_coeff of det(sI - A + BK) has constant term k1 k2 v_d + k3 w_d^2; with "
            "the gains of Eq. 3.21-3.22 the printed line leaves a residual 2 xi wn (w_d - w_d^2) "
            "(0.126 at xi=0.7, wn=1, v_d=0.4, w_d=0.1), the corrected one is identically 0. "
            "tests/test_symbolic.py::test_printed_eq_3_20_fails_corrected_holds."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.22",
        where="Eq. 3.22 (Sec. 3.3.4)",
        printed="k2 = (wn^2 - w_d^2) / |v_d|",
        correct="k2 = (wn^2 - w_d^2) / v_d with the signed v_d (equivalently |v_d| with the "
        "law using sign(v_d) k2 e_y); k2 < 0 for backward motion (Eq. 3.23's minus sign)",
        evidence=(
            "The s^1 equation of Eq. 3.20 is linear in k2 v_d; solve_gains() gives "
            "(wn^2 - w_d^2)/v_d. With |v_d| and v_d = -0.4, w_d = 0.1, xi = 0.7, wn = 1 the "
            "closed loop has eigenvalue +0.512. GainSchedule(form='thesis') reproduces it. "
            "tests/test_gains.py::test_thesis_form_is_unstable_backwards, "
            "tests/test_verify.py::test_thesis_form_fails_backwards."
        ),
        status="both",
    ),
    Erratum(
        id="CTL-3.22-POS",
        where="Eq. 3.22, following text (Sec. 3.3.4)",
        printed="due to the conditions of Eq. 3.17, k1, k2 and k3 are strictly positive constants",
        correct="k1 = k3 = 2 xi wn > 0 always; k2 v_d > 0 only if wn > |w_d| (not implied by "
        "Eq. 3.17), k2 varies with (v_d, w_d) (a gain schedule, not a constant) and "
        "|k2| -> infinity as v_d -> 0",
        evidence=(
            "verify_envelope() over |v_d| <= 0.5, |w_d| <= pi/8: k2 <= 0 exactly where "
            "wn <= |w_d|, unbounded as v_d -> 0. Runtime: GainSchedule floors |v_d| at vd_min "
            "and clips |w_d| at wd_clip * wn (flagged in Gains), check_path() rejects "
            "wn <= max |w_d|. tests/test_verify.py::test_envelope_reports_breaks."
        ),
        status="clarified",
    ),
    Erratum(
        id="CTL-3.25-GAINS",
        where="Eq. 3.25, preceding text (Sec. 3.3.4.1)",
        printed="as velocity decreases the parameters k1, k2 and k3 tend to zero. This makes "
        "the system not controllable",
        correct="k1 = k3 = 2 xi wn do not depend on v_d and k2 grows without bound as "
        "v_d -> 0; what is lost at v_d = w_d = 0 is controllability of (A, B) "
        "(rank ctrb = 2)",
        evidence=(
            "Eq. 3.21-3.22 directly; ct.ctrb of Eq. 3.16 at v_d = w_d = 0 has rank 2, at any "
            "v_d != 0 rank 3. tests/test_verify.py::test_controllability_lost_at_standstill."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.26",
        where="Eq. 3.26 (Sec. 3.3.4.1)",
        printed="along the linearised model (3.16) with the controller (3.15), V-dot = "
        "-k1 k2 e_x^2 - k3 e_theta^2",
        correct="Eq. 3.26 is V-dot along the NONLINEAR error dynamics with the nonlinear law of "
        "De Luca, Oriolo and Vendittelli, u2 = -k2 v_d (sin e_th / e_th) e_y - k3 e_th, and a "
        "constant k2 > 0; with the linear law along Eq. 3.16 V-dot = -k1 k2 e_x^2 + "
        "k2 (v_d - 1) e_y e_th - k3 e_th^2 (indefinite unless v_d = 1). On Eq. 3.16 it would "
        "hold if V used k2 / v_d (the linear law is the linearisation of De Luca's with "
        "b = k2 / v_d); the linear law's stability rests on the frozen-time eigenvalues",
        evidence=(
            "lyapunov_vdot() derives V-dot with casadi; the nonlinear-law V-dot minus Eq. 3.26 "
            "vanishes at random points (1e-12), the linear-law one equals the expression above. "
            "control_law(nonlinear=True) implements the De Luca law with b = k2/v_d; "
            "lyapunov_nonlinear() integrates 200 seeded initial errors: V never increases "
            "and e -> 0; with the linear law (nonlinear=False) all 200 converge too but V "
            "increases along 2 of them (seed 0), so Eq. 3.25 is no Lyapunov function for it. "
            "tests/test_lyapunov.py."
        ),
        status="corrected",
    ),
    Erratum(
        id="CTL-3.21-TEXT",
        where="Sec. 3.3.4, text before Eq. 3.21",
        printed="'one possible configuration for the gains k1 and k2 is: k1 = k3 = 2 xi wn'",
        correct="The configuration fixes k1 and k3 (Eq. 3.21); k2 follows from it (Eq. 3.22).",
        evidence="Eq. 3.21 itself sets k1 = k3; solving Eq. 3.20 with it leaves k2 as the "
        "unknown of the second line (control.symbolic.solve_gains; "
        "tests/test_symbolic.py checks the closed forms).",
        status="clarified",
    ),
    Erratum(
        id="CTL-3.25-PD",
        where="Sec. 3.3.4.1, text after Eq. 3.26",
        printed="'a valid Lyapunov function ... must be semi-positive definite'; V-dot (Eq. 3.26) "
        "is taken with k2 constant",
        correct="A Lyapunov function must be positive definite (V(0) = 0 and V(e) > 0 for "
        "e != 0; the text's own argument 'V(e) = 0 holds for V(0)' is that property); a "
        "semi-definite V proves nothing. With the gain schedule k2 = (wn^2 - w_d^2) / v_d "
        "varies with time, and V-dot gains the term (dk2/dt) (e_x^2 + e_y^2) / 2, which the "
        "thesis drops; it is small only while v_d and w_d change slowly.",
        evidence="Differentiating Eq. 3.25 with k2(t) gives the extra term by the product "
        "rule; notebooks/03_stability.ipynb derives V-dot with casadi for both laws "
        "(control.lyapunov.lyapunov_vdot) and dV/dk2, executed by "
        "tests/test_notebooks.py::test_notebook_executes.",
        status="clarified",
    ),
)
