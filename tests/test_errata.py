"""The errata registry collects every subpackage's entries in thesis order."""

from __future__ import annotations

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
    assert all(e.status in {"corrected", "clarified", "both"} for e in entries)
