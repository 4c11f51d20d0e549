"""Solving a tuning program, with the checker as the oracle of its solution.

A :class:`Setup` (a formulation's context, objective, margin, caps) is
compiled into a :class:`Program` (:mod:`verify.tune.programs`) and solved
with Clarabel (:func:`run`), searching the scalar the program leaves out by
bracketing, bisection and golden section (:mod:`verify.tune.optimise`'s
docstring says why that search finds the optimum).  :func:`finish` hands the
solution to the checker (:class:`verify.theorems.TheoremInstance`): the
scaling of a gain the checker needs, then the rounding to six digits.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from verify.errors import ArgumentError, InputError
from verify.theorems import Theorem, TheoremInstance, Value
from verify.theorems.values import eigen_value
from verify.tune.programs import SIGNIFICANT, Context, Formulation, formulate, round_up
from verify.tune.result import nearest

__all__ = ["CLARABEL", "Program", "Setup", "finish", "golden", "ok", "program_objective", "run"]

_REL = 1e-9  # relative resolution of the scalar searches
# tighter than Clarabel's 1e-8 defaults, so that an optimum sitting on a margin rounds up
# onto it rather than a few 1e-9 below it
CLARABEL = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}


# -- the checker as oracle -------------------------------------------------------------


def _oracle(
    instance: TheoremInstance, gains: dict[str, np.ndarray], conditions: list[str] | None = None
) -> dict[str, str]:
    """Verdict of the theorem's conditions (default: all) for candidate gains, by the
    checker's code."""
    # each candidate float stands for the decimal the written file will hold
    try:
        return instance.verdicts(gains, conditions=conditions)
    except InputError:
        ids = conditions or [c.id for c in instance.theorem.all_conditions]
        return dict.fromkeys(ids, "fails")


def _holds(verdicts: dict[str, str]) -> bool:
    return all(v == "holds" for v in verdicts.values())


def _largest_eigenvalue(value: np.ndarray) -> float:
    if value.ndim == 0:
        return float(value)
    if value.ndim == 1:
        return float(np.max(value))
    return eigen_value(value, "max").hi


# -- solving -----------------------------------------------------------------------------


@dataclass
class Setup:
    ctx: Context
    objective: str
    margin: float
    caps: dict[str, float]
    tol: float


def program_objective(f: Formulation, objective: str, m: cp.Variable):
    if objective == "nearest":
        return cp.Minimize(f.distance)
    if objective == "margin":
        return cp.Maximize(m)
    if objective == "trace":
        return cp.Minimize(sum(f.trace.values()))
    if objective == "torque":
        if f.torque is None:
            raise ArgumentError(
                "objective", f"the torque objective has no convex statement here: {f.torque_reason}"
            )
        rest = [v for k, v in f.lmax.items() if k not in f.torque_gains]
        return cp.Minimize(f.torque + sum(rest))
    return cp.Minimize(sum(f.lmax.values()))


class Program:
    """The compiled program of one setup, without one dropped condition."""

    def __init__(self, setup: Setup, drop: str | None) -> None:
        self.m = cp.Variable(nonneg=True, name="margin")
        self.f = formulate(setup.ctx, self.m)
        f = self.f
        tagged = list(f.constraints)
        search = f.search.name if f.search else None
        for name, cap in setup.caps.items():
            if name not in f.lmax:
                raise ArgumentError("caps", f"{name} is not a gain tune chooses here")
            if not (cap > 0 and math.isfinite(cap)):
                raise ArgumentError("caps", f"{name}: must be a positive number")
            if name != search:
                tagged.append((f"cap:{name}", f.lmax[name] <= cap))
        self.tags = [t for t, _ in tagged] + list(f.impossible)
        if search and search in setup.caps:
            self.tags.append(f"cap:{search}")
        self.search_cap = setup.caps.get(search) if search and drop != f"cap:{search}" else None
        self.blocked = any(t != drop for t in f.impossible)
        cons = [c for t, c in tagged if t != drop]
        if setup.objective == "margin":
            cons.append(self.m >= setup.margin)
        else:
            cons.append(self.m == setup.margin)
        self.problem = cp.Problem(program_objective(f, setup.objective, self.m), cons)

    def solve(self, s: float | None = None) -> tuple[str, float | None]:
        if self.blocked:
            return "infeasible", None
        if s is not None:
            self.f.search.set(s)
        try:
            with warnings.catch_warnings():
                # an inaccurate solution is reported by the status; the oracle then decides
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=cp.CLARABEL, **CLARABEL)
        except cp.SolverError:
            return "solver_error", None
        status = self.problem.status
        value = self.problem.value if status in ("optimal", "optimal_inaccurate") else None
        return status, value

    def values(self) -> dict[str, np.ndarray]:
        return {k: g.value() for k, g in self.f.free.items()}


