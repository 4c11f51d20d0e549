r"""The meaning of every operator and declared function, each written once, and one traversal.

A theorem's conditions are sympy trees over named symbols
(:mod:`verify.theorems.symbolic`).  Five readers give them a meaning: the
checker's exact-or-interval :class:`~verify.theorems.values.Value`
evaluation, the region maps' lanes (that evaluation vectorised along an
axis), their exact forms over the two axes, the outward enclosures of those
forms, and tune's cvxpy statement.  In the manner of CVXPY's atoms, the
meaning is written per *node kind* and not per reader: each operator
(symbol, number, ``+``, ``*``, ``**``, ``Max``, ``Min``, ``Abs``, and the
matrix symbol, identity, sum and product) and each
declared function (:class:`Declared`: ``lambda_min``, ``definiteness``, ...)
is one *definition* holding all its interpretations, and each reader is an
*interpretation*: a small algebra of primitives that knows nothing of the
node kinds.

Design
------
:func:`interpret` is the one traversal.  It first offers the whole subtree
to the interpretation (:meth:`Arithmetic.whole`: the lanes evaluate a
subtree that does not move with the axes once, tune states a gain-free
subtree by its certified interval), then asks the node's definition
(:func:`definition`, found by the node's sympy class) for the meaning under
the interpretation's *reading*:

``arithmetic`` (the Value evaluation, the lanes, the exact forms, the enclosures)
    The definition states the order of the operations, once, in terms of
    the primitives of :class:`Arithmetic` (``add``, ``mul``, ``div``,
    ``negate``, ``power``, ``maximum`` ...); the interpretation states each
    primitive's rounding.  So the lanes follow the checker's evaluation
    "same tree, same order" by construction, and a change of order is made
    in one place.  The order: a sum adds its terms left to right; a product
    multiplies its numerator's factors left to right (none: 1), then divides
    by each divisor (a factor with a negative exponent) in turn, and an odd
    number of ``-1`` factors is an exact negation at the end where the
    interpretation says so (:attr:`Arithmetic.exact_negation`: the Value
    evaluation and the lanes; the exact forms and enclosures keep ``-1`` as
    a factor, as sympy writes it); ``Max``/``Min`` fold left to right.  An
    interpretation may combine a node's children in one n-ary step instead
    of a fold (:meth:`Arithmetic.sum`, :meth:`Arithmetic.product`,
    :meth:`Arithmetic.extreme`): the exact forms do, so that sympy builds
    the same canonical trees it always built.
``convex`` (tune)
    The definition states the node in cvxpy through the translator's
    primitives (:class:`verify.tune.translate.Translator`): a sum's gain-free
    terms grouped as one certified interval, a product's gain-free factors
    likewise, the eigenvalue functions as the representation's ``lmin`` /
    ``lmax``.  A definition without it is "not supported" (the translator's
    :meth:`~verify.tune.translate.Translator.unsupported`).

A declared function's arithmetic meaning depends on how the interpretation
represents a matrix, which the interpretation names
(:attr:`Arithmetic.functions`): ``exact`` (exact sympy matrices: the Value
evaluation), ``diagonal`` (a diagonal matrix by its entries, as sympy
expressions over the axes: the exact forms); the lanes evaluate every
declared function point by point with ``exact``.  A function that lacks a
representation's method has no meaning there (the interpretation's
:meth:`Arithmetic.unsupported`: no exact form, not supported by tune).  Its
LaTeX is its ``_latex``; the line "with the numbers" writes its value
(:func:`verify.theorems.symbolic.numbers`).

A matrix expression (a declared function's argument) is read by the same
traversal into the interpretation's representation of matrices: exact sympy
matrices, diagonal forms, cvxpy :class:`~verify.tune.translate.Matrix`.  A
matrix sum adds its terms in order; a product multiplies its scalar factors
into one coefficient (read as the interpretation reads a function's scalar
argument, :meth:`Arithmetic.scalar_argument`) and its matrices into one
product, in order; the identity has no size of its own, the
representation gives it that of the terms it meets.

Adding a declared function is one subclass of :class:`Declared` with the
methods it has a meaning for (at least ``exact``); every reader then takes
it without a change.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Iterable, Sequence
from typing import Any

import sympy as sp

from verify.theorems.values import Value, eigen_value
from verify.theorems.values import definiteness as _definiteness

__all__ = [
    "Arithmetic",
    "Declared",
    "definiteness",
    "definition",
    "integer_ratio",
    "interpret",
    "lambda_max",
    "lambda_min",
    "multiple_gap",
    "proportional_gap",
    "quotient",
]


# -- the traversal ----------------------------------------------------------------------


def interpret(node: sp.Basic, it: Any) -> Any:
    """The meaning of ``node`` under the interpretation ``it`` (module docstring)."""
    found = it.whole(node)
    if found is not None:
        return found
    meaning = getattr(definition(node), it.reading, None)
    if meaning is None:
        raise it.unsupported(node)
    return meaning(node, it)


_DEFINITIONS: dict[type, Any] = {}


@functools.cache
def _definition_of(kind: type) -> Any:
    return next((_DEFINITIONS[k] for k in kind.__mro__ if k in _DEFINITIONS), None)


def definition(node: sp.Basic) -> Any:
    """The definition of a node's kind (by its sympy class), or None where there is none."""
    return _definition_of(type(node))


