"""The thresholds and windows of the claim checks (perimctl.figures.windows).

Every window is named once with its source and the claims it decides; changing it changes
those verdicts (and only through the registry: a check that kept a literal would not
move); the study re-judges a run without re-simulating it and its table marks the claims
whose verdict depends on the window.
"""

from __future__ import annotations

import pytest

import perimctl as pc
import perimctl.figures as pf
from perimctl.figures import windows as fw
from perimctl.figures.claim_kinds import CLAIM_KINDS
from perimctl.figures.claims import evidence_for
from perimctl.figures.claims_experiments import _blue_arrival


def _run(key: str) -> tuple[pc.SimulationResult, pf.Evidence]:
    sc = pc.load_scenario(pf.experiment_by_key(key).scenario)
    res = pc.World.from_scenario(sc).run()
    return res, evidence_for(sc, None)


@pytest.fixture(scope="module")
def exp1():
    return _run("exp1")


def _verdicts(key, res, ev):
    return {c.id: c.verdict for c in pf.assess_experiment(key, res, ev)}


def test_every_window_names_claims_that_exist_and_studies_its_default():
    for w in fw.WINDOWS:
        assert w.value in w.values, w.name
        assert w.source.startswith(("thesis: ", "our choice: ")), w.name
        for c in w.claims:
            assert c in CLAIM_KINDS, f"{w.name}: {c} is not a claim"
        if w.labels:
            assert len(w.labels) == len(w.values)


def test_windows_set_restores_and_rejects_bad_input():
    with fw.windows_set(settle=1.0, tracking_tol=0.5):
        assert fw.window("settle") == 1.0 and fw.window("tracking_tol") == 0.5
    assert fw.window("settle") == 5.0 and fw.window("tracking_tol") == 0.05
    with pytest.raises(pc.InputError, match="window"):
        fw.window("nope")
    with pytest.raises(pc.InputError, match="settle"), fw.windows_set(settle=float("nan")):
        pass


def test_the_settle_window_decides_experiment_1s_limits(exp1):
    res, ev = exp1
    assert _verdicts("exp1", res, ev)["limits"] == pf.REPRODUCED
    with fw.windows_set(settle=0.0):  # every tracking step counted: the approach transient
        assert _verdicts("exp1", res, ev)["limits"] == pf.DIFFERS
    with fw.windows_set(limit_tol=0.0):
        assert _verdicts("exp1", res, ev)["limits"] == pf.DIFFERS


def test_tolerances_flip_the_tracking_and_boundary_claims(exp1):
    res, ev = exp1
    base = _verdicts("exp1", res, ev)
    assert base["errors"] == base["eq3.2"] == pf.REPRODUCED
    with fw.windows_set(tracking_tol=0.001, boundary_ratio=0.01):
        got = _verdicts("exp1", res, ev)
    assert got["errors"] == got["eq3.2"] == pf.DIFFERS


def test_the_study_rejudges_the_same_run_and_marks_what_depends(exp1):
    res, ev = exp1
    base = [c.as_dict() for c in pf.assess_experiment("exp1", res, ev)]
    study = fw.window_study("exp1", res, ev, base)
    assert set(study) == {"settle", "limit_tol", "tracking_tol", "rms_window", "boundary_ratio",
                          "contact_tol"}  # fmt: skip
    assert study["settle"]["0"]["limits"] == pf.DIFFERS
    assert study["settle"]["5"]["limits"] == pf.REPRODUCED
    assert study["boundary_ratio"]["0.1"]["eq3.2"] == pf.DIFFERS
    text = fw.windows_markdown({"exp1": [{"index": 0, "windows": study}]})
    row = next(ln for ln in text.splitlines() if ln.startswith("| `settle` | exp1 | limits"))
    assert "0: D 0/1" in row and "5\\*: R 1/1" in row and "**depends**" in row
    row = next(ln for ln in text.splitlines() if ln.startswith("| `rms_window` | exp1"))
    assert "**depends**" not in row


def test_the_studys_cached_route_gives_the_direct_verdicts():
    res, ev = _run("exp4")
    base = [c.as_dict() for c in pf.assess_experiment("exp4", res, ev)]
    study = fw.window_study("exp4", res, ev, base)
    for name in ("route_tol", "route_settle"):
        w = fw.window_by_name(name)
        for v in w.values:  # the cached measurement, re-judged, equals a fresh one
            with fw.windows_set(**{name: v}):
                direct = _verdicts("exp4", res, ev)["same-route"]
            assert study[name][w.label(v)]["same-route"] == direct
    # nothing left to compare: the claim fails (the window reaches the check)
    with fw.windows_set(route_settle=1e4):
        assert _verdicts("exp4", res, ev)["same-route"] == pf.DIFFERS


def test_blue_arrival_on_the_absolute_scale_beside_the_relative_one():
    # measured in the referee's reading: 108.5 s, 20.9 s after a split at 87.6 s
    c = _blue_arrival(108.5, 87.6)
    assert c.verdict == pf.DIFFERS and "relative window" in c.measured
    assert "gives reproduced" in c.measured  # 117.6 +- 10 s holds it
    with fw.windows_set(arrival_form=1.0):
        assert _blue_arrival(108.5, 87.6).verdict == pf.REPRODUCED
    with fw.windows_set(arrival_half=12.0):
        assert _blue_arrival(108.5, 87.6).verdict == pf.REPRODUCED
    assert _blue_arrival(None, 87.6).verdict == pf.DIFFERS
