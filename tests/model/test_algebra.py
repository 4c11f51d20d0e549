"""Exact zero tests."""

from __future__ import annotations

import sympy as sp

from verify.model.algebra import is_zero, trig_coefficients, trig_normal_form

a, b, x = sp.symbols("a b x", real=True)


def test_pythagoras_and_angle_sums_are_zero():
    expr = sp.sin(a + b) - sp.sin(a) * sp.cos(b) - sp.cos(a) * sp.sin(b)
    assert is_zero(expr, [a, b]).zero
    assert is_zero(sp.cos(a) ** 4 - sp.sin(a) ** 4 - sp.cos(2 * a), [a]).zero
    assert is_zero(x * (sp.sin(a) ** 2 + sp.cos(a) ** 2) - x, [a]).exact


def test_small_nonzero_residual_is_detected_exactly():
    expr = sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1 + sp.Rational(1, 10**12) * sp.cos(a)
    test = is_zero(expr, [a])
    assert not test.zero and test.exact


def test_normal_form_is_canonical():
    left = trig_normal_form(sp.cos(a) ** 2, [a])
    right = trig_normal_form(1 - sp.sin(a) ** 2, [a])
    assert left == right


def test_coefficients_of_state_polynomial():
    coeffs = trig_coefficients(3 * x * sp.cos(a) + b * sp.sin(a) ** 3, [a], [x])
    assert coeffs is not None
    # cos^2 is reduced to 1 - sin^2, so sin^3 stays as it is
    assert set(coeffs.values()) == {3, b}


def test_non_polynomial_falls_back_and_says_so():
    test = is_zero(sp.sqrt(x**2) - sp.Abs(x), [])
    assert test.zero
    nonzero = is_zero(sp.Abs(x) - x, [])
    assert not nonzero.zero and "numeric" in nonzero.method
