"""The one interval value type, from the bounds to the verdicts.

A :class:`Value` is a certified interval ``[lo, hi]`` with a best estimate,
and, where it is known exactly, the exact number itself (``known``: a sympy
rational or algebraic number).  Gains are written in the case file as
decimals, which are exact rationals, so every quantity computed from gains
and exact trajectory numbers alone is exact: sums, products, quotients and
integer powers of rationals in rational arithmetic, square roots and the
eigenvalues of rational symmetric matrices as algebraic numbers.  Where a
certified interval enters, arithmetic falls back to the outward-rounded
interval primitives of :mod:`verify.bounds.interval`, so the margin ``lhs -
rhs`` of a condition is an interval that contains the margin at the true
constants.

One type from bounds to verdicts
--------------------------------
The bounds stage's :class:`verify.bounds.Bound` is the *record of a
computation*: its bracket, a ``Value``, held as ``bound.value``, with the
witness point, method, box count, stopping reason and time the reports and
the constants cache keep.  The conditions of :mod:`verify.theorems` compute
with the same ``Value`` objects: :func:`verify.check.base_values` hands
``bound.value`` on unchanged, and the margins of the conditions are
``Value`` too, without a witness (a margin has none).  The type lives here,
in the bounds stage, because the theorems import the bounds and not the
reverse.  A certified constant's value carries no exact number (the bounds
are floats), which is what lets the cache's JSON round-trip it exactly.

Finite ends in float arithmetic
-------------------------------
The primitives of :mod:`verify.bounds.interval` work on numpy arrays; on
one interval their call overhead is most of the cost (the advice's threshold
searches make some 30 000 such operations per case).  Where every end is
finite, ``+ - * /``, squares and square roots of Values are computed in
Python float arithmetic instead: the same IEEE 754 double operations in the
same order as the primitives (``down``/``up``, the four endpoint products
and quotients, ``mig``/``mag`` for a square), so the ends are the same
floats bit for bit.  The primitives' special cases (NaN, infinite ends, a
denominator containing 0) stay with them: the float path declines them.
The only difference, Python's ``min``/``max`` against numpy's on a signed
zero, is erased by the outward rounding (``down(-0.0) == down(0.0)``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp
from sympy.core.evalf import PrecisionExhausted

from verify.bounds import interval as ia

__all__ = ["UNDEFINED", "Value", "exact_number", "exact_sign"]

# Digits to which an algebraic number is evaluated for its float enclosure and its sign;
# sympy's strict evalf either meets them (relative accuracy) or raises.
_DIGITS = (30, 120, 500)
_MAX = np.finfo(float).max


def exact_sign(x: sp.Expr) -> int | None:
    """Sign (-1, 0, 1) of an exact real algebraic number, or None if it cannot be decided.

    Rationals are decided directly.  Otherwise sympy's strict ``evalf`` either
    returns the number to the requested *relative* accuracy (so its sign is
    the true sign) or raises; a number that stays unresolved is tested for zero
    exactly by its minimal polynomial (the polynomial ``x`` means zero).
    """
    if x.is_Rational:
        return (x.p > 0) - (x.p < 0)
    for digits in _DIGITS:
        try:
            value = x.evalf(digits, strict=True)
        except PrecisionExhausted:
            value = None
        if value is not None and value.is_Number and value != 0 and value.is_real:
            return 1 if value > 0 else -1
        if digits == _DIGITS[0]:
            try:
                poly = sp.minimal_polynomial(x, sp.Dummy("x"), polys=True)
            except (NotImplementedError, sp.polys.polyerrors.PolynomialError, ValueError):
                continue
            if poly.degree() == 1 and poly.TC() == 0:
                return 0
    return None


def _down(f: Fraction) -> float:
    """Largest float <= f (the largest finite float's negative for -inf overflow)."""
    try:
        x = float(f)
    except OverflowError:
        return _MAX if f > 0 else -math.inf
    if Fraction(x) > f:
        x = math.nextafter(x, -math.inf)
    return x


def _up(f: Fraction) -> float:
    """Smallest float >= f (0.0, not -0.0, for zero)."""
    return -_down(-f) + 0.0


def _enclosure(x: sp.Expr) -> tuple[float, float, float] | None:
    """(lo, hi, estimate) floats around an exact number, or None if it is not a real number."""
    if x.is_Rational:
        f = Fraction(int(x.p), int(x.q))
        est = _down(f)
        return _down(f), _up(f), est if math.isfinite(est) else _up(f)
    if x.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or x.is_real is False:
        return None
    for digits in _DIGITS:
        try:
            value = x.evalf(digits, strict=True)
        except PrecisionExhausted:
            continue
        if not (value.is_Number and value.is_real):
            return None
        mid = Fraction(sp.Rational(value).p, sp.Rational(value).q)
        # strict evalf guarantees the requested relative accuracy; 10^-(digits - 5) covers it
        slack = abs(mid) * Fraction(1, 10 ** (digits - 5))
        return _down(mid - slack), _up(mid + slack), float(mid)
    # a number too close to zero for the relative accuracy: it is zero when exact_sign says so
    if exact_sign(x) == 0:
        return 0.0, 0.0, 0.0
    return None


def exact_number(x: Any) -> sp.Expr | None:
    """An exact sympy number for a Python/numpy/sympy number, or None (NaN, infinity)."""
    if isinstance(x, sp.Basic):
        return x if x.is_number and x.is_finite else None
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, int | np.integer):
        return sp.Integer(int(x))
    value = float(x)
    if not math.isfinite(value):
        return None
    # a float is an exact binary rational
    n, d = value.as_integer_ratio()
    return sp.Rational(n, d)


