"""Malformed scenario files, generated from the schema: exit 2, one line, nothing written.

Every key of every table (the schema records, the ``[navigation]`` and
``[navigation.avoidance]`` fields of the tracker and avoidance configurations) and every
parameter of every shape and motion kind (their key records) gets wrong types,
non-finite numbers and values outside its declared range, one at a time, in an
otherwise valid file. ``perimctl simulate FILE --out DIR`` (called in-process, through
:func:`perimctl.cli.main`) must exit with 2 and print exactly one line on stderr that
names the file and the key, without a traceback, and create nothing. A key added to
the schema is covered by construction.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import typing
from typing import Any, Literal

import pytest

import perimctl as pc
from perimctl.cli import main
from perimctl.sim.scenario.schema import (
    FILE_TABLES,
    MOTION_PARAMS,
    SHAPE_PARAMS,
    KeyInfo,
    ModelSpec,
)

BASE: dict[str, Any] = {
    "format": "perimctl-scenario/1",
    "simulation": {"duration": 1.0, "dt": 0.05, "seed": 0, "snapshot_interval": 0.5},
    "robot": {"v_max": 0.5, "w_max": 0.4, "radius": 0.2, "fov_radius": 1.0},
    "controller": {"xi": 0.7, "wn": 1.0, "reference_speed": 0.3, "vd_min": 0.05},
    "navigation": {"d_in": 0.3, "avoidance": {"distance": 1.0}},
    "allocation": {"strategy": "greedy"},
    "perimeter": {"degree": 5, "n_calculated": 100, "merge_distance": 0.5, "split_delta": 0.5},
    "robots": [{"name": "a", "colour": "red", "pose": [0.0, -4.0, 0.0]}],
    "perimeters": [{"name": "P", "shape": {"kind": "circle", "radius": 2.0, "n": 40}}],
}

#: Required keys of each motion kind, with valid values (the others take their defaults).
MOTION_BASE = {
    "static": {},
    "random_walk": {"speed": 0.05},
    "radial": {"rate": 0.05},
    "morph": {"target": {"kind": "circle", "radius": 2.5, "n": 40}, "end": 5.0},
    "noise": {"sigma": 0.01},
    "pinch": {"speed": 0.05},
}


# --------------------------------------------------------------------------- TOML writer


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(doc: dict[str, Any]) -> str:
    """A small TOML writer for these documents (scalars first, then tables)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict | list)]
    lines += [f"{k} = {_toml_value(v)}" for k, v in doc.items() if isinstance(v, list) and not
              (v and all(isinstance(x, dict) for x in v))]  # fmt: skip
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                lines.append(f"[[{k}]]")
                lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- bad values


def _out_of_range(info: KeyInfo | None, integer: bool) -> list[Any]:
    if info is None:
        return []
    step = 1 if integer else 1e-6
    out: list[Any] = []
    if info.gt is not None:
        out.append(int(info.gt) if integer else float(info.gt))
    if info.ge is not None:
        out.append(info.ge - step if integer else float(info.ge) - max(step, abs(info.ge) * 1e-6))
    if info.lt is not None:
        out.append(int(info.lt) if integer else float(info.lt))
    if info.le is not None:
        out.append(int(info.le) + 1 if integer else float(info.le) * 10 + 1.0)
    return out


