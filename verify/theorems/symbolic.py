r"""Conditions and quantities as sympy expressions over named symbols, and what comes from them.

A theorem states each quantity and each side of each condition once, as a
sympy expression over named symbols: gains (:func:`scalar`, :func:`matrix`),
certified constants and trajectory bounds (``beta1``, ``sup_qd``), and
earlier quantities (``psi``).  The functions a paper uses beyond field
operations are declared sympy functions: :class:`lambda_min`,
:class:`lambda_max`, :class:`definiteness`, :class:`multiple_gap`,
:class:`proportional_gap`, :class:`integer_ratio`, and sympy's ``Max`` /
``Min``.  What each of them and each operator means, for every reader (this
evaluation, the region maps, tune), is written once, in its definition in
:mod:`verify.theorems.atoms`, and read by one traversal.  From that one
expression come

* the evaluation (:func:`evaluate`): that traversal in :class:`Value`
  arithmetic, so a sub-expression of exact inputs is an exact sympy number
  (rationals, algebraic numbers, the eigenvalues of rational symmetric
  matrices isolated exactly) and one with a certified interval in it an
  outward-rounded interval; a quotient is evaluated as a division, factor by
  factor (``x / b**2`` divides by ``b`` twice, which does not underflow for a
  tiny ``b`` as ``b * b`` would);
An expression built inside ``with sympy.evaluate(False):`` keeps the tree
as written (sympy then neither distributes ``(a - b) / 2`` nor regroups a
sum), so its interval evaluation performs the operations in the written
order: the same outward-rounded numbers as the arithmetic it states.

* the dependencies (:func:`names`): the free symbols, so they cannot be wrong;
* the LaTeX (:func:`latex`) and the line "with the numbers" (:func:`numbers`).

Where a quantity cannot be an expression (the split Sadegh et al. choose
from the intervals' ends), it is a declared numeric function of declared
inputs (:class:`verify.theorems.core.Quantity` with ``function`` and
``inputs``); the function sees only those inputs (:class:`Inputs`), so its
declared dependencies are the ones it uses.
"""

from __future__ import annotations

import fnmatch
import functools
import struct
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from verify.theorems.atoms import (
    Arithmetic,
    Declared,
    definiteness,
    integer_ratio,
    interpret,
    lambda_max,
    lambda_min,
    multiple_gap,
    proportional_gap,
)
from verify.theorems.values import UNDEFINED, Value, exact_matrix

__all__ = [
    "IDENTITY",
    "Declared",
    "Inputs",
    "definiteness",
    "evaluate",
    "exact_key",
    "integer_ratio",
    "lambda_max",
    "lambda_min",
    "latex",
    "matrix",
    "multiple_gap",
    "names",
    "numbers",
    "proportional_gap",
    "reads_key",
    "recent",
    "scalar",
]

SIZE = sp.Symbol("n", integer=True, positive=True)
"""The size of every matrix symbol (n or m; the evaluation takes it from the gains)."""

IDENTITY = sp.Identity(SIZE)


def scalar(name: str) -> sp.Symbol:
    """A real scalar symbol: a scalar gain, a constant, a quantity."""
    return sp.Symbol(name, real=True)


def matrix(name: str) -> sp.MatrixSymbol:
    """A square matrix gain."""
    return sp.MatrixSymbol(name, SIZE, SIZE)


def names(*exprs: sp.Basic) -> tuple[str, ...]:
    """The names expressions read (their free symbols but the matrix size), in order of
    first appearance in the expressions' trees."""
    found: dict[str, None] = {}
    for e in exprs:
        for node in sp.preorder_traversal(e):
            if isinstance(node, sp.Symbol | sp.MatrixSymbol) and node != SIZE:
                found[node.name] = None
    return tuple(found)


