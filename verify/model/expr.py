"""Whitelisting parser from expression text to sympy.

Model and case files are data.  Their expressions are read with Python's
``ast`` module, which only *parses* (it never runs the text), and the tree
is walked here node by node: anything that is not on the whitelist below is
rejected with the file, the field and the reason.  No text ever reaches
``eval``, ``exec``, ``sympify`` or ``parse_expr``.

Whitelist
---------
* numbers: integer and decimal literals, read exactly (``2.57`` is the
  rational 257/100, so the rounded coefficients of a paper cancel exactly);
* names declared by the caller (joints, velocities, parameters,
  abbreviations, ``t`` in trajectories) and the constant ``pi``;
* ``+ - * / **``, unary ``-`` and ``+``, parentheses;
* calls of ``sin cos tan exp sqrt abs sign`` with exactly one argument.

Exponents must be numeric constants of modest size, so that a hostile
``9**9**9**9`` cannot make sympy build a gigantic integer.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from fractions import Fraction

import sympy as sp

from verify.errors import InputError

__all__ = ["FUNCTIONS", "MAX_EXPONENT", "MAX_LENGTH", "parse_expression"]

FUNCTIONS: dict[str, sp.Function] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "sqrt": sp.sqrt,
    "abs": sp.Abs,
    "sign": sp.sign,
}
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}
MAX_LENGTH = 20_000
MAX_EXPONENT = 64
MAX_LITERAL_DIGITS = 40
MAX_DEPTH = 200

_BINOPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}


def parse_expression(
    text: object,
    names: Mapping[str, sp.Expr],
    *,
    file: str,
    field: str,
) -> sp.Expr:
    """Parse one expression of a model or case file into sympy.

    Parameters
    ----------
    text : object
        The value read from the file: a string, or an int/float literal.
    names : mapping of str to sympy expression
        The names the expression may use and what each stands for (a symbol
        or an already-parsed abbreviation).
    file, field : str
        Where the text came from, for error messages.

    Returns
    -------
    sympy.Expr
        The parsed expression.

    Raises
    ------
    InputError
        If the text is not a number or string, is too long, does not parse,
        or uses anything outside the whitelist.
    """
    if isinstance(text, bool):
        raise InputError(file, field, "expected an expression, got a boolean")
    if isinstance(text, int):
        return sp.Integer(text)
    if isinstance(text, float):
        if text != text or text in (float("inf"), float("-inf")):
            raise InputError(file, field, f"number {text!r} is not finite")
        exact = Fraction(repr(text))
        return sp.Rational(exact.numerator, exact.denominator)
    if not isinstance(text, str):
        raise InputError(file, field, f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise InputError(file, field, f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise InputError(file, field, "empty expression")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise InputError(file, field, f"syntax error in {text!r}: {exc.msg}") from None
    except (RecursionError, MemoryError, ValueError):
        raise InputError(file, field, "expression is nested too deeply to parse") from None
    return _Walker(text.strip(), names, file, field).visit(tree.body, 0)


class _Walker:
    def __init__(self, source: str, names: Mapping[str, sp.Expr], file: str, field: str):
        self.source = source
        self.names = names
        self.file = file
        self.field = field

    def fail(self, reason: str) -> InputError:
        return InputError(self.file, self.field, reason)

    def visit(self, node: ast.AST, depth: int) -> sp.Expr:
        if depth > MAX_DEPTH:
            raise self.fail("expression is nested too deeply")
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.UnaryOp):
            operand = self.visit(node.operand, depth + 1)
            if isinstance(node.op, ast.USub):
                return -operand
            if isinstance(node.op, ast.UAdd):
                return operand
            raise self.fail(f"operator {type(node.op).__name__} is not allowed")
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, ast.Pow):
                return self.power(node, depth)
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise self.fail(f"operator {type(node.op).__name__} is not allowed")
            left = self.visit(node.left, depth + 1)
            right = self.visit(node.right, depth + 1)
            if isinstance(node.op, ast.Div) and right == 0:
                raise self.fail("division by zero")
            return op(left, right)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        if isinstance(node, ast.Attribute):
            raise self.fail(f"attribute access '.{node.attr}' is not allowed")
        if isinstance(node, ast.Subscript):
            raise self.fail("subscripts are not allowed")
        if isinstance(node, ast.Lambda):
            raise self.fail("lambda is not allowed")
        raise self.fail(f"{type(node).__name__} is not allowed in an expression")

    def number(self, node: ast.Constant) -> sp.Expr:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            kind = "string" if isinstance(value, str | bytes) else type(value).__name__
            raise self.fail(f"{kind} literal {value!r} is not allowed")
        literal = ast.get_source_segment(self.source, node) or repr(value)
        digits = sum(ch.isdigit() for ch in literal)
        if digits > MAX_LITERAL_DIGITS:
            raise self.fail(f"number literal with more than {MAX_LITERAL_DIGITS} digits")
        if isinstance(value, float) and (value != value or abs(value) == float("inf")):
            raise self.fail(f"number {literal} is not finite")
        try:
            exact = Fraction(literal.replace("_", ""))
        except ValueError:
            raise self.fail(f"unsupported number literal {literal!r}") from None
        return sp.Rational(exact.numerator, exact.denominator)

    def name(self, ident: str) -> sp.Expr:
        if ident.startswith("__"):
            raise self.fail(f"dunder name {ident!r} is not allowed")
        if ident in self.names:
            return self.names[ident]
        if ident in CONSTANTS:
            return CONSTANTS[ident]
        if ident in FUNCTIONS:
            raise self.fail(f"function {ident!r} must be called with one argument")
        known = ", ".join(sorted(self.names)) or "none"
        raise self.fail(f"undeclared name {ident!r} (declared: {known})")

    def power(self, node: ast.BinOp, depth: int) -> sp.Expr:
        base = self.visit(node.left, depth + 1)
        exponent = self.visit(node.right, depth + 1)
        if not exponent.is_number or not exponent.is_real:
            raise self.fail("exponents must be numeric constants")
        if abs(float(exponent)) > MAX_EXPONENT:
            raise self.fail(f"exponent {exponent} exceeds {MAX_EXPONENT} in absolute value")
        if base == 0 and exponent.is_negative:
            raise self.fail("zero raised to a negative power")
        return base**exponent

    def call(self, node: ast.Call, depth: int) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise self.fail(f"attribute access '.{node.func.attr}' is not allowed")
            raise self.fail("only calls of whitelisted functions by name are allowed")
        ident = node.func.id
        if ident not in FUNCTIONS:
            allowed = " ".join(FUNCTIONS)
            raise self.fail(f"call of {ident!r} is not allowed (allowed: {allowed})")
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise self.fail(f"{ident}() takes exactly one positional argument")
        return FUNCTIONS[ident](self.visit(node.args[0], depth + 1))
