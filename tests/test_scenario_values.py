"""One TOML value against its schema type: accepted values and the one-line problems."""

from __future__ import annotations

import math
import re
from typing import Literal

import pytest

import perimctl as pc
from perimctl.sim.scenario.schema import KeyInfo
from perimctl.sim.scenario.values import (
    array_of_tables,
    check_setting,
    check_value,
    describe,
    model_spec,
    table,
)


@pytest.mark.parametrize(
    "value,hint,info,want",
    [
        (1, float, None, 1.0),
        (0.25, float, KeyInfo("", gt=0), 0.25),
        (3, int, KeyInfo("", ge=3), 3),
        (256, int, KeyInfo("", ge=1, le=256), 256),
        (True, bool, None, True),
        ("red", str, None, "red"),
        ("b", Literal["a", "b"], None, "b"),
        ([1, 2.5, 0], tuple[float, float, float], None, (1.0, 2.5, 0.0)),
    ],
)
def test_good_values_are_returned_typed(value, hint, info, want):
    got = check_value("f", "k", value, hint, info)
    assert got == want and type(got) is type(want)


@pytest.mark.parametrize(
    "value,hint,info,problem",
    [
        ("fast", float, None, "must be a number, got string 'fast'"),
        (True, float, None, "must be a number, got boolean true"),
        (math.inf, float, None, "must be finite, got inf"),
        (0, float, KeyInfo("", gt=0), "must be > 0, got 0"),
        (-0.5, float, KeyInfo("", gt=0), "must be > 0, got -0.5"),
        (1.0, float, KeyInfo("", gt=0, lt=1), "must be in (0, 1), got 1"),
        (257, int, KeyInfo("", ge=1, le=256), "must be in [1, 256], got 257"),
        (0.5, float, KeyInfo("", lt=0.5), "must be < 0.5, got 0.5"),
        (2, int, KeyInfo("", ge=3, why="C2 paths need degree 3+"),
         "must be >= 3 (C2 paths need degree 3+), got 2"),
        (1.5, int, None, "must be an integer, got float 1.5"),
        (False, int, None, "must be an integer, got boolean false"),
        (1, bool, None, "must be true or false, got int 1"),
        ("  ", str, None, "must be a non-empty string, got string '  '"),
        (3, str, None, "must be a non-empty string, got int 3"),
        ("c", Literal["a", "b"], None, "must be one of a, b, got 'c'"),
        ([1.0, 2.0], tuple[float, float, float], None, "must have 3 numbers, got 2"),
        ("x", tuple[float, float], None, "must be an array of 2 numbers, got string 'x'"),
    ],
)  # fmt: skip
def test_bad_values_raise_one_line_naming_the_key(value, hint, info, problem):
    with pytest.raises(pc.ScenarioError) as exc:
        check_value("f.toml", "a.b", value, hint, info)
    assert str(exc.value) == f"f.toml: a.b: {problem}"
    assert (exc.value.source, exc.value.key, exc.value.problem) == ("f.toml", "a.b", problem)


def test_a_bad_vector_element_is_named_by_its_index():
    with pytest.raises(pc.ScenarioError, match=r"^f: pose\[1\]: must be a number, got string"):
        check_value("f", "pose", [0.0, "x", 1.0], tuple[float, float, float])


def test_an_unsupported_schema_type_is_a_programming_error():
    with pytest.raises(TypeError, match="no reader"):
        check_value("f", "k", 1, complex)


@pytest.mark.parametrize(
    "record,name,value,problem",
    [
        (pc.SimulationSettings, "dt", 0, "must be > 0, got 0"),
        (pc.SimulationSettings(), "seed", -1, "must be >= 0, got -1"),
        (pc.ControllerSettings, "form", "magic", "must be one of corrected, thesis, got 'magic'"),
        (pc.PerimeterSettings, "n_calculated", 8, "must be in [16, 100000], got 8"),
    ],
)
def test_check_setting_reads_the_field_of_a_record(record, name, value, problem):
    with pytest.raises(pc.ScenarioError, match=rf"^f: k: {re.escape(problem)}$"):
        check_setting("f", "k", value, record, name)


@pytest.mark.parametrize(
    "value,want",
    [(True, "boolean true"), ("x", "string 'x'"), ([1], "an array"), ({}, "a table"),
     (2, "int 2"), (0.5, "float 0.5")],
)  # fmt: skip
def test_describe(value, want):
    assert describe(value) == want


