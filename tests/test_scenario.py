"""Scenario files (validation and I/O): every key is read with its default, every bad input is
one precise line."""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.sim.scenario import FORMAT, SCENARIO_KEYS

GOOD = textwrap.dedent(
    """\
    # A test scenario.
    # Second line of the description.

    [simulation]
    duration = 10.0
    dt = 0.1
    seed = 3
    snapshot_interval = 2.0

    [robot]
    v_max = 0.5
    w_max = 0.4
    radius = 0.25
    fov_radius = 1.5

    [controller]
    xi = 0.6
    wn = 1.2
    reference_speed = 0.3
    vd_min = 0.05

    [perimeter]
    degree = 5
    n_calculated = 200
    merge_distance = 0.4
    split_delta = 1.5

    [[robots]]
    name = "red"
    colour = "red"
    pose = [4.0, 0.0, 0.0]

    [[robots]]
    name = "blue"
    colour = "blue"
    pose = [-4.0, 0.0, 3.14]

    [[perimeters]]
    name = "A"
    shape = { kind = "circle", radius = 2.0, n = 30 }

    [[perimeters]]
    name = "B"
    samples = [[12.5, 0.0], [12.165, 1.25], [11.25, 2.165], [10.0, 2.5], [8.75, 2.165],
               [7.835, 1.25], [7.5, 0.0], [7.835, -1.25], [8.75, -2.165], [10.0, -2.5],
               [11.25, -2.165], [12.165, -1.25]]
    """
)


def _square(cx, cy, half, n_side=8):
    t = np.linspace(-half, half, n_side, endpoint=False)
    pts = np.concatenate(
        [
            np.c_[t, np.full_like(t, -half)],
            np.c_[np.full_like(t, half), t],
            np.c_[-t, np.full_like(t, half)],
            np.c_[np.full_like(t, -half), -t],
        ]
    )
    return pts + np.array([cx, cy])


def test_good_file_reads_every_key():
    sc = pc.scenario_from_toml(GOOD, source="good.toml")
    assert sc.name == "good"
    assert sc.description.splitlines() == ["A test scenario.", "Second line of the description."]
    assert sc.simulation == pc.SimulationSettings(10.0, 0.1, 3, 2.0)
    assert sc.simulation.n_steps == 100
    assert sc.robot == pc.RobotSettings(0.5, 0.4, 0.25, 1.5)
    assert sc.controller == pc.ControllerSettings(0.6, 1.2, 0.3, 0.05, "corrected")
    # lambda defaults to the field-of-view disc
    assert sc.perimeter == pc.PerimeterSettings(5, 200, 0.4, 1.5, math.pi * 1.5**2)
    assert sc.robot_names == ("red", "blue")
    assert_allclose(sc.start_poses, [[4, 0, 0], [-4, 0, 3.14]])
    a, b = sc.perimeters
    assert a.shape == pc.ModelSpec("circle", (("radius", 2.0), ("n", 30)))
    assert_allclose(np.hypot(*a.samples.T), 2.0, atol=1e-12)
    assert b.shape is None and b.samples.shape == (12, 2)
    assert not a.samples.flags.writeable


def test_defaults_when_tables_are_missing():
    text = """
    [[robots]]
    pose = [5.0, 0.0, 0.0]
    [[perimeters]]
    shape = { kind = "circle", radius = 2.0, n = 40 }
    """
    sc = pc.scenario_from_toml(textwrap.dedent(text), source="min.toml")
    assert sc.simulation == pc.SimulationSettings()
    assert sc.robot == pc.RobotSettings()
    assert sc.robot.w_max == pytest.approx(math.pi / 8)
    assert sc.controller == pc.ControllerSettings()
    assert sc.perimeter.degree == 20 and sc.perimeter.n_calculated == 1000
    assert sc.perimeter.fov_area == pytest.approx(math.pi)
    assert sc.robots[0].name == "robot0" and sc.robots[0].colour == "C0"
    assert sc.perimeters[0].name == "P0" and sc.perimeters[0].motion == ()


