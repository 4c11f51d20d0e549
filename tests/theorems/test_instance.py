"""The memo of evaluations: keyed on the exact inputs, it returns what recomputing gives."""

from __future__ import annotations

import math
import struct

import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.theorems import symbolic as sy
from verify.theorems.core import Condition, Quantities, Quantity, Value
from verify.theorems.instance import Memo

a, b, c = sy.scalar("a"), sy.scalar("b"), sy.scalar("c")
with sp.evaluate(False):
    RATIO = Quantity("ratio", "", "", (a + b) * c / a**2 - sp.sqrt(c))
    CONDITION = Condition("ratio_positive", "", "", RATIO.expr, b / 2, ">")
DIAGONAL = Quantity("gap", "", "", sy.lambda_min(sy.matrix("K")) - a)

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def values(draw):
    if draw(st.booleans()):
        x = draw(st.fractions(min_value=-100, max_value=100, max_denominator=1000))
        return Value.of_exact(sp.Rational(x.numerator, x.denominator))
    lo, hi = sorted((draw(finite), draw(finite)))
    return Value(lo, hi, (lo + hi) / 2)


def bits(v: Value) -> tuple:
    return struct.pack("<ddd", v.lo, v.hi, v.est), v.known


def test_keys_tell_apart_what_value_equality_does_not():
    # Value's == ignores the exact number and takes -0.0 for 0.0; the key does neither
    assert Value(1.0, 1.0, 1.0) == Value.exact(1)
    assert sy.exact_key(Value(1.0, 1.0, 1.0)) != sy.exact_key(Value.exact(1))
    assert sy.exact_key(Value(-0.0, 0.0, 0.0)) != sy.exact_key(Value(0.0, 0.0, 0.0))
    assert sy.exact_key(Value.exact(sp.Rational(1, 3))) == sy.exact_key(
        Value.of_exact(sp.Rational(2, 6))
    )
    env = Quantities({"a": Value.exact(1)}, {"K": sp.ImmutableMatrix([[2]])})
    other = Quantities({"a": Value.exact(1)}, {"K": sp.ImmutableMatrix([[3]])})
    assert sy.reads_key(env, DIAGONAL.reads) != sy.reads_key(other, DIAGONAL.reads)


@settings(max_examples=200, deadline=None)
@given(values(), values(), values())
def test_a_kept_quantity_is_the_recomputed_one_bit_for_bit(x, y, z):
    memo = Memo()
    env = Quantities({"a": x, "b": y, "c": z, "unread": Value.exact(5)})
    first = memo.quantity(RATIO, env)
    assert bits(first) == bits(RATIO.evaluate(env))
    # an environment equal in every read input, built anew: the kept object itself
    again = Quantities({"a": x, "b": y, "c": z, "unread": Value.exact(7)})
    assert memo.quantity(RATIO, again) is first and memo.hits == 1
    outcome = memo.outcome(CONDITION, env)
    lhs, rhs = CONDITION.sides(env)
    assert bits(outcome.lhs) == bits(lhs) and bits(outcome.rhs) == bits(rhs)
    assert memo.outcome(CONDITION, again) is outcome
    # one bit more in one input is another key, computed afresh
    moved = math.nextafter(z.hi, math.inf)
    shifted = Quantities({"a": x, "b": y, "c": Value(z.lo, moved, z.est)})
    assert bits(memo.quantity(RATIO, shifted)) == bits(RATIO.evaluate(shifted))
    assert memo.misses == 3


def test_an_unhashable_input_is_computed_not_kept():
    import numpy as np

    memo = Memo()
    env = Quantities({"a": Value.exact(1)}, {"K": np.array([[2.0]])})
    assert memo.quantity(DIAGONAL, env) == DIAGONAL.evaluate(env) and len(memo) == 0
