"""The trial loop, its accuracy checks and the Lyapunov verdict.

:func:`simulate` runs the trials (or periods) of a case's scheme on the
fast path, one at a time: a trial's signals on the time grid live only
while it runs (and for the first and the last trial, which the figures and
the CVODES check use), so memory does not grow with the number of trials
beyond a few numbers per trial.  What a run will allocate is estimated
before anything grid-sized is built and refused past the memory limit
(:func:`verify.resources.require`), naming ``simulation.dt`` /
``trajectory.T`` or the number of trials.  Each trial takes
the fewest RK4 steps per grid interval (a power of two, usually one) that
keep ``h ||J||_inf`` inside RK4's stability region along the computed
motion, or, where the loop is so stiff that RK4 would need more than
:data:`~verify.simulate.integrate.RK4_LIMIT` of them and they would cost
more, the L-stable RODAS3 with a few steps per interval
(:meth:`verify.simulate.integrate.FastPath.stable_run`); the record says
which method ran each trial.  Then it measures how far the numbers can be
trusted:

* the **half-step run** repeats every trial with the same method and twice
  the steps the main run took (same learning grid, same draws, its own
  states feeding its own learning), a trial or two behind the main run.  For
  a method of order
  p >= 1, ``|V(h) - V(h/2)| = (1 - 2^-p) |error of V(h)|`` to leading
  order, so ``2 |V(h) - V(h/2)|`` bounds the integration error of each
  Lyapunov-like value;
* the **CVODES check** integrates chosen trials (by default the first and
  the last) again with CVODES at tolerance 1e-10 from the same initial
  state under the same learning input, and reports the largest deviation
  of the fast path's positions, velocities and Lyapunov-like value;
* the floating-point floor ``N eps |V|`` (N steps, eps the machine
  epsilon) covers the rounding of the accumulated integrals.

Side by side: where the process may use two cores and the fast path is
compiled, the half-step run follows the main run in a thread of its own
(:class:`_HalfStep`; it costs twice the main run, so it sets the pace) and
each CVODES check starts in another as soon as its trial is done
(:class:`_Checks`).  Trial k of the half-step run depends only on its own
trial k - 1 and on the method and steps the main run chose for trial k, and
a check only on its trial, so the numbers are the same as one after the
other (``parallel=False``), which the tests compare.

The tolerance of trial k is the largest of these; a rise
``V_{k+1} - V_k`` counts against "non-increasing" only when it exceeds
the sum of the two trials' tolerances.

Divergence: after every trial the states are checked; the first grid point
where a state is NaN or infinite, or a position error exceeds
:data:`POSITION_BOUND` or a velocity error :data:`VELOCITY_BOUND`, stops the
run and is recorded as a :class:`~verify.simulate.result.SimulationDiverged`
(no exception reaches the caller).
"""

from __future__ import annotations

import array
import queue
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from verify.case import Case
from verify.errors import ARGUMENTS, ArgumentError, InputError
from verify.resources import memory_limit, require, workers
from verify.simulate.constants import model_constants
from verify.simulate.integrate import (
    CVODES_TOLERANCE,
    MAX_SUBSTEPS,
    RK4,
    RK4_LIMIT,
    STABILITY,
    STIFF,
    CvodesPath,
    FastPath,
    Functions,
    Stepping,
    sample_indices,
)
from verify.simulate.loop import ClosedLoop, closed_loop
from verify.simulate.plant import Plant
from verify.simulate.result import SimulationDiverged, SimulationResult, TrialSequence
from verify.simulate.schemes import Scheme, make_scheme, periodic, required_constants

__all__ = [
    "AHEAD",
    "DEFAULT_EPS",
    "DEFAULT_ITERATIONS",
    "DEFAULT_STEP",
    "GRID_COPIES",
    "MAX_LISTED",
    "POSITION_BOUND",
    "SIGNAL_BUDGET",
    "VELOCITY_BOUND",
    "simulate",
    "simulate_reference",
]

DEFAULT_STEP = 1e-3
"""Grid step (s) when the case's ``simulation.dt`` is absent."""

