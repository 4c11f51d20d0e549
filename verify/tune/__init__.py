"""Stage 6: gains the checker certifies, found by convex programs.

:func:`tune` states the conditions of one theorem as a convex program over
the gains the theorem lets an engineer choose (:mod:`verify.tune.programs`
generates it from the theorem's own expressions through
:mod:`verify.tune.translate`, or answers "not supported" where a condition
has no convex statement), solves it with Clarabel, writes a new case file
with only its ``[gains]`` table replaced, and re-checks that file with
:func:`verify.check.check_case`: the re-check, not the program, has the
final word (``verified``).

Objectives
----------
``"nearest"`` (the default)
    the smallest change to the case's gains that makes the theorem hold with
    the margin: minimise the relative distance of the chosen gains to the
    case's (:mod:`verify.tune.programs`: per-entry relative changes, the
    relative Frobenius distance for a full matrix), a convex objective, so an
    engineer's gains that already meet the conditions come back unchanged up
    to the margin, and a gain that must move moves only as far as needed;
``"gains"``
    the smallest gains: minimise the sum over the tuned gains of their
    largest eigenvalues (a scalar gain counts as itself);
``"trace"``
    minimise the sum of their traces;
``"torque"``
    minimise the bound the theorem declares on the law's feedback torque over
    the error envelope ``|e| <= e_max, |edot| <= edot_max``
    (:attr:`verify.theorems.Theorem.torque`; by default
    ``lambda_max(K_P) e_max + lambda_max(K_D) edot_max`` from the gains the law
    declares as feedback; doilc's is beta2 times that, the PD part sitting
    inside ``M(q)[.]``, the Sadegh laws' ``F_v e_v + F_p e + sigma_n |e|^2
    e_v``), the independent gains it does not read being minimised beside
    it; the envelope
    is ``errors``, by default ``e_max = 0.1`` rad and ``edot_max`` the case's
    ``velocity_margin`` (the velocity error its bounds already assume) or
    1 rad/s;
``"margin"``
    the largest margin ``m >= margin`` under ``caps`` (required).

Searches
--------
A program whose law ties a gain to another by a scalar gain is convex only
for a fixed value of that scalar (doilc: K_p = sigma K_v is bilinear), so
the scalar is searched.  For doilc the feasible sigmas form an interval
(sigma^2 >= 2 psi (1 + m) from below, the caps through K_v >= sigma / (1 -
mu/2) from above), found by bracketing and bisection on feasibility; on it
the optimal value v(sigma) of the inner program is unimodal: for the
gains, trace and torque objectives it increases with sigma (every term grows
with sigma and with the smallest admissible K_v, which grows with sigma),
for the nearest objective it is convex (the least distance of K_v to the
case's over K_v >= (sigma + m) / (1 - mu/2), convex and nondecreasing in
sigma, plus |sigma - sigma_case| / sigma_case),
and for the margin objective -m*(sigma) is the negative of the minimum of
an increasing term (condition 1) and a nonincreasing one (condition 2 under
the caps).  Golden-section search finds the minimum of a unimodal function
without derivatives, which the inner optimal value does not offer.

The checker is the oracle of every program's solution.  Where its own
conditions do not all hold at the program's gains (conditions the program
leaves to it, such as hrcl's F_v1 and lambda_v at the split it reports, or
an interval evaluation wider than the program's), the first decision gain
(in the law's order) that every failing condition reads is scaled up by the
smallest factor (bracketing, then bisection) at which those conditions hold
on the constants' intervals widened by tol (so that they hold on the
re-check's own enclosures too), times (1 + margin), under any cap; the
others must still hold on the exact intervals.

With ``free_lambda_p`` the Sadegh programs are solved over lambda_p too, by
a grid and a golden-section refinement around its best point
(:func:`_search_lambda_p`); otherwise lambda_p, F_p and dt are the case's
(the theorem declares them held, :attr:`verify.theorems.GainSpec.held`).

The margin objective is lexicographic: the largest margin m* first, then
the smallest gains (the ``"gains"`` objective) at the margin m* (1 - 1e-6),
since the gains that do not bind m* are otherwise left anywhere below their
caps.

Conflicts
---------
When a program is infeasible, ``conflicts`` names the conditions (and caps)
whose removal alone makes it feasible, each confirmed by solving the program
without it.  The dual values cvxpy reports for an infeasible problem (the
Farkas certificate Clarabel returns) are not used to name them: a
certificate's support is *a* jointly infeasible set of constraints, not the
set whose removal restores feasibility (another infeasible subset may
remain), and which multipliers count as zero would be decided by a
threshold on floats, which could drop a real conflict.

Gains are finally rounded to six significant digits (to nearest, else up)
when the checker's conditions and the caps still hold for the rounded
values; otherwise they are written in full precision.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import tomllib
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path
from typing import Any

import cvxpy as cp
import numpy as np

from verify import bounds as bnd
from verify.atomic import SHARED, atomic_write, check_writable
from verify.case import Case, case_from_data
from verify.check import CheckReport, base_values, case_constants, check_case, number_text
from verify.errors import ArgumentError, InputError
from verify.theorems import Theorem, TheoremInstance, Value, get_theorem
from verify.theorems.values import eigen_value
from verify.tune.programs import SIGNIFICANT, Context, Formulation, formulate, round_up
from verify.tune.tomltext import format_value, replace_table

__all__ = [
    "OBJECTIVES",
    "ConditionSummary",
    "Solution",
    "TuneResult",
    "case_text",
    "check_destination",
    "optimise",
    "tune",
    "tuning_constants",
    "write_case",
]

OBJECTIVES = ("nearest", "gains", "trace", "torque", "margin")
_SIG = SIGNIFICANT
_REL = 1e-9  # relative resolution of the scalar searches
# tighter than Clarabel's 1e-8 defaults, so that an optimum sitting on a margin rounds up
# onto it rather than a few 1e-9 below it
_CLARABEL = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}


@dataclass(frozen=True)
class ConditionSummary:
    """What bound one condition met in the re-check (unfavourable ends)."""

    id: str
    verdict: str
    lhs: float
    rhs: float
    margin: float
    relation: str

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Solution:
    """Outcome of the programs alone, before any case is written or re-checked.

    Attributes
    ----------
    status : str
        Clarabel's status through cvxpy (``optimal``, ``infeasible``, ...), or
        ``oracle_failed`` when the checker's conditions could not be met under the caps.
    gains : dict of str to numpy.ndarray
        The whole ``[gains]`` table, the tuned entries replaced.
    tuned : tuple of str
    objective_value : float or None
    conflicts : tuple of str
        When infeasible: the conditions (or ``cap:NAME``) whose removal makes it feasible.
    notes : tuple of str
    seconds : float
    """

    status: str
    gains: dict[str, np.ndarray]
    tuned: tuple[str, ...]
    objective_value: float | None
    conflicts: tuple[str, ...]
    notes: tuple[str, ...]
    seconds: float

    @property
    def found(self) -> bool:
        """True when gains meeting the program (and the checker's conditions) were found."""
        return self.status in ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class TuneResult:
    """Tuned gains, the case file that carries them and its re-check.

    Attributes
    ----------
    case, theorem, objective : str
    status : str
        See :class:`Solution`.
    gains : dict of str to numpy.ndarray
        The whole ``[gains]`` table of the new case.
    tuned : tuple of str
        The gains the tuner chose (the others are kept from the case).
    text : str or None
        TOML of the new case (the original with ``[gains]`` replaced).
    recheck : verify.check.CheckReport or None
    verified : bool
        True iff the re-check gives ``holds`` for the theorem.
    conditions : tuple of ConditionSummary
    failing_assumptions : tuple of (str, str)
        Assumptions the re-check does not find to hold, with the reason: no
        gains can mend these.
    conflicts : tuple of str
    notes : tuple of str
    objective_value : float or None
    seconds : float
        Time of the programs and searches (not the constants, not the re-check).
    source : pathlib.Path
        The original case file (base of a relative model path).
    """

    case: str
    theorem: str
    objective: str
    status: str
    gains: dict[str, np.ndarray]
    tuned: tuple[str, ...]
    text: str | None
    recheck: CheckReport | None
    verified: bool
    conditions: tuple[ConditionSummary, ...]
    failing_assumptions: tuple[tuple[str, str], ...]
    conflicts: tuple[str, ...]
    notes: tuple[str, ...]
    objective_value: float | None
    seconds: float
    source: Path

    def to_json(self) -> dict[str, Any]:
        """JSON form (gains as nested lists, the re-check's theorem result in full)."""
        theorem = None
        if self.recheck is not None:
            theorem = next(t for t in self.recheck.theorems if t.id == self.theorem).to_json()
        return {
            "case": self.case,
            "theorem": self.theorem,
            "objective": self.objective,
            "status": self.status,
            "verified": self.verified,
            "gains": {k: np.asarray(v).tolist() for k, v in self.gains.items()},
            "tuned": list(self.tuned),
            "conditions": [c.to_json() for c in self.conditions],
            "failing_assumptions": [{"id": a, "detail": d} for a, d in self.failing_assumptions],
            "conflicts": list(self.conflicts),
            "notes": list(self.notes),
            "objective_value": self.objective_value,
            "seconds": self.seconds,
            "recheck": theorem,
            "case_text": self.text,
        }

    def summary(self) -> str:
        """Plain-text report for the command line."""
        word = "verified" if self.verified else "NOT verified"
        lines = [f"{self.case} / {self.theorem} ({self.objective}): {self.status}, {word}"]
        for name in self.tuned:
            lines.append(f"  {name} = {format_value(np.vectorize(_nearest)(self.gains[name]))}")
        for c in self.conditions:
            lines.append(
                f"  [{c.verdict}] {c.id}: {number_text(c.lhs)} {c.relation} {number_text(c.rhs)} "
                f"(margin {number_text(c.margin)})"
            )
        for aid, detail in self.failing_assumptions:
            lines.append(f"  assumption {aid} does not hold (no gains can mend it): {detail}")
        if self.conflicts:
            lines.append(f"  conflicting conditions: {', '.join(self.conflicts)}")
        lines.extend(f"  note: {n}" for n in self.notes)
        lines.append(f"  {self.seconds:.3f} s")
        return "\n".join(lines)


# -- constants ------------------------------------------------------------------------


def tuning_constants(case: Case, theorem_id: str, *, tol: float = 1e-3) -> dict[str, bnd.Bound]:
    """The certified constants a theorem's conditions and assumptions use, computed once."""
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    constants, _, _ = case_constants(case, set(theorem.constants), tol=tol)
    return constants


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
class _Setup:
    ctx: Context
    objective: str
    margin: float
    caps: dict[str, float]
    tol: float


def _objective(f: Formulation, objective: str, m: cp.Variable):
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


class _Program:
    """The compiled program of one setup, without one dropped condition."""

    def __init__(self, setup: _Setup, drop: str | None) -> None:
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
        self.problem = cp.Problem(_objective(f, setup.objective, self.m), cons)

    def solve(self, s: float | None = None) -> tuple[str, float | None]:
        if self.blocked:
            return "infeasible", None
        if s is not None:
            self.f.search.set(s)
        try:
            with warnings.catch_warnings():
                # an inaccurate solution is reported by the status; the oracle then decides
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=cp.CLARABEL, **_CLARABEL)
        except cp.SolverError:
            return "solver_error", None
        status = self.problem.status
        value = self.problem.value if status in ("optimal", "optimal_inaccurate") else None
        return status, value

    def values(self) -> dict[str, np.ndarray]:
        return {k: g.value() for k, g in self.f.free.items()}