def quotient(factors: Sequence[sp.Basic]) -> tuple[list[sp.Basic], list[sp.Basic]]:
    """A product's factors split into the numerator's and the divisors (negative powers)."""
    den = [a for a in factors if a.is_Pow and a.exp.is_negative]
    return [a for a in factors if a not in den], den


class Arithmetic:
    """An arithmetic interpretation: the primitives the definitions compose.

    A subclass states ``symbol``, ``number``, ``add``, ``mul``, ``div``,
    ``negate``, ``power``, ``maximum``, ``minimum`` and ``unsupported`` for
    its representation of scalars, and ``matrix_symbol``, ``identity``,
    ``matrix_add``, ``matrix_mul``, ``matrix_scaled`` for that of matrices
    where it reads matrices; the n-ary steps default to folds of the binary
    ones.  ``None`` is not a meaning (:meth:`whole` returns it
    for "not handled").
    """

    reading = "arithmetic"
    functions = "exact"
    exact_negation = True

    def whole(self, node: sp.Basic) -> Any:
        """The meaning of a whole subtree where the interpretation has one, else None."""
        return None

    def one(self) -> Any:
        raise NotImplementedError

    def sum(self, values: Iterable[Any]) -> Any:
        values = iter(values)
        total = next(values)
        for v in values:
            total = self.add(total, v)
        return total

    def product(self, values: Iterable[Any]) -> Any:
        values = iter(values)
        total = next(values, None)
        if total is None:
            return self.one()
        for v in values:
            total = self.mul(total, v)
        return total

    def divide_by(self, value: Any, divisor: sp.Pow) -> Any:
        """``value`` divided by a divisor ``b**-k``: by ``b`` k times for an integer k (``x /
        b**2`` does not underflow for a tiny ``b`` as ``b * b`` would), else by ``b**k``."""
        base, k = interpret(divisor.base, self), -divisor.exp
        if k.is_Integer:
            for _ in range(int(k)):
                value = self.div(value, base)
            return value
        return self.div(value, self.power(base, k))

    def extreme(self, values: Iterable[Any], larger: bool) -> Any:
        pick = self.maximum if larger else self.minimum
        values = iter(values)
        best = next(values)
        for v in values:
            best = pick(best, v)
        return best

    def absolute(self, node: sp.Abs) -> Any:
        raise self.unsupported(node)

    def scalar_argument(self, node: sp.Basic) -> Any:
        """A scalar argument of a declared function."""
        return interpret(node, self)

    def matrix(self, node: sp.Basic) -> Any:
        """A matrix argument of a declared function, in this representation."""
        return interpret(node, self)

    def matrix_symbol(self, node: sp.MatrixSymbol) -> Any:
        raise self.unsupported(node)

    def identity(self, node: sp.Identity) -> Any:
        raise self.unsupported(node)

    def declared(self, node: Declared) -> Any:
        """A declared function: its arguments in this representation, then its method."""
        method = getattr(type(node), self.functions, None)
        if method is None:
            raise self.unsupported(node)
        args = [self.matrix(a) if a.is_Matrix else self.scalar_argument(a) for a in node.args]
        return method(self, *args)

    def unsupported(self, node: sp.Basic) -> Exception:
        raise NotImplementedError