def bad_values(hint: Any, info: KeyInfo | None) -> list[Any]:
    """Wrong types, non-finite numbers and out-of-range values for a key of type ``hint``."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
        origin = typing.get_origin(hint)
    if hint is bool:
        return ["no", 1, 0.5, [True]]
    if hint is str:
        return [1, "", [], {"a": 1}]
    if origin is Literal:
        return ["bogus", 1, True]
    if origin is tuple:
        n = len(typing.get_args(hint))
        vals: list[Any] = ["x", 1.0, [1.0] * (n + 1), [math.nan] * n, [math.inf] * n, ["a"] * n]
        vals += [[x] * n for x in _out_of_range(info, False)]
        return vals
    if hint is int:
        return [1.5, "3", True, [1], math.nan, *_out_of_range(info, True)]
    if hint is float:
        return ["1.5", True, [1.0], {"a": 1.0}, math.nan, math.inf, -math.inf,
                *_out_of_range(info, False)]  # fmt: skip
    if hint is ModelSpec:
        return ["circle", 1.0, {"radius": 1.0}, {"kind": "blob"}]
    raise TypeError(hint)


def _config_bad(f: dataclasses.Field) -> list[Any]:
    """Bad values of a [navigation] / [navigation.avoidance] field (typed by its default)."""
    if isinstance(f.default, bool):
        return ["no", 1, [True]]
    if isinstance(f.default, str):
        return ["bogus", 1, True]
    vals: list[Any] = ["1.5", True, [1.0], math.nan, math.inf, -math.inf, -1.0]
    if f.name == "keep_right":
        vals.append(math.pi / 2)
    return vals


# --------------------------------------------------------------------------- the cases


def _cases():
    """(case id, key path, mutate(doc, value), values)."""
    hints = {}
    for table, cls in FILE_TABLES.items():
        if cls is None or table == "perimeters":
            continue
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            info = f.metadata.get("key")
            if table == "robots":
                key = f"robots[0].{f.name}"
                vals = bad_values(hints[f.name], info)
                if f.name == "colour":
                    vals.append("not-a-colour")

                def mut(d, v, n=f.name):
                    d["robots"][0][n] = v
            else:
                key = f"{table}.{f.name}"
                vals = bad_values(hints[f.name], info)

                def mut(d, v, t=table, n=f.name):
                    d.setdefault(t, {})[n] = v

            yield key, key, mut, vals
    for cls, prefix, skip in (
        (pc.TrackerConfig, "navigation", {"speed", "avoidance"}),
        (pc.AvoidanceConfig, "navigation.avoidance", set()),
    ):
        for f in dataclasses.fields(cls):
            if f.name in skip:
                continue

            def mut(d, v, p=prefix, n=f.name):
                tbl = d["navigation"] if p == "navigation" else d["navigation"]["avoidance"]
                tbl[n] = v

            yield f"{prefix}.{f.name}", f"{prefix}.{f.name}", mut, _config_bad(f)

    def nav_avoidance(d, v):
        d["navigation"]["avoidance"] = v

    yield "navigation.avoidance", "navigation.avoidance", nav_avoidance, ["x", 1.0, True, [1.0]]

    def top(d, v):
        d[v] = 1

    yield "unknown top key", "bogus", top, ["bogus"]

    def fmt(d, v):
        d["format"] = v

    yield "format", "format", fmt, ["perimctl-scenario/2", 1, True]
    # perimeters[j]: name, samples, shape, motion
    yield "perimeters[0].name", "perimeters[0].name", _set_perimeter("name"), [1, "", [], True]

    def samples(d, v):
        d["perimeters"][0].pop("shape")
        d["perimeters"][0]["samples"] = v

    ring = [[2 * math.cos(t / 7), 2 * math.sin(t / 7)] for t in range(44)]
    yield "perimeters[0].samples", "perimeters[0].samples", samples, [
        "x", 1.0, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0.0, math.nan], *ring[1:]],
        [[1e300, 0.0], *ring[1:]], [["a", 0.0], *ring[1:]], [ring[0], *ring],
    ]  # fmt: skip
    yield (
        "perimeters[0].shape",
        "perimeters[0].shape",
        _set_perimeter("shape"),
        bad_values(ModelSpec, None),
    )
    yield "perimeters[0].motion", "perimeters[0].motion", _set_perimeter("motion"), [
        "x", 1.0, {"speed": 1.0}, {"kind": "blob"}, {"kind": "static", "speed": 1.0},
    ]  # fmt: skip
    # every parameter of every shape and motion kind
    for kind, cls in SHAPE_PARAMS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):

            def mut(d, v, k=kind, n=f.name):
                d["perimeters"][0]["shape"] = {"kind": k, n: v}

            yield (f"shape {kind}.{f.name}", f"perimeters[0].shape.{f.name}", mut,
                   bad_values(hints[f.name], f.metadata.get("key")))  # fmt: skip

        def unknown(d, v, k=kind):
            d["perimeters"][0]["shape"] = {"kind": k, v: 1.0}

        yield f"shape {kind} unknown key", "perimeters[0].shape.colour", unknown, ["colour"]
    for kind, cls in MOTION_PARAMS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):

            def mut(d, v, k=kind, n=f.name):
                d["perimeters"][0]["motion"] = {"kind": k, **MOTION_BASE[k], n: v}

            yield (f"motion {kind}.{f.name}", f"perimeters[0].motion.{f.name}", mut,
                   bad_values(hints[f.name], f.metadata.get("key")))  # fmt: skip
            if f.default is dataclasses.MISSING:

                def missing(d, v, k=kind, n=f.name):
                    m = {"kind": k, **MOTION_BASE[k]}
                    m.pop(n)
                    d["perimeters"][0]["motion"] = m

                yield (
                    f"motion {kind}.{f.name} missing",
                    f"perimeters[0].motion.{f.name}",
                    missing,
                    [None],
                )


def _set_perimeter(name):
    def mut(d, v):
        d["perimeters"][0][name] = v

    return mut


CASES = list(_cases())


def test_the_base_document_is_valid(tmp_path):
    path = tmp_path / "base.toml"
    path.write_text(to_toml(BASE))
    pc.load_scenario(path)
    for kind, m in MOTION_BASE.items():  # and with each motion kind
        doc = copy.deepcopy(BASE)
        doc["perimeters"][0]["motion"] = {"kind": kind, **m}
        path.write_text(to_toml(doc))
        pc.load_scenario(path)


def test_every_key_and_parameter_is_covered():
    keys = {key for _, key, _, _ in CASES}
    for kind, cls in {**SHAPE_PARAMS, **MOTION_PARAMS}.items():
        family = "shape" if kind in SHAPE_PARAMS else "motion"
        assert {f"perimeters[0].{family}.{f.name}" for f in dataclasses.fields(cls)} <= keys
    for table, cls in FILE_TABLES.items():
        if cls is not None:
            prefix = {"robots": "robots[0]", "perimeters": "perimeters[0]"}.get(table, table)
            assert {f"{prefix}.{f.name}" for f in dataclasses.fields(cls)} <= keys, table
    assert {
        f"navigation.avoidance.{f.name}" for f in dataclasses.fields(pc.AvoidanceConfig)
    } <= keys


@pytest.mark.parametrize(
    ("key", "mutate", "values"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_malformed_value_exits_2_with_one_line_naming_file_and_key(
    key, mutate, values, tmp_path, capsys
):
    path = tmp_path / "bad.toml"
    out = tmp_path / "out"
    for value in values:
        doc = copy.deepcopy(BASE)
        mutate(doc, value)
        path.write_text(to_toml(doc))
        rc = main(["simulate", str(path), "--out", str(out)])
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        what = f"{key} = {value!r}"
        assert rc == 2, f"{what}: exit {rc}, stderr {err!r}"
        assert len(lines) == 1 and "Traceback" not in err, f"{what}: {err!r}"
        head = f"perimctl simulate: error: {path}: {key}"
        assert lines[0].startswith(head) and lines[0][len(head)] in ":.[", f"{what}: {lines[0]}"
        assert "numpy" not in lines[0] and "ufunc" not in lines[0], f"{what}: {lines[0]}"
        assert not out.exists(), what
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def _api_cases():
    """(kind, param, callable(**kw), base kwargs, bad values) of every shape and motion."""
    import perimctl.perimeter as per
    from perimctl.sim.scenario.schema import MOTION_KINDS

    for kind, cls in SHAPE_PARAMS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            yield kind, f.name, getattr(per, kind), {}, bad_values(hints[f.name], f.metadata["key"])
    api_base = {
        "morph": {"target": pc.circle(n=20, radius=2.0), "end": 5.0},
        "noise": {"model": pc.StaticMotion(), "sigma": 0.01},
    }
    for kind, cls in MOTION_PARAMS.items():
        hints = typing.get_type_hints(cls)
        model = getattr(per, MOTION_KINDS[kind][0])
        base = {**MOTION_BASE[kind], **api_base.get(kind, {})}
        for f in dataclasses.fields(cls):
            if hints[f.name] is ModelSpec:
                continue
            yield kind, f.name, model, base, bad_values(hints[f.name], f.metadata["key"])


@pytest.mark.parametrize(
    ("kind", "name", "make", "base", "values"),
    list(_api_cases()),
    ids=[f"{c[0]}.{c[1]}" for c in _api_cases()],
)
def test_constructors_refuse_what_the_schema_refuses(kind, name, make, base, values):
    """The generators and models raise the package's error at construction, in its words."""
    make(**base)  # the base is valid
    for value in values:
        with pytest.raises(pc.InputError, match=rf"(^|\.){name}: ") as err:
            make(**{**base, name: value})
        assert "ufunc" not in str(err.value) and "numpy" not in str(err.value), str(err.value)


