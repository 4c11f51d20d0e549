"""The accuracy checks beside the main run: the half-step run and the CVODES checks.

* :class:`HalfStep` repeats every trial of the main run with the same
  method and twice the steps it took (same learning grid, same draws, its
  own states feeding its own learning), a trial or two behind the main run;
  ``2 |V(h) - V(h/2)|`` bounds the integration error of each Lyapunov-like
  value (:mod:`verify.simulate.run`).
* :class:`CvodesChecks` integrates chosen trials again with CVODES from the same
  initial state under the same learning input and reports the largest
  deviations; :func:`record_checks` writes them into the run's record.

Where the process may use two cores and the fast path is compiled, the
half-step run follows the main run in a thread of its own (it costs twice
the main run, so it sets the pace) and each CVODES check starts in another as
soon as its trial is done; the numbers are the same as one after the other.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from verify.errors import ArgumentError
from verify.simulate.integrate import CvodesPath, FastPath
from verify.simulate.result import SimulationDiverged
from verify.simulate.trials import Collector, Runner, Trial

if TYPE_CHECKING:
    from verify.simulate.setup import Setup

__all__ = ["AHEAD", "CvodesCheck", "CvodesChecks", "HalfStep", "record_checks"]

AHEAD = 4
"""Finished trials of the main run that may wait for the half-step run beside it.

The half-step run costs twice the main run, so the main run ends this many trials before
it; the CVODES check of the last trial (as long as about four of the UR5's half-step
trials) then runs while the half-step run finishes, not after it."""


class _Ended(Exception):
    """The main run handed over no further trial: the half-step run ends there."""


class HalfStep:
    """The half-step run: each trial of the main run again at half its step.

    The main run hands each finished trial to :meth:`add`.  Beside it (a
    thread), trial k runs as soon as the main run's trial k is handed over
    and the half-step run's own trial k - 1 is done; the main run waits
    once :data:`AHEAD` of its trials are waiting.  In step (no thread), it
    runs trial k within :meth:`add`.  It ends early when it diverges
    (``outcome["diverged"]``) or the main run stops handing over trials.

    Parameters
    ----------
    runner : Runner
        On ``fast``: a runner of its own (a runner remembers its last check).
    fast : FastPath
        Its own, sharing the main run's compiled functions.
    count : int
        Trials.
    beside : bool
        Run in a thread beside the main run.
    """

    def __init__(self, runner: Runner, fast: FastPath, count: int, beside: bool) -> None:
        self.gaps = np.zeros(count)
        self.deviation = 0.0
        self.position_deviation = 0.0
        self.outcome: dict[str, SimulationDiverged | None] = {}
        self._n = runner.n
        self._fast = fast
        self._main: Trial | None = None
        self._handed: queue.SimpleQueue[Trial | None] = queue.SimpleQueue()
        self._trials = runner.trials(self._integrate, count, None, self.outcome)
        self._ended = False
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        if beside:
            self._slots = threading.Semaphore(AHEAD)
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._follow, name="half-step run", daemon=True)
            self._thread.start()

    def _integrate(self, k, x0, U, draw, m):
        main = self._handed.get()
        if main is None or (self._thread is not None and self._stop.is_set()):
            raise _Ended
        self._main = main
        twice = main.stepping.halved()
        return self._fast.run(x0, U, draw, twice.substeps, twice.method), twice, float("nan")

    def _compare(self, fine: Trial) -> None:
        main, n = self._main, self._n
        diff = np.abs(main.X[:, : 2 * n] - fine.X[:, : 2 * n])
        self.deviation = max(self.deviation, float(diff.max()))
        self.position_deviation = max(self.position_deviation, float(diff[:, :n].max()))
        self.gaps[fine.k - 1] = 2.0 * abs(main.V - fine.V)
        self._main = None

    def _follow(self) -> None:
        try:
            for fine in self._trials:
                self._compare(fine)
                self._slots.release()
        except _Ended:
            pass
        except BaseException as exc:  # raised in the main thread by finish()
            self._error = exc
        finally:
            self._ended = True
            # the main run never waits for a run that has ended
            self._slots.release(AHEAD + 1)

    def add(self, trial: Trial) -> None:
        """Hand over the main run's finished trial (and run it here when not beside)."""
        if self._ended:
            return
        # built here, in the main thread: the half-step run's thread touches no CasADi object
        self._fast.prepare(trial.stepping.halved())
        if self._thread is None:
            self._handed.put(trial)
            fine = next(self._trials, None)
            if fine is None:
                self._ended = True
            else:
                self._compare(fine)
            return
        self._slots.acquire()
        self._handed.put(trial)

    def finish(self) -> None:
        """Wait for the half-step run to end; raise its error, if any."""
        if self._thread is not None:
            self._handed.put(None)
            self._thread.join()
        if self._error is not None:
            raise self._error

    def close(self) -> None:
        """Stop the half-step run after its trial under way (the main run has failed)."""
        if self._thread is not None and self._thread.is_alive():
            self._stop.set()
            self._handed.put(None)
            self._thread.join()


