"""verify.theorems.atoms: one definition per node kind, one traversal, the order stated once."""

from __future__ import annotations

from typing import Any

import pytest
import sympy as sp

from verify.theorems import symbolic as sy
from verify.theorems.atoms import Arithmetic, Declared, definition, interpret
from verify.theorems.values import Value


class _Trace(Arithmetic):
    """An interpretation that writes down the operations the definitions ask for."""

    exact_negation = True

    def __init__(self) -> None:
        self.steps: list[str] = []

    def _step(self, text: str) -> str:
        self.steps.append(text)
        return f"({text})"

    def symbol(self, node: sp.Symbol) -> str:
        return node.name

    def number(self, node: sp.Number) -> str:
        return str(node)

    def one(self) -> str:
        return "1"

    def add(self, a: str, b: str) -> str:
        return self._step(f"{a} + {b}")

    def mul(self, a: str, b: str) -> str:
        return self._step(f"{a} * {b}")

    def div(self, a: str, b: str) -> str:
        return self._step(f"{a} / {b}")

    def negate(self, a: str) -> str:
        return self._step(f"-{a}")

    def power(self, base: str, k: sp.Rational) -> str:
        return self._step(f"{base} ** {k}")

    def maximum(self, a: str, b: str) -> str:
        return self._step(f"max({a}, {b})")

    def minimum(self, a: str, b: str) -> str:
        return self._step(f"min({a}, {b})")

    def matrix(self, node: sp.Basic) -> str:
        return str(node)

    def unsupported(self, node: sp.Basic) -> Exception:
        return ValueError(f"no meaning for {node}")


def test_the_order_of_operations_is_the_definitions():
    a, b, c, d = (sy.scalar(n) for n in "abcd")
    expr = -(a * b) / c**2 + sp.Max(a, b, d)
    assert expr.args == (sp.Mul(-1, a, b, c**-2), sp.Max(a, b, d))
    trace = _Trace()
    interpret(expr, trace)
    # a product: its numerator left to right, each divisor in turn (c twice, not c**2),
    # the -1 an exact negation last; a sum and a Max left to right
    assert trace.steps == [
        "a * b",
        "(a * b) / c",
        "((a * b) / c) / c",
        "-(((a * b) / c) / c)",
        "max(a, b)",
        "max((max(a, b)), d)",
        "(-(((a * b) / c) / c)) + (max((max(a, b)), d))",
    ]


def test_every_declared_function_is_its_own_definition():
    for f in (sy.lambda_min, sy.lambda_max, sy.definiteness, sy.multiple_gap):
        assert definition(f(sy.matrix("A"), sy.matrix("B"), 1)) is f
    assert definition(sy.scalar("x") + 1) is definition(sy.scalar("y") + 2)
    assert definition(sp.sin(sy.scalar("x"))) is None


def test_a_new_function_is_read_by_every_interpretation_it_defines():
    class twice(Declared):
        @staticmethod
        def exact(it: Any, x: sp.Expr) -> Any:
            return Value.of_exact(2 * x)

    class Env(dict):
        pass

    env = Env(k=Value.exact(3))
    assert sy.evaluate(twice(sy.scalar("k")) + 1, env).known == 7
    # a function without an exact meaning is refused with the evaluation's own error, which
    # the guarded evaluation turns into the undefined interval

    class opaque(Declared):
        pass

    with pytest.raises(ValueError, match="no evaluation for opaque"):
        sy.evaluate(opaque(sy.scalar("k")), env)
    assert sy.guarded(lambda: sy.evaluate(opaque(sy.scalar("k")), env)).lo == float("-inf")


def test_a_node_without_a_definition_is_refused_by_the_interpretation():
    with pytest.raises(ValueError, match="no meaning for sin"):
        interpret(sp.sin(sy.scalar("x")), _Trace())


class _Matrices(dict):
    """An environment with one exact matrix gain K."""

    def m(self, name: str) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix([[2, 1], [1, 3]])


def test_matrix_sums_and_products_take_the_identity_size_from_their_terms():
    k = sy.matrix("K")
    env = _Matrices(c=Value.exact(2))
    # (I - K/2) and 2 I + c K: the identity sized by K, the factors exact
    expr = sy.lambda_max(sy.IDENTITY - k / 2) + sy.lambda_min(2 * sy.IDENTITY + sy.scalar("c") * k)
    value = sy.evaluate(expr, env)
    expected = (1 - (5 - sp.sqrt(5)) / 4) + (2 + (5 - sp.sqrt(5)))
    assert sp.simplify(value.known - expected) == 0
    with pytest.raises(ValueError, match="an identity alone has no size"):
        sy.evaluate(sy.lambda_min(2 * sy.IDENTITY), env)
