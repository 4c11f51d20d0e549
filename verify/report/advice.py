"""What to change when a condition fails: the summary box's advice, in words and numbers.

For a failed (or undecided) condition the advice states both sides with
their certified ends, then searches, for every gain and derived quantity
the condition uses, the value at which the condition holds with the
certified intervals of the constants unchanged ("raise sigma to at least
54.8").  The search re-evaluates the theorem's own formulas on the same
interval values the check used, so a threshold it reports is one at which
the certified verdict is ``holds``, not an estimate: the value found by
bisection is rounded outward to three significant digits and checked
again.  A gain is varied with every derived quantity recomputed from it
(and the other conditions of the theorem checked at the new value, since
one gain often enters several); a derived quantity such as psi is varied
with the gains kept (the quantities derived from it follow), which says how
far the dynamics would have to move.  Every evaluation is a
:class:`verify.theorems.TheoremInstance`'s, the checker's own.

The searches of one check share a :class:`verify.theorems.instance.Memo`:
a search step is kept under the signature of its condition (the condition,
the definitions of the quantities it needs, the gains' written and exact
values, the constants' exact values) and the value tried by its bits, and
each derived quantity under the exact key of what it reads.  Sadegh's four
laws state Theorem 3.2's conditions alike, so their searches are computed
once; a kept result is the one recomputing gives, bit for bit.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Hashable, Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np

from verify.check import CheckReport, ConditionResult, TheoremResult
from verify.check import base_values as check_base_values
from verify.theorems import Quantities, TheoremInstance, Value
from verify.theorems.instance import Memo
from verify.theorems.symbolic import reads_key

__all__ = ["Advice", "Remedy", "TheoremModel", "advise", "base_values"]

_STEPS = 40  # doublings tried in each direction: a factor of 2^40 covers any sensible gain
_RESOLUTION = 1e-6  # relative width at which the bisection stops
_FLOAT = struct.Struct("<d")


def base_values(check: CheckReport) -> dict[str, Value]:
    """The values :func:`verify.check.check_case` evaluated the theorems on."""
    return check_base_values(check.constants, check.case)


class TheoremModel:
    """A theorem's quantities and conditions on a case, re-evaluable with other gains.

    A thin layer over :class:`verify.theorems.TheoremInstance` (which evaluates
    every condition) that knows how the case writes each gain, so that a gain
    can be varied as the engineer would write it.

    Parameters
    ----------
    check : CheckReport
    result : TheoremResult
        One theorem of ``check``.
    memo : Memo, optional
        Kept evaluations, shared by the models of one check (the searches of
        theorems stating the same condition on the same quantities then
        evaluate it once per value tried).
    """

    def __init__(self, check: CheckReport, result: TheoremResult, memo: Memo | None = None) -> None:
        self.theorem = result.theorem
        self.result = result
        self.case = check.case
        self.instance = TheoremInstance(self.theorem, self.case, base_values(check), memo=memo)
        self.scalars: dict[str, float] = {}
        self.matrices: dict[str, np.ndarray] = {}
        self.written_as_scalar: set[str] = set()
        for spec in self.theorem.gains:
            if spec.size == "scalar":
                self.scalars[spec.name] = self.case.scalar(spec.name, theorem=self.theorem.id)
                continue
            written = np.asarray(self.case.gains[spec.name], dtype=float)
            if written.ndim == 0:
                self.written_as_scalar.add(spec.name)
            self.matrices[spec.name] = written
        self.derived = {x.id for x in self.theorem.quantities}
        # the case's gains read once; a search step reads anew only the gain it changes
        self.gains = self.instance.read_gains()
        self._unaffected: dict[tuple[str, ...], dict[str, Value]] = {}
        self.current = self.instance.environment(base=self.gains, read=())
        self.memo = memo
        self._tokens: dict[str, Hashable] = {}

    def _signature(self, condition_id: str) -> Hashable:
        """Everything a search step on a condition depends on but the value tried.

        The condition, the definitions of the quantities it needs (in the order
        derived), the specifications of the gains it needs, their values as the
        case writes them (floats, from which a step's gain is written) and the
        exact values of the gains and constants (:func:`reads_key`).  The
        quantities a step takes as given are the case's values of these
        definitions on these inputs, so they are determined too.
        """
        needs = set(self.theorem.needs(condition_id))
        quantities = tuple(q for q in self.theorem.order if q.id in needs)
        inputs = tuple(sorted(needs - self.derived))
        written = tuple(
            (n, repr(self.scalars[n]))
            if n in self.scalars
            else (n, self.matrices[n].shape, self.matrices[n].dtype.str, self.matrices[n].tobytes())
            for n in inputs
            if n in self.scalars or n in self.matrices
        )
        specs = tuple(spec for spec in self.theorem.gains if spec.name in needs)
        condition = self.theorem.condition(condition_id)
        return condition, quantities, specs, written, reads_key(self.gains, inputs)

    def step(
        self, condition_id: str, kind: str, name: str, x: float, build: Callable
    ) -> tuple[str, Value]:
        """Verdict and margin of a condition at one value ``x`` of a variable (``build``
        derives the quantities it reads); kept in the memo, under the signature of the
        condition (:meth:`_signature`) with ``x`` by its bits, so that another theorem's
        search on the same condition and quantities finds it."""

        def compute() -> tuple[str, Value]:
            # only what the condition reads is derived: the other quantities (Sadegh's split
            # search among them) do not enter its margin
            return self.evaluate(build(x, self.reads(condition_id)), condition_id)

        if self.memo is None:
            return compute()
        if condition_id not in self._tokens:
            # equal signatures share one token (the first model's), a cheap key to hash
            signature = self._signature(condition_id)
            self._tokens[condition_id] = self.memo.keep(lambda: ("signature", signature), object)
        token = self._tokens[condition_id]
        return self.memo.keep(lambda: (token, kind, name, type(x), _FLOAT.pack(x)), compute)

    def reads(self, condition_id: str) -> tuple[str, ...]:
        """What a condition reads (a search step derives only the quantities behind it)."""
        return self.theorem.condition(condition_id).reads

    def quantities(
        self,
        scalars: dict[str, float] | None = None,
        matrices: dict[str, float] | None = None,
        wanted: tuple[str, ...] | None = None,
    ) -> Quantities:
        """Gains (the case's, scalar gains replaced, matrix gains scaled by the given factors)
        and the derived quantities (those ``wanted`` depends on, default all)."""
        gains = {k: np.asarray(v) for k, v in (scalars or {}).items()}
        gains |= {k: self.matrices[k] * f for k, f in (matrices or {}).items()}
        if not gains and wanted is None:
            return self.current
        return self.instance.environment(
            gains or None,
            base=self.gains,
            read=tuple(gains),
            fixed=self.unaffected(tuple(gains)),
            wanted=wanted,
        )

    def with_quantity(
        self, name: str, x: float, wanted: tuple[str, ...] | None = None
    ) -> Quantities:
        """The case's gains with a derived quantity set to ``x`` (those reading it re-derived)."""
        fixed = {**self.unaffected((name,)), name: Value.exact(x)}
        return self.instance.environment(fixed=fixed, base=self.gains, read=(), wanted=wanted)

    def unaffected(self, names: tuple[str, ...]) -> dict[str, Value]:
        """The derived quantities that depend on none of ``names``, at the case's values.

        A search step takes them as given instead of deriving them again: they are
        functions of what the step leaves unchanged, so they would come out the same.
        """
        if names not in self._unaffected:
            self._unaffected[names] = {
                q.id: self.current[q.id]
                for q in self.theorem.quantities
                if q.id not in names and not set(names) & set(self.theorem.dependencies(q.id))
            }
        return self._unaffected[names]

    def evaluate(self, q: Quantities, condition_id: str) -> tuple[str, Value]:
        """Certified verdict and margin of one condition on ``q``."""
        outcome = self.instance.evaluate(conditions=(condition_id,), env=q)[condition_id]
        return outcome.verdict, outcome.margin

    def verdict(self, q: Quantities, condition_id: str) -> str:
        """Certified verdict of one condition on ``q``."""
        return self.evaluate(q, condition_id)[0]

    @property
    def consistent(self) -> bool:
        """True when re-evaluation reproduces every verdict of the check."""
        return all(self.verdict(self.current, c.id) == c.verdict for c in self.result.conditions)


@dataclass(frozen=True)
class Remedy:
    """One change that makes a failed condition hold.

    Attributes
    ----------
    variable : str
        Gain (as named in the case file) or derived quantity.
    kind : {"gain", "matrix", "quantity"}
        A scalar gain, a matrix gain scaled by a factor, or a derived quantity.
    direction : {"raise", "lower"}
    value : float
        The new value (gain, quantity) or the factor (matrix gain), rounded outward.
    further : bool
        Whether the condition also holds further in that direction (checked
        at a factor 2 and 10 beyond), which is what "at least" promises.
    breaks : tuple of str
        Conditions of the theorem that hold now and would not after this change alone.
    text : str
    """

    variable: str
    kind: Literal["gain", "matrix", "quantity"]
    direction: Literal["raise", "lower"]
    value: float
    further: bool
    breaks: tuple[str, ...]
    text: str


@dataclass(frozen=True)
class Advice:
    """What a failed or undecided condition needs."""

    theorem: str
    condition: str
    verdict: str
    text: str
    remedies: tuple[Remedy, ...]


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _side(v: Value) -> str:
    if _fmt(v.lo) == _fmt(v.hi):
        return _fmt(v.est)
    return f"{_fmt(v.est)} (certified [{_fmt(v.lo)}, {_fmt(v.hi)}])"


def _round_outward(x: float, x0: float, up: bool, digits: int) -> float:
    """``x`` rounded away from ``x0`` to ``digits`` significant digits.

    Digits of ``x`` itself, unless ``x`` is tiny next to the change it asks
    for (a margin crossing 0), where digits of the change are taken so that
    the threshold reads 1e-05 rather than 7.78e-62.
    """
    if not math.isfinite(x) or x == x0:
        return x
    change = abs(x - x0)
    scale = abs(x) if abs(x) >= 1e-3 * change else change
    step = 10.0 ** (math.floor(math.log10(scale)) - digits + 1)
    k = math.ceil(x / step) if up else math.floor(x / step)
    return float(f"{k * step:.{digits + 3}g}")


def _candidates(x0: float, up: bool, multiplicative: bool) -> Iterator[float]:
    scale = max(abs(x0), 1.0)
    for k in range(1, _STEPS + 1):
        if multiplicative:
            yield x0 * 2.0**k if up else x0 / 2.0**k
        else:
            yield x0 + scale * (2.0 ** (k - 4)) * (1 if up else -1)


def _threshold(
    evaluate: Callable[[float], tuple[str, Value]], x0: float, up: bool, multiplicative: bool
) -> float | None:
    """Nearest value from ``x0`` in one direction at which the condition holds, rounded outward.

    None when none is found within :data:`_STEPS` doublings, or when the
    first two steps leave the margin exactly where it was (the variable
    does not enter it, or not in that direction).
    """

    def holds(x: float) -> bool:
        return evaluate(x)[0] == "holds"

    reference = evaluate(x0)[1]
    previous = x0
    for k, x in enumerate(_candidates(x0, up, multiplicative)):
        verdict, margin = evaluate(x)
        if verdict == "holds":
            bad, good = previous, x
            break
        if k == 1 and margin == reference and evaluate(previous)[1] == reference:
            return None
        previous = x
    else:
        return None
    # bisection to far below the rounding that follows; each step re-derives the theorem
    while abs(good - bad) > _RESOLUTION * max(abs(good), abs(good - x0)):
        middle = (bad + good) / 2
        if holds(middle):
            good = middle
        else:
            bad = middle
    for digits in (3, 6):
        rounded = _round_outward(good, x0, up, digits)
        if holds(rounded):
            return rounded
    return good


def _further(holds: Callable[[float], bool], x0: float, x: float, up: bool, mult: bool) -> bool:
    if mult:
        return all(holds(x * f if up else x / f) for f in (2.0, 10.0))
    return all(holds(x + f * (x - x0)) for f in (1.0, 9.0))


def _remedies(model: TheoremModel, result: ConditionResult) -> list[Remedy]:
    others = [c for c in model.result.conditions if c.id != result.id and c.verdict == "holds"]
    remedies = []
    for name in result.needs:
        if name in model.scalars:
            kind, x0, mult = "gain", model.scalars[name], True

            def build(x: float, wanted=None, name=name) -> Quantities:
                return model.quantities(scalars={name: x}, wanted=wanted)

        elif name in model.matrices:
            kind, x0, mult = "matrix", 1.0, True

            def build(x: float, wanted=None, name=name) -> Quantities:
                return model.quantities(matrices={name: x}, wanted=wanted)

        elif name in model.derived:
            kind, x0 = "quantity", model.current[name].est
            mult = x0 > 0

            def build(x: float, wanted=None, name=name) -> Quantities:
                return model.with_quantity(name, x, wanted=wanted)

        else:
            continue

        def evaluate(x: float, build=build, kind=kind, name=name) -> tuple[str, Value]:
            return model.step(result.id, kind, name, x, build)

        def holds(x: float) -> bool:
            return evaluate(x)[0] == "holds"

        for up in (True, False):
            x = _threshold(evaluate, x0, up, mult)
            if x is None:
                continue
            further = _further(holds, x0, x, up, mult)
            q = build(x)
            breaks = tuple(c.id for c in others if model.verdict(q, c.id) != "holds")
            remedies.append(_remedy(model, name, kind, up, x, further, breaks))
    return remedies


def _remedy(
    model: TheoremModel,
    name: str,
    kind: Literal["gain", "matrix", "quantity"],
    up: bool,
    x: float,
    further: bool,
    breaks: tuple[str, ...],
) -> Remedy:
    direction = "raise" if up else "lower"
    bound = ("at least " if up else "at most ") if further else ""
    if kind == "matrix" and name in model.written_as_scalar:
        value = float(model.matrices[name].flat[0]) * x
        text = f"{direction} {name} to {bound}{_fmt(value)}"
    elif kind == "matrix":
        text = f"scale {name} by a factor of {bound}{_fmt(x)}"
    elif kind == "gain":
        text = f"{direction} {name} to {bound}{_fmt(x)}"
    else:
        text = f"{'bring' if not up else 'raise'} {name} to {bound}{_fmt(x)}"
        text += " (a derived quantity: the dynamics or other gains must move it)"
    if not further:
        text += " (this value; beyond it the condition was not seen to hold)"
    if breaks:
        text += f"; on its own this makes {', '.join(breaks)} fail"
    return Remedy(name, kind, direction, x, further, breaks, text)


def _statement(result: ConditionResult) -> str:
    relation = "exceed" if result.relation == ">" else "reach"
    if result.verdict == "undecided":
        return (
            f"{result.id} is undecided: the margin lies in [{_fmt(result.margin.lo)}, "
            f"{_fmt(result.margin.hi)}], which contains 0"
            + (f"; {result.note.removeprefix('undecided: ')}" if result.note else "")
        )
    text = (
        f"{result.id} fails: the left side {_side(result.lhs)} must {relation} "
        f"the right side {_side(result.rhs)}"
    )
    if result.tight:
        return text + " (they are equal, and the inequality is strict)"
    return text + f", short by {_fmt(-result.margin.est)}"


def advise(check: CheckReport) -> list[Advice]:
    """Advice for every condition of ``check`` that does not hold.

    Parameters
    ----------
    check : CheckReport

    Returns
    -------
    list of Advice
        In the order of the theorems and their conditions.  Remedies are
        searched only where re-evaluating the theorem reproduces the
        check's verdicts (so a threshold is never computed on formulas
        other than those that decided the verdict).
    """
    advice = []
    memo = Memo()
    for result in check.theorems:
        failing = [c for c in result.conditions if c.verdict != "holds"]
        if not failing:
            continue
        model = TheoremModel(check, result, memo)
        searchable = model.consistent
        for c in failing:
            remedies = tuple(_remedies(model, c)) if searchable and c.verdict == "fails" else ()
            advice.append(Advice(result.id, c.id, c.verdict, _statement(c), remedies))
    return advice