@dataclass(frozen=True)
class CvodesCheck:
    """What the CVODES check of trial k found: its deviations, or why it could not run."""

    k: int
    state: float = 0.0
    position: float = 0.0
    lyapunov: float = 0.0
    error: str | None = None


class CvodesChecks:
    """The CVODES checks of chosen trials of the main run.

    :meth:`start` is called with each chosen trial once it is done.  Beside
    the main run, its check starts at once in a thread; otherwise it waits
    for :meth:`results`, after the main run.  The CVODES integrator is built
    in the calling thread, on the first :meth:`start`.
    """

    def __init__(self, setup: Setup, runner: Runner, stem: str, compiled: bool, beside: bool):
        self._setup, self._runner = setup, runner
        self._stem, self._compiled = stem, compiled
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="cvodes check") if beside else None
        self._started: dict[int, Future[CvodesCheck] | Trial] = {}
        self.reference: CvodesPath | None = None

    def start(self, trial: Trial) -> None:
        """Check ``trial`` (now beside the main run, or later)."""
        if trial.k in self._started:
            return
        if self.reference is None:
            setup = self._setup
            self.reference = CvodesPath(
                setup.loop,
                setup.times,
                segment=setup.law.restart,
                stem=self._stem,
                compiled=self._compiled,
            )
        self._started[trial.k] = (
            trial if self._pool is None else self._pool.submit(self._check, trial)
        )

    def _check(self, trial: Trial) -> CvodesCheck:
        k, n = trial.k, self._runner.n
        try:
            X = self.reference.run(trial.x0, trial.U, trial.draw)
        except RuntimeError as exc:
            return CvodesCheck(k, error=f"trial {k}: {exc}")
        if not np.all(np.isfinite(X)):
            return CvodesCheck(k, error=f"trial {k}: CVODES returned non-finite states")
        ref = self._runner.finish(k, trial.x0, trial.U, trial.draw, X)
        diff = np.abs(trial.X[:, : 2 * n] - X[:, : 2 * n])
        return CvodesCheck(k, float(diff.max()), float(diff[:, :n].max()), abs(trial.V - ref.V))

    def results(self, chosen: Sequence[int], done: Collector) -> list[CvodesCheck]:
        """The checks of ``chosen`` (every one started), in that order.

        Raises
        ------
        ArgumentError
            For a chosen trial that did not run.
        """
        for k in chosen:
            if not 1 <= k <= done.done:
                raise ArgumentError("cvodes_trials", f"no trial {k} (ran {done.done})")
        return [
            started.result() if isinstance(started, Future) else self._check(started)
            for started in (self._started[k] for k in chosen)
        ]

    def close(self) -> None:
        """Wait for a check under way; drop those not begun."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def record_checks(found: Sequence[CvodesCheck], tolerances: np.ndarray, integrator: dict) -> None:
    """Record the CVODES checks; a trial's Lyapunov-like gap joins its tolerance."""
    checked = []
    for check in found:
        if check.error is not None:
            integrator["cvodes_error"] = check.error
            continue
        tolerances[check.k - 1] = max(tolerances[check.k - 1], check.lyapunov)
        checked.append(check)
    integrator["cvodes_trials"] = [c.k for c in checked]
    if checked:
        integrator["cvodes_deviation"] = max(c.state for c in checked)
        integrator["cvodes_position_deviation"] = max(c.position for c in checked)
        integrator["cvodes_lyapunov_deviation"] = max(c.lyapunov for c in checked)
