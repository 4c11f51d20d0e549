"""What the assumptions of a theorem are decided on.

An :class:`Evidence` is built by the check stage for one case: the case
itself, the certified constants as :class:`~verify.theorems.core.Value`
intervals, and lazily computed structural properties.  The assumption
functions of the catalogue read it and return an
:class:`~verify.theorems.core.AssumptionOutcome`; the helpers below are the
decisions several theorems share.
"""

from __future__ import annotations

import functools
import math
import weakref
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from verify.case import Case
from verify.model.algebra import is_zero
from verify.properties import PropertyResult, check_properties, regressor_span
from verify.theorems.core import AssumptionOutcome, Value
from verify.theorems.values import eigen_value, exact_sign

__all__ = ["Evidence"]


def _decimal(value: sp.Rational) -> str:
    """A rational as the exact decimal it is when it has one (as a file writes it), else p/q."""
    q = int(value.q)
    twos = fives = 0
    while q % 2 == 0:
        q, twos = q // 2, twos + 1
    while q % 5 == 0:
        q, fives = q // 5, fives + 1
    if q != 1:
        return str(value)
    places = max(twos, fives)
    digits = str(abs(int(value * 10**places))).rjust(places + 1, "0")
    whole, frac = digits[: len(digits) - places], digits[len(digits) - places :].rstrip("0")
    return ("-" if value < 0 else "") + whole + ("." + frac if frac else "")


def _all_zero(
    gaps: Iterable[tuple[str, sp.Expr]], *, nonzero: str, fails: str, undecided: str, holds: str
) -> AssumptionOutcome:
    """Whether every gap is exactly zero: fails naming each one that is not, else undecided
    naming each one no exact method settles (with the method tried), else holds.

    Parameters
    ----------
    gaps : iterable of (str, sympy expression)
        Each difference that must vanish, with the text that names it.
    nonzero : str
        How a nonzero gap is named: a format of ``text`` and ``gap`` (its value to 6 digits).
    fails, undecided : str
        The start of the detail of that verdict, before the gaps it names.
    holds : str
        The detail when every gap is zero.
    """
    bad, open_ = [], []
    for text, gap in gaps:
        test = is_zero(gap, [])
        if test.zero is False:
            bad.append(nonzero.format(text=text, gap=sp.N(gap, 6)))
        elif test.zero is None:
            open_.append(f"{text} ({test.method})")
    if bad:
        return AssumptionOutcome("fails", fails + "; ".join(bad))
    if open_:
        return AssumptionOutcome("undecided", undecided + "; ".join(open_))
    return AssumptionOutcome("holds", holds)


# the properties depend on the model alone: id(model) -> (a weak reference to it, pid -> result)
_MODEL_PROPERTIES: dict[int, tuple[weakref.ref, dict[str, PropertyResult]]] = {}


