"""The theorems' verdicts on a case: conditions, assumptions, the constant to refine.

:func:`validate_case` resolves the theorems a case lists and validates
their gains before any bound is computed (an input error, exit code 2);
:func:`evaluate_case` evaluates each theorem's quantities and conditions on
the certified values through a :class:`verify.theorems.TheoremInstance` and
decides its assumptions; :func:`check_case` does both around
:func:`verify.check.constants.case_constants` and the audit.

A condition holds when it holds at the unfavourable end of the intervals,
fails when it fails even at the favourable end, and is undecided in
between, in which case its note names the constant whose collapse to its
estimate narrows the margin most (:func:`_most_sensitive`).  A theorem holds
when all its assumptions and conditions hold, fails when any fails, and is
undecided otherwise.
"""

from __future__ import annotations

import difflib
import math
import time
from collections.abc import Callable, Sequence

from verify import bounds as bnd
from verify.case import Case
from verify.check.constants import audit, base_values, case_constants
from verify.check.results import AssumptionResult, CheckReport, ConditionResult, TheoremResult
from verify.errors import ArgumentError, InputError
from verify.theorems import Theorem, TheoremInstance, Value, get_theorem
from verify.theorems.core import Quantities
from verify.theorems.evidence import Evidence

__all__ = ["check_case", "evaluate_case", "number_text", "validate_case"]


def number_text(x: float) -> str:
    """A number as printed beside the verdicts: six significant digits, never "-0"."""
    return f"{x + 0.0:.6g}"


def _most_sensitive(
    instance: TheoremInstance, condition: str, env: Quantities, names: Sequence[str]
) -> str | None:
    """The constant whose collapse to its estimate narrows the margin most."""
    best, best_width = None, math.inf
    for name in names:
        if name not in env or env[name].is_exact:
            continue
        trial = instance.evaluate(
            conditions=(condition,), base=env, read=(), values={name: Value.exact(env[name].est)}
        )
        width = trial[condition].margin.width
        if width < best_width:
            best, best_width = name, width
    return best


def _evaluate(instance: TheoremInstance, evidence: Evidence) -> TheoremResult:
    theorem = instance.theorem
    env = instance.environment()
    symbols = theorem.latex_symbols
    derived = {q.id for q in theorem.quantities}
    conditions = []
    for c in theorem.all_conditions:
        o = instance.evaluate(conditions=(c.id,), env=env)[c.id]
        needs = theorem.needs(c.id)
        note = "met with equality (exact)" if o.tight else ""
        if o.verdict == "undecided":
            constants = [n for n in needs if n in instance.values]
            refine = _most_sensitive(instance, c.id, env, constants)
            # a bound stopped by its budget narrows with --budget, one stopped at --tol with --tol
            note = (
                f"undecided: refine {refine} (smaller --tol, or larger --budget if its bound "
                "stopped by budget)"
                if refine
                else "undecided"
            )
        conditions.append(
            ConditionResult(
                **vars(o),
                latex=c.latex,
                numbers=c.numbers(env, symbols, derived),
                source=c.source,
                note=note,
                needs=needs,
            )
        )
    assumptions = []
    for a in theorem.assumptions:
        outcome = a.evaluate(evidence)
        assumptions.append(
            AssumptionResult(a.id, a.latex, a.source, outcome.verdict, outcome.detail)
        )
    verdicts = [r.verdict for r in (*assumptions, *conditions)]
    if all(v == "holds" for v in verdicts):
        overall = "holds"
    elif "fails" in verdicts:
        overall = "fails"
    else:
        overall = "undecided"
    derived = {q.id: env[q.id] for q in theorem.quantities}
    return TheoremResult(theorem, overall, tuple(assumptions), tuple(conditions), derived)


def validate_case(case: Case, theorems: Sequence[str] | None = None) -> list[Theorem]:
    """Resolve the theorems of a case and validate their gains, before any bound is computed.

    Raises
    ------
    InputError
        For an unknown theorem id or gains the theorems cannot take.
    """
    ids = tuple(theorems) if theorems else case.theorems
    catalogue = [get_theorem(i, base_law=case.base_law, file=str(case.path)) for i in ids]
    _refuse_unknown_gains(case)
    for theorem in catalogue:
        TheoremInstance(theorem, case, {}).read_gains()
        # a learning update period (HRCL's dt) must fit in the period it samples
        if (
            "dt" in theorem.gain_names
            and case.scalar("dt", theorem=theorem.id) >= case.trajectory.T
        ):
            raise InputError(str(case.path), "gains.dt", "must be shorter than the period T")
    return catalogue


def _refuse_unknown_gains(case: Case) -> None:
    """A gain no theorem of the case takes is a typo until shown otherwise: never ignored."""
    known: set[str] = set()
    for theorem_id in case.theorems:
        known |= set(get_theorem(theorem_id, base_law=case.base_law).gain_names)
    unknown = sorted(set(case.gains) - known)
    if unknown:
        nearest = difflib.get_close_matches(unknown[0], sorted(known), n=1)
        hint = f"; did you mean {nearest[0]}?" if nearest else ""
        raise InputError(
            str(case.path),
            f"gains.{unknown[0]}",
            f"no theorem of the case takes this gain (theirs: {', '.join(sorted(known))}){hint}",
        )


def evaluate_case(
    case: Case, constants: dict[str, bnd.Bound], catalogue: Sequence[Theorem]
) -> tuple[TheoremResult, ...]:
    """The theorems' verdicts on a case from constants already certified for it.

    Parameters
    ----------
    case : verify.case.Case
    constants : dict of str to Bound
        As :func:`case_constants` returns them (over the case's envelope).
    catalogue : sequence of Theorem
        As :func:`validate_case` returns them.
    """
    values = base_values(constants, case)
    evidence = Evidence(case, values)
    return tuple(_evaluate(TheoremInstance(t, case, values), evidence) for t in catalogue)


def check_case(
    case: Case,
    *,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    theorems: Sequence[str] | None = None,
) -> CheckReport:
    """Check every theorem a case lists (or those in ``theorems``).

    Parameters
    ----------
    case : verify.case.Case
    tol : float
        Relative gap to which the constants are bounded.
    budget : int, optional
        Boxes per constant for the branch and bound (default
        :func:`verify.bounds.default_budget` of the model); the verdicts depend on it and on
        nothing machine-dependent.
    progress : callable, optional
        ``progress(name, fraction, gap)`` while constants are computed.
    theorems : sequence of str, optional
        Theorem ids to check instead of the case's list.

    Returns
    -------
    CheckReport

    Raises
    ------
    InputError
        For gains the theorems cannot take, an unknown theorem id, or a bad envelope.
    """
    start = time.perf_counter()
    if not tol > 0 or not math.isfinite(tol):
        raise ArgumentError("tol", f"must be a positive number, got {tol}")
    catalogue = validate_case(case, theorems)

    needed = {c for t in catalogue for c in t.constants} | set(case.reported)
    if "g_m" in case.reported:
        needed.add("g_m_paper")  # the formula the paper quotes, shown beside the audit
    constants, envelope, stated = case_constants(
        case, needed, tol=tol, budget=budget, progress=progress
    )
    results = evaluate_case(case, constants, catalogue)
    return CheckReport(
        case=case,
        theorems=results,
        constants=constants,
        audit=audit(case, constants),
        assumptions_made=tuple(stated) + case.notes,
        seconds=time.perf_counter() - start,
        tol=tol,
        envelope=envelope,
        budget=bnd.default_budget(case.model) if budget is None else budget,
    )
