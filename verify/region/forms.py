"""Exact scalar forms of the conditions over the two axes.

A condition whose margin reads only gains and exact values has an exact scalar form over
the axes (:data:`verify.region.intervals.AXES`): the gains substituted (diagonal matrices
by their entries, a multiple of the identity by one entry, which needs no size: dcal's
Gamma = 1 is 1 I whatever m is), the quantities that move with the axes inlined, the
declared matrix functions of diagonal matrices written out by their own ``diagonal``
meaning (:mod:`verify.theorems.atoms`: lambda_min(a I) = a, ...).  The form is the one
traversal of the condition's trees in sympy's exact arithmetic (:class:`ExactForm`):
sympy's own evaluation cancels what the law's ties make equal (K_p - sigma K_v = 0), and
the divisions and square roots met on the way are kept as the form's domain, so that a
cancelled quotient (0 / max|K_p|) still counts as undefined where its denominator is 0.
Sums, products and extrema are built n-ary and a ``-1`` factor stays a factor, so the
forms are the canonical trees sympy builds from the written ones.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.region.codes import FAILS, HOLDS, UNDECIDED, classify
from verify.region.intervals import AXES, NoForm, enclose, enclosure, oriented
from verify.region.ties import GainLaw
from verify.theorems import Condition, Value
from verify.theorems.atoms import Arithmetic, interpret

__all__ = ["Diagonal", "ExactForm", "diagonal_of"]


@dataclass(frozen=True)
class Diagonal:
    """A diagonal matrix by its entries; a single entry is that multiple of the identity
    of any size (so a gain written as a scalar needs no size)."""

    entries: tuple[sp.Expr, ...]

    def combine(self, other: Diagonal, op: Callable[[sp.Expr, sp.Expr], sp.Expr]) -> Diagonal:
        a, b = self.entries, other.entries
        if len(a) != len(b) and 1 not in (len(a), len(b)):
            raise NoForm("diagonal matrices of different sizes")
        size = max(len(a), len(b))
        a, b = (a * size if len(a) == 1 else a), (b * size if len(b) == 1 else b)
        return Diagonal(tuple(op(p, q) for p, q in zip(a, b, strict=True)))

    def times(self, factor: sp.Expr) -> Diagonal:
        return Diagonal(tuple(factor * e for e in self.entries))


def diagonal_of(value: np.ndarray) -> sp.Expr | Diagonal:
    """A case's exact gain (scalar, diagonal list or matrix) as a form."""
    if value.ndim == 0:
        return value[()]
    if value.ndim == 1:
        return Diagonal(tuple(value.tolist()))
    n = value.shape[0]
    if any(value[i, j] != 0 for i in range(n) for j in range(n) if i != j):
        raise NoForm("a matrix gain that is not diagonal")
    return Diagonal(tuple(value[i, i] for i in range(n)))


