"""Write the notebooks (run: ``.venv/bin/python notebooks/_make_notebooks.py``).

01-03 derive and verify the Chapter 3 controller; 04 analyses a study with pandas; 05 designs
a tracking controller for another vehicle (the car-like robot) with the design pipeline.

The notebooks are generated so that their code stays small and reviewable; they are written
without outputs (``make test`` executes them via ``tests/test_notebooks.py``).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = """\
%matplotlib inline
import casadi as ca
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import perimctl as pc


def show_errata(*ids):
    rows = [e for e in pc.errata.errata_for("3.3.4") if e.id in ids]
    display(Markdown(pc.errata.to_markdown(rows)))"""

POLY = """\
import itertools
import math


def poly_terms(expr, syms, max_deg=4):
    \"\"\"Monomials of a polynomial CasADi expression: {exponents: coefficient}.

    The coefficient of x^a is the mixed derivative d^|a| expr / dx^a at 0 divided by a!,
    so the terms are read off the expression, not typed in.\"\"\"
    n, zero = len(syms), [0.0] * len(syms)
    terms = {}
    for deg in range(max_deg + 1):
        for combo in itertools.combinations_with_replacement(range(n), deg):
            d = expr
            for i in combo:
                d = ca.jacobian(d, syms[i])
            c = float(ca.Function("d", syms, [d])(*zero))
            if abs(c) > 1e-12:
                exps = tuple(combo.count(i) for i in range(n))
                terms[exps] = c / math.prod(math.factorial(e) for e in exps)
    return terms


def _mono(names, exps):
    return " ".join(n if e == 1 else f"{n}^{{{e}}}" for n, e in zip(names, exps) if e)


def _num(c, mono):
    if not mono:
        return f"{c:g}"
    return {1.0: "", -1.0: "-"}.get(c, f"{c:g}\\\\,")


