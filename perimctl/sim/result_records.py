"""The records a run log holds besides its arrays: merges and splits (:class:`EventRecord`),
exit-point swaps (:class:`SwapRecord`) and the perimeters at an instant
(:class:`PerimeterSnapshot`).

:class:`perimctl.SimulationResult` (:mod:`perimctl.sim.result`) keeps them in time order;
its ``.npz`` file stores them as JSON (:mod:`perimctl.sim.result_io`).

Examples
--------
>>> from perimctl.sim.result_records import EventRecord, SwapRecord
>>> EventRecord(26.0, "split", ("P0",), ("P1", "P2")).as_dict()
{'t': 26.0, 'kind': 'split', 'before': ['P0'], 'after': ['P1', 'P2']}
>>> SwapRecord(31.5, "green", "P1", "P2").as_dict()["after"]
'P2'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["EventRecord", "PerimeterSnapshot", "SwapRecord"]


@dataclass(frozen=True)
class EventRecord:
    """A merge or split that happened during the run.

    Attributes
    ----------
    t : float
        Simulated time of the event, s.
    kind : str
        ``"merge"`` or ``"split"``.
    before, after : tuple of str
        Perimeter ids that disappeared and the ids that replaced them.
    """

    t: float
    kind: str
    before: tuple[str, ...]
    after: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready ``{t, kind, before, after}``."""
        return {
            "t": self.t,
            "kind": self.kind,
            "before": list(self.before),
            "after": list(self.after),
        }


@dataclass(frozen=True)
class SwapRecord:
    """A robot leaving its perimeter for another at an exit point (Sec. 3.3.5).

    Attributes
    ----------
    t : float
        Simulated time, s.
    robot : str
        Robot name.
    before, after : str
        The perimeter it left and the one it heads to.
    """

    t: float
    robot: str
    before: str
    after: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready ``{t, robot, before, after}``."""
        return {"t": self.t, "robot": self.robot, "before": self.before, "after": self.after}


@dataclass(frozen=True, eq=False)
class PerimeterSnapshot:
    """The perimeters at one instant.

    Attributes
    ----------
    t : float
        Simulated time, s.
    samples : mapping of str to (n, 2) array
        Knot samples per perimeter id.
    calculated : mapping of str to (m, 2) array
        Calculated (De Boor) samples per perimeter id.
    """

    t: float
    samples: Mapping[str, np.ndarray] = field(repr=False)
    calculated: Mapping[str, np.ndarray] = field(repr=False)

    @property
    def ids(self) -> tuple[str, ...]:
        """Perimeter ids present at this instant."""
        return tuple(self.samples)

    def plot(self, ax: Axes, *, label: str | None = None, **style: Any) -> None:
        """Draw every perimeter of the snapshot as a closed curve on ``ax``.

        ``style`` goes to ``ax.plot`` (colour, lw, alpha, ...); ``label`` is given
        to the first curve only, so a legend shows one entry per snapshot.

        Examples
        --------
        >>> import matplotlib.pyplot as plt
        >>> from perimctl.sim.result import _example_result
        >>> snap = _example_result().snapshots[0]
        >>> fig, ax = plt.subplots()
        >>> snap.plot(ax, color="0.3", label="t = 0")
        >>> len(ax.lines), ax.lines[0].get_label()
        (1, 't = 0')
        >>> plt.close(fig)
        """
        for j, pid in enumerate(self.calculated):
            c = np.asarray(self.calculated[pid])
            closed = np.vstack([c, c[:1]])
            ax.plot(closed[:, 0], closed[:, 1], label=label if j == 0 else None, **style)
