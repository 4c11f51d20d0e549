r"""A theorem's sympy expressions as cvxpy expressions: the tuning programs' only source.

The tune stage states no condition of its own; it translates the
conditions the theorem declares (:mod:`verify.theorems.symbolic`) node by
node, and cvxpy's own DCP analysis then says whether the result is a convex
program (:mod:`verify.tune.programs` refuses a theorem where it is not).
Each node's cvxpy meaning is written in its definition
(:mod:`verify.theorems.atoms`, the ``convex`` reading) and read by the one
traversal; this module holds the representation those meanings compose
(:class:`Bounds`, :class:`Matrix`) and its primitives (:class:`Translator`).
A node without a ``convex`` meaning (``integer_ratio``, a function declared
without one) is "not supported".

What each name becomes
----------------------
* a gain the tuner chooses: a cvxpy variable in the form the case writes it
  (:class:`Matrix`: ``s I`` for a scalar, ``diag(v)`` for a list, a
  symmetric ``X`` for rows), so that the eigenvalue functions of a scalar or
  diagonal gain are linear (``lambda_min(diag(v)) = min(v)``) and only a
  full gain needs an LMI;
* the scalar searched outside the program (DO-ILC's sigma): a
  :class:`cvxpy.Parameter`; a subtree that reads nothing else (``sigma^2``)
  becomes a parameter of its own, set from the searched value, so that the
  program stays DPP (compiled once, re-solved per value);
* everything else (constants, trajectory bounds, the gains the program
  keeps, quantities that depend on no gain the tuner moves): the maximal
  subtree that reads only such names is evaluated once by the checker's own
  interval evaluation (:func:`verify.theorems.symbolic.evaluate`, outward
  rounded) on the certified values.

Outward ends
------------
Every node translates to a pair :class:`Bounds` ``(lo, hi)`` of cvxpy
expressions with ``lo(g) <= node(g, c) <= hi(g)`` for every value ``c`` of
the constants in their certified intervals: sums add ends, a negation swaps
them, a constant interval ``[a, b]`` times a node takes the extreme corners
(``min(a lo, b lo)`` for ``a >= 0``, which is the exact minimum over ``c``
and stays concave for a concave ``lo``), ``max``/``min`` are monotone.  A
constraint ``lo(lhs - rhs) >= margin`` therefore implies the condition for
every constant in its interval: the constants sit at their unfavourable
ends, whichever side or sign they enter with.  A constant that occurs twice
is taken at its worst end at each occurrence independently, which is
conservative, never optimistic.  An end that is infinite or NaN makes the
condition impossible to certify, never holds.

A tuned gain is always re-verified by the checker
(:class:`verify.theorems.TheoremInstance`): the translation only has to be
conservative, and it is.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal

import cvxpy as cp
import numpy as np
import sympy as sp

from verify.theorems import symbolic as sy
from verify.theorems.atoms import interpret

__all__ = ["Bounds", "Matrix", "NotFinite", "Translator", "Unsupported", "terms"]

Kind = Literal["scalar", "diagonal", "full"]


class Unsupported(Exception):
    """An expression the translator cannot state in cvxpy; the message says which and why."""


class NotFinite(Exception):
    """A gain-free part of a condition whose certified interval is not finite."""


@dataclass(frozen=True)
class Bounds:
    """Lower and upper cvxpy expressions of a scalar node (the same object when exact)."""

    lo: cp.Expression
    hi: cp.Expression

    @property
    def point(self) -> bool:
        """Whether the node carries no uncertainty (a gain expression, a parameter)."""
        return self.lo is self.hi

    @property
    def numeric(self) -> bool:
        """Whether the node reads neither variables nor parameters."""
        return all(not e.variables() and not e.parameters() for e in (self.lo, self.hi))

    def __neg__(self) -> Bounds:
        if self.point:
            return _point(-self.lo)
        return Bounds(-self.hi, -self.lo)

    def __add__(self, other: Bounds) -> Bounds:
        if self.point and other.point:
            return _point(self.lo + other.lo)
        return Bounds(self.lo + other.lo, self.hi + other.hi)


def _point(e: cp.Expression | float) -> Bounds:
    e = e if isinstance(e, cp.Expression) else cp.Constant(e)
    return Bounds(e, e)


@dataclass(frozen=True)
class Matrix:
    """An exact matrix expression: ``expr I`` (scalar), ``diag(expr)`` or ``expr`` (full).

    ``size`` is None for a multiple of the identity whose size comes from the
    terms it is added to.
    """

    kind: Kind
    expr: cp.Expression
    size: int | None

    def full(self, size: int) -> cp.Expression:
        """The matrix as an n x n cvxpy expression."""
        if self.kind == "scalar":
            return self.expr * np.eye(size)
        return cp.diag(self.expr) if self.kind == "diagonal" else self.expr

    def lmin(self) -> cp.Expression:
        """Smallest eigenvalue (linear for the scalar and diagonal forms)."""
        if self.kind == "scalar":
            return self.expr
        return cp.min(self.expr) if self.kind == "diagonal" else cp.lambda_min(self.expr)

    def lmax(self) -> cp.Expression:
        """Largest eigenvalue."""
        if self.kind == "scalar":
            return self.expr
        return cp.max(self.expr) if self.kind == "diagonal" else cp.lambda_max(self.expr)

    def trace(self, size: int) -> cp.Expression:
        """Trace of the n x n matrix."""
        if self.kind == "scalar":
            return size * self.expr
        return cp.sum(self.expr) if self.kind == "diagonal" else cp.trace(self.expr)

    def scaled(self, c: cp.Expression) -> Matrix:
        """``c`` times the matrix (c a scalar expression)."""
        return Matrix(self.kind, c * self.expr, self.size)

    def __add__(self, other: Matrix) -> Matrix:
        size = self.size if self.size is not None else other.size
        if self.kind == other.kind:
            return Matrix(self.kind, self.expr + other.expr, size)
        kinds = {self.kind, other.kind}
        if kinds == {"scalar", "diagonal"}:
            # a multiple of I added to a diagonal: broadcast onto the diagonal
            return Matrix("diagonal", self.expr + other.expr, size)
        if size is None:
            raise Unsupported("a matrix sum whose size is unknown")
        return Matrix("full", self.full(size) + other.full(size), size)


def terms(expr: sp.Expr, sign: int = 1) -> Iterator[tuple[int, sp.Expr]]:
    """The terms of a sum with their signs, nested sums and negations flattened."""
    if isinstance(expr, sp.Add):
        for a in expr.args:
            yield from terms(a, sign)
    elif isinstance(expr, sp.Mul) and len(expr.args) == 2 and sp.S.NegativeOne in expr.args:
        (other,) = (a for a in expr.args if a != sp.S.NegativeOne)
        yield from terms(other, -sign)
    else:
        yield sign, expr


@dataclass
class Translator:
    """Translates expressions over one theorem's names (module docstring).

    Attributes
    ----------
    env : mapping
        The checker's values (names -> Value, ``env.m(name)`` -> exact matrix)
        the gain-free subtrees are evaluated on.
    gains : dict of str to Matrix or cvxpy expression
        The decision gains: a :class:`Matrix` for a matrix gain, the variable
        for a scalar gain.
    searched : dict of str to cvxpy.Parameter
        The scalar gains searched outside the program.
    derived : list of (cvxpy.Parameter, callable)
        Parameters made for subtrees of the searched scalar alone, with the
        function giving each its value from the searched one.
    """

    env: Mapping
    gains: dict[str, Matrix | cp.Expression]
    searched: dict[str, cp.Parameter]
    derived: list[tuple[cp.Parameter, Callable[[float], float]]] = field(default_factory=list)

    @property
    def moving(self) -> set[str]:
        """The names the program varies."""
        return set(self.gains) | set(self.searched)

    def moves(self, expr: sp.Basic) -> set[str]:
        """The names of ``expr`` the program varies."""
        return set(sy.names(expr)) & self.moving

    # -- scalars --------------------------------------------------------------------------

    def constant(self, expr: sp.Expr) -> Bounds:
        """A gain-free subtree, by the checker's outward interval evaluation."""
        value = self._value(expr)
        lo, hi = float(value.lo), float(value.hi)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise NotFinite(f"{expr} has the certified interval [{lo:g}, {hi:g}]")
        return _point(lo) if lo == hi else Bounds(cp.Constant(lo), cp.Constant(hi))

    def _value(self, expr: sp.Expr):
        try:
            return sy.guarded(lambda: sy.evaluate(expr, self.env))
        except KeyError as exc:
            raise Unsupported(f"{exc.args[0]} is not among the certified values") from None

    def _exact(self, expr: sp.Expr) -> Bounds:
        """A gain-free factor of a matrix: its nearest float when it is exact (DO-ILC's mu;
        the rounding, 2^-53 relative, lies far inside the margin, and the checker decides
        the tuned gains exactly), else its interval (which no matrix term can take)."""
        value = self._value(expr)
        if value.known is not None:
            return _point(float(value.known))
        return self.constant(expr)

    # -- the interpretation (verify.theorems.atoms: each node's ``convex`` meaning) ----------

    reading = "convex"

    def scalar(self, expr: sp.Expr) -> Bounds:
        """Outward ends of a scalar expression."""
        return interpret(expr, self)

    def whole(self, expr: sp.Expr) -> Bounds | None:
        """A gain-free subtree by its certified interval, one of the searched scalar alone by
        a parameter of its own; else None (the node's own meaning)."""
        if expr.is_Matrix:
            return None
        if not self.moves(expr):
            return self.constant(expr)
        if set(sy.names(expr)) <= set(self.searched):
            return self._derived(expr)
        return None

    def gain(self, name: str) -> Bounds:
        """A scalar decision gain."""
        gain = self.gains[name]
        if isinstance(gain, Matrix):
            raise Unsupported(f"matrix gain {name} used as a scalar")
        return _point(gain)

    def point(self, e: cp.Expression | float) -> Bounds:
        """An exact node."""
        return _point(e)

    def times(self, a: Bounds, b: Bounds) -> Bounds:
        """Outward ends of a product of two nodes."""
        return _times(a, b)

    def power(self, x: cp.Expression, k: sp.Number) -> Bounds:
        """``x**k`` of an exact gain expression."""
        if k == sp.Rational(1, 2):
            return _point(cp.sqrt(x))
        if k == -1:
            # 1/x on x > 0, the only domain on which a condition could read it as convex
            return _point(cp.inv_pos(x))
        return _point(cp.power(x, float(k)))

    def extreme(self, parts: list[Bounds], larger: bool) -> Bounds:
        """``max``/``min`` of nodes: monotone, so of their ends."""
        pick = cp.maximum if larger else cp.minimum
        if all(p.point for p in parts):
            return _point(pick(*(p.lo for p in parts)))
        return Bounds(pick(*(p.lo for p in parts)), pick(*(p.hi for p in parts)))

    def unsupported(self, expr: sp.Basic, why: str | None = None) -> Unsupported:
        """The refusal of a node without a cvxpy meaning."""
        return Unsupported(why or f"no cvxpy form for {type(expr).__name__} ({expr})")

    def _derived(self, expr: sp.Expr) -> Bounds:
        """A subtree of the searched scalar alone: a parameter of its own (DPP)."""
        if isinstance(expr, sp.Symbol):
            return _point(self.searched[expr.name])
        (name,) = set(sy.names(expr))
        positive = sp.Dummy(positive=True)
        probe = expr.xreplace({sy.scalar(name): positive})
        sign = {"nonneg": bool(probe.is_nonnegative), "nonpos": bool(probe.is_nonpositive)}
        sign = {k: v for k, v in sign.items() if v}
        param = cp.Parameter(name=f"{name}_{len(self.derived)}", **sign)
        function = sp.lambdify(sy.scalar(name), expr, "math")
        self.derived.append((param, lambda s, f=function: float(f(s))))
        return _point(param)

    # -- matrices -------------------------------------------------------------------------

    def matrix(self, expr: sp.Basic) -> Matrix:
        """An exact matrix expression of the gains."""
        return interpret(expr, self)

    def matrix_symbol(self, expr: sp.MatrixSymbol) -> Matrix:
        """A matrix gain: the program's, or one it keeps, by its floats."""
        if expr.name in self.gains:
            gain = self.gains[expr.name]
            if not isinstance(gain, Matrix):
                raise Unsupported(f"scalar gain {expr.name} used as a matrix")
            return gain
        # a gain the program keeps, inside a matrix with moving ones: its floats
        value = np.array(self.env.m(expr.name).tolist(), dtype=float)
        return Matrix("full", cp.Constant(value), value.shape[0])

    def identity(self, node: sp.Identity) -> Matrix:
        """The identity, sized by the terms it is added to."""
        return Matrix("scalar", cp.Constant(1.0), None)

    def exact_factor(self, factor: sp.Expr) -> Bounds:
        """A matrix's scalar factor: the program's expression where it moves, else exact."""
        return self.scalar(factor) if self.moves(factor) else self._exact(factor)