DEFAULT_EPS = 0.05
"""Width (rad/s) of Remark 7's saturation when the case's ``simulation.eps`` is absent.

Remark 7 leaves eps free: the error converges to a neighbourhood that
shrinks with it.  0.05 rad/s lies well below the velocity errors of the
first trials of Tayebi's experiments (0.1 to 2 rad/s), while the slope 1/eps
it gives the sign terms (a feedback gain of deltahat / eps) keeps the
stiffness control at a few RK4 steps per 1 ms interval."""

DEFAULT_ITERATIONS = 10
"""Trials when neither the call nor the case says how many."""

POSITION_BOUND = 100.0
"""A position error above this (rad) counts as divergence."""

VELOCITY_BOUND = 1.0e4
"""A velocity error above this (rad/s) counts as divergence."""

AHEAD = 4
"""Finished trials of the main run that may wait for the half-step run beside it.

The half-step run costs twice the main run, so the main run ends this many trials before
it; the CVODES check of the last trial (as long as about four of the UR5's half-step
trials) then runs while the half-step run finishes, not after it."""

GRID_COPIES = 10 + AHEAD
"""Grid-sized arrays (states, outputs, inputs) alive at once: the trial being run, its
half-step twin and the main run's trial it is compared with, the kept first and last
trials, the learning inputs of the next trials of both runs, the states of a CVODES check
under way, and the AHEAD trials waiting for the half-step run."""

SIGNAL_BUDGET = 256 << 20
"""Bytes of recorded signals kept for the figures; beyond it only the first and the last
trial keep theirs (the figures over all trials then show those two)."""

MAX_LISTED = 10_000
"""Most rises of the Lyapunov-like sequence listed one by one (every significant one first)."""

_PER_TRIAL = 8 * 11
"""Bytes kept per trial besides its sup-norm errors: V, half-step gap, substeps, method,
stiffness, draw, and the tolerances (floor, combined, and the copy in the result)."""

_START = Stepping(RK4, 1)
"""What the first trial tries: one RK4 step per grid interval."""

Progress = Callable[[int, int], None]
Integrate = Callable[
    [int, np.ndarray, np.ndarray, float, Stepping], tuple[np.ndarray, Stepping, float]
]


@dataclass
class _Trial:
    """One integrated trial: its start, input, grid states and outputs."""

    k: int
    x0: np.ndarray
    U: np.ndarray
    draw: float
    X: np.ndarray
    Y: dict[str, np.ndarray]
    U_next: np.ndarray
    V: float
    stepping: Stepping = _START
    stiffness: float = float("nan")


