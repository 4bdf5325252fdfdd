"""``report/REPORT.md``: the thesis beside what the runs measured, with verdicts.

The report is assembled from what the driver wrote to disk, so a partial run
(``--only exp3``) regenerates the report with the latest results of every
experiment that has them:

* ``runs/<key>/summary.json`` -- the run summary (:meth:`perimctl.SimulationResult.summary`);
* ``runs/<key>/claims.json`` -- the :class:`~perimctl.figures.Claim` list of the reference run;
* ``runs/<key>/seeds.json`` -- the claims of every seed variant (:mod:`perimctl.figures.seeds`)
  and their window study (:mod:`perimctl.figures.windows`);
* ``runs/interpolation.json`` -- the measurements of Tables 4.1 and 4.2 (the timings
  themselves go to ``runs/timings.md``, :func:`run_timings_markdown`: they change from run to
  run, and the report must not);
* ``figures/*.png`` -- embedded when present.

Examples
--------
>>> import tempfile
>>> import perimctl.figures as pf
>>> with tempfile.TemporaryDirectory() as d:
...     text = pf.build_report(d)
>>> text.splitlines()[0]
'# Reproduction of thesis Chapter 4 with perimctl'
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .claims import THESIS_REPORTS, Claim, claims_from_dicts
from .conventions import AMBIGUITIES
from .names import (
    EXPERIMENTS,
    INTERPOLATION_SCENES,
    experiment_figure_names,
)

__all__ = [
    "CHAPTER4_NOTES",
    "CONVENTIONS",
    "build_report",
    "interpolation_markdown",
    "run_timings_markdown",
]


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _fig(out: Path, name: str, caption: str) -> str:
    if (out / "figures" / name).is_file():
        return f"![{caption}](figures/{name})\n\n*{caption}*\n"
    return f"*({caption}: `figures/{name}` not generated in this run)*\n"


def _fmt(x: Any, fmt: str = ".2f", unit: str = "") -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:{fmt}}{unit}"
    return f"{x}{unit}"


def interpolation_markdown(data: dict) -> str:
    """Tables 4.1 and 4.2 from ``runs/interpolation.json`` (see the driver)."""
    rows = {r["key"]: r for r in data.get("rows", [])}
    parts = []
    for reduced, title in ((False, "Table 4.1: all samples"), (True, "Table 4.2: 15 % removed")):
        lines = [
            f"**{title}** (degree {data.get('degree', 20)}, "
            f"{data.get('n_calculated', 1000)} calculated samples, median of "
            f"{data.get('repeats', '?')} runs)",
            "",
            "| Scene | samples | thesis (s) | measured here (s) | measured / thesis |",
            "|---|---|---|---|---|",
        ]
        for sc in INTERPOLATION_SCENES:
            r = rows.get(sc.key)
            if r is None:
                continue
            th = sc.thesis_reduced_s if reduced else sc.thesis_full_s
            m = r["reduced_s"] if reduced else r["full_s"]
            n = r["n_reduced"] if reduced else r["n_samples"]
            lines.append(f"| {sc.label} | {n} | {th:.3f} | {m:.4f} | {m / th:.2f} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


#: Table 4.2's gain counts as reproduced when the reduced sets take at most this fraction
#: of the time of the full sets (the thesis's gains are 18-31 %; half the smallest).
REDUCED_GAIN = 0.09


def _reduced_verdict(rows: list[dict]) -> str:
    """Table 4.2: is 'fewer samples interpolate faster' (Sec. 4.1) seen in the timings?

    Judged on the ratios of the same run (on the timings page, never in ``REPORT.md``:
    they change from run to run). Table 4.2 shows the gain on every row, so every scene
    must show it: reproduced only if each scene's reduced set takes at most
    ``1 - REDUCED_GAIN`` of its full set's time.

    Examples
    --------
    >>> rows = [{"label": "a", "full_s": 1.0, "reduced_s": 0.7}]
    >>> _reduced_verdict(rows).split("**")[-2]
    'reproduced'
    """
    ratios = [(r["label"], r["reduced_s"] / r["full_s"]) for r in rows if r["full_s"] > 0]
    faster = sum(x <= 1.0 - REDUCED_GAIN for _, x in ratios)
    head = (
        "Thesis (Table 4.2 against 4.1): removing 15 % of the samples reduces the "
        "interpolation time by 18-31 %, on every row (thesis ratios 0.69-0.82). Criterion "
        f"(ours: half the thesis's smallest gain): every scene's reduced set takes at most "
        f"{100 * (1 - REDUCED_GAIN):.0f} % of the time of its full set. Measured ratios: "
        + ", ".join(f"{label} {x:.2f}" for label, x in ratios)
        + ": "
    )
    if ratios and faster == len(ratios):
        return head + "**reproduced**."
    return head + f"**differs** ({faster} of {len(ratios)} scenes)."


def _ordering_verdict(rows: list[dict]) -> str:
    """Table 4.1: do the scenes' full-set times come in the thesis's order?

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> rows = [{"key": s.key, "label": s.label, "full_s": s.thesis_full_s}
    ...         for s in pf.INTERPOLATION_SCENES]
    >>> _ordering_verdict(rows).split("**")[-2]
    'reproduced'
    """
    by_key = {r["key"]: r for r in rows}
    scenes = [sc for sc in INTERPOLATION_SCENES if sc.key in by_key]
    want = [sc.label for sc in sorted(scenes, key=lambda sc: sc.thesis_full_s)]
    got = [sc.label for sc in sorted(scenes, key=lambda sc: by_key[sc.key]["full_s"])]
    verdict = "reproduced" if want == got and want else "differs"
    return (
        "Thesis (Table 4.1): the scenes' times ordered " + " < ".join(want) + ". Measured: "
        + " < ".join(got) + f": **{verdict}** (the same order is the criterion)."
    )


def _shape_verdict(rows: list[dict]) -> str:
    """Fig. 4.2's 'rough and sharp edges' with the reduced sets, measured by curvature."""
    if not rows or "max_curvature_full" not in rows[0]:
        return ""
    lines = [
        "Thesis (Fig. 4.2): with 15 % of the samples removed all perimeters show rough and "
        "sharp edges, most on the non-circular ones. Measured (largest |curvature| of the "
        "scene's curves, full -> reduced, and the largest distance between the two curves):",
        "",
        "| Scene | max curvature, all samples (1/m) | max curvature, reduced (1/m) | "
        "max distance between the curves (m) |",
        "|---|---|---|---|",
    ]
    worse = 0
    for r in rows:
        kf, kr = r["max_curvature_full"], r["max_curvature_reduced"]
        worse += kr > 1.2 * kf
        lines.append(f"| {r['label']} | {kf:.2f} | {kr:.2f} | {r['max_deviation']:.3f} |")
    n = len(rows)
    verdict = "**reproduced**" if worse == n else f"**differs** ({worse} of {n} scenes get sharper)"
    lines += [
        "",
        f"Verdict: {verdict}. Here the samples are dense and equally spaced in arc length on "
        "smooth shapes, and the curve is parametrised by chord length: removing 15 % of them "
        "at random leaves the degree-20 curve within a few centimetres of the full one. The "
        "thesis does not say how its samples were spaced or parametrised; a degree-20 curve "
        "through strongly uneven samples oscillates and can loop (erratum PER-DEG20).",
    ]
    return "\n".join(lines)