def _down1(x: float) -> float:
    """:func:`verify.bounds.interval.down` of one float, in float arithmetic."""
    return _MAX if x == math.inf else x - (abs(x) * ia._REL + ia._ABS)


def _up1(x: float) -> float:
    """:func:`verify.bounds.interval.up` of one float, in float arithmetic."""
    return -_MAX if x == -math.inf else x + (abs(x) * ia._REL + ia._ABS)


def _add1(a: float, b: float, c: float, d: float) -> tuple[float, float]:
    return _down1(a + c), _up1(b + d)


def _sub1(a: float, b: float, c: float, d: float) -> tuple[float, float]:
    return _down1(a - d), _up1(b - c)


def _mul1(a: float, b: float, c: float, d: float) -> tuple[float, float]:
    p1, p2, p3, p4 = a * c, a * d, b * c, b * d
    return _down1(min(min(p1, p2), min(p3, p4))), _up1(max(max(p1, p2), max(p3, p4)))


def _div1(a: float, b: float, c: float, d: float) -> tuple[float, float] | None:
    if not (c > 0.0 or d < 0.0):  # a denominator that may contain 0: the primitive's case
        return None
    q1, q2, q3, q4 = a / c, a / d, b / c, b / d
    return _down1(min(min(q1, q2), min(q3, q4))), _up1(max(max(q1, q2), max(q3, q4)))