# -- the operators ----------------------------------------------------------------------


class _Symbol:
    @staticmethod
    def arithmetic(node: sp.Symbol, it: Arithmetic) -> Any:
        return it.symbol(node)

    @staticmethod
    def convex(node: sp.Symbol, tr: Any) -> Any:
        return tr.gain(node.name)


def _added(parts: Sequence[Any]) -> Any:
    """cvxpy terms added left to right from the first (``sum`` would start from 0)."""
    return functools.reduce(operator.add, parts)


class _Leaf:
    """A node an interpretation reads whole, by the one primitive named ``primitive``.

    With ``convex``, tune's translator reads it by its primitive of the same name;
    without, tune does not support the node.
    """

    def __init__(self, primitive: str, *, convex: bool = False) -> None:
        self.primitive = primitive
        if convex:
            self.convex = self.arithmetic

    def arithmetic(self, node: sp.Basic, it: Arithmetic) -> Any:
        return getattr(it, self.primitive)(node)


class _Add:
    @staticmethod
    def arithmetic(node: sp.Add, it: Arithmetic) -> Any:
        return it.sum(interpret(a, it) for a in node.args)

    @staticmethod
    def convex(node: sp.Add, tr: Any) -> Any:
        # the moving terms in order, then the gain-free ones as one certified interval
        fixed = [a for a in node.args if not tr.moves(a)]
        parts = [interpret(a, tr) for a in node.args if tr.moves(a)]
        if fixed:
            parts.append(tr.constant(sp.Add(*fixed, evaluate=False)))
        return _added(parts)


class _Mul:
    @staticmethod
    def arithmetic(node: sp.Mul, it: Arithmetic) -> Any:
        factors = list(node.args)
        negate = False
        if it.exact_negation:
            # -x is an exact negation, not a product with an interval's rounding
            negate = sum(1 for a in factors if a == sp.S.NegativeOne) % 2 == 1
            factors = [a for a in factors if a != sp.S.NegativeOne]
        num, den = quotient(factors)
        value = it.product(interpret(a, it) for a in num)
        for d in den:
            value = it.divide_by(value, d)
        return it.negate(value) if negate else value

    @staticmethod
    def convex(node: sp.Mul, tr: Any) -> Any:
        # the gain-free factors first, as one certified interval, then the moving ones
        fixed = [a for a in node.args if not tr.moves(a)]
        parts = [interpret(a, tr) for a in node.args if tr.moves(a)]
        if fixed:
            parts.insert(0, tr.constant(sp.Mul(*fixed, evaluate=False)))
        total = parts[0]
        for p in parts[1:]:
            total = tr.times(total, p)
        return total


class _Pow:
    @staticmethod
    def arithmetic(node: sp.Pow, it: Arithmetic) -> Any:
        return it.power(interpret(node.base, it), node.exp)

    @staticmethod
    def convex(node: sp.Pow, tr: Any) -> Any:
        base, k = node.args
        if tr.moves(k) or not k.is_Number:
            raise tr.unsupported(node, f"a power with a non-numeric exponent ({node})")
        b = interpret(base, tr)
        if not b.point:
            raise tr.unsupported(node, f"a power of an uncertain gain expression ({node})")
        return tr.power(b.lo, k)


class _Extreme:
    def __init__(self, larger: bool) -> None:
        self.larger = larger

    def arithmetic(self, node: sp.Basic, it: Arithmetic) -> Any:
        return it.extreme((interpret(a, it) for a in node.args), self.larger)

    def convex(self, node: sp.Basic, tr: Any) -> Any:
        return tr.extreme([interpret(a, tr) for a in node.args], self.larger)


class _MatAdd:
    @staticmethod
    def arithmetic(node: sp.MatAdd, it: Arithmetic) -> Any:
        total = interpret(node.args[0], it)
        for a in node.args[1:]:
            total = it.matrix_add(total, interpret(a, it))
        return total

    @staticmethod
    def convex(node: sp.MatAdd, tr: Any) -> Any:
        return _added([interpret(a, tr) for a in node.args])


