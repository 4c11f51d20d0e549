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
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from verify import bounds as bnd
from verify.bounds import elementary
from verify.case import Case
from verify.check import base_values, case_constants
from verify.errors import ArgumentError
from verify.theorems import PRINTED, Theorem, TheoremInstance, Value, get_theorem
from verify.tune.programs import Context
from verify.tune.result import Solution, nearest
from verify.tune.solve import Setup, finish, golden, ok, run

__all__ = ["OBJECTIVES", "TuningOptions", "optimise", "tuning_constants"]

OBJECTIVES = ("nearest", "gains", "trace", "torque", "margin")
_SQRT2 = math.sqrt(2.0)  # correctly rounded


def _log(x: float) -> float:
    return float(elementary.log(x))


def _exp(x: float) -> float:
    return float(elementary.exp(x))


# -- constants ------------------------------------------------------------------------


def tuning_constants(case: Case, theorem_id: str, *, tol: float = 1e-3) -> dict[str, bnd.Bound]:
    """The certified constants a theorem's conditions and assumptions use, computed once."""
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    constants, _, _ = case_constants(case, set(theorem.constants), tol=tol)
    return constants


def _default_errors(case: Case) -> tuple[float, float]:
    margin = case.envelope.velocity_margin
    return 0.1, margin if margin else 1.0


@dataclass(frozen=True)
class TuningOptions:
    """What a tuning is asked besides the case, the theorem and the constants.

    Attributes
    ----------
    objective : {"nearest", "gains", "trace", "torque", "margin"}
        See the module docstring.
    margin : float
        Positive: relative on the scalar conditions, absolute on the eigenvalue ones.
    caps : mapping of str to float, optional
        Gain name -> largest allowed lambda_max (required by ``"margin"``).
    errors : (float, float), optional
        ``(e_max, edot_max)`` of the torque objective (module docstring).
    tol : float
        The relative gap the constants are computed to (that of the re-check).
    free_lambda_p : bool
        Sadegh laws: search lambda_p as well (:func:`_search_lambda_p`) instead of
        keeping the case's.
    reading : str
        The reading of record of the theorem (:data:`verify.theorems.READINGS`) whose
        conditions the gains must meet: the printed one by default.
    """

    objective: str = "nearest"
    margin: float = 1e-3
    caps: Mapping[str, float] | None = None
    errors: tuple[float, float] | None = None
    tol: float = 1e-3
    free_lambda_p: bool = False
    reading: str = PRINTED


