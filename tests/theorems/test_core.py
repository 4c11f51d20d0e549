"""Interval values and three-valued verdicts."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.theorems.core import Value, eigen_value, singular_min, verdict_of

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def values(draw):
    a, b = sorted((draw(finite), draw(finite)))
    return Value(a, b, (a + b) / 2)


def exact(x: float) -> Fraction:
    return Fraction(x)


@settings(max_examples=300, deadline=None)
@given(values(), values(), st.floats(0, 1), st.floats(0, 1))
def test_arithmetic_encloses_every_point(a, b, s, t):
    x = exact(a.lo) + (exact(a.hi) - exact(a.lo)) * Fraction(s)
    y = exact(b.lo) + (exact(b.hi) - exact(b.lo)) * Fraction(t)
    for result, truth in ((a + b, x + y), (a - b, x - y), (a * b, x * y)):
        assert Fraction(result.lo) <= truth <= Fraction(result.hi)
    if b.lo > 0 or b.hi < 0:
        q = a / b
        # an overflowing quotient is enclosed by an infinite end
        assert q.lo == -math.inf or Fraction(q.lo) <= x / y
        assert q.hi == math.inf or x / y <= Fraction(q.hi)
    sq = a**2
    assert Fraction(sq.lo) <= x * x <= Fraction(sq.hi)


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 1e6), st.floats(0, 1e6))
def test_sqrt_encloses(a, b):
    lo, hi = sorted((a, b))
    r = Value(lo, hi, lo).sqrt()
    assert r.lo <= math.sqrt(lo) and math.sqrt(hi) <= r.hi
    assert r.lo**2 <= lo or r.lo == 0


def test_verdicts():
    assert verdict_of(Value(3, 4, 3.5), Value(1, 2, 1.5))[0] == "holds"
    assert verdict_of(Value(0, 1, 0.5), Value(2, 3, 2.5))[0] == "fails"
    assert verdict_of(Value(1, 3, 2), Value(2, 2, 2))[0] == "undecided"
    verdict, margin, tight = verdict_of(Value.exact(2.0), Value.exact(2.0))
    # outward rounding widens the exact zero by the smallest normal number
    assert verdict == "holds" and tight and -1e-300 < margin.lo <= 0
    # strict inequality met with equality fails
    assert verdict_of(Value.exact(0.0), Value.exact(0.0), ">")[0] == "fails"
    # within 1e-12 relative counts as equality
    assert verdict_of(Value.exact(1.0 - 1e-13), Value.exact(1.0))[2]
    assert verdict_of(Value.exact(1.0 - 1e-9), Value.exact(1.0))[0] == "fails"


def test_eigenvalues_are_exact_for_diagonal_and_enclosed_otherwise():
    assert eigen_value(np.diag([27.0 - 25.0, 2.0, 3.0]), "min") == Value.exact(2.0)
    a = np.array([[2.0, 1.0], [1.0, 2.0]])
    low, high = eigen_value(a, "min"), eigen_value(a, "max")
    assert low.lo <= 1.0 <= low.hi and high.lo <= 3.0 <= high.hi
    s = singular_min(np.array([[3.0, 0.0], [4.0, 5.0]]))
    # singular values of [[3, 0], [4, 5]] are sqrt(45) +- sqrt(20)
    assert s.lo <= math.sqrt(45) - math.sqrt(20) <= s.hi


def test_value_rejects_non_integer_power():
    with pytest.raises(TypeError):
        Value.exact(2.0) ** 0.5
