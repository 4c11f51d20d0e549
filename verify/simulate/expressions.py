"""From sympy expressions to CasADi SX, by walking the expression tree.

The robot model is symbolic (sympy); the simulator needs CasADi graphs it
can differentiate, integrate with CVODES and compile to C.  The conversion
walks the sympy tree node by node and rebuilds it with CasADi operations:
no text is produced or parsed on the way (no ``str``, ``eval`` or
``lambdify``), so what is integrated is exactly the model that was checked.

Supported nodes are those the whitelisting parser of the model files can
produce: numbers (integers, rationals, floats, ``pi``), symbols, ``Add``,
``Mul``, ``Pow`` and the functions ``sin cos tan exp Abs sign``.  Anything
else raises :class:`verify.errors.ComputationError`.  The sine and cosine
of a sum are expanded by the addition theorems (an exact identity), so that
only the joint angles themselves go through ``sin`` and ``cos``.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import sympy as sp

from verify.errors import ComputationError

__all__ = ["matrix_to_casadi", "to_casadi"]

_FUNCTIONS = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.exp: ca.exp,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
}


class _SympyToCasadi:
    """Converts sympy expressions to CasADi SX over given symbols, node by node."""

    def __init__(self, symbols: Mapping[sp.Symbol, ca.SX]) -> None:
        self.symbols = symbols
        # Shared subexpressions of the sympy DAG stay shared in the SX graph.
        self.memo: dict[sp.Basic, ca.SX] = {}

    def convert(self, expr: sp.Basic) -> ca.SX:
        cached = self.memo.get(expr)
        if cached is not None:
            return cached
        result = self._node(expr)
        self.memo[expr] = result
        return result

    def _node(self, expr: sp.Basic) -> ca.SX:
        if expr.is_Number or isinstance(expr, sp.NumberSymbol):
            value = complex(sp.N(expr, 17))
            if value.imag != 0:
                raise ComputationError(f"complex constant {expr} in a dynamics expression")
            return ca.SX(value.real)
        if expr.is_Symbol:
            if expr not in self.symbols:
                raise ComputationError(f"symbol {expr} has no value in the simulation")
            return self.symbols[expr]
        if expr.is_Add:
            terms = [self.convert(a) for a in expr.args]
            total = terms[0]
            for term in terms[1:]:
                total = total + term
            return total
        if expr.is_Mul:
            factors = [self.convert(a) for a in expr.args]
            product = factors[0]
            for factor in factors[1:]:
                product = product * factor
            return product
        if expr.is_Pow:
            base, exponent = expr.args
            b = self.convert(base)
            if exponent.is_Integer:
                k = int(exponent)
                if k == 2:
                    return b * b
                if k == -1:
                    return 1 / b
                return ca.constpow(b, k)
            if exponent == sp.Rational(1, 2):
                return ca.sqrt(b)
            return ca.power(b, self.convert(exponent))
        if isinstance(expr, sp.sin | sp.cos) and expr.args[0].is_Add:
            sine, cosine = self._sincos_of_sum(expr.args[0])
            return sine if isinstance(expr, sp.sin) else cosine
        func = _FUNCTIONS.get(type(expr))
        if func is not None:
            return func(self.convert(expr.args[0]))
        raise ComputationError(
            f"cannot simulate {type(expr).__name__} ({expr}): only numbers, symbols, "
            "+, *, ** and sin cos tan exp abs sign are supported"
        )

    def _sincos_of_sum(self, argument: sp.Add) -> tuple[ca.SX, ca.SX]:
        # sin(a + b) = sin a cos b + cos a sin b, cos(a + b) = cos a cos b - sin a sin b:
        # sin(q2 + q3) then costs two products instead of a call of sincos, and the
        # sines and cosines of the joint angles are shared by every entry of M, C, G.
        first, *rest = argument.args
        sa, ca_ = self.convert(sp.sin(first)), self.convert(sp.cos(first))
        rest_sum = sp.Add(*rest)
        sb, cb = self.convert(sp.sin(rest_sum)), self.convert(sp.cos(rest_sum))
        return sa * cb + ca_ * sb, ca_ * cb - sa * sb


def to_casadi(expr: sp.Basic, symbols: Mapping[sp.Symbol, ca.SX]) -> ca.SX:
    """The CasADi SX expression of a sympy expression.

    Parameters
    ----------
    expr : sympy.Basic
        A scalar expression.
    symbols : mapping of sympy.Symbol to casadi.SX
        The value of every free symbol (an SX symbol or any SX expression).

    Returns
    -------
    casadi.SX
        A 1 x 1 SX expression.

    Raises
    ------
    ComputationError
        For a free symbol without a value or an unsupported node.
    """
    return _SympyToCasadi(symbols).convert(sp.sympify(expr))


def matrix_to_casadi(matrix: sp.MatrixBase, symbols: Mapping[sp.Symbol, ca.SX]) -> ca.SX:
    """The CasADi SX matrix of a sympy matrix, entry by entry (shared memo).

    Parameters
    ----------
    matrix : sympy.MatrixBase
    symbols : mapping of sympy.Symbol to casadi.SX

    Returns
    -------
    casadi.SX
        Of the same shape as ``matrix``.
    """
    converter = _SympyToCasadi(symbols)
    rows, cols = matrix.shape
    out = ca.SX(rows, cols)
    for i in range(rows):
        for j in range(cols):
            out[i, j] = converter.convert(matrix[i, j])
    return out
