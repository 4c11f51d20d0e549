"""The certified constants of a case, as the registry declares them.

:func:`case_constants` computes the model constants a case asks for
(:func:`verify.bounds.compute_constants`) and then every declared constant
of scope ``"case"`` (:mod:`verify.bounds.registry`) that is asked for or
always computed, in declaration order, each on the engine of the case's
model (:func:`verify.bounds.registry.engine_of`) by the function its
declaration names, through :class:`verify.bounds.case_scope.CaseInputs`,
and each kept in the constants cache as one step under its name.  The
computation names no particular constant: a constant the registry does not
declare is not computed, and a gain a declaration needs (``dw_d``'s ``dt``)
is an input error when it is missing.

:func:`base_values` hands the bounds on as the values the theorems are
evaluated on (with the horizon ``T`` and the width of the repetitive
signal), and :func:`audit` decides whether a constant a paper reports is a
valid bound of the kind the registry declares.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

from verify import bounds as bnd
from verify.bounds import cached, registry
from verify.bounds.case_scope import CaseInputs
from verify.bounds.constants import model_parts
from verify.case import Case
from verify.check.envelope import case_fingerprint, envelope_of
from verify.check.results import AuditResult
from verify.errors import InputError
from verify.theorems import Value

__all__ = ["CASE_CONSTANTS", "audit", "base_values", "case_constants"]


CASE_CONSTANTS = registry.case_constant_names()
"""Constants of a case beyond the model's (trajectory, disturbance and Sadegh et al.'s), as
the registry declares them, in their order."""


def case_constants(
    case: Case,
    names: Sequence[str] | set[str] | None = None,
    *,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    executor: bnd.Executor | None = None,
) -> tuple[dict[str, bnd.Bound], bnd.Envelope, list[str]]:
    """Certified constants of a case over its envelope.

    Parameters
    ----------
    case : verify.case.Case
    names : collection of str, optional
        Model constants (:data:`verify.bounds.CONSTANT_NAMES`) and case constants
        (:data:`CASE_CONSTANTS`; ``w_r`` gives the componentwise bounds of the
        repetitive signal, ``dw_d`` needs the gain ``dt``) the registry declares;
        other names are not computed.  Default: all that apply (a constant whose
        declared gain the case lacks does not).  ``sup_qd`` and ``sup_qdd`` are
        always computed.
    tol, budget, progress, executor
        As for :func:`verify.bounds.compute_constants`.

    Returns
    -------
    constants : dict of str to Bound
    envelope : verify.bounds.Envelope
    stated : list of str
        What the envelope and the disturbance bound assume about the trials.
    """
    declared = [registry.constant(n) for n in registry.names("case")]
    if names is None:
        names = set(registry.names("model"))
        names |= {c.name for c in declared if not c.gain or c.gain in case.gains}
    names = set(names)
    budget = bnd.default_budget(case.model) if budget is None else budget
    envelope, stated = envelope_of(case, tol, budget)
    model_names = [n for n in registry.names("model") if n in names]
    constants = bnd.compute_constants(
        case.model,
        envelope,
        model_names,
        tol=tol,
        progress=progress,
        budget=budget,
        executor=executor,
    )
    parts = model_parts(case.model, envelope, tol, budget)
    inputs = CaseInputs(case, envelope, tol, budget)
    engine = registry.engine_of(case.model)
    for c in declared:
        if not c.always and c.name not in names:
            continue
        if c.gain and c.gain not in case.gains:
            raise InputError(
                str(case.path), f"gains.{c.gain}", f"missing (the constant {c.name} needs it)"
            )
        compute = functools.partial(registry.formulation(c.name, engine), inputs)
        found, notes = cached.cached_steps(_case_step(case, c.name, parts), compute)
        constants.update(found)
        stated.extend(notes)
    return constants, envelope, stated


def base_values(constants: dict[str, bnd.Bound], case: Case) -> dict[str, Value]:
    """The values the theorems are evaluated on: every constant's own ``bound.value``
    (the interval type the conditions compute with, handed on as it is), the
    horizon ``T`` and, when the repetitive signal is bounded,
    ``w_r_width = max_i (sup w_r,i - inf w_r,i)``.
    """
    values = {k: b.value for k, b in constants.items()}
    values["T"] = Value.of_exact(case.trajectory.T_exact)
    widths = [
        values[f"w_r_max_{i}"] - values[f"w_r_min_{i}"]
        for i in range(1, case.model.n + 1)
        if f"w_r_max_{i}" in values
    ]
    if widths:
        width = widths[0]
        for w in widths[1:]:
            width = width.maximum(w)
        values["w_r_width"] = width
    return values


def _case_step(case: Case, step: str, parts: dict[str, object] | None) -> dict[str, object] | None:
    fingerprint = case_fingerprint(case)
    if parts is None or fingerprint is None:
        return None
    return {**parts, "case": fingerprint, "step": step}


def audit(case: Case, constants: dict[str, bnd.Bound]) -> tuple[AuditResult, ...]:
    """Whether each constant the case reports is a valid bound of its declared kind."""
    results = []
    for name, reported in case.reported.items():
        if name not in constants:
            why = f"{name} is not a constant the toolkit computes"
            results.append(AuditResult(name, reported, "unknown", "undecided", why))
            continue
        kind = registry.kind_of(name)
        verdict, why = _judged(reported, constants[name], kind)
        if name == "g_m" and "g_m_paper" in constants:
            paper = constants["g_m_paper"]
            why += (
                f"; the paper's formula n sup|dG_i/dq_j| gives [{paper.lower:.6g}, "
                f"{paper.upper:.6g}]"
            )
        results.append(AuditResult(name, reported, kind, verdict, why))
    return tuple(results)


# per kind: the sign that turns it into an upper bound, the end a valid bound lies beyond, the
# end an invalid one lies beyond, and why it is invalid
_AUDIT = {
    "upper": (1.0, (">=", "upper"), ("<", "lower"), "an upper bound (the true value exceeds it)"),
    "lower": (-1.0, ("<=", "lower"), (">", "upper"), "a lower bound (the true value is below it)"),
}


def _judged(reported: float, bound: bnd.Bound, kind: str) -> tuple[str, str]:
    sign, (valid, near), (invalid, far), meaning = _AUDIT[kind]
    ends = {"lower": bound.lower, "upper": bound.upper}
    if sign * reported >= sign * ends[near]:
        return "valid", f"{reported:g} {valid} certified {near} end {ends[near]:.6g}"
    if sign * reported < sign * ends[far]:
        why = f"{reported:g} {invalid} certified {far} end {ends[far]:.6g}: not {meaning}"
        return "invalid", why
    return "undecided", f"{reported:g} lies in [{bound.lower:.6g}, {bound.upper:.6g}]"
