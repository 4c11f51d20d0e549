"""Outward enclosures of the exact forms over the axes, on the whole grid at once.

An exact form (:mod:`verify.region.forms`) is a sympy expression over the
two axis symbols (:data:`AXES`).  :func:`enclosure` reads it with the one
traversal of :mod:`verify.theorems.atoms` in outward-rounded interval
arithmetic (:mod:`verify.bounds.interval`), vectorised: each axis symbol is
the enclosure of its coordinates, shaped to broadcast over the grid
(:func:`oriented`), so one reading encloses the form at every cell.  The
interpretation keeps a ``-1`` factor as a factor (the form is exact, and
sympy writes a negated product that way) and divides by a divisor's whole
power (``ia.div(x, b**2)``).  A node the interval arithmetic has no meaning
for (a float, a declared function) raises :class:`NoForm`: the condition is
then decided by the checker.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fractions import Fraction

import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.theorems.atoms import Arithmetic, interpret

__all__ = ["AXES", "NoForm", "enclose", "enclosure", "oriented"]

AXES = {"x": sp.Symbol("x_axis", real=True), "y": sp.Symbol("y_axis", real=True)}
"""The symbols of the two axes in an exact form."""


class NoForm(Exception):
    """No exact scalar form here (an interval, a numeric function, a non-diagonal matrix)."""


class _Enclosure(Arithmetic):
    """Interval arithmetic on the axes' enclosures (the leaves)."""

    functions = "interval"
    exact_negation = False

    def __init__(self, leaves: Mapping[str, ia.Interval]) -> None:
        self.leaves = leaves

    def symbol(self, node: sp.Symbol) -> ia.Interval:
        return self.leaves[next(a for a, s in AXES.items() if s == node)]

    def number(self, node: sp.Number) -> ia.Interval:
        if not node.is_Rational:
            raise self.unsupported(node)
        return ia.const(Fraction(int(node.p), int(node.q)))

    def one(self) -> ia.Interval:
        return ia.const(1)

    def add(self, a: ia.Interval, b: ia.Interval) -> ia.Interval:
        return ia.add(a, b)

    def mul(self, a: ia.Interval, b: ia.Interval) -> ia.Interval:
        return ia.mul(a, b)

    def div(self, a: ia.Interval, b: ia.Interval) -> ia.Interval:
        return ia.div(a, b)

    def divide_by(self, value: ia.Interval, divisor: sp.Pow) -> ia.Interval:
        return ia.div(value, interpret(sp.Pow(divisor.base, -divisor.exp), self))

    def power(self, base: ia.Interval, k: sp.Rational) -> ia.Interval:
        if k.is_Integer:
            if k > 0:
                return ia.pow_int(base, int(k))
            return ia.div(ia.const(1), ia.pow_int(base, int(-k)))
        if k == sp.Rational(1, 2):
            return ia.sqrt(base)
        if k == sp.Rational(-1, 2):
            return ia.div(ia.const(1), ia.sqrt(base))
        raise NoForm(f"no interval evaluation of the power {k}")

    def extreme(self, values, larger: bool) -> ia.Interval:
        pick = np.maximum if larger else np.minimum
        parts = list(values)
        lo, hi = parts[0]
        for p in parts[1:]:
            lo, hi = pick(lo, p[0]), pick(hi, p[1])
        return lo, hi

    def absolute(self, node: sp.Abs) -> ia.Interval:
        return ia.abs_(interpret(node.args[0], self))

    def unsupported(self, node: sp.Basic) -> Exception:
        return NoForm(f"no interval evaluation of {node}")


def enclosure(expr: sp.Expr, leaves: Mapping[str, ia.Interval]) -> ia.Interval:
    """Outward-rounded enclosure of an exact form, vectorised over the axis enclosures."""
    return interpret(expr, _Enclosure(leaves))


def oriented(pair: tuple[np.ndarray, np.ndarray], axis: str) -> tuple[np.ndarray, np.ndarray]:
    """An axis enclosure shaped to broadcast over the grid (rows are y, columns x)."""
    if axis == "x":
        return pair[0][None, :], pair[1][None, :]
    return pair[0][:, None], pair[1][:, None]


def enclose(values: Sequence[sp.Rational]) -> tuple[np.ndarray, np.ndarray]:
    """The outward enclosure of exact coordinates."""
    x = np.array([float(v) for v in values])
    return ia.down(x), ia.up(x)