def test_tables_reject_unknown_keys_and_list_the_allowed_ones():
    assert table("f", "t", {"a": 1}, {"a", "b"}) == {"a": 1}
    with pytest.raises(pc.ScenarioError, match=r"^f: t\.c: unknown key \(allowed: a, b\)$"):
        table("f", "t", {"c": 1}, {"b", "a"})
    with pytest.raises(pc.ScenarioError, match=r"^f: c: unknown key"):
        table("f", "", {"c": 1}, {"a"})
    with pytest.raises(pc.ScenarioError, match=r"^f: t: must be a table, got int 3$"):
        table("f", "t", 3, None)


def test_arrays_of_tables():
    assert array_of_tables("f", "robots", [{}]) == [{}]
    with pytest.raises(pc.ScenarioError, match=r"robots: needs at least one entry"):
        array_of_tables("f", "robots", [])
    with pytest.raises(pc.ScenarioError, match=r"robots: must be an array of tables \(\[\[robots"):
        array_of_tables("f", "robots", {"pose": [0, 0, 0]})


def test_model_specs_keep_file_order_and_freeze_lists():
    spec = model_spec("f", "s", {"kind": "circle", "radius": 2.0, "center": [1, 2]})
    assert spec == pc.ModelSpec("circle", (("radius", 2.0), ("center", (1, 2))))
    assert spec.kwargs() == {"radius": 2.0, "center": [1, 2]}
    with pytest.raises(pc.ScenarioError, match=r"^f: s\.kind: missing"):
        model_spec("f", "s", {"radius": 2.0})


@pytest.mark.parametrize(
    "info,phrase",
    [
        (KeyInfo("", gt=0), "> 0"),
        (KeyInfo("", gt=0, lt=1), "in (0, 1)"),
        (KeyInfo("", ge=1, le=256), "in [1, 256]"),
        (KeyInfo("", gt=0, le=5), "in (0, 5]"),
        (KeyInfo("", ge=-1, lt=1), "in [-1, 1)"),
        (KeyInfo(""), ""),
    ],
)
def test_bounds_phrases(info, phrase):
    assert info.bounds() == phrase


def _literal_choices() -> list[tuple[str, str]]:
    """(record.field, choice) of every Literal of strings in the scenario schema records."""
    import dataclasses
    import typing

    import perimctl.sim.scenario.schema as schema
    from perimctl.registry import REGISTRY

    out = []
    records = [o for o in vars(schema).values() if dataclasses.is_dataclass(o)]
    records += [pc.TrackerConfig, pc.AvoidanceConfig]
    records += [p.keys for p in REGISTRY.parts()]  # (the keys of the registered parts)
    for cls in records:
        for name, hint in typing.get_type_hints(cls).items():
            for h in (hint, *typing.get_args(hint)):
                if typing.get_origin(h) is Literal:
                    out += [(f"{cls.__name__}.{name}", a) for a in typing.get_args(h)]
    return out


def test_option_values_have_one_spelling_snake_case():
    from perimctl.registry import REGISTRY

    choices = _literal_choices()
    assert ("GreedyKeys.phase_two", "sequential") in choices  # (the walk finds them)
    assert [c for c in choices if isinstance(c[1], str) and "-" in c[1]] == []
    names = [p.name for p in REGISTRY.parts()]  # the part names a file gives: snake_case
    assert "patrol_tour" in names and [n for n in names if "-" in n] == []


def test_the_kebab_spelling_is_read_with_a_deprecation_note():
    spelled = r"'patrol-tour' is spelled 'patrol_tour'"
    with pytest.warns(pc.PerimctlDeprecationWarning, match=spelled):
        got = check_value("f.toml", "allocation.strategy", "patrol-tour",
                          Literal["greedy", "patrol_tour"])  # fmt: skip
    assert got == "patrol_tour"
    with pytest.raises(pc.ScenarioError, match="must be one of greedy, patrol_tour, got 'tour'"):
        check_value("f.toml", "allocation.strategy", "tour", Literal["greedy", "patrol_tour"])


def test_the_command_prints_the_deprecation_as_one_line(tmp_path, capsys):
    from perimctl.cli import main

    assert main(["simulate", "single_circle", "--duration", "0.5", "--transit", "hazard-aware",
                 "--out", str(tmp_path / "run"), "--no-progress"]) == 0  # fmt: skip
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "perimctl simulate: deprecated: single_circle.toml: --transit: 'hazard-aware' is "
        "spelled 'hazard_aware' now"
    ]
