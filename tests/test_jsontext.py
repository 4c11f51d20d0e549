"""Standard JSON: no NaN or Infinity tokens, whatever the result holds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from verify.cli import main
from verify.jsontext import dumps, number, plain


def strict_loads(text: str):
    """json.loads refusing the non-standard constants, as RFC 8259 parsers do."""

    def refuse(token: str):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    ("x", "spelled"),
    [(math.inf, "inf"), (-math.inf, "-inf"), (math.nan, "nan"), (np.float64("-inf"), "-inf")],
)
def test_non_finite_numbers_are_spelled(x, spelled):
    assert number(x) == spelled
    assert strict_loads(dumps({"x": x})) == {"x": spelled}


def test_numpy_values_become_plain():
    data = plain({1: np.array([1.5, np.inf]), "n": np.int64(3), "b": np.bool_(True)})
    assert data == {"1": [1.5, "inf"], "n": 3, "b": True}
    assert type(data["n"]) is int


def test_what_default_converts_is_made_plain_too():
    class Opaque:
        pass

    assert strict_loads(dumps([Opaque()], default=lambda obj: [math.nan])) == [["nan"]]


@given(
    st.recursive(
        st.floats() | st.integers() | st.booleans() | st.none() | st.text(),
        lambda inner: st.lists(inner) | st.dictionaries(st.text(), inner),
        max_leaves=20,
    )
)
def test_any_data_is_standard_json_and_finite_numbers_round_trip(value):
    back = strict_loads(dumps(value))

    def same(a, b):
        if isinstance(a, float) and not math.isfinite(a):
            return b == number(a)
        if isinstance(a, list):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        if isinstance(a, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        return a == b and type(a) is type(b)

    assert same(value, back)


def test_check_json_of_a_case_with_no_split_is_standard(capsys):
    """sadegh-scara's quantities of a split that does not exist were written as NaN (94 tokens)."""
    code = main(["check", "sadegh-scara", "--json", "--no-timings"])
    out = capsys.readouterr().out
    assert code in (0, 1)
    data = strict_loads(out)
    assert "nan" in json.dumps(data) or "inf" in json.dumps(data)
