"""The checker's arithmetic along one axis: its decisions, bit for bit, for all points at once.

A condition that reads an interval (a certified constant) is decided by the checker's own
arithmetic, and the map must reproduce its decision bit for bit.  Along the coordinates of
one axis (:class:`AxisLanes`) the expression trees are read by the same traversal as the
checker's (:func:`verify.theorems.atoms.interpret`, which states the order of the
operations once for both, so "same tree, same order" holds by construction), with
:class:`Value`'s own rules as the primitives: where both operands may be exact, with the
Values themselves, point by point; where one is an interval at every point
(:class:`IntervalRow`), Value's interval branch is the same outward-rounded primitive on
the same two floats, so it is applied to all the points at once.  A subtree that does not
move with the axis is the checker's value once; declared matrix functions and the declared
numeric quantities are evaluated point by point on the point's own environment (N
evaluations on an axis of N coordinates): those functions branch on their inputs' ends, so
they cannot run on all points at once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.region.codes import CODE, classify
from verify.theorems import Condition, Value
from verify.theorems import symbolic as sy
from verify.theorems.atoms import Arithmetic, Declared, interpret
from verify.theorems.values import verdict_of

if TYPE_CHECKING:
    from verify.region.decide import PointChecker

__all__ = ["AxisLanes", "IntervalRow"]


@dataclass(frozen=True)
class IntervalRow:
    """A Value that is an interval (never exact) at every point: its ends and estimates."""

    lo: np.ndarray
    hi: np.ndarray
    est: np.ndarray

    def at(self, k: int) -> Value:
        return Value(float(self.lo[k]), float(self.hi[k]), float(self.est[k]))


_Node = Value | list | IntervalRow
"""One value along the points: the same Value at all, one Value per point, or a spread."""


def _interval_everywhere(node: _Node) -> bool:
    """Never exact at any point: Value's arithmetic with it is its interval branch."""
    return isinstance(node, IntervalRow) or (isinstance(node, Value) and node.known is None)