class _MatMul:
    @staticmethod
    def arithmetic(node: sp.MatMul, it: Arithmetic) -> Any:
        # the scalar factors multiply one coefficient, the matrices one product, in order
        coefficient, product = sp.Integer(1), None
        for a in node.args:
            if not a.is_Matrix:
                coefficient = coefficient * it.scalar_argument(a)
                continue
            m = interpret(a, it)
            product = m if product is None else it.matrix_mul(product, m)
        if product is None:
            raise it.unsupported(node)
        return it.matrix_scaled(product, coefficient)

    @staticmethod
    def convex(node: sp.MatMul, tr: Any) -> Any:
        # one matrix times a scalar factor the program states exactly
        scalars = [a for a in node.args if not a.is_Matrix]
        matrices = [a for a in node.args if a.is_Matrix]
        if len(matrices) != 1:
            raise tr.unsupported(node, f"a product of matrices ({node})")
        result = interpret(matrices[0], tr)
        if scalars:
            c = tr.exact_factor(sp.Mul(*scalars, evaluate=False))
            if not c.point:
                raise tr.unsupported(node, f"an uncertain factor of a matrix ({node})")
            result = result.scaled(c.lo)
        return result


_DEFINITIONS.update(
    {
        sp.MatrixSymbol: _Leaf("matrix_symbol", convex=True),
        # its size comes from the terms it meets (the representation's identity has none)
        sp.Identity: _Leaf("identity", convex=True),
        sp.MatAdd: _MatAdd,
        sp.MatMul: _MatMul,
        sp.Symbol: _Symbol,
        sp.Number: _Leaf("number"),
        sp.Add: _Add,
        sp.Mul: _Mul,
        sp.Pow: _Pow,
        sp.Max: _Extreme(larger=True),
        sp.Min: _Extreme(larger=False),
        sp.Abs: _Leaf("absolute"),
    }
)


# -- the declared functions -------------------------------------------------------------