class _Runner:
    """The trial loop of one scheme on one integrator."""

    def __init__(
        self,
        scheme: Scheme,
        loop: ClosedLoop,
        record: FastPath,
        desired: np.ndarray,
        start: np.ndarray,
        draws: np.ndarray,
    ) -> None:
        self.scheme = scheme
        self.loop = loop
        self.record_path = record
        self.times = record.times
        self.desired = desired
        self.start = start
        self.draws = draws
        self.n = scheme.n
        self._last: tuple[np.ndarray, int, SimulationDiverged | None] | None = None

    def outputs(self, X: np.ndarray, U: np.ndarray, draw: float) -> dict[str, np.ndarray]:
        raw = self.record_path.record(X, U, draw)
        return {name: raw[:, part] for name, part in self.loop.layout.items()}

    def divergence(self, k: int, X: np.ndarray) -> SimulationDiverged | None:
        """Where the states ``X`` of trial k diverged, or None."""
        if self._last is not None and self._last[0] is X and self._last[1] == k:
            return self._last[2]
        found = self._divergence(k, X)
        # The stiffness control has usually just checked these very states.
        self._last = (X, k, found)
        return found

    def _divergence(self, k: int, X: np.ndarray) -> SimulationDiverged | None:
        n = self.n
        error = np.abs(X[:, : 2 * n] - self.desired)
        # One flat pass decides the common case; the row-wise search runs only on failure.
        with np.errstate(invalid="ignore"):
            if (
                np.isfinite(X).all()
                and error[:, :n].max() <= POSITION_BOUND
                and error[:, n:].max() <= VELOCITY_BOUND
            ):
                return None
        finite = np.all(np.isfinite(X), axis=1)
        with np.errstate(invalid="ignore"):
            position = np.max(error[:, :n], axis=1) > POSITION_BOUND
            velocity = np.max(error[:, n:], axis=1) > VELOCITY_BOUND
        bad = ~finite | position | velocity
        i = int(np.argmax(bad))
        if not finite[i]:
            reason = "the state is not finite (NaN or infinite)"
        elif position[i]:
            j = int(np.nanargmax(error[i, :n]))
            reason = (
                f"position error {error[i, j]:.3g} rad of joint {j + 1} exceeds "
                f"{POSITION_BOUND:g} rad"
            )
        else:
            j = int(np.nanargmax(error[i, n:]))
            reason = (
                f"velocity error {error[i, n + j]:.3g} rad/s of joint {j + 1} exceeds "
                f"{VELOCITY_BOUND:g} rad/s"
            )
        return SimulationDiverged(k, float(self.times[i]), reason)

    def finish(self, k: int, x0, U, draw, X) -> _Trial:
        Y = self.outputs(X, U, draw)
        U_next = self.scheme.next_input(U, Y)
        return _Trial(k, x0, U, draw, X, Y, U_next, self.scheme.lyapunov(Y, U_next))

    def trials(
        self,
        integrate: Integrate,
        count: int,
        progress: Progress | None = None,
        outcome: dict[str, SimulationDiverged | None] | None = None,
    ) -> Iterator[_Trial]:
        """Run the trials one by one, each integrated by ``integrate(k, x0, U, draw, m)``.

        ``integrate`` returns the grid states, the method and steps it used
        (a :class:`~verify.simulate.integrate.Stepping`) and the sampled
        stiffness; ``m`` is the previous trial's.  Only
        the trial being run is held here; ``outcome["diverged"]`` is set
        when the run stops early.
        """
        n = self.n
        scheme = self.scheme
        plant_state = self.start.copy()
        extra = scheme.initial_extra()
        U = scheme.initial_input()
        m = _START
        if outcome is not None:
            outcome["diverged"] = None
        for k in range(1, count + 1):
            x0 = np.concatenate([plant_state, extra, np.zeros(scheme.n_quad)])
            draw = float(self.draws[k - 1])
            X, m, rho = integrate(k, x0, U, draw, m)
            diverged = self.divergence(k, X)
            if diverged is not None:
                if outcome is not None:
                    outcome["diverged"] = diverged
                return
            trial = self.finish(k, x0, U, draw, X)
            trial.stepping, trial.stiffness = m, rho
            end = X[-1]
            extra = end[2 * n : 2 * n + scheme.n_extra]
            if scheme.policy != "resetting":
                plant_state = end[: 2 * n]
            U = trial.U_next
            yield trial
            if progress is not None:
                progress(k, count)


@dataclass
class _Collector:
    """Per-trial summaries in preallocated arrays, and the few whole trials still needed."""

    count: int
    n: int
    plot_signals: tuple[str, ...]
    keep_signals: bool
    keep: set[int]
    done: int = 0
    kept: dict[int, _Trial] = field(default_factory=dict)
    last: _Trial | None = None
    signals: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.values = np.empty(self.count)
        self.error_sup = np.empty((self.count, self.n))
        self.velocity_sup = np.empty((self.count, self.n))
        self.substeps = array.array("q")
        self.methods: list[str] = []
        self.stiffness = array.array("d")

    def add(self, trial: _Trial) -> None:
        i = self.done
        self.values[i] = trial.V
        self.error_sup[i] = _sup(trial.Y["q_d"] - trial.Y["q"])
        self.velocity_sup[i] = _sup(trial.Y["qd_d"] - trial.Y["qd"])
        self.substeps.append(trial.stepping.substeps)
        self.methods.append(trial.stepping.method)
        self.stiffness.append(trial.stiffness)
        if self.last is not None and not self.keep_signals and self.last.k != 1:
            self.signals.pop(self.last.k, None)
        self.signals[trial.k] = {name: trial.Y[name] for name in self.plot_signals}
        if trial.k in self.keep:
            self.kept[trial.k] = trial
        self.last = trial
        self.done += 1

    def trial(self, k: int) -> _Trial:
        """A kept trial (one of ``keep``, or the last)."""
        if self.last is not None and self.last.k == k:
            return self.last
        return self.kept[k]

    def trials(self) -> TrialSequence:
        m = self.done
        return TrialSequence(
            self.error_sup[:m], self.velocity_sup[:m], self.values[:m], self.signals
        )


class _Ended(Exception):
    """The main run handed over no further trial: the half-step run ends there."""


