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

A theorem with readings (:attr:`verify.theorems.Theorem.readings`: Sadegh et
al.'s Q12 as printed and as derived) is decided under the reading of record
(the printed one unless another is asked for) and under each other reading;
wherever the verdicts differ, the condition's and the theorem's result carry
both (:attr:`ConditionResult.readings`, :attr:`TheoremResult.readings`).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import time
from collections.abc import Callable, Mapping, Sequence

from verify import bounds as bnd
from verify.case import Case
from verify.check.constants import audit, base_values, case_constants
from verify.check.results import AssumptionResult, CheckReport, ConditionResult, TheoremResult
from verify.errors import ArgumentError, InputError
from verify.theorems import PRINTED, Theorem, TheoremInstance, Value, catalogue, get_theorem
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


def _overall(verdicts: Sequence[str]) -> str:
    """All hold: holds; one fails: fails; else undecided."""
    if all(v == "holds" for v in verdicts):
        return "holds"
    return "fails" if "fails" in verdicts else "undecided"


def _with_readings(result: TheoremResult, others: Sequence[TheoremInstance]) -> TheoremResult:
    """The result of record with the verdicts of the other readings wherever they differ."""
    theorem = result.theorem
    if not theorem.readings:
        return result
    conditions = {c.id: {theorem.read_as: c.verdict} for c in result.conditions}
    overall = {theorem.read_as: result.verdict}
    assumed = [a.verdict for a in result.assumptions]
    for instance in others:
        name = instance.theorem.read_as
        outcomes = instance.evaluate()
        for cid, o in outcomes.items():
            conditions[cid][name] = o.verdict
        overall[name] = _overall([*assumed, *(o.verdict for o in outcomes.values())])
    differ = [
        dataclasses.replace(c, readings=conditions[c.id])
        if len(set(conditions[c.id].values())) > 1
        else c
        for c in result.conditions
    ]
    return dataclasses.replace(
        result,
        conditions=tuple(differ),
        readings=overall if len(set(overall.values())) > 1 else {},
    )


def _refine_note(refine: str | None, bounds: Mapping[str, bnd.Bound], tol: float | None) -> str:
    """The note of an undecided condition: the constant to refine and, from its bound's own
    record (:meth:`verify.bounds.Bound.refinement`), what narrows it at the measured rate."""
    if refine is None:
        return "undecided"
    bound = bounds.get(refine)
    if bound is None or tol is None:
        return f"undecided: refine {refine}"
    return f"undecided: refine {refine} ({bound.refinement(tol)})"


def _evaluate(
    instance: TheoremInstance,
    evidence: Evidence,
    bounds: Mapping[str, bnd.Bound] | None = None,
    tol: float | None = None,
) -> TheoremResult:
    theorem = instance.theorem
    env = instance.environment()
    symbols = theorem.latex_symbols
    derived = {q.id for q in theorem.quantities}
    conditions = []
    for c in theorem.all_conditions:
        o = instance.evaluate(conditions=(c.id,), env=env)[c.id]
        needs = theorem.needs(c.id)
        note = "met with equality (exact)" if o.tight else ""
        if o.verdict == "fails":
            note = _asymmetry(theorem, c.id, env) or note
        if o.verdict == "undecided":
            constants = [n for n in needs if n in instance.values]
            refine = _most_sensitive(instance, c.id, env, constants)
            note = _refine_note(refine, bounds or {}, tol)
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
    overall = _overall([r.verdict for r in (*assumptions, *conditions)])
    derived = {q.id: env[q.id] for q in theorem.quantities}
    return TheoremResult(theorem, overall, tuple(assumptions), tuple(conditions), derived)


def validate_case(
    case: Case, theorems: Sequence[str] | None = None, *, reading: str = PRINTED
) -> list[Theorem]:
    """Resolve the theorems of a case and validate their gains, before any bound is computed.

    ``reading`` is the reading of record (:data:`verify.theorems.READINGS`) the theorems
    are resolved under.

    Raises
    ------
    InputError
        For an unknown theorem id or gains the theorems cannot take.
    """
    ids = tuple(theorems) if theorems else case.theorems
    catalogue = [
        get_theorem(i, base_law=case.base_law, file=str(case.path), reading=reading) for i in ids
    ]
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


def _asymmetry(theorem: Theorem, condition_id: str, env) -> str:
    """Why a gain's definiteness fails when the reason is that the gain is not symmetric
    (its margin, -max|A - A^T|, says so only as a number); "" otherwise."""
    for spec in theorem.gains:
        requirement = spec.condition(theorem.law)
        if spec.size == "scalar" or requirement is None or requirement.id != condition_id:
            continue
        matrix = env.matrices.get(spec.name)
        if matrix is None:
            return ""
        for i in range(matrix.rows):
            for j in range(i + 1, matrix.cols):
                if matrix[i, j] != matrix[j, i]:
                    return (
                        f"{spec.name} is not symmetric: entry ({i + 1}, {j + 1}) = {matrix[i, j]}, "
                        f"entry ({j + 1}, {i + 1}) = {matrix[j, i]}"
                    )
    return ""


def _refuse_unknown_gains(case: Case) -> None:
    """A gain no theorem takes is a typo until shown otherwise: never ignored.

    A gain of another theorem than the case's (HRCL's K_L in a case that lists DCAL alone)
    is a name of the catalogue, kept for when that theorem is listed again, unless a gain
    the case's theorems need is missing and spelt nearly as it is (K_p for K_P).
    """
    taken: set[str] = set()
    for theorem_id in case.theorems:
        taken |= set(get_theorem(theorem_id, base_law=case.base_law).gain_names)
    known = taken.union(*(t.gain_names for t in catalogue()))
    missing = sorted(taken - set(case.gains))
    for name in sorted(set(case.gains) - taken):
        meant = difflib.get_close_matches(name, missing, n=1)
        if name in known and not meant:
            continue
        nearest = meant or difflib.get_close_matches(name, sorted(taken), n=1)
        hint = f"; did you mean {nearest[0]}?" if nearest else ""
        raise InputError(
            str(case.path),
            f"gains.{name}",
            f"no theorem of the case takes this gain (theirs: {', '.join(sorted(taken))}){hint}",
        )


def evaluate_case(
    case: Case,
    constants: dict[str, bnd.Bound],
    catalogue: Sequence[Theorem],
    tol: float | None = None,
) -> tuple[TheoremResult, ...]:
    """The theorems' verdicts on a case from constants already certified for it.

    Parameters
    ----------
    case : verify.case.Case
    constants : dict of str to Bound
        As :func:`case_constants` returns them (over the case's envelope).
    catalogue : sequence of Theorem
        As :func:`validate_case` returns them, each under its reading of record; a theorem
        with other readings is evaluated under those too (the module docstring).
    tol : float, optional
        The relative gap the constants were asked for: an undecided condition's note then
        says what narrows the constant it names, measured on that constant's bound.
    """
    values = base_values(constants, case)
    evidence = Evidence(case, values)
    results = []
    for t in catalogue:
        others = [TheoremInstance(t.under(r), case, values) for r in t.readings if r != t.read_as]
        results.append(
            _with_readings(
                _evaluate(TheoremInstance(t, case, values), evidence, constants, tol), others
            )
        )
    return tuple(results)


def check_case(
    case: Case,
    *,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    theorems: Sequence[str] | None = None,
    reading: str = PRINTED,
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
    reading : str
        The reading of record (:data:`verify.theorems.READINGS`): the printed one by
        default; the others are evaluated beside it and shown where they differ.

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
    catalogue = validate_case(case, theorems, reading=reading)

    needed = {c for t in catalogue for c in t.constants} | set(case.reported)
    if "g_m" in case.reported:
        needed.add("g_m_paper")  # the formula the paper quotes, shown beside the audit
    constants, envelope, stated = case_constants(
        case, needed, tol=tol, budget=budget, progress=progress
    )
    results = evaluate_case(case, constants, catalogue, tol)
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
