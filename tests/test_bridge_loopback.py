"""The live loop over DDS on 127.0.0.1: ``perimctl bridge`` against simulated unicycles.

A subprocess runs the bridge (as a user would, from the command line, with ``--loopback``);
this process plays two unicycles and the perimeter sensor over DDS
(:class:`perimctl.bridge.player.RobotPlayer`, configured by ``CYCLONEDDS_URI`` as a user
would without the flag), on the loopback interface only, without multicast and in a
random domain, so parallel runs do not meet. The robots must converge to and track the
circle as in the simulator (the bridge's status lines show it), and the robot whose
odometry stops must receive zero commands. Bounded: the bridge stops by itself
after ``--duration``, the player after its play time (and is killed after a timeout).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from test_bridge_cli import uri_at_join

import perimctl as pc
from perimctl.bridge import load_bridge_config
from perimctl.bridge.localhost import free_domain_id, loopback_uri
from perimctl.recording import read_mcap

SCENE = """# two robots converge to a circle and track it
[simulation]
duration = 10.0
dt = 0.05
[[robots]]
name = "red"
pose = [2.6, 0.0, 2.356]
[[robots]]
name = "blue"
pose = [-2.6, 0.0, -0.785]
[[perimeters]]
name = "circle"
shape = { kind = "circle", radius = 2.0, n = 40 }
"""

BRIDGE = """# the bridge for SCENE
[bridge]
rate = 20.0
odom_timeout = 0.5
domain_id = {domain}
[[robots]]
name = "red"
[[robots]]
name = "blue"
[[perimeters]]
name = "circle"
"""

PLAY, STOP = 9.0, 7.0  # play time, and when blue's odometry stops (s)


def _distance(poses: np.ndarray) -> np.ndarray:
    """Distance of each robot to the circle of radius 2 (independent of the pipeline)."""
    return np.abs(np.hypot(poses[..., 0], poses[..., 1]) - 2.0)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_uri())  # this process too: 127.0.0.1 only
        return _live(tmp_path_factory)


def _live(tmp_path_factory):
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    from perimctl.bridge.messages import MarkerArray, String, ros_topic
    from perimctl.bridge.node import valid_samples, writer_qos

    d = tmp_path_factory.mktemp("bridge")
    (d / "scene.toml").write_text(SCENE)
    cfg_path = d / "bridge.toml"
    cfg_path.write_text(BRIDGE.format(domain=free_domain_id()))
    cfg = load_bridge_config(cfg_path)
    mcap = d / "bridge.mcap"
    argv = ["bridge", str(cfg_path), "--duration", "60", "--idle-exit", "1.0", "--mcap", str(mcap),
            "--status-every", "0.5", "--loopback"]  # fmt: skip
    assert uri_at_join(argv) == loopback_uri()  # first: the bridge cannot leave the machine
    env = {k: v for k, v in os.environ.items() if k != "CYCLONEDDS_URI"}  # (the flag sets it)
    proc = subprocess.Popen(
        [sys.executable, "-m", "perimctl", *argv], env=env, stderr=subprocess.PIPE, text=True
    )
    try:
        from perimctl.bridge.player import RobotPlayer

        player = RobotPlayer(cfg, pc.load_scenario(d / "scene.toml"), odom_stop={"blue": STOP})
        dp, q = player.participant, writer_qos(100)  # (reliable, deep: keep every message)
        readers = {
            name: DataReader(dp, Topic(dp, ros_topic(topic), cls), qos=q)
            for name, topic, cls in [
                ("assignment", "/red/assignment", String),
                ("status", "/perimctl/status", String),
                ("markers", "/perimctl/perimeters", MarkerArray),
            ]
        }
        log = player.run(PLAY, wait_for_commands=40.0)
        topics = {k: valid_samples(r.take(N=1000)) for k, r in readers.items()}
        # the odometry has stopped: the bridge finds every robot stale and exits by itself
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:  # (only if it did not stop in time: the test then fails)
            proc.kill()
            _, err = proc.communicate()
    return log, err, proc.returncode, mcap, pc.load_scenario(d / "scene.toml"), topics


def test_bridge_exits_by_itself_and_reports(live):
    _, err, code, _, _, topics = live
    assert code == 0, err
    assert "robot blue: odometry" in err and "stopped (zero command)" in err, err
    assert "DDS on 127.0.0.1 only" in err.splitlines()[0], err
    # the status lines: both tracking errors, then red's alone once blue's odometry stopped
    status = re.findall(r"tracking error red (\d+\.\d\d m|-) blue (\d+\.\d\d m|-)\n", err)
    both = [i for i, (r, b) in enumerate(status) if "-" not in (r, b)]
    alone = [i for i, (r, b) in enumerate(status) if r != "-" and b == "-"]
    assert len(both) >= 8 and alone and alone[0] > both[-1], err
    # (converged; a robot whose odometry stopped keeps moving: its last error grows)
    assert sum(max(float(e[:-2]) for e in status[i]) < 0.05 for i in both) >= 2, err
    assert sum(float(status[i][0][:-2]) < 0.05 for i in alone) >= 2, err
    # status lines, assignments and fitted perimeters reach ordinary subscribers
    status = [m.data for m in topics["status"]]
    assert any(s.startswith("robot blue: odometry") for s in status), status
    assert {m.data for m in topics["assignment"]} == {"circle"}
    strip = [k for m in topics["markers"] for k in m.markers if k.type == 4]  # LINE_STRIP
    assert strip and {k.text for k in strip} == {"circle"}
    radii = np.hypot([p.x for p in strip[-1].points], [p.y for p in strip[-1].points])
    np.testing.assert_allclose(radii, 2.0, atol=0.02)  # the fitted circle of radius 2


def test_bridge_recording(live):
    mcap = live[3]
    rec = read_mcap(mcap)
    assert set(rec.robot_names) == {"red", "blue"}
    assert any("robot blue: odometry" in m for _, m in rec.events)
    assert len(json.loads(rec.metadata["segments"])) >= 2  # blue left: a new allocation
    assert np.isfinite(rec.poses).all() and len(rec.time) > 50


def test_robots_track_as_in_the_simulator(live):
    log, _, _, _, sc, _ = live
    sim = pc.World.from_scenario(sc).run(duration=PLAY)
    t0, t1 = 5.5, STOP  # converged, before the odometry stops
    live_d = _distance(log.poses[(log.time >= t0) & (log.time < t1)])
    sim_d = _distance(sim.poses[(sim.time >= t0) & (sim.time < t1)])
    print(f"distance to the circle over [{t0}, {t1}) s: live mean {live_d.mean(axis=0)}, "
          f"max {live_d.max(axis=0)}; simulated mean {sim_d.mean(axis=0)}, max {sim_d.max(axis=0)}")
    assert np.isfinite(live_d).all() and len(live_d) > 20
    # both converged, and the live tracking error within a few cm of the simulated one
    assert sim_d.max() < 0.05
    np.testing.assert_allclose(live_d.mean(axis=0), sim_d.mean(axis=0), atol=0.03)
    assert live_d.max() < sim_d.max() + 0.05
    # red goes on tracking after blue drops out (reallocated alone)
    late = _distance(log.poses[log.time >= STOP + 1.5, 0])
    assert late.max() < 0.08


def test_robot_without_odometry_gets_zero_commands(live):
    log, *_ = live
    got = np.array(log.received["blue"])
    before = got[got[:, 0] < STOP]
    after = got[got[:, 0] > STOP + 0.5 + 0.3]  # timeout + a few ticks of slack
    assert len(after) > 10 and np.abs(before[:, 1]).max() > 0.1  # it was moving before
    assert (after[:, 1:] == 0.0).all()
    still = log.poses[log.time > STOP + 1.0, 1]
    np.testing.assert_allclose(still, still[:1].repeat(len(still), 0), atol=1e-12)
    red = np.array(log.received["red"])
    assert np.abs(red[red[:, 0] > STOP + 1.0, 1]).max() > 0.1  # red still driven