def _robot_table(summary: dict) -> str:
    lines = [
        "| robot | time to converge (s) | RMS tracking error (m) | max abs v (m/s) | "
        "max abs w (rad/s) | final perimeter |",
        "|---|---|---|---|---|---|",
    ]
    for r in summary.get("robots", []):
        lines.append(
            f"| {r['name']} | {_fmt(r.get('time_to_converge'), '.1f')} | "
            f"{_fmt(r.get('rms_tracking_error'), '.4f')} | {_fmt(r.get('max_abs_v'), '.3f')} | "
            f"{_fmt(r.get('max_abs_w'), '.4f')} | {r.get('final_perimeter') or '-'} |"
        )
    return "\n".join(lines)


def _fraction(counts: dict[str, int] | None) -> str:
    if not counts:
        return "-"
    n = sum(counts.values())
    tested = counts.get("reproduced", 0) + counts.get("differs", 0)
    text = f"{counts.get('reproduced', 0)} / {tested}"
    rest = []
    if counts.get("not testable"):
        rest.append(f"{counts['not testable']} not testable")
    if counts.get("missing"):
        rest.append(f"{counts['missing']} not stated")
    return text + (f" ({', '.join(rest)})" if rest else "") + f" of {n}"


def _claims_table(
    claims: Sequence[Claim], fractions: dict[str, dict[str, int]] | None = None
) -> str:
    lines = [
        "| claim | kind | thesis | measured (reference seed) | verdict (reference seed) | "
        "seeds reproducing |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        verdict = f"**{c.verdict}**" + (f": {c.note}" if c.note else "")
        frac = _fraction((fractions or {}).get(c.id)) if c.id else "-"
        cells = (c.claim, c.kind, c.thesis, c.measured, verdict, frac)
        lines.append("| " + " | ".join(s.replace("|", "\\|") for s in cells) + " |")
    return "\n".join(lines)


def _design(scenario: str) -> str:
    from .scenes import scenario_text

    try:
        text = scenario_text(scenario)
    except OSError:
        return "(scenario file not found)"
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line[1:].strip() if line.startswith("# ") or line == "#" else line[1:])
    return "\n".join(lines)