def optimise(
    case: Case,
    theorem_id: str,
    constants: Mapping[str, bnd.Bound],
    options: TuningOptions | None = None,
) -> Solution:
    """Solve the tuning program of one theorem on given constants (no file, no re-check).

    Parameters
    ----------
    case : Case
        The case whose gains are chosen.
    theorem_id : str
        The theorem whose conditions they must meet.
    constants : mapping of str to verify.bounds.Bound
        From :func:`tuning_constants`.
    options : TuningOptions, optional
        The objective and its settings (default ``TuningOptions()``).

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
    options = options or TuningOptions()
    objective, margin, reading = options.objective, options.margin, options.reading
    if objective not in OBJECTIVES:
        raise ArgumentError("objective", f"expected one of {', '.join(OBJECTIVES)}")
    if not (margin > 0 and math.isfinite(margin)):
        raise ArgumentError("margin", f"must be a positive number, got {margin}")
    caps = {k: float(v) for k, v in (options.caps or {}).items()}
    if objective == "margin" and not caps:
        raise ArgumentError("caps", "the margin objective needs caps on the gains")
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path), reading=reading)
    if theorem.parameter_count is not None:
        # the size m may take a symbolic regressor to find (dcal): find it once, not per oracle call
        count = theorem.parameter_count(case)
        theorem = dataclasses.replace(theorem, parameter_count=lambda _case: count)
    values = base_values(dict(constants), case)
    errors = options.errors or _default_errors(case)
    start = time.perf_counter()
    request = _Request(values, objective, margin, caps, errors, options.tol)
    if options.free_lambda_p:
        if "lambda_p" not in {g.name for g in theorem.gains} or objective == "margin":
            raise ArgumentError(
                "free_lambda_p", "searches lambda_p of the Sadegh laws, not with margin"
            )
        sol = _search_lambda_p(case, theorem, request)
    else:
        sol = _fixed(case, theorem, request)
    return dataclasses.replace(sol, seconds=time.perf_counter() - start)


@dataclass(frozen=True)
class _Request:
    """What :func:`optimise` was asked besides the case and the theorem, checked."""

    values: dict[str, Value]
    objective: str
    margin: float
    caps: dict[str, float]
    errors: tuple[float, float]
    tol: float


def _fixed(
    case: Case, theorem: Theorem, request: _Request, outer: tuple[str, ...] = ()
) -> Solution:
    """:func:`optimise` with every gain outside the program (``outer`` aside) kept."""
    values, objective, margin = request.values, request.objective, request.margin
    caps, errors, tol = request.caps, request.errors, request.tol
    q = TheoremInstance(theorem, case, values).environment()
    ctx = Context(case, theorem, values, q, errors, outer)
    setup = Setup(ctx, objective, margin, caps, tol)
    program, status, s = run(setup)
    best = None
    if objective == "margin" and ok(status):
        # the largest margin leaves the gains that do not bind it free: take the smallest
        best = float(program.m.value)
        # at the margin-optimal searched scalar, whose feasible set at m* is a single point
        program, status, s = run(Setup(ctx, "gains", best * (1 - 1e-6), caps, tol), at=s)
    notes = list(program.f.notes)
    if objective == "torque":
        notes.append(f"torque bound over |e| <= {errors[0]:g} rad, |edot| <= {errors[1]:g} rad/s")
    notes.extend(f"{k}: {v}" for k, v in program.f.impossible.items())
    if not ok(status):
        conflicts = ()
        if status.startswith("infeasible"):
            conflicts = tuple(t for t in program.tags if ok(run(setup, drop=t)[1]))
            status, conflicts, undecided = _undecided_conflicts(theorem, case, values, conflicts)
            notes.extend(undecided)
        return Solution(status, dict(case.gains), (), None, conflicts, tuple(notes), 0.0)
    status, gains, failing, more = finish(setup, theorem, program, s)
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


def _undecided_conflicts(
    theorem: Theorem, case: Case, values: Mapping[str, Value], conflicts: tuple[str, ...]
) -> tuple[str, tuple[str, ...], list[str]]:
    """The status, the conflicts and the notes once conditions on unbounded quantities are
    set apart.

    A condition that reads a gain-free quantity whose certified interval is not finite (psi
    of Bouakrif's sigma2_ge_2psi when beta1's bracket reaches 0) cannot be stated, so its
    removal restores feasibility without its being in conflict with anything: it is
    undecided.  Each such condition gets a note naming the unbounded quantities and the
    constants whose brackets make them so (found by collapsing one constant at a time to
    its estimate); with no real conflict left the status is ``undecided``.
    """
    instance = TheoremInstance(theorem, case, values)
    env = instance.environment()
    kept, notes = [], []
    for tag in conflicts:
        if tag.startswith("cap:"):
            kept.append(tag)
            continue
        needs = theorem.needs(tag)
        unbounded = [n for n in needs if n not in values and _unbounded(env.get(n))]
        if not unbounded:
            kept.append(tag)
            continue
        culprits = [
            k
            for k in needs
            if k in values
            and not any(
                _unbounded(instance.environment(values={k: Value.exact(values[k].est)}).get(n))
                for n in unbounded
            )
        ]
        quantities = ", ".join(f"{n} = {_bracket(env[n])}" for n in unbounded)
        if culprits:
            brackets = ", ".join(f"{k} = {_bracket(values[k])}" for k in culprits)
            decide = (
                f"because of the bracket of {brackets}: a narrower bracket of "
                f"{' or '.join(culprits)} (its bound computed further) would bound it, and "
                "the condition could then be stated"
            )
        else:
            decide = "on the constants' brackets: narrower brackets would bound it"
        notes.append(f"{tag} is undecided, not conflicting: {quantities} is unbounded {decide}")
    status = "infeasible" if kept or not notes else "undecided"
    return status, tuple(kept), notes


def _unbounded(x: object) -> bool:
    """Whether a value of the environment is a Value with an infinite or undefined end."""
    return isinstance(x, Value) and not (math.isfinite(x.lo) and math.isfinite(x.hi))


def _bracket(x: Value) -> str:
    return f"[{x.lo:.6g}, {x.hi:.6g}]"


def _search_lambda_p(case: Case, theorem: Theorem, request: _Request) -> Solution:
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
        lam = nearest(lam)
        if lam not in cache:
            trial = case.with_gains({**case.gains, "lambda_p": np.array(lam)})
            cache[lam] = _fixed(trial, theorem, request, ("lambda_p",))
        return cache[lam]

    def score(lam: float) -> float:
        sol = attempt(lam)
        if not sol.found:
            return math.inf
        # lambda_p counts as a gain of the objective: its size, or its relative change
        own = (
            abs(nearest(lam) / start_value - 1) if request.objective == "nearest" else nearest(lam)
        )
        return sol.objective_value + own

    # powers of sqrt 2 and the golden section's log and exp from basic operations: the same
    # lambda_p on every processor (verify.bounds.elementary says why)
    grid = [start_value * math.ldexp(_SQRT2 if k % 2 else 1.0, k // 2) for k in range(-8, 9)]
    scores = [score(lam) for lam in grid]
    i = int(np.argmin(scores))
    if not math.isfinite(scores[i]):
        return attempt(start_value)
    lo, hi = _log(grid[max(i - 1, 0)]), _log(grid[min(i + 1, len(grid) - 1)])
    best = _exp(golden(lambda x: score(_exp(x)), lo, hi, 1e-3))
    sol = min((attempt(best), attempt(grid[i])), key=lambda x: x.objective_value)
    note = (
        "lambda_p searched: grid lambda_case 2^(k/2), k = -8..8, then golden section on "
        "log lambda_p (a local refinement)"
    )
    return dataclasses.replace(sol, notes=(*sol.notes, note))
