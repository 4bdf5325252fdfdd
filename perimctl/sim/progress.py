"""Progress bars of long runs on a terminal (tqdm): simulated time, real-time factor, ETA.

:class:`SimulationProgress` is a ``progress`` callback of :meth:`perimctl.World.run`; it
draws one bar of simulated seconds, the real-time factor (simulated seconds per wall
second) and tqdm's remaining-time estimate. By default it draws only when its stream is a
terminal, so a redirected or piped run stays quiet; ``enabled=True`` or ``False`` decides
regardless (the commands' ``--progress/--no-progress``).

Examples
--------
>>> import io
>>> from perimctl.sim.progress import SimulationProgress
>>> stream = io.StringIO()
>>> with SimulationProgress(duration=10.0, label="demo", stream=stream) as bar:
...     bar(100, 200)  # (not a terminal: nothing drawn)
>>> stream.getvalue()
''
>>> with SimulationProgress(duration=10.0, label="demo", stream=stream, enabled=True) as bar:
...     bar(200, 200)
>>> "10.0/10.0 s" in stream.getvalue()
True
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import Any, TextIO

__all__ = ["SimulationProgress", "draws_on"]


def draws_on(stream: TextIO, enabled: bool | None) -> bool:
    """Whether a bar is drawn on ``stream``: ``enabled`` if given, else whether it is a tty.

    Examples
    --------
    >>> import io
    >>> draws_on(io.StringIO(), None), draws_on(io.StringIO(), True)
    (False, True)
    """
    if enabled is not None:
        return bool(enabled)
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if isatty is not None else False
    except (OSError, ValueError):  # a closed or detached stream
        return False


class SimulationProgress:
    """A bar of simulated time for :meth:`perimctl.World.run`'s ``progress`` callback.

    Parameters
    ----------
    duration : float
        Simulated seconds of the run (the bar's total), s.
    label : str
        Shown before the bar (the scenario's name).
    stream : text stream, optional
        Where to draw (default ``sys.stderr``).
    enabled : bool, optional
        Draw or not; default: only when ``stream`` is a terminal.

    Notes
    -----
    Called as ``bar(done, total)`` with steps done out of the run's total; the bar shows
    ``done / total * duration`` simulated seconds. Use it as a context manager (or call
    :meth:`close`) so the terminal line is finished even when the run is interrupted.
    """

    def __init__(
        self,
        *,
        duration: float,
        label: str,
        stream: TextIO | None = None,
        enabled: bool | None = None,
    ) -> None:
        self.duration = float(duration)
        self.stream = sys.stderr if stream is None else stream
        self.enabled = draws_on(self.stream, enabled)
        self._bar: Any = None
        self._start = time.perf_counter()
        if self.enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.duration,
                desc=label,
                file=self.stream,
                unit="s",
                bar_format=(
                    "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated"
                    "{postfix} [{elapsed}<{remaining}]"
                ),
                mininterval=0.2,
                dynamic_ncols=True,
                leave=True,
            )

    def __call__(self, done: int, total: int) -> None:
        """Record ``done`` of ``total`` steps."""
        if self._bar is None:
            return
        simulated = self.duration * (done / total if total else 1.0)
        wall = time.perf_counter() - self._start
        self._bar.set_postfix_str(f"{simulated / wall:.1f}x real time" if wall > 0 else "")
        self._bar.update(simulated - self._bar.n)

    def close(self) -> None:
        """Finish the bar's line (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> SimulationProgress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