#: Chapter 4 points where the thesis is ambiguous or could not be followed literally.
CHAPTER4_NOTES: tuple[str, ...] = (
    "Sec. 4.1 says Table 4.1 covers 'all initial regions explored in experiments 1 to 6', "
    "but its last row (and Fig. 4.1g/h) is 'Experiment 5, 6 and 7'; the tables here use the "
    "four scenes of the figure.",
    "Tables 4.1/4.2 give no machine, language or what is timed; here the time is the fit of "
    "every perimeter of the scene plus the evaluation of its 1000 calculated samples, median of "
    "repeated runs. Absolute values are not comparable; only the ordering of the rows and the "
    "full/reduced comparison are.",
    "The thesis gives no arena size, shapes, motion laws, seeds or start poses for any "
    "experiment; each scenario file documents the choices made so that the reported behaviour "
    "happens (the geometry is the same across Experiments 1/3 and 5/6/7, as the tables imply).",
    "Event times are inputs, not predictions: every scenario's motion (growth rates, pinch "
    "speed, drift) was chosen so that the merges and splits happen near the times the "
    "thesis reports, which gives no motion law. The claims marked 'input' check that the "
    "design worked; the ones marked 'prediction' are what the pipeline produces from it.",
    "Split and merge thresholds: with split_delta equal to merge_distance the two pieces of a "
    "split are within the merge distance and merge back at the next step; the dynamic "
    "scenarios use split_delta = 2 merge_distance.",
)


def _events_text(summary: dict) -> str:
    evs = summary.get("events", [])
    if not evs:
        return "none"
    return "; ".join(
        f"{e['kind']} at {e['t']:.2f} s ({', '.join(e['before'])} -> {', '.join(e['after'])})"
        for e in evs
    )


#: The rules the thesis leaves open, one line each (the readings and their arguments are
#: :data:`perimctl.figures.conventions.AMBIGUITIES`).
CONVENTIONS: tuple[str, ...] = tuple(f"{a.name}: {a.chosen}" for a in AMBIGUITIES)


def _conventions_text() -> str:
    from .conventions import preregistered_markdown

    return preregistered_markdown()


