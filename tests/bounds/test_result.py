"""A Bound holds its bracket as the interval Value the conditions compute with, and the
constants cache gives that Value back bit for bit."""

from __future__ import annotations

import itertools
import math
import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify.bounds import cached
from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.case import load_case
from verify.check import base_values
from verify.theorems import Value as ConditionValue

_keys = itertools.count()


def same_float(a: float, b: float) -> bool:
    """Equal bit for bit (so -0.0 is not 0.0); NaN matches NaN (JSON keeps no payload)."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return struct.pack("<d", a) == struct.pack("<d", b)


def same_value(a: Value, b: Value) -> bool:
    return (
        type(a) is type(b)
        and all(same_float(x, y) for x, y in ((a.lo, b.lo), (a.hi, b.hi), (a.est, b.est)))
        and a.known is None
        and b.known is None
    )


@pytest.fixture
def disk(tmp_path, monkeypatch):
    """The constants cache on (the suite turns it off), in a fresh folder."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE", raising=False)


def through_cache(bound: Bound) -> Bound:
    """The bound as the disk cache gives it back: computed and written once, then read."""
    parts = {"test": "result round trip", "n": next(_keys)}
    computed = cached.cached_steps(parts, lambda: ({bound.name: bound}, []))[0][bound.name]
    assert computed is bound
    read = cached.cached_steps(parts, lambda: pytest.fail("not read from the cache"))[0]
    assert read[bound.name].source == "cache"
    return read[bound.name]


def test_the_bracket_is_the_value_the_conditions_compute_with():
    bound = Bound("beta1", Value(0.5, 2.0, 1.0), {"q1": 0.0}, "given")
    assert ConditionValue is Value
    assert (bound.lower, bound.upper, bound.estimate) == (0.5, 2.0, 1.0)
    case = load_case("tayebi-thm2")
    values = base_values({"beta1": bound}, case)
    assert values["beta1"] is bound.value, "handed on, not converted"
    # the conditions' arithmetic runs on it as it is: outward-rounded interval products
    product = values["beta1"] * values["T"]
    assert isinstance(product, Value)
    assert (
        product.lo <= 0.5 * float(case.trajectory.T) <= 2.0 * float(case.trajectory.T) <= product.hi
    )


def test_a_bound_refuses_what_is_not_an_interval_of_floats():
    with pytest.raises(TypeError, match="Value"):
        Bound("x", (0.0, 1.0))
    with pytest.raises(ValueError, match="exact"):
        Bound("x", Value.exact(1))
    with pytest.raises(ValueError, match="lower"):
        Bound("x", Value(1.0, 0.0, 0.5))
    with pytest.raises(ValueError, match="lower"):
        Bound("x", Value(math.nan, 1.0, 0.5))


@pytest.mark.parametrize(
    "value",
    [
        Value(-0.0, 0.0, -0.0),
        Value(5e-324, 1.7976931348623157e308, 1.0),
        Value(-math.inf, math.inf, math.nan),
        Value(0.1, 0.30000000000000004, 0.2),
        Value(math.inf, math.inf, math.inf),
    ],
)
def test_the_disk_cache_gives_the_value_back_exactly(disk, value):
    bound = Bound("c", value, {"q1": -0.0}, "m", 0.25, "budget", 3, "why")
    back = through_cache(bound)
    assert same_value(back.value, bound.value)
    assert back.to_json(timings=False) == bound.to_json(timings=False)


ends = st.floats(allow_nan=False)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(a=ends, b=ends, est=st.floats(), stop=st.sampled_from(["tolerance", "budget"]))
def test_cache_round_trip_of_any_bracket(disk, a, b, est, stop):
    lo, hi = min(a, b), max(a, b)
    if a == b:  # keep the sign of each zero as drawn
        lo, hi = a, b
    bound = Bound("k", Value(lo, hi, est), {}, "drawn", 0.0, stop)
    back = through_cache(bound)
    assert same_value(back.value, bound.value)
    assert same_float(back.gap, bound.gap)