class _HalfStep:
    """The half-step run: each trial of the main run again at half its step.

    The main run hands each finished trial to :meth:`add`.  Beside it (a
    thread), trial k runs as soon as the main run's trial k is handed over
    and the half-step run's own trial k - 1 is done; the main run waits
    once :data:`AHEAD` of its trials are waiting.  In step (no thread), it
    runs trial k within :meth:`add`.  It ends early when it diverges
    (``outcome["diverged"]``) or the main run stops handing over trials.

    Parameters
    ----------
    runner : _Runner
        On ``fast``: a runner of its own (a runner remembers its last check).
    fast : FastPath
        Its own, sharing the main run's compiled functions.
    count : int
        Trials.
    beside : bool
        Run in a thread beside the main run.
    """

    def __init__(self, runner: _Runner, fast: FastPath, count: int, beside: bool) -> None:
        self.gaps = np.zeros(count)
        self.deviation = 0.0
        self.outcome: dict[str, SimulationDiverged | None] = {}
        self._n = runner.n
        self._fast = fast
        self._main: _Trial | None = None
        self._handed: queue.SimpleQueue[_Trial | None] = queue.SimpleQueue()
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

    def _compare(self, fine: _Trial) -> None:
        main, n = self._main, self._n
        self.deviation = max(
            self.deviation, float(np.max(np.abs(main.X[:, : 2 * n] - fine.X[:, : 2 * n])))
        )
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

    def add(self, trial: _Trial) -> None:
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
class _Check:
    """What the CVODES check of trial k found: its deviations, or why it could not run."""

    k: int
    state: float = 0.0
    position: float = 0.0
    lyapunov: float = 0.0
    error: str | None = None


class _Checks:
    """The CVODES checks of chosen trials of the main run.

    :meth:`start` is called with each chosen trial once it is done.  Beside
    the main run, its check starts at once in a thread; otherwise it waits
    for :meth:`results`, after the main run.  The CVODES integrator is built
    in the calling thread, on the first :meth:`start`.
    """

    def __init__(self, setup: _Setup, runner: _Runner, stem: str, compiled: bool, beside: bool):
        self._setup, self._runner = setup, runner
        self._stem, self._compiled = stem, compiled
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="cvodes check") if beside else None
        self._started: dict[int, Future[_Check] | _Trial] = {}
        self.reference: CvodesPath | None = None

    def start(self, trial: _Trial) -> None:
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

    def _check(self, trial: _Trial) -> _Check:
        k, n = trial.k, self._runner.n
        try:
            X = self.reference.run(trial.x0, trial.U, trial.draw)
        except RuntimeError as exc:
            return _Check(k, error=f"trial {k}: {exc}")
        if not np.all(np.isfinite(X)):
            return _Check(k, error=f"trial {k}: CVODES returned non-finite states")
        ref = self._runner.finish(k, trial.x0, trial.U, trial.draw, X)
        diff = np.abs(trial.X[:, : 2 * n] - X[:, : 2 * n])
        return _Check(k, float(diff.max()), float(diff[:, :n].max()), abs(trial.V - ref.V))

    def results(self, chosen: Sequence[int], done: _Collector) -> list[_Check]:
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


def _draws(case: Case, trials: int) -> np.ndarray:
    """Tayebi's rand(k): one uniform draw in [0, 1] per trial from the case's seed."""
    return case.disturbance.draws(trials)


def _grid_field(case: Case) -> str:
    """The field to blame for a grid too large: T when even the default step would be."""
    if "dt" not in case.simulation:
        return "trajectory.T"
    points = case.trajectory.T / DEFAULT_STEP + 1
    too_long = 8.0 * points * 2 * case.model.n * GRID_COPIES > memory_limit()
    return "trajectory.T" if too_long else "simulation.dt"


def _grid(case: Case) -> tuple[np.ndarray, float]:
    T = case.trajectory.T
    dt = float(case.simulation.get("dt", DEFAULT_STEP))
    # Before anything grid-sized exists: the positions and velocities alone of the kept trials.
    points = T / dt + 1
    require(
        8.0 * points * 2 * case.model.n * GRID_COPIES,
        str(case.path),
        _grid_field(case),
        f"a grid of {points:.3g} points (T = {T:g} s, dt = {dt:g} s)",
    )
    steps = round(T / dt)
    if steps < 2 or abs(steps * dt - T) > 1e-9 * T:
        raise InputError(
            str(case.path),
            "simulation.dt",
            f"the step {dt:g} s must divide the horizon T = {T:g} s into whole steps",
        )
    return np.linspace(0.0, T, steps + 1), T / steps


