"""The report's simulations in a child process, beside the report's main line.

A report's simulations (CasADi closed loops, compiled C) depend on the case
alone, not on its check, its advice or the drawing of its theorems, and they
take as long as the rest of the report together.  On a machine where this
process may use two cores they run in a forked child while this process
checks the case and draws the rest; their results come back pickled.

The plan:

* :func:`start_simulation` forks (the ``fork`` start method: the child
  starts with this process's imports and the loaded case; nothing is pickled on the way in)
  when it may: at least two cores for this process (:func:`verify.resources.workers`), the
  ``fork`` method available, and this process not one that
  :mod:`multiprocessing` started (``verify report --all``'s workers are,
  and the other cores are theirs).  Otherwise nothing starts, and the work is done here when its
  result is asked for: the same function, so the same result.
* The child's progress goes through a queue (:class:`verify.progress.Relay`);
  this process shows it when it asks for the result (:meth:`SimulationProcess.result`):
  the stages the child has been through, then the live bar.
* The child's error is raised here (errors pickle:
  :meth:`verify.errors.VerifyError.__reduce__`; one that does not becomes a
  RuntimeError naming it, :func:`verify.errors.portable`).
* Interrupts: the child ignores SIGINT (an interrupt is this process's to
  handle) and turns SIGTERM into SystemExit, so that its atomic writes (the
  caches of compiled loops and figures) remove their temporary files, and
  it gets SIGTERM when this process dies, however it dies; this
  process terminates it whenever it leaves :meth:`SimulationProcess.result` without the
  result, and on :meth:`SimulationProcess.close`.
* Memory: the child plans the allocations it plans alone
  (:func:`verify.resources.require`), against the same limit; this
  process's part of a report (check, properties, advice, drawing) plans
  none: ``require`` is called by the simulator and by the bounds
  executor's worker processes, which a report does not start.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import queue as queues
import signal
from collections.abc import Callable
from typing import Any, Generic, TypeVar

from verify.errors import portable
from verify.progress import Progress, Relay
from verify.resources import workers

__all__ = ["SimulationProcess", "start_simulation"]

T = TypeVar("T")

POLL = 0.05
"""Seconds between two looks at the child while waiting for its result."""


def _may_fork() -> bool:
    """Whether a second process would run beside this one: two cores, not a pool's worker.

    A worker of ``verify report --all``'s pool (a ``ProcessPoolExecutor``'s,
    not daemonic) or a child of this module is a process that
    :mod:`multiprocessing` started: the other cores are its siblings'.
    """
    return workers() >= 2 and multiprocessing.parent_process() is None


PR_SET_PDEATHSIG = 1
"""prctl(2)'s option: the signal this process gets when its parent dies."""


def _end(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)


def _end_with(parent: int) -> None:
    """Have the kernel send this process SIGTERM when its parent dies (Linux's prctl).

    A parent killed outright (SIGKILL, or a pool's worker terminated) cannot
    end its child; left running, the child would hold the terminal's pipes
    and finish work nobody reads.
    """
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent:  # died before the request took effect
        raise SystemExit(128 + signal.SIGTERM)


def _child(work: Callable[[Progress], Any], channel: Any, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end)
    _end_with(parent)
    try:
        channel.put(("done", os.getpid(), work(Relay(channel))))
    except Exception as exc:  # raised by the parent
        channel.put(("error", os.getpid(), portable(exc)))


class SimulationProcess(Generic[T]):
    """Work started by :func:`start_simulation`: in a child process, or to be done on demand."""

    def __init__(self, work: Callable[[Progress], T], parallel: bool) -> None:
        self._work = work
        self._process: Any = None
        self._channel: Any = None
        if parallel:
            context = multiprocessing.get_context("fork")
            self._channel = context.Queue()
            self._process = context.Process(
                target=_child, args=(work, self._channel, os.getpid()), daemon=True
            )
            self._process.start()

    @property
    def parallel(self) -> bool:
        """Whether the work runs in a child process."""
        return self._process is not None

    def result(self, progress: Progress) -> T:
        """The work's result, its progress shown on ``progress``; its error raised here.

        Raises
        ------
        RuntimeError
            When the child process ended without a result (killed, or a crash).
        """
        if self._process is None:
            return self._work(progress)
        try:
            while True:
                try:
                    kind, _, *what = self._channel.get(timeout=POLL)
                except queues.Empty:
                    if not self._process.is_alive():
                        code = self._process.exitcode
                        raise RuntimeError(f"the simulation process ended ({code})") from None
                    continue
                if kind == "stage":
                    progress.stage(what[0])
                elif kind == "update":
                    progress.update(*what)
                elif kind == "error":
                    raise what[0]
                else:
                    return what[0]
        finally:
            self.close()

    def close(self) -> None:
        """End the child process, if any, without its result."""
        process, self._process = self._process, None
        if process is None:
            return
        if process.is_alive():
            process.terminate()
        process.join()
        self._channel.close()


def start_simulation(
    work: Callable[[Progress], T], parallel: bool | None = None
) -> SimulationProcess[T]:
    """Start ``work(progress)`` in a child process when it may run beside this one.

    Parameters
    ----------
    work : callable
        Called with the :class:`~verify.progress.Progress` to report on; its
        result and its errors must pickle.
    parallel : bool, optional
        Fork (True, where the ``fork`` method exists), or do the work on
        demand (False); default: when this process may use two cores and is
        not a worker multiprocessing started.

    Returns
    -------
    SimulationProcess
        Ask it for the result with :meth:`SimulationProcess.result`.
    """
    if parallel is None:
        parallel = _may_fork()
    return SimulationProcess(work, parallel and "fork" in multiprocessing.get_all_start_methods())
