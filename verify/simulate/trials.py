"""The trial loop of one scheme on one integrator, and what is kept of its trials.

:class:`Runner` runs the trials (or periods) one at a time, each integrated
by the function it is given (the fast path, its half-step twin, or CVODES),
and updates the learning input between them; :class:`Collector` keeps a few
numbers per trial in preallocated arrays and the few whole trials still
needed (the first, the last, those a CVODES check compares), so memory does
not grow with the number of trials.

Divergence: after every trial the states are checked; the first grid point
where a state is NaN or infinite, or a position error exceeds
:data:`POSITION_BOUND` or a velocity error :data:`VELOCITY_BOUND`, stops the
run and is recorded as a :class:`~verify.simulate.result.SimulationDiverged`
(no exception reaches the caller).
"""

from __future__ import annotations

import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from verify.simulate.integrate import RK4, FastPath, Stepping
from verify.simulate.loop import ClosedLoop
from verify.simulate.result import SimulationDiverged, TrialSequence
from verify.simulate.schemes import Scheme

__all__ = [
    "POSITION_BOUND",
    "VELOCITY_BOUND",
    "Collector",
    "Integrate",
    "Progress",
    "Runner",
    "Trial",
]

POSITION_BOUND = 100.0
"""A position error above this (rad) counts as divergence."""

VELOCITY_BOUND = 1.0e4
"""A velocity error above this (rad/s) counts as divergence."""

_START = Stepping(RK4, 1)
"""What the first trial tries: one RK4 step per grid interval."""

Progress = Callable[[int, int], None]
Integrate = Callable[
    [int, np.ndarray, np.ndarray, float, Stepping], tuple[np.ndarray, Stepping, float]
]


@dataclass
class Trial:
    """One integrated trial: its start, input, grid states and outputs.

    ``quadrature`` is the scheme's estimate of the error of V that every run on
    the grid shares (:meth:`~verify.simulate.schemes.Scheme.lyapunov_error`).
    """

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
    quadrature: float = 0.0


class Runner:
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

    def finish(self, k: int, x0, U, draw, X) -> Trial:
        Y = self.outputs(X, U, draw)
        U_next = self.scheme.next_input(U, Y)
        V = self.scheme.lyapunov(Y, U_next)
        return Trial(k, x0, U, draw, X, Y, U_next, V, quadrature=self.scheme.lyapunov_error(Y))

    def trials(
        self,
        integrate: Integrate,
        count: int,
        progress: Progress | None = None,
        outcome: dict[str, SimulationDiverged | None] | None = None,
    ) -> Iterator[Trial]:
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
class Collector:
    """Per-trial summaries in preallocated arrays, and the few whole trials still needed."""

    count: int
    n: int
    plot_signals: tuple[str, ...]
    keep_signals: bool
    keep: set[int]
    done: int = 0
    kept: dict[int, Trial] = field(default_factory=dict)
    last: Trial | None = None
    signals: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.values = np.empty(self.count)
        self.quadrature = np.empty(self.count)
        self.error_sup = np.empty((self.count, self.n))
        self.velocity_sup = np.empty((self.count, self.n))
        self.substeps = array.array("q")
        self.methods: list[str] = []
        self.stiffness = array.array("d")

    def add(self, trial: Trial) -> None:
        i = self.done
        self.values[i] = trial.V
        self.quadrature[i] = trial.quadrature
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

    def trial(self, k: int) -> Trial:
        """A kept trial (one of ``keep``, or the last)."""
        if self.last is not None and self.last.k == k:
            return self.last
        return self.kept[k]

    def trials(self) -> TrialSequence:
        m = self.done
        return TrialSequence(
            self.error_sup[:m], self.velocity_sup[:m], self.values[:m], self.signals
        )


def _sup(values: np.ndarray) -> np.ndarray:
    return np.max(np.abs(values), axis=0)