@dataclass
class Evidence:
    """The case and everything established about it that assumptions may use."""

    case: Case
    constants: dict[str, Value]
    _properties: dict[str, PropertyResult] = field(default_factory=dict)

    def property(self, pid: str) -> PropertyResult:
        """A structural property of the case's model (computed once per model object)."""
        if pid not in self._properties:
            model = self.case.model
            # shared by the Evidence of every theorem (and every re-check) of one loaded model
            owner, known = _MODEL_PROPERTIES.get(id(model), (None, {}))
            if owner is None or owner() is not model:
                known = {}
                _MODEL_PROPERTIES[id(model)] = (weakref.ref(model), known)
                weakref.finalize(model, _MODEL_PROPERTIES.pop, id(model), None)
            if pid not in known:
                known[pid] = check_properties(model, [pid], samples=200).properties[pid]
            self._properties[pid] = known[pid]
        return self._properties[pid]

    @functools.cached_property
    def span(self) -> PropertyResult | None:
        """Tayebi's P3 for the case's Psi, or None without a Psi."""
        if self.case.psi is None:
            return None
        return regressor_span(self.case.model, self.case.psi)

    # -- decisions shared by several theorems ---------------------------------

    def exact_property(self, pid: str, meaning: str) -> AssumptionOutcome:
        """An exact structural property as an assumption (``meaning`` leads its reason,
        unless the property's own detail states it already)."""
        result = self.property(pid)
        stated = result.detail if meaning in result.detail else f"{meaning}: {result.detail}"
        if result.holds is None and not result.exact:
            return AssumptionOutcome("undecided", stated)
        if result.holds is None:
            return AssumptionOutcome("undecided", f"{pid} does not apply: {result.detail}")
        if not result.exact:
            verdict = "fails" if result.holds is False else "undecided"
            return AssumptionOutcome(
                verdict, f"{meaning}: decided only numerically: {result.detail}"
            )
        return AssumptionOutcome("holds" if result.holds else "fails", stated)

    def inertia_bounded(self) -> AssumptionOutcome:
        """P1: M symmetric, and certified 0 < beta1 <= lambda(M) <= beta2 < inf.

        Symmetry must be proved (a refutation fails P1, an open question
        leaves it undecided); an infinite or non-positive end never certifies.
        """
        sym = self.property("inertia_symmetric")
        beta1, beta2 = self.constants["beta1"], self.constants["beta2"]
        text = f"certified beta1 in [{beta1.lo:.6g}, {beta1.hi:.6g}], beta2 <= {beta2.hi:.6g}"
        if sym.holds is False:
            return AssumptionOutcome("fails", f"M is not symmetric: {sym.detail}")
        if sym.holds is not True:
            return AssumptionOutcome("undecided", f"symmetry of M: {sym.detail}")
        if not (math.isfinite(beta1.lo) and math.isfinite(beta1.hi)):
            return AssumptionOutcome(
                "undecided", f"M has no finite certified bound on the envelope: {text}"
            )
        if beta1.hi <= 0:
            return AssumptionOutcome(
                "fails",
                f"M is singular or indefinite somewhere on the envelope (lambda_min(M) <= "
                f"{beta1.hi:.6g} <= 0): {text}",
            )
        if beta1.lo > 0 and math.isfinite(beta2.hi):
            how = self.property("inertia_positive_by_structure").holds and " (also by structure)"
            return AssumptionOutcome(
                "holds", f"M symmetric and positive definite{how or ''}: {text}"
            )
        if not math.isfinite(beta2.hi):
            return AssumptionOutcome(
                "undecided",
                f"M is not proved bounded on the envelope (beta2 has no finite "
                f"certified bound): {text}",
            )
        if self.property("inertia_positive_by_structure").holds:
            return AssumptionOutcome(
                "undecided",
                "M is positive definite by structure (every articulated-body pivot is at least "
                "its body's own axial inertia), but beta1's certified lower end is not yet "
                f"positive, and the conditions use its number: {text}",
            )
        singular = self._singular_at_zero()
        if singular is not None:
            return AssumptionOutcome("fails", f"{singular}: {text}")
        return AssumptionOutcome(
            "undecided",
            f"M is not proved positive definite: beta1's certified interval reaches 0 (M may "
            f"be singular on the envelope; refine beta1 if it is not): {text}",
        )

    def _singular_at_zero(self) -> str | None:
        """A refutation of M > 0 at q = 0 (nominal parameters), decided exactly, or None.

        Where beta1's interval reaches 0, M evaluated at a point of the envelope
        with rational entries (q = 0 makes sin and cos rational) has an exact
        smallest eigenvalue: if it is <= 0, P1 fails with that witness.
        """
        model = self.case.model
        if model.M is None:
            return None
        joints = self.case.envelope.joints
        boxes = joints if joints is not None else [(j.lower, j.upper) for j in model.joints]
        if not all(lo <= 0 <= hi for lo, hi in boxes):
            return None
        at = dict.fromkeys(model.q, sp.Integer(0)) | model.nominal_values()
        matrix = model.M.xreplace(at)
        if not all(e.is_Rational for e in matrix):
            return None
        lowest = eigen_value(matrix, "min")
        sign = exact_sign(lowest.number())
        if sign is None or sign > 0:
            return None
        return (
            f"M is not positive definite: lambda_min(M) = {sp.nsimplify(lowest.number())} <= 0 "
            "exactly at q = 0 (nominal parameters)"
        )

    def finite(self, *names: str, meaning: str) -> AssumptionOutcome:
        """Constants with finite certified upper bounds."""
        parts = [f"{n} <= {self.constants[n].hi:.6g}" for n in names]
        infinite = [n for n in names if not math.isfinite(self.constants[n].hi)]
        text = f"{meaning}: {', '.join(parts)}"
        if infinite:
            text += (
                f"; {', '.join(infinite)} not proved finite (undefined or unbounded on part of "
                "the envelope, or the budget ran out: see the constant's reason)"
            )
        return AssumptionOutcome("undecided" if infinite else "holds", text)

    def identity_multiple(self, name: str, law: str) -> AssumptionOutcome:
        """A gain the law writes as a scalar times the identity, decided on its exact entries.

        ``law`` names where the law says so, e.g. ``"(13)"``.  A scalar gain
        is one; a diagonal or full one must have equal diagonal entries and
        zero off-diagonal ones exactly as written (20 and 20 + 1e-16 differ,
        although their floats do not).
        """
        case = self.case
        entries = case.exact_gain(name, case.model.n, theorem=law)
        first = entries[0, 0]
        for (i, j), value in np.ndenumerate(np.array(entries.tolist(), dtype=object)):
            if i != j and value != 0:
                return AssumptionOutcome(
                    "fails",
                    f"{name} is not a multiple of I as {law} requires: entry ({i + 1}, {j + 1}) "
                    f"= {_decimal(value)} is off the diagonal",
                )
            if i == j and value != first:
                return AssumptionOutcome(
                    "fails",
                    f"{name} is not a multiple of I as {law} requires: diagonal entry {i + 1} "
                    f"= {_decimal(value)} differs from entry 1 = {_decimal(first)}",
                )
        return AssumptionOutcome(
            "holds", f"{name} = {_decimal(first)} I as {law} requires (exactly as written)"
        )

    def resetting(self) -> AssumptionOutcome:
        """A2: every trial starts on the desired trajectory, decided on the exact numbers.

        The case must state the policy (a hypothesis the file does not state
        is not one that holds), and a given initial state must equal q_d(0),
        qdot_d(0) exactly: the rationals the file writes against the exact
        desired values, as the conditions are decided, not their floats.
        """
        case = self.case
        if not case.initial_stated:
            return AssumptionOutcome(
                "undecided",
                "resetting: not stated in the case (add [initial] policy = 'resetting', or "
                "'alignment')",
            )
        if case.initial_policy != "resetting":
            return AssumptionOutcome(
                "fails", f"the case uses the {case.initial_policy} policy, not resetting"
            )
        traj = case.trajectory
        gaps = []
        for label, desired, name in (("q", traj.q, "q_d"), ("qd", traj.qd, "qdot_d")):
            given = case.exact_initial(label)
            if given is None:
                continue
            for i, (value, expr) in enumerate(zip(given, desired, strict=True)):
                start = expr.subs(traj.t, 0)
                text = (
                    f"initial.{label}[{i + 1}] = {_decimal(value)} against "
                    f"{name}[{i + 1}](0) = {start}"
                )
                gaps.append((text, start - value))
        stated = (
            " (the given initial state equals them exactly)"
            if case.initial_q is not None or case.initial_qd is not None
            else ""
        )
        return _all_zero(
            gaps,
            nonzero="{text} (difference {gap})",
            fails="the initial state is not on the trajectory: ",
            undecided="resetting not decided exactly: ",
            holds=f"resetting: each trial starts at q_d(0), qdot_d(0) (stated in the case){stated}",
        )

    def alignment(self) -> AssumptionOutcome:
        """Theorem 4's alignment: q_d(0) = q_d(T) and qdot_d(0) = qdot_d(T), decided exactly.

        T is the exact rational the file writes (1.00000000000000001 is not 1).
        """
        case = self.case
        if not case.initial_stated:
            return AssumptionOutcome(
                "undecided",
                "alignment: not stated in the case (add [initial] policy = 'alignment')",
            )
        if case.initial_policy != "alignment":
            return AssumptionOutcome(
                "fails", "the case uses resetting; alignment needs initial.policy = 'alignment'"
            )
        traj = case.trajectory
        horizon = traj.T_exact
        written = _decimal(horizon)
        gaps = [
            (
                f"{label}[{i + 1}](T) - {label}[{i + 1}](0)",
                e.subs(traj.t, horizon) - e.subs(traj.t, 0),
            )
            for label, matrix in (("q_d", traj.q), ("qdot_d", traj.qd))
            for i, e in enumerate(matrix)
        ]
        return _all_zero(
            gaps,
            nonzero="{text} = {gap}",
            fails=f"the trajectory is not aligned (T = {written}): ",
            undecided=f"alignment not decided exactly (T = {written}): ",
            holds=f"q_d(0) = q_d(T) and qdot_d(0) = qdot_d(T) exactly (T = {written})",
        )

    def bounded_trajectory(self) -> AssumptionOutcome:
        """The desired trajectory's first and second derivatives are bounded on [0, T]."""
        return self.finite(
            "sup_qd", "sup_qdd", meaning="certified bounds of |qdot_d| and |qddot_d| on [0, T]"
        )
