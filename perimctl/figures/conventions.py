"""The readings of the thesis's ambiguous rules: chosen from the text, every alternative run.

The thesis (“Multiple Dynamic Perimeter Surveillance with Mobile Robots”, M.Sc.
dissertation, UFMG) leaves several rules open to more than one reading. For each,
:data:`AMBIGUITIES` records what the text says, the reading the scenarios use and the
argument for it *from the text alone* (one rule for all: the printed formula where the
prose agrees with it; the prose where the prose and a pseudo-code listing disagree), and
the other readings. No outcome of a run enters the choice: the report states the
readings before any verdict, and :data:`ALTERNATIVES` are run beside them so that the
convention-sensitivity table shows every claim under every reading
(:func:`conventions_markdown`).

The pre-registered readings are written in every experiment's scenario file
(``[allocation]``, :data:`PREREGISTERED`); :func:`with_reading` gives the scenario under
an alternative. Readings without a scenario key (the travel direction, the split's gap
rule, how the exit-point swap counts N) are listed with the reason they are not run.

Examples
--------
>>> import perimctl as pc
>>> import perimctl.figures.conventions as fc
>>> sc = pc.load_scenario("exp4_merge")
>>> sc.allocation.team, fc.with_reading(sc, "divide").allocation.team
('printed', 'divide')
>>> [a.key for a in fc.ALTERNATIVES]
['divide', 'sequential', 'list', 'reward']
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from ..errors import InputError

if TYPE_CHECKING:
    from ..sim.scenario.schema import Scenario

__all__ = [
    "ALTERNATIVES",
    "AMBIGUITIES",
    "CONVENTION_EXPERIMENTS",
    "N_CONVENTION_SEEDS",
    "PREREGISTERED",
    "Ambiguity",
    "Reading",
    "conventions_markdown",
    "preregistered_markdown",
    "with_reading",
]

#: The allocation keys every experiment file sets: the pre-registered readings.
PREREGISTERED: Mapping[str, str] = MappingProxyType(
    {
        "method": "rank",
        "team": "printed",
        "swap_team": "printed",
        "phase_two": "frozen",
        "unvisited": "everywhere",
    }
)

#: Experiments run under every alternative reading. Experiments 1 and 2 have one
#: perimeter: every reading sends every robot to it and no swap has another side, so
#: their runs are the same under all readings (a test checks it).
CONVENTION_EXPERIMENTS: tuple[str, ...] = ("exp3", "exp4", "exp5", "exp6", "exp7")
#: Runs per experiment and alternative reading (the reference seed and the first seed
#: variants of :func:`perimctl.figures.scenario_variant`).
N_CONVENTION_SEEDS = 2


@dataclass(frozen=True)
class Reading:
    """One alternative reading: a column of the convention-sensitivity table.

    Attributes
    ----------
    key : str
        Short name (the column).
    ambiguity : str
        The :class:`Ambiguity` it reads otherwise.
    keys : mapping
        The allocation keys it sets (the others stay pre-registered).
    """

    key: str
    ambiguity: str
    keys: Mapping[str, str]


@dataclass(frozen=True)
class Ambiguity:
    """A rule the thesis leaves open, the reading chosen and why, and the others.

    Attributes
    ----------
    name : str
        Short title.
    where : str
        Where in the thesis.
    text : str
        What the text says (quoted or paraphrased).
    chosen : str
        The pre-registered reading (and its scenario keys).
    argument : str
        Why, from the text alone.
    others : str
        The other readings, and whether (and why not) they are run.
    """

    name: str
    where: str
    text: str
    chosen: str
    argument: str
    others: str


AMBIGUITIES: tuple[Ambiguity, ...] = (
    Ambiguity(
        "Eq. 3.7's N",
        "Sec. 3.2.3, Eq. 3.7, Algorithm 4 line 4",
        "'E_ct = (t_t + ct) / N', 'considering N as the number of robots already "
        "allocated for that perimeter, and being at least 1 in case no vehicle are yet "
        "assigned'; Algorithm 4 line 11 prints the same",
        "as printed: C_e = L / E_ct = N v_max L / (d + L) (`team = \"printed\"`), the same "
        "form at the exit-point swaps (`swap_team = \"printed\"`)",
        "the formula, its prose and Algorithm 4 agree; nothing in Chapter 3 says N divides "
        "rather than multiplies",
        "the robot's share of the work, E_ct = N (t_t + ct) (`team = swap_team = "
        "\"divide\"`; column *divide*). How the swap counts N on the other side (the robots "
        "there, or those plus the robot itself) has no scenario key: the simulator counts "
        "the robot itself on both sides, and the text's 'already allocated' (the robots "
        "there) is not run",
    ),
    Ambiguity(
        "Algorithm 5, phase two",
        "Sec. 3.2.4, Algorithm 5 lines 25-37",
        "'the remaining vehicles will recalculate their Coverage Efficiency metric - "
        "knowing that more than one vehicle can be allocated to a curve (thus, N >= 1) - "
        "and a new allocation round ... goes on'; Algorithm 5 never updates "
        "allocatedVehicles",
        "one recalculation with the N left by phase one, not updated while the remaining "
        "robots are assigned (`phase_two = \"frozen\"`)",
        "the prose (one recalculation, then one round) and the listing (no update) agree",
        "N updated after every robot assigned in phase two (`\"sequential\"`; column "
        "*sequential*)",
    ),
    Ambiguity(
        "Algorithm 5, phase one order",
        "Sec. 3.2.4, Algorithm 5 lines 3-24",
        "'for each perimeter, we rank decreasingly the Coverage Efficiency value obtained "
        "by each vehicle for such perimeter, and we proceed with a greedy allocation'; "
        "ties 'decided by a First Come, First Served fashion ... if two robots have the "
        "same value ... for a perimeter'; Algorithm 5 loops over the robots in list order, "
        "each taking its best perimeter not yet assigned",
        "the prose's rule: the highest C_e over all robot-perimeter pairs first "
        "(`method = \"rank\"`)",
        "where the prose and the listing disagree the prose states the method; its tie "
        "rule compares two robots' values for one perimeter, which only the ranking does",
        "Algorithm 5 as listed (`\"list\"`; column *list*)",
    ),
    Ambiguity(
        "Eq. 3.27, the unvisited length",
        "Sec. 3.3.5, Eq. 3.27",
        "'L = sum |s_i - s_i+1| - sum |v_i - v_i+1|': the perimeter size with the visited "
        "samples' length taken off",
        "Eq. 3.27 redefines the L of Eqs. 3.3-3.5, so the unvisited length enters the "
        "reward and the coverage time alike (`unvisited = \"everywhere\"`)",
        "it is printed as a new value of the symbol L of Eq. 3.4, which Eqs. 3.3 and 3.5 "
        "both use",
        "the unvisited length in the reward only (`\"reward\"`; column *reward*)",
    ),
    Ambiguity(
        "Travel direction",
        "Sec. 3.1.3.1, Sec. 3.2.3",
        "the samples 'can be ordered in a clockwise order'; Sec. 3.1.3.1 allows 'a "
        "clockwise or counter-clockwise orientation'",
        "counter-clockwise (samples stored counter-clockwise, robots going to increasing "
        "index; erratum PER-ORIENT-DIR, a design choice)",
        "the text allows either",
        "clockwise: not run (no scenario key; it needs a simulator option to traverse the "
        "samples in decreasing index)",
    ),
    Ambiguity(
        "The split's gap rule",
        "Sec. 3.1.3.4, Fig. 3.5",
        "a split starts at the first gap between consecutive samples larger than delta",
        "two gaps cut a closed ring into two arcs (erratum PER-SPLIT-ARCS, a changed rule)",
        "one cut of a closed ring leaves one open curve, not two perimeters: the printed "
        "rule cannot produce the two pieces the text describes",
        "one gap: not run (no scenario key; no split would happen, so no claim of "
        "Experiments 3 and 7 after the split could be stated)",
    ),
)

#: The alternative readings run beside the pre-registered ones (one column each).
ALTERNATIVES: tuple[Reading, ...] = (
    Reading("divide", "Eq. 3.7's N", MappingProxyType({"team": "divide", "swap_team": "divide"})),
    Reading("sequential", "Algorithm 5, phase two", MappingProxyType({"phase_two": "sequential"})),
    Reading("list", "Algorithm 5, phase one order", MappingProxyType({"method": "list"})),
    Reading("reward", "Eq. 3.27, the unvisited length", MappingProxyType({"unvisited": "reward"})),
)
_BY_KEY = {r.key: r for r in ALTERNATIVES}


def with_reading(scenario: Scenario, key: str) -> Scenario:
    """``scenario`` with the alternative reading ``key`` (:data:`ALTERNATIVES`).

    Examples
    --------
    >>> import perimctl as pc
    >>> from perimctl.figures.conventions import with_reading
    >>> with_reading(pc.load_scenario("exp5_static_top"), "list").allocation.method
    'list'
    """
    if key not in _BY_KEY:
        raise InputError("reading", f"unknown reading {key!r}; known: {', '.join(_BY_KEY)}")
    keys: dict[str, Any] = dict(_BY_KEY[key].keys)
    alloc = dataclasses.replace(scenario.allocation, **keys)
    out = dataclasses.replace(scenario, allocation=alloc)
    if "initial_perimeters" in scenario.__dict__:  # same perimeters: keep the fitted ones
        out.__dict__["initial_perimeters"] = scenario.__dict__["initial_perimeters"]
    return out


def preregistered_markdown() -> str:
    """The report's conventions section: each ambiguity and the reading chosen, no outcome."""
    lines = [
        "Each rule the thesis leaves open, what the text says, the reading every scenario "
        "uses and why, from the text alone: the printed formula where its prose agrees, "
        "the prose where prose and a pseudo-code listing disagree. No run's outcome enters "
        "the choice; the outcomes of every reading are in the convention-sensitivity "
        "table below (`perimctl.figures.conventions`). The seven experiment files state "
        "these readings in their `[allocation]` table (`"
        + ", ".join(f'{k} = "{v}"' for k, v in PREREGISTERED.items())
        + "`), the same in all seven; the experiments differ only in their scene, motion, "
        "start poses and seed.",
        "",
    ]
    for a in AMBIGUITIES:
        lines.append(
            f"- **{a.name}** ({a.where}). The text: {a.text}. **Reading used:** {a.chosen}. "
            f"Why: {a.argument}. Other readings: {a.others}."
        )
    lines += [
        "- **Visiting sequences.** The allocation computes each robot's visiting order of "
        "all perimeters (Sec. 3.2.2); the simulator does not execute it: a robot tracks its "
        "one assigned perimeter and changes only at reallocations and exit-point swaps. The "
        "order is used to classify a reallocation's outcome ('reorder the visiting "
        "sequence', Sec. 3.2.4).",
    ]
    return "\n".join(lines) + "\n"


