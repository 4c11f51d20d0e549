"""Branch and bound on problems whose answers are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.optimize import minimize_scalar

from verify.bounds import (
    k_c,
    max_eigenvalue,
    maximize_expression,
    min_eigenvalue,
    unit_combination_norm,
)

q, p = sp.symbols("q p", real=True)
FULL = (-math.pi, math.pi)


@pytest.mark.parametrize(("a", "b"), [(3, -4), (1, 0), (sp.Rational(1, 7), sp.Rational(5, 3))])
def test_sup_of_a_cos_plus_b_sin(a, b) -> None:
    expr = a * sp.cos(q) + b * sp.sin(q)
    bound = maximize_expression(expr, {q: FULL}, absolute=True, tol=1e-9)
    exact = math.hypot(float(a), float(b))
    assert bound.lower <= exact <= bound.upper
    assert bound.gap <= 1e-9 and bound.stopped_by == "tolerance"
    assert math.isclose(abs(float(expr.subs(q, bound.witness["q"]))), exact, rel_tol=1e-9)


def test_two_by_two_family_eigenvalues() -> None:
    """[[a + b cos q, c], [c, a - b cos q]] has eigenvalues a +- sqrt(b^2 cos^2 q + c^2)."""
    a, b, c = sp.Rational(2), sp.Rational(3, 2), sp.Rational(1, 2)
    family = sp.Matrix([[a + b * sp.cos(q), c], [c, a - b * sp.cos(q)]])
    radius = math.sqrt(float(b**2 + c**2))
    top = max_eigenvalue(family, {q: FULL}, tol=1e-8)
    bottom = min_eigenvalue(family, {q: FULL}, tol=1e-8)
    assert top.lower <= 2 + radius <= top.upper and top.gap <= 1e-8
    assert bottom.lower <= 2 - radius <= bottom.upper and bottom.gap <= 1e-8
    # Restricted to [pi/3, pi/2], cos q in [0, 1/2]: the largest value is at q = pi/3.
    part = max_eigenvalue(family, {q: (math.pi / 3, math.pi / 2)}, tol=1e-8)
    exact = 2 + math.sqrt(2.25 * 0.25 + 0.25)
    assert part.lower <= exact <= part.upper


def test_parameters_as_box_variables() -> None:
    """sup over q and p in [1, 2] of p cos q + p^2 sin q is sqrt(2^2 + 4^2)."""
    bound = maximize_expression(p * sp.cos(q) + p**2 * sp.sin(q), {q: FULL, p: (1.0, 2.0)})
    assert bound.lower <= math.sqrt(20) <= bound.upper and bound.gap <= 1e-3
    assert bound.witness["p"] == pytest.approx(2.0)


def test_lipschitz_constant_symmetric_family() -> None:
    """M = [[cos q1, sin q2], [sin q2, cos q1]]: sum u_j dM/dq_j has eigenvalues
    -u1 sin q1 +- u2 cos q2, so the constant is sup |u1| + |u2| = sqrt(2)."""
    q1, q2 = sp.symbols("q1 q2", real=True)
    m = sp.Matrix([[sp.cos(q1), sp.sin(q2)], [sp.sin(q2), sp.cos(q1)]])
    parts = [m.diff(q1), m.diff(q2)]
    bound = unit_combination_norm(parts, {q1: FULL, q2: FULL}, tol=1e-5)
    assert bound.lower <= math.sqrt(2) <= bound.upper and bound.gap <= 1e-5
    assert "sphere" in bound.method
    u = np.array([bound.witness["u[1]"], bound.witness["u[2]"]])
    assert np.linalg.norm(u) == pytest.approx(1.0)
    assert np.abs(u) == pytest.approx([math.sqrt(0.5)] * 2, abs=1e-3)


def test_lipschitz_constant_three_symmetric_matrices() -> None:
    """A1 = diag(1, -1), A2 = [[0, 1], [1, 0]], A3 = cos q I: the combination has
    eigenvalues u3 cos q +- sqrt(u1^2 + u2^2), norm at most |u3| + sqrt(1 - u3^2) = sqrt(2)."""
    parts = [
        sp.Matrix([[1, 0], [0, -1]]),
        sp.Matrix([[0, 1], [1, 0]]),
        sp.cos(q) * sp.eye(2),
    ]
    # The maximisers form curves (any direction of (u1, u2)), so a modest tolerance.
    bound = unit_combination_norm(parts, {q: FULL}, tol=1e-3)
    assert bound.lower <= math.sqrt(2) <= bound.upper and bound.gap <= 1e-3
    assert "sphere" in bound.method and "hemisphere" not in bound.method
    assert abs(bound.witness["u[3]"]) == pytest.approx(math.sqrt(0.5), abs=1e-3)


def test_unit_combination_norm_nonsymmetric_family() -> None:
    """A1 = [[1, 1], [0, 0]], A2 = cos q [[0, 0], [1, 1]]: the combination is the rank-one
    (u1, u2 cos q)^T (1, 1), of norm sqrt(2) sqrt(u1^2 + u2^2 cos^2 q) <= sqrt(2)."""
    parts = [sp.Matrix([[1, 1], [0, 0]]), sp.cos(q) * sp.Matrix([[0, 0], [1, 1]])]
    bound = unit_combination_norm(parts, {q: FULL}, tol=1e-6)
    assert bound.lower <= math.sqrt(2) <= bound.upper and bound.gap <= 1e-6
    assert "hemisphere" in bound.method


def test_single_and_zero_matrices() -> None:
    reflection = sp.Matrix([[sp.cos(q), sp.sin(q)], [sp.sin(q), -sp.cos(q)]])
    one = unit_combination_norm([reflection.diff(q), sp.zeros(2, 2)], {q: FULL}, tol=1e-6)
    assert one.lower <= 1.0 <= one.upper  # the derivative is again a reflection
    assert one.witness["u[2]"] == 0.0
    zero = unit_combination_norm([sp.zeros(2, 2)], {q: FULL})
    assert zero.lower == zero.upper == 0.0


def test_planar_coriolis_norm_against_a_fine_grid(planar) -> None:
    """k_c of the planar arm: ||C(q, v)|| = |h(q)| ||N(v)||, a one-dimensional sup in v."""
    bound = k_c(planar(), tol=1e-6)

    def norm(t: float) -> float:
        v1, v2 = math.cos(t), math.sin(t)
        return np.linalg.norm(np.array([[v2, v1 + v2], [-v1, 0.0]]), 2)

    grid = max(norm(t) for t in np.linspace(0, math.pi, 20001))
    best = minimize_scalar(
        lambda t: -norm(t), bounds=(0, math.pi), method="bounded", options={"xatol": 1e-12}
    )
    exact = 0.125 * max(grid, -best.fun)
    assert bound.lower <= exact <= bound.upper and bound.gap <= 1e-6


def test_one_call_forms_are_their_builders_solved() -> None:
    """Each one-call form is :func:`solve` of its builder's problem, with solve's defaults."""
    from verify.bounds.problem import (
        eigenvalue_problem,
        expression_problem,
        solve,
        unit_combination_problem,
    )

    family = sp.Matrix([[2 + sp.cos(q), p * sp.sin(q)], [p * sp.sin(q), 2 - sp.cos(q)]])
    box = {q: FULL, p: (1.0, 2.0)}
    parts = [family.diff(q), family.diff(p)]
    pairs = [
        (maximize_expression(p * sp.cos(q), box), expression_problem(p * sp.cos(q), box)),
        (max_eigenvalue(family, box), eigenvalue_problem(family, box, largest=True)),
        (min_eigenvalue(family, box), eigenvalue_problem(family, box, largest=False)),
        (unit_combination_norm(parts, box), unit_combination_problem(parts, box)),
    ]
    for bound, problem in pairs:
        unnamed = dict(bound.to_json(timings=False), name=problem.name)
        assert unnamed == solve(problem).to_json(timings=False)
    assert pairs[1][0].name == "lambda_max" and pairs[2][0].name == "lambda_min"
    # the options reach solve: they change the bound, as they change solve's
    tight = maximize_expression(p * sp.cos(q), box, tol=1e-9, budget=50)
    alone = solve(expression_problem(p * sp.cos(q), box), tol=1e-9, budget=50)
    assert tight.to_json(timings=False) == alone.to_json(timings=False)
    assert tight.to_json(timings=False) != pairs[0][0].to_json(timings=False)
