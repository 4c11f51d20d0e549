"""Verdicts without tolerance, and the exact decisions of matrix conditions.

The numbers the conditions compute with are :class:`verify.bounds.value.Value`
objects, the same type a certified constant's :class:`verify.bounds.Bound`
holds as its bracket (``bound.value``): a certified interval with a best
estimate and, where it is known, the exact number (see that module for the
arithmetic and for why the one type lives in the bounds stage).  This module
adds what only the theorems need: exact matrices of gains, their exact
eigenvalues and definiteness, and :func:`verdict_of`.

:func:`verdict_of` has no tolerance.  An exact margin is decided by its
exact sign (:func:`exact_sign`): zero satisfies ``>=`` and violates ``>``.
An interval margin holds when its unfavourable end is on the right side of
zero, fails when even its favourable end is on the wrong side, and is
undecided otherwise; an infinite or NaN end never certifies anything.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
import sympy as sp

from verify.bounds.value import UNDEFINED, Value, exact_number, exact_sign

__all__ = [
    "UNDEFINED",
    "Value",
    "asymmetry",
    "definiteness",
    "eigen_value",
    "exact_matrix",
    "exact_sign",
    "verdict_of",
]

Verdict = Literal["holds", "fails", "undecided"]


def exact_matrix(matrix: Any) -> sp.ImmutableMatrix:
    """A matrix of exact numbers (a float entry is the binary rational it is).

    Raises
    ------
    ValueError
        For a NaN or infinite entry.
    """
    if isinstance(matrix, sp.MatrixBase):
        return sp.ImmutableMatrix(matrix)
    a = np.asarray(matrix)
    entries = [exact_number(x) for x in a.ravel()]
    if any(e is None for e in entries):
        raise ValueError("a matrix with a NaN or infinite entry has no exact value")
    return sp.ImmutableMatrix(*a.shape, entries)


def _is_diagonal(m: sp.MatrixBase) -> bool:
    return all(m[i, j] == 0 for i in range(m.rows) for j in range(m.cols) if i != j)


def eigen_value(matrix: Any, which: Literal["min", "max"]) -> Value:
    """Smallest or largest eigenvalue of a symmetric matrix of exact numbers, exactly.

    A diagonal matrix's eigenvalues are its diagonal; otherwise they are the
    real roots of the characteristic polynomial, isolated exactly
    (``sympy.Poly.real_roots``), so the result is an exact algebraic number
    with a float enclosure.  A non-symmetric matrix has no such eigenvalue:
    ValueError.
    """
    m = exact_matrix(matrix)
    if m != m.T:
        raise ValueError("eigenvalues of a non-symmetric matrix")
    if _is_diagonal(m):
        best = m[0, 0]
        for k in range(1, m.rows):
            sign = exact_sign(m[k, k] - best)
            if sign is None:
                break
            if sign < 0 if which == "min" else sign > 0:
                best = m[k, k]
        else:
            return Value.of_exact(best)
    poly = m.charpoly()
    roots = sp.Poly(poly.as_expr(), poly.gen).real_roots()
    return Value.of_exact(roots[0] if which == "min" else roots[-1])


def asymmetry(matrix: Any) -> Value:
    """max |A - A^T| exactly (zero exactly when A is symmetric)."""
    m = exact_matrix(matrix)
    gaps = [abs(m[i, j] - m[j, i]) for i in range(m.rows) for j in range(i + 1, m.cols)]
    return Value.of_exact(max(gaps, default=sp.Integer(0)))


def definiteness(matrix: Any) -> Value:
    """lambda_min(A) for a symmetric A, and -max|A - A^T| < 0 for a non-symmetric one.

    So ``definiteness(A) > 0`` is exactly "A = A^T > 0" and ``>= 0`` exactly
    "A = A^T >= 0", each with a margin.
    """
    gap = asymmetry(matrix)
    if gap.known is None or gap.known != 0:
        return -gap
    return eigen_value(matrix, "min")


def verdict_of(lhs: Value, rhs: Value, relation: str = ">=") -> tuple[Verdict, Value, bool]:
    """Verdict of ``lhs >= rhs`` (or ``>``), without any tolerance.

    Returns
    -------
    verdict : {"holds", "fails", "undecided"}
    margin : Value
        ``lhs - rhs`` (exact when both sides are).
    tight : bool
        True when the margin is exactly zero (equality, decided exactly).
    """
    margin = lhs - rhs
    if margin.known is not None:
        sign = exact_sign(margin.known)
        if sign is not None:
            met = sign >= 0 if relation == ">=" else sign > 0
            return ("holds" if met else "fails"), margin, sign == 0
    lo, hi = margin.lo, margin.hi
    # an infinite or NaN end certifies nothing
    if math.isfinite(lo) and (lo >= 0 if relation == ">=" else lo > 0):
        return "holds", margin, False
    if math.isfinite(hi) and (hi < 0 if relation == ">=" else hi <= 0):
        return "fails", margin, False
    return "undecided", margin, False
