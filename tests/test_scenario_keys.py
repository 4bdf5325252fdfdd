"""The key table is rendered from the schema and the registered parts, and the scenario guide
shows exactly that table."""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from pathlib import Path

import pytest

import perimctl as pc
from perimctl.registry import REGISTRY
from perimctl.sim.scenario import __main__ as cli
from perimctl.sim.scenario.keys import SCENARIO_KEYS, readme_table, scenario_keys
from perimctl.sim.scenario.schema import FILE_TABLES, NAVIGATION_DOCS, KeyInfo, key_info
from perimctl.sim.scenario.values import check_setting

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide" / "scenarios.md"
START, END = "<!-- scenario-keys:start -->", "<!-- scenario-keys:end -->"
RECORDS = {
    "simulation": pc.SimulationSettings,
    "robot": pc.RobotSettings,
    "robots[i]": pc.RobotStart,
    "controller": pc.ControllerSettings,
    "allocation": pc.AllocationSettings,
    "perimeter": pc.PerimeterSettings,
    "perimeters[j]": pc.PerimeterSource,
    "navigation": pc.TransitSettings,
}
#: Where the keys of each kind of part are (the table naming the part, or its own table).
PART_TABLES = {
    "vehicle": "robots[i]",
    "controller": "controller",
    "transit": "navigation.planner",
    "allocation": "allocation",
    "avoidance": "navigation.avoidance",
    "motion": "perimeters[j].motion",
    "shape": "perimeters[j].shape",
}


def _part_row(kind: str, part, name: str) -> tuple[str, str, str, str]:
    """The row of the key ``name`` of a registered part: ``table.name`` or a variant
    ``table.name (part, ...)``, whose meaning starts with the parts taking it."""
    path = f"{PART_TABLES[kind]}.{name}"
    rows = [r for r in SCENARIO_KEYS if r[0] == path or r[0].startswith(f"{path} (")]
    mine = [r for r in rows if part.name in r[3].split(": ", 1)[0].split(", ")]
    assert len(mine) == 1, (kind, part.name, name, rows)
    return mine[0]


def _part_keys():
    for kind in PART_TABLES:
        for part in REGISTRY.parts(kind):
            for f in part.fields():
                yield pytest.param(kind, part, f, id=f"{kind}.{part.name}.{f.name}")


def test_readme_table_is_the_generated_one():
    text = GUIDE.read_text(encoding="utf-8")
    assert text.count(START) == 1 and text.count(END) == 1
    block = text.split(START, 1)[1].split(END, 1)[0].strip()
    assert block == readme_table(), (
        "the scenario guide's key table is stale: regenerate it with "
        "`python -m perimctl.sim.scenario --readme-table`"
    )


def test_the_command_prints_the_table(capsys):
    assert cli.main(["--readme-table"]) == 0
    assert capsys.readouterr().out == readme_table() + "\n"
    assert cli.main([]) == 2


def test_every_schema_field_and_part_key_has_exactly_one_row():
    keys = [k for k, *_ in SCENARIO_KEYS]
    assert len(keys) == len(set(keys))
    want = {"format"}
    for prefix, cls in RECORDS.items():
        want |= {f"{prefix}.{f.name}" for f in dataclasses.fields(cls) if f.name != "params"}
    want |= {f"navigation.{f.name}" for f in dataclasses.fields(pc.TrackerConfig)} - {
        "navigation.speed"  # = controller.reference_speed
    }
    want |= {"navigation.avoidance.kind"}
    for kind in PART_TABLES:
        for part in REGISTRY.parts(kind):
            want |= {_part_row(kind, part, f.name)[0] for f in part.fields()}
    assert set(keys) == want
    assert scenario_keys() == SCENARIO_KEYS
    # the plain rows of the default parts (the keys a study sweeps by their path)
    assert {"allocation.method", "navigation.avoidance.yield_rule", "robots[i].lag",
            "controller.gvf_gain", "allocation.lap_fraction"} <= set(keys)  # fmt: skip
    assert "navigation.avoidance.margin (cbf)" in keys  # (two meanings: two rows)


@pytest.mark.parametrize(("kind", "part", "f"), list(_part_keys()))
def test_a_part_key_row_shows_its_record(kind, part, f):
    key, unit, default, meaning = _part_row(kind, part, f.name)
    info = f.metadata["key"]
    assert unit == info.unit
    assert meaning.split(": ", 1)[1].startswith(info.meaning), (key, meaning)
    if info.shown is None and f.default is not dataclasses.MISSING and not info.aliases:
        if isinstance(f.default, bool):
            assert default == str(f.default).lower()
        elif isinstance(f.default, int | float):
            assert float(default) == f.default
    if f.default is dataclasses.MISSING and info.shown in (None, "required"):
        assert default == "required"


def test_navigation_docs_name_exactly_the_config_fields():
    from perimctl.navigation.avoidance import PotentialKeys
    from perimctl.navigation.keys import CBFKeys

    assert set(NAVIGATION_DOCS) == {f.name for f in dataclasses.fields(pc.TrackerConfig)} - {
        "speed"
    }
    fields = [f.name for f in dataclasses.fields(pc.AvoidanceConfig)]
    assert [f.name for f in dataclasses.fields(PotentialKeys)] == fields
    assert [f.name for f in dataclasses.fields(CBFKeys)] == [
        f.name for f in dataclasses.fields(pc.CBFConfig)
    ]


