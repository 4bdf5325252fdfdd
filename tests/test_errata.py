"""The errata registry collects every subpackage's entries in thesis order."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.errata import _sort_key


def test_entries_are_frozen():
    e = pc.Erratum(id="A", where="Eq. 3.2", printed="p", correct="c", evidence="e")
    with pytest.raises(AttributeError):
        e.id = "B"  # type: ignore[misc]


def test_sort_key_orders_by_equation_number():
    a = pc.Erratum(id="a", where="Eq. 3.20", printed="", correct="", evidence="")
    b = pc.Erratum(id="b", where="Eq. 3.4", printed="", correct="", evidence="")
    assert sorted([a, b], key=_sort_key) == [b, a]


def test_markdown_escapes_pipes_and_keeps_one_row_per_entry():
    e = pc.Erratum(id="x", where="Alg. 2", printed="a | b", correct="c\nd", evidence="e")
    md = pc.errata.to_markdown([e])
    lines = md.splitlines()
    assert len(lines) == 3
    assert r"a \| b" in lines[2] and "c d" in lines[2]


def test_all_errata_have_unique_ids_and_known_status():
    entries = pc.errata.all_errata()
    ids = [e.id for e in entries]
    assert len(ids) == len(set(ids))
    assert all(e.status in {"corrected", "clarified", "both", "changed"} for e in entries)


def test_changed_rules_and_design_choices_are_labelled_so():
    by_id = {e.id: e for e in pc.errata.all_errata()}
    # the thesis starts a split at a single gap: ours is another rule, not a correction
    assert by_id["PER-SPLIT-ARCS"].status == "changed"
    # Sec. 3.1.3.1 allows either orientation: the travel direction is our choice
    assert by_id["PER-ORIENT-DIR"].kind == "design"
    assert "OTHER piece" in by_id["ALC-4.3-EXP3"].correct
    assert "count-self" in by_id["ALC-3.7-N"].evidence


def test_errata_separate_thesis_errors_from_design_additions():
    entries = pc.errata.all_errata()
    assert {e.kind for e in entries} == set(pc.errata.KINDS)
    design = {e.id for e in entries if e.kind == "design"}
    assert {"NAV-SAFETY", "NAV-GOV", "SIM-LOOP", "SIM-EQ3.2-RATE"} <= design
    thesis_md = pc.errata.to_markdown(kind="thesis")
    assert "NAV-SAFETY" not in thesis_md and "CTL-3.21-TEXT" in thesis_md
    for eid in ("CTL-3.21-TEXT", "CTL-3.25-PD", "PER-ALG2-LOOP", "EXP-SINGLE", "EXP7-SIMUL"):
        assert eid in thesis_md


def test_a_gap_at_the_closing_pair_is_found():
    # Algorithm 2 as printed never tests (points[n-1], points[0]); the closing gap is here
    a = np.linspace(0.0, 1.5 * np.pi, 30)
    ring = np.c_[np.cos(a), np.sin(a)] * 3.0
    gaps = pc.find_gaps(ring, delta=1.0)
    assert gaps.tolist() == [29]  # the pair (29, 0): 3 sqrt(2) = 4.2 m apart
