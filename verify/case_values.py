"""The values of a case file's fields, checked for their form.

:class:`CaseValueReader` reads what the sections of a case file
(:mod:`verify.case`) and a gain file are made of: tables, numbers, lists of
numbers, intervals, strings, and the exact rationals the numbers denote.
Every value is validated for its *form* (numbers finite, of at most
:data:`MAX_DIGITS` digits and at most :data:`MAX_MAGNITUDE` in absolute value,
lists of the right length, intervals non-empty); whether the gains a theorem
needs are present, symmetric and definite is checked by the theorem
catalogue, which knows what each theorem requires.
"""

from __future__ import annotations

import math
from decimal import Decimal
from typing import Any

import numpy as np
import sympy as sp

from verify.model.expr import MAX_CONSTANT_BITS, MAX_LITERAL_DIGITS
from verify.model.reader import FileReader

__all__ = ["MAX_DIGITS", "MAX_MAGNITUDE", "CaseValueReader"]

MAX_MAGNITUDE = 1e100
"""Largest absolute value of a number in a case file: squares of gains and their products
with certified constants must stay far inside the floating-point range (1.8e308)."""
MAX_DIGITS = MAX_LITERAL_DIGITS
"""Most significant digits a number of a case file may be written with, as an expression's
literal (:data:`verify.model.expr.MAX_LITERAL_DIGITS`): gains, T and the initial state are
decided as the exact rationals they denote, whose arithmetic pays for every digit.  Their
denominators are held to :data:`verify.model.expr.MAX_CONSTANT_BITS` bits as an
expression's constants are (1e-99999 would be a rational of 330 000 bits)."""


class CaseValueReader(FileReader):
    """The parsed data of a case or gain file, its values read with errors naming the field."""

    def table(self, key: str, allowed: set[str], required: bool = False) -> dict[str, Any]:
        """The top-level table ``key`` (``{}`` when absent and not ``required``), its keys among
        ``allowed`` (any keys when ``allowed`` is empty)."""
        if key not in self.data:
            if required:
                raise self.fail(key, "missing")
            return {}
        value = self.data[key]
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {type(value).__name__}")
        if allowed:
            self.check_keys(value, key, allowed)
        return value

    def number(self, value: Any, field_name: str, *, positive: bool = False) -> float:
        """A finite number within :data:`MAX_MAGNITUDE` and :data:`MAX_DIGITS`, as a float
        (greater than zero when ``positive``)."""
        if isinstance(value, bool) or not isinstance(value, int | float | Decimal):
            raise self.fail(field_name, f"expected a number, got {type(value).__name__}")
        if isinstance(value, Decimal) and not value.is_finite():
            raise self.fail(field_name, f"{value} is not finite")
        try:
            number = float(value)
        except OverflowError:
            raise self.fail(field_name, f"{value} is too large for a float") from None
        if not math.isfinite(number):
            raise self.fail(field_name, f"{value!r} is not finite")
        if abs(number) > MAX_MAGNITUDE:
            raise self.fail(
                field_name, f"{number:g} exceeds the limit {MAX_MAGNITUDE:g} in absolute value"
            )
        # a float (data built in memory) is its own binary rational: only what a file writes
        digits = (
            len(value.as_tuple().digits)
            if isinstance(value, Decimal)
            else len(str(abs(value)))
            if isinstance(value, int)
            else 0
        )
        if digits > MAX_DIGITS:
            raise self.fail(field_name, f"a number of {digits} digits (at most {MAX_DIGITS})")
        places = -value.as_tuple().exponent if isinstance(value, Decimal) else 0
        if places * math.log2(10) > MAX_CONSTANT_BITS:
            raise self.fail(
                field_name,
                f"{value} is an exact rational of more than {MAX_CONSTANT_BITS} bits "
                f"(its denominator is 10**{places})",
            )
        if positive and number <= 0:
            raise self.fail(field_name, f"must be positive, got {number:g}")
        return number

    def vector(self, value: Any, field_name: str, n: int) -> np.ndarray:
        """A list of ``n`` numbers, as floats."""
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(field_name, f"expected a list of {n} numbers")
        return np.array([self.number(v, f"{field_name}[{i + 1}]") for i, v in enumerate(value)])

    def exact_vector(self, value: Any, field_name: str, n: int) -> tuple[sp.Rational, ...]:
        """A list of ``n`` numbers as the exact rationals written."""
        self.vector(value, field_name, n)
        return tuple(self.exact_number(v, f"{field_name}[{i + 1}]") for i, v in enumerate(value))

    def boxes(self, value: Any, field_name: str, n: int) -> tuple[tuple[float, float], ...]:
        """``n`` non-empty intervals ``[lower, upper]``, one per joint."""
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(field_name, f"expected {n} intervals [lower, upper], one per joint")
        result = []
        for i, pair in enumerate(value):
            sub = f"{field_name}[{i + 1}]"
            if not isinstance(pair, list) or len(pair) != 2:
                raise self.fail(sub, "expected [lower, upper]")
            lo, hi = (self.number(v, sub) for v in pair)
            if not lo < hi:
                raise self.fail(sub, f"empty interval: lower {lo:g} is not below upper {hi:g}")
            result.append((lo, hi))
        return tuple(result)

    def strings(self, value: Any, field_name: str) -> tuple[str, ...]:
        """A list of strings."""
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(field_name, "expected a list of strings")
        return tuple(value)

    def exact_number(self, value: Any, field_name: str) -> sp.Rational:
        """The exact rational a number of the file denotes (validated by :meth:`number`)."""
        self.number(value, field_name)
        if isinstance(value, Decimal):
            return sp.Rational(str(value))
        if isinstance(value, int):
            return sp.Integer(value)
        return sp.Rational(*value.as_integer_ratio())
