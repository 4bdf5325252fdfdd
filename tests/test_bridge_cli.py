"""``perimctl bridge`` and ``perimctl bridge-play`` on the command line.

``--loopback`` sets the loopback-only Cyclone DDS configuration before the command creates
its participant (checked in this process with a stand-in where the participant would be
created), refuses another ``CYCLONEDDS_URI`` in one line with exit code 2, and the two
commands, each started with ``--loopback`` as the bridge guide says, drive one robot of a
built-in scenario around their circle with the tracking errors in the bridge's status lines.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from perimctl.bridge.localhost import free_domain_id, loopback_uri, use_loopback
from perimctl.cli import main
from perimctl.errors import InputError

# two robots that start next to one circle, head-on (tracking from the first second)
BRIDGE = ["bridge", "collision_course", "--loopback"]
PLAY = ["bridge-play", "collision_course", "--loopback"]


class _Joined(Exception):
    """Raised by the stand-ins where the command would create its DDS participant."""


def _stand_ins(mp: pytest.MonkeyPatch, seen: list[str | None]) -> None:
    """Replace the node and the player (the participants' owners) by recorders."""
    import perimctl.bridge.node as node
    import perimctl.bridge.player as player

    class Recorder:
        def __init__(self, *args: object, **kwargs: object) -> None:
            seen.append(os.environ.get("CYCLONEDDS_URI"))
            raise _Joined

    mp.setattr(node, "BridgeNode", Recorder)
    mp.setattr(player, "RobotPlayer", Recorder)


def uri_at_join(argv: list[str], environ_uri: str | None = None) -> str | None:
    """``CYCLONEDDS_URI`` when ``perimctl ARGV`` creates its participant (this process's
    environment is restored afterwards); None if it never gets there."""
    pytest.importorskip("cyclonedds")
    seen: list[str | None] = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", "x")  # (recorded, so the variable is restored after)
        if environ_uri is None:
            mp.delenv("CYCLONEDDS_URI")
        else:
            mp.setenv("CYCLONEDDS_URI", environ_uri)
        _stand_ins(mp, seen)
        try:
            main(argv)
        except _Joined:
            pass
    return seen[0] if seen else None


def test_loopback_uri_keeps_dds_on_127_0_0_1():
    root = ET.fromstring(loopback_uri(max_participants=8))
    general, discovery = root.find("Domain/General"), root.find("Domain/Discovery")
    interfaces = general.findall("Interfaces/*")
    assert [(i.tag, i.attrib) for i in interfaces] == [
        ("NetworkInterface", {"address": "127.0.0.1"})
    ]
    assert general.findtext("AllowMulticast") == "false"
    assert [p.get("address") for p in discovery.findall("Peers/Peer")] == ["127.0.0.1"]
    assert discovery.findtext("ParticipantIndex") == "auto"
    assert discovery.findtext("MaxAutoParticipantIndex") == "8"


def test_use_loopback_sets_the_variable_or_refuses_another():
    env: dict[str, str] = {"CYCLONEDDS_URI": " "}  # empty or blank counts as unset
    use_loopback(env)
    assert env == {"CYCLONEDDS_URI": loopback_uri()}
    use_loopback(env)  # the loopback configuration itself is no conflict
    assert env == {"CYCLONEDDS_URI": loopback_uri()}
    other = {"CYCLONEDDS_URI": "<CycloneDDS>\n  <Domain/>\n" + "x" * 200 + "</CycloneDDS>"}
    with pytest.raises(InputError) as err:
        use_loopback(other)
    assert other["CYCLONEDDS_URI"].startswith("<CycloneDDS>\n")  # left as it was
    text = str(err.value)
    assert "\n" not in text and text.startswith("--loopback: CYCLONEDDS_URI is already set")
    assert "(<CycloneDDS> <Domain/> xxx" in text and "...)" in text and len(text) < 200


@pytest.mark.parametrize("argv", [BRIDGE, PLAY], ids=["bridge", "bridge-play"])
def test_flag_is_set_before_the_participant(argv):
    assert uri_at_join(argv) == loopback_uri()
    assert uri_at_join(argv, environ_uri=loopback_uri()) == loopback_uri()
    # without the flag the environment is the user's: unset stays unset, a file is kept
    assert uri_at_join(argv[:-1]) is None
    assert uri_at_join(argv[:-1], environ_uri="file:///etc/dds.xml") == "file:///etc/dds.xml"


@pytest.mark.parametrize("argv", [BRIDGE, PLAY], ids=["bridge", "bridge-play"])
def test_loopback_with_another_config_is_one_line_exit_2(argv, monkeypatch, capsys):
    monkeypatch.setenv("CYCLONEDDS_URI", "file:///etc/cyclonedds.xml")
    seen: list[str | None] = []
    try:
        _stand_ins(monkeypatch, seen)  # (if the refusal failed, nothing would join a graph)
    except ImportError:
        pass  # without Cyclone DDS there is no participant to guard against
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == (
        f"perimctl {argv[0]}: error: --loopback: CYCLONEDDS_URI is already set in the "
        "environment (file:///etc/cyclonedds.xml); unset it (env -u CYCLONEDDS_URI ...) or "
        "drop --loopback\n"
    )
    assert os.environ["CYCLONEDDS_URI"] == "file:///etc/cyclonedds.xml" and not seen


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["bridge-play", "{file}"], "bridge-play: error: SCENARIO: missing"),
        (
            ["bridge", "single_circle", "--status-every", "-1"],
            "--status-every: must be a finite number in [0, ",
        ),
        (["bridge", "exp7_drones"], "exp7_drones.toml: robots[0].model: the bridge drives"),
    ],
)
def test_bad_command_lines_are_one_line_exit_2(argv, message, capsys, tmp_path):
    cfg = tmp_path / "bridge.toml"
    cfg.write_text('[[robots]]\nname = "red"\n[[perimeters]]\nname = "circle"\n')
    assert main([a.format(file=cfg) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_bridge_and_player_commands_talk_over_loopback():
    """The two commands of the bridge guide, each with ``--loopback``, in a random domain."""
    for argv in (BRIDGE, PLAY):  # first: nothing these processes do can leave the machine
        assert uri_at_join(argv) == loopback_uri()
    env = {k: v for k, v in os.environ.items() if k != "CYCLONEDDS_URI"}
    env["OPENBLAS_NUM_THREADS"] = "1"
    domain = ["--domain", str(free_domain_id())]
    cmd = [sys.executable, "-m", "perimctl"]
    bridge = subprocess.Popen(
        [*cmd, *BRIDGE, *domain, "--duration", "60", "--idle-exit", "1", "--status-every", "0.25"],
        env=env, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        play = subprocess.run(
            [*cmd, *PLAY, *domain, "--duration", "3", "--wait", "40"],
            env=env, capture_output=True, text=True, timeout=90,
        )  # fmt: skip
        _, err = bridge.communicate(timeout=30)  # the odometry stopped: it exits by itself
    finally:
        if bridge.poll() is None:  # (only if it did not stop in time: the test then fails)
            bridge.kill()
            _, err = bridge.communicate()
    assert play.returncode == 0, play.stderr
    assert "DDS on 127.0.0.1 only" in play.stderr and "steps of 2 robots" in play.stderr
    assert bridge.returncode == 0, err
    assert "2 robots, 1 perimeter inputs, 20 Hz, DDS on 127.0.0.1 only" in err, err
    assert "allocation: red -> circle, blue -> circle" in err, err
    # status lines: the tracking errors while the robots play, '-' once they are stopped
    status = re.findall(r"tracking error red (-|\d\.\d\d m) blue (-|\d\.\d\d m)\n", err)
    tracked = [(float(r[:-2]), float(b[:-2])) for r, b in status if "-" not in (r, b)]
    assert len(tracked) >= 4 and max(tracked[0]) < 0.3, err  # started next to the circle
    assert max(max(e) for e in tracked) < 1.0, err  # (d_out: beyond it they would be in transit)
    assert status[-1] == ("-", "-"), err
    assert "robot red: odometry" in err and "stopped (zero command)" in err