_SHORT = MappingProxyType({"reproduced": "R", "differs": "D", "not testable": "N"})


def _cell(ref: str | None, counts: Mapping[str, int] | None) -> str:
    if ref is None:
        return "-"
    n = 0 if counts is None else counts.get("reproduced", 0) + counts.get("differs", 0)
    ok = 0 if counts is None else counts.get("reproduced", 0)
    return f"{_SHORT.get(ref, ref)} {ok}/{n}"


def conventions_markdown(
    pre: Mapping[str, tuple[Sequence[Mapping[str, Any]], Mapping[str, Mapping[str, int]]]],
    alt: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]],
) -> str:
    """The convention-sensitivity table.

    Parameters
    ----------
    pre : mapping
        ``{experiment: (reference claims, seed fractions)}`` under the pre-registered
        readings (:func:`perimctl.figures.seed_fractions` over all seeds).
    alt : mapping
        ``{experiment: {reading: [{"index": i, "claims": [...]}, ...]}}``: the runs under
        each alternative reading.

    Examples
    --------
    >>> from perimctl.figures.conventions import conventions_markdown
    >>> pre = {"exp4": ([{"id": "own-circle", "claim": "2 + 2", "verdict": "reproduced"}],
    ...                 {"own-circle": {"reproduced": 20, "differs": 0}})}
    >>> alt = {"exp4": {"sequential": [{"index": 0, "claims": [
    ...     {"id": "own-circle", "verdict": "differs"}]}]}}
    >>> row = conventions_markdown(pre, alt).splitlines()[-1]
    >>> row.startswith("| exp4 | own-circle | 2 + 2 | R 20/20 |"), row.endswith("**depends** |")
    (True, True)
    """
    from .seeds import seed_fractions

    cols = [r.key for r in ALTERNATIVES]
    lines = [
        "Every claim of the experiments with more than one perimeter under the "
        "pre-registered readings and under each alternative (one changed at a time): the "
        "reference seed's verdict (R reproduced, D differs, N not testable) and how many of "
        "the seeds that could be judged reproduce it (the pre-registered column over all "
        f"seeds, the alternatives over the first {N_CONVENTION_SEEDS}). Experiments 1 and 2 "
        "have one perimeter: every reading gives the same run. A row is marked **depends** "
        "when the reference verdict changes with the reading.",
        "",
        "| experiment | claim | statement | pre-registered | "
        + " | ".join(cols)
        + " | |",
        "|---|---|---|---|" + "---|" * len(cols) + "---|",
    ]
    for key, (claims, fr) in pre.items():
        alts = alt.get(key, {})
        ref_alt: dict[str, dict[str, str]] = {}
        fr_alt: dict[str, dict[str, dict[str, int]]] = {}
        for col in cols:
            runs = alts.get(col, [])
            ref0 = next((r for r in runs if r.get("index") == 0), None)
            ref_alt[col] = {c["id"]: c["verdict"] for c in (ref0 or {}).get("claims", [])}
            fr_alt[col] = seed_fractions(runs) if runs else {}
        for c in claims:
            cid = c.get("id")
            if not cid:
                continue
            cells = [_cell(c["verdict"], fr.get(cid))]
            refs = {c["verdict"]}
            for col in cols:
                v = ref_alt[col].get(cid)
                cells.append(_cell(v, fr_alt[col].get(cid)) if alts.get(col) else "not run")
                if v is not None:
                    refs.add(v)
            mark = "**depends**" if len(refs) > 1 else ""
            lines.append(f"| {key} | {cid} | {c.get('claim', '')} | {' | '.join(cells)} | {mark} |")
    return "\n".join(lines) + "\n"
