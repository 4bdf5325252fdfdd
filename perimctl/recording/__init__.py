"""Recordings of runs for robot-data tools: MCAP files that Foxglove displays directly.

* :func:`write_mcap` -- a :class:`perimctl.SimulationResult` (or the segments a bridge ran)
  to an MCAP file;
* :func:`read_mcap` -- the file back as plain arrays (what the tests compare);
* ``perimctl simulate ... --mcap run.mcap``, ``perimctl mcap log.npz out.mcap`` and
  ``perimctl bridge ... --mcap run.mcap`` write them.

Needs the ``mcap`` package (the ``ros`` extra).

Examples
--------
>>> import tempfile, pathlib
>>> import perimctl as pc
>>> from perimctl.sim.result import _example_result
>>> with tempfile.TemporaryDirectory() as d:
...     path = pc.recording.write_mcap(pathlib.Path(d) / "run.mcap", _example_result())
...     rec = pc.recording.read_mcap(path)
>>> rec.robot_names, rec.poses.shape, sorted(rec.perimeters[0.0])
(('r',), (3, 1, 3), ['P0'])
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import mcap  # noqa: F401
    from .mcap import CHANNELS, McapRecording, read_mcap, write_mcap
else:
    from .._lazy import attach as _attach

    # submodules load on first use (perimctl._lazy)
    __getattr__, __dir__ = _attach(
        __name__,
        ("mcap",),
        names={"CHANNELS": "mcap", "McapRecording": "mcap", "read_mcap": "mcap",
               "write_mcap": "mcap"},
    )  # fmt: skip

__all__ = ["CHANNELS", "McapRecording", "read_mcap", "write_mcap"]
