"""Everything a run needs, built from the case before its first trial.

:func:`make_setup` checks the arguments, lays the time grid, counts the
trials, takes the constants (computing them where none are given:
:func:`verify.simulate.constants.model_constants`), builds the plant, the
scheme and the closed loop, and plans the run's memory before anything
grid-sized exists (:func:`verify.resources.require`, naming
``simulation.dt`` / ``trajectory.T`` or the number of trials);
:func:`make_runner` and :func:`make_collector` build the trial loop and
what it keeps on that setup.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from verify.case import Case
from verify.errors import ARGUMENTS, ArgumentError, InputError
from verify.resources import memory_limit, require
from verify.simulate.checks import AHEAD
from verify.simulate.constants import HRCL_QUANTITIES, model_constants
from verify.simulate.integrate import FastPath
from verify.simulate.loop import ClosedLoop, closed_loop
from verify.simulate.plant import Plant
from verify.simulate.schemes import Scheme, make_scheme, periodic, required_constants
from verify.simulate.sliding import DEFAULT_SIGN_LAW, SIGN_LAWS
from verify.simulate.trials import Collector, Runner
from verify.theorems import PRINTED, READINGS, get_theorem

__all__ = [
    "DEFAULT_EPS",
    "DEFAULT_ITERATIONS",
    "DEFAULT_STEP",
    "GRID_COPIES",
    "SIGNAL_BUDGET",
    "Setup",
    "grid_field",
    "make_collector",
    "make_runner",
    "make_setup",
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

GRID_COPIES = 10 + AHEAD
"""Grid-sized arrays (states, outputs, inputs) alive at once: the trial being run, its
half-step twin and the main run's trial it is compared with, the kept first and last
trials, the learning inputs of the next trials of both runs, the states of a CVODES check
under way, and the AHEAD trials waiting for the half-step run."""

SIGNAL_BUDGET = 256 << 20
"""Bytes of recorded signals kept for the figures; beyond it only the first and the last
trial keep theirs (the figures over all trials then show those two)."""

_PER_TRIAL = 8 * 12
"""Bytes kept per trial besides its sup-norm errors: V, its quadrature error, half-step gap,
substeps, method, stiffness, draw, and the tolerances (floor, combined, and the copy in the
result)."""


def _draws(case: Case, trials: int) -> np.ndarray:
    """Tayebi's rand(k): one uniform draw in [0, 1] per trial from the case's seed."""
    return case.disturbance.draws(trials)


def grid_field(case: Case) -> str:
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
        grid_field(case),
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


@dataclass
class Setup:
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
    reading: str = PRINTED
    """The reading of record of the theorem quantities the law took (:func:`check_reading`)."""


def make_setup(
    case: Case,
    scheme: str | None,
    iterations: int | None,
    constants: Mapping[str, float] | None,
    eps: float | None,
    dead_zone: float | None,
    sign: str | None = None,
    reading: str = PRINTED,
) -> Setup:
    """The setup of a run; ``sign`` names the sign law (default the case's, else sgn),
    ``reading`` the reading of record of the theorem quantities the law takes
    (:func:`check_reading`).

    Raises
    ------
    ArgumentError
        For a bad argument, naming the parameter (``sign`` not in
        :data:`verify.simulate.sliding.SIGN_LAWS`, among others; a ``reading``
        that changes nothing the law takes).
    """
    scheme_id = scheme or case.theorems[0]
    if scheme_id not in case.theorems:
        raise ArgumentError(
            "scheme",
            f"{scheme_id!r} is not among the case's theorems ({', '.join(case.theorems)})",
        )
    check_reading(case, scheme_id, reading)
    times, dt = _grid(case)
    width = float(eps if eps is not None else case.simulation.get("eps", DEFAULT_EPS))
    if not width > 0:
        raise ArgumentError("eps", f"must be positive, got {width!r}")
    if constants is None:
        constants = model_constants(case, required_constants(case, scheme_id), scheme_id, reading)
    law_name = sign if sign is not None else case.simulation.get("sign", DEFAULT_SIGN_LAW)
    if law_name not in SIGN_LAWS:
        raise ArgumentError("sign", f"expected one of {', '.join(SIGN_LAWS)}, got {law_name!r}")
    plant = Plant.from_case(case, width, law_name)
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
    draws = _draws(case, trials)
    return Setup(
        scheme_id, times, dt, width, dict(constants), plant, law, loop, trials, draws, reading
    )


def check_reading(case: Case, scheme_id: str, reading: str) -> None:
    """Refuse a reading of record that would not change the simulated loop.

    A reading (:data:`verify.theorems.READINGS`) changes a formula of a theorem's
    quantities (Sadegh et al.'s Q12 of (3.21)); the simulation takes such quantities
    only where its law is set from the check (HRCL's split, :data:`HRCL_QUANTITIES`).
    Elsewhere both readings run the same loop, and accepting the other one would
    suggest a run under it: the refusal says why and where the reading does apply.

    Raises
    ------
    ArgumentError
        For a reading not in :data:`READINGS`, or one other than the printed on a
        scheme whose law takes no quantity a reading changes.
    """
    if reading not in READINGS:
        raise ArgumentError("reading", f"expected one of {', '.join(READINGS)}, got {reading!r}")
    if reading == PRINTED:
        return
    theorem = get_theorem(scheme_id, base_law=case.base_law, file=str(case.path))
    if not theorem.readings:
        raise ArgumentError(
            "reading",
            f"{scheme_id} has one reading only (it re-derives no formula of its paper), so "
            f"there is no {reading} reading to simulate",
        )
    taken = set(required_constants(case, scheme_id)) & set(HRCL_QUANTITIES)
    if not taken:
        changed = ", ".join(sorted({line.split(":")[0] for line in theorem.readings[reading]}))
        raise ArgumentError(
            "reading",
            f"the readings of {scheme_id} differ in {changed}, which its conditions read but "
            f"its simulated law does not, so the {reading} reading runs the same loop as the "
            f"printed one; check --reading {reading} decides the conditions under it",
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
        file, where = case.path, grid_field(case)
        what = f"{points} grid points x {width} values per point"
    require(grid + per_trial, str(file), where, what)


def make_runner(setup: Setup, case: Case, record: FastPath) -> Runner:
    q_d, qd_d, _ = setup.plant.desired_on(setup.times)
    return Runner(
        setup.law,
        setup.loop,
        record,
        np.hstack([q_d, qd_d]),
        _start(case, setup.times),
        setup.draws,
    )


def make_collector(setup: Setup, keep: set[int], all_signals: bool = True) -> Collector:
    """A collector that keeps every trial's signals when asked and they fit in SIGNAL_BUDGET."""
    law = setup.law
    width = sum(
        s.stop - s.start for name, s in setup.loop.layout.items() if name in law.plot_signals
    )
    every = all_signals and 8.0 * len(setup.times) * width * setup.trials <= SIGNAL_BUDGET
    return Collector(setup.trials, law.n, tuple(law.plot_signals), every, keep)