class NamedAccess:
    """``obj.name`` for ``obj["name"]`` (AttributeError for a missing name), for readability."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


class Inputs(NamedAccess, Mapping):
    """The declared inputs of a numeric quantity, and nothing else.

    ``inputs`` are names or ``fnmatch`` patterns (``w_r_max_*``); reading any
    other name raises KeyError, so what the function reads is what it declares.
    """

    def __init__(self, env: Mapping[str, Any], inputs: Iterable[str]) -> None:
        self._env = env
        self._inputs = tuple(inputs)
        plain, self._patterns = _split_patterns(self._inputs)
        self._plain = frozenset(plain)

    def allowed(self, name: str) -> bool:
        """Whether ``name`` is declared (a plain name matches only itself)."""
        return name in self._plain or any(fnmatch.fnmatchcase(name, p) for p in self._patterns)

    def __getitem__(self, name: str) -> Any:
        if not self.allowed(name):
            raise KeyError(name)
        return self._env[name]

    def m(self, name: str) -> Any:
        """A matrix gain."""
        if not self.allowed(name):
            raise KeyError(name)
        return self._env.m(name)

    def __iter__(self):
        return (k for k in self._env if self.allowed(k))

    def __len__(self) -> int:
        return sum(1 for _ in self)

    @property
    def matrices(self) -> dict[str, Any]:
        """The declared matrix gains (as ``Quantities.matrices``, for :func:`reads_key`)."""
        inner = getattr(self._env, "matrices", {})
        return {k: v for k, v in inner.items() if self.allowed(k)}


# -- exact keys (memos of evaluations) ----------------------------------------------------

_FLOATS = struct.Struct("<ddd")
_MISSING = ("missing",)


def exact_key(x: Any) -> Hashable:
    """A key that two inputs share only when every evaluation gives the same result on them.

    A :class:`Value` is keyed by the bits of its three floats (``Value``'s own
    ``==`` takes -0.0 for 0.0 and ignores the exact number), their types, and
    its exact number with that number's type; a matrix (an exact sympy matrix
    of gains) by its type and entries.  No two floats that differ in any bit
    share a key, so a memo keyed on it returns what recomputing would.
    Hashing the key raises TypeError for an unhashable input (a numpy array):
    such an input is not memoized.
    """
    if isinstance(x, Value):
        return (
            _FLOATS.pack(x.lo, x.hi, x.est),
            type(x.lo),
            type(x.hi),
            type(x.est),
            type(x.known),
            x.known,
        )
    return (type(x), x)


@functools.cache
def _split_patterns(names: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(plain names, fnmatch patterns) of a declared tuple (the patterns' names are found by
    scanning the environment, the plain ones looked up)."""
    patterns = tuple(n for n in names if any(ch in n for ch in "*?["))
    return tuple(n for n in names if n not in patterns), patterns


def _entry_key(env: Any, matrices: Mapping[str, Any], name: str) -> Hashable:
    """The name with the exact keys of its value and of its matrix (either may be missing)."""
    return (name, exact_key(env.get(name, _MISSING)), exact_key(matrices.get(name, _MISSING)))


def reads_key(env: Any, names: tuple[str, ...]) -> tuple:
    """The exact keys (:func:`exact_key`) of everything ``names`` (names or ``fnmatch``
    patterns) reads from ``env``: its values and its matrices (``env.matrices``).

    A quantity or condition evaluated on two environments with equal keys of what
    it reads computes the same operations on the same numbers.
    """
    plain, patterns = _split_patterns(tuple(names))
    matrices = getattr(env, "matrices", {})
    key = tuple(_entry_key(env, matrices, n) for n in plain)
    if patterns:
        found = sorted(
            {
                n
                for n in (*env.keys(), *matrices)
                if n not in plain and any(fnmatch.fnmatchcase(n, p) for p in patterns)
            }
        )
        key += (patterns, *(_entry_key(env, matrices, n) for n in found))
    return key


