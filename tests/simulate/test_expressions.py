"""The sympy-to-CasADi walker against sympy itself."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from verify.errors import ComputationError
from verify.model.workspace import ModelData, sample_states
from verify.simulate.expressions import matrix_to_casadi, to_casadi
from verify.simulate.plant import spd_solve


@pytest.mark.parametrize("name", ["puma560-3", "planar2", "scara2"])
def test_model_matrices_match_sympy(bundled, name):
    model = bundled(name)
    data = ModelData(model)
    q = ca.SX.sym("q", model.n)
    qd = ca.SX.sym("qd", model.n)
    symbols = {s: q[i] for i, s in enumerate(model.q)} | {s: qd[i] for i, s in enumerate(model.qd)}
    M, C, G = model.at_nominal()
    f = ca.Function("f", [q, qd], [matrix_to_casadi(m, symbols) for m in (M, C, G)])
    qs, qds = sample_states(model, 50, seed=3, velocity=5.0)
    for qi, qdi in zip(qs, qds, strict=True):
        m, c, g = (np.asarray(v) for v in f(qi, qdi))
        np.testing.assert_allclose(m, data.M(qi), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(c, data.C(qi, qdi), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g.ravel(), data.G(qi), rtol=1e-12, atol=1e-12)


def test_functions_and_sums():
    x, y = sp.symbols("x y", real=True)
    expr = sp.sin(x + y + sp.pi / 3) * sp.cos(2 * x - y) + sp.exp(-(x**2)) / (1 + y**2)
    expr += sp.Abs(x) * sp.sign(y) + sp.tan(x / 3) + sp.sqrt(1 + x**2) + sp.Rational(3, 7)
    sx, sy = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [sx, sy], [to_casadi(expr, {x: sx, y: sy})])
    g = sp.lambdify((x, y), expr, modules="numpy")
    rng = np.random.default_rng(11)
    for a, b in rng.uniform(-2, 2, size=(20, 2)):
        assert float(f(a, b)) == pytest.approx(g(a, b), rel=1e-13, abs=1e-13)


def test_unsupported_nodes_are_refused():
    x = sp.Symbol("x", real=True)
    with pytest.raises(ComputationError, match="log"):
        to_casadi(sp.log(x), {x: ca.SX.sym("x")})
    with pytest.raises(ComputationError, match="no value"):
        to_casadi(x + sp.Symbol("z"), {x: ca.SX.sym("x")})


def test_ldlt_solve():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(3, 3))
    A = a @ a.T + 3 * np.eye(3)
    b = rng.normal(size=3)
    x = np.asarray(ca.evalf(spd_solve(ca.SX(A), ca.SX(b)))).ravel()
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12)