def _trials(case: Case, scheme: Scheme, iterations: int | None) -> int:
    if iterations is not None:
        if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
            raise ArgumentError("iterations", f"must be a positive integer, got {iterations!r}")
        return iterations
    key = "periods" if scheme.policy == "continuous" else "iterations"
    return int(case.simulation.get(key, DEFAULT_ITERATIONS))


def _start(case: Case, times: np.ndarray) -> np.ndarray:
    q0 = case.trajectory.evaluate(times[:1], 0)[0]
    qd0 = case.trajectory.evaluate(times[:1], 1)[0]
    if case.initial_q is not None:
        q0 = case.initial_q
    if case.initial_qd is not None:
        qd0 = case.initial_qd
    return np.concatenate([q0, qd0]).astype(float)


def _verdict(values: np.ndarray, tolerances: np.ndarray) -> tuple[bool, float, list[dict]]:
    rises = np.diff(values)
    allowed = tolerances[:-1] + tolerances[1:]
    significant = rises > allowed
    # every significant rise, then the others in order, at most MAX_LISTED in all
    others = np.flatnonzero((rises > 0) & ~significant)
    listed = np.sort(np.concatenate([np.flatnonzero(significant), others])[:MAX_LISTED])
    increases = [
        {
            "k": int(k + 2),
            "rise": float(rises[k]),
            "tolerance": float(allowed[k]),
            "significant": bool(significant[k]),
        }
        for k in listed
    ]
    nonincreasing = not significant.any()
    largest = float(max(rises.max(initial=0.0), 0.0)) if len(rises) else 0.0
    return nonincreasing, largest, increases


def _sup(values: np.ndarray) -> np.ndarray:
    return np.max(np.abs(values), axis=0)


@dataclass
class _Setup:
    """Everything a run needs, built once from the case."""

    scheme_id: str
    times: np.ndarray
    dt: float
    eps: float
    constants: dict[str, float]
    plant: Plant
    law: Scheme
    loop: ClosedLoop
    trials: int
    draws: np.ndarray


def _setup(
    case: Case,
    scheme: str | None,
    iterations: int | None,
    constants: Mapping[str, float] | None,
    eps: float | None,
    dead_zone: float | None,
) -> _Setup:
    scheme_id = scheme or case.theorems[0]
    if scheme_id not in case.theorems:
        raise ArgumentError(
            "scheme",
            f"{scheme_id!r} is not among the case's theorems ({', '.join(case.theorems)})",
        )
    times, dt = _grid(case)
    width = float(eps if eps is not None else case.simulation.get("eps", DEFAULT_EPS))
    if not width > 0:
        raise ArgumentError("eps", f"must be positive, got {width!r}")
    if constants is None:
        constants = model_constants(case, required_constants(case, scheme_id), scheme_id)
    plant = Plant.from_case(case, width)
    law = make_scheme(case, scheme_id, plant, times, constants, dead_zone)
    if law.policy == "continuous" and not periodic(case):
        raise InputError(
            str(case.path),
            "trajectory.q_d",
            f"{scheme_id} runs period after period: q_d and its derivatives must agree at 0 and T",
        )
    trials = _trials(case, law, iterations)
    loop = closed_loop(plant, law)
    _require_memory(case, loop, law, len(times), trials, iterations is not None)
    return _Setup(
        scheme_id, times, dt, width, dict(constants), plant, law, loop, trials, _draws(case, trials)
    )


def _require_memory(
    case: Case, loop: ClosedLoop, law: Scheme, points: int, trials: int, explicit: bool
) -> None:
    """Refuse a run whose grid-sized arrays and per-trial summaries exceed the memory limit."""
    width = (
        loop.nx
        + 2 * loop.nu
        + 4 * loop.ns
        + 5
        + sum(s.stop - s.start for s in loop.layout.values())
    )
    grid = 8.0 * points * width * GRID_COPIES
    per_trial = float(trials) * (_PER_TRIAL + 16 * law.n)
    if per_trial > grid:
        key = "periods" if law.policy == "continuous" else "iterations"
        file, where = (ARGUMENTS, "iterations") if explicit else (case.path, f"simulation.{key}")
        what = f"{trials} trials (per-trial summaries)"
    else:
        file, where = case.path, _grid_field(case)
        what = f"{points} grid points x {width} values per point"
    require(grid + per_trial, str(file), where, what)