def _pair(lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


@dataclass(frozen=True)
class Value:
    """A certified interval with a best estimate, and the exact number when it is known.

    ``lo <= true value <= hi`` always; ``est`` is the value at the best
    estimates of the constants (not certified); ``known`` is the exact value
    (a sympy rational or algebraic number) when every input was exact.
    """

    lo: float
    hi: float
    est: float
    known: sp.Expr | None = field(default=None, compare=False)

    @classmethod
    def exact(cls, x: Any) -> Value:
        """A value known exactly: a gain as written in the case file, a rational, a float.

        A float is taken as the binary rational it is; NaN and infinities are
        not numbers and give the unbounded interval, never an exact value.
        """
        known = exact_number(x)
        if known is None:
            return cls(-math.inf, math.inf, float("nan"))
        return cls.of_exact(known)

    @classmethod
    def of_exact(cls, known: sp.Expr) -> Value:
        """The Value of an exact sympy number (unbounded if it is not a real number)."""
        enclosure = _enclosure(known)
        if enclosure is None:
            return cls(-math.inf, math.inf, float("nan"))
        lo, hi, est = enclosure
        return cls(lo, hi, est, known)

    @classmethod
    def of(cls, x: Any) -> Value:
        """Coerce a number or Value."""
        return x if isinstance(x, Value) else cls.exact(x)

    @property
    def is_exact(self) -> bool:
        """True when the exact number is known."""
        return self.known is not None

    def number(self) -> sp.Expr:
        """The exact number (ValueError when only an interval is known)."""
        if self.known is None:
            raise ValueError("the value is only known as an interval")
        return self.known

    def _wrap(self, pair: tuple, est: float) -> Value:
        lo, hi = ia.sanitize(pair)
        return Value(float(lo), float(hi), est)

    def _interval(self, operation: Callable, *others: Value) -> tuple:
        """An interval primitive on the ends; infinite and NaN ends are handled by the
        primitives and :func:`verify.bounds.interval.sanitize`, not warned about."""
        with np.errstate(all="ignore"):
            return operation(_pair(self.lo, self.hi), *(_pair(o.lo, o.hi) for o in others))

    def _exact_or(
        self, other: Value, op: Callable, interval: Callable, est: float, floats: Callable
    ) -> Value:
        """``op`` on the exact numbers when both are known (and finite), else ``interval``
        (``floats``, the same in float arithmetic, where every end is finite)."""
        if self.known is not None and other.known is not None:
            result = op(self.known, other.known)
            if result.is_number and result.is_finite:
                return Value.of_exact(result)
        ends = (self.lo, self.hi, other.lo, other.hi)
        if all(map(math.isfinite, ends)):
            found = floats(*ends)
            if found is not None:
                return Value(float(found[0]), float(found[1]), est)
        return self._wrap(self._interval(interval, other), est)

    def __add__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._exact_or(o, lambda a, b: a + b, ia.add, self.est + o.est, _add1)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._exact_or(o, lambda a, b: a - b, ia.sub, self.est - o.est, _sub1)

    def __rsub__(self, other: Any) -> Value:
        return Value.of(other) - self

    def __neg__(self) -> Value:
        known = None if self.known is None else -self.known
        # + 0.0 keeps an exact zero from turning into -0.0
        return Value(-self.hi + 0.0, -self.lo + 0.0, -self.est + 0.0, known)

    def __mul__(self, other: Any) -> Value:
        o = Value.of(other)
        return self._exact_or(o, lambda a, b: a * b, ia.mul, self.est * o.est, _mul1)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Value:
        o = Value.of(other)
        est = self.est / o.est if o.est != 0 else math.copysign(math.inf, self.est)
        if o.known is not None and o.known == 0:
            return Value(-math.inf, math.inf, est)
        return self._exact_or(o, lambda a, b: a / b, ia.div, est, _div1)

    def __rtruediv__(self, other: Any) -> Value:
        return Value.of(other) / self

    def __pow__(self, k: int) -> Value:
        if not isinstance(k, int):
            raise TypeError("only integer powers of values")
        if self.known is not None and not (k < 0 and self.known == 0):
            return Value.of_exact(self.known**k)
        if k <= 0:
            return Value.exact(1) / self ** (-k) if k < 0 else Value.exact(1)
        try:
            est = self.est**k
        except (OverflowError, ZeroDivisionError):
            est = math.inf
        if k == 2 and math.isfinite(self.lo) and math.isfinite(self.hi):
            # ia.sqr: mignitude and magnitude squared
            low, high = max(max(self.lo, -self.hi), 0.0), max(-self.lo, self.hi)
            return Value(float(max(_down1(low * low), 0.0)), float(_up1(high * high)), est)
        return self._wrap(self._interval(lambda a: ia.pow_int(a, k)), est)

    def sqrt(self) -> Value:
        """Square root (of the nonnegative part)."""
        if self.known is not None and exact_sign(self.known) in (0, 1):
            return Value.of_exact(sp.sqrt(self.known))
        low, est = max(self.lo, 0.0), math.sqrt(max(self.est, 0))
        if math.isfinite(low) and math.isfinite(self.hi) and self.hi >= 0.0:
            # ia.sqrt on a nonnegative interval
            return Value(max(_down1(math.sqrt(low)), 0.0), _up1(math.sqrt(self.hi)), est)
        with np.errstate(all="ignore"):
            root = ia.sqrt(_pair(low, self.hi))
        return self._wrap(root, est)

    def _pick(self, other: Any, larger: bool) -> Value:
        o = Value.of(other)
        if self.known is not None and o.known is not None:
            sign = exact_sign(self.known - o.known)
            if sign is not None:
                return self if (sign >= 0) == larger else o
        pick = max if larger else min
        # an undefined estimate stays undefined, whichever operand it is
        est = math.nan if math.isnan(self.est) or math.isnan(o.est) else pick(self.est, o.est)
        return Value(pick(self.lo, o.lo), pick(self.hi, o.hi), est)

    def maximum(self, other: Any) -> Value:
        """Pointwise max of two values."""
        return self._pick(other, True)

    def minimum(self, other: Any) -> Value:
        """Pointwise min of two values."""
        return self._pick(other, False)

    @property
    def width(self) -> float:
        """hi - lo."""
        return self.hi - self.lo

    def to_json(self) -> dict[str, Any]:
        """``{"lower", "upper", "estimate", "exact"}``; ``exact`` is the rational as text."""
        exact = None
        if self.known is not None:
            exact = str(self.known) if self.known.is_Rational else "algebraic"
        return {"lower": self.lo, "upper": self.hi, "estimate": self.est, "exact": exact}


UNDEFINED = Value(-math.inf, math.inf, float("nan"))
"""The value of an undefined expression: nothing depending on it is decided."""
