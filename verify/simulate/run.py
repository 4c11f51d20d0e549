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
  epsilon) covers the rounding of the accumulated integrals;
* a value computed by a quadrature over the grid (DO-ILC's) carries that
  quadrature's estimated error
  (:meth:`~verify.simulate.schemes.Scheme.lyapunov_error`), the same in
  every run on the grid, so it adds to the others.

Side by side: where the process may use two cores and the fast path is
compiled, the half-step run follows the main run in a thread of its own
(:class:`~verify.simulate.checks.HalfStep`; it costs twice the main run, so
it sets the pace) and each CVODES check starts in another as soon as its
trial is done (:class:`~verify.simulate.checks.CvodesChecks`).  Trial k of the
half-step run depends only on its own trial k - 1 and on the method and
steps the main run chose for trial k, and a check only on its trial, so
the numbers are the same as one after the other (``parallel=False``),
which the tests compare.

The error estimate e_k of trial k is the largest of the first three plus
the quadrature's (measured estimates, not certificates).  The verdict on
the sequence is three-valued:

* **rises** where some ``V_{k+1} - V_k`` exceeds ``e_k + e_{k+1}``;
* **non-increasing** where none does, the resolution ``r = max_k e_k /
  max_k |V_k|`` is at most :data:`~verify.simulate.verdict.RESOLUTION`, the run finished, its errors
  were measured, the positions deviate by at most
  :data:`~verify.simulate.verdict.RESOLVED_DEVIATION` from the half-step run and from CVODES, and
  every trial stayed in the envelope the constants are certified over
  (:mod:`verify.simulate.envelope`: the theorem's hypothesis);
* **not resolved** otherwise, with the reasons: the run stopped, a trial
  left the envelope, the integrator does not resolve the loop, the error
  is as large as V.

Where the checks find that the fixed-step path does not resolve the loop,
the trials run again with CVODES as their integrator, at its tolerance and
at :data:`LOOSER` times it side by side, and that run is judged the same
way, its error estimates and deviation from the two tolerances
(:func:`_resolved`; the fixed-step run's record is kept beside it).  CVODES
locates no events: a loop whose stick-slip it cannot follow either stays
not resolved, and says so.

Divergence stops the run and is recorded, not raised
(:mod:`verify.simulate.trials`).  The parts: :mod:`verify.simulate.setup`
(what a run needs, built from the case), :mod:`verify.simulate.trials` (the
trial loop) and :mod:`verify.simulate.checks` (the half-step run and the
CVODES checks); this module runs them and judges the sequence.
"""

from __future__ import annotations

import array
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypedDict, Unpack

import numpy as np

from verify.case import Case
from verify.errors import ArgumentError
from verify.resources import workers
from verify.simulate import verdict
from verify.simulate.checks import AHEAD, CvodesCheck, CvodesChecks, HalfStep, record_checks
from verify.simulate.envelope import EnvelopeExit, TrialEnvelope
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
from verify.simulate.result import SimulationDiverged, SimulationResult
from verify.simulate.setup import (
    DEFAULT_EPS,
    DEFAULT_ITERATIONS,
    DEFAULT_STEP,
    GRID_COPIES,
    SIGNAL_BUDGET,
    Setup,
    grid_field,
    make_collector,
    make_runner,
    make_setup,
)
from verify.simulate.trials import (
    POSITION_BOUND,
    VELOCITY_BOUND,
    Collector,
    Integrate,
    Progress,
    Runner,
)
from verify.theorems import PRINTED

__all__ = [
    "AHEAD",
    "DEFAULT_EPS",
    "DEFAULT_ITERATIONS",
    "DEFAULT_STEP",
    "GRID_COPIES",
    "POSITION_BOUND",
    "SIGNAL_BUDGET",
    "VELOCITY_BOUND",
    "LawChoice",
    "simulate",
    "simulate_reference",
]

LOOSER = 100.0
"""The resolving run's second CVODES tolerance is this many times its first: the difference
of the two runs estimates the error of the first."""


def _result(
    case: Case,
    setup: Setup,
    done: Collector,
    diverged: SimulationDiverged | None,
    tolerances: np.ndarray,
    integrator: dict[str, Any],
    clock: float,
    timings: dict[str, float],
    envelope: TrialEnvelope,
    left: EnvelopeExit | None,
    measured: bool,
) -> SimulationResult:
    values = done.values[: done.done]
    judged = verdict.judge(
        values,
        tolerances,
        measured=measured,
        diverged=diverged,
        left=left,
        integrator=integrator,
    )
    integrator["tolerance"] = float(tolerances.max()) if len(tolerances) else 0.0
    integrator["tolerances"] = array.array("d", tolerances)
    integrator["diverged"] = diverged.to_json() if diverged else None
    law = setup.law
    settings = {
        "constants": setup.constants,
        "draws": array.array("d", setup.draws[: done.done]),
        "reading": setup.reading,
    }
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
        verdict=judged.verdict,
        resolution=judged.resolution,
        verdict_reason=judged.reason,
        max_increase=judged.max_increase,
        increases=judged.increases,
        envelope=envelope.to_json(),
        envelope_exit=left,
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
    sign: str | None = None,
    check: bool = True,
    cvodes_trials: Sequence[int] | None = None,
    substeps: int = 1,
    compiled: bool = True,
    all_signals: bool = True,
    parallel: bool | None = None,
    resolve: bool = True,
    reading: str = PRINTED,
    stage: Callable[[str], None] | None = None,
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
    sign : str, optional
        How Tayebi's sign terms are read (:data:`verify.simulate.sliding.SIGN_LAWS`):
        default the case's ``simulation.sign``, else ``"sgn"``, the theorems' own.
    check : bool
        Run the half-step and CVODES checks (default True).  Without them
        the error of the values is not measured and the sequence is not
        resolved.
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
    resolve : bool
        Where the checks find that the fixed-step path does not resolve the
        loop (its positions deviate by more than
        :data:`~verify.simulate.verdict.RESOLVED_DEVIATION`
        from CVODES or from the half-step run, or the half-step run
        diverged), run every trial again with CVODES as the integrator, at
        its tolerance and at :data:`LOOSER` times it side by side, and judge
        that run (default True; see :func:`_resolved`).
    reading : str
        The reading of record (:data:`verify.theorems.READINGS`) of the theorem
        quantities the law takes from the check (HRCL's split); another reading than
        the printed one is refused where the law takes none
        (:func:`verify.simulate.setup.check_reading`).
    stage : callable, optional
        ``stage(what)`` when the work after the main run's last trial starts (the
        half-step run and the CVODES checks finishing, then any resolving run), so
        that a progress bar at the last trial does not sit full while they run.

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
        ``half_step_position_deviation`` (rad), ``quadrature_error`` (the
        largest quadrature error of a value computed on the grid, 0 for a
        value integrated with the motion), ``tolerance`` (largest
        per-trial error estimate e_k), ``tolerances`` (the e_k) and
        ``diverged``.  Its ``verdict`` on the Lyapunov-like sequence is
        :data:`~verify.simulate.verdict.NON_INCREASING`, ``RISES`` or ``NOT_RESOLVED``, with its
        ``resolution`` and ``verdict_reason``; ``envelope_exit`` is the first
        grid point of a trial outside the certified envelope, if any.

    Raises
    ------
    ArgumentError
        For a bad argument, naming the parameter (``scheme`` not among the
        case's theorems, ``iterations``, ``eps`` or ``substeps`` not
        positive, ``constants`` lacking one the scheme needs, a
        ``cvodes_trials`` entry that did not run).
    InputError
        For a case the simulator cannot run (grid not dividing the horizon,
        a repetitive law on a non-periodic trajectory), or whose desired
        trajectory or initial state leaves its envelope (refused as the
        check refuses it: :func:`verify.check.envelope.envelope_of`).
    ComputationError
        When constants are needed and cannot be computed.
    """
    clock = time.perf_counter()
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ArgumentError("substeps", f"must be a positive integer, got {substeps!r}")
    setup = make_setup(case, scheme, iterations, constants, eps, dead_zone, sign, reading)
    envelope = TrialEnvelope(case)
    timings = {"build": time.perf_counter() - clock}
    mark = time.perf_counter()
    steps = len(setup.times) - 1
    stem = f"{case.name}-{setup.scheme_id}"
    functions = Functions(setup.loop, steps, len(sample_indices(steps)), stem, compiled)
    fast = FastPath(setup.loop, setup.times, functions, (str(case.path), grid_field(case)))
    timings["compile"] = time.perf_counter() - mark
    runner = make_runner(setup, case, fast)
    stable = _stable(runner, fast, substeps)
    chosen = {1, setup.trials} if cvodes_trials is None else set(cvodes_trials)
    done = make_collector(setup, chosen, all_signals)
    beside = functions.native and (workers() >= 2 if parallel is None else bool(parallel))
    half = checks = None
    if check:
        twin = FastPath(setup.loop, setup.times, functions, fast.where)
        half = HalfStep(make_runner(setup, case, twin), twin, setup.trials, beside)
        checks = CvodesChecks(setup, runner, stem, compiled, beside)
    outcome: dict[str, SimulationDiverged | None] = {}
    left: EnvelopeExit | None = None
    mark = time.perf_counter()
    try:
        for trial in runner.trials(stable, setup.trials, progress, outcome):
            done.add(trial)
            left = left or envelope.exit(trial.k, setup.times, trial.Y["q"], trial.Y["qd"])
            if half is not None:
                half.add(trial)
                if trial.k in chosen:
                    checks.start(trial)
        if half is not None:
            if stage is not None:
                stage(f"check the integration: half-step run, CVODES on {_trials_text(chosen)}")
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
    integrator = _fast_record(functions, done, setup)
    if check and done.done:
        tolerances = _with_checks(integrator, tolerances, half, checks, found, done.done)
        timings["cvodes"] = time.perf_counter() - mark
    # the quadrature's error is the same in the runs compared above: it adds to theirs
    tolerances = tolerances + done.quadrature[: done.done]
    integrator["quadrature_error"] = float(done.quadrature[: done.done].max(initial=0.0))
    result = _result(
        case, setup, done, diverged, tolerances, integrator, clock, timings, envelope, left, check
    )
    unresolved = verdict.unresolved_integrator(integrator, diverged is not None) if check else None
    if not resolve or result.verdict != verdict.NOT_RESOLVED or unresolved is None:
        return result
    if stage is not None:
        stage("resolve: every trial again with CVODES")
    return _resolved(case, setup, fast, result, unresolved, envelope, progress, compiled, clock)


def _trials_text(chosen: set[int]) -> str:
    """``"trials 1 and 40"``: the trials CVODES checks, as the stage names them."""
    numbers = [str(k) for k in sorted(chosen)]
    if len(numbers) == 1:
        return f"trial {numbers[0]}"
    return "trials " + ", ".join(numbers[:-1]) + " and " + numbers[-1]


def _stable(runner: Runner, fast: FastPath, substeps: int) -> Integrate:
    """The main run's integration of a trial: stable steps, stopping where it diverges."""

    def stable(k, x0, U, draw, m):
        def bad(X):
            return runner.divergence(k, X) is not None

        return fast.stable_run(x0, U, draw, m, bad, substeps)

    return stable


def _fast_record(functions: Functions, done: Collector, setup: Setup) -> dict[str, Any]:
    """The record of the fast path's run, before the checks add theirs."""
    return {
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
        "half_step_position_deviation": None,
        "half_step_diverged": None,
        "divergence_bounds": {"position_error": POSITION_BOUND, "velocity_error": VELOCITY_BOUND},
    }


def _with_checks(
    integrator: dict[str, Any],
    tolerances: np.ndarray,
    half: HalfStep,
    checks: CvodesChecks,
    found: Sequence[CvodesCheck],
    trials: int,
) -> np.ndarray:
    """Record the half-step run and the CVODES checks; the tolerances, each check's gap joined."""
    integrator["half_step_deviation"] = half.deviation
    integrator["half_step_position_deviation"] = half.position_deviation
    if half.outcome.get("diverged") is not None:
        integrator["half_step_diverged"] = half.outcome["diverged"].to_json()
    tolerances = np.maximum(tolerances, half.gaps[:trials])
    if checks.reference is not None:
        integrator["cvodes_method"] = checks.reference.method
    record_checks(found, tolerances, integrator)
    return tolerances


def _by_cvodes(path: CvodesPath) -> Integrate:
    """A trial's integration by CVODES on ``path`` (no fixed steps, no sampled stiffness)."""

    def integrate(k, x0, U, draw, m):
        return path.run(x0, U, draw), Stepping("CVODES", 0), float("nan")

    return integrate


def _resolved(
    case: Case,
    setup: Setup,
    fast: FastPath,
    fixed: SimulationResult,
    unresolved: str,
    envelope: TrialEnvelope,
    progress: Progress | None,
    compiled: bool,
    clock: float,
) -> SimulationResult:
    """The trials again with CVODES as their integrator, for a loop the fixed-step path
    does not resolve (``unresolved`` says why), judged on that run.

    Two CVODES runs go trial by trial side by side, at :data:`CVODES_TOLERANCE`
    and :data:`LOOSER` times it, each learning from its own states; the
    error estimate of the first's V_k is twice their difference (plus the
    floor and the quadrature's), and their largest difference of the
    positions is the deviation that decides whether CVODES resolves the
    loop.  The fixed-step run's record is kept under ``fixed_step``.  Where
    CVODES fails, the fixed-step result is returned with the failure added
    to its reason.
    """
    mark = time.perf_counter()
    stem = f"{case.name}-{setup.scheme_id}"
    tolerances = (CVODES_TOLERANCE, LOOSER * CVODES_TOLERANCE)
    paths = [
        CvodesPath(setup.loop, setup.times, tol, setup.law.restart, stem, compiled)
        for tol in tolerances
    ]
    outcomes: list[dict[str, SimulationDiverged | None]] = [{}, {}]
    tight, loose = (
        make_runner(setup, case, fast).trials(
            _by_cvodes(path), setup.trials, progress if n == 0 else None, outcomes[n]
        )
        for n, path in enumerate(paths)
    )
    done = make_collector(setup, set())
    gaps = np.zeros(setup.trials)
    deviation = position = 0.0
    left: EnvelopeExit | None = None
    n = setup.law.n
    try:
        for first, second in zip(tight, loose, strict=False):
            done.add(first)
            left = left or envelope.exit(first.k, setup.times, first.Y["q"], first.Y["qd"])
            gaps[first.k - 1] = 2.0 * abs(first.V - second.V)
            diff = np.abs(first.X[:, : 2 * n] - second.X[:, : 2 * n])
            deviation = max(deviation, float(diff.max()))
            position = max(position, float(diff[:, :n].max()))
    except RuntimeError as exc:
        fixed.integrator["resolve_error"] = f"CVODES on every trial failed: {exc}"
        fixed.verdict_reason += f"; CVODES, run on every trial to resolve it, failed ({exc})"
        return fixed
    fixed_step = {
        key: fixed.integrator.get(key)
        for key in (
            "method",
            "half_step_deviation",
            "half_step_position_deviation",
            "cvodes_deviation",
            "cvodes_position_deviation",
            "cvodes_lyapunov_deviation",
        )
    }
    fixed_step |= {"verdict": fixed.verdict, "reason": fixed.verdict_reason}
    values = done.values[: done.done]
    steps = len(setup.times) - 1
    errors = np.finfo(float).eps * steps * np.abs(values) + gaps[: done.done]
    errors = errors + done.quadrature[: done.done]
    diverged = outcomes[0].get("diverged")
    integrator = {
        "method": paths[0].method,
        "step": setup.dt,
        "eps": fixed.integrator.get("eps"),
        "smoothed": fixed.integrator.get("smoothed"),
        "cvodes_tolerance": CVODES_TOLERANCE,
        "resolved_by": f"CVODES on every trial, because {unresolved}",
        "looser_tolerance": tolerances[1],
        "looser_deviation": deviation,
        "looser_position_deviation": position,
        "looser_diverged": None
        if outcomes[1].get("diverged") is None
        else outcomes[1]["diverged"].to_json(),
        "quadrature_error": float(done.quadrature[: done.done].max(initial=0.0)),
        "fixed_step": fixed_step,
    }
    timings = fixed.timings | {"resolve": time.perf_counter() - mark}
    return _result(
        case, setup, done, diverged, errors, integrator, clock, timings, envelope, left, True
    )


class LawChoice(TypedDict, total=False):
    """The keyword arguments of :func:`simulate` that choose the law and how its sign terms
    are read, as :func:`simulate_reference` takes them on."""

    scheme: str | None
    eps: float | None
    dead_zone: float | None
    sign: str | None


def simulate_reference(
    case: Case,
    iterations: int | None = None,
    progress: Progress | None = None,
    constants: Mapping[str, float] | None = None,
    *,
    tolerance: float = CVODES_TOLERANCE,
    **law: Unpack[LawChoice],
) -> SimulationResult:
    """The same trials with CVODES as the integrator of every trial (a slow reference).

    The learning updates use CVODES's own states, so comparing the signals
    of this result with those of :func:`simulate` gives the fast path's
    deviation including its propagation through the learning.  Parameters
    as for :func:`simulate` (``law``: its ``scheme``, ``eps``, ``dead_zone`` and
    ``sign``); ``tolerance`` is CVODES's abstol and reltol.
    No check measures CVODES's own error, so the sequence is "not resolved"
    unless it rises beyond the floating-point floor.
    """
    clock = time.perf_counter()
    scheme, eps, dead_zone, sign = (law.get(k) for k in ("scheme", "eps", "dead_zone", "sign"))
    setup = make_setup(case, scheme, iterations, constants, eps, dead_zone, sign)
    steps = len(setup.times) - 1
    stem = f"{case.name}-{setup.scheme_id}"
    functions = Functions(setup.loop, steps, len(sample_indices(steps)), stem)
    runner = make_runner(setup, case, FastPath(setup.loop, setup.times, functions))
    reference = CvodesPath(setup.loop, setup.times, tolerance, setup.law.restart, stem)
    timings = {"build": time.perf_counter() - clock}
    envelope = TrialEnvelope(case)
    mark = time.perf_counter()
    done = make_collector(setup, set())
    outcome: dict[str, SimulationDiverged | None] = {}
    left: EnvelopeExit | None = None
    for trial in runner.trials(_by_cvodes(reference), setup.trials, progress, outcome):
        done.add(trial)
        left = left or envelope.exit(trial.k, setup.times, trial.Y["q"], trial.Y["qd"])
    timings["cvodes"] = time.perf_counter() - mark
    values = done.values[: done.done]
    integrator = {"method": reference.method, "step": setup.dt, "cvodes_tolerance": tolerance}
    integrator["eps"] = setup.eps if setup.plant.smoothed else None
    tolerances = np.finfo(float).eps * steps * np.abs(values) + done.quadrature[: done.done]
    diverged = outcome.get("diverged")
    return _result(
        case, setup, done, diverged, tolerances, integrator, clock, timings, envelope, left, False
    )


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