def run_timings_markdown(out: str | os.PathLike, walls: dict[str, float], *, jobs: int) -> str:
    """``TIMINGS.md``: what changes from run to run, beside the byte-stable report.

    The wall time of every job and Tables 4.1-4.2 with their measured times, the thesis's,
    and the verdicts of the row ordering (Table 4.1) and the reduced sets' gain (Table
    4.2), judged on the ratios of the same run.
    """
    out = Path(out)
    lines = [
        "# Timings of the last `python -m perimctl.figures` run (Tables 4.1-4.2)",
        "",
        f"Worker processes: {jobs}. These numbers depend on the machine and its load; "
        "`REPORT.md` does not contain them.",
        "",
        "| job | time (s) |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.1f} |" for k, v in walls.items()]
    interp = _read_json(out / "runs" / "interpolation.json")
    if interp:
        lines += [
            "",
            "## Tables 4.1 and 4.2 (Sec. 4.1)",
            "",
            "The fit of every perimeter of a scene plus the evaluation of its 1000 calculated "
            "samples, degree 20; the thesis gives no machine or language, so only the order "
            "of the rows and the full/reduced ratio are compared, each from this run's own "
            "measurements.",
            "",
            interpolation_markdown(interp),
            "",
            _ordering_verdict(interp["rows"]),
            "",
            _reduced_verdict(interp["rows"]),
            "",
            "Only the fit depends on the number of knot samples; evaluating the 1000 "
            "calculated samples costs the same for any number, and the absolute times "
            "(milliseconds) are two orders of magnitude below the thesis's, so a gain of a "
            "few per cent is within timing noise.",
        ]
    return "\n".join(lines) + "\n"


def _kind(key: str, c: Claim) -> tuple[str, str, str]:
    from ..errors import InputError
    from .claim_kinds import kind_of

    try:
        return kind_of(key, c.id)
    except InputError:
        return c.kind, "", c.group


def _inputs_vs_predictions(rows: list[tuple[str, Claim]]) -> str:
    lines = [
        "| experiment | claim | kind | why this kind | group | verdict (reference seed) |",
        "|---|---|---|---|---|---|",
    ]
    for key, c in rows:
        kind, why, group = _kind(key, c)
        cells = (key, c.claim, kind, why, group or "-", c.verdict)
        lines.append("| " + " | ".join(x.replace("|", "/") for x in cells) + " |")
    return "\n".join(lines)


def _tally_text(rows: list[tuple[str, Claim]]) -> str:
    """The total tally of the reference seed, by kind, with groups counted once."""
    from .claim_kinds import GROUPS, KINDS, independent_tally

    def cnt(cs: list[Claim]) -> str:
        rep = sum(c.verdict == "reproduced" for c in cs)
        dif = sum(c.verdict == "differs" for c in cs)
        nt = len(cs) - rep - dif
        return f"{rep} reproduced, {dif} differ, {nt} not testable"

    by_kind = {k: [c for key, c in rows if _kind(key, c)[0] == k] for k in KINDS}
    ind = independent_tally(rows)
    p = ind["prediction"]
    n_groups = len({_kind(key, c)[2] for key, c in rows if _kind(key, c)[2]})
    parts = [
        f"**Total (reference seed): {len(rows)} claims: {cnt([c for _, c in rows])}.** By kind: "
        + "; ".join(f"*{k}* {len(by_kind[k])} ({cnt(by_kind[k])})" for k in KINDS)
        + ".",
        "",
        f"**Independent predictions** (the claims that test the method; the {n_groups} groups "
        "of claims that hinge on one event counted once, as reproduced only if all of their "
        f"claims are): {p['reproduced'] + p['differs'] + p['not testable']}: "
        f"{p['reproduced']} reproduced, {p['differs']} differ, {p['not testable']} not testable.",
        "",
        "Groups: " + "; ".join(f"`{g}`: {why}" for g, why in GROUPS.items()) + ".",
    ]
    return "\n".join(parts)


