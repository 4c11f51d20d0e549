"""Interval and exact values, and three-valued verdicts without tolerance."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.theorems import symbolic as sy
from verify.theorems.core import (
    Condition,
    GainSpec,
    Quantities,
    Quantity,
    Reading,
    Theorem,
    Value,
)
from verify.theorems.values import definiteness, eigen_value, exact_sign, verdict_of

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
rationals = st.fractions(min_value=-1000, max_value=1000, max_denominator=10**6)


@st.composite
def values(draw):
    a, b = sorted((draw(finite), draw(finite)))
    return Value(a, b, (a + b) / 2)


@settings(max_examples=300, deadline=None)
@given(values(), values(), st.floats(0, 1), st.floats(0, 1))
def test_interval_arithmetic_encloses_every_point(a, b, s, t):
    x = Fraction(a.lo) + (Fraction(a.hi) - Fraction(a.lo)) * Fraction(s)
    y = Fraction(b.lo) + (Fraction(b.hi) - Fraction(b.lo)) * Fraction(t)
    for result, truth in ((a + b, x + y), (a - b, x - y), (a * b, x * y)):
        assert Fraction(result.lo) <= truth <= Fraction(result.hi)
    if b.lo > 0 or b.hi < 0:
        q = a / b
        # an overflowing quotient is enclosed by an infinite end
        assert q.lo == -math.inf or Fraction(q.lo) <= x / y
        assert q.hi == math.inf or x / y <= Fraction(q.hi)
    sq = a**2
    assert Fraction(sq.lo) <= x * x <= Fraction(sq.hi)


@settings(max_examples=300, deadline=None)
@given(rationals, rationals)
def test_exact_arithmetic_is_rational_arithmetic(x, y):
    a, b = Value.exact(x), Value.exact(y)
    cases = [(a + b, x + y), (a - b, x - y), (a * b, x * y), (a**3, x**3)]
    if y != 0:
        cases.append((a / b, x / y))
    for result, truth in cases:
        assert result.is_exact and result.known == sp.Rational(truth.numerator, truth.denominator)
        # the float enclosure of an exact number contains it
        assert Fraction(result.lo) <= truth <= Fraction(result.hi)
    if y == 0:
        assert not (a / b).is_exact and (a / b).lo == -math.inf


def test_decimals_are_exact_and_floats_are_their_binary_value():
    tenth = Value.of_exact(sp.Rational("0.1"))
    assert (tenth * 3 - Value.of_exact(sp.Rational("0.3"))).known == 0
    # the float 0.1 is not 1/10: exact arithmetic sees the difference
    assert exact_sign((Value.exact(0.1) - tenth).known) == 1
    assert not Value.exact(math.nan).is_exact and Value.exact(math.inf).lo == -math.inf


def test_equality_is_decided_exactly():
    verdict, margin, tight = verdict_of(Value.exact(2), Value.exact(2))
    assert verdict == "holds" and tight and margin.lo == margin.hi == 0.0
    assert verdict_of(Value.exact(0), Value.exact(0), ">")[0] == "fails"
    # one part in 10^13 below the threshold fails: there is no tolerance
    below = Value.of_exact(sp.Integer(1) - sp.Rational(1, 10**13))
    assert verdict_of(below, Value.exact(1))[:2][0] == "fails"
    # a rational above the threshold by 10^-300 relative holds, a tiny positive gain is positive
    tiny = Value.of_exact(sp.Rational(1, 10**300))
    assert verdict_of(tiny, Value.exact(0), ">")[0] == "holds"
    eta = Value.of_exact(sp.Rational("4.000000000000001"))
    assert verdict_of(Value.exact(2), eta / 2)[0] == "fails"


def test_interval_verdicts_have_no_tolerance_and_infinities_certify_nothing():
    assert verdict_of(Value(3, 4, 3.5), Value(1, 2, 1.5))[0] == "holds"
    assert verdict_of(Value(0, 1, 0.5), Value(2, 3, 2.5))[0] == "fails"
    assert verdict_of(Value(1, 3, 2), Value(2, 2, 2))[0] == "undecided"
    # a margin straddling zero by 1e-300 is undecided, never "tight"
    assert verdict_of(Value(-1e-300, 1e-300, 0.0), Value.exact(0))[0] == "undecided"
    unbounded = Value(-math.inf, math.inf, 0.0)
    assert verdict_of(unbounded, Value.exact(0))[0] == "undecided"
    assert verdict_of(Value(math.nan, math.nan, math.nan), Value.exact(0))[0] == "undecided"
    assert verdict_of(Value.exact(1), unbounded)[0] == "undecided"


def test_eigenvalues_are_exact():
    assert eigen_value(np.diag([2.0, 3.0, 5.0]), "min").known == 2
    a = sp.Matrix([[2, 1], [1, 2]])
    low, high = eigen_value(a, "min"), eigen_value(a, "max")
    assert low.known == 1 and high.known == 3
    # an irrational eigenvalue, compared exactly: (5 - sqrt 5)/2 for [[2, 1], [1, 3]]
    b = sp.Matrix([[2, 1], [1, 3]])
    lmin = eigen_value(b, "min")
    exact = (5 - sp.sqrt(5)) / 2
    assert exact_sign(lmin.known - exact) == 0
    assert lmin.lo <= float(exact) <= lmin.hi and lmin.width < 1e-15
    with pytest.raises(ValueError):
        eigen_value(sp.Matrix([[1, 2], [0, 1]]), "min")


def test_exact_sign_of_a_hidden_zero():
    hidden = sp.sqrt(2) + sp.sqrt(3) - sp.sqrt(5 + 2 * sp.sqrt(6))
    assert exact_sign(hidden) == 0
    assert exact_sign(sp.sqrt(2) - sp.Rational(141421356237, 10**11)) == 1


def test_definiteness_fails_a_non_symmetric_matrix():
    assert definiteness(sp.Matrix([[2, 1], [0, 2]])).known == -1
    assert definiteness(sp.Matrix([[2, 0], [0, -1]])).known == -1
    assert definiteness(sp.eye(3) * 4).known == 4


def test_gain_requirements_are_conditions_with_margins():
    spec = GainSpec("K", "n", "pd", "a gain", "K")
    condition = spec.condition("(1)")
    q = Quantities({}, {"K": sp.diag(3, -2)})
    lhs, rhs = condition.sides(q)
    verdict, margin, _ = verdict_of(lhs, rhs, condition.relation)
    assert condition.id == "K_pd" and verdict == "fails" and margin.known == -2
    positive = GainSpec("g", "scalar", "positive", "a scalar").condition("(1)")
    q = Quantities({"g": Value.exact(0)})
    assert verdict_of(*positive.sides(q), ">")[0] == "fails"


def _theorem(quantities, conditions=(), gains=()):
    return Theorem("t", "", "", "", "", tuple(gains), tuple(quantities), (), tuple(conditions), "")


def test_dependencies_come_from_the_expressions():
    a, b, c = sy.scalar("a"), sy.scalar("b"), sy.scalar("c")
    K = sy.matrix("K")
    later = Quantity("later", "", "", c * sy.scalar("early"))
    early = Quantity("early", "", "", a + sy.lambda_min(K))
    condition = Condition("x", "", "", sy.scalar("later"), b)
    theorem = _theorem((later, early), (condition,), (GainSpec("K", "n", None, "a gain"),))
    # declared out of order: derived in the order of their dependencies
    assert [q.id for q in theorem.order] == ["early", "later"]
    assert set(theorem.needs("x")) == {"later", "b", "c", "early", "a", "K"}
    assert set(theorem.constants) == {"a", "b", "c"}


def test_a_cycle_of_quantities_is_refused():
    x = Quantity("x", "", "", sy.scalar("y") + 1)
    y = Quantity("y", "", "", sy.scalar("x") * 2)
    with pytest.raises(ValueError, match="depends on itself"):
        _theorem((x, y))


def test_a_numeric_quantity_sees_only_its_declared_inputs():
    sneaky = Quantity("s", "", "", function=lambda q: q.a + q.b, inputs=("a",))
    honest = Quantity("h", "", "", function=lambda q: q.a + q.w_1, inputs=("a", "w_*"))
    q = Quantities({"a": Value.exact(1), "b": Value.exact(2), "w_1": Value.exact(3)})
    # reading the undeclared b is an error of the declaration, raised, never silently used
    with pytest.raises(AttributeError, match="b"):
        sneaky.evaluate(q)
    assert honest.evaluate(q).known == 4


def test_expressions_evaluate_exactly_on_exact_inputs():
    a, K = sy.scalar("a"), sy.matrix("K")
    q = Quantities({"a": Value.exact(Fraction(1, 3))}, {"K": sp.Matrix([[2, 1], [1, 2]])})
    value = sy.evaluate(sy.lambda_min(K - a * sy.IDENTITY) / a**2, q)
    assert value.known == 6
    # an interval input gives an enclosure of the exact value
    q["a"] = Value(0.3, 0.4, 0.35)
    enclosure = sy.evaluate(a**2 - a, q)
    assert enclosure.lo <= 0.35**2 - 0.35 <= enclosure.hi


def test_value_rejects_non_integer_power():
    with pytest.raises(TypeError):
        Value.exact(2.0) ** 0.5


def _two_readings(**kwargs) -> Quantity:
    x = sy.scalar("x")
    return Quantity(
        "q",
        "",
        "test",
        readings={
            "printed": Reading(2 * x, "q = 2x", "as printed"),
            "derived": Reading(x, "q = x", "re-derived"),
        },
        **kwargs,
    )


def test_a_quantity_with_readings_is_evaluated_under_one_at_a_time():
    q = _two_readings()
    assert q.read_as == "printed" and q.expr == 2 * sy.scalar("x") and q.latex == "q = 2x"
    derived = q.under("derived")
    assert derived.expr == sy.scalar("x") and derived.latex == "q = x"
    # the memo keys a quantity by what it evaluates: the readings differ, so do the keys
    assert derived != q and hash(derived) != hash(q)
    env = Quantities({"x": Value.exact(3)})
    assert q.evaluate(env).est == 6 and derived.evaluate(env).est == 3
    theorem = Theorem(
        "t", "t", "p", "s", "l", (), (q,), (), (Condition("c", "c", "s", sy.scalar("q"), 5),), ""
    )
    assert theorem.readings == {"printed": ("q: as printed",), "derived": ("q: re-derived",)}
    under = theorem.under("derived")
    assert under.read_as == "derived" and under.quantities[0].expr == sy.scalar("x")
    with pytest.raises(ValueError, match="unknown reading"):
        theorem.under("loose")


def test_readings_must_include_the_printed_one():
    x = sy.scalar("x")
    with pytest.raises(ValueError, match="readings must include 'printed'"):
        Quantity("q", "", "test", readings={"derived": Reading(x, "q = x", "re-derived")})
    with pytest.raises(ValueError, match="readings must include"):
        _two_readings(read_as="loose")