def recent(names: tuple[str, ...], size: int = 64) -> Callable[[Callable], Callable]:
    """Keep the last ``size`` results of ``f(q, *args)`` by the exact key of ``args`` and of
    the inputs ``names`` of ``q`` (:func:`reads_key`).

    For a numeric function of declared inputs that several quantities call on
    the same inputs (Sadegh's split: four quantities read one), or that a
    search calls again with the inputs it does not vary.  ``f`` sees only
    ``names`` (an :class:`Inputs`), so the key holds everything it reads: a
    kept result is the one recomputing gives.  An unhashable input is computed
    every time.
    """

    def wrap(f: Callable) -> Callable:
        store: OrderedDict[Hashable, Any] = OrderedDict()

        @functools.wraps(f)
        def kept(q: Any, *args: Any) -> Any:
            try:
                key = (args, reads_key(q, names))
                found = store.get(key, store)
            except TypeError:
                return f(Inputs(q, names), *args)
            if found is store:
                found = store[key] = f(Inputs(q, names), *args)
                if len(store) > size:
                    store.popitem(last=False)
            else:
                store.move_to_end(key)
            return found

        return kept

    return wrap


# -- evaluation -------------------------------------------------------------------------


class _Values(Arithmetic):
    """The checker's interpretation: :class:`Value` arithmetic on an environment."""

    def __init__(self, env: Any) -> None:
        self.env = env

    def symbol(self, node: sp.Symbol) -> Value:
        return self.env[node.name]

    def number(self, node: sp.Number) -> Value:
        return _number(type(node), node)

    def one(self) -> Value:
        return Value.exact(1)

    def add(self, a: Value, b: Value) -> Value:
        return a + b

    def mul(self, a: Value, b: Value) -> Value:
        return a * b

    def div(self, a: Value, b: Value) -> Value:
        return a / b

    def negate(self, a: Value) -> Value:
        return -a

    def power(self, base: Value, exponent: sp.Rational) -> Value:
        return _power(base, exponent)

    def maximum(self, a: Value, b: Value) -> Value:
        return a.maximum(b)

    def minimum(self, a: Value, b: Value) -> Value:
        return a.minimum(b)

    def matrix(self, node: sp.Basic) -> sp.ImmutableMatrix:
        m = interpret(node, self)
        if isinstance(m, _ScaledIdentity):
            raise ValueError("an identity alone has no size")
        return m

    def matrix_symbol(self, node: sp.MatrixSymbol) -> sp.ImmutableMatrix:
        return exact_matrix(self.env.m(node.name))

    def identity(self, node: sp.Identity) -> _ScaledIdentity:
        return _ScaledIdentity(sp.Integer(1))

    def matrix_add(self, a: Any, b: Any) -> Any:
        if isinstance(a, _ScaledIdentity) and isinstance(b, _ScaledIdentity):
            return _ScaledIdentity(a.scale + b.scale)
        rows = b.rows if isinstance(a, _ScaledIdentity) else a.rows
        return sp.ImmutableMatrix(_sized(a, rows) + _sized(b, rows))

    def matrix_mul(self, a: Any, b: Any) -> Any:
        if isinstance(a, _ScaledIdentity) and isinstance(b, _ScaledIdentity):
            return _ScaledIdentity(a.scale * b.scale)
        if isinstance(a, _ScaledIdentity):
            return sp.ImmutableMatrix(a.scale * b)
        if isinstance(b, _ScaledIdentity):
            return sp.ImmutableMatrix(a * b.scale)
        return sp.ImmutableMatrix(a * b)

    def matrix_scaled(self, m: Any, coefficient: sp.Expr) -> Any:
        if isinstance(m, _ScaledIdentity):
            return _ScaledIdentity(coefficient * m.scale)
        return sp.ImmutableMatrix(coefficient * m)

    def scalar_argument(self, node: sp.Basic) -> sp.Expr:
        return _exact_scalar(node, self.env)

    def unsupported(self, node: sp.Basic) -> Exception:
        if isinstance(node, sp.Function):
            return ValueError(f"no evaluation for {node.func}")
        return ValueError(f"unsupported expression {node}")


