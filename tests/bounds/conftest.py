"""Fixtures for the bounds tests: models built directly, bundled models, a flint referee.

The test suite runs with ``--import-mode=importlib``, so shared helpers are
offered as fixtures rather than as an importable module.
"""

from __future__ import annotations

import functools

import flint
import numpy as np
import pytest
import sympy as sp

from verify.model import load_model
from verify.model.symbolic import Joint, Parameter, RobotModel

PLANAR_VALUES = {
    "m1": sp.Integer(1),
    "m2": sp.Integer(1),
    "l1": sp.Rational(1, 2),
    "lc1": sp.Rational(1, 4),
    "lc2": sp.Rational(1, 4),
    "I1": sp.Rational(1, 10),
    "I2": sp.Rational(1, 10),
    "g": sp.Rational(981, 100),
}


def _joints(n: int) -> tuple[Joint, ...]:
    return tuple(
        Joint(f"q{i + 1}", f"qd{i + 1}", "revolute", -3.141592653589793, 3.141592653589793)
        for i in range(n)
    )


def planar_arm(intervals: dict[str, tuple[sp.Rational, sp.Rational]] | None = None) -> RobotModel:
    """The two-link planar arm of Tayebi's Sec. 4, with exact parameters (optionally intervals)."""
    intervals = intervals or {}
    parameters = tuple(
        Parameter(name, value, *intervals.get(name, (value, value)))
        for name, value in PLANAR_VALUES.items()
    )
    s = {name: sp.Symbol(name, real=True) for name in PLANAR_VALUES}
    q1, q2, qd1, qd2 = sp.symbols("q1 q2 qd1 qd2", real=True)
    m1, m2, l1, lc1, lc2, i1, i2, g = (
        s[k] for k in ("m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g")
    )
    m11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + i1 + i2
    m12 = m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + i2
    m22 = m2 * lc2**2 + i2
    h = -m2 * l1 * lc2 * sp.sin(q2)
    return RobotModel(
        name="planar-test",
        title="two-link planar arm",
        source="tests",
        form="closed",
        joints=_joints(2),
        parameters=parameters,
        q=(q1, q2),
        qd=(qd1, qd2),
        M=sp.ImmutableMatrix([[m11, m12], [m12, m22]]),
        C=sp.ImmutableMatrix([[h * qd2, h * qd1 + h * qd2], [-h * qd1, 0]]),
        G=sp.ImmutableMatrix(
            [
                (m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
                m2 * lc2 * g * sp.cos(q1 + q2),
            ]
        ),
    )


# -- python-flint referee ----------------------------------------------------------------


def flint_eval(expr: sp.Expr, env: dict[sp.Symbol, flint.arb]) -> flint.arb:
    """Ball enclosure of a sympy expression, evaluated independently of verify.bounds."""
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Rational:
        return flint.arb(flint.fmpq(int(expr.p), int(expr.q)))
    if expr.is_Float:
        exact = sp.Rational(expr)
        return flint.arb(flint.fmpq(int(exact.p), int(exact.q)))
    if expr is sp.pi:
        return flint.arb.pi()
    if expr.is_Add:
        total = flint.arb(0)
        for a in expr.args:
            total += flint_eval(a, env)
        return total
    if expr.is_Mul:
        product = flint.arb(1)
        for a in expr.args:
            product *= flint_eval(a, env)
        return product
    if expr.is_Pow:
        base = flint_eval(expr.args[0], env)
        exponent = expr.args[1]
        if exponent.q == 2:
            base = base.sqrt()
        power = base ** abs(int(exponent.p))
        return 1 / power if exponent.p < 0 else power
    functions = {sp.sin: "sin", sp.cos: "cos", sp.exp: "exp", sp.tan: "tan"}
    name = functions.get(type(expr))
    if name is not None:
        return getattr(flint_eval(expr.args[0], env), name)()
    if isinstance(expr, sp.Abs):
        return abs(flint_eval(expr.args[0], env))
    if isinstance(expr, sp.sign | sp.DiracDelta):
        # Only where the argument's sign is certain (DiracDelta then vanishes).
        arg = flint_eval(expr.args[0], env)
        if not (arg > 0 or arg < 0):
            raise ValueError("sign of a ball containing zero")
        if isinstance(expr, sp.DiracDelta):
            return flint.arb(0)
        return flint.arb(1 if arg > 0 else -1)
    raise NotImplementedError(type(expr).__name__)


@pytest.fixture(scope="session")
def planar():
    """Factory of the planar arm: ``planar(intervals=None)``."""
    return planar_arm


@pytest.fixture(scope="session")
def puma():
    """PUMA 560, three joints: M and G of ``models/puma560-3.toml``, C the Christoffel matrix.

    Read from the model file (the one place the printed entries are written),
    not typed again here; the file's C as printed is replaced, so the
    constants that depend on C are those of a C consistent with M.
    """
    return load_model("puma560-3").christoffel_variant()


@pytest.fixture(scope="session")
def puma_constants(puma):
    """All constants of the directly built PUMA model, computed once for the session."""
    from verify.bounds import compute_constants

    return compute_constants(puma, tol=1e-3)


@pytest.fixture(scope="session")
def referee():
    """``referee(expr, env)``: flint ball of a sympy expression at ball-valued symbols."""
    return flint_eval


@pytest.fixture(scope="session")
def loaded():
    """A bundled model by name, each loaded once (a loader error fails the test)."""
    return functools.cache(load_model)


# -- referees of the dynamics: the constants as functions to search ------------------------


def _unit(w: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(w)
    return w / norm if norm > 0 else np.eye(len(w))[0]


def _constant_objectives(ref) -> dict:
    """Each constant as (sign, function of the search vector, search dimension).

    ``ref`` has ``n`` and ``M(q)``, ``dM(q)`` (``dM[j] = dM/dq_j``), ``C(q, v)``,
    ``G(q)``, ``dG(q)``; unit vectors are searched through their unnormalised
    coordinates ``x[n:]``.
    """
    n = ref.n

    def norm2(a):
        return float(np.linalg.norm(a, 2))

    return {
        "beta1": (-1, lambda x: float(np.linalg.eigvalsh(ref.M(x))[0]), n),
        "beta2": (1, lambda x: float(np.linalg.eigvalsh(ref.M(x))[-1]), n),
        "l_m": (
            1,
            lambda x: norm2(sum(u * d for u, d in zip(_unit(x[n:]), ref.dM(x[:n]), strict=True))),
            2 * n,
        ),
        "g_m": (1, lambda x: norm2(ref.dG(x)), n),
        "l_g": (1, lambda x: float(np.linalg.norm(ref.G(x))), n),
        "k_c": (1, lambda x: norm2(ref.C(x[:n], _unit(x[n:]))), 2 * n),
    }


@pytest.fixture(scope="session")
def constant_objectives():
    """Function turning a referee's dynamics into the constants' search objectives."""
    return _constant_objectives
