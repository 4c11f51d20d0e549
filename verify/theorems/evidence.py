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
from dataclasses import dataclass, field

import sympy as sp

from verify.case import Case
from verify.model.algebra import is_zero
from verify.properties import PropertyResult, check_properties, regressor_span
from verify.theorems.core import AssumptionOutcome, Value
from verify.theorems.values import eigen_value, exact_sign

__all__ = ["Evidence"]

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
        """An exact structural property as an assumption."""
        result = self.property(pid)
        if result.holds is None and not result.exact:
            return AssumptionOutcome("undecided", f"{meaning}: {result.detail}")
        if result.holds is None:
            return AssumptionOutcome("undecided", f"{pid} does not apply: {result.detail}")
        if not result.exact:
            verdict = "fails" if result.holds is False else "undecided"
            return AssumptionOutcome(
                verdict, f"{meaning}: decided only numerically: {result.detail}"
            )
        return AssumptionOutcome(
            "holds" if result.holds else "fails", f"{meaning}: {result.detail}"
        )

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

    def resetting(self) -> AssumptionOutcome:
        """A2: every trial starts on the desired trajectory."""
        case = self.case
        if case.initial_policy != "resetting":
            return AssumptionOutcome(
                "fails", f"the case uses the {case.initial_policy} policy, not resetting"
            )
        traj = case.trajectory
        for label, given, desired in (
            ("q", case.initial_q, traj.q),
            ("qdot", case.initial_qd, traj.qd),
        ):
            if given is None:
                continue
            start = [float(e.subs(traj.t, 0)) for e in desired]
            if any(abs(a - b) > 0 for a, b in zip(given, start, strict=True)):
                return AssumptionOutcome(
                    "fails", f"initial.{label} = {list(given)} differs from the desired {start}"
                )
        return AssumptionOutcome(
            "holds", "resetting: each trial starts at q_d(0), qdot_d(0) (stated in the case)"
        )

    def alignment(self) -> AssumptionOutcome:
        """Theorem 4's alignment: q_d(0) = q_d(T) and qdot_d(0) = qdot_d(T), decided exactly."""
        case = self.case
        if case.initial_policy != "alignment":
            return AssumptionOutcome(
                "fails", "the case uses resetting; alignment needs initial.policy = 'alignment'"
            )
        traj = case.trajectory
        horizon = sp.nsimplify(traj.T, rational=True)
        bad, open_ = [], []
        for label, matrix in (("q_d", traj.q), ("qdot_d", traj.qd)):
            for i, e in enumerate(matrix):
                gap = e.subs(traj.t, horizon) - e.subs(traj.t, 0)
                test = is_zero(gap, [])
                if test.zero is False:
                    bad.append(f"{label}[{i + 1}](T) - {label}[{i + 1}](0) = {sp.N(gap, 6)}")
                elif test.zero is None:
                    open_.append(f"{label}[{i + 1}](T) - {label}[{i + 1}](0) ({test.method})")
        if bad:
            return AssumptionOutcome("fails", "the trajectory is not aligned: " + "; ".join(bad))
        if open_:
            return AssumptionOutcome(
                "undecided", "alignment not decided exactly: " + "; ".join(open_)
            )
        return AssumptionOutcome(
            "holds", f"q_d(0) = q_d(T) and qdot_d(0) = qdot_d(T) exactly (T = {traj.T:g})"
        )

    def bounded_trajectory(self) -> AssumptionOutcome:
        """The desired trajectory's first and second derivatives are bounded on [0, T]."""
        return self.finite(
            "sup_qd", "sup_qdd", meaning="certified bounds of |qdot_d| and |qddot_d| on [0, T]"
        )