#: Fig. 4.24's statements (Sec. 4.7) and the claims that check them.
FIG424: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("(b), (c)", "static scenes: the number of robots covering only increases until all "
     "track, and stays", ("exp5:monotone", "exp6:monotone")),
    ("(d)", "all areas covered at about 20 s", ("exp7:covered-20",)),
    ("(d)", "a merge at about 80 s; the robots covering stay the same", ("exp7:merge",
     "exp7:merge-tracking")),
    ("(d)", "a split at about 90 s; robots tracking drop (Blue reassigned)", ("exp7:split",
     "exp7:blue-reassigned", "exp7:three-tracking")),
    ("(d)", "Blue reaches its goal at about 120 s; all covered to the end", ("exp7:blue-arrival",
     "exp7:full-to-end")),
)  # fmt: skip


def _variants_text(scenario: str) -> str:
    from ..sim import load_scenario
    from .seeds import variant_description

    try:
        return variant_description(load_scenario(scenario))
    except Exception:  # a broken file: its experiment reports the error
        return "(the scenario could not be loaded)"


def _fit_claims(interp: dict) -> list[Claim]:
    """The Sec. 4.1 claims judged from the interpolation records (Figs. 4.1 and 1.3)."""
    from .fit_claims import degree_claim, smooth_fit_claim

    return [
        c
        for c in (
            smooth_fit_claim(interp["fits"]) if interp.get("fits") else None,
            degree_claim(interp["degrees"]) if interp.get("degrees") else None,
        )
        if c is not None
    ]