def _ok(status: str) -> bool:
    return status in ("optimal", "optimal_inaccurate")


def _bisect(pred: Callable[[float], bool], bad: float, good: float, rel: float = _REL) -> float:
    """The point where ``pred`` turns true, to relative ``rel``, from the ``good`` side."""
    while abs(good - bad) > rel * abs(good):
        mid = math.sqrt(bad * good) if bad > 0 and good > 0 else (bad + good) / 2
        if pred(mid):
            good = mid
        else:
            bad = mid
    return good


def _golden(value: Callable[[float], float], lo: float, hi: float, tol: float) -> float:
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


def _searched(program: _Program) -> tuple[str, float | None]:
    """Solve over the searched scalar: bracket the feasible interval, then golden section."""
    start, cap = program.f.search.start, program.search_cap
    if cap is not None:
        start = min(start, cap)

    def feasible(s: float) -> bool:
        return (cap is None or s <= cap) and _ok(program.solve(s)[0])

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
        if not _ok(status):
            return math.inf
        return v if program.problem.objective.NAME == "minimize" else -v

    best = _golden(value, lo, high, _REL * high)
    # the case's own value is a candidate too: the nearest objective's optimum often sits
    # on it, which a search to a tolerance relative to the bracket would only approach
    if lo <= start <= high and value(start) <= value(best):
        best = start
    status, _ = program.solve(best)
    return status, best