def _runner(setup: _Setup, case: Case, record: FastPath) -> _Runner:
    q_d, qd_d, _ = setup.plant.desired_on(setup.times)
    return _Runner(
        setup.law,
        setup.loop,
        record,
        np.hstack([q_d, qd_d]),
        _start(case, setup.times),
        setup.draws,
    )


def _collector(setup: _Setup, keep: set[int], all_signals: bool = True) -> _Collector:
    """A collector that keeps every trial's signals when asked and they fit in SIGNAL_BUDGET."""
    law = setup.law
    width = sum(
        s.stop - s.start for name, s in setup.loop.layout.items() if name in law.plot_signals
    )
    every = all_signals and 8.0 * len(setup.times) * width * setup.trials <= SIGNAL_BUDGET
    return _Collector(setup.trials, law.n, tuple(law.plot_signals), every, keep)


def _result(
    case: Case,
    setup: _Setup,
    done: _Collector,
    diverged: SimulationDiverged | None,
    tolerances: np.ndarray,
    integrator: dict[str, Any],
    clock: float,
    timings: dict[str, float],
) -> SimulationResult:
    values = done.values[: done.done]
    nonincreasing, largest, increases = _verdict(values, tolerances)
    integrator["tolerance"] = float(tolerances.max()) if len(tolerances) else 0.0
    integrator["tolerances"] = array.array("d", tolerances)
    integrator["diverged"] = diverged.to_json() if diverged else None
    law = setup.law
    settings = {"constants": setup.constants, "draws": array.array("d", setup.draws[: done.done])}
    settings |= law.settings()
    return SimulationResult(
        case=case.name,
        scheme=setup.scheme_id,
        title=case.title,
        equations=law.equations,
        lyapunov_unit=law.lyapunov_unit,
        joints=[j.name for j in case.model.joints],
        times=setup.times,
        requested=setup.trials,
        trials=done.trials(),
        lyapunov_nonincreasing=nonincreasing,
        max_increase=largest,
        increases=increases,
        integrator=integrator,
        seconds=time.perf_counter() - clock,
        diverged=diverged,
        settings=settings,
        timings=timings,
    )


