"""A study's batches on Dask, driven from a thread of its own, and Ctrl-C as a clean stop.

:func:`run_on_dask` starts (or joins) the cluster, submits the batches and hands every
finished batch back to the calling thread, which writes it; everything ``distributed``
does -- the cluster's start, the scheduler, the nannies, the gathering, the shutdown --
happens on an event loop in a *driver* thread. The calling (main) thread only waits on a
queue, so Ctrl-C never lands inside ``distributed``: :class:`StopOnInterrupt` turns the
first SIGINT into a request to stop, the driver then ends what it started (a cluster that
is starting is let start, then closed; pending tasks are released; the client and the
cluster are closed with their loggers silenced) and the study ends with
``KeyboardInterrupt`` once the finished batches are written -- the table resumes from them.

The worker processes are in the terminal's process group, so they get the terminal's
SIGINT too; they must leave it to the main process. They start with SIGINT blocked (the
driver thread blocks it, and the threads and processes it starts inherit the mask) and
ignore it once they run (:data:`WORKER_PRELOAD`, which also silences their logs).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import queue
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any

__all__: list[str] = []

#: Loggers silenced while the driver shuts the cluster down.
_QUIET = ("distributed", "tornado", "asyncio")


class StopOnInterrupt:
    """Ctrl-C (SIGINT) as a request to stop the study, taken once.

    Inside ``with StopOnInterrupt(raise_first) as stop:`` in the main thread, the first
    SIGINT sets :attr:`requested`; with ``raise_first`` it also raises
    ``KeyboardInterrupt`` where the main thread is. Later SIGINTs are ignored, so the
    shutdown that follows is not itself interrupted. A ``KeyboardInterrupt`` that lands
    where Python cannot raise it (a garbage-collector callback, a finaliser) is not
    printed as "Exception ignored": :attr:`requested` keeps it and :meth:`check` raises it
    at the caller's next checkpoint. Outside the main thread, or while SIGINT is ignored,
    nothing is installed (and nothing is ever requested).

    Parameters
    ----------
    raise_first : bool
        Raise ``KeyboardInterrupt`` at the first SIGINT (work in the calling thread), or
        only set :attr:`requested` (work the caller polls, as :func:`run_on_dask` does).
    """

    def __init__(self, raise_first: bool) -> None:
        self.raise_first = raise_first
        self.requested = False
        self._old_handler: Any = None
        self._old_hook: Any = None
        self._installed = False

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            return
        self.requested = True
        if self.raise_first:
            raise KeyboardInterrupt

    def _unraisable(self, unraisable: Any) -> None:
        if not isinstance(unraisable.exc_value, KeyboardInterrupt):
            self._old_hook(unraisable)

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if a stop was requested."""
        if self.requested:
            raise KeyboardInterrupt

    def __enter__(self) -> StopOnInterrupt:
        if threading.current_thread() is not threading.main_thread():
            return self
        old = signal.getsignal(signal.SIGINT)
        if old in (signal.SIG_IGN, None):  # ignored (nohup, a worker) or not set by Python
            return self
        self._old_handler = signal.signal(signal.SIGINT, self._handle)
        self._old_hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        self._installed = True
        return self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._installed:
            self._installed = False
            signal.signal(signal.SIGINT, self._old_handler)
            sys.unraisablehook = self._old_hook


