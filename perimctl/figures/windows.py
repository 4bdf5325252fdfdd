"""Every threshold and window a claim verdict uses, where it comes from, and how the
verdicts move when it changes.

The thesis (“Multiple Dynamic Perimeter Surveillance with Mobile Robots”, M.Sc.
dissertation, UFMG) states its results in words ("tend to zero", "always within range",
"at approximately second 120.0"); a check needs numbers. :data:`WINDOWS` names each of
them once, with its value, its unit, its **source** (``"thesis"``: the number is the
text's, e.g. an event time; ``"our choice"``: the text gives none) and the claims whose
verdict it decides. The checks read them with :func:`window`, never as literals.

:func:`window_study` re-judges one run's claims with each window set to each value of
its studied range (:attr:`Window.values`), the others at their defaults; the report's
window-sensitivity table counts those verdicts over the reference seed and the seed
variants (:func:`window_rows`). The study re-reads the same run: no simulation is
repeated.

Examples
--------
>>> import perimctl.figures.windows as fw
>>> fw.window("settle")
5.0
>>> with fw.windows_set(settle=0.0):
...     fw.window("settle")
0.0
>>> fw.window("settle")
5.0
>>> fw.window_by_name("arrival_half").source.split(":")[0]
'our choice'
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from ..errors import InputError

if TYPE_CHECKING:
    from ..sim.result import SimulationResult
    from .claims_base import Claim, Evidence

__all__ = [
    "WINDOWS",
    "Window",
    "judge_study",
    "memo",
    "window",
    "window_by_name",
    "window_rows",
    "window_study",
    "windows_markdown",
    "windows_set",
]

_T = TypeVar("_T")


@dataclass(frozen=True)
class Window:
    """One threshold or window of the claim checks.

    Attributes
    ----------
    name : str
        Key (:func:`window`, :func:`windows_set`).
    what : str
        What it bounds, in the report's words.
    value : float
        The value the verdicts use (SI units: s, m, or a fraction).
    unit : str
        Unit shown in the report (after multiplying by ``scale``).
    source : str
        ``"thesis: ..."`` (the number is the text's) or ``"our choice: ..."`` (the text
        gives none), with the reason.
    claims : tuple of str
        The claims it decides, ``"exp3:split"`` or ``"*:limits"`` (every experiment).
    values : tuple of float
        The range the sensitivity table studies (the default among them).
    scale : float
        Display factor (100: m -> cm, fraction -> %).
    labels : tuple of str
        Display names of ``values`` when they are not numbers (``()``: the numbers).
    """

    name: str
    what: str
    value: float
    unit: str
    source: str
    claims: tuple[str, ...]
    values: tuple[float, ...]
    scale: float = 1.0
    labels: tuple[str, ...] = ()

    def label(self, v: float) -> str:
        """How value ``v`` is shown (its label, or the number in the display unit)."""
        if self.labels:
            return self.labels[self.values.index(v)]
        return f"{v * self.scale:g}"

    def applies(self, key: str) -> list[str]:
        """The ids of the claims of experiment ``key`` this window decides."""
        return [c.split(":", 1)[1] for c in self.claims if c.split(":", 1)[0] in (key, "*")]


_OURS = "our choice: "
_TH = "thesis: "

#: Every threshold and window a verdict uses.
# fmt: off
WINDOWS: tuple[Window, ...] = (
    Window("settle", "time a robot must have tracked without a break before its steps "
           "count as settled tracking", 5.0, "s",
           _OURS + "the thesis's limits and errors are read off whole runs; the first "
           "seconds after an entry are the approach transient",
           ("*:limits", "exp2:w-oscillations", "exp5:on-boundary", "sec4.1:reduced-tracking"),
           (0.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0)),
    Window("limit_tol", "share of settled tracking steps in which the demand may exceed "
           "an actuator limit (and a robot may be off the boundary)", 0.01, "%",
           _OURS + "'always within range' read as at most 1 % of the steps",
           ("*:limits", "exp2:w-oscillations", "exp5:on-boundary"),
           (0.0, 0.005, 0.01, 0.02, 0.05), scale=100.0),
    Window("tracking_tol", "largest per-robot RMS position error over the final window "
           "for errors that 'tend to zero'", 0.05, "cm",
           _OURS + "a quarter of the robot's radius (0.2 m)",
           ("*:errors",), (0.02, 0.03, 0.05, 0.08, 0.10), scale=100.0),
    Window("w_sign_changes", "sign changes of the demanded w's feedback part per 10 s of "
           "tracking, every robot, for 'oscillations of w'", 1.0, "per 10 s",
           _OURS + "the thesis shows oscillating plots, no rate", ("exp2:w-oscillations",),
           (0.5, 1.0, 2.0, 5.0)),
    Window("rms_window", "the final window of the RMS error", 10.0, "s",
           _OURS + "the last tenth or more of every run", ("*:errors",), (5.0, 10.0, 20.0)),
    Window("boundary_ratio", "'much slower' of Eq. 3.2: fastest sample at most this "
           "times v_max", 0.2, "v_max",
           _OURS + "Eq. 3.2 gives no factor", ("*:eq3.2",), (0.1, 0.15, 0.2, 0.3, 0.5)),
    Window("exp3_split_half", "half-width of the window around the split at 26 s "
           "(Experiment 3)", 5.0, "s",
           _OURS + "the centre is the thesis's 'approximately to second 26'",
           ("exp3:split",), (1.0, 2.0, 5.0, 10.0)),
    Window("ellipse_ratio", "ratio of principal spreads for 'an ellipsis-like form'",
           1.3, "", _OURS + "a circle has 1", ("exp3:ellipse",), (1.1, 1.3, 1.5, 1.7)),
    Window("exit_dist", "largest distance from Black's entry point to the right piece's "
           "exit point for 'the closest sample ... is the exit point'", 1.5, "m",
           _OURS + "about the robots' interaction distance", ("exp3:black-nearest",),
           (0.5, 1.5, 3.0, 6.0)),
    Window("lost_window", "time after the split within which Black must be seen without "
           "a perimeter", 2.0, "s", _OURS + "the thesis says 'as the split occurs'",
           ("exp3:black-lost",), (0.5, 2.0, 5.0, 10.0)),
    Window("waist_band", "half-width of the band around the waist in which a robot "
           "'enters the region' (Experiment 4)", 1.5, "m", _OURS + "about the waist's "
           "width", ("exp4:enter-waist",), (0.75, 1.5, 3.0)),
    Window("waist_depth", "depth inside the merged region that counts as entering it",
           0.1, "cm", _OURS + "half the robot's radius", ("exp4:enter-waist",),
           (0.05, 0.1, 0.2), scale=100.0),
    Window("route_tol", "mean spread of the robots' offsets from the merged curve for "
           "'the same route'", 0.2, "cm", _OURS + "the robot's radius",
           ("exp4:same-route",), (0.1, 0.2, 0.3), scale=100.0),
    Window("route_settle", "time after the merge before the routes are compared", 10.0,
           "s", _OURS + "the robots re-settle on the merged curve", ("exp4:same-route",),
           (5.0, 10.0, 20.0)),
    Window("push_gain", "how much deeper Red must go with avoidance than without for "
           "'pushed into the region'", 0.1, "cm", _OURS + "half the robot's radius",
           ("exp4:push",), (0.05, 0.1, 0.2), scale=100.0),
    Window("push_window", "time after the merge in which the push is looked for", 30.0,
           "s", _OURS + "the thesis's push happens shortly after the merge",
           ("exp4:push",), (15.0, 30.0, 60.0)),
    Window("off_boundary", "distance from its perimeter's boundary beyond which a "
           "tracking robot is off it", 0.1, "cm", _OURS + "half the robot's radius",
           ("exp5:on-boundary",), (0.05, 0.1, 0.2), scale=100.0),
    Window("contact_tol", "distance above the safety layer's clearance (2 radii + margin) "
           "within which a pair counts as held by the safety layer, i.e. in contact but for "
           "it", 0.01, "cm", _OURS + "a centimetre: the field keeps pairs tens of "
           "centimetres farther", ("*:collision",), (0.005, 0.01, 0.02, 0.05), scale=100.0),
    Window("covered_half", "half-width of the window around 'all areas covered' at 20 s "
           "(Experiment 7)", 10.0, "s",
           _OURS + "the centre is the thesis's 'around 20.0 seconds'",
           ("exp7:covered-20",), (3.0, 5.0, 10.0, 15.0)),
    Window("exp7_event_half", "half-width of the windows around the merge at 80 s and the "
           "split at 90 s (Experiment 7)", 10.0, "s",
           _OURS + "the centres are the thesis's 'approximately second 80.0 / 90.0'",
           ("exp7:merge", "exp7:split"), (3.0, 5.0, 10.0, 15.0)),
    Window("arrival_half", "half-width of the window around Blue's arrival at 120 s",
           10.0, "s", _OURS + "the thesis's other event windows; the centre is its "
           "'approximately second 120.0'", ("exp7:blue-arrival",),
           (3.0, 5.0, 10.0, 15.0, 20.0)),
    Window("arrival_form", "time scale of Blue's arrival window", 0.0, "",
           _TH + "'at approximately second 120.0' is absolute; the relative form "
           "(30 s after the measured split, the thesis's 120 - 90) is shown beside it",
           ("exp7:blue-arrival",), (0.0, 1.0),
           labels=("absolute: t = 120 s", "relative: split + 30 s")),
    Window("merge_after", "time after the merge at which the number of robots tracking "
           "is compared with the one before", 1.0, "s",
           _OURS + "one second: the reallocation is immediate", ("exp7:merge-tracking",),
           (0.5, 1.0, 5.0)),
    Window("fit_tol", "largest sample-to-curve distance of a 'well fit' curve (and of "
           "every degree in Fig. 1.3)", 0.01, "mm", _OURS + "1 cm, a line width at the "
           "figures' scale", ("sec4.1:smooth-fit", "sec4.1:degrees"), (0.001, 0.01, 0.05),
           scale=1000.0),
    Window("wiggle_ratio", "largest curvature of a 'smooth' curve over the sample "
           "polygon's", 1.5, "", _OURS + "the spline adds no wiggle the samples lack",
           ("sec4.1:smooth-fit",), (1.1, 1.25, 1.5, 2.0)),
    Window("degree_diff", "distance at which two degrees' curves 'differ' (Fig. 1.3)",
           0.01, "cm", _OURS + "a line width at the figure's scale", ("sec4.1:degrees",),
           (0.005, 0.01, 0.05, 0.1), scale=100.0),
    Window("reduced_growth", "factor by which the RMS error must grow on 15 % fewer "
           "samples for 'a bigger tracking error'", 1.2, "x", _OURS + "20 % larger",
           ("sec4.1:reduced-tracking",), (1.05, 1.2, 1.5, 2.0)),
    Window("three_share", "share of the steps from the split to full coverage with three "
           "robots tracking", 0.9, "%", _OURS + "'four robots and three perimeters but "
           "one vehicle not actively tracking'", ("exp7:three-tracking",),
           (0.5, 0.75, 0.9, 1.0), scale=100.0),
)
# fmt: on

_BY_NAME: Mapping[str, Window] = {w.name: w for w in WINDOWS}
_CURRENT: dict[str, float] = {w.name: w.value for w in WINDOWS}
_CACHE: dict[Any, Any] | None = None


def window_by_name(name: str) -> Window:
    """The :class:`Window` called ``name`` (:class:`~perimctl.InputError` if unknown)."""
    if name not in _BY_NAME:
        raise InputError("window", f"unknown window {name!r}; known: {', '.join(_BY_NAME)}")
    return _BY_NAME[name]


def window(name: str) -> float:
    """The current value of window ``name`` (its default outside :func:`windows_set`)."""
    window_by_name(name)
    return _CURRENT[name]


@contextlib.contextmanager
def windows_set(**values: float) -> Iterator[None]:
    """Set windows for the duration of a ``with`` block (restored afterwards).

    Examples
    --------
    >>> import perimctl.figures.windows as fw
    >>> with fw.windows_set(tracking_tol=0.1):
    ...     fw.window("tracking_tol")
    0.1
    """
    for name, v in values.items():
        window_by_name(name)
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(name, f"must be a finite number, got {v!r}")
    old = dict(_CURRENT)
    _CURRENT.update({k: float(v) for k, v in values.items()})
    try:
        yield
    finally:
        _CURRENT.clear()
        _CURRENT.update(old)


def memo(key: Any, fn: Callable[[], _T]) -> _T:
    """``fn()``, computed once per :func:`window_study` for ``key`` (always, outside one).

    The checks wrap their window-independent measurements in it (e.g. where every
    position lies along a curve), so the study does not redo them for every value.
    """
    if _CACHE is None:
        return fn()
    if key not in _CACHE:
        _CACHE[key] = fn()
    return _CACHE[key]


def window_study(
    key: str, res: SimulationResult, evidence: Evidence, base: Sequence[Mapping[str, str]]
) -> dict[str, dict[str, dict[str, str]]]:
    """The verdicts of ``res``'s claims with each window at each value of its range.

    Parameters
    ----------
    key : str
        Experiment key (``"exp1"`` ... ``"exp7"``).
    res : SimulationResult
        The run.
    evidence : Evidence
        Its evidence (the run without the potential field...).
    base : sequence of mapping
        Its claims at the default windows (as dicts): the default column, not re-judged.

    Returns
    -------
    dict
        ``{window: {value label: {claim id: verdict}}}`` for every window that decides a
        claim of ``key``; a claim the run does not state is left out.

    Examples
    --------
    >>> import perimctl.figures as pf
    >>> from perimctl.figures.windows import window_study
    >>> from perimctl.sim.result import _example_result
    >>> res = _example_result()
    >>> base = [c.as_dict() for c in pf.assess_experiment("exp1", res, pf.Evidence())]
    >>> got = window_study("exp1", res, pf.Evidence(), base)
    >>> sorted(got["tracking_tol"])
    ['10', '2', '3', '5', '8']
    """
    from .claims import assess_experiment

    return judge_study(key, lambda: assess_experiment(key, res, evidence), base)


def judge_study(
    key: str, judge: Callable[[], Iterable[Claim]], base: Sequence[Mapping[str, str]]
) -> dict[str, dict[str, dict[str, str]]]:
    """:func:`window_study` for any ``judge()`` returning claims (``key``: their section).

    Examples
    --------
    >>> from perimctl.figures.claims_base import Claim
    >>> from perimctl.figures.windows import judge_study, window
    >>> judge = lambda: [Claim("c", "", "", "reproduced" if window("fit_tol") >= 0.01
    ...                  else "differs", id="degrees")]
    >>> judge_study("sec4.1", judge, [judge()[0].as_dict()])["fit_tol"]["1"]
    {'degrees': 'differs'}
    """
    global _CACHE
    at_default = {c["id"]: c["verdict"] for c in base if c.get("id")}
    out: dict[str, dict[str, dict[str, str]]] = {}
    _CACHE = {}
    try:
        for w in WINDOWS:
            ids = [i for i in w.applies(key) if i in at_default]
            if not ids:
                continue
            col: dict[str, dict[str, str]] = {}
            for v in w.values:
                if v == w.value:
                    got = at_default
                else:
                    with windows_set(**{w.name: v}):
                        got = {c.id: c.verdict for c in judge()}
                col[w.label(v)] = {i: got[i] for i in ids if i in got}
            out[w.name] = col
    finally:
        _CACHE = None
    return out


def window_rows(
    seeds: Mapping[str, Sequence[Mapping[str, Any]]],
) -> list[tuple[Window, str, str, list[tuple[str, str, int, int]]]]:
    """Rows of the window-sensitivity table from the seed studies.

    Parameters
    ----------
    seeds : mapping
        ``{experiment key: [{"index": i, "windows": window_study(...)}, ...]}`` (index 0:
        the reference seed).

    Returns
    -------
    list
        ``(window, experiment, claim id, cells)`` with one cell per value of the window's
        range: ``(value label, reference verdict, seeds reproducing, seeds judged)``.

    Examples
    --------
    >>> from perimctl.figures.windows import window_rows
    >>> v = [{"index": 0, "windows": {"rms_window": {"5": {"errors": "differs"},
    ...       "10": {"errors": "reproduced"}, "20": {"errors": "reproduced"}}}},
    ...      {"index": 1, "windows": {"rms_window": {"5": {"errors": "reproduced"},
    ...       "10": {"errors": "reproduced"}, "20": {"errors": "differs"}}}}]
    >>> w, key, cid, cells = window_rows({"exp1": v})[0]
    >>> w.name, key, cid, cells[0]
    ('rms_window', 'exp1', 'errors', ('5', 'differs', 1, 2))
    """
    rows = []
    for w in WINDOWS:
        for key, variants in seeds.items():
            ids: list[str] = []
            for var in variants:
                for col in var.get("windows", {}).get(w.name, {}).values():
                    ids += [i for i in col if i not in ids]
            for cid in ids:
                cells = []
                for v in w.values:
                    lab = w.label(v)
                    ref, n_ok, n = "-", 0, 0
                    for var in variants:
                        verdict = var.get("windows", {}).get(w.name, {}).get(lab, {}).get(cid)
                        if verdict is None:
                            continue
                        if var.get("index") == 0:
                            ref = verdict
                        if verdict != "not testable":
                            n += 1
                            n_ok += verdict == "reproduced"
                    cells.append((lab, ref, n_ok, n))
                rows.append((w, key, cid, cells))
    return rows


def _fmt_default(w: Window) -> str:
    return w.label(w.value) + (f" {w.unit}" if w.unit and not w.labels else "")


def windows_markdown(seeds: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """The report's section: the windows, their sources, and the sensitivity table."""
    short = {"reproduced": "R", "differs": "D", "not testable": "N", "-": "-"}
    lines = [
        "## Thresholds and windows, and how the verdicts depend on them",
        "",
        "Every number a verdict compares with (`perimctl.figures.windows`), where it comes "
        "from, and the claims it decides. *Thesis*: the number is the text's; *our choice*: "
        "the text gives none, so the value is ours, fixed before the runs and kept the same "
        "in every experiment. The event-time windows are centred on the thesis's own times "
        "(absolute, e.g. Blue's arrival at 'approximately second 120.0'); only their "
        "half-widths are ours.",
        "",
        "| window | bounds | value | source | claims | range studied |",
        "|---|---|---|---|---|---|",
    ]
    for w in WINDOWS:
        src, why = w.source.split(": ", 1)
        rng = ", ".join(w.label(v) for v in w.values)
        unit = f" {w.unit}" if w.unit and not w.labels else ""
        lines.append(
            f"| `{w.name}` | {w.what} | {_fmt_default(w)} | {src}: {why} | "
            f"{', '.join(f'`{c}`' for c in w.claims)} | {rng}{unit} |"
        )
    lines += [
        "",
        "Each claim's verdict with one window at each value of its range, the others at "
        "their defaults: the reference seed's verdict (R reproduced, D differs, N not "
        "testable) and how many of the seeds that could be judged reproduce it; the "
        "default value's column is marked with \\*. The runs are the same as above (only "
        "the verdicts are recomputed); Sec. 4.1's claims have no seed variants (counts of "
        "1). A row whose reference verdict changes within the range is marked **depends**.",
        "",
        "| window | experiment | claim | verdicts over the range | |",
        "|---|---|---|---|---|",
    ]
    for w, key, cid, cells in window_rows(seeds):
        parts = []
        for lab, ref, n_ok, n in cells:
            star = "\\*" if lab == w.label(w.value) else ""
            parts.append(f"{lab}{star}: {short.get(ref, ref)} {n_ok}/{n}")
        refs = {ref for _, ref, _, _ in cells if ref != "-"}
        lines.append(
            f"| `{w.name}` | {key} | {cid} | {'; '.join(parts)} | "
            f"{'**depends**' if len(refs) > 1 else ''} |"
        )
    return "\n".join(lines) + "\n"
