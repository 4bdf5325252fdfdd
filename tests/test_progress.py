"""perimctl.sim.progress: the progress bar of a simulation."""

from __future__ import annotations

import io
import re

import pytest

import perimctl as pc
from perimctl.sim.progress import SimulationProgress, draws_on


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class _Closed(io.StringIO):
    def isatty(self) -> bool:
        raise ValueError("I/O operation on closed file")


@pytest.mark.parametrize(
    ("stream", "enabled", "want"),
    [
        (io.StringIO(), None, False),
        (_Terminal(), None, True),
        (_Terminal(), False, False),
        (io.StringIO(), True, True),
        (_Closed(), None, False),
    ],
)
def test_draws_on_a_terminal_unless_told(stream, enabled, want):
    assert draws_on(stream, enabled) is want


def test_the_bar_shows_simulated_time_and_the_real_time_factor():
    stream = _Terminal()
    world = pc.World.from_scenario(pc.load_scenario("single_circle"))
    with SimulationProgress(duration=4.0, label="single_circle", stream=stream) as bar:
        world.run(duration=4.0, progress=bar)
    text = stream.getvalue()
    assert "single_circle: 100%" in text and "4.0/4.0 s simulated" in text
    factors = [float(x) for x in re.findall(r"([0-9.]+)x real time", text)]
    assert factors and all(f > 0 for f in factors)
    assert text.endswith("\n")  # the line is finished


def test_an_interrupted_run_still_finishes_the_line():
    stream = _Terminal()

    def interrupted(done: int, total: int) -> None:
        bar(done, total)
        if done >= total // 2:
            raise KeyboardInterrupt

    world = pc.World.from_scenario(pc.load_scenario("single_circle"))
    with pytest.raises(KeyboardInterrupt):
        with SimulationProgress(duration=2.0, label="x", stream=stream) as bar:
            world.run(duration=2.0, progress=interrupted)
    text = stream.getvalue()
    assert text.endswith("\n") and "x:" in text and "100%" not in text


def test_disabled_bar_writes_nothing_and_costs_no_tqdm():
    stream = io.StringIO()
    bar = SimulationProgress(duration=1.0, label="x", stream=stream)
    bar(1, 2)
    bar.close()
    bar.close()  # idempotent
    assert stream.getvalue() == "" and bar._bar is None