def build_report(out: str | os.PathLike) -> str:
    """The Markdown text of ``REPORT.md`` from the artifacts under ``out``.

    The text depends only on the artifacts, never on how long they took, so two runs of
    the same code write the same bytes.

    Parameters
    ----------
    out : path
        The report directory (``report/``).

    Returns
    -------
    str
    """
    from ..errata import to_markdown
    from .conventions import conventions_markdown
    from .seeds import seed_fractions
    from .windows import judge_study, windows_markdown

    out = Path(out)
    text = [
        "# Reproduction of thesis Chapter 4 with perimctl",
        "",
        "Generated by `make figures` (`python -m perimctl.figures`): every number and figure "
        "below comes from the built-in scenarios `perimctl/sim/scenarios/exp*.toml` (four "
        "robots red, green, blue, black; |v| <= 0.5 m/s, |w| <= pi/8 rad/s; B-splines of "
        "degree 20 with 1000 calculated samples). Each experiment is run with its file's seed "
        "and start poses (the *reference seed*: its figures and measurements) and with "
        "variants whose start poses are moved by up to 0.2 m and 0.1 rad and whose "
        "perimeters' random motion has another seed, or, where the motion has no "
        "randomness, whose growth and motion speeds change by up to 10 % (each experiment "
        "says what its variants vary; `perimctl.figures.seeds`); every run is repeated "
        "without the potential field (its repulsion and Algorithm 6's slowing off, the "
        "safety layer on), the counterfactual of the collision and push claims, which "
        "isolates the field's effect. Verdicts: **reproduced**, "
        "**differs**, **not testable** (with the reason). A claim's *kind* says whether the "
        "scenario's motion was tuned to produce it (*input*, e.g. event times), whether it "
        "follows from the start poses or a scene laid out for it (*designed*), or whether the "
        "pipeline predicts it (*prediction*); only predictions test the method. Do not edit "
        "by hand.",
    ]
    text += [
        "",
        "## Conventions: the readings of the thesis's open rules, chosen before any run",
        "",
        _conventions_text(),
    ]
    text += [
        "",
        "## Overview",
        "",
        "| experiment | section | input reproduced | designed reproduced | prediction "
        "reproduced | not testable | seeds |",
        "|---|---|---|---|---|---|---|",
    ]
    sections = []
    io_rows: list[tuple[str, Claim]] = []
    by_id: dict[str, tuple[Claim, dict[str, int] | None]] = {}
    studies: dict[str, list[dict[str, Any]]] = {}
    conv_pre: dict[str, Any] = {}
    conv_alt: dict[str, Any] = {}
    for spec in EXPERIMENTS:
        run = out / "runs" / spec.key
        summary = _read_json(run / "summary.json")
        cl = _read_json(run / "claims.json")
        claims = claims_from_dicts(cl) if isinstance(cl, list) else ()
        seeds = _read_json(run / "seeds.json")
        fr = seed_fractions(seeds) if isinstance(seeds, list) and seeds else None
        if fr and any("windows" in s for s in seeds):
            studies[spec.key] = seeds
        conv = _read_json(run / "conventions.json")
        if fr and isinstance(conv, dict) and cl:
            conv_pre[spec.key] = (cl, fr)
            conv_alt[spec.key] = conv
        n_nt = sum(c.verdict == "not testable" for c in claims)
        per_kind = []
        for kind in ("input", "designed", "prediction"):
            cs = [c for c in claims if _kind(spec.key, c)[0] == kind]
            tested = [c for c in cs if c.verdict != "not testable"]
            ok = sum(c.verdict == "reproduced" for c in tested)
            per_kind.append(f"{ok} / {len(tested)}")
        text.append(
            f"| [{spec.key}: {spec.title}](#{spec.key}) | {spec.section} | "
            f"{' | '.join(per_kind)} | {n_nt} | {len(seeds) if fr else '-'} |"
        )
        for c in claims:
            io_rows.append((spec.key, c))
            if c.id:
                by_id[f"{spec.key}:{c.id}"] = (c, (fr or {}).get(c.id))
        sec = [
            f'<a id="{spec.key}"></a>',
            "",
            f"## {spec.key.replace('exp', 'Experiment ')}: {spec.title} (Sec. {spec.section})",
            "",
            f"**Thesis:** {THESIS_REPORTS.get(spec.key, '')}",
            "",
            f"Scenario: `perimctl/sim/scenarios/{spec.scenario}.toml`.",
            "",
            "<details><summary>Design of the scenario (its comment block)</summary>",
            "",
            "```text",
            _design(spec.scenario),
            "```",
            "",
            "</details>",
        ]
        if summary is None:
            if claims:
                sec += ["", _claims_table(claims, fr)]
            else:
                sec += ["", "*Not run yet: `make figures` (or `--only " + spec.key + "`).*"]
            sections.append("\n".join(sec))
            continue
        sec += [
            "",
            f"Reference run: seed {summary['seed']}, {summary['duration']:.0f} s simulated at "
            f"dt = {summary['dt']} s; events: {_events_text(summary)}; minimum inter-robot "
            f"distance {_fmt(summary.get('min_interrobot_distance'), '.3f')} m "
            f"(robot radius {summary['robot_radius']} m). The seed variants vary "
            f"{_variants_text(spec.scenario)}.",
            "",
            _claims_table(claims, fr),
            "",
            _robot_table(summary),
            "",
        ]
        n = spec.first_figure
        caps = ("trajectories", "control actions", "tracking errors")
        for i, (name, cap) in enumerate(zip(experiment_figure_names(spec.key), caps, strict=True)):
            sec.append(_fig(out, name, f"Fig. 4.{n + i}: {spec.key} {cap}"))
        sections.append("\n".join(sec))

    tally_at = len(text)
    kinds_at = tally_at
    # interpolation
    text += ["", "## Sec. 4.1: B-spline interpolation (Figs. 1.3b, 4.1, 4.2; Tables 4.1, 4.2)", ""]
    interp = _read_json(out / "runs" / "interpolation.json")
    if interp:
        text += [
            "Table 4.1 (all samples) and Table 4.2 (15 % removed): the fit of every perimeter "
            "of a scene plus the evaluation of its 1000 calculated samples, degree 20. The "
            "times depend on the machine and its load, so they and their two verdicts (Table "
            "4.1's row order, Table 4.2's gain, each judged on the ratios of the same run) are "
            "on the page [TIMINGS.md](TIMINGS.md), which every run rewrites; this report "
            "stays the same from run to run.",
            "",
            _shape_verdict(interp["rows"]),
            "",
        ]
        fits = _fit_claims(interp)
        sec41: dict[str, Any] = {}
        if fits:
            text += ["The curves themselves (Figs. 4.1 and 1.3):", "", _claims_table(fits), ""]
            io_rows += [("sec4.1", c) for c in fits]
            sec41 = judge_study("sec4.1", lambda: _fit_claims(interp), [c.as_dict() for c in fits])
        red = _read_json(out / "runs" / "reduced_tracking.json")
        if isinstance(red, dict):
            for name, col in red.get("windows", {}).items():
                for lab, got in col.items():
                    sec41.setdefault(name, {}).setdefault(lab, {}).update(got)
            c = claims_from_dicts([red])[0]
            io_rows.append(("sec4.1", c))
            text += [
                "Tracking on the reduced sample sets (Experiments 2 and 5 re-run with 15 % of "
                "every perimeter's initial samples removed, reference seed):",
                "",
                _claims_table([c]),
                "",
            ]
        if sec41:
            studies["sec4.1"] = [{"index": 0, "windows": sec41}]
    else:
        text.append("*Not measured yet.*\n")
    text.append(_fig(out, "fig1-03b-degrees.png", "Fig. 1.3: one perimeter at several degrees"))
    text.append(_fig(out, "fig4-01-interpolation.png", "Fig. 4.1: samples and interpolation"))
    text.append(
        _fig(out, "fig4-02-interpolation-reduced.png", "Fig. 4.2: 15 % of the samples removed")
    )
    kinds = [
        "",
        "## Inputs, designed outcomes and predictions",
        "",
        "Which claims the scenarios were tuned to produce (*input*: their motion and geometry "
        "set the thesis's event times and shapes), which follow from the start poses or a "
        "scene laid out for them (*designed*: the pipeline only has to not break them) and "
        "which the pipeline produces (*prediction*: allocation after events, swaps, tracking, "
        "arrival times), each argued from the scenario file "
        "(`perimctl.figures.claim_kinds`); claims that hinge on one event share a group.",
        "",
        _inputs_vs_predictions(io_rows),
    ]
    if conv_pre:
        kinds += [
            "",
            "## How the verdicts depend on the readings (convention sensitivity)",
            "",
            conventions_markdown(conv_pre, conv_alt),
        ]
    if studies:
        kinds += ["", windows_markdown(studies)]
    text[kinds_at:kinds_at] = kinds
    text[tally_at:tally_at] = ["", _tally_text(io_rows)]
    text += ["", *sections]
    text += [
        "",
        "## Sec. 4.7: coverage over time (Fig. 4.24)",
        "",
        "What the thesis reads from Fig. 4.24 and the claims that check it (verdicts of the "
        "reference seed, seeds reproducing):",
        "",
        "| panel | thesis | claims |",
        "|---|---|---|",
    ]
    for panel, thesis, ids in FIG424:
        cells = []
        for cid in ids:
            got = by_id.get(cid)
            if got is None:
                cells.append(f"{cid}: not run")
            else:
                cells.append(f"{cid}: {got[0].verdict} ({_fraction(got[1])})")
        text.append(f"| {panel} | {thesis} | {'; '.join(cells)} |")
    text += [
        "",
        _fig(out, "fig4-24-coverage.png", "Fig. 4.24: perimeters and robots tracking"),
        "",
        "## Notes on Chapter 4",
        "",
        "\n".join(f"- {n}" for n in CHAPTER4_NOTES),
    ]
    text += [
        "",
        "## Errata",
        "",
        "Where the thesis (the specification) is wrong or ambiguous, as recorded by each "
        "part of the pipeline (`perimctl.errata.to_markdown(kind=\"thesis\")`):",
        "",
        to_markdown(kind="thesis"),
        "",
        "### Design additions (not errors of the thesis)",
        "",
        "What the implementation adds to the method or the simulation, which the thesis "
        "does not describe (`perimctl.errata.to_markdown(kind=\"design\")`):",
        "",
        to_markdown(kind="design"),
        "",
    ]
    return "\n".join(text)
