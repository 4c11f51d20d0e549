"""Value arithmetic on finite ends in floats: the same ends as the numpy primitives, bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from verify.bounds import interval as ia
from verify.bounds.value import Value

# every finite double, subnormals and the largest ones included (sums and products overflow)
doubles = st.floats(allow_nan=False, allow_infinity=False)
ends = st.one_of(doubles, st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1e308, -1e308, 1.0]))


@st.composite
def intervals(draw):
    lo, hi = sorted((draw(ends), draw(ends)))
    return Value(lo, hi, lo)


def bits(lo: float, hi: float) -> tuple:
    return type(lo), type(hi), struct.pack("<dd", lo, hi)


def primitive(operation, *values: Value) -> tuple:
    """The ends the numpy primitive gives (as Value computed them before the float path)."""
    with np.errstate(all="ignore"):
        lo, hi = ia.sanitize(
            operation(
                *((np.asarray(v.lo, dtype=float), np.asarray(v.hi, dtype=float)) for v in values)
            )
        )
    return float(lo), float(hi)


@settings(max_examples=2000, deadline=None)
@given(intervals(), intervals())
@example(Value(-0.0, 0.0, 0.0), Value(-1.0, -0.0, -1.0))
@example(Value(1e308, 1e308, 1e308), Value(1e308, 1e308, 1e308))
@example(Value(-1e308, 1e308, 0.0), Value(5e-324, 5e-324, 5e-324))
def test_float_ends_are_the_primitives_ends(a, b):
    for result, operation in ((a + b, ia.add), (a - b, ia.sub), (a * b, ia.mul), (a / b, ia.div)):
        assert bits(result.lo, result.hi) == bits(*primitive(operation, a, b)), operation.__name__
    square = a**2
    assert bits(square.lo, square.hi) == bits(*primitive(ia.sqr, a))
    root = a.sqrt()
    clipped = Value(max(a.lo, 0.0), a.hi, a.est)
    assert bits(root.lo, root.hi) == bits(*primitive(ia.sqrt, clipped))


def test_infinite_and_nan_ends_stay_with_the_primitives():
    unbounded = Value(-math.inf, math.inf, math.nan)
    one = Value(1.0, 2.0, 1.5)
    assert (unbounded + one).lo == -math.inf and (one / Value(-1.0, 1.0, 0.0)).hi == math.inf
    assert (Value(math.nan, 1.0, 0.5) * one).lo == -math.inf
