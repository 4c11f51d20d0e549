"""The memo of evaluations: keyed on the exact inputs, it returns what recomputing gives."""

from __future__ import annotations

import math
import struct

import pytest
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


def test_recent_results_see_only_their_inputs_and_are_the_recomputed_ones():
    calls = []

    @sy.recent(("a", "b"), size=2)
    def total(q, scale):
        calls.append(scale)
        return (q.a + q.b) * scale

    env = Quantities({"a": Value.exact(1), "b": Value(2.0, 3.0, 2.5), "c": Value.exact(9)})
    first = total(env, 2)
    assert total(Quantities(env), 2) is first and calls == [2]
    assert bits(total(env, 3)) == bits((env["a"] + env["b"]) * 3) and calls == [2, 3]
    # the least recently used of more than ``size`` keys is computed again
    total(env, 4)
    total(env, 2)
    assert calls == [2, 3, 4, 2]

    @sy.recent(("a",))
    def sneaky(q):
        return q.c

    with pytest.raises(AttributeError, match="c"):
        sneaky(env)


positive = st.floats(1e-3, 1e4, allow_nan=False, allow_infinity=False)


@st.composite
def positive_values(draw):
    lo = draw(positive)
    return Value(lo, lo * (1 + draw(st.floats(0, 0.1))), lo)


@settings(max_examples=100, deadline=None)
@given(st.lists(positive_values(), min_size=7, max_size=7), st.sampled_from([0, 1]))
def test_sadegh_split_kept_is_the_split_recomputed(parts, which):
    from verify.theorems import sadegh_split as sadegh

    names = ("lambda_p", "b1", "b3", "beta1", "c_split", "d_split", "Q12")
    env = Quantities(dict(zip(names, parts, strict=True)))
    split = (sadegh._dccl_split, sadegh._hrcl_split)[which]
    kept = split(env)
    fresh = split.__wrapped__(sy.Inputs(env, sadegh._SPLIT_INPUTS))
    assert {k: bits(v) for k, v in kept.items()} == {k: bits(v) for k, v in fresh.items()}
    assert split(Quantities(env)) is kept
    term = sadegh._velocity_term(env)
    assert bits(term) == bits(sadegh._velocity_term.__wrapped__(env))


def test_kept_numbers_are_the_numbers_evaluated_afresh():
    env = Quantities()
    for number in (sp.Integer(2), sp.Rational(1, 3), sp.Rational(1, 10), sp.Float(0.1)):
        kept = sy.evaluate(number, env)
        fresh = Value.exact(float(number)) if number.is_Float else Value.of_exact(number)
        assert bits(kept) == bits(fresh) and sy.evaluate(number, env) is kept
    # the Float 0.1 is its binary value, not the Rational 1/10 kept before it
    assert sy.evaluate(sp.Float(0.1), env).known != sp.Rational(1, 10)
