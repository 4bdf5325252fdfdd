"""Bridge configuration files: defaults, and one-line errors (exit 2) for bad files."""

from __future__ import annotations

import pytest

from perimctl.bridge import BridgeConfigError, bridge_config_from_toml
from perimctl.cli import main

GOOD = """# ok
[bridge]
rate = 10.0
odom_timeout = 0.3
domain_id = 7
[[robots]]
name = "red"
odom = "/tb3_0/odom"
[[robots]]
name = "blue"
[[perimeters]]
name = "leak"
topic = "/sensors/leak_boundary"
[perimeter]
degree = 5
[controller]
xi = 0.8
"""


def test_defaults_and_overrides():
    cfg = bridge_config_from_toml(GOOD, source="good.toml")
    assert cfg.dt == pytest.approx(0.1) and cfg.odom_timeout == 0.3 and cfg.domain_id == 7
    assert [r.odom for r in cfg.robots] == ["/tb3_0/odom", "/blue/odom"]
    assert [r.cmd_vel for r in cfg.robots] == ["/red/cmd_vel", "/blue/cmd_vel"]
    assert cfg.perimeters[0].topic == "/sensors/leak_boundary"
    assert cfg.settings.perimeter.degree == 5 and cfg.settings.controller.xi == 0.8
    assert cfg.settings.simulation.dt == pytest.approx(0.1)


BAD = [
    ("unknown key", GOOD.replace("rate = 10.0", "rat = 10.0"), "bridge.rat: unknown key"),
    ("unknown table", GOOD + "[extra]\nx = 1\n", "extra: unknown key"),
    (
        "unknown robot key",
        GOOD.replace('odom = "/tb3_0/odom"', 'odometry = "/x"'),
        "robots[0].odometry: unknown key",
    ),
    ("unknown scenario key", GOOD.replace("xi = 0.8", "zeta = 0.8"), "controller.zeta"),
    (
        "missing topic",
        GOOD.replace('topic = "/sensors/leak_boundary"', 'topic = ""'),
        "perimeters[0].topic: missing topic",
    ),
    ("no perimeter", GOOD.split("[[perimeters]]")[0], "perimeters: missing"),
    ("no robot", "[[perimeters]]\nname = 'A'\n", "robots: missing"),
    ("relative topic", GOOD.replace('"/tb3_0/odom"', '"tb3_0/odom"'), "robots[0].odom"),
    ("negative rate", GOOD.replace("rate = 10.0", "rate = -10.0"), "bridge.rate: must be > 0"),
    (
        "zero timeout",
        GOOD.replace("odom_timeout = 0.3", "odom_timeout = 0"),
        "bridge.odom_timeout: must be > 0",
    ),
    ("bad domain", GOOD.replace("domain_id = 7", "domain_id = 300"), "bridge.domain_id"),
    (
        "same topic twice",
        GOOD.replace('odom = "/tb3_0/odom"', 'odom = "/blue/odom"'),
        "is used twice",
    ),
    ("same robot twice", GOOD.replace('name = "blue"', 'name = "red"'), "robot name 'red'"),
    ("bad scenario value", GOOD.replace("xi = 0.8", "xi = 1.5"), "controller.xi"),
    ("invalid toml", "[bridge\n", "invalid TOML"),
    # the pipeline's step comes from the rate: a cross-key rule names it, never the
    # simulation.dt the file does not have
    (
        "rate slower than the updates",
        GOOD.replace("rate = 10.0", "rate = 0.01"),
        "perimeter.update_interval: 0.25 s is shorter than the step 1 / bridge.rate = 100 s",
    ),
]


@pytest.mark.parametrize(("case", "text", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_config_one_line_exit_2(tmp_path, capsys, case, text, message):
    with pytest.raises(BridgeConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        bridge_config_from_toml(text, source="x.toml")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["bridge", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err and str(path) in err, err


def test_missing_file_exit_2(tmp_path, capsys):
    assert main(["bridge", str(tmp_path / "nope.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_the_guide_example_is_valid():
    import re
    from pathlib import Path

    section = (Path(__file__).parents[1] / "docs" / "guide" / "bridge.md").read_text()
    block = re.search(r"```toml\n(.*?)```", section, flags=re.S).group(1)
    cfg = bridge_config_from_toml(block, source="bridge.md")
    assert cfg.robot_names == ("tb3_0", "tb3_1")
    assert cfg.robots[1].odom == "/tb3_1/odometry/filtered"
    assert cfg.settings.controller.reference_speed == 0.2
