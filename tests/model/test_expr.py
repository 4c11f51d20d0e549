"""The whitelisting expression parser."""

from __future__ import annotations

import os

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.errors import InputError
from verify.model.expr import parse_expression

q1, q2, m = sp.symbols("q1 q2 m", real=True)
NAMES = {"q1": q1, "q2": q2, "m": m}


def parse(text):
    return parse_expression(text, NAMES, file="f.toml", field="closed_form.M[1,1]")


def test_arithmetic_and_functions():
    expr = parse("-m*(q1 + 2)**2 / 4 + sin(q1)*cos(q2) - sqrt(abs(q2)) + exp(tan(q1)) + sign(q2)")
    expected = (
        -m * (q1 + 2) ** 2 / 4
        + sp.sin(q1) * sp.cos(q2)
        - sp.sqrt(sp.Abs(q2))
        + sp.exp(sp.tan(q1))
        + sp.sign(q2)
    )
    assert sp.simplify(expr - expected) == 0


def test_decimals_are_exact_rationals():
    assert parse("2.57") == sp.Rational(257, 100)
    assert parse("7.44e-1") == sp.Rational(744, 1000)
    assert parse("0.30*q1") == sp.Rational(3, 10) * q1
    assert parse(0.1) == sp.Rational(1, 10)
    assert parse("pi/2") == sp.pi / 2


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("__import__('os').system('touch pwned')", "attribute access '.system'"),
        ("__import__('os')", "call of '__import__'"),
        ("__builtins__", "dunder"),
        ("().__class__.__bases__", "attribute"),
        ("lambda: 0", "lambda"),
        ("open('f')", "call of 'open'"),
        ("q1.real", "attribute"),
        ("q1[0]", "subscript"),
        ("'abc'", "string"),
        ("x + 1", "undeclared name 'x'"),
        ("eval('1')", "call of 'eval'"),
        ("sin(q1, q2)", "exactly one"),
        ("sin(x=q1)", "exactly one"),
        ("sin", "must be called"),
        ("9**9**9**9", "exponent"),
        ("q1**q2", "numeric constants"),
        ("q1 // 2", "FloorDiv"),
        ("q1 if q1 else q2", "IfExp"),
        ("[q1]", "List"),
        ("q1 < q2", "Compare"),
        ("1/0", "division by zero"),
        ("", "empty"),
        ("q1 +", "syntax error"),
        ("(" * 300 + "q1" + ")" * 300, "nested"),
        ("True", "bool"),
        ("1j", "complex"),
        ("f'{q1}'", "JoinedStr"),
        ("1" * 60, "digits"),
    ],
)
def test_hostile_or_unknown_input_is_rejected(text, reason, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as info:
        parse(text)
    message = str(info.value)
    assert message.startswith("f.toml: closed_form.M[1,1]: ")
    assert reason in message
    # nothing ran: the hostile strings would have created a file here
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("value", [float("nan"), float("inf"), True, None, [1], {"a": 1}])
def test_non_expression_values_are_rejected(value):
    with pytest.raises(InputError):
        parse(value)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=60))
def test_arbitrary_text_never_escapes_as_another_exception(text):
    try:
        result = parse(text)
    except InputError:
        return
    assert isinstance(result, sp.Expr)
    assert result.free_symbols <= {q1, q2, m}
