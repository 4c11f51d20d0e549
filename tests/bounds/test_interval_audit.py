"""Audit of every interval primitive at both ends, refereed by python-flint.

Hypothesis draws intervals over the whole float range: tiny, huge, straddling
zero, with infinite ends (an infinite end means "unbounded"), and arguments
that overflow (``exp(710)`` is a finite real above the largest float).  For
points inside the intervals, flint's ball at 300 bits must not lie outside
the enclosure, and an enclosure of NaN-free arguments inside the function's
domain is never NaN, never has a lower end ``+inf`` or an upper end ``-inf``.
A ball that flint cannot make narrow (sin of 1e300) only makes the check
weaker, never a false failure: a miss is reported only when flint proves the
value outside.
"""

from __future__ import annotations

import math

import flint
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify.bounds import elementary
from verify.bounds import interval as ia

flint.ctx.prec = 300
AUDIT = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
MAX = float(np.finfo(float).max)

finite = st.floats(allow_nan=False, allow_infinity=False)
moderate = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
end = st.one_of(finite, moderate, st.sampled_from([0.0, -0.0, math.inf, -math.inf, 709.8, 710.0]))


@st.composite
def intervals(draw, ends=end):
    a, b = sorted([draw(ends), draw(ends)])
    if a == math.inf:
        a = MAX
    if b == -math.inf:
        b = -MAX
    return a, b


def _points(lo: float, hi: float, fractions=(0.0, 0.25, 0.5, 1.0)) -> list[float]:
    """Finite points of [lo, hi] (an infinite end contributes the largest float)."""
    lo_f = max(lo, -MAX)
    hi_f = min(hi, MAX)
    out = []
    for t in fractions:
        x = lo_f + t * (hi_f - lo_f) if math.isfinite(hi_f - lo_f) else (lo_f if t < 0.5 else hi_f)
        out.append(min(max(x, lo_f), hi_f))
    return out


def _check(result, balls, *, name: str) -> None:
    lo, hi = (
        float(np.asarray(result[0]).reshape(-1)[0]),
        float(np.asarray(result[1]).reshape(-1)[0]),
    )
    assert not (math.isnan(lo) or math.isnan(hi)), f"{name}: NaN enclosure [{lo}, {hi}]"
    assert lo != math.inf and hi != -math.inf, f"{name}: impossible end in [{lo}, {hi}]"
    for ball in balls:
        if ball is None:
            continue
        if math.isfinite(lo):
            assert not bool(ball < flint.arb(lo)), f"{name}: {ball} below lower end {lo}"
        if math.isfinite(hi):
            assert not bool(ball > flint.arb(hi)), f"{name}: {ball} above upper end {hi}"


def _pair(a):
    return np.array([a[0]]), np.array([a[1]])


BINARY = {
    "add": (ia.add, lambda x, y: x + y),
    "sub": (ia.sub, lambda x, y: x - y),
    "mul": (ia.mul, lambda x, y: x * y),
    "div": (ia.div, lambda x, y: None if y == 0 else x / y),
}


@pytest.mark.parametrize("name", sorted(BINARY))
@AUDIT
@given(a=intervals(), b=intervals())
def test_binary_primitives_enclose_and_are_never_nan(name, a, b) -> None:
    ours, exact = BINARY[name]
    with np.errstate(all="ignore"):
        result = ours(_pair(a), _pair(b))
    balls = [
        exact(flint.arb(x), flint.arb(y)) if name != "div" or y != 0 else None
        for x in _points(*a)
        for y in _points(*b)
    ]
    _check(result, balls, name=name)


def _exp(x):
    return x.exp()


UNARY = {
    "exp": (ia.exp, _exp, intervals(st.floats(-800.0, 800.0) | end)),
    "sin": (ia.sin, lambda x: x.sin(), intervals()),
    "cos": (ia.cos, lambda x: x.cos(), intervals()),
    "tan": (ia.tan, lambda x: x.tan(), intervals(moderate)),
    "sqr": (ia.sqr, lambda x: x * x, intervals()),
    "abs": (ia.abs_, abs, intervals()),
    "neg": (ia.neg, lambda x: -x, intervals()),
    "cube": (lambda a: ia.pow_int(a, 3), lambda x: x**3, intervals()),
    "fourth": (lambda a: ia.pow_int(a, 4), lambda x: x**4, intervals()),
    "fifth": (lambda a: ia.pow_int(a, 5), lambda x: x**5, intervals()),
    "scale": (lambda a: ia.scale(a, (-2.5, -2.5)), lambda x: x * flint.arb(-2.5), intervals()),
    "scale0": (lambda a: ia.scale(a, (0.0, 0.0)), lambda x: x * 0, intervals()),
    "sqrt": (ia.sqrt, lambda x: x.sqrt(), intervals(st.floats(0.0, MAX) | end)),
}


@pytest.mark.parametrize("name", sorted(UNARY))
@AUDIT
@given(data=st.data())
def test_unary_primitives_enclose_and_are_never_nan(name, data) -> None:
    ours, exact, strategy = UNARY[name]
    a = data.draw(strategy)
    with np.errstate(all="ignore"):
        result = ours(_pair(a))
    if name == "sqrt" and a[0] < 0:
        # undefined on part of the interval: NaN, which sanitize reads as unbounded
        assert np.isnan(result[0]).all() and np.isnan(result[1]).all()
        return
    _check(result, [exact(flint.arb(x)) for x in _points(*a)], name=name)


def test_exp_overflow_keeps_a_finite_lower_end() -> None:
    """Issue 10: exp([710, 710]) was (inf, inf); exp(710) = 2.2e308 is a finite real."""
    lo, hi = ia.exp(_pair((710.0, 710.0)))
    # the overflow is read as "at least the largest float", then widened by twice exp's error
    widened = MAX * (1 - 4 * elementary.EXP_ERROR)
    assert math.isfinite(lo[0]) and lo[0] >= widened and hi[0] == math.inf
    assert bool(flint.arb(710.0).exp() > flint.arb(lo[0]))


def test_rounding_helpers_keep_overflows_finite_on_their_side() -> None:
    assert ia.down(math.inf) == MAX and ia.up(-math.inf) == -MAX
    assert ia.down(-math.inf) == -math.inf and ia.up(math.inf) == math.inf


def test_unbounded_products_and_quotients_are_not_nan() -> None:
    """0 * [1, inf] is 0 (each real times 0), inf / inf the unbounded range of its sign."""
    with np.errstate(all="ignore"):
        product = ia.mul(_pair((0.0, 0.0)), _pair((1.0, math.inf)))
        quotient = ia.div(_pair((1.0, math.inf)), _pair((1.0, math.inf)))
    assert product[0][0] <= 0.0 <= product[1][0] and math.isfinite(product[1][0])
    assert quotient[0][0] <= 0.0 and quotient[1][0] == math.inf


def test_nan_arguments_stay_nan() -> None:
    """Undefined in, undefined out (sanitize later reads NaN as unbounded)."""
    nan = (np.array([math.nan]), np.array([1.0]))
    with np.errstate(all="ignore"):
        for name, f in (("mul", lambda a: ia.mul(a, a)), ("div", lambda a: ia.div(a, a))):
            lo, hi = f(nan)
            assert math.isnan(lo[0]) or lo[0] == -math.inf, name
        lo, hi = ia.scale(nan, (0.0, 0.0))
        assert math.isnan(lo[0]) and math.isnan(hi[0])