def test_the_key_records_hold_the_signature_defaults():
    import inspect

    import perimctl.perimeter as per
    from perimctl.sim.scenario.schema import MOTION_KINDS

    for kind, cls in {**SHAPE_PARAMS, **MOTION_PARAMS}.items():
        fn = getattr(per, kind) if kind in SHAPE_PARAMS else getattr(per, MOTION_KINDS[kind][0])
        sig = inspect.signature(fn).parameters
        for f in dataclasses.fields(cls):
            assert f.name in sig, (kind, f.name)
            want = sig[f.name].default
            got = f.default if f.default is not dataclasses.MISSING else inspect.Parameter.empty
            assert got == want or (isinstance(want, tuple) and tuple(got) == want), (kind, f.name)
        if kind in MOTION_PARAMS:  # every model key is a record field (but the noise's model)
            assert set(MOTION_KINDS[kind][1]) == {f.name for f in dataclasses.fields(cls)}


@pytest.mark.parametrize(
    ("key", "robot", "top"),
    [
        ("robots[0].v_max", {"v_max": 0.1}, {}),
        ("robots[0].v_max", {"v_max": 0.3}, {}),
        ("robots[0].v_max", {"v_max": 0.35}, {"allocation": {"spacing": True}}),
        ("robot.v_max", {}, {"robot": {"v_max": 0.35}, "allocation": {"spacing": True}}),
        ("robots[0].lag", {"model": "drone", "lag": 1e300}, {}),
        ("robots[0].lag", {"model": "drone", "lag": 1e-300}, {}),
        ("robots[0].v_max", {"model": "drone", "v_max": 1e300}, {}),
        ("robots[0].wheelbase", {"model": "car", "wheelbase": 1e300}, {}),
        ("robots[0].wheelbase", {"model": "car", "wheelbase": 1e-300}, {}),
        ("robots[0].steer_max", {"model": "car", "steer_max": 1e-300}, {}),
        ("robots[0].steer_rate_max", {"model": "car", "steer_rate_max": 1e300}, {}),
        ("controller.wn", {"model": "drone"}, {"controller": {"wn": 1e-3}}),
        ("controller.wn", {"model": "car"}, {"controller": {"wn": 500.0}}),
    ],
)
def test_conflicts_between_keys_name_the_files_own_key(key, robot, top, tmp_path, capsys):
    # rules between keys (a robot's speed and the tracker's, a model's parameters and
    # the range its controller can be designed in) name the key of the file, not a part's
    doc = copy.deepcopy(BASE)
    doc["robots"][0].update(robot)
    for table, values in top.items():
        doc.setdefault(table, {}).update(values)
    path, out = tmp_path / "bad.toml", tmp_path / "out"
    path.write_text(to_toml(doc))
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and captured.out == "", captured.err
    assert lines[0].startswith(f"perimctl simulate: error: {path}: {key}: must be "), lines[0]
    assert "tracker." not in lines[0] and "spacing.max_change" not in lines[0]
    assert not out.exists()


