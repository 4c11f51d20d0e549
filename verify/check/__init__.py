"""Stage 5: check a case against the theorem catalogue, with three-valued verdicts.

For each theorem the case lists, :func:`check_case`

1. validates the form of the gains the law takes (present, of the right size:
   violations are input errors, exit code 2) and reads them as the exact
   rationals the file writes;
2. turns the case's envelope into boxes (refusing a case whose desired
   trajectory or initial state leaves them) and computes every constant the
   conditions need as a certified interval (:mod:`verify.bounds`), plus the
   trajectory bounds sup |qdot_d|, sup |qddot_d| and the disturbance bound,
   as the registry of constants declares them (:mod:`verify.bounds.registry`);
3. evaluates the theorem's quantities and conditions (the gains'
   requirements first) on those values through a
   :class:`verify.theorems.TheoremInstance`, exactly where every input is
   exact, and decides each assumption; what each condition depends on is
   derived from its expressions (:meth:`verify.theorems.Theorem.needs`);
4. audits the constants the paper reports, if the case lists them.

A condition holds when it holds at the unfavourable end of the intervals,
fails when it fails even at the favourable end, and is undecided in
between, in which case the report names the constant whose refinement
would narrow the margin most.  A theorem holds when all its assumptions and
conditions hold, fails when any fails, and is undecided otherwise.

Modules, each reading only those before it:

``results``
    the result types and their JSON (:class:`CheckReport`, ...);
``envelope``
    the case's envelope as boxes, its containment of the trajectory, the
    case's fingerprint for the constants cache;
``constants``
    the certified constants of a case as the registry declares them, the
    values the theorems are evaluated on, the audit of reported constants;
``verdicts``
    the theorems evaluated on those values: :func:`validate_case`,
    :func:`evaluate_case`, :func:`check_case`.

This face only hands their names on.
"""

from verify.check.constants import CASE_CONSTANTS, base_values, case_constants
from verify.check.envelope import envelope_of
from verify.check.results import (
    AssumptionResult,
    AuditResult,
    CheckReport,
    ConditionResult,
    TheoremResult,
)
from verify.check.verdicts import check_case, evaluate_case, number_text, validate_case

__all__ = [
    "CASE_CONSTANTS",
    "AssumptionResult",
    "AuditResult",
    "CheckReport",
    "ConditionResult",
    "TheoremResult",
    "base_values",
    "case_constants",
    "check_case",
    "envelope_of",
    "evaluate_case",
    "number_text",
    "validate_case",
]
