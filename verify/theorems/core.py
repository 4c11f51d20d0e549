"""Declarative theorems: identifier, source, gains, quantities, assumptions, conditions.

A :class:`Theorem` is meant to be read next to the paper, line by line, the
way a CVXPY problem is read as an objective plus constraints: it lists the
gains the law takes (and what the law requires of them), the constants of
the dynamics it needs, the derived quantities the paper defines (with their
LaTeX), the assumptions, and the conditions ``lhs >= rhs`` (or ``>``) with
their LaTeX statement and the paper's equation numbers.  Nothing here
knows how the constants are computed; the check stage hands each
condition a :class:`Quantities` map of :class:`Value` intervals.

Values and verdicts
-------------------
A :class:`Value` is a certified interval ``[lo, hi]`` together with a best
estimate.  Arithmetic on values uses the outward-rounded interval
primitives of :mod:`verify.bounds.interval`, so the margin ``lhs - rhs`` of
a condition is an interval that contains the margin at the true constants.
The verdict (:func:`verdict_of`) is ``holds`` when the margin is
nonnegative at its unfavourable end, ``fails`` when it is negative even at
its favourable end, ``undecided`` otherwise; a margin within a relative
``1e-12`` of zero at both ends counts as met with equality ("tight"), which
satisfies ``>=`` and violates ``>``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from verify.bounds import interval as ia

__all__ = [
    "TIGHT",
    "Assumption",
    "AssumptionOutcome",
    "Condition",
    "GainSpec",
    "Quantities",
    "Quantity",
    "Theorem",
    "Value",
    "verdict_of",
]

TIGHT = 1e-12
Verdict = Literal["holds", "fails", "undecided"]


def _pair(lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


@dataclass(frozen=True)
class Value:
    """A certified interval with a best estimate.

    ``lo <= true value <= hi`` always; ``est`` is the value at the best
    estimates of the constants (not certified).
    """

    lo: float
    hi: float
    est: float

    @classmethod
    def exact(cls, x: float) -> Value:
        """A value known exactly (a gain as written in the case file)."""
        return cls(float(x), float(x), float(x))

    @classmethod
    def of(cls, x: Any) -> Value:
        """Coerce a number or Value."""
        return x if isinstance(x, Value) else cls.exact(float(x))

    def _wrap(self, pair: tuple, est: float) -> Value:
        lo, hi = ia.sanitize(pair)
        return Value(float(lo), float(hi), est)

    def __add__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._wrap(ia.add(_pair(self.lo, self.hi), _pair(o.lo, o.hi)), self.est + o.est)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._wrap(ia.sub(_pair(self.lo, self.hi), _pair(o.lo, o.hi)), self.est - o.est)

    def __rsub__(self, other: Any) -> Value:
        return Value.of(other) - self

    def __neg__(self) -> Value:
        return Value(-self.hi, -self.lo, -self.est)

    def __mul__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._wrap(ia.mul(_pair(self.lo, self.hi), _pair(o.lo, o.hi)), self.est * o.est)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Value:
        o = Value.of(other)
        est = self.est / o.est if o.est != 0 else math.copysign(math.inf, self.est)
        return self._wrap(ia.div(_pair(self.lo, self.hi), _pair(o.lo, o.hi)), est)

    def __rtruediv__(self, other: Any) -> Value:
        return Value.of(other) / self

    def __pow__(self, k: int) -> Value:
        if not isinstance(k, int):
            raise TypeError("only integer powers of values")
        return self._wrap(ia.pow_int(_pair(self.lo, self.hi), k), self.est**k)

    def sqrt(self) -> Value:
        """Square root (of the nonnegative part)."""
        return self._wrap(ia.sqrt(_pair(max(self.lo, 0.0), self.hi)), math.sqrt(max(self.est, 0)))

    def maximum(self, other: Any) -> Value:
        """Pointwise max of two values."""
        o = Value.of(other)
        return Value(max(self.lo, o.lo), max(self.hi, o.hi), max(self.est, o.est))

    def minimum(self, other: Any) -> Value:
        """Pointwise min of two values."""
        o = Value.of(other)
        return Value(min(self.lo, o.lo), min(self.hi, o.hi), min(self.est, o.est))

    @property
    def width(self) -> float:
        """hi - lo."""
        return self.hi - self.lo

    def to_json(self) -> dict[str, float]:
        """``{"lower", "upper", "estimate"}``."""
        return {"lower": self.lo, "upper": self.hi, "estimate": self.est}


class Quantities(dict):
    """Name -> Value map handed to the formulas; attribute access for readability.

    The gains also travel as matrices (``m(name)``), for the conditions on
    their eigenvalues.
    """

    def __init__(self, values: Mapping[str, Value] = (), matrices=None) -> None:
        super().__init__(values)
        self.matrices: dict[str, np.ndarray] = dict(matrices or {})

    def m(self, name: str) -> np.ndarray:
        """A gain as a matrix."""
        return self.matrices[name]

    def __getattr__(self, name: str) -> Value:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


@dataclass(frozen=True)
class GainSpec:
    """A gain of a control law.

    Attributes
    ----------
    name : str
        Key in the case's ``[gains]`` table.
    size : {"scalar", "n", "m"}
        A scalar, an n x n matrix (n joints) or an m x m matrix (m learned
        parameters, given by the theorem's ``parameter_count``).
    requirement : {"pd", "positive", "psd", None}
        What the law itself requires (violations are input errors).
    description : str
    """

    name: str
    size: Literal["scalar", "n", "m"]
    requirement: Literal["pd", "positive", "psd"] | None
    description: str
    latex: str = ""


@dataclass(frozen=True)
class Quantity:
    """A quantity the paper defines from gains and constants, e.g. psi.

    ``formula`` maps the :class:`Quantities` computed so far to a Value.
    """

    id: str
    latex: str
    source: str
    formula: Callable[[Quantities], Value]
    description: str = ""


@dataclass(frozen=True)
class Condition:
    """A condition ``lhs >= rhs`` (or ``lhs > rhs``) of a theorem.

    Attributes
    ----------
    id : str
    latex : str
        The statement as in the paper.
    source : str
        Equation numbers.
    needs : tuple of str
        Constants and quantities it uses.
    lhs, rhs : callable
        Formulas on the :class:`Quantities`.
    relation : {">=", ">"}
    numbers : str
        LaTeX template with ``{name}`` placeholders, filled with the numbers.
    """

    id: str
    latex: str
    source: str
    needs: tuple[str, ...]
    lhs: Callable[[Quantities], Value]
    rhs: Callable[[Quantities], Value]
    relation: Literal[">=", ">"] = ">="
    numbers: str = ""

    @classmethod
    def positive(cls, cid: str, latex: str, source: str, quantity: str, numbers: str) -> Condition:
        """The condition ``quantity > 0`` on one named quantity or gain."""
        return cls(
            cid, latex, source, (quantity,), lambda q: q[quantity], lambda q: 0.0, ">", numbers
        )


@dataclass(frozen=True)
class AssumptionOutcome:
    """Verdict of an assumption with its reason."""

    verdict: Verdict
    detail: str


@dataclass(frozen=True)
class Assumption:
    """An assumption of a theorem, decided from the case and the evidence."""

    id: str
    latex: str
    source: str
    evaluate: Callable[[Any], AssumptionOutcome]
    description: str = ""


@dataclass(frozen=True)
class Theorem:
    """One theorem of the catalogue.

    Attributes
    ----------
    id : str
    title : str
    paper : str
    source : str
        Where in the paper the theorem is stated.
    law : str
        The control law and its equation numbers.
    gains : tuple of GainSpec
    constants : tuple of str
        Dynamics constants the conditions need (ids of the bounds stage).
    quantities : tuple of Quantity
        Derived quantities, evaluated in order.
    assumptions : tuple of Assumption
    conditions : tuple of Condition
    conclusion : str
        What the theorem then guarantees (LaTeX).
    parameter_count : callable or None
        Size m of the "m" gains, from the case (e.g. the columns of Psi + 1).
    reading : tuple of str
        How ambiguous or misprinted passages of the paper were read.
    """

    id: str
    title: str
    paper: str
    source: str
    law: str
    gains: tuple[GainSpec, ...]
    constants: tuple[str, ...]
    quantities: tuple[Quantity, ...]
    assumptions: tuple[Assumption, ...]
    conditions: tuple[Condition, ...]
    conclusion: str
    parameter_count: Callable[[Any], int] | None = None
    reading: tuple[str, ...] = field(default=())


def verdict_of(lhs: Value, rhs: Value, relation: str = ">=") -> tuple[Verdict, Value, bool]:
    """Verdict of ``lhs >= rhs`` (or ``>``) from certified intervals.

    Returns
    -------
    verdict : {"holds", "fails", "undecided"}
    margin : Value
        ``lhs - rhs`` as an interval (negative when it fails).
    tight : bool
        True when the condition is met with equality within a relative 1e-12.
    """
    margin = lhs - rhs
    # the floor absorbs the absolute widening (2^-1022) of the outward rounding of zero
    scale = max(abs(lhs.est), abs(rhs.est), abs(lhs.hi), abs(rhs.hi), 1e-280)
    tight = abs(margin.lo) <= TIGHT * scale and abs(margin.hi) <= TIGHT * scale
    if relation == ">=":
        if margin.lo >= 0 or tight:
            return "holds", margin, tight
        if margin.hi < 0:
            return "fails", margin, False
    else:
        if margin.lo > 0 and not tight:
            return "holds", margin, False
        if margin.hi <= 0 or tight:
            # met with equality: the strict inequality does not hold
            return "fails", margin, tight
    return "undecided", margin, False


def eigen_value(matrix: np.ndarray, which: Literal["min", "max"]) -> Value:
    """Smallest or largest eigenvalue of a symmetric matrix, with a rounding enclosure.

    A diagonal matrix's eigenvalues are its diagonal, exactly.  Otherwise
    LAPACK's symmetric eigensolver is backward stable: the computed values
    are exact for a matrix within ``c n u ||A||_2`` of ``A``, hence (Weyl) within
    that distance of the true ones; ``c = 16`` and ``||A||_2 <= ||A||_F``
    are used, generous on both counts.
    """
    a = np.asarray(matrix, dtype=float)
    if np.count_nonzero(a - np.diag(np.diag(a))) == 0:
        d = np.diag(a)
        x = float(d.min() if which == "min" else d.max())
        return Value.exact(x)
    eig = np.linalg.eigvalsh(a)
    x = float(eig[0] if which == "min" else eig[-1])
    slack = _rounding_slack(a)
    return Value(x - slack, x + slack, x)


def _rounding_slack(a: np.ndarray) -> float:
    """Distance within which a backward-stable LAPACK eigen/singular value lies of the truth."""
    return 16 * a.shape[0] * np.finfo(float).eps * float(np.linalg.norm(a)) + 1e-300


def singular_min(matrix: np.ndarray) -> Value:
    """Smallest singular value with a rounding enclosure (backward-stable SVD, as above)."""
    a = np.asarray(matrix, dtype=float)
    x = float(np.linalg.svd(a, compute_uv=False)[-1])
    slack = _rounding_slack(a)
    return Value(max(x - slack, 0.0), x + slack, x)
