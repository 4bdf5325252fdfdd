"""Every claim has a kind with its argument; designed outcomes and one-event groups."""

from __future__ import annotations

import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.errors import InputError
from perimctl.figures.claim_kinds import (
    CLAIM_KINDS,
    GROUPS,
    KINDS,
    classify,
    independent_tally,
    kind_of,
)
from perimctl.figures.claims_base import Claim
from perimctl.sim.result import _example_result


def test_every_entry_has_a_known_kind_an_argument_and_a_known_group():
    for key, (kind, why, group) in CLAIM_KINDS.items():
        assert kind in KINDS, key
        assert len(why) > 20, key
        assert group == "" or group in GROUPS, key


def test_the_designed_outcomes_are_labelled_designed():
    designed = {k for k, (kind, _, _) in CLAIM_KINDS.items() if kind == "designed"}
    # start poses put each robot nearest its target; straight lines laid through "large";
    # coverage by 20 s from the start poses; the intended 2 + 2 of Experiment 4
    assert {"exp5:allocation", "exp6:allocation", "exp6:cross", "exp7:covered-20",
            "exp4:own-circle", "exp7:initial-allocation", "exp5:covered",
            "exp6:covered"} <= designed  # fmt: skip
    assert len(designed) >= 8


def test_unknown_claims_are_refused_and_every_stated_claim_is_classified():
    with pytest.raises(InputError, match="claim"):
        kind_of("exp1", "no-such-claim")
    for key in ("exp1", "exp5"):
        for c in pf.assess_experiment(key, _example_result()):
            assert kind_of(key, c.id)[0] == c.kind


def test_classify_stamps_kind_and_group():
    c = classify("exp7", Claim("x", "", "", "differs", id="blue-crosses"))
    assert (c.kind, c.group) == ("prediction", "exp7-blue")
    assert classify("exp6", Claim("x", "", "", "differs", id="cross")).kind == "designed"


def test_a_group_counts_once_and_as_its_worst_verdict():
    rows = [
        ("exp7", Claim("a", "", "", "reproduced", id="blue-reassigned")),
        ("exp7", Claim("b", "", "", "differs", id="blue-arrival")),
        ("exp7", Claim("c", "", "", "reproduced", id="blue-crosses")),
        ("exp7", Claim("d", "", "", "reproduced", id="merge-tracking")),
        ("exp6", Claim("e", "", "", "reproduced", id="cross")),
    ]
    t = independent_tally(rows)
    assert t["prediction"] == {"reproduced": 1, "differs": 1, "not testable": 0}
    assert t["designed"]["reproduced"] == 1
    # all three reproduced: the group is one reproduced prediction
    ok = [(k, Claim(c.claim, "", "", "reproduced", id=c.id)) for k, c in rows[:3]]
    assert independent_tally(ok)["prediction"] == {"reproduced": 1, "differs": 0,
                                                   "not testable": 0}  # fmt: skip


def test_every_claim_of_a_real_run_is_classified():
    res = pc.World.from_scenario(
        pc.load_scenario("exp7_dynamic_multi").with_overrides(duration=12.0)
    ).run()
    for c in pf.assess_experiment("exp7", res):
        assert c.kind in KINDS and (c.id, c.kind) == (c.id, kind_of("exp7", c.id)[0])
