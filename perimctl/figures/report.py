"""``report/REPORT.md``: the thesis beside what the runs measured, with verdicts.

The report is assembled from what the driver wrote to disk, so a partial run
(``--only exp3``) regenerates the report with the latest results of every
experiment that has them:

* ``runs/<key>/summary.json`` -- the run summary (:meth:`perimctl.SimulationResult.summary`);
* ``runs/<key>/claims.json`` -- the :class:`~perimctl.figures.Claim` list;
* ``runs/interpolation.json`` -- the timings of Tables 4.1 and 4.2;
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
from .names import (
    EXPERIMENTS,
    INTERPOLATION_SCENES,
    experiment_figure_names,
)

__all__ = ["CHAPTER4_NOTES", "build_report", "interpolation_markdown"]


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


def _reduced_verdict(rows: list[dict]) -> str:
    """Is the thesis's 'fewer samples interpolate faster' (Sec. 4.1) seen in the timings?"""
    full = sum(r["full_s"] for r in rows)
    red = sum(r["reduced_s"] for r in rows)
    ratio = red / full if full > 0 else float("nan")
    head = (
        "Thesis (Sec. 4.1): removing 15 % of the samples reduces the interpolation time. Here the "
        f"reduced sets take {100 * ratio:.0f} % of the time of the full sets (sum over the "
        "scenes): "
    )
    why = (
        "only the fit depends on the number of knot samples; evaluating the 1000 calculated "
        "samples costs the same for any number, and the absolute times (milliseconds) are far "
        "below the thesis's, so timing noise on a shared machine is of the same order."
    )
    if ratio < 1.0:
        return head + "**reproduced**, but the gain is small: " + why
    return head + "**differs**: " + why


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


def _claims_table(claims: Sequence[Claim]) -> str:
    lines = ["| claim | thesis | measured | verdict |", "|---|---|---|---|"]
    for c in claims:
        verdict = f"**{c.verdict}**" + (f": {c.note}" if c.note else "")
        cells = (c.claim, c.thesis, c.measured, verdict)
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
    "Experiment 3: the four individual swaps reported cannot all come from the swap rule "
    "(erratum ALC-4.3-EXP3); the end state, two robots per piece, is what is reproduced.",
    "Experiment 4: with the printed Eq. 3.7 (C_e grows with N) the initial allocation puts "
    "three robots on one circle; the scenario uses the per-robot share (erratum ALC-3.7-N) so "
    "that 'each follows its respective perimeter' as reported.",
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


def build_report(out: str | os.PathLike, *, total_time_s: float | None = None) -> str:
    """The Markdown text of ``REPORT.md`` from the artifacts under ``out``.

    Parameters
    ----------
    out : path
        The report directory (``report/``).
    total_time_s : float, optional
        Wall time of the ``make figures`` run, shown in the header.

    Returns
    -------
    str
    """
    from ..errata import to_markdown

    out = Path(out)
    text = [
        "# Reproduction of thesis Chapter 4 with perimctl",
        "",
        "Generated by `make figures` (`python -m perimctl.figures`): every number and figure "
        "below comes from the built-in scenarios `perimctl/sim/scenarios/exp*.toml` run with "
        "their fixed seeds (four robots red, green, blue, black; |v| <= 0.5 m/s, "
        "|w| <= pi/8 rad/s; B-splines of degree 20 with 1000 calculated samples). Do not edit "
        "by hand.",
    ]
    if total_time_s is not None:
        text.append(f"\nLast full run: {total_time_s:.0f} s wall time.")

    # overview
    text += [
        "",
        "## Overview",
        "",
        "| experiment | section | claims reproduced | wall time (s) |",
        "|---|---|---|---|",
    ]
    sections = []
    for spec in EXPERIMENTS:
        run = out / "runs" / spec.key
        summary = _read_json(run / "summary.json")
        cl = _read_json(run / "claims.json")
        claims = claims_from_dicts(cl) if isinstance(cl, list) else ()
        n_ok = sum(c.verdict == "reproduced" for c in claims)
        wt = summary.get("wall_time_s") if summary else None
        text.append(
            f"| [{spec.key}: {spec.title}](#{spec.key}) | {spec.section} | "
            f"{n_ok} / {len(claims)} | {_fmt(wt, '.1f')} |"
        )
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
                sec += ["", _claims_table(claims)]
            else:
                sec += ["", "*Not run yet: `make figures` (or `--only " + spec.key + "`).*"]
            sections.append("\n".join(sec))
            continue
        sec += [
            "",
            f"Run: seed {summary['seed']}, {summary['duration']:.0f} s simulated at dt = "
            f"{summary['dt']} s in {summary['wall_time_s']:.1f} s wall time; events: "
            f"{_events_text(summary)}; minimum inter-robot distance "
            f"{_fmt(summary.get('min_interrobot_distance'), '.3f')} m "
            f"(robot radius {summary['robot_radius']} m).",
            "",
            _claims_table(claims),
            "",
            _robot_table(summary),
            "",
        ]
        n = spec.first_figure
        caps = ("trajectories", "control actions", "tracking errors")
        for i, (name, cap) in enumerate(zip(experiment_figure_names(spec.key), caps, strict=True)):
            sec.append(_fig(out, name, f"Fig. 4.{n + i}: {spec.key} {cap}"))
        sections.append("\n".join(sec))

    # interpolation
    text += ["", "## Sec. 4.1: B-spline interpolation (Figs. 1.3b, 4.1, 4.2; Tables 4.1, 4.2)", ""]
    interp = _read_json(out / "runs" / "interpolation.json")
    if interp:
        text += [
            interpolation_markdown(interp),
            "",
            _reduced_verdict(interp["rows"]),
            "",
            _shape_verdict(interp["rows"]),
            "",
        ]
    else:
        text.append("*Not measured yet.*\n")
    text.append(_fig(out, "fig1-03b-degrees.png", "Fig. 1.3: one perimeter at several degrees"))
    text.append(_fig(out, "fig4-01-interpolation.png", "Fig. 4.1: samples and interpolation"))
    text.append(
        _fig(out, "fig4-02-interpolation-reduced.png", "Fig. 4.2: 15 % of the samples removed")
    )
    text += ["", *sections]
    text += [
        "",
        "## Sec. 4.7: coverage over time (Fig. 4.24)",
        "",
        _fig(out, "fig4-24-coverage.png", "Fig. 4.24: perimeters and robots tracking"),
    ]
    text += [
        "",
        "## Errata",
        "",
        "Where the thesis (the specification) is wrong or ambiguous, as recorded by each "
        "part of the pipeline (`perimctl.errata.to_markdown()`):",
        "",
        to_markdown(),
        "",
    ]
    return "\n".join(text)