def _exact_scalar(expr: sp.Expr, env: Any) -> sp.Expr:
    value = evaluate(expr, env)
    if value.known is None:
        raise ValueError(f"{expr} enters a matrix but is not known exactly")
    return value.known


@dataclass(frozen=True)
class _ScaledIdentity:
    """``scale`` times the identity, whose size the terms it meets give."""

    scale: sp.Expr


def _sized(m: _ScaledIdentity | sp.MatrixBase, rows: int) -> sp.MatrixBase:
    return sp.ImmutableMatrix(m.scale * sp.eye(rows)) if isinstance(m, _ScaledIdentity) else m


def _power(base: Value, exponent: sp.Rational) -> Value:
    if exponent.is_Integer:
        return base ** int(exponent)
    if exponent == sp.Rational(1, 2):
        return base.sqrt()
    if exponent == sp.Rational(-1, 2):
        return Value.exact(1) / base.sqrt()
    raise ValueError(f"unsupported power {exponent}")


@functools.lru_cache(maxsize=4096)
def _number(kind: type, expr: sp.Expr) -> Value:
    """The Value of a number in an expression (kept: a theorem's few numbers, 2 and 1/4, are
    evaluated in every step; keyed with the number's type, as a sympy Float equals a
    Rational of the same value)."""
    if issubclass(kind, sp.Float):
        return Value.exact(float(expr))
    return Value.of_exact(expr)


def evaluate(expr: sp.Basic, env: Any) -> Value:
    """The Value of an expression on ``env`` (names -> Value, ``env.m(name)`` -> matrix).

    Exact where every input is exact, an outward-rounded interval otherwise: the
    one traversal (:func:`verify.theorems.atoms.interpret`) in :class:`Value`
    arithmetic.

    Raises
    ------
    KeyError
        For a name ``env`` does not hold.
    ValueError, ArithmeticError
        Where the expression is undefined (a non-symmetric matrix's eigenvalue).
    """
    return interpret(expr, _Values(env))


def guarded(compute: Callable[[], Value]) -> Value:
    """``compute()``, or the unbounded interval where the expression is undefined (a
    non-symmetric matrix's eigenvalue, a division by an exact zero), so that nothing
    depending on it is decided."""
    try:
        return compute()
    except (ValueError, ZeroDivisionError, ArithmeticError, TypeError):
        return UNDEFINED


# -- text ---------------------------------------------------------------------------------


def latex(expr: sp.Basic, symbols: Mapping[str, str] | None = None) -> str:
    """LaTeX of an expression, with the symbols' own LaTeX where given."""
    table = {s: (symbols or {}).get(s.name) for s in expr.free_symbols}
    table = {s: t for s, t in table.items() if t}
    return sp.latex(expr, symbol_names=table)


def _number_symbol(x: float, bare: bool = False) -> sp.Symbol:
    """A number as a symbol to print; a negative one in parentheses unless ``bare``."""
    text = f"{x + 0.0:.6g}"
    return sp.Symbol(f"({text})" if text.startswith("-") and not bare else text)


def numbers(expr: sp.Basic, env: Any, symbols: Mapping[str, str] | None = None) -> str:
    """LaTeX of an expression with every value it reads written as its estimate.

    A declared function of gains only (an eigenvalue) is written as its value
    too, so the line reads as numbers.
    """
    if isinstance(expr, sp.Symbol) and expr.name in env:
        return _number_symbol(env[expr.name].est, bare=True).name
    table = {}
    for f in expr.atoms(Declared):
        value = guarded(lambda f=f: evaluate(f, env))
        table[f] = _number_symbol(value.est)
    for s in expr.free_symbols:
        if isinstance(s, sp.Symbol) and s != SIZE and s.name in env:
            table[s] = _number_symbol(env[s.name].est)
    return latex(expr.xreplace(table), symbols)