def _ends(node: _Node, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(node, IntervalRow):
        return node.lo, node.hi, node.est
    values = node if isinstance(node, list) else [node] * count
    return (
        np.array([v.lo for v in values]),
        np.array([v.hi for v in values]),
        np.array([v.est for v in values]),
    )


class AxisLanes(Arithmetic):
    """Conditions decided by the checker's arithmetic at points along one axis."""

    def __init__(self, ev: PointChecker, points: Sequence[tuple[sp.Rational, sp.Rational]]):
        self.ev, self.theorem = ev, ev.theorem
        self.points = list(points)
        self.count = len(self.points)
        self.moving = set(ev.law.deps)
        # the names whose value moves with the axes: the axis-set gains and the quantities
        # depending on them
        self.moves = self.moving | {
            q.id
            for q in self.theorem.quantities
            if set(self.theorem.dependencies(q.id)) & self.moving
        }
        self.nodes: dict[str, _Node] = {}
        self._envs: list[Any] | None = None
        self._gains = [ev.law.gains_at(x, y) for x, y in self.points]
        self._scalars: dict[str, list[Value]] = {}

    # -- the points' own environments (for what is evaluated point by point)

    def _matrix(self, name: str, k: int) -> sp.ImmutableMatrix:
        spec = next(s for s in self.theorem.gains if s.name == name)
        value = self._gains[k][name]
        size = self.ev.instance.size(spec.size)
        if value.ndim == 0:
            return sp.ImmutableMatrix(value[()] * sp.eye(size))
        if value.ndim == 1:
            return sp.ImmutableMatrix(sp.diag(*value))
        return sp.ImmutableMatrix(value.tolist())

    def envs(self) -> list[Any]:
        if self._envs is None:
            self._envs = []
            for k in range(self.count):
                env = self.ev.base.copy()
                for spec in self.theorem.gains:
                    if spec.name not in self.moving:
                        continue
                    if spec.size == "scalar":
                        env[spec.name] = Value.of_exact(self._gains[k][spec.name][()])
                    else:
                        env.matrices[spec.name] = self._matrix(spec.name, k)
                for name, node in self.nodes.items():
                    env[name] = self._value_at(node, k)
                self._envs.append(env)
        return self._envs

    def _value_at(self, node: _Node, k: int) -> Value:
        if isinstance(node, Value):
            return node
        return node[k] if isinstance(node, list) else node.at(k)

    def _store(self, name: str, node: _Node) -> None:
        self.nodes[name] = node
        if self._envs is not None:
            for k, env in enumerate(self._envs):
                env[name] = self._value_at(node, k)

    # -- arithmetic

    def _moves(self, expr: sp.Basic) -> bool:
        return any(n in self.moving or n in self.nodes for n in sy.names(expr))

    def _each(self, a: _Node, b: _Node, op: Callable[[Value, Value], Value]) -> _Node:
        if isinstance(a, Value) and isinstance(b, Value):
            return op(a, b)
        left = a if isinstance(a, list) else [a] * self.count
        right = b if isinstance(b, list) else [b] * self.count
        return [op(p, q) for p, q in zip(left, right, strict=True)]

    def _binary(self, a: _Node, b: _Node, kind: str) -> _Node:
        ops = {
            "add": (lambda p, q: p + q, ia.add, np.add),
            "sub": (lambda p, q: p - q, ia.sub, np.subtract),
            "mul": (lambda p, q: p * q, ia.mul, np.multiply),
        }
        if kind == "div":
            return self._divide(a, b)
        value_op, interval_op, est_op = ops[kind]
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, value_op)
        # one operand is an interval at every point: Value's interval branch
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(interval_op((alo, ahi), (blo, bhi)))
            est = est_op(aest, best)
        return IntervalRow(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _divide(self, a: _Node, b: _Node) -> _Node:
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, lambda p, q: p / q)
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        values = b if isinstance(b, list) else [b] * self.count
        zero = np.array(
            [isinstance(v, Value) and v.known is not None and v.known == 0 for v in values]
        )
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.div((alo, ahi), (blo, bhi)))
            est = np.where(
                best != 0, aest / np.where(best != 0, best, 1.0), np.copysign(np.inf, aest)
            )
        lo, hi = np.where(zero, -np.inf, lo), np.where(zero, np.inf, hi)
        return IntervalRow(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _power(self, a: _Node, k: int) -> _Node:
        if not isinstance(a, IntervalRow):
            return self._each(a, Value.exact(0), lambda p, _: p**k)
        if k == 0:
            return Value.exact(1)
        if k < 0:
            return self._divide(Value.exact(1), self._power(a, -k))
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.pow_int((a.lo, a.hi), k))
            est = np.power(a.est, k)
        return IntervalRow(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _sqrt(self, a: _Node) -> _Node:
        if not isinstance(a, IntervalRow):
            return self._each(a, Value.exact(0), lambda p, _: p.sqrt())
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.sqrt((np.maximum(a.lo, 0.0), a.hi)))
            est = np.sqrt(np.maximum(a.est, 0))
        return IntervalRow(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _pick(self, a: _Node, b: _Node, larger: bool) -> _Node:
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, lambda p, q: p.maximum(q) if larger else p.minimum(q))
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        pick = np.maximum if larger else np.minimum
        est = np.where(np.isnan(aest) | np.isnan(best), np.nan, pick(aest, best))
        return IntervalRow(pick(alo, blo), pick(ahi, bhi), est)

    def _negate(self, a: _Node) -> _Node:
        if not isinstance(a, IntervalRow):
            return self._each(a, Value.exact(0), lambda p, _: -p)
        return IntervalRow(-a.hi + 0.0, -a.lo + 0.0, -a.est + 0.0)

    # -- the interpretation (verify.theorems.atoms)

    def evaluate(self, expr: sp.Basic) -> _Node:
        """:func:`verify.theorems.symbolic.evaluate` along the points."""
        return interpret(expr, self)

    def whole(self, node: sp.Basic) -> _Node | None:
        return None if self._moves(node) else sy.evaluate(node, self.ev.base)

    def symbol(self, node: sp.Symbol) -> _Node:
        if node.name in self.nodes:
            return self.nodes[node.name]
        if node.name not in self._scalars:
            # a scalar gain set by the axis, read as the checker reads it
            self._scalars[node.name] = [Value.of_exact(g[node.name][()]) for g in self._gains]
        return self._scalars[node.name]

    def one(self) -> Value:
        return Value.exact(1)

    def add(self, a: _Node, b: _Node) -> _Node:
        return self._binary(a, b, "add")

    def mul(self, a: _Node, b: _Node) -> _Node:
        return self._binary(a, b, "mul")

    def div(self, a: _Node, b: _Node) -> _Node:
        return self._divide(a, b)

    def negate(self, a: _Node) -> _Node:
        return self._negate(a)

    def power(self, base: _Node, exponent: sp.Rational) -> _Node:
        return self._exponent(base, exponent)

    def maximum(self, a: _Node, b: _Node) -> _Node:
        return self._pick(a, b, larger=True)

    def minimum(self, a: _Node, b: _Node) -> _Node:
        return self._pick(a, b, larger=False)

    def declared(self, node: Declared) -> _Node:
        # a declared matrix function: the checker's, at each point
        return [sy.evaluate(node, env) for env in self.envs()]

    def absolute(self, node: sp.Abs) -> _Node:
        return [sy.evaluate(node, env) for env in self.envs()]

    def unsupported(self, node: sp.Basic) -> Exception:
        return ValueError(f"unsupported expression {node}")

    def _exponent(self, base: _Node, exponent: sp.Rational) -> _Node:
        if exponent.is_Integer:
            return self._power(base, int(exponent))
        if exponent == sp.Rational(1, 2):
            return self._sqrt(base)
        if exponent == sp.Rational(-1, 2):
            return self._divide(Value.exact(1), self._sqrt(base))
        raise ValueError(f"unsupported power {exponent}")

    def guarded(self, expr: sp.Basic) -> _Node:
        """:func:`verify.theorems.symbolic.guarded` evaluation: where the arithmetic along
        the points raises, the expression is evaluated point by point, each guarded."""
        try:
            return self.evaluate(expr)
        except (ValueError, ZeroDivisionError, ArithmeticError, TypeError):
            return [sy.guarded(lambda env=env: sy.evaluate(expr, env)) for env in self.envs()]

    # -- quantities and conditions

    def derive(self, needs: set[str]) -> None:
        """The quantities the names depend on that move with the axis, in their order."""
        for quantity in self.theorem.order:
            if quantity.id not in needs or quantity.id in self.nodes:
                continue
            if quantity.id in self.ev.static:
                continue
            if quantity.expr is not None:
                node = self.guarded(quantity.expr)
            else:
                node = [quantity.evaluate(env) for env in self.envs()]
            self._store(quantity.id, node)

    def codes(self, c: Condition) -> np.ndarray:
        """The checker's verdict codes of a condition at the points."""
        self.derive(set(self.theorem.needs(c.id)))
        lhs, rhs = self.guarded(c.lhs), self.guarded(c.rhs)
        if not isinstance(lhs, IntervalRow) and not isinstance(rhs, IntervalRow):
            left = lhs if isinstance(lhs, list) else [lhs] * self.count
            right = rhs if isinstance(rhs, list) else [rhs] * self.count
            return np.array(
                [CODE[verdict_of(p, q, c.relation)[0]] for p, q in zip(left, right, strict=True)],
                dtype=np.int8,
            )
        margin = self._binary(lhs, rhs, "sub")
        return classify((margin.lo, margin.hi), c.relation)
