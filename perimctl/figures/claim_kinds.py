"""What each claim of the report can show: an input, a designed outcome or a prediction.

A claim check measures what a run did; whether that measurement says anything about the
thesis's method depends on how the scenario was made. Every claim id of every
experiment is classified here, with the argument, from the scenario file and its
comment block:

``"input"``
    the scenario's motion or geometry was tuned to produce it (event times, shapes,
    boundary speeds): the check only confirms the design worked;
``"designed"``
    it follows from the start poses or from a scene laid out to produce it (a robot
    started nearest the perimeter it is reported on, a straight transit line drawn
    through a perimeter): the pipeline only has to not break it;
``"prediction"``
    the pipeline produces it from the inputs (allocation after events, swaps, tracking,
    arrival times): the claims that test the method.

Claims that hinge on one event share a *group* (e.g. the Experiment 7 claims about
Blue all depend on which robot is nearest the new piece at the split): the overview
counts a group once. :func:`classify` stamps a :class:`~perimctl.figures.Claim` with its
kind and group; :func:`independent_tally` counts the independent predictions.

Examples
--------
>>> from perimctl.figures.claim_kinds import kind_of
>>> kind_of("exp5", "allocation")[0]
'designed'
>>> kind_of("exp7", "blue-arrival")[2]
'exp7-blue'
>>> kind_of("exp1", "errors")[0]
'prediction'
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from types import MappingProxyType

from ..errors import InputError
from .claims_base import Claim

__all__ = [
    "CLAIM_KINDS",
    "GROUPS",
    "KINDS",
    "classify",
    "independent_tally",
    "kind_of",
]

#: The three kinds a claim can be (see the module docstring).
KINDS: tuple[str, ...] = ("input", "designed", "prediction")

_I, _D, _P = "input", "designed", "prediction"

#: ``"<experiment>:<claim id>"`` (``"*"`` for the claims every experiment has) ->
#: (kind, the argument from the scenario or the test, group or "").
CLAIM_KINDS: Mapping[str, tuple[str, str, str]] = MappingProxyType(
    {
        "*:limits": (_P, "the demand is the tracking law (Eq. 3.13, 3.15 with the gains of "
                     "Eq. 3.21-3.22) on the curvature and disturbances the robot meets; no "
                     "scenario value was tuned to it (the static scene's curvature was bounded "
                     "so that the feed-forward alone fits, the feedback on top is the test)",
                     ""),
        "*:collision": (_P, "whether the potential field keeps robots apart that would "
                        "otherwise touch; judged against the run without the field, the "
                        "safety layer still on", ""),
        "*:errors": (_P, "the closed loop's convergence on a moving curve", ""),
        "*:eq3.2": (_I, "the scenario's motion sets the boundary speed", ""),
        "*:runs": (_P, "the run raised an error", ""),
        "exp1:shape": (_I, "the morph to a star is the scenario's motion", ""),
        "exp1:all-track": (_P, "one perimeter, so the allocation is trivial; the claim is that "
                           "every robot reaches it and keeps tracking it as it deforms", ""),
        "exp2:shape": (_I, "the morph to a circle is the scenario's motion", ""),
        "exp2:all-track": (_P, "one perimeter, so the allocation is trivial; the claim is that "
                           "every robot reaches it and keeps tracking it as it deforms", ""),
        "exp2:w-oscillations": (_P, "the feedback part of the demanded w on a shrinking star",
                                ""),
        "exp3:split": (_I, "the pinch field's speeds are tuned to the thesis's split time", ""),
        "exp3:ellipse": (_I, "the pinch field stretches the circle", ""),
        "exp3:right-larger": (_I, "the pinch is placed 1 m left of the centre for this", ""),
        "exp3:layout": (_D, "the start poses are laid out so that Red, Green and Blue are "
                        "where Sec. 4.3 places them at the split (the scenario's comment "
                        "says so)", ""),
        "exp3:black-nearest": (_P, "where Black is at the split follows from its start pose "
                               "and 27 s of tracking; which piece it is sent to is the "
                               "reallocation's", ""),
        "exp3:black-lost": (_P, "whether the reallocation at the split leaves Black without a "
                            "perimeter (transit) while the others keep tracking", ""),
        "exp3:two-per-piece": (_D, "four robots evenly spread on one circle that is cut about "
                               "in half are two per piece at the split whatever the "
                               "allocation does; whether 2 + 2 survives to the end is the "
                               "exit-point swap rule's (it does with the per-robot share of "
                               "Eq. 3.7, not as printed)", ""),
        "exp3:swaps": (_P, "the exit-point swaps after the split (Sec. 3.3.5)", "exp3-moves"),
        "exp3:story-red": (_P, "red's part of the same swaps (its piece at the split is the "
                           "scene's layout, Sec. 4.3's; the move after it is the test)",
                           "exp3-moves"),
        "exp3:story-green": (_P, "green's part of the same swaps (its piece at the split is "
                             "the scene's layout)", "exp3-moves"),
        "exp3:story-blue": (_P, "blue's part of the same swaps (its piece at the split is the "
                            "scene's layout)", "exp3-moves"),
        "exp3:story-black": (_P, "black's part of the same swaps", "exp3-moves"),
        "exp4:merge": (_I, "the growth rate is chosen so that the circles meet", ""),
        "exp4:own-circle": (_D, "two robots start outside each circle and the scenario's "
                            "comment states the intended 2 + 2: each goes to its nearest "
                            "circle", ""),
        "exp4:all-track": (_P, "one perimeter after the merge, so the allocation is trivial; "
                           "the claim is that every robot keeps tracking through the waist", ""),
        "exp4:waist": (_I, "the circles' radii and gap are chosen to leave a narrow waist", ""),
        "exp4:enter-waist": (_P, "the angular limit against the waist's curvature", ""),
        "exp4:same-route": (_P, "the tracker's path on the merged curve, robot by robot", ""),
        "exp4:push": (_P, "the potential field's effect on red near blue", ""),
        "exp5:allocation": (_D, "the start poses put red nearest 'large', black nearest "
                            "'circle', blue nearest 'rough' (the scenario comment says so); "
                            "green then joins the largest", "exp5-allocation"),
        "exp5:covered": (_D, "follows from the designed allocation (every perimeter gets a "
                         "robot) and the robots reaching their perimeters", "exp5-allocation"),
        "exp5:monotone": (_P, "no robot drops out of tracking once on a static perimeter", ""),
        "exp5:never-inside": (_P, "the tracker on the smaller perimeters' curvature", ""),
        "exp5:on-boundary": (_P, "the tracker on the largest perimeter's narrow neck", ""),
        "exp6:allocation": (_D, "the start poses put each robot nearest its target (the "
                            "scenario comment says so)", "exp6-allocation"),
        "exp6:covered": (_D, "follows from the designed allocation", "exp6-allocation"),
        "exp6:monotone": (_P, "no robot drops out of tracking once on a static perimeter", ""),
        "exp6:cross": (_D, "the start poses were laid so that blue's and black's straight "
                       "transit lines pass through 'large' (the scenario comment says so)", ""),
        "exp7:initial-allocation": (_D, "the start poses of Experiment 5, chosen for this "
                                    "allocation", ""),
        "exp7:covered-20": (_D, "follows from the start poses and the designed allocation "
                            "(the farthest robot is ~11 m away)", ""),
        "exp7:merge": (_I, "the rough circle's growth is tuned to the merge time", ""),
        "exp7:split": (_I, "the circle's expansion and pinch are tuned to the split time", ""),
        "exp7:order": (_I, "the scenario's motion puts the merge first", ""),
        "exp7:merge-tracking": (_P, "the reallocation at the merge keeps every robot where it "
                                "is (blue next to the merged curve)", ""),
        "exp7:blue-stays": (_P, "the same reallocation, read for blue", ""),
        "exp7:blue-reassigned": (_P, "which robot is nearest the uncovered piece at the split",
                                 "exp7-blue"),
        "exp7:blue-crosses": (_P, "blue's transit line to the new piece (given it is blue)",
                              "exp7-blue"),
        "exp7:blue-arrival": (_P, "blue's transit time to the new piece (given it is blue)",
                              "exp7-blue"),
        "exp7:three-tracking": (_P, "one robot in transit, whichever it is, from the split to "
                                "its arrival", ""),
        "exp7:full-to-end": (_P, "no coverage gap after the reassigned robot arrives, whichever "
                             "it is", ""),
        "exp7:black-keeps": (_P, "the reallocation at the split keeps black on a piece", ""),
        "exp7:merged-kept": (_P, "red and green stay on the merged region to the end", ""),
        "exp7:covered": (_P, "every perimeter covered at the end, whoever covers it", ""),
        "sec4.1:smooth-fit": (_P, "the B-spline fit of the scenes' samples", ""),
        "sec4.1:degrees": (_P, "the B-spline fit of one sample ring at several degrees", ""),
        "sec4.1:reduced-tracking": (_P, "the tracker on curves fitted to 15 % fewer samples", ""),
    }
)  # fmt: skip

#: What each group's claims share (the event they all hinge on).
GROUPS: Mapping[str, str] = MappingProxyType(
    {
        "exp3-moves": "the exit-point swaps after the split: the five claims read one outcome "
        "(no swap fails all five)",
        "exp5-allocation": "the designed allocation: every perimeter covered follows from it",
        "exp6-allocation": "the designed allocation: every perimeter covered follows from it",
        "exp7-blue": "which robot is nearest the uncovered piece at the split (red in some "
        "seeds): if it is not blue, all three Blue claims fail together",
    }
)


def kind_of(key: str, cid: str) -> tuple[str, str, str]:
    """(kind, argument, group) of claim ``cid`` of experiment ``key``.

    Raises
    ------
    InputError
        If the claim is not classified (every claim must be).
    """
    for k in (f"{key}:{cid}", f"*:{cid}"):
        if k in CLAIM_KINDS:
            return CLAIM_KINDS[k]
    raise InputError("claim", f"{key}:{cid} has no kind in CLAIM_KINDS")


def classify(key: str, claim: Claim) -> Claim:
    """``claim`` with the kind and group :data:`CLAIM_KINDS` gives it.

    Examples
    --------
    >>> from perimctl.figures.claims_base import Claim
    >>> c = classify("exp6", Claim("cross", "", "", "reproduced", id="cross"))
    >>> c.kind
    'designed'
    """
    if not claim.id:
        return claim
    kind, _, group = kind_of(key, claim.id)
    return dataclasses.replace(claim, kind=kind, group=group)


def independent_tally(rows: Iterable[tuple[str, Claim]]) -> dict[str, dict[str, int]]:
    """Verdicts per kind, each group counted once (as its worst verdict).

    A group is reproduced only if every claim in it is; not testable if all are.

    Examples
    --------
    >>> from perimctl.figures.claims_base import Claim
    >>> rows = [("exp7", Claim("a", "", "", "differs", id="blue-arrival")),
    ...         ("exp7", Claim("b", "", "", "differs", id="blue-crosses")),
    ...         ("exp7", Claim("c", "", "", "reproduced", id="covered"))]
    >>> independent_tally(rows)["prediction"]
    {'reproduced': 1, 'differs': 1, 'not testable': 0}
    """
    groups: dict[tuple[str, str], list[str]] = {}
    for key, c in rows:
        kind, group = c.kind, c.group
        if c.id and (f"{key}:{c.id}" in CLAIM_KINDS or f"*:{c.id}" in CLAIM_KINDS):
            kind, _, group = kind_of(key, c.id)
        gid = group or f"{key}:{c.id or c.claim}"
        groups.setdefault((kind, gid), []).append(c.verdict)
    out = {k: {"reproduced": 0, "differs": 0, "not testable": 0} for k in KINDS}
    for (kind, _), verdicts in groups.items():
        tested = [v for v in verdicts if v != "not testable"]
        if not tested:
            v = "not testable"
        elif all(v == "reproduced" for v in tested):
            v = "reproduced"
        else:
            v = "differs"
        out.setdefault(kind, {"reproduced": 0, "differs": 0, "not testable": 0})[v] += 1
    return out