@pytest.mark.parametrize(
    ("key", "value", "bound"),
    [
        ("margin", 1e300, "(0, 1e+06]"),
        ("lookahead", 1e300, "(0, 1e+06]"),
        ("replan_distance", 1e7, "(0, 1e+06]"),
        ("recheck_interval", 1e300, "(0, 1e+09]"),
        ("tolerance", 1e300, "(0, 1e+06]"),
    ],
)
def test_planner_keys_have_finite_bounds(key, value, bound, tmp_path, capsys):
    # a margin of 1e300 m ran (shapely's buffer overflowed, 8 lines of warnings) and the
    # other keys were accepted at any size
    doc = copy.deepcopy(BASE)
    doc["navigation"] = {"transit": "hazard_aware", "planner": {key: value}}
    path, out = tmp_path / "bad.toml", tmp_path / "out"
    path.write_text(to_toml(doc))
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0] == (f"perimctl simulate: error: {path}: navigation.planner.{key}: "
                        f"must be in {bound}, got {value:g}")  # fmt: skip
    assert not out.exists()


@pytest.mark.parametrize(
    ("radii", "message"),
    [
        # each robot's own radius: the pair is named by the file's keys (was "robots:
        # team.poses: robots a and b start 4 m apart, closer than 2 radii")
        (
            (3.9, 0.0),
            "robots[1].pose: starts 4 m from robots[0] ('a'), closer than "
            "robots[0].radius + robot.radius = 4.1 m",
        ),
        (
            (1.5, 2.6),
            "robots[1].pose: starts 4 m from robots[0] ('a'), closer than "
            "robots[0].radius + robots[1].radius = 4.1 m",
        ),
        ((1e300, 0.0), "robots[0].radius: must be in [0, 1e+06], got 1e+300"),
    ],
)
def test_start_discs_are_checked_with_each_robots_own_radius(radii, message, tmp_path, capsys):
    doc = copy.deepcopy(BASE)
    doc["robots"] = [{"name": "a", "pose": [0.0, -4.0, 0.0], "model": "drone"},
                     {"name": "b", "pose": [0.0, -8.0, 0.0], "model": "drone"}]  # fmt: skip
    for robot, r in zip(doc["robots"], radii, strict=True):
        if r:
            robot["radius"] = r
    path, out = tmp_path / "bad.toml", tmp_path / "out"
    path.write_text(to_toml(doc))
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [f"perimctl simulate: error: {path}: {message}"]
    assert not out.exists()