def latex_collected(terms, names, n_outer):
    \"\"\"LaTeX of a polynomial collected in its first ``n_outer`` variables.\"\"\"
    groups = {}
    for exps, c in terms.items():
        groups.setdefault(exps[:n_outer], []).append((exps[n_outer:], c))
    parts = []
    for outer in sorted(groups, key=lambda e: (-sum(e), [-x for x in e])):
        inner = [_num(c, _mono(names[n_outer:], e)) + _mono(names[n_outer:], e)
                 for e, c in groups[outer]]
        coef = " + ".join(inner).replace("+ -", "- ")
        mono = _mono(names[:n_outer], outer)
        if mono and len(inner) > 1:
            coef = f"({coef})"
        elif mono and coef in ("1", "-1"):
            coef = coef[:-1]
        if mono:
            coef = coef if coef in ("", "-") else coef + "\\\\,"
        parts.append(coef + mono)
    return (" + ".join(parts) or "0").replace("+ -", "- ")"""


def nb_error_dynamics() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 01 - Error dynamics and linearisation (thesis Sec. 3.3.4, Eq. 3.8-3.16)\n\n"
                "Every expression below is *derived* by `perimctl.control.symbolic` with "
                "CasADi (chain rule, `ca.jacobian`), not typed in. Where the thesis prints "
                "something else the erratum is shown next to the derivation."
            ),
            code(SETUP),
            md("## Eq. 3.8-3.9: unicycle kinematics and Eq. 3.10: tracking error"),
            code(
                "dyn = pc.derive_error_dynamics()\n"
                "print('pose      =', dyn.pose)\n"
                "print('q-dot     =', dyn.kinematics)  # Eq. 3.9\n"
                "print('e         =', dyn.error)  # Eq. 3.10"
            ),
            md(
                "The compiled `ca.Function` equals the runtime numpy `pc.tracking_error` "
                "(which also wraps $e_\\theta$ to $(-\\pi, \\pi]$):"
            ),
            code(
                "pose, ref = np.array([0.5, -0.2, 2.9]), np.array([1.0, 0.4, -3.0])\n"
                "print(np.array(dyn.error_fn(pose, ref)).ravel(), pc.tracking_error(pose, ref))\n"
                "show_errata('CTL-3.10')"
            ),
            md(
                "## Eq. 3.11: the error derivative\n\n"
                "`edot_world` is the chain rule along both unicycles (robot and reference); "
                "it is invariant to rigid motions, so evaluating it in the robot frame gives "
                "the compact form:"
            ),
            code("print(dyn.edot_vw)"),
            code(
                "rng = np.random.default_rng(0)\n"
                "pose, ref = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)\n"
                "v, w, vd, wd = 0.3, -0.1, 0.4, 0.2\n"
                "e = dyn.error_fn(pose, ref)\n"
                "print(np.array(dyn.edot_world_fn(pose, ref, v, w, vd, wd)).ravel())\n"
                "print(np.array(dyn.edot_vw_fn(e, v, w, vd, wd)).ravel())\n"
                "show_errata('CTL-3.11')"
            ),
            md(
                "## Eq. 3.12-3.14: feedback inputs\n\n"
                "Substituting $v = v_d\\cos e_\\theta - u_1$, $\\omega = \\omega_d - u_2$ "
                "(Eq. 3.13) gives $\\dot e = f(e, u; v_d, \\omega_d)$ (CasADi does not cancel "
                "the $v_d \\cos e_\\theta$ terms of the first row symbolically; they cancel "
                "numerically):"
            ),
            code("print(dyn.f)\nshow_errata('CTL-3.14')"),
            md("## Eq. 3.16: linearisation at the nominal trajectory ($e = 0$, $u = 0$)"),
            code(
                "lin = pc.linearize(dyn)\n"
                "print('A =', ca.densify(lin.A))\n"
                "print('B =', ca.densify(lin.B))"
            ),
            md("Linearising instead at $v = \\omega = 0$, as the text says, gives other matrices:"),
            code(
                "lin0 = pc.linearize(dyn, about='zero_velocity')\n"
                "print('A =', ca.densify(lin0.A))\n"
                "print('B =', ca.densify(lin0.B))\n"
                "show_errata('CTL-3.16')"
            ),
            md(
                "## The linearisation in action\n\n"
                "Open-loop ($u = 0$) error from a small initial error: nonlinear $f$ versus "
                "$A e$. Both come from the package's CasADi functions."
            ),
            code(
                "from scipy.integrate import solve_ivp\n\n"
                "vd, wd = 0.4, 0.1\n"
                "A, B = lin.numeric(vd, wd)\n"
                "e0 = np.array([0.05, -0.05, 0.1])\n"
                "t = np.linspace(0, 10, 200)\n"
                "nl = solve_ivp(lambda t, e: np.array(dyn.f_fn(e, [0, 0], vd, wd)).ravel(),\n"
                "               (0, 10), e0, t_eval=t, rtol=1e-9)\n"
                "li = solve_ivp(lambda t, e: A @ e, (0, 10), e0, t_eval=t, rtol=1e-9)\n"
                "fig, ax = plt.subplots(figsize=(6, 3.5))\n"
                "for i, name in enumerate(['e_x', 'e_y', 'e_theta']):\n"
                "    ax.plot(t, nl.y[i], f'C{i}', label=f'{name} nonlinear')\n"
                "    ax.plot(t, li.y[i], f'C{i}--', label=f'{name} linearised')\n"
                "ax.set_xlabel('t [s]')\n"
                "ax.legend(fontsize='small', ncol=2)"
            ),
        ]
    )


def nb_pole_placement() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 02 - Pole placement and the gain formulas (Sec. 3.3.4, Eq. 3.15-3.22)\n\n"
                "Controller $u = -K e$ with $K = [[k_1, 0, 0], [0, k_2, k_3]]$ (Eq. 3.15 "
                "corrected)."
            ),
            code(SETUP),
            code("show_errata('CTL-3.15')"),
            md(
                "## Eq. 3.18-3.19: $\\det(sI - A + BK)$, coefficients by `ca.poly_coeff` "
                "(highest power first)"
            ),
            code(
                "cp = pc.characteristic_polynomial()\n"
                "print('g(s) =', cp.g)\n"
                "for p, c in zip((3, 2, 1, 0), ca.vertsplit(cp.g_coeffs)):\n"
                "    print(f's^{p}:', c)"
            ),
            md(
                "CasADi prints the expressions as it builds them. Read off as polynomials in "
                "the gains (each coefficient is the mixed derivative at zero, so nothing is "
                "typed in), they are Eq. 3.19, with the $s^0$ term $k_3\\omega_d^2$:"
            ),
            code(
                POLY + "\n\n"
                "syms = [*ca.vertsplit(cp.k), cp.vd, cp.wd]\n"
                "names = ['k_1', 'k_2', 'k_3', 'v_d', '\\\\omega_d']\n"
                "rows = []\n"
                "for p, c in zip((3, 2, 1, 0), ca.vertsplit(cp.g_coeffs)):\n"
                "    tex = latex_collected(poly_terms(c, syms), names, 3)\n"
                "    rows.append(f'| $s^{p}$ | ${tex}$ |')\n"
                "head = '| power | coefficient of g(s) |\\n|---|---|\\n'\n"
                "display(Markdown(head + '\\n'.join(rows)))"
            ),
            md("## Eq. 3.17: the desired polynomial"),
            code(
                "print('f(s) =', cp.f)\n"
                "for p, c in zip((3, 2, 1, 0), ca.vertsplit(cp.f_coeffs)):\n"
                "    print(f's^{p}:', c)"
            ),
            md(
                "## Eq. 3.20-3.22: matching and solving\n\n"
                "With $k_1 = k_3$ (Eq. 3.21) the $s^1$ equation is linear in $k_2$:"
            ),
            code(
                "sol = pc.solve_gains(cp)\n"
                "print('k1 = k3 =', sol.k1)\n"
                "print('k2 =', sol.k2)\n"
                "print('k at (xi, wn, vd, wd) = (0.7, 1, 0.4, 0.1):',\n"
                "      np.array(sol.fn(0.7, 1.0, 0.4, 0.1)).ravel())\n"
                "print('k at v_d = -0.4:', np.array(sol.fn(0.7, 1.0, -0.4, 0.1)).ravel())"
            ),
            md(
                "The residuals of the three matching equations vanish; the *printed* third "
                "line of Eq. 3.20 ($k_3\\omega_d$ instead of $k_3\\omega_d^2$) does not:"
            ),
            code(
                "xi, wn, vd, wd = 0.7, 1.0, 0.4, 0.1\n"
                "k1, k2, k3 = np.array(sol.fn(xi, wn, vd, wd)).ravel()\n"
                "print('residuals (derived):', np.array(sol.residual_fn(xi, wn, vd, wd)).ravel())\n"
                "printed = k1 * k2 * vd + k3 * wd - 2 * xi * wn**3\n"
                "print('printed Eq. 3.20 third line residual:', printed)\n"
                "show_errata('CTL-3.20', 'CTL-3.22', 'CTL-3.22-POS')"
            ),
            md(
                "## The runtime gain schedule\n\n"
                "`pc.GainSchedule` is the numpy closed form of `sol.fn` (equal to 1e-12 in the "
                "tests), with a documented floor on $|v_d|$ and a clip of $\\omega_d$."
            ),
            code(
                "sched = pc.GainSchedule(xi=0.7, wn=1.0)\n"
                "thesis = pc.GainSchedule(xi=0.7, wn=1.0, form='thesis')\n"
                "vd = np.linspace(-0.5, 0.5, 401)\n"
                "fig, ax = plt.subplots(figsize=(6, 3.5))\n"
                "for wd in (0.0, 0.2, np.pi / 8):\n"
                "    ax.plot(vd, sched(vd, wd).k2, label=f'corrected, w_d={wd:.2f}')\n"
                "ax.plot(vd, thesis(vd, 0.0).k2, 'k:', label='thesis |v_d|, w_d=0')\n"
                "ax.set_ylim(-25, 25)\n"
                "ax.set_xlabel('v_d [m/s]')\n"
                "ax.set_ylabel('k2')\n"
                "ax.legend(fontsize='small')"
            ),
            md("## Verification at the design point with python-control"),
            code(
                "r = pc.verify_design(xi=0.7, wn=1.0, vd=0.4, wd=0.1)\n"
                "print(r.summary())\n"
                "print('ct.place full K =\\n', r.place_K.round(4))\n"
                "r.plot();"
            ),
            md(
                "At $\\omega_d = 0$ the loop decouples into two single-input systems, where "
                "`ct.place` is unique and recovers the entries of $K$:"
            ),
            code("print(pc.verify_design(xi=0.7, wn=1.0, vd=0.4, wd=0.0).checks)"),
        ]
    )


def nb_stability() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 03 - Stability (Sec. 3.3.4.1, Eq. 3.25-3.26)\n\n"
                "Eigenvalues of the runtime schedule over the operating envelope, a Lyapunov "
                "certificate of the linear loop, and the thesis's Lyapunov function."
            ),
            code(SETUP),
            md("## Eigenvalues over the envelope ($|v_d| \\le 0.5$, $|\\omega_d| \\le \\pi/8$)"),
            code(
                "env = pc.verify_envelope(xi_values=(0.3, 0.7, 0.9), wn_values=(0.3, 1.0, 2.0))\n"
                "print(env.summary())\n"
                "for b in env.breaks():\n"
                "    if b['xi'] == 0.7:\n"
                "        print(b)"
            ),
            code(
                "fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))\n"
                "env.plot(axs[0], xi=0.7, wn=1.0)\n"
                "env.plot(axs[1], xi=0.7, wn=0.3)"
            ),
            md(
                "Where $\\omega_n \\le |\\omega_d|$ the exact design does not exist "
                "($k_2 v_d \\le 0$); the schedule clips $\\omega_d$ inside $k_2$, the loop stays "
                "stable but off its design poles. Near $v_d = 0$ the floor bounds $k_2$ and the "
                "margin drops (to 0 at $v_d = \\omega_d = 0$, where $(A, B)$ loses "
                "controllability)."
            ),
            md(
                "### The points that fail, one by one\n\n"
                "Two kinds of grid points are not 'ok'. (1) $\\omega_n \\le |\\omega_d|$ "
                "only happens for $\\omega_n = 0.3$ rad/s, below the largest turn rate "
                "$\\pi/8 = 0.39$ rad/s of the envelope: Eq. 3.22 would make $k_2 \\le 0$; with "
                "the clip the loop is still stable, so these points are a *design* failure (the "
                "poles are not where Eq. 3.17 puts them), not a stability one. The check below "
                "confirms that every one of them is stable. (2) $|v_d| < v_{d,min}$: the gain "
                "$k_2$ would be unbounded (Sec. 3.3.4, condition 2), the schedule floors it, "
                "and the only points that are not asymptotically stable are there: the least "
                "damped eigenvalue reaches 0, because a reference that does not move cannot "
                "steer a lateral error away ($(A, B)$ has rank 2). The simulator never runs "
                "there: the reference moves at `reference_speed` (0.3 m/s by default), six "
                "times the floor."
            ),
            code(
                "by_kind = {}\n"
                "for b in env.breaks():\n"
                "    by_kind.setdefault(b['reason'].split(' (')[0], []).append(b)\n"
                "for kind, rows in by_kind.items():\n"
                "    n = sum(b['count'] for b in rows)\n"
                "    stable = all(b['stable'] for b in rows)\n"
                "    wns = sorted({b['wn'] for b in rows})\n"
                "    print(f'{kind}: {n} points, wn in {wns}, all stable: {stable}')\n"
                "unstable = [b for b in env.breaks() if not b['stable']]\n"
                "assert all(max(map(abs, b['vd_range'])) < 0.05 for b in unstable)\n"
                "assert all(b['stable'] for b in by_kind['wn <= |w_d|'])\n"
                "print('every point that is not stable has |v_d| < vd_min = 0.05 m/s')"
            ),
            code("show_errata('CTL-3.25-GAINS')"),
            md("## Linear loop: $A_{cl}^T P + P A_{cl} = -Q$ with `ct.lyap`"),
            code(
                "ly_lin = pc.lyapunov_linear(xi=0.7, wn=1.0, vd=0.4, wd=0.1)\n"
                "print(ly_lin.P.round(4))\n"
                "print('eig(P) =', ly_lin.eigvals_P, ' residual =', ly_lin.residual)"
            ),
            md(
                "## Eq. 3.25-3.26, derived\n\n"
                "$V = k_2/2 (e_x^2 + e_y^2) + e_\\theta^2/2$. Along the nonlinear error "
                "dynamics with De Luca's nonlinear law the derivative equals Eq. 3.26; with "
                "the linear law along the linearised model (what the thesis says) it does not."
            ),
            code(
                "ly = pc.lyapunov_vdot()\n"
                "print('V                =', ly.V)\n"
                "print('u (De Luca)      =', ly.u_nonlinear)\n"
                "print('V-dot nonlinear  =', ly.vdot_nonlinear)\n"
                "print('V-dot linearised =', ly.vdot_linearized)\n"
                "args = ([0.3, -0.2, 0.5], [1.4, 6.0, 1.4], 0.4, 0.1)\n"
                "print('at a point: nonlinear', float(ly.vdot_nonlinear_fn(*args)),\n"
                "      ' Eq. 3.26', float(ly.eq_3_26_fn(*args)),\n"
                "      ' linearised', float(ly.vdot_linearized_fn(*args)))\n"
                "show_errata('CTL-3.26')"
            ),
            md(
                "### Both derivatives, collected in the errors\n\n"
                "The linear law along the linearised model, read off as a polynomial in "
                "$(e_x, e_y, e_\\theta)$ (coefficients in the gains and the feed-forward): the "
                "cross term $k_2 (v_d - 1)\\, e_y e_\\theta$ is what Eq. 3.26 misses; it vanishes "
                "only at $v_d = 1$, so $\\dot V$ is indefinite for the speeds the robots use."
            ),
            code(
                POLY + "\n\n"
                "syms = [*ca.vertsplit(ly.e), *ca.vertsplit(ly.k), ly.vd, ly.wd]\n"
                "names = ['e_x', 'e_y', 'e_\\\\theta', 'k_1', 'k_2', 'k_3',\n"
                "         'v_d', '\\\\omega_d']\n"
                "lin_terms = poly_terms(ly.vdot_linearized, syms, max_deg=4)\n"
                "tex = latex_collected(lin_terms, names, 3)\n"
                "display(Markdown('$\\\\dot V_{lin} = ' + tex + '$'))\n"
                "display(Markdown('$\\\\dot V_{3.26} = ' +\n"
                "                 latex_collected(poly_terms(ly.eq_3_26, syms), names, 3) + '$'))"
            ),
            md(
                "De Luca's nonlinear law is not polynomial ($\\sin e_\\theta / e_\\theta$); its "
                "derivative is shown as CasADi simplifies it, and its difference to Eq. 3.26 "
                "vanishes at random points:"
            ),
            code(
                "print('V-dot (nonlinear law) =', ca.simplify(ly.vdot_nonlinear))\n"
                "rng = np.random.default_rng(1)\n"
                "gap = max(abs(float(ly.vdot_nonlinear_fn(e, k, vd, wd)) -\n"
                "              float(ly.eq_3_26_fn(e, k, vd, wd)))\n"
                "          for e, k, vd, wd in zip(rng.uniform(-1, 1, (200, 3)),\n"
                "                                  rng.uniform(0.1, 5, (200, 3)),\n"
                "                                  rng.uniform(0.05, 0.5, 200),\n"
                "                                  rng.uniform(-0.4, 0.4, 200)))\n"
                "print('max |V-dot(nonlinear) - Eq. 3.26| over 200 random points:', gap)"
            ),
            md(
                "### The term the thesis drops: $k_2$ varies in time\n\n"
                "With the gain schedule $k_2 = (\\omega_n^2 - \\omega_d^2)/v_d$ changes along the "
                "path, and the product rule adds $\\partial V/\\partial k_2 \\cdot \\dot k_2$ to "
                "$\\dot V$ (erratum CTL-3.25-PD). CasADi gives the factor:"
            ),
            code(
                "k2 = ca.vertsplit(ly.k)[1]\n"
                "print('dV/dk2 =', ca.simplify(ca.jacobian(ly.V, k2)))\n"
                "sched = pc.GainSchedule(xi=0.7, wn=1.0)\n"
                "# a path whose curvature changes: v_d = 0.3 m/s, w_d 0 -> 0.3 rad/s in 2 s\n"
                "t = np.linspace(0, 2, 201)\n"
                "k2_t = sched(np.full_like(t, 0.3), 0.15 * t).k2\n"
                "print('k2 from', k2_t[0].round(3), 'to', k2_t[-1].round(3),\n"
                "      '; max |dk2/dt| =', np.abs(np.gradient(k2_t, t)).max().round(3),\n"
                "      '1/(m s)')\n"
                "show_errata('CTL-3.25-PD')"
            ),
            md(
                "## 200 nonlinear closed-loop runs (seeded)\n\n"
                "`solve_ivp` on the derived error dynamics with `pc.control_law(..., "
                "nonlinear=True)`; forward and backward references."
            ),
            code(
                "runs = pc.lyapunov_nonlinear(n=200, seed=0)\n"
                "print(runs.checks, ' max relative V increase:', runs.max_increase,\n"
                "      ' max final |e|:', runs.final_error.max())\n"
                "runs.plot();"
            ),
            md(
                "The same 200 runs with the thesis's *linear* law (the runtime default): they "
                "converge too, but Eq. 3.25 increases along some of them, so it is not a "
                "Lyapunov function of that law (erratum CTL-3.26)."
            ),
            code(
                "lin_runs = pc.lyapunov_nonlinear(n=200, seed=0, nonlinear=False)\n"
                "print(lin_runs.checks, ' max relative V increase:', lin_runs.max_increase)\n"
                "lin_runs.plot();"
            ),
        ]
    )


def nb_study() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 04 - Analysing a study with pandas\n\n"
                "A *study* runs scenarios over parameter axes and seeds and records one row of "
                "metrics per run (`perimctl study`, `perimctl.study.run_study`). Here the "
                "built-in `smoke` study runs in this process (`workers=0`; on a machine or a "
                "cluster, `workers=N` or `scheduler=ADDRESS` runs the same batches on Dask) "
                "and the table is analysed with pandas."
            ),
            code(
                "%matplotlib inline\n"
                "import tempfile\n"
                "from pathlib import Path\n\n"
                "import matplotlib.pyplot as plt\n"
                "import pandas as pd\n\n"
                "import perimctl as pc\n"
                "from perimctl.study import load_study, plot_study, run_study\n\n"
                "spec = load_study('smoke')\n"
                "print(spec.description, '|', spec.n_runs, 'runs, axes', spec.axes)"
            ),
            code(
                "out = Path(tempfile.mkdtemp()) / 'smoke'\n"
                "result = run_study(spec, out, workers=0, progress=None)\n"
                "table = pd.read_parquet(result.path)\n"
                "table[['scenario', 'controller.reference_speed', 'seed', 'tracking_rms_mean',"
                " 'coverage_mean', 'status']].head()"
            ),
            md(
                "## Metric against parameter, spread over seeds\n\n"
                "The median over seeds, per scenario and reference speed, and the worst seed:"
            ),
            code(
                "ok = table[table.status == 'ok']\n"
                "ok.groupby(['scenario', 'controller.reference_speed'])"
                "[['tracking_rms_mean', 'time_to_converge_max']].agg(['median', 'max'])"
            ),
            code(
                "fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))\n"
                "plot_study(table, 'tracking_rms_mean', 'controller.reference_speed', ax=axes[0])\n"
                "plot_study(table, 'time_to_converge_max', 'controller.reference_speed',"
                " ax=axes[1])\n"
                "fig.tight_layout()"
            ),
            md(
                "## One run in detail\n\n"
                "`SimulationResult.to_dataframe()` is the log as a tidy table (one row per step "
                "and robot); here the position error of each robot of the worst run over time:"
            ),
            code(
                "from perimctl.study import expand_runs, scenario_of\n\n"
                "worst = ok.loc[ok.tracking_rms_mean.idxmax()]\n"
                "run = expand_runs(spec)[int(worst.run)]\n"
                "log = pc.World.from_scenario(scenario_of(run)).run().to_dataframe()\n"
                "log['position_error'] = (log.e_x**2 + log.e_y**2) ** 0.5\n"
                "ax = log.pivot(index='t', columns='robot', values='position_error').plot("
                "figsize=(6, 3))\n"
                "ax.set_ylabel('position error (m)')\n"
                "print(worst.scenario, 'seed', worst.seed, 'speed',"
                " worst['controller.reference_speed'])"
            ),
        ]
    )


def nb_own_vehicle() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 05 - Design a tracking controller for your own vehicle\n\n"
                "The thesis derives its controller by hand for the unicycle (Sec. 3.3.4). "
                "`perimctl.control.design` does every step for any planar vehicle given "
                "symbolically: here the car-like robot (kinematic bicycle, forward only, "
                "steering-angle and steering-rate limits). Replace `car_spec` by your own "
                "`VehicleSpec` and the same cells run."
            ),
            code(SETUP + "\nfrom perimctl.control import design as cd"),
            md(
                "## The model: kinematics, roles, tracked point, limits\n\n"
                "The *roles* say how each state moves under a planar rigid motion (position, "
                "heading, invariant scalar); they are all the pipeline needs to write the "
                "error in the frame of the path."
            ),
            code(
                "spec = cd.car_spec(\n"
                "    wheelbase=0.3, v_max=0.5, steer_max=0.6, steer_rate_max=1.5\n"
                ")\n"
                "print('x  =', spec.state, ' roles', spec.state_roles)\n"
                "print('u  =', spec.inputs, ' roles', spec.input_roles)\n"
                "print('f  =', spec.f)\n"
                "print('input bounds', spec.input_bounds, ' steering', spec.state_bounds[3])"
            ),
            md(
                "## Path-frame error dynamics (Eq. 3.10-3.14 generalised)\n\n"
                "The reference point moves along the spline at speed $s$ with curvature "
                "$\\kappa$; $z$ is the car's state in the reference's frame. Derived by the "
                "chain rule with CasADi, and checked to be independent of the reference "
                "pose:"
            ),
            code(
                "dyn = cd.path_error_dynamics(spec)\n"
                "for name, row in zip(spec.state_names, ca.vertsplit(dyn.F)):\n"
                "    print(f'd z_{name}/dt =', row)\n"
                "print('invariance residual', dyn.invariance_residual)"
            ),
            md(
                "## Nominal motion and linearisation\n\n"
                "The motion that keeps the rear axle on the path: $F(z^*, u^*) = 0$ with "
                "the tracked point's error zero. The pipeline tries symbolic Newton steps "
                "(accepted only where the residual vanishes over the envelope) and otherwise "
                "finds the roots numerically (`casadi.rootfinder`); `nom.how` says which. "
                "The steering angle found is the bicycle's $\\arctan(L\\kappa)$:"
            ),
            code(
                "nom = dyn.nominal(s_range=(0.05, 0.5), kappa_max=1.0)\n"
                "print('found:', nom.how)\n"
                "for k in (-1.0, 0.0, 0.5, 1.0):\n"
                "    z, u = nom.numeric(0.3, k)\n"
                "    print(f'kappa={k:+.1f}: delta*={z[3]:+.6f}',\n"
                "          f'atan(L kappa)={np.arctan(0.3 * k):+.6f}'\n"
                "          f'  v*={u[0]:.3f}  sigma*={u[1]:+.1e}')"
            ),
            code(
                "lin = dyn.linearize(nom)\n"
                "# readable closed forms on a straight path, where the cell above found\n"
                "# z* = 0, u* = (s, 0)\n"
                "pt, straight = ca.vertcat(dyn.z, dyn.u), ca.vertcat(0, 0, 0, 0, dyn.s, 0)\n"
                "A0 = ca.simplify(ca.substitute(ca.jacobian(dyn.F, dyn.z), pt, straight))\n"
                "B0 = ca.simplify(ca.substitute(ca.jacobian(dyn.F, dyn.u), pt, straight))\n"
                "A0, B0 = ca.substitute(A0, dyn.kappa, 0), ca.substitute(B0, dyn.kappa, 0)\n"
                "print('A(s, 0) =', A0)\n"
                "print('B(s, 0) =', B0)\n"
                "print('A(0.3, 0.8) =\\n', lin.numeric(0.3, 0.8)[0].round(4))"
            ),
            md(
                "## Controllability\n\n"
                "Moving, the car is controllable; standing still it is not (steering does "
                "nothing at $v = 0$), and the pipeline says which mode:"
            ),
            code(
                "A, B = lin.numeric(0.3, 0.5)\n"
                "cd.check_controllable(A, B, state_names=spec.state_names, where='s = 0.3')\n"
                "try:\n"
                "    A, B = lin.numeric(0.0, 0.5)\n"
                "    cd.check_controllable(A, B, state_names=spec.state_names, where='s = 0')\n"
                "except pc.InputError as err:\n"
                "    print(err)"
            ),
            md(
                "## Gains over the envelope\n\n"
                "No gain structure is given for the car, so the gains come from "
                "`control.place` at every node of the (speed, curvature) grid, for the "
                "thesis's poles (a pair at $\\xi = 0.7$, $\\omega_n = 1$) plus real poles "
                "at $-2\\xi\\omega_n$ and $-3\\xi\\omega_n$; between nodes they are "
                "interpolated."
            ),
            code(
                "design = cd.design_tracking(\n"
                "    spec, xi=0.7, wn=1.0, kappa_max=1.0, n_s=5, n_kappa=7\n"
                ")\n"
                "print(design.how, design.K_table.shape)\n"
                "print('poles', design.poles.round(4))\n"
                "print('K(0.3, 0.5) =\\n', design.gains(0.3, 0.5)[0].round(3))"
            ),
            md(
                "## Verification: eigenvalues, margins, Lyapunov, simulated decay"
            ),
            code(
                "checks = design.verify()\n"
                "for name, ok in checks.checks.items():\n"
                "    print(f'{name:28s} {ok}')\n"
                "print('phase margins [deg]', checks.phase_margin.round(1))\n"
                "print('decay rates', [round(r['measured'], 3) for r in checks.decay_rates],\n"
                "      'design', design.decay_rate)"
            ),
            code("ax = design.plot_poles()"),
            md(
                "## A short simulation\n\n"
                "Three cars survey a circle; the simulator uses the same pipeline "
                "(`pc.DesignedController`), steering of its kind in transit and each car's "
                "own footprint in collision avoidance."
            ),
            code(
                "per = pc.Perimeter(pc.circle(n=60, radius=3.0), name='C', degree=5)\n"
                "hz = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5,\n"
                "                     fov_area=np.pi)\n"
                "team = pc.Team([[6.0, 0.0, 0.0], [-6.0, 0.0, 0.0], [0.0, 6.0, 0.0]],\n"
                "               vehicle=pc.Car())\n"
                "res = pc.World(hz, team, dt=0.05).run(duration=25.0)\n"
                "for r in res.summary()['robots']:\n"
                "    print(r['name'], r['model'], 'converged at', r['time_to_converge'],\n"
                "          's, RMS',\n"
                "          round(100 * r['rms_tracking_error'], 2), 'cm')\n"
                "ax = res.plot()"
            ),
        ]
    )


def nb_boundary_feedforward() -> nbformat.NotebookNode:
    md, code = new_markdown_cell, new_code_cell
    return new_notebook(
        cells=[
            md(
                "# 06 - Boundary feed-forward on a moving perimeter (law `tangent_ff`)\n\n"
                "The tracking law of *Multiple Dynamic Perimeter Surveillance with Mobile "
                "Robots* follows a reference point running along the spline with the "
                "feed-forward $(v_d, \\omega_d)$ of Eq. 3.23-3.24. On a moving boundary the "
                "point also moves with the boundary's velocity $b$, which that feed-forward "
                "ignores. `tangent_ff` applies the same law and gain schedule to the "
                "reference of the point's whole velocity $q = v_d T + b$:\n\n"
                "$$\\theta_d^* = \\theta_d + \\operatorname{atan2}(q_N, q_T),\\quad "
                "v_d^* = |q|,\\quad "
                "\\omega_d^* = \\frac{\\omega_d v_d (v_d + b \\cdot T)}{|q|^2}$$\n\n"
                "(`perimctl.control.feedforward`; below the floor $|q| < v_{d,min}$ the "
                "heading stays and $v_d^* = q_T$)."
            ),
            code(
                SETUP + "\nimport control as ct\n\nfrom perimctl.control import feedforward as ff"
            ),
            md(
                "## The modified reference\n\n"
                "On a static perimeter ($b = 0$) the rows are the thesis's, bit for bit; a "
                "circle of radius 2 drifting at 0.1 m/s turns the reference towards $q$:"
            ),
            code(
                "row = np.array([2.0, 0.0, np.pi / 2, 0.3, 0.15])  # x_d, y_d, theta_d, v_d, w_d\n"
                "print('b = 0      :', ff.boundary_feedforward(row, [0.0, 0.0]))\n"
                "for b in ([0.1, 0.0], [0.0, 0.1], [0.0, -0.2], [0.0, -0.28]):\n"
                "    print(f'b = {b}:', ff.boundary_feedforward(row, b).round(4))"
            ),
            md(
                "## Error dynamics with an estimated boundary velocity\n\n"
                "The robot feeds forward an estimate $\\hat b = b + \\delta$; $e$ is the "
                "error it measures against its modified reference, $\\delta$ is written along "
                "and across $\\hat q$. The chain rule (CasADi) gives "
                "$\\dot e = F(e, \\delta; v_d^*, \\omega_d^*)$:"
            ),
            code(
                "dyn = ff.derive_feedforward_dynamics()\n"
                "for name, row in zip(['e_x', 'e_y', 'e_theta'], ca.vertsplit(dyn.F)):\n"
                "    print(f'd {name}/dt =', row)"
            ),
            md(
                "Linearised at $e = 0$, $\\delta = 0$: $A$ is the thesis's Eq. 3.16 at "
                "$(v_d^*, \\omega_d^*)$ (structurally, against `pc.linearize()`), and the "
                "estimate error enters through $B_\\delta$:"
            ),
            code(
                "print('A       =', dyn.A)\n"
                "print('B       =', dyn.B)\n"
                "print('A_cl    =', dyn.A_cl)\n"
                "print('B_delta =', dyn.B_delta)\n"
                "print('A equals the thesis A at (v_d*, w_d*):', dyn.matches_thesis)"
            ),
            md(
                "The same derivative from first principles (robot, point on the moving "
                "boundary, the robot's reference built from $\\hat b$ with `atan2`) equals "
                "$F$, and the heading of $\\hat q$ turns at exactly $\\omega_d^*$:"
            ),
            code(
                "rng = np.random.default_rng(0)\n"
                "gap = rate = 0.0\n"
                "for _ in range(100):\n"
                "    pose, th_s = rng.uniform(-2, 2, 3), rng.uniform(-3, 3)\n"
                "    point = pose[:2] + rng.uniform(-1, 1, 2)\n"
                "    vd, wd = rng.uniform(0.2, 0.5), rng.uniform(-0.3, 0.3)\n"
                "    b = rng.uniform(-0.15, 0.15, 2)\n"
                "    b_hat, k = b + rng.uniform(-0.03, 0.03, 2), rng.uniform(0.5, 3, 3)\n"
                "    th_r, vs, ws = np.array(dyn.reference_fn(th_s, vd, wd, b_hat)).ravel()\n"
                "    e = dyn.error_fn(pose, point, th_s, vd, wd, b_hat)\n"
                "    c, s = np.cos(th_r), np.sin(th_r)\n"
                "    delta = np.array([[c, s], [-s, c]]) @ (b_hat - b)\n"
                "    world = dyn.world_fn(pose, point, th_s, vd, wd, b, b_hat, k)\n"
                "    gap = max(gap, float(ca.norm_inf(world - dyn.F_fn(e, delta, vs, ws, k))))\n"
                "    r = dyn.heading_rate_residual_fn(th_s, vd, wd, b_hat)\n"
                "    rate = max(rate, abs(float(r)))\n"
                "print('max |world - F| =', gap, '  max |d theta*/dt - w_d*| =', rate)"
            ),
            md("## One operating point with python-control"),
            code(
                "row = np.array([0.0, 0.0, 0.0, 0.4, 0.2])  # v_d = 0.4 m/s, kappa = 0.5 1/m\n"
                "b = 0.15 * np.array([np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)])\n"
                "_, _, th_s, vs, ws = ff.boundary_feedforward(row, b)\n"
                "A_cl, B_d = dyn.numeric(vs, ws)\n"
                "sys = ct.ss(A_cl, B_d, np.eye(3), np.zeros((3, 2)))\n"
                "P = ct.lyap(A_cl.T, np.eye(3))\n"
                "lam = np.linalg.eigvalsh(P)\n"
                "bound = 2 * np.linalg.norm(P @ B_d, 2) * 0.02 * np.sqrt(lam[-1] / lam[0])\n"
                "print(f'v_d* = {vs:.4f} m/s, w_d* = {ws:.4f} rad/s')\n"
                "print('eigenvalues', sys.poles().round(4))\n"
                "print('desired    ', pc.desired_poles(0.7, 1.0).round(4))\n"
                "print(f'ultimate bound for |delta| <= 0.02 m/s: {bound:.4f}')"
            ),
            md(
                "## Over the envelope\n\n"
                "$v_d \\le 0.5$ m/s, $|\\omega_d| \\le \\pi/8$, $|b| \\le 0.25$ m/s in 8 "
                "directions, $|\\delta| \\le 0.02$ m/s. The bound is that of the linearised "
                "loop with the schedule frozen at each point: "
                "$|e| \\le 2 |P B_\\delta| \\bar\\delta / \\lambda_{min}(Q) "
                "\\sqrt{\\lambda_{max}(P) / \\lambda_{min}(P)}$; it grows without bound as "
                "$v_d^* \\to 0$ (the boundary cancels the along-track motion, the lateral "
                "error is barely steerable). The dotted lines are the worst steady error of a "
                "constant $\\delta$, a lower bound of the true worst case."
            ),
            code(
                "r = ff.verify_feedforward()\n"
                "for key, value in r.summary().items():\n"
                "    print(f'{key:20s} {value}')\n"
                "print('worst point:', r.worst_point())\n"
                "print('v_d         ', r.speeds)\n"
                "print('worst bound ', r.bound.max(axis=(1, 2, 3)).round(3))\n"
                "print('worst steady', r.steady_error.max(axis=(1, 2, 3)).round(3))\n"
                "ax = r.plot()"
            ),
            md(
                "## The bound in a simulation\n\n"
                "RK4 of the nonlinear $F$ at the point above with $|\\delta| = 0.005$ m/s in "
                "a random direction redrawn every 0.25 s, against the bound for 0.005 m/s; "
                "then the thesis's law, which ignores $b$ ($\\delta = -b$), against the bound "
                "of its own operating point for the same 0.005 m/s:"
            ),
            code(
                "def simulate(vs, ws, delta, e0, t):\n"
                "    g = pc.GainSchedule()(vs, ws)\n"
                "    k = [float(g.k1), float(g.k2), float(g.k3)]\n"
                "    out, e = [np.asarray(e0, float)], np.asarray(e0, float)\n"
                "    f = lambda ti, e: np.array(dyn.F_fn(e, delta(ti), vs, ws, k)).ravel()\n"
                "    for ti, dt in zip(t[:-1], np.diff(t)):\n"
                "        k1 = f(ti, e); k2 = f(ti + dt / 2, e + dt / 2 * k1)\n"
                "        k3 = f(ti + dt / 2, e + dt / 2 * k2); k4 = f(ti + dt, e + dt * k3)\n"
                "        e = e + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)\n"
                "        out.append(e)\n"
                "    return np.linalg.norm(out, axis=1)\n\n"
                "pt = ff.verify_feedforward(speeds=[0.4], curvatures=[0.5],\n"
                "                           boundary_speeds=[0.0, 0.15], directions=3,\n"
                "                           estimate_error=0.005)\n"
                "t = np.linspace(0, 25, 501)\n"
                "ang = rng.uniform(0, 2 * np.pi, 101)\n"
                "noise = lambda ti: 0.005 * np.array([np.cos(ang[int(ti / 0.25)]),\n"
                "                                     np.sin(ang[int(ti / 0.25)])])\n"
                "with_ff = simulate(pt.v_star[0, 0, 1, 1], pt.w_star[0, 0, 1, 1], noise,\n"
                "                   [0.4, -0.3, 0.5], t)\n"
                "b_ref = 0.15 * np.array([np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)])\n"
                "without = simulate(0.4, 0.2, lambda ti: -b_ref, [0.4, -0.3, 0.5], t)\n"
                "after = t >= 15\n"
                "print('tangent_ff: max |e| after 15 s', with_ff[after].max().round(4),\n"
                "      '<= bound', pt.bound[0, 0, 1, 1].round(4))\n"
                "print('thesis law: min |e| after 15 s', without[after].min().round(4),\n"
                "      '>  bound', pt.bound[0, 0, 0, 0].round(4), '(its |delta| = |b| = 0.15)')"
            ),
        ]
    )


NOTEBOOKS = {
    "01_error_dynamics.ipynb": nb_error_dynamics,
    "02_pole_placement.ipynb": nb_pole_placement,
    "03_stability.ipynb": nb_stability,
    "04_study_analysis.ipynb": nb_study,
    "05_own_vehicle.ipynb": nb_own_vehicle,
    "06_boundary_feedforward.ipynb": nb_boundary_feedforward,
}


def _write(path: Path, nb: nbformat.NotebookNode) -> None:
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.metadata["language_info"] = {"name": "python"}
    for i, cell in enumerate(nb.cells):  # stable ids: regenerating gives identical files
        cell.id = f"{path.stem[:2]}-{i:02d}"
    nbformat.validate(nb)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".ipynb.tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        nbformat.write(nb, fh)
    os.replace(tmp, path)


def main() -> None:
    for name, build in NOTEBOOKS.items():
        _write(HERE / name, build())


if __name__ == "__main__":
    main()