def test_every_documented_key_is_known():
    tables = {
        "simulation": pc.SimulationSettings,
        "robot": pc.RobotSettings,
        "controller": pc.ControllerSettings,
        "perimeter": pc.PerimeterSettings,
    }
    documented = {k for k, *_ in SCENARIO_KEYS}
    for table, cls in tables.items():
        for f in dataclasses.fields(cls):
            if f.name != "params":  # (the keys of the part the table names)
                assert f"{table}.{f.name}" in documented


@pytest.mark.parametrize("name", sorted(pc.list_scenarios()))
def test_builtins_load_and_describe_themselves(name):
    sc = pc.load_scenario(name)
    assert sc.name == name
    assert sc.description
    # the listing is the description's first whole sentence, its lines joined
    listed = pc.list_scenarios()[name]
    assert " ".join(sc.description.split()).startswith(listed)
    assert listed.endswith((".", ")"))


def test_load_from_path(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(GOOD)
    sc = pc.load_scenario(p)
    assert sc.name == "mine" and sc.source == str(p)


def _with(edit: str, drop: str | None = None) -> str:
    """GOOD with one line replaced (``drop`` -> ``edit``) or ``edit`` appended."""
    if drop is None:
        return GOOD + "\n" + textwrap.dedent(edit)
    assert drop in GOOD
    return GOOD.replace(drop, edit)


BAD = [
    ("unknown top", _with("[extra]\na = 1\n"), r"^bad\.toml: extra: unknown key"),
    ("unknown key", _with("gravity = 9.8", "seed = 3"), r"simulation\.gravity: unknown key"),
    ("dt zero", _with("dt = 0.0", "dt = 0.1"), r"simulation\.dt: must be > 0, got 0"),
    ("dt negative", _with("dt = -0.1", "dt = 0.1"), r"simulation\.dt: must be > 0"),
    ("dt type", _with('dt = "fast"', "dt = 0.1"), r"simulation\.dt: must be a number, got string"),
    ("seed type", _with("seed = 1.5", "seed = 3"), r"simulation\.seed: must be an integer"),
    (
        "v_max zero",
        _with("v_max = 0", "v_max = 0.5"),
        r"robot\.v_max: must be in \(0, 1000\], got 0",
    ),
    (
        "w_max neg",
        _with("w_max = -1.0", "w_max = 0.4"),
        r"robot\.w_max: must be in \(0, 1000\], got -1",
    ),
    (
        "radius",
        _with("radius = 0.0", "radius = 0.25"),
        r"robot\.radius: must be in \(0, 1e\+06\], got 0",
    ),
    ("xi", _with("xi = 1.5", "xi = 0.6"), r"controller\.xi: must be in \(0, 1\)"),
    (
        "speed above v_max",
        _with("reference_speed = 0.6", "reference_speed = 0.3"),
        r"controller\.reference_speed: 0\.6 m/s must be below robot\.v_max",
    ),
    (
        "wn too low",
        _with("wn = 0.1", "wn = 1.2"),
        r"controller\.wn: 0\.1 rad/s is not above the largest \|w_d\| = 0\.15",
    ),
    ("form", _with('form = "magic"', "vd_min = 0.05"), r"controller\.form: must be one of"),
    ("degree", _with("degree = 2", "degree = 5"), r"perimeter\.degree: must be >= 3"),
    (
        "merge above split",
        _with("merge_distance = 1.6", "merge_distance = 0.4"),
        r"perimeter\.merge_distance: 1\.6 m exceeds split_delta = 1\.5 m",
    ),
    (
        "update faster than dt",
        _with("split_delta = 1.5\nupdate_interval = 0.01", "split_delta = 1.5"),
        r"perimeter\.update_interval: 0\.01 s is shorter than simulation\.dt",
    ),
    (
        "pose length",
        _with("pose = [-4.0, 0.0]", "pose = [-4.0, 0.0, 3.14]"),
        r"robots\[1\]\.pose: must have 3 numbers, got 2",
    ),
    (
        "pose type",
        _with('pose = [-4.0, "x", 0.0]', "pose = [-4.0, 0.0, 3.14]"),
        r"robots\[1\]\.pose\[1\]: must be a number",
    ),
    (
        "robot unknown key",
        _with('name = "blue"\nspeed = 2', 'name = "blue"'),
        r"robots\[1\]\.speed: unknown key",
    ),
    (
        "overlapping poses",
        _with("pose = [4.3, 0.1, 3.14]", "pose = [-4.0, 0.0, 3.14]"),
        r"robots\[1\]\.pose: starts 0\.316 m from robots\[0\] \('red'\), closer than "
        r"2 \* robot\.radius = 0\.5 m",
    ),
    ("dup robot", _with('name = "red"', 'name = "blue"'), r"robots\[1\]\.name: duplicate"),
    ("bad colour", _with('colour = "blu"', 'colour = "blue"'), r"robots\[1\]\.colour: 'blu' is"),
    (
        "too few samples",
        _with("n = 4 }", "n = 30 }"),
        r"perimeters\[0\]\.shape: has 4 samples; degree 5 needs at least 6",
    ),
    (
        "unknown shape",
        _with('kind = "blob"', 'kind = "circle"'),
        r"perimeters\[0\]\.shape\.kind: must be one of 'circle', .*, got 'blob'",
    ),
    (
        "shape param",
        _with("radius = -2.0", "radius = 2.0"),
        r"perimeters\[0\]\.shape\.radius: must be in \(0, 1e\+06\], got -2$",
    ),
    (
        "self intersecting",
        _with(
            "[[12.5, 0.0], [11.25, 2.165], [12.165, 1.25],",
            "[[12.5, 0.0], [12.165, 1.25], [11.25, 2.165],",
        ),
        r"perimeters\[1\]\.samples: the sample polygon is self-intersecting",
    ),
    (
        "duplicate sample",
        _with(
            "[[12.5, 0.0], [12.5, 0.0], [11.25, 2.165],",
            "[[12.5, 0.0], [12.165, 1.25], [11.25, 2.165],",
        ),
        r"perimeters\[1\]\.samples: samples 0 and 1 are repeated",
    ),
    (
        "both samples and shape",
        _with('name = "B"\nshape = { kind = "circle" }', 'name = "B"'),
        r"perimeters\[1\]: give exactly one of samples or shape",
    ),
    (
        "perimeter inside another",
        _with('[[perimeters]]\nname = "C"\nshape = { kind = "circle", radius = 0.5, n = 30 }\n'),
        r"perimeters\[2\]: lies totally inside perimeter 'A' \(perimeters\[0\]\); no perimeter "
        r"may lie inside another \(Sec\. 3\.1\.1\)$",
    ),
    ("no robots", GOOD.split("[[robots]]")[0], r"robots: missing"),
    ("toml syntax", GOOD + "\n[simulation\n", r"^bad\.toml: invalid TOML: "),
]


@pytest.mark.parametrize("label,text,pattern", BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_raise_one_precise_line(label, text, pattern):
    with pytest.raises(pc.ScenarioError, match=pattern) as exc:
        pc.scenario_from_toml(text, source="bad.toml")
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith("bad.toml")
    assert isinstance(exc.value, pc.InputError)


def test_unknown_builtin_lists_the_builtins():
    with pytest.raises(pc.ScenarioError, match=r"no_such: no such built-in.*single_circle"):
        pc.load_scenario("no_such")


def test_missing_file():
    with pytest.raises(pc.ScenarioError, match=r"nope\.toml: no such scenario file"):
        pc.load_scenario("nope.toml")


def test_overrides_are_validated():
    sc = pc.scenario_from_toml(GOOD, source="good.toml")
    assert sc.with_overrides(seed=9).simulation.seed == 9
    assert sc.with_overrides(duration=2.5).simulation.n_steps == 25
    with pytest.raises(pc.ScenarioError, match=r"--duration: must be in \(0, 1e\+09\]"):
        sc.with_overrides(duration=-1.0)
    with pytest.raises(pc.ScenarioError, match=r"--seed: must be >= 0"):
        sc.with_overrides(seed=-1)


def test_square_samples_are_accepted_and_nesting_checks_polygons():
    # two disjoint squares are fine; a square inside the other is rejected
    outer, inner, far = _square(0, 0, 3), _square(0, 0, 1), _square(10, 0, 1)

    def doc(b):
        return {
            "perimeter": {"degree": 3, "n_calculated": 100, "split_delta": 1.0},
            "robots": [{"pose": [5.0, 5.0, 0.0]}],
            "perimeters": [{"samples": outer.tolist()}, {"samples": b.tolist()}],
        }

    sc = pc.scenario_from_dict(doc(far), source="sq.toml", check_paths=False)
    assert len(sc.perimeters) == 2
    with pytest.raises(
        pc.ScenarioError,
        match=r"perimeters\[1\]: lies totally inside perimeter 'P0' \(perimeters\[0\]\)",
    ):
        pc.scenario_from_dict(doc(inner), source="sq.toml", check_paths=False)


def test_documented_navigation_defaults_match_the_tracker():
    import dataclasses

    doc = {k: d for k, _, d, _ in SCENARIO_KEYS}
    cfg = pc.TrackerConfig()
    for f in dataclasses.fields(cfg):
        key = f"navigation.{f.name}"
        if key in doc and isinstance(getattr(cfg, f.name), float):
            assert float(doc[key]) == getattr(cfg, f.name), key


def test_shape_kinds_exclude_the_callable_generator():
    text = GOOD.replace('kind = "circle"', 'kind = "radial_shape"')
    msg = r"shape\.kind: must be one of 'circle', .*, got 'radial_shape'$"
    with pytest.raises(pc.ScenarioError, match=msg):
        pc.scenario_from_toml(text, source="x.toml")


@pytest.mark.parametrize(
    "motion,pattern",
    [
        ('{ kind = "spin" }', r"motion\.kind: must be one of 'static', .*, got 'spin'"),
        ('{ kind = "radial", speed = 1.0 }', r"perimeters\[0\]\.motion\.speed: unknown key"),
        ('{ kind = "radial", rate = 0.1, center = [1.0] }', r"motion\.center: must have 2"),
        ('{ kind = "morph", start = 0.0, end = 1.0 }', r"perimeters\[0\]\.motion\.target: missing"),
        ('[{ kind = "noise", sigma = 0.01 }, { kind = "blob" }]', r"motion\[1\]\.kind: must be"),
    ],
)
def test_bad_motion_tables(motion, pattern):
    text = GOOD.replace(
        'shape = { kind = "circle", radius = 2.0, n = 30 }',
        f'shape = {{ kind = "circle", radius = 2.0, n = 30 }}\nmotion = {motion}',
    )
    with pytest.raises(pc.ScenarioError, match=pattern):
        pc.scenario_from_toml(text, source="m.toml")


def test_every_motion_kind_builds():
    from perimctl.sim.scenario import build_motion

    text = GOOD.replace(
        'shape = { kind = "circle", radius = 2.0, n = 30 }',
        'shape = { kind = "circle", radius = 2.0, n = 30 }\nmotion = ['
        '{ kind = "static" }, { kind = "random_walk", speed = 0.02 }, '
        '{ kind = "radial", rate = 0.01, center = [0.0, 0.0], stop = 5.0 }, '
        '{ kind = "morph", target = { kind = "star", n = 50, inner = 1.5, outer = 2.5 }, '
        'start = 0.0, end = 10.0 }, { kind = "noise", sigma = 0.01 }, '
        '{ kind = "pinch", speed = 0.05 }]',
    )
    sc = pc.scenario_from_toml(text, source="m.toml")
    kinds = [m.kind for m in sc.perimeters[0].motion]
    assert kinds == ["static", "random_walk", "radial", "morph", "noise", "pinch"]
    model = build_motion(sc.perimeters[0].motion)
    assert isinstance(model, pc.ComposedMotion) and len(model.models) == 6


@settings(max_examples=30, deadline=None)
@given(
    xy=st.lists(
        st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=2, max_size=8, unique=True
    )
)
def test_overlap_check_flags_exactly_the_close_pairs(xy):
    """A team loads iff no two start positions are closer than 2 radii (brute force)."""
    pts = np.array(xy)
    d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    close = (d < 0.4) & ~np.eye(len(pts), dtype=bool)
    doc = {
        "robots": [{"pose": [x, y, 0.0]} for x, y in xy],
        "perimeters": [{"shape": {"kind": "circle", "radius": 1.0, "n": 30, "center": [60, 60]}}],
    }
    if close.any():
        with pytest.raises(pc.ScenarioError, match=r"robots\[(\d+)\]\.pose: starts"):
            pc.scenario_from_dict(doc, source="h.toml", check_paths=False)
    else:
        assert len(pc.scenario_from_dict(doc, source="h.toml", check_paths=False).robots) == len(xy)


# --------------------------------------------------------------------------- format version


def test_a_file_without_format_is_version_1():
    sc = pc.scenario_from_toml(GOOD, source="old.toml")
    assert sc.format == "perimctl-scenario/1" == FORMAT


def test_the_format_key_is_read():
    sc = pc.scenario_from_toml('format = "perimctl-scenario/1"\n' + GOOD, source="v1.toml")
    assert sc.format == FORMAT
    assert sc.description == ""  # the description is the *leading* comment block


@pytest.mark.parametrize(
    "value,shown",
    [('"perimctl-scenario/2"', "string 'perimctl-scenario/2'"), ("1", "int 1"), ('"v1"', "string")],
)
def test_any_other_format_is_an_error_naming_format(value, shown):
    text = GOOD.replace("[simulation]", f"format = {value}\n[simulation]", 1)
    pattern = rf"^v\.toml: format: must be 'perimctl-scenario/1' \(or absent\), got {shown}"
    with pytest.raises(pc.ScenarioError, match=pattern):
        pc.scenario_from_toml(text, source="v.toml")


def test_an_unknown_format_is_reported_before_unknown_keys():
    text = GOOD.replace("[simulation]", 'format = "perimctl-scenario/9"\n[simulation]', 1)
    with pytest.raises(pc.ScenarioError, match=r"format: must be"):
        pc.scenario_from_toml(text + "\n[new_table]\nx = 1\n", source="v.toml")


@pytest.mark.parametrize("name", sorted(pc.list_scenarios()))
def test_builtins_declare_the_format_after_their_description(name):
    from perimctl.sim.scenario.files import builtin_dir

    lines = (builtin_dir() / f"{name}.toml").read_text(encoding="utf-8").splitlines()
    first_key = next(s for s in lines if s.strip() and not s.startswith("#"))
    assert first_key == 'format = "perimctl-scenario/1"'
    assert pc.load_scenario(name).format == FORMAT


# --------------------------------------------------------------------------- allocation names


@pytest.mark.parametrize("key", ["team", "swap_team"])
@pytest.mark.parametrize("value", ["multiply", "divide", "printed", "shared"])
def test_allocation_team_names_and_aliases_pass_through_unchanged(key, value):
    sc = pc.scenario_from_toml(_with(f'[allocation]\n{key} = "{value}"\n'), source="a.toml")
    assert getattr(sc.allocation, key) == value


def test_allocation_defaults_keep_their_meaning():
    a = pc.AllocationSettings()
    # one convention for allocation and swaps (the per-robot share), Algorithm 5's phase two
    # as printed, Eq. 3.27 as printed
    assert (a.team, a.swap_team) == ("shared", "shared")  # = divide, divide
    assert (a.phase_two, a.unvisited) == ("frozen", "everywhere")


def test_an_unknown_team_lists_the_names_and_aliases():
    with pytest.raises(
        pc.ScenarioError,
        match=r"allocation\.team: must be one of multiply, divide, printed, shared, got 'many'",
    ):
        pc.scenario_from_toml(_with('[allocation]\nteam = "many"\n'), source="a.toml")


# --------------------------------------------------------------------------- shared sample checks


@pytest.mark.parametrize(
    "samples,pattern",
    [
        ("[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]", r"has 4 samples; degree 5 needs"),
        ("[[1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]",
         r"all samples coincide"),
        ("[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 3.0], [0.0, 2.0], [0.0, 1.0], [0.0, 0.0]]",
         r"samples 0 and 6 are repeated"),
        ("[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0], [-1.0, 1.0], [-1.0, 0.5]]",
         r"the sample polygon is self-intersecting"),
    ],
)  # fmt: skip
def test_sample_checks_are_those_of_the_perimeter_package(samples, pattern):
    """The scenario reports validate_samples' own problem at the key path."""
    text = GOOD.split("[[perimeters]]")[0] + f"[[perimeters]]\nsamples = {samples}\n"
    with pytest.raises(pc.ScenarioError, match=r"^s\.toml: perimeters\[0\]\.samples: " + pattern):
        pc.scenario_from_toml(text, source="s.toml")


def test_a_fitted_curve_that_self_intersects_is_reported_at_its_perimeter(looping_box_ring):
    """Simple samples whose degree-20 curve loops: the perimeter set's check, at the key path."""
    doc = {
        "robots": [{"pose": [0.0, -8.0, 0.0]}],
        "perimeters": [{"shape": {"kind": "circle", "radius": 1.0, "n": 30, "center": [20, 0]}},
                       {"samples": looping_box_ring.tolist()}],
    }  # fmt: skip
    with pytest.raises(pc.ScenarioError, match=r"^f\.toml: perimeters\[1\]: its degree-20 curve"):
        pc.scenario_from_dict(doc, source="f.toml", check_paths=False)
    doc["perimeter"] = {"degree": 3}  # the cubic interpolant of the same samples is simple
    assert len(pc.scenario_from_dict(doc, source="f.toml", check_paths=False).perimeters) == 2


def test_validation_fits_the_initial_perimeters_once():
    sc = pc.scenario_from_toml(GOOD, source="good.toml", check_paths=False)
    assert "initial_perimeters" in sc.__dict__  # fitted while checking containment
    assert [p.name for p in sc.initial_perimeters] == ["A", "B"]
    assert sc.with_overrides(seed=1).initial_perimeters is sc.initial_perimeters


@pytest.mark.parametrize("inner_first", [False, True])
def test_a_nested_perimeter_is_named_with_the_key_path_of_the_outer_one(inner_first):
    """Containment is the perimeter package's test on the fitted curves, either file order."""
    outer = {"name": "big", "shape": {"kind": "circle", "radius": 3.0, "n": 40}}
    inner = {"name": "small", "shape": {"kind": "circle", "radius": 1.0, "n": 30}}
    perims = [inner, outer] if inner_first else [outer, inner]
    doc = {"robots": [{"pose": [0.0, -6.0, 0.0]}], "perimeters": perims}
    i, j = (0, 1) if inner_first else (1, 0)
    pattern = (
        rf"^n\.toml: perimeters\[{i}\]: lies totally inside perimeter 'big' \(perimeters\[{j}\]\)"
    )
    with pytest.raises(pc.ScenarioError, match=pattern):
        pc.scenario_from_dict(doc, source="n.toml", check_paths=False)
    inner["shape"]["center"] = [10.0, 0.0]  # moved out: accepted
    assert len(pc.scenario_from_dict(doc, source="n.toml", check_paths=False).perimeters) == 2


def test_new_team_names_run_exactly_like_the_thesis_names():
    """multiply = printed and divide = shared through the simulator (the names pass through)."""
    from perimctl.sim.scenario.files import builtin_dir

    text = (builtin_dir() / "exp4_merge.toml").read_text(encoding="utf-8")
    runs = {}
    for team in ("printed", "multiply", "shared", "divide"):
        # phase two updating N after every robot, where the convention matters
        edited = text.replace('\nteam = "printed"', f'\nteam = "{team}"', 1).replace(
            'phase_two = "frozen"', 'phase_two = "sequential"', 1
        )
        assert edited.count(f'\nteam = "{team}"') == 1 and "sequential" in edited
        sc = pc.scenario_from_toml(edited, source="t.toml").with_overrides(duration=1.0)
        res = pc.World.from_scenario(sc).run()
        runs[team] = ([res.perimeter_ids[a] for a in res.assigned[-1]], res.poses)
    for new, old in (("multiply", "printed"), ("divide", "shared")):
        assert runs[new][0] == runs[old][0]
        np.testing.assert_array_equal(runs[new][1], runs[old][1])
    # the convention matters in this scene: 3 + 1 robots (printed) vs 2 + 2 (shared)
    assert sorted(runs["printed"][0]) != sorted(runs["shared"][0])


def test_a_builtin_name_wins_over_a_same_named_local_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "single_circle").mkdir()
    assert pc.load_scenario("single_circle").source == "single_circle.toml"
    with pytest.raises(pc.ScenarioError, match=r"^\./single_circle: is a directory"):
        pc.load_scenario("./single_circle")


def test_a_byte_order_mark_is_not_invalid_toml(tmp_path):
    path = tmp_path / "bom.toml"
    text = (
        "[[robots]]\npose = [0.0, -4.0, 0.0]\n"
        '[[perimeters]]\nshape = {kind = "circle", radius = 2.0, n = 40}\n'
    )
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert len(pc.load_scenario(path).robots) == 1
    assert len(pc.scenario_from_toml("\ufeff" + text).robots) == 1


@pytest.mark.parametrize(
    ("perimeters", "message"),
    [
        (
            [{"shape": {"kind": "circle", "radius": 10.0, "n": 100}}],
            r"perimeters\[0\]\.shape: samples \d+ and \d+ are 0\.628 m apart, more than "
            r"perimeter\.split_delta = 0\.5 m: .*use n >= 127",
        ),
        (
            [{"samples": [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]] * 1}],
            r"perimeters\[0\]\.samples: samples 0 and 1 are 2 m apart",
        ),
        (
            [
                {"shape": {"kind": "circle", "radius": 2.0, "n": 40}},
                {"shape": {"kind": "circle", "radius": 2.0, "n": 40, "center": [3.0, 0.0]}},
            ],
            r"perimeters\[1\]: overlaps perimeter 'P0' \(perimeters\[0\]\), within "
            r"perimeter\.merge_distance = 0\.5 m",
        ),
        (
            [
                {"shape": {"kind": "circle", "radius": 2.0, "n": 40}},
                {"shape": {"kind": "circle", "radius": 2.0, "n": 40, "center": [4.3, 0.0]}},
            ],
            r"perimeters\[1\]: lies 0\.3 m from perimeter 'P0'",
        ),
    ],
)
def test_initial_perimeters_are_checked_against_the_split_and_merge_rules(perimeters, message):
    doc = {
        "perimeter": {"degree": 3},
        "robots": [{"pose": [0.0, -14.0, 0.0]}],
        "perimeters": perimeters,
    }
    with pytest.raises(pc.ScenarioError, match=message):
        pc.scenario_from_dict(doc, source="x.toml", check_paths=False)


def test_a_sharp_shape_error_names_the_shape_the_controller_and_the_fixes():
    doc = {"robots": [{"pose": [0.0, -14.0, 0.0]}], "perimeters": [{"shape": {"kind": "dumbbell"}}]}
    with pytest.raises(pc.ScenarioError) as err:
        pc.scenario_from_dict(doc, source="x.toml")
    msg = str(err.value)
    assert msg.startswith("x.toml: controller.wn: 1 rad/s is not above the largest |w_d| = ")
    for part in ("perimeters[0].shape", "curvature", "controller.reference_speed = 0.3 m/s",
                 "raise controller.wn above", "lower controller.reference_speed below",
                 "larger or smoother"):  # fmt: skip
        assert part in msg, part
    k = float(msg.split("curvature ")[1].split()[0])
    wd = float(msg.split("|w_d| = ")[1].split()[0])
    assert wd == pytest.approx(0.3 * k, rel=1e-2)


@pytest.mark.parametrize("data", [[1, 2, 3], "format", None, 3.0])
def test_scenario_from_dict_refuses_a_document_that_is_not_a_mapping(data):
    with pytest.raises(pc.ScenarioError, match=r"^x\.toml: must be a table of keys"):
        pc.scenario_from_dict(data, source="x.toml")