def test_file_tables_are_the_documented_tables():
    tables = {k.split(".")[0].split("[")[0] for k, *_ in SCENARIO_KEYS} - {"format"}
    assert tables == set(FILE_TABLES)


@pytest.mark.parametrize("prefix,cls", RECORDS.items())
def test_numeric_defaults_in_the_table_are_the_record_defaults(prefix, cls):
    rows = {k: d for k, _, d, _ in SCENARIO_KEYS}
    for f in dataclasses.fields(cls):
        if f.default is dataclasses.MISSING or isinstance(f.default, bool) or f.name == "params":
            continue
        info = f.metadata["key"]
        if isinstance(f.default, int | float) and info.shown is None:
            assert float(rows[f"{prefix}.{f.name}"]) == f.default, f.name


def test_navigation_defaults_in_the_table_are_the_config_defaults():
    rows = {k: d for k, _, d, _ in SCENARIO_KEYS}
    configs = ((pc.TrackerConfig, "navigation"), (pc.AvoidanceConfig, "navigation.avoidance"))
    for cls, prefix in configs:
        for f in dataclasses.fields(cls):
            key = f"{prefix}.{f.name}"
            if key == "navigation.speed":  # not a key: controller.reference_speed
                continue
            if isinstance(f.default, float):
                assert float(rows[key]) == f.default, key
            elif isinstance(f.default, bool):
                assert rows[key] == str(f.default).lower(), key
            elif isinstance(f.default, str):
                assert rows[key] == f.default, key


def _bounded_fields():
    for prefix, cls in RECORDS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            info = f.metadata.get("key")
            if isinstance(info, KeyInfo) and info.bounds():
                row = next(m for k, _, _, m in SCENARIO_KEYS if k == f"{prefix}.{f.name}")
                yield pytest.param(cls, f.name, hints[f.name], row, id=f"{prefix}.{f.name}")
    for kind in PART_TABLES:  # and the keys of every registered part
        for part in REGISTRY.parts(kind):
            hints = typing.get_type_hints(part.keys)
            for f in part.fields():
                if f.metadata["key"].bounds():
                    row = _part_row(kind, part, f.name)[3]
                    yield pytest.param(part.keys, f.name, hints[f.name], row,
                                       id=f"{kind}.{part.name}.{f.name}")  # fmt: skip


@pytest.mark.parametrize("cls,name,hint,row", list(_bounded_fields()))
def test_documented_bounds_are_the_checked_ones(cls, name, hint, row):
    """Each bound in the table rejects the value on it and accepts one just inside."""
    info = key_info(cls, name)
    assert f"({info.bounds()}" in row
    if typing.get_origin(hint) in (typing.Union, types.UnionType):  # X | None: X
        hint = next(a for a in typing.get_args(hint) if a is not type(None))

    def step(edge):
        return 1 if hint is int else max(1e-9, 1e-12 * abs(edge))

    edges = []
    if info.gt is not None:
        edges.append((info.gt, info.gt + step(info.gt)))
    if info.ge is not None:
        edges.append((info.ge - step(info.ge), info.ge))
    if info.lt is not None:
        edges.append((info.lt, info.lt - step(info.lt)))
    if info.le is not None:
        edges.append((info.le + step(info.le), info.le))
    n = len(typing.get_args(hint)) if typing.get_origin(hint) is tuple else 0

    def make(x):  # a vector key's bounds hold for each entry
        return [float(x)] * n if n else hint(x)

    def back(x):
        return tuple(make(x)) if n else hint(x)

    for bad, good in edges:
        with pytest.raises(
            pc.ScenarioError, match=rf"^f: k.*: must be .*{re.escape(info.bounds())}"
        ):
            check_setting("f", "k", make(bad), cls, name)
        assert check_setting("f", "k", make(good), cls, name) == back(good)


def test_team_rows_show_the_new_names_with_the_aliases():
    rows = {k: (d, m) for k, _, d, m in SCENARIO_KEYS}
    assert rows["allocation.team"][0] == "divide (= shared)"
    assert rows["allocation.swap_team"][0] == "divide (= shared)"
    assert "aliases: printed = multiply, shared = divide" in rows["allocation.team"][1]
    assert "| `allocation.team` | - | `divide` (= `shared`) |" in readme_table()


def test_kind_lists_follow_the_packages():
    from perimctl.sim.scenario.builders import shape_kinds

    rows = {k: m for k, _, _, m in SCENARIO_KEYS}
    assert "|".join(shape_kinds()) in rows["perimeters[j].shape"]
    assert "|".join(pc.MOTION_KINDS) in rows["perimeters[j].motion"]


def test_table_cells_escape_pipes():
    table = readme_table((("a.b", "-", "x", "p | q"),))
    assert table.splitlines()[2] == "| `a.b` | - | `x` | p \\| q |"
