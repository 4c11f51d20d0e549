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


# -- what narrows a bracket: measured on the bound's own history (issue 28) -------------------


def _budget_bound(history, seconds=10.0) -> Bound:
    boxes, lower, upper = history[-1]
    return Bound(
        "beta1",
        Value(lower, upper, upper),
        stopped_by="budget",
        boxes=boxes,
        seconds=seconds,
        history=tuple(history),
    )


def test_a_budget_that_will_not_close_the_gap_says_so_with_the_numbers():
    """The UR5's beta1 was advised "a larger --budget" although 40,000 boxes moved its lower
    end only from -259 to -55.7: at that rate the gap reaches 1e-3 after ~1e16 boxes."""
    bound = _budget_bound([(256, -400.0, 1.2), (4096, -259.0, 1.2), (40000, -55.7, 1.2)])
    text = bound.refinement(1e-3)
    assert "stopped by its budget after 40,000 boxes" in text
    assert "from 4,096 to 40,000 boxes its bracket went from [-259, 1.2] to [-55.7, 1.2]" in text
    assert "a larger --budget will not close it at the observed rate" in text
    assert "--budget 4" not in text  # no budget is suggested


def test_a_gap_that_does_not_narrow_is_not_promised_to():
    bound = _budget_bound([(256, -3.0, 1.0), (1024, -3.0, 1.0), (2048, -3.0, 1.0)])
    text = bound.refinement(1e-3)
    assert "not narrowing (4 -> 4): a larger --budget will not close it" in text


def test_a_narrowing_gap_gives_the_extrapolated_budget_and_time_not_a_promise():
    # gap 0.1 at 1,000 boxes, 0.025 at 2,000: gap ~ boxes^-2, so 1e-3 at 10,000 boxes
    bound = _budget_bound([(1000, 0.9, 1.0), (2000, 0.975, 1.0)], seconds=4.0)
    text = bound.refinement(1e-3)
    assert "its relative gap 0.1 -> 0.025" in text
    assert "after about 10,000 boxes (--budget 10000, about 20 s at this run's rate" in text
    assert "an extrapolation, not a promise" in text


def test_other_stops_say_what_narrows_them():
    formula = Bound("k_g", Value(1.0, 2.0, 1.5), stopped_by="formula")
    assert "neither --tol nor --budget" in formula.refinement(1e-3)
    reached = Bound("k_g", Value(1.0, 1.0001, 1.0), stopped_by="tolerance")
    assert "a smaller --tol narrows it" in reached.refinement(1e-3)


def test_the_history_goes_through_the_cache_exactly(disk):
    bound = _budget_bound([(256, -0.1, 1.0), (769, 0.5, 0.75), (1025, 0.625, 0.7)])
    assert through_cache(bound).history == bound.history


def test_the_branch_and_bound_history_is_nested_and_doubles():
    """Every kept bracket encloses the next (each is certified), the boxes at least double
    between kept points but the last, and the last is the bound's own bracket."""
    from verify.bounds.constants import compute_constants
    from verify.bounds.envelope import Envelope
    from verify.model import load_model

    model = load_model("planar2")
    bound = compute_constants(model, Envelope.from_model(model), ["g_m"], budget=3000)["g_m"]
    history = bound.history
    assert len(history) >= 2 and history[-1] == (bound.boxes, bound.lower, bound.upper)
    for (b0, lo0, hi0), (b1, lo1, hi1) in itertools.pairwise(history):
        assert lo0 <= lo1 <= hi1 <= hi0 and b1 > b0
    assert all(b1 >= 2 * b0 for (b0, _, _), (b1, _, _) in itertools.pairwise(history[:-1]))