@contextlib.contextmanager
def quiet_logs(names: Sequence[str] = _QUIET) -> Iterator[None]:
    """Silence the loggers ``names`` and their descendants (restored on exit)."""
    manager = logging.Logger.manager
    loggers = [logging.getLogger(n) for n in names]
    loggers += [
        lg for key, lg in list(manager.loggerDict.items())
        if isinstance(lg, logging.Logger) and key.startswith(tuple(f"{n}." for n in names))
    ]  # fmt: skip
    old = [(lg, lg.level) for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in old:
            lg.setLevel(level)


#: The workers' preload (a script's text, so that the workers do not import perimctl
#: before their first task): the worker process ignores SIGINT and logs nothing. A
#: worker's errors that matter reach the study as the task's error; the rest is what a
#: worker says when the scheduler goes away first, as it does at every shutdown
#: ("Failed to communicate with scheduler during heartbeat", ...).
WORKER_PRELOAD = """\
import contextlib, logging, signal

def dask_setup(worker):
    with contextlib.suppress(ValueError):  # not the main thread: no signal reaches it
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    logging.disable(logging.CRITICAL)
"""


class _Driver(threading.Thread):
    """The event loop that runs every ``distributed`` call of one study.

    It posts ``("ready", n_threads)`` once the cluster answers, ``("rows", rows)`` for
    every finished batch and ``("end", None)`` last; :attr:`error` is what ended it early.
    """

    def __init__(
        self,
        task: Callable[[list[Any]], list[dict[str, Any]]],
        batches: Callable[[int], list[list[Any]]],
        scheduler: str | None,
        workers: int,
    ) -> None:
        super().__init__(name="perimctl study driver", daemon=True)
        self.task, self.batches = task, batches
        self.scheduler, self.workers = scheduler, workers
        self.events: queue.Queue[tuple[str, Any]] = queue.Queue()
        self.error: BaseException | None = None
        self._lock = threading.Lock()
        self._stopping = False
        self._closing = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self._main_task: asyncio.Task[None] | None = None

    def run(self) -> None:
        if hasattr(signal, "pthread_sigmask"):  # inherited by the threads and processes
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})  # started from here
        quiet = contextlib.ExitStack()
        try:
            asyncio.run(self._main(quiet))
        except asyncio.CancelledError:
            pass
        except BaseException as err:  # handed to the calling thread
            self.error = err
        finally:
            quiet.close()
            self.events.put(("end", None))

    def stop(self) -> None:
        """Ask the driver to end (idempotent; thread-safe)."""
        with self._lock:
            if self._stopping:
                return
            self._stopping = True
            if self._main_task is not None and not self._closing:
                assert self._loop is not None
                with contextlib.suppress(RuntimeError):  # the loop has already closed
                    self._loop.call_soon_threadsafe(self._main_task.cancel)

    async def _main(self, quiet: contextlib.ExitStack) -> None:
        with self._lock:
            if self._stopping:
                return
            self._loop, self._main_task = asyncio.get_running_loop(), asyncio.current_task()
        held: list[Any] = []  # what the start made, closed in reverse order
        futures: list[Any] = []
        try:
            start = asyncio.ensure_future(self._connect(held))
            try:
                await asyncio.shield(start)
            except asyncio.CancelledError:  # let a starting cluster start, then close it
                await asyncio.wait([start])
                if not start.cancelled():
                    start.exception()  # retrieved: the stop is what matters now
                raise
            from distributed import as_completed

            client = held[-1]
            n = sum((await client.nthreads()).values())
            self.events.put(("ready", n))
            futures = client.map(self.task, self.batches(n), pure=False)
            async for fut in as_completed(futures):
                self.events.put(("rows", await fut))
        finally:
            with self._lock:
                self._closing = True  # a stop from now on has nothing to cancel
            quiet.enter_context(quiet_logs())  # until the loop has closed
            closing = asyncio.ensure_future(self._close(held, futures, self._stopping))
            while not closing.done():  # a stop that came just before is not let cut it
                with contextlib.suppress(asyncio.CancelledError):
                    await asyncio.shield(closing)

    @staticmethod
    async def _close(held: list[Any], futures: list[Any], stopped: bool) -> None:
        for fut in futures:
            fut.release()
        if stopped and held and hasattr(held[0], "workers"):
            # A stopped study's workers may be amid a run: each gets a second to end,
            # not the nanny's default four, before it is terminated.
            nannies = [w.kill(timeout=1.0) for w in held[0].workers.values()]
            await asyncio.gather(*nannies, return_exceptions=True)
        for obj in reversed(held):
            with contextlib.suppress(Exception):  # closing is all that is left to do
                await obj.close()

    async def _connect(self, held: list[Any]) -> None:
        from distributed import Client, LocalCluster

        from .spec import StudyError

        if self.scheduler:
            client = Client(self.scheduler, timeout="5s", asynchronous=True)
            held.append(client)
            try:
                await client
            except (OSError, TimeoutError) as err:
                raise StudyError("--scheduler", "", f"no Dask scheduler answers at "
                                 f"{self.scheduler!r} ({type(err).__name__})") from None
            return
        cluster = LocalCluster(
            n_workers=self.workers, threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=logging.ERROR, asynchronous=True,
            preload=[WORKER_PRELOAD],
            # the scheduler serves HTTP even without a dashboard: on a free port, locally,
            # not on 8787 with a warning when that port is taken
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        )  # fmt: skip
        held.append(cluster)
        await cluster
        client = Client(cluster, asynchronous=True)
        held.append(client)
        await client


def run_on_dask(
    task: Callable[[list[Any]], list[dict[str, Any]]],
    batches: Callable[[int], list[list[Any]]],
    *,
    scheduler: str | None,
    workers: int | None,
    ready: Callable[[int], None],
    finished: Callable[[list[dict[str, Any]]], None],
    stop: StopOnInterrupt,
    meanwhile: Callable[[], None] | None = None,
) -> None:
    """Run ``task`` on every batch on Dask; ``finished(rows)`` here for each.

    Parameters
    ----------
    task : callable(batch) -> rows
        What a worker runs (picklable).
    batches : callable(n_threads) -> list of batches
        The batches, given the cluster's threads.
    scheduler : str or None
        An existing scheduler's address; None starts a local cluster of ``workers``
        processes (default: the machine's cores).
    ready : callable(n_threads)
        Called in this thread once the cluster answers, before any ``finished``.
    finished : callable(rows)
        Called in this thread for every finished batch, in the order they finish.
    stop : StopOnInterrupt
        Polled: once :attr:`StopOnInterrupt.requested`, the cluster is shut down and this
        returns after the batches finished so far are handed over.
    meanwhile : callable(), optional
        Called in this thread while the cluster starts (imports ``finished`` will need,
        so that the batches are written as they come).

    Raises
    ------
    StudyError
        If the scheduler does not answer.
    """
    if os.name == "posix":
        # Started now, from this thread: started later by the driver, it would unblock
        # SIGINT in the driver's thread (and so in the worker processes started after).
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    n = workers if workers is not None else (os.cpu_count() or 1)
    driver = _Driver(task, batches, scheduler, n)
    driver.start()
    try:
        if meanwhile is not None:
            meanwhile()
        while True:
            if stop.requested:
                driver.stop()
            try:
                kind, value = driver.events.get(timeout=0.05)
            except queue.Empty:
                continue
            if kind == "end":
                break
            (ready if kind == "ready" else finished)(value)
    except BaseException:
        driver.stop()
        while driver.is_alive():
            driver.join(0.1)
        raise
    driver.join()
    if driver.error is not None and not stop.requested:
        raise driver.error
