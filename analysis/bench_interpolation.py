"""Benchmark: perimctl's periodic B-spline fit against geomdl (thesis Tables 4.1-4.2).

Fits the scenario shapes (full and with 15 % of the samples removed, like
Sec. 4.1) at degree 20 and evaluates 1000 calculated samples, with perimctl
and with geomdl (a pure-Python NURBS library of the kind whose timings the
thesis reports: 0.11-0.14 s per perimeter). geomdl's ``interpolate_curve`` is
an *open* interpolant (the first sample is repeated at the end to close the
ring); that is fine as a timing baseline, not as a periodic fit.

It also times a refit of moving samples (fixed parametrisation, cached inverse
and evaluation matrix) separately from a first fit, and checks that while the
samples drift the refitted curve stays within tolerance of a fresh
chord-length fit.

BLAS runs single-threaded (``OPENBLAS_NUM_THREADS=1`` unless already set):
the machine's cores are shared and multithreaded BLAS on tiny systems mostly
measures thread wake-up; geomdl is single-threaded too.

Usage::

    python analysis/bench_interpolation.py [--json] [--repeat N]

With ``--json`` the last line is one JSON object with ``perimctl_s``,
``geomdl_s`` and ``ratio`` (geomdl median over perimctl median), plus
``refit_s``, ``first_fit_s``, ``refit_speedup`` and ``drift_max_rel``, and the
median time of one :meth:`PerimeterSet.step` with 3 and 192 moving perimeters
(``set_step_3_s``, ``set_step_192_s``).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402

import perimctl as pc  # noqa: E402

DEGREE = 20
N_CALCULATED = 1000


def shapes() -> dict[str, np.ndarray]:
    """The scenario-like shapes of Sec. 4.1 (full sample sets)."""
    return {
        "exp1-3 rough circle": pc.rough_circle(n=100, radius=5.0, roughness=0.1, seed=1),
        "exp2 star": pc.star(n=100, points=5, inner=3.0, outer=5.0),
        "exp4 ellipse": pc.ellipse(n=100, a=6.0, b=3.0),
        "exp5-7 complex": pc.complex_shape(n=150, size=10.0),
    }


def reduced(p: np.ndarray) -> np.ndarray:
    """The same ring with 15 % of its samples removed (evenly, deterministic)."""
    n = p.shape[0]
    drop = np.unique(np.round(np.linspace(0, n, round(0.15 * n), endpoint=False)))
    return np.delete(p, drop.astype(int), axis=0)


def median_time(fn: Callable[[], object], repeat: int) -> float:
    fn()  # warm up (imports, caches)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def perimctl_fit(p: np.ndarray) -> np.ndarray:
    per = pc.Perimeter(p, degree=DEGREE, n_calculated=N_CALCULATED)
    return per.calculated_samples


def geomdl_fit(p: np.ndarray) -> np.ndarray:
    from geomdl import fitting

    pts = [(float(x), float(y)) for x, y in np.vstack((p, p[:1]))]
    curve = fitting.interpolate_curve(pts, DEGREE)
    curve.sample_size = N_CALCULATED
    return np.asarray(curve.evalpts)


def drift_check(steps: int = 60, dt: float = 0.1) -> dict[str, float]:
    """Refit along a smooth drift and compare with fresh chord-length fits."""
    per = pc.Perimeter(pc.rough_circle(n=100, radius=5.0, seed=2), degree=DEGREE)
    model = pc.RadialMotion(rate=0.2) + pc.RandomWalkMotion(speed=0.05, smooth=4.0)
    rng = np.random.default_rng(0)
    size = float(np.ptp(per.samples, axis=0).max())
    worst, refits, fresh_fits, t = 0.0, 0, 0, 0.0
    for _ in range(steps):
        moved = per.samples + model.displace(per.samples, t, dt, rng)
        new = per.refit(moved)
        refits += 1
        fresh_fits += new.knot_params is not per.knot_params
        per, t = new, t + dt
        fresh = pc.Perimeter(per.samples, degree=DEGREE)
        dev = fresh.closest_point(per.calculated_samples).distance.max()
        worst = max(worst, float(dev) / size)
    return {"drift_max_rel": worst, "drift_steps": refits, "drift_reparametrised": fresh_fits}


def perimeter_set(n_per: int) -> pc.PerimeterSet:
    """``n_per`` dynamic perimeters on a 10 m grid, as in ``bench_simulation.py``'s scenes.

    A third each: rough circle (60 samples) with a smoothed random walk, circle (40)
    with smoothed noise, ellipse (48) growing radially; degree 20, 1000 calculated
    samples, thresholds of the scenario defaults.
    """
    cols = int(np.ceil(np.sqrt(n_per)))
    pers, motions = [], {}
    for j in range(n_per):
        c = (10.0 * (j % cols), 10.0 * (j // cols))
        name = f"P{j}"
        if j % 3 == 0:
            p = pc.rough_circle(n=60, radius=2.5, roughness=0.1, modes=4, center=c, seed=j)
            motions[name] = pc.RandomWalkMotion(speed=0.03, smooth=3.0)
        elif j % 3 == 1:
            p = pc.circle(n=40, radius=2.0, center=c)
            motions[name] = pc.NoisyMotion(pc.StaticMotion(), sigma=0.01, smooth=4.0)
        else:
            p = pc.ellipse(n=48, a=2.5, b=1.5, center=c)
            motions[name] = pc.RadialMotion(rate=0.02, stop=30.0)
        pers.append(pc.Perimeter(p, name=name, degree=DEGREE, n_calculated=N_CALCULATED))
    return pc.PerimeterSet(
        pers, motions=motions, merge_distance=0.5, split_delta=0.5, fov_area=np.pi, seed=0
    )


def set_step_time(n_per: int, steps: int, dt: float = 0.25) -> float:
    """Median wall time of one ``PerimeterSet.step`` (move, refit, merge, split)."""
    s = perimeter_set(n_per)
    s.step(dt)  # first refits build the cached inverses
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        s.step(dt)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object last")
    ap.add_argument("--repeat", type=int, default=15, help="perimctl repetitions per shape")
    ap.add_argument("--geomdl-repeat", type=int, default=3, help="geomdl repetitions per shape")
    args = ap.parse_args(argv)

    rows, pm_all, gd_all = [], [], []
    for name, p in shapes().items():
        for label, q in (("full", p), ("reduced", reduced(p))):
            tp = median_time(lambda q=q: perimctl_fit(q), args.repeat)
            tg = median_time(lambda q=q: geomdl_fit(q), args.geomdl_repeat)
            pm_all.append(tp)
            gd_all.append(tg)
            rows.append((f"{name} ({label}, n={len(q)})", tp, tg))

    # refit of a moving 100-sample perimeter vs its first fit
    base = pc.Perimeter(pc.rough_circle(n=100, radius=5.0, seed=3), degree=DEGREE)
    rng = np.random.default_rng(1)
    walk = pc.RandomWalkMotion(speed=0.05, smooth=3.0)
    moves = [base.samples + walk.displace(base.samples, 0.0, 0.1, rng) for _ in range(8)]
    _ = base.refit(moves[0]).calculated_samples  # builds the cached inverse once
    it = iter(range(10**9))
    t_refit = median_time(
        lambda: base.refit(moves[next(it) % len(moves)]).calculated_samples, 10 * args.repeat
    )
    t_first = median_time(lambda: perimctl_fit(base.samples), args.repeat)
    drift = drift_check()
    t_set3, t_set192 = set_step_time(3, 100), set_step_time(192, 10)

    pm, gd = float(np.median(pm_all)), float(np.median(gd_all))
    width = max(len(r[0]) for r in rows)
    print(f"degree {DEGREE}, {N_CALCULATED} calculated samples; median of repeats")
    print(f"{'shape':<{width}}  {'perimctl [s]':>12}  {'geomdl [s]':>10}  {'ratio':>7}")
    for label, tp, tg in rows:
        print(f"{label:<{width}}  {tp:12.2e}  {tg:10.2e}  {tg / tp:7.1f}")
    print(f"{'median':<{width}}  {pm:12.2e}  {gd:10.2e}  {gd / pm:7.1f}")
    print(
        f"100-sample perimeter: first fit {t_first * 1e3:.3f} ms, refit of moved samples "
        f"{t_refit * 1e3:.3f} ms ({t_first / t_refit:.0f}x faster)"
    )
    print(
        f"drift ({drift['drift_steps']} refits, {drift['drift_reparametrised']} re-parametrised):"
        f" max deviation from a fresh chord-length fit {drift['drift_max_rel']:.1e} of the size"
    )
    print(
        f"PerimeterSet.step (every perimeter moving): {t_set3 * 1e3:.2f} ms for 3 perimeters, "
        f"{t_set192 * 1e3:.1f} ms for 192"
    )
    result = {
        "perimctl_s": pm,
        "geomdl_s": gd,
        "ratio": gd / pm,
        "first_fit_s": t_first,
        "refit_s": t_refit,
        "refit_speedup": t_first / t_refit,
        **drift,
        "set_step_3_s": t_set3,
        "set_step_192_s": t_set192,
        "degree": DEGREE,
        "n_calculated": N_CALCULATED,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "shapes": {label: {"perimctl_s": tp, "geomdl_s": tg} for label, tp, tg in rows},
    }
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