def ok(status: str) -> bool:
    return status in ("optimal", "optimal_inaccurate")


def _bisect(pred: Callable[[float], bool], bad: float, good: float, rel: float = _REL) -> float:
    """The point where ``pred`` turns true, to relative ``rel``, from the ``good`` side.

    A ``rel`` finer than the floats resolve (``--margin 1e-300`` asks for a tenth of it)
    ends where no float lies strictly between the two ends: the loop always ends.
    """
    while abs(good - bad) > rel * abs(good):
        mid = math.sqrt(bad * good) if bad > 0 and good > 0 else (bad + good) / 2
        if not min(bad, good) < mid < max(bad, good):
            break
        if pred(mid):
            good = mid
        else:
            bad = mid
    return good


def golden(value: Callable[[float], float], lo: float, hi: float, tol: float) -> float:
    """Minimiser of a unimodal function on [lo, hi] by golden-section search, to ``tol``."""
    ratio = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = value(c), value(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = value(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = value(d)
    return min((lo, hi, c, d), key=value)


def _searched(program: Program) -> tuple[str, float | None]:
    """Solve over the searched scalar: bracket the feasible interval, then golden section."""
    start, cap = program.f.search.start, program.search_cap
    if cap is not None:
        start = min(start, cap)

    def feasible(s: float) -> bool:
        return (cap is None or s <= cap) and ok(program.solve(s)[0])

    seed = next(
        (s for k in range(60) for s in (start * 2.0**k, start * 2.0**-k) if feasible(s)), None
    )
    if seed is None:
        return program.solve(start)[0] if cap is None else "infeasible", None
    low = seed
    while low > 1e-12 and feasible(low / 2):
        low /= 2
    lo = _bisect(feasible, low / 2, low)
    high = seed
    for _ in range(20):
        if not feasible(high * 2):
            high = _bisect(feasible, high * 2, high)
            break
        high *= 2

    def value(s: float) -> float:
        status, v = program.solve(s)
        if not ok(status):
            return math.inf
        return v if program.problem.objective.NAME == "minimize" else -v

    best = golden(value, lo, high, _REL * high)
    # the case's own value is a candidate too: the nearest objective's optimum often sits
    # on it, which a search to a tolerance relative to the bracket would only approach
    if lo <= start <= high and value(start) <= value(best):
        best = start
    status, _ = program.solve(best)
    return status, best


def run(
    setup: Setup, drop: str | None = None, at: float | None = None
) -> tuple[Program, str, float | None]:
    """Solve a setup: searching the scalar the program leaves out, or at ``at`` when given."""
    program = Program(setup, drop)
    if program.f.search is None or at is not None:
        status, _ = program.solve(at)
        return program, status, at
    status, s = _searched(program)
    return program, status, s


# -- finishing: checker oracle, scale search, rounding ------------------------------------

_CAP_TOL = 1e-6  # relative slack on a cap, covering the solver's accuracy


def _ceil(x: float) -> float:
    """``x`` rounded up to ``SIGNIFICANT`` significant digits."""
    return round_up(x, SIGNIFICANT)


def _within(gains: dict[str, np.ndarray], caps: dict[str, float]) -> bool:
    return all(_largest_eigenvalue(gains[k]) <= c * (1 + _CAP_TOL) for k, c in caps.items())


def _scale_factor(robust: Callable[[float], bool], rel: float) -> float | None:
    """The smallest factor >= 1 (to relative ``rel``) at which ``robust`` holds, by
    bracketing (times 1.5, up to 2^20) and bisection; None when it never does."""
    k = 1.0
    while not robust(k) and k < 2.0**20:
        k *= 1.5
    if not robust(k):
        return None
    return _bisect(robust, k / 1.5, k, rel)


def finish(
    setup: Setup, theorem: Theorem, program: Program, s: float | None
) -> tuple[str, dict[str, np.ndarray], tuple[str, ...], list[str]]:
    """Status, gains, failing conditions and notes after the checker's oracle has spoken."""
    ctx, f = setup.ctx, program.f
    free = program.values()
    exact = TheoremInstance(theorem, ctx.case, ctx.values)

    def table(values: dict[str, np.ndarray], scalar: float | None) -> dict[str, np.ndarray]:
        return {**ctx.case.gains, **f.finish(values, scalar)}

    def good(values: dict[str, np.ndarray], scalar: float | None) -> bool:
        gains = table(values, scalar)
        return _within(gains, setup.caps) and _holds(_oracle(exact, gains))

    # Any other certified enclosure of a constant to the same relative gap tol (the
    # re-check's) lies within tol |x| of this one, so conditions that hold on the intervals
    # widened by that much hold on the re-check's too (up to the reported split, which the
    # checker takes at the estimates; constants not bounded to tol, such as l_c, come out
    # of the same computation again).  Only the conditions the scaling is to mend are asked
    # of the widened intervals: the others already hold on the exact ones (``good``).
    widened = {
        k: Value(
            v.lo - setup.tol * max(abs(v.lo), abs(v.hi)),
            v.hi + setup.tol * max(abs(v.lo), abs(v.hi)),
            v.est,
        )
        for k, v in ctx.values.items()
    }
    robustly = TheoremInstance(theorem, ctx.case, widened)

    def robust(values: dict[str, np.ndarray], scalar: float | None, conditions: list[str]) -> bool:
        gains = table(values, scalar)
        return _within(gains, setup.caps) and _holds(_oracle(robustly, gains, conditions))

    notes: list[str] = []
    if not good(free, s):
        # the gains every condition the checker does not certify reads, in the law's order
        failing = [k for k, v in _oracle(exact, table(free, s)).items() if v != "holds"]
        candidates = [k for k in f.free if failing and all(k in theorem.needs(c) for c in failing)]
        for name in candidates:

            def scaled(x: float, name: str = name, base=free) -> dict[str, np.ndarray]:
                return {**base, name: base[name] * x}

            # to a tenth of the margin the factor is then backed off by
            k = _scale_factor(lambda x: robust(scaled(x), s, failing), setup.margin / 10)
            if k is None:
                continue
            # the smallest factor sits on the boundary: back off by the margin
            backed = robust(scaled(k * (1 + setup.margin)), s, failing)
            k = k * (1 + setup.margin) if backed else k
            free = scaled(k)
            notes.append(
                f"{name} scaled by {k:.6g} beyond the program's value so that the checker's "
                f"conditions hold on the constants' intervals widened by tol (checker as oracle)"
            )
            break
    if not good(free, s):
        verdicts = _oracle(exact, table(free, s))
        failing = tuple(k for k, v in verdicts.items() if v != "holds")
        if not _within(table(free, s), setup.caps):
            failing += tuple(f"cap:{k}" for k in setup.caps)
        return "oracle_failed", table(free, s), failing, notes
    # nearest first: an optimum on a round number stays on it; up when nearest breaks it
    for how, step in (("to", nearest), ("up to", _ceil)):
        rounded = {k: np.vectorize(step)(v) for k, v in free.items()}
        s_rounded = None if s is None else step(s)
        if good(rounded, s_rounded):
            free, s = rounded, s_rounded
            notes.append(f"gains rounded {how} {SIGNIFICANT} significant digits")
            break
    for k, g in f.free.items():
        g.var.value = free[k] if free[k].ndim else float(free[k])
    if f.search is not None:
        f.search.set(s)
    return "optimal", table(free, s), (), notes
