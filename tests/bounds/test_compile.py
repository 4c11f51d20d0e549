"""Interval tapes against python-flint: values and derivatives at points inside the boxes."""

from __future__ import annotations

import flint
import numpy as np
import pytest
import sympy as sp

from verify.bounds.compile import Tape, hessian_pairs
from verify.errors import ComputationError

flint.ctx.prec = 200
x, y, z = sp.symbols("x y z", real=True)

EXPRESSIONS = [
    sp.Rational(257, 100) + sp.Rational(138, 100) * sp.cos(y) ** 2 + 0.3 * sp.sin(y) * sp.sin(z),
    sp.sin(x + y) * sp.cos(z) - sp.Rational(1, 3) * x**3 + sp.pi * y,
    sp.exp(-(x**2)) * sp.sqrt(y**2 + 1) + 1 / (z**2 + 2),
    sp.Abs(sp.sin(x)) + sp.sign(y) * z**4 + sp.tan(z / 4),
    (x * y - sp.cos(z)) ** 5,
]


def _boxes(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-2.5, 2.5, (n, 3))
    half = 10.0 ** rng.uniform(-6, 0.3, (n, 3))
    return centre - half, centre + half


def _check(lo: float, hi: float, ball: flint.arb) -> bool:
    return bool(flint.arb(lo) <= ball) and bool(ball <= flint.arb(hi))


@pytest.mark.parametrize("index", range(len(EXPRESSIONS)))
def test_tape_encloses_values_and_derivatives(index: int, referee) -> None:
    expr = EXPRESSIONS[index]
    variables = [x, y, z]
    tape = Tape([expr], variables)
    lo, hi = _boxes(60, index)
    jets = tape.enclose(lo, hi, order=2)
    gradient = [sp.diff(expr, v) for v in variables]
    rows, cols = hessian_pairs(3)
    hessian = [sp.diff(expr, variables[j], variables[k]) for j, k in zip(rows, cols, strict=True)]
    rng = np.random.default_rng(index)
    for i in range(lo.shape[0]):
        for _ in range(3):
            point = lo[i] + rng.random(3) * (hi[i] - lo[i])
            env = {v: flint.arb(float(p)) for v, p in zip(variables, point, strict=True)}
            pairs = [(jets.value, 0, expr)]
            pairs += [(jets.gradient, j, g) for j, g in enumerate(gradient)]
            pairs += [(jets.hessian, p, h) for p, h in enumerate(hessian)]
            for (enc_lo, enc_hi), k, exact in pairs:
                lo_ik, hi_ik = (
                    enc_lo[i, 0, k] if enc_lo.ndim == 3 else enc_lo[i, k],
                    (enc_hi[i, 0, k] if enc_hi.ndim == 3 else enc_hi[i, k]),
                )
                if np.isfinite(lo_ik) or np.isfinite(hi_ik):
                    assert _check(float(lo_ik), float(hi_ik), referee(exact, env)), (exact, i)


def test_orders_agree_on_values_and_floats_match() -> None:
    tape = Tape(EXPRESSIONS[:3], [x, y, z])
    lo, hi = _boxes(50, 9)
    v0 = tape.enclose(lo, hi).value
    v2 = tape.enclose(lo, hi, order=2).value
    assert np.array_equal(v0[0], v2[0]) and np.array_equal(v0[1], v2[1])
    floats = tape.floats(lo)
    point = tape.enclose(lo, lo).value
    assert np.all(point[0] <= floats) and np.all(floats <= point[1])
    assert np.all(point[1] - point[0] <= 1e-12 * (1 + np.abs(floats)))


def test_gradient_over_a_degenerate_direction_is_exact_zero() -> None:
    tape = Tape([sp.cos(y)], [x, y])
    jets = tape.enclose(np.array([[0.0, 0.1]]), np.array([[1.0, 0.2]]), order=2)
    assert jets.gradient[0][0, 0, 0] == 0.0 and jets.gradient[1][0, 0, 0] == 0.0
    assert jets.hessian[0][0, 0, 0] == 0.0  # d2/dx2


def test_shared_subexpressions_are_computed_once(puma) -> None:
    model = puma
    entries = [model.M[i, j] for i in range(3) for j in range(i, 3)]
    tape = Tape(entries, model.q[1:])
    separate = sum(Tape([e], model.q[1:]).n_operations for e in entries)
    assert tape.n_operations < separate


def test_abs_and_sign_have_no_derivative_across_zero() -> None:
    tape = Tape([sp.Abs(x), sp.sign(x)], [x])
    jets = tape.enclose(np.array([[-1.0], [0.5]]), np.array([[1.0], [2.0]]), order=1)
    assert jets.gradient[0][0, 0, 0] == -np.inf and jets.gradient[1][0, 1, 0] == np.inf
    assert jets.gradient[0][1, 0, 0] <= 1.0 <= jets.gradient[1][1, 0, 0]
    assert jets.gradient[1][1, 0, 0] - jets.gradient[0][1, 0, 0] < 1e-15
    assert jets.gradient[0][1, 1, 0] <= 0.0 <= jets.gradient[1][1, 1, 0]


def test_unknown_symbols_and_functions_are_rejected() -> None:
    with pytest.raises(ComputationError, match="no range"):
        Tape([x + y], [x])
    with pytest.raises(ComputationError, match="no interval enclosure"):
        Tape([sp.log(x)], [x])
    with pytest.raises(ComputationError, match="power"):
        Tape([x ** sp.Rational(1, 3)], [x])