def _times(a: Bounds, b: Bounds) -> Bounds:
    """Outward ends of a product of two nodes."""
    if b.numeric and not a.numeric:
        a, b = b, a
    if a.numeric:
        return _scale(float(a.lo.value), float(a.hi.value), b)
    for c, x in ((a, b), (b, a)):
        if c.point and c.lo.is_constant():
            if c.lo.is_nonneg():
                return Bounds(c.lo * x.lo, c.lo * x.hi) if not x.point else _point(c.lo * x.lo)
            if c.lo.is_nonpos():
                return Bounds(c.lo * x.hi, c.lo * x.lo) if not x.point else _point(c.lo * x.lo)
            raise Unsupported("a parameter of unknown sign times a gain expression")
    if a.point and b.point:
        # a product of two gain expressions: cvxpy's DCP analysis refuses it
        return _point(cp.multiply(a.lo, b.lo))
    raise Unsupported("a product of two uncertain gain expressions")


def _scale(clo: float, chi: float, x: Bounds) -> Bounds:
    """Outward ends of ``c x`` for c in [clo, chi]: the extreme corners."""
    if clo == chi:
        if x.point:
            return _point(clo * x.lo)
        return Bounds(clo * x.lo, clo * x.hi) if clo >= 0 else Bounds(clo * x.hi, clo * x.lo)
    corners_lo = [clo * x.lo, chi * x.lo] if clo >= 0 else [clo * x.hi, chi * x.hi]
    corners_hi = [clo * x.hi, chi * x.hi] if clo >= 0 else [clo * x.lo, chi * x.lo]
    if clo < 0 < chi:
        # a factor of either sign: every corner (cvxpy decides whether that is DCP)
        corners_lo = corners_hi = [c * e for c in (clo, chi) for e in (x.lo, x.hi)]
    return Bounds(cp.minimum(*corners_lo), cp.maximum(*corners_hi))