def simulate(
    case: Case,
    iterations: int | None = None,
    progress: Progress | None = None,
    constants: Mapping[str, float] | None = None,
    *,
    scheme: str | None = None,
    eps: float | None = None,
    dead_zone: float | None = None,
    check: bool = True,
    cvodes_trials: Sequence[int] | None = None,
    substeps: int = 1,
    compiled: bool = True,
    all_signals: bool = True,
    parallel: bool | None = None,
) -> SimulationResult:
    """Simulate a case's scheme trial by trial and judge its Lyapunov-like sequence.

    Parameters
    ----------
    case : Case
    iterations : int, optional
        Trials (ILC) or periods (repetitive and adaptive laws); default the
        case's ``simulation.iterations`` / ``simulation.periods``, else
        :data:`DEFAULT_ITERATIONS`.
    progress : callable, optional
        ``progress(k, total)`` after each trial of the main run.
    constants : mapping of str to float, optional
        Model constants of the Lyapunov-like quantity
        (:func:`verify.simulate.schemes.required_constants`; for RCL and HRCL
        also the optional theorem constants it names).  When None they are
        computed by :func:`verify.simulate.constants.model_constants`.
    scheme : str, optional
        Which theorem of the case to run (default its first).
    eps : float, optional
        Width of the saturation replacing sign terms (Remark 7); default the
        case's ``simulation.eps``, else :data:`DEFAULT_EPS`.
    dead_zone : float, optional
        Width of Remark 2's dead zone for RCL (default none).
    check : bool
        Run the half-step and CVODES checks (default True).  Without them
        the verdict's tolerance is the floating-point floor only.
    cvodes_trials : sequence of int, optional
        Trials to check with CVODES (default the first and the last).
    substeps : int
        Fewest RK4 steps per grid interval (default 1); the stiffness
        control takes more where the loop is stiff, or RODAS3 where it is
        very stiff (:meth:`~verify.simulate.integrate.FastPath.stable_run`).
    compiled : bool
        Compile the fast path to C (default True; False uses CasADi's
        virtual machine, which is slower and gives the same numbers).
    all_signals : bool
        Keep the recorded signals of every trial when they fit in
        :data:`SIGNAL_BUDGET` (default True); False keeps those of the first
        and the last trial only, so that memory does not grow with the
        trials beyond a few numbers each.
    parallel : bool, optional
        Run the half-step run and the CVODES checks in threads beside the
        main run (default: when the process may use two or more cores).
        Only a compiled fast path runs beside (CasADi's virtual machine is
        not shared between threads).  The numbers are the same either way.

    Returns
    -------
    SimulationResult
        ``integrator`` holds ``method`` (a description naming the method of
        each trial and how it was compiled), ``methods`` (per trial: "RK4"
        or "RODAS3"), ``step`` (s), ``substeps`` (per trial: steps of that
        method per grid interval), ``eps`` (None when no sign was smoothed),
        ``cvodes_deviation`` (largest |state| deviation of the checked
        trials, positions and velocities), ``cvodes_position_deviation``
        (rad), ``cvodes_lyapunov_deviation``, ``cvodes_method`` (how CVODES
        evaluated the right-hand side), ``half_step_deviation``,
        ``tolerance`` (largest per-trial tolerance), ``tolerances`` and
        ``diverged``.

    Raises
    ------
    ArgumentError
        For a bad argument, naming the parameter (``scheme`` not among the
        case's theorems, ``iterations``, ``eps`` or ``substeps`` not
        positive, ``constants`` lacking one the scheme needs, a
        ``cvodes_trials`` entry that did not run).
    InputError
        For a case the simulator cannot run (grid not dividing the horizon,
        a repetitive law on a non-periodic trajectory).
    ComputationError
        When constants are needed and cannot be computed.
    """
    clock = time.perf_counter()
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ArgumentError("substeps", f"must be a positive integer, got {substeps!r}")
    setup = _setup(case, scheme, iterations, constants, eps, dead_zone)
    timings = {"build": time.perf_counter() - clock}
    mark = time.perf_counter()
    steps = len(setup.times) - 1
    stem = f"{case.name}-{setup.scheme_id}"
    functions = Functions(setup.loop, steps, len(sample_indices(steps)), stem, compiled)
    fast = FastPath(setup.loop, setup.times, functions, (str(case.path), _grid_field(case)))
    timings["compile"] = time.perf_counter() - mark
    runner = _runner(setup, case, fast)

    def stable(k, x0, U, draw, m):
        def bad(X):
            return runner.divergence(k, X) is not None

        return fast.stable_run(x0, U, draw, m, bad, substeps)

    chosen = {1, setup.trials} if cvodes_trials is None else set(cvodes_trials)
    done = _collector(setup, chosen, all_signals)
    beside = functions.native and (workers() >= 2 if parallel is None else bool(parallel))
    half = checks = None
    if check:
        twin = FastPath(setup.loop, setup.times, functions, fast.where)
        half = _HalfStep(_runner(setup, case, twin), twin, setup.trials, beside)
        checks = _Checks(setup, runner, stem, compiled, beside)
    outcome: dict[str, SimulationDiverged | None] = {}
    mark = time.perf_counter()
    try:
        for trial in runner.trials(stable, setup.trials, progress, outcome):
            done.add(trial)
            if half is not None:
                half.add(trial)
                if trial.k in chosen:
                    checks.start(trial)
        if half is not None:
            half.finish()
        diverged = outcome.get("diverged")
        # RODAS3's library is built when the first trial needs it: compiling, not integrating
        timings["fast"] = time.perf_counter() - mark - functions.stiff_seconds
        timings["compile"] += functions.stiff_seconds
        mark = time.perf_counter()
        if checks is not None and done.done:
            if cvodes_trials is None:
                chosen = {1, done.done}
                checks.start(done.trial(done.done))
            found = checks.results(sorted(chosen), done)
    finally:
        if half is not None:
            half.close()
        if checks is not None:
            checks.close()

    values = done.values[: done.done]
    tolerances = np.finfo(float).eps * steps * np.abs(values)
    integrator: dict[str, Any] = {
        "method": _method(functions, done.methods),
        "methods": done.methods,
        "step": setup.dt,
        "substeps": done.substeps,
        "stiffness": done.stiffness,
        "stability_limit": STABILITY,
        "max_substeps": MAX_SUBSTEPS,
        "rk4_limit": RK4_LIMIT,
        "eps": setup.eps if setup.plant.smoothed else None,
        "smoothed": list(setup.plant.smoothed),
        "cvodes_tolerance": CVODES_TOLERANCE,
        "cvodes_method": None,
        "cvodes_trials": [],
        "cvodes_deviation": None,
        "cvodes_position_deviation": None,
        "cvodes_lyapunov_deviation": None,
        "half_step_deviation": None,
        "half_step_diverged": None,
        "divergence_bounds": {"position_error": POSITION_BOUND, "velocity_error": VELOCITY_BOUND},
    }
    if check and done.done:
        integrator["half_step_deviation"] = half.deviation
        if half.outcome.get("diverged") is not None:
            integrator["half_step_diverged"] = half.outcome["diverged"].to_json()
        tolerances = np.maximum(tolerances, half.gaps[: done.done])
        if checks.reference is not None:
            integrator["cvodes_method"] = checks.reference.method
        _cvodes(found, tolerances, integrator)
        timings["cvodes"] = time.perf_counter() - mark
    return _result(case, setup, done, diverged, tolerances, integrator, clock, timings)


