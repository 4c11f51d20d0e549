r"""Conditions and quantities as sympy expressions over named symbols, and what comes from them.

A theorem states each quantity and each side of each condition once, as a
sympy expression over named symbols: gains (:func:`scalar`, :func:`matrix`),
certified constants and trajectory bounds (``beta1``, ``sup_qd``), and
earlier quantities (``psi``).  The functions a paper uses beyond field
operations are declared sympy functions: :class:`lambda_min`,
:class:`lambda_max`, :class:`definiteness`, :class:`multiple_gap`,
:class:`proportional_gap`, :class:`integer_ratio`, and sympy's ``Max`` /
``Min``.  From that one expression come

* the evaluation (:func:`evaluate`): the tree is walked with :class:`Value`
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
from typing import Any

import sympy as sp

from verify.theorems.values import UNDEFINED, Value, eigen_value, exact_matrix
from verify.theorems.values import definiteness as _definiteness

__all__ = [
    "IDENTITY",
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


class Declared(sp.Function):
    """A function of the catalogue, evaluated by :func:`evaluate` (never by sympy)."""

    is_real = True
    tex = ""

    def _latex(self, printer: Any) -> str:
        args = ", ".join(printer._print(a) for a in self.args)
        return rf"{self.tex}({args})"


class lambda_min(Declared):
    r"""Smallest eigenvalue of a symmetric matrix, exactly (``\lambda_{\min}``)."""

    tex = r"\lambda_{\min}"


class lambda_max(Declared):
    r"""Largest eigenvalue of a symmetric matrix, exactly (``\lambda_{\max}``)."""

    tex = r"\lambda_{\max}"


class definiteness(Declared):
    r"""lambda_min(A) for a symmetric A, -max|A - A^T| otherwise: ``> 0`` iff A = A^T > 0."""

    tex = r"\lambda_{\min}"


class multiple_gap(Declared):
    r"""``-max|A - f B| / max|A|`` for (A, B, f): zero exactly when A = f B."""

    def _latex(self, printer: Any) -> str:
        a, b, f = (printer._print(x) for x in self.args)
        return rf"-\max|{a} - {f} {b}| / \max|{a}|"


class proportional_gap(Declared):
    r"""``-max|A - f B| / max|A|`` with f = A_11 / B_11: zero exactly when A is a multiple of B."""

    def _latex(self, printer: Any) -> str:
        a, b = (printer._print(x) for x in self.args)
        return rf"-\max|{a} - \mu {b}| / \max|{a}|"


class integer_ratio(Declared):
    """``a / b`` when it is an integer (exactly, as written), else -1."""

    def _latex(self, printer: Any) -> str:
        a, b = (printer._print(x) for x in self.args)
        return rf"{a} / {b}"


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


def _exact_scalar(expr: sp.Expr, env: Any) -> sp.Expr:
    value = evaluate(expr, env)
    if value.known is None:
        raise ValueError(f"{expr} enters a matrix but is not known exactly")
    return value.known


def _is_identity_multiple(a: sp.Basic) -> bool:
    if isinstance(a, sp.Identity):
        return True
    return isinstance(a, sp.MatMul) and any(isinstance(f, sp.Identity) for f in a.args)


def _matrix_of(expr: sp.Basic, env: Any, size: int | None = None) -> sp.ImmutableMatrix:
    """An exact matrix expression (gains are exact rationals) as an exact sympy matrix.

    The identity takes its size from the other terms of its sum.
    """
    if isinstance(expr, sp.MatrixSymbol):
        return exact_matrix(env.m(expr.name))
    if isinstance(expr, sp.Identity):
        if size is None:
            raise ValueError("an identity alone has no size")
        return sp.ImmutableMatrix(sp.eye(size))
    if isinstance(expr, sp.MatAdd):
        sized = [a for a in expr.args if not _is_identity_multiple(a)]
        rest = [a for a in expr.args if _is_identity_multiple(a)]
        terms = [_matrix_of(a, env, size) for a in (sized or rest[:1])]
        total = terms[0]
        for t in terms[1:]:
            total = total + t
        for a in rest if sized else rest[1:]:
            total = total + _matrix_of(a, env, total.rows)
        return sp.ImmutableMatrix(total)
    if isinstance(expr, sp.MatMul):
        coefficient = sp.Integer(1)
        product = None
        for a in expr.args:
            if not a.is_Matrix:
                coefficient = coefficient * _exact_scalar(a, env)
                continue
            value = _matrix_of(a, env, size if product is None else product.cols)
            product = value if product is None else product * value
        return sp.ImmutableMatrix(coefficient * product)
    raise ValueError(f"unsupported matrix expression {expr}")


def _gap(a: sp.MatrixBase, b: sp.MatrixBase, f: sp.Expr) -> Value:
    gap = max(abs(x) for x in a - f * b)
    return Value.of_exact(-gap / max(abs(x) for x in a))


def _function(expr: sp.Function, env: Any) -> Value:
    if isinstance(expr, lambda_min | lambda_max):
        which = "min" if isinstance(expr, lambda_min) else "max"
        return eigen_value(_matrix_of(expr.args[0], env), which)
    if isinstance(expr, definiteness):
        return _definiteness(_matrix_of(expr.args[0], env))
    if isinstance(expr, multiple_gap):
        a, b = (_matrix_of(x, env) for x in expr.args[:2])
        return _gap(a, b, _exact_scalar(expr.args[2], env))
    if isinstance(expr, proportional_gap):
        a, b = (_matrix_of(x, env) for x in expr.args)
        return _gap(a, b, a[0, 0] / b[0, 0])
    if isinstance(expr, integer_ratio):
        ratio = _exact_scalar(expr.args[0], env) / _exact_scalar(expr.args[1], env)
        return Value.of_exact(ratio if ratio.is_integer else sp.Integer(-1))
    raise ValueError(f"no evaluation for {expr.func}")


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

    Exact where every input is exact, an outward-rounded interval otherwise.

    Raises
    ------
    KeyError
        For a name ``env`` does not hold.
    ValueError, ArithmeticError
        Where the expression is undefined (a non-symmetric matrix's eigenvalue).
    """
    if isinstance(expr, sp.Symbol):
        return env[expr.name]
    if expr.is_Number:
        return _number(type(expr), expr)
    if isinstance(expr, sp.Add):
        total = evaluate(expr.args[0], env)
        for a in expr.args[1:]:
            total = total + evaluate(a, env)
        return total
    if isinstance(expr, sp.Mul):
        # -x is an exact negation, not a product with an interval's rounding
        negate = sum(1 for a in expr.args if a == sp.S.NegativeOne) % 2 == 1
        args = [a for a in expr.args if a != sp.S.NegativeOne]
        num = [a for a in args if not (a.is_Pow and a.exp.is_negative)]
        den = [a for a in args if a.is_Pow and a.exp.is_negative]
        value = evaluate(num[0], env) if num else Value.exact(1)
        for a in num[1:]:
            value = value * evaluate(a, env)
        for d in den:
            base, k = evaluate(d.base, env), -d.exp
            if k.is_Integer:
                for _ in range(int(k)):
                    value = value / base
            else:
                value = value / _power(base, k)
        return -value if negate else value
    if isinstance(expr, sp.Pow):
        return _power(evaluate(expr.base, env), expr.exp)
    if isinstance(expr, sp.Max | sp.Min):
        values = [evaluate(a, env) for a in expr.args]
        best = values[0]
        for v in values[1:]:
            best = best.maximum(v) if isinstance(expr, sp.Max) else best.minimum(v)
        return best
    if isinstance(expr, sp.Function):
        return _function(expr, env)
    raise ValueError(f"unsupported expression {expr}")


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