class Declared(sp.Function):
    """A function of the catalogue: its own definition (module docstring), never sympy's.

    A subclass defines what it means where it has a meaning: ``exact(it,
    *args)`` on exact sympy matrices and exact scalars (a Value), ``diagonal(it,
    *args)`` on diagonal matrices by their entries (a sympy expression; ``it.div``
    records a division in the form's domain), ``convex(node, tr)`` in cvxpy, and
    ``_latex``.  Defining the subclass registers it.  A ``diagonal`` method refuses a
    form it cannot write with ``raise it.refusal(why)``.
    """

    is_real = True
    tex = ""
    smallest_eigenvalue = False
    """Whether the function is the smallest eigenvalue of its matrix (tune's margin on such
    a condition is absolute, not relative to its bound)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _DEFINITIONS[cls] = cls
        _definition_of.cache_clear()

    @staticmethod
    def arithmetic(node: Declared, it: Arithmetic) -> Any:
        return it.declared(node)

    def _latex(self, printer: Any) -> str:
        args = ", ".join(printer._print(a) for a in self.args)
        return rf"{self.tex}({args})"


class _Eigenvalue(Declared):
    """An extreme eigenvalue of a symmetric matrix (``larger``: the largest)."""

    larger = False

    @classmethod
    def exact(cls, it: Any, a: sp.MatrixBase) -> Value:
        return eigen_value(a, "max" if cls.larger else "min")

    @classmethod
    def diagonal(cls, it: Any, a: Any) -> sp.Expr:
        # a diagonal matrix is symmetric: its eigenvalues are its entries
        return (sp.Max if cls.larger else sp.Min)(*a.entries)

    @classmethod
    def convex(cls, node: Declared, tr: Any) -> Any:
        m = tr.matrix(node.args[0])
        return tr.point(m.lmax() if cls.larger else m.lmin())


class lambda_min(_Eigenvalue):
    r"""Smallest eigenvalue of a symmetric matrix, exactly (``\lambda_{\min}``)."""

    tex = r"\lambda_{\min}"
    smallest_eigenvalue = True


class lambda_max(_Eigenvalue):
    r"""Largest eigenvalue of a symmetric matrix, exactly (``\lambda_{\max}``)."""

    tex = r"\lambda_{\max}"
    larger = True


class definiteness(_Eigenvalue):
    r"""lambda_min(A) for a symmetric A, -max|A - A^T| otherwise: ``> 0`` iff A = A^T > 0.

    A diagonal matrix is symmetric, and so is every matrix tune builds from the gains'
    variables: there it is the smallest eigenvalue (the inherited ``diagonal`` and
    ``convex``).
    """

    tex = r"\lambda_{\min}"
    smallest_eigenvalue = True

    @classmethod
    def exact(cls, it: Any, a: sp.MatrixBase) -> Value:
        return _definiteness(a)


def _exact_gap(a: sp.MatrixBase, b: sp.MatrixBase, f: sp.Expr) -> Value:
    gap = max(abs(x) for x in a - f * b)
    return Value.of_exact(-gap / max(abs(x) for x in a))


def _diagonal_gap(it: Any, a: Any, b: Any, f: sp.Expr) -> sp.Expr:
    # -max|A - f B| / max|A| over the entries; a diagonal's other entries are zeros,
    # which neither maximum can exceed
    gaps = a.combine(b.times(f), lambda p, q: p - q).entries
    largest = sp.Max(*(sp.Abs(e) for e in a.entries))
    return -it.div(sp.Max(*(sp.Abs(e) for e in gaps)), largest)


def structurally_zero(a: sp.Basic, b: sp.Basic, f: sp.Basic | None) -> bool:
    """Whether ``a - f b`` is the zero matrix as written (``f`` None: a's own scalar factor)."""
    if f is None:
        if not isinstance(a, sp.MatMul):
            return False
        factors = [x for x in a.args if not x.is_Matrix]
        if not factors or not all(x.is_Number for x in factors):
            return False
        f = sp.Mul(*factors)
    return bool(getattr(sp.simplify(a - f * b), "is_ZeroMatrix", False))


def _convex_gap(node: Declared, tr: Any, f: sp.Basic | None) -> Any:
    # a gap is convex only where the law's ties make it zero as written
    if structurally_zero(node.args[0], node.args[1], f):
        return tr.point(0.0)
    raise tr.unsupported(node, f"{type(node).__name__} of gains the law does not tie")


class multiple_gap(Declared):
    r"""``-max|A - f B| / max|A|`` for (A, B, f): zero exactly when A = f B."""

    @staticmethod
    def exact(it: Any, a: sp.MatrixBase, b: sp.MatrixBase, f: sp.Expr) -> Value:
        return _exact_gap(a, b, f)

    @staticmethod
    def diagonal(it: Any, a: Any, b: Any, f: sp.Expr) -> sp.Expr:
        return _diagonal_gap(it, a, b, f)

    @staticmethod
    def convex(node: Declared, tr: Any) -> Any:
        return _convex_gap(node, tr, node.args[2])

    def _latex(self, printer: Any) -> str:
        a, b, f = (printer._print(x) for x in self.args)
        return rf"-\max|{a} - {f} {b}| / \max|{a}|"


class proportional_gap(Declared):
    r"""``-max|A - f B| / max|A|`` with f = A_11 / B_11: zero exactly when A is a multiple of B."""

    @staticmethod
    def exact(it: Any, a: sp.MatrixBase, b: sp.MatrixBase) -> Value:
        return _exact_gap(a, b, a[0, 0] / b[0, 0])

    @staticmethod
    def diagonal(it: Any, a: Any, b: Any) -> sp.Expr:
        return _diagonal_gap(it, a, b, it.div(a.entries[0], b.entries[0]))

    @staticmethod
    def convex(node: Declared, tr: Any) -> Any:
        return _convex_gap(node, tr, None)

    def _latex(self, printer: Any) -> str:
        a, b = (printer._print(x) for x in self.args)
        return rf"-\max|{a} - \mu {b}| / \max|{a}|"


class integer_ratio(Declared):
    """``a / b`` when it is an integer (exactly, as written), else -1."""

    @staticmethod
    def exact(it: Any, a: sp.Expr, b: sp.Expr) -> Value:
        ratio = a / b
        return Value.of_exact(ratio if ratio.is_integer else sp.Integer(-1))

    @staticmethod
    def diagonal(it: Any, a: sp.Expr, b: sp.Expr) -> sp.Expr:
        if (a.free_symbols | b.free_symbols) or b == 0:
            raise it.refusal("an integer ratio over an axis")
        ratio = a / b
        return ratio if ratio.is_integer else sp.Integer(-1)

    def _latex(self, printer: Any) -> str:
        a, b = (printer._print(x) for x in self.args)
        return rf"{a} / {b}"