def simulate_reference(
    case: Case,
    iterations: int | None = None,
    progress: Progress | None = None,
    constants: Mapping[str, float] | None = None,
    *,
    scheme: str | None = None,
    eps: float | None = None,
    dead_zone: float | None = None,
    tolerance: float = CVODES_TOLERANCE,
) -> SimulationResult:
    """The same trials with CVODES as the integrator of every trial (a slow reference).

    The learning updates use CVODES's own states, so comparing the signals
    of this result with those of :func:`simulate` gives the fast path's
    deviation including its propagation through the learning.  Parameters
    as for :func:`simulate`; ``tolerance`` is CVODES's abstol and reltol.
    The verdict's tolerance is the floating-point floor only.
    """
    clock = time.perf_counter()
    setup = _setup(case, scheme, iterations, constants, eps, dead_zone)
    steps = len(setup.times) - 1
    functions = Functions(
        setup.loop, steps, len(sample_indices(steps)), f"{case.name}-{setup.scheme_id}"
    )
    runner = _runner(setup, case, FastPath(setup.loop, setup.times, functions))
    reference = CvodesPath(
        setup.loop, setup.times, tolerance, setup.law.restart, f"{case.name}-{setup.scheme_id}"
    )
    timings = {"build": time.perf_counter() - clock}

    def integrate(k, x0, U, draw, m):
        return reference.run(x0, U, draw), Stepping("CVODES", 0), float("nan")

    mark = time.perf_counter()
    done = _collector(setup, set())
    outcome: dict[str, SimulationDiverged | None] = {}
    for trial in runner.trials(integrate, setup.trials, progress, outcome):
        done.add(trial)
    timings["cvodes"] = time.perf_counter() - mark
    values = done.values[: done.done]
    integrator = {"method": reference.method, "step": setup.dt, "cvodes_tolerance": tolerance}
    integrator["eps"] = setup.eps if setup.plant.smoothed else None
    tolerances = np.finfo(float).eps * steps * np.abs(values)
    diverged = outcome.get("diverged")
    return _result(case, setup, done, diverged, tolerances, integrator, clock, timings)


def _method(functions: Functions, methods: Sequence[str]) -> str:
    """The ``method`` of the record: the method's description, or each one's with its trials."""
    described = {RK4: functions.method, STIFF: functions.stiff_method}
    runs: list[list] = []
    for k, name in enumerate(methods, start=1):
        if runs and runs[-1][0] == name:
            runs[-1][2] = k
        else:
            runs.append([name, k, k])
    if len(runs) <= 1:
        return described[runs[0][0] if runs else RK4]
    return "; ".join(
        f"{described[name]} on trial{'s' if last > first else ''} "
        f"{first}{f' to {last}' if last > first else ''}"
        for name, first, last in runs
    )


def _cvodes(found: Sequence[_Check], tolerances: np.ndarray, integrator: dict) -> None:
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