def _run(
    setup: _Setup, drop: str | None = None, at: float | None = None
) -> tuple[_Program, str, float | None]:
    """Solve a setup: searching the scalar the program leaves out, or at ``at`` when given."""
    program = _Program(setup, drop)
    if program.f.search is None or at is not None:
        status, _ = program.solve(at)
        return program, status, at
    status, s = _searched(program)
    return program, status, s


# -- finishing: checker oracle, scale search, rounding ------------------------------------

_CAP_TOL = 1e-6  # relative slack on a cap, covering the solver's accuracy


def _ceil(x: float) -> float:
    """``x`` rounded up to ``_SIG`` significant digits."""
    return round_up(x, _SIG)


def _nearest(x: float) -> float:
    """``x`` rounded to ``_SIG`` significant digits."""
    return float(f"{x:.{_SIG}g}")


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


def _finish(
    setup: _Setup, theorem: Theorem, program: _Program, s: float | None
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
    for how, step in (("to", _nearest), ("up to", _ceil)):
        rounded = {k: np.vectorize(step)(v) for k, v in free.items()}
        s_rounded = None if s is None else step(s)
        if good(rounded, s_rounded):
            free, s = rounded, s_rounded
            notes.append(f"gains rounded {how} {_SIG} significant digits")
            break
    for k, g in f.free.items():
        g.var.value = free[k] if free[k].ndim else float(free[k])
    if f.search is not None:
        f.search.set(s)
    return "optimal", table(free, s), (), notes


def _default_errors(case: Case) -> tuple[float, float]:
    margin = case.envelope.velocity_margin
    return 0.1, margin if margin else 1.0


def optimise(
    case: Case,
    theorem_id: str,
    constants: Mapping[str, bnd.Bound],
    *,
    objective: str = "nearest",
    margin: float = 1e-3,
    caps: Mapping[str, float] | None = None,
    errors: tuple[float, float] | None = None,
    tol: float = 1e-3,
    free_lambda_p: bool = False,
) -> Solution:
    """Solve the tuning program of one theorem on given constants (no file, no re-check).

    Parameters
    ----------
    case : Case
    theorem_id : str
    constants : mapping of str to verify.bounds.Bound
        From :func:`tuning_constants`.
    objective : {"nearest", "gains", "trace", "torque", "margin"}
    margin : float
        Positive: relative on the scalar conditions, absolute on the eigenvalue ones.
    caps : mapping of str to float, optional
        Gain name -> largest allowed lambda_max.
    errors : (float, float), optional
        ``(e_max, edot_max)`` of the torque objective (module docstring).
    tol : float
        The relative gap the constants were computed to (that of the re-check).
    free_lambda_p : bool
        Sadegh laws: search lambda_p as well (:func:`_search_lambda_p`) instead of
        keeping the case's.

    Returns
    -------
    Solution

    Raises
    ------
    ArgumentError
        For an unknown objective, a margin that is not positive, or a cap on a gain
        the tuner does not choose (naming the parameter).
    InputError
        When the theorem's conditions have no convex statement ("not supported").
    """
    if objective not in OBJECTIVES:
        raise ArgumentError("objective", f"expected one of {', '.join(OBJECTIVES)}")
    if not (margin > 0 and math.isfinite(margin)):
        raise ArgumentError("margin", f"must be a positive number, got {margin}")
    caps = {k: float(v) for k, v in (caps or {}).items()}
    if objective == "margin" and not caps:
        raise ArgumentError("caps", "the margin objective needs caps on the gains")
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    if theorem.parameter_count is not None:
        # the size m may take a symbolic regressor to find (dcal): find it once, not per oracle call
        count = theorem.parameter_count(case)
        theorem = dataclasses.replace(theorem, parameter_count=lambda _case: count)
    values = base_values(dict(constants), case)
    errors = errors or _default_errors(case)
    start = time.perf_counter()
    if free_lambda_p:
        if "lambda_p" not in {g.name for g in theorem.gains} or objective == "margin":
            raise ArgumentError(
                "free_lambda_p", "searches lambda_p of the Sadegh laws, not with margin"
            )
        sol = _search_lambda_p(case, theorem, values, objective, margin, caps, errors, tol)
    else:
        sol = _fixed(case, theorem, values, objective, margin, caps, errors, tol)
    return dataclasses.replace(sol, seconds=time.perf_counter() - start)


def _fixed(
    case: Case,
    theorem: Theorem,
    values: dict[str, Value],
    objective: str,
    margin: float,
    caps: dict[str, float],
    errors: tuple[float, float],
    tol: float,
    outer: tuple[str, ...] = (),
) -> Solution:
    """:func:`optimise` with every gain outside the program (``outer`` aside) kept."""
    q = TheoremInstance(theorem, case, values).environment()
    ctx = Context(case, theorem, values, q, errors, outer)
    setup = _Setup(ctx, objective, margin, caps, tol)
    program, status, s = _run(setup)
    best = None
    if objective == "margin" and _ok(status):
        # the largest margin leaves the gains that do not bind it free: take the smallest
        best = float(program.m.value)
        # at the margin-optimal searched scalar, whose feasible set at m* is a single point
        program, status, s = _run(_Setup(ctx, "gains", best * (1 - 1e-6), caps, tol), at=s)
    notes = list(program.f.notes)
    if objective == "torque":
        notes.append(f"torque bound over |e| <= {errors[0]:g} rad, |edot| <= {errors[1]:g} rad/s")
    notes.extend(f"{k}: {v}" for k, v in program.f.impossible.items())
    if not _ok(status):
        conflicts = ()
        if status.startswith("infeasible"):
            conflicts = tuple(t for t in program.tags if _ok(_run(setup, drop=t)[1]))
        return Solution(status, dict(case.gains), (), None, conflicts, tuple(notes), 0.0)
    status, gains, failing, more = _finish(setup, theorem, program, s)
    if status == "oracle_failed":
        more.append(
            "the program's constraints hold at the unfavourable ends of the constants, but the "
            f"checker's interval evaluation does not certify {', '.join(failing)} with the "
            "constants' present widths under the caps: a smaller tol narrows them"
        )
    # the objective at the gains written (after any oracle scaling and rounding)
    value = best if best is not None else float(program.problem.objective.value)
    tuned = tuple(k for k in (*outer, *program.f.lmax) if k in gains)
    return Solution(status, gains, tuned, value, failing, tuple(notes + more), 0.0)


def _search_lambda_p(
    case: Case,
    theorem: Theorem,
    values: dict[str, Value],
    objective: str,
    margin: float,
    caps: dict[str, float],
    errors: tuple[float, float],
    tol: float,
) -> Solution:
    """The Sadegh program over lambda_p too: a grid, then golden section around its best point.

    lambda_p enters b2, b3, Q12 and c nonlinearly, so for each lambda_p the
    program (and the oracle's scaling of F_v) is solved with it fixed; the
    value is the objective at the gains written plus lambda_p itself.  The
    grid lambda_case 2^(k/2), k = -8..8, locates the best region; golden section on
    log lambda_p between the best point's neighbours refines it.  This is a
    local refinement: the value is not known to be unimodal in lambda_p.
    """
    start_value = float(case.gains["lambda_p"])
    cache: dict[float, Solution] = {}

    def attempt(lam: float) -> Solution:
        lam = _nearest(lam)
        if lam not in cache:
            trial = case.with_gains({**case.gains, "lambda_p": np.array(lam)})
            cache[lam] = _fixed(
                trial, theorem, values, objective, margin, caps, errors, tol, ("lambda_p",)
            )
        return cache[lam]

    def score(lam: float) -> float:
        sol = attempt(lam)
        if not sol.found:
            return math.inf
        # lambda_p counts as a gain of the objective: its size, or its relative change
        own = abs(_nearest(lam) / start_value - 1) if objective == "nearest" else _nearest(lam)
        return sol.objective_value + own

    grid = [start_value * 2.0 ** (k / 2) for k in range(-8, 9)]
    scores = [score(lam) for lam in grid]
    i = int(np.argmin(scores))
    if not math.isfinite(scores[i]):
        return attempt(start_value)
    lo, hi = math.log(grid[max(i - 1, 0)]), math.log(grid[min(i + 1, len(grid) - 1)])
    best = math.exp(_golden(lambda x: score(math.exp(x)), lo, hi, 1e-3))
    sol = min((attempt(best), attempt(grid[i])), key=lambda x: x.objective_value)
    note = (
        "lambda_p searched: grid lambda_case 2^(k/2), k = -8..8, then golden section on "
        "log lambda_p (a local refinement)"
    )
    return dataclasses.replace(sol, notes=(*sol.notes, note))


# -- the case file ------------------------------------------------------------------------


def case_text(case: Case, gains: Mapping[str, np.ndarray], comment: str = "") -> str:
    """The case file's text with its ``[gains]`` table replaced, everything else verbatim."""
    return replace_table(case.path.read_text(encoding="utf-8"), "gains", gains, comment)


def tune(
    case: Case,
    theorem_id: str,
    *,
    objective: str = "nearest",
    margin: float = 1e-3,
    caps: Mapping[str, float] | None = None,
    tol: float = 1e-3,
    constants: Mapping[str, bnd.Bound] | None = None,
    errors: tuple[float, float] | None = None,
    free_lambda_p: bool = False,
) -> TuneResult:
    """Gains for one theorem that the checker certifies, with the case file that carries them.

    Parameters
    ----------
    case : Case
    theorem_id : str
    objective : {"nearest", "gains", "trace", "torque", "margin"}
        See the module docstring.
    margin : float
        Positive; relative on scalar conditions, absolute on eigenvalue conditions.
    caps : mapping of str to float, optional
        Gain name -> largest allowed lambda_max (required by ``"margin"``).
    tol : float
        Relative gap of the certified constants (also of the re-check).
    constants : mapping of str to Bound, optional
        Precomputed :func:`tuning_constants` (computed here when not given).
    errors : (float, float), optional
        Error envelope of the torque objective.
    free_lambda_p : bool
        Sadegh laws: search lambda_p too instead of keeping the case's.

    Returns
    -------
    TuneResult
        ``verified`` is True iff :func:`verify.check.check_case` on the new case
        file gives ``holds`` for the theorem.
    """
    if constants is None:
        constants = tuning_constants(case, theorem_id, tol=tol)
    sol = optimise(
        case,
        theorem_id,
        constants,
        objective=objective,
        margin=margin,
        caps=caps,
        errors=errors,
        tol=tol,
        free_lambda_p=free_lambda_p,
    )
    text, report, conditions, failing = None, None, (), ()
    verified = False
    if sol.found:
        comment = (
            f"tuned by verify tune for {theorem_id} (objective {objective}, margin {margin:g}); "
            f"tuned: {', '.join(sol.tuned)}"
        )
        text = case_text(case, sol.gains, comment)
        # decimals read exactly, as load_case reads the written file
        tuned_case = case_from_data(tomllib.loads(text, parse_float=Decimal), case.path)
        report = check_case(tuned_case, tol=tol, theorems=[theorem_id])
        result = report.theorems[0]
        verified = result.verdict == "holds"
        conditions = tuple(
            ConditionSummary(c.id, c.verdict, c.lhs.lo, c.rhs.hi, c.margin.lo, c.relation)
            for c in result.conditions
        )
        failing = tuple((a.id, a.detail) for a in result.assumptions if a.verdict != "holds")
    return TuneResult(
        case=case.name,
        theorem=theorem_id,
        objective=objective,
        status=sol.status,
        gains=sol.gains,
        tuned=sol.tuned,
        text=text,
        recheck=report,
        verified=verified,
        conditions=conditions,
        failing_assumptions=failing,
        conflicts=sol.conflicts,
        notes=sol.notes,
        objective_value=sol.objective_value,
        seconds=sol.seconds,
        source=case.path,
    )


def check_destination(model: str, source: str | os.PathLike[str], target: Path) -> None:
    """Refuse a tuned case's destination from which its model would not resolve.

    A case naming its model by a relative path (``model = "x.toml"`` or a path
    with a folder) must sit beside the case it was tuned from; the CLI calls
    this before any work, :func:`write_case` again before writing.

    Raises
    ------
    InputError
        If ``model`` is relative and ``target`` is not in ``source``'s folder.
    """
    relative = model.endswith(".toml") or "/" in model
    if relative and Path(target).resolve().parent != Path(source).resolve().parent:
        raise InputError(
            str(target),
            "--out",
            f"the case names its model by the relative path {model!r}; write the tuned case "
            f"next to {source} so that it still resolves",
        )


def write_case(result: TuneResult, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write the tuned case atomically (mode 0644); refuse a case the re-check did not verify.

    An existing file is never replaced unless ``force``: the new file is linked
    into place, which fails if the name exists, so no check-then-write race can
    overwrite one either.

    Raises
    ------
    ArgumentError
        If the result is not verified (a ValueError too).
    InputError
        If the case names its model by a relative path that would not
        resolve from the new file's folder, or the target cannot be written
        (a directory, a missing or unwritable folder); nothing is written.
    FileExistsError
        If ``path`` exists and ``force`` is not set.
    """
    if not result.verified or result.text is None:
        raise ArgumentError(
            "result",
            f"refusing to write the tuned {result.case} case: the re-check did not verify "
            f"{result.theorem} (status {result.status})",
        )
    target = check_writable(path, field="--out")
    check_destination(tomllib.loads(result.text)["case"]["model"], result.source, target)
    return atomic_write(
        target, result.text.encode("utf-8"), mode=SHARED, field="--out", replace=force
    )