class ExactForm(Arithmetic):
    """The exact scalar form of a condition's margin over the axis symbols, and its domain.

    ``margin`` is lhs - rhs with the gains at a cell written over ``AXES``;
    ``domain`` holds ``(expression, kind)`` pairs, kind ``"nonzero"`` (a
    denominator) or ``"nonnegative"`` (under a square root): where one is not
    certainly met the checker's evaluation is undefined or its own, and the
    cell is decided by the checker.
    """

    functions = "diagonal"
    exact_negation = False

    def __init__(self, law: GainLaw, env: Mapping[str, Value], moving: set[str], c: Condition):
        self.law, self.env, self.moving = law, env, moving
        self.theorem = law.theorem
        self.quantities = {q.id: q for q in self.theorem.quantities}
        self.domain: list[tuple[sp.Expr, str]] = []
        self._memo: dict[str, sp.Expr] = {}
        self.relation = c.relation
        self.margin = self.scalar(c.lhs) - self.scalar(c.rhs)
        self.symbols = {a: s for a, s in AXES.items() if s in self.margin.free_symbols} | {
            a: s for a, s in AXES.items() for e, _ in self.domain if s in e.free_symbols
        }

    # -- building

    def gain(self, name: str) -> sp.Expr | Diagonal:
        law = self.law
        for axis, gain in (("x", law.xg), ("y", law.yg)):
            if name == gain:
                if law.scaled(name):
                    form = diagonal_of(law.base[name])
                    return form.times(AXES[axis]) if isinstance(form, Diagonal) else AXES[axis]
                spec = next(s for s in self.theorem.gains if s.name == name)
                return AXES[axis] if spec.size == "scalar" else Diagonal((AXES[axis],))
        for gain, factor, base, ratio in law.tied:
            if name == gain:
                scale = self.gain(factor) if factor else ratio
                form = self.gain(base)
                if isinstance(scale, Diagonal):
                    raise NoForm("a tie by a matrix")
                return form.times(scale) if isinstance(form, Diagonal) else scale * form
        form = diagonal_of(law.base[name])
        spec = next(s for s in self.theorem.gains if s.name == name)
        if spec.size != "scalar" and not isinstance(form, Diagonal):
            return Diagonal((form,))
        return form

    def value(self, name: str) -> sp.Expr:
        """A name that is not a gain: an inlined quantity that moves, or an exact value."""
        if name in self._memo:
            return self._memo[name]
        quantity = self.quantities.get(name)
        if quantity is not None and set(self.theorem.dependencies(name)) & self.moving:
            if quantity.expr is None:
                raise NoForm(f"{name} is a numeric function of an axis gain")
            result = self.scalar(quantity.expr)
        else:
            known = self.env[name].known if name in self.env else None
            if known is None:
                raise NoForm(f"{name} is known only as an interval")
            result = known
        self._memo[name] = result
        return result

    def div(self, a: sp.Expr, b: sp.Expr) -> sp.Expr:
        self.domain.append((b, "nonzero"))
        return a / b

    # -- the interpretation (verify.theorems.atoms)

    def scalar(self, expr: sp.Basic) -> sp.Expr:
        """The form of a scalar expression."""
        return interpret(expr, self)

    def symbol(self, node: sp.Symbol) -> sp.Expr:
        if node.name in self.theorem.gain_names:
            form = self.gain(node.name)
            if isinstance(form, Diagonal):
                raise NoForm("a matrix gain used as a scalar")
            return form
        return self.value(node.name)

    def number(self, node: sp.Number) -> sp.Expr:
        return sp.Rational(float(node)) if isinstance(node, sp.Float) else node

    def sum(self, values: Iterable[sp.Expr]) -> sp.Expr:
        return sp.Add(*values)

    def product(self, values: Iterable[sp.Expr]) -> sp.Expr:
        return sp.Mul(*values)

    def divide_by(self, value: sp.Expr, divisor: sp.Pow) -> sp.Expr:
        return self.div(value, self.scalar(sp.Pow(divisor.base, -divisor.exp, evaluate=False)))

    def power(self, base: sp.Expr, exponent: sp.Rational) -> sp.Expr:
        if exponent.is_negative:
            return self.div(sp.Integer(1), self.power(base, -exponent))
        if exponent.is_Integer:
            return base**exponent
        if exponent == sp.Rational(1, 2):
            self.domain.append((base, "nonnegative"))
            return sp.sqrt(base)
        raise NoForm(f"unsupported power {exponent}")

    def extreme(self, values: Iterable[sp.Expr], larger: bool) -> sp.Expr:
        return (sp.Max if larger else sp.Min)(*values)

    def matrix_symbol(self, node: sp.MatrixSymbol) -> Diagonal:
        form = self.gain(node.name)
        if not isinstance(form, Diagonal):
            raise NoForm("a scalar gain used as a matrix")
        return form

    def identity(self, node: sp.Identity) -> Diagonal:
        return Diagonal((sp.Integer(1),))

    def matrix_add(self, a: Diagonal, b: Diagonal) -> Diagonal:
        return a.combine(b, lambda p, q: p + q)

    def matrix_mul(self, a: Diagonal, b: Diagonal) -> Diagonal:
        return a.combine(b, lambda p, q: p * q)

    def matrix_scaled(self, m: Diagonal, coefficient: sp.Expr) -> Diagonal:
        return m.times(coefficient)

    def refusal(self, why: str) -> Exception:
        return NoForm(why)

    def unsupported(self, node: sp.Basic) -> Exception:
        if isinstance(node, sp.Function):
            return NoForm(f"no form for {node.func}")
        return NoForm(f"unsupported expression {node}")

    # -- deciding

    def codes(self, points: Mapping[str, Sequence[sp.Rational]], shape: tuple[int, int]):
        """Verdict codes on a grid (``shape`` rows y, columns x), and the points the
        enclosure left open, each decided exactly (or by ``None``: the checker's)."""
        enclosures = {a: oriented(enclose(points[a]), a) for a in self.symbols}
        with np.errstate(all="ignore"):
            margin = ia.sanitize(enclosure(self.margin, enclosures))
            codes = classify(margin, self.relation)
            for expr, kind in self.domain:
                lo, hi = ia.sanitize(enclosure(expr, enclosures))
                met = ((lo > 0) | (hi < 0)) if kind == "nonzero" else (lo >= 0)
                codes = np.where(met, codes, UNDECIDED).astype(np.int8)
        codes = np.broadcast_to(codes, shape).copy()
        return codes

    def exact_at(self, x: sp.Rational, y: sp.Rational) -> int | None:
        """The exact code at one point, or None where the checker must decide."""
        at = {AXES["x"]: x, AXES["y"]: y}
        for expr, kind in self.domain:
            value = expr.xreplace(at)
            if not value.is_Rational or (value == 0 if kind == "nonzero" else value < 0):
                return None
        value = self.margin.xreplace(at)
        if not value.is_Rational:
            return None
        met = value >= 0 if self.relation == ">=" else value > 0
        return HOLDS if met else FAILS
