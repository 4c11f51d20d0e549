"""The dynamics constants of the planar arm and the PUMA 560 (three joints)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import sympy as sp

from verify.bounds import (
    CONSTANT_NAMES,
    Bound,
    Envelope,
    beta1,
    beta2,
    compute_constants,
    g_m,
    g_m_paper,
    l_g,
)
from verify.bounds.value import Value
from verify.errors import ComputationError

TOL = 1e-3


def _grid_eigenvalues(model, points: int = 20001) -> np.ndarray:
    """Eigenvalues of the planar arm's M (a function of q2 only) on a fine grid."""
    m = sp.lambdify(model.q[1], model.at_nominal()[0])
    grid = np.linspace(-math.pi, math.pi, points)
    return np.array([np.linalg.eigvalsh(np.array(m(t), dtype=float)) for t in grid])


def test_planar_beta_against_a_fine_grid(planar) -> None:
    model = planar()
    eigenvalues = _grid_eigenvalues(model)
    low, high = eigenvalues[:, 0].min(), eigenvalues[:, -1].max()
    b1, b2 = beta1(model), beta2(model)
    # The grid contains q2 = 0 and +-pi, where these extrema are attained.
    assert b1.lower <= low <= b1.upper + 1e-12 and b1.gap <= TOL
    assert b2.lower - 1e-12 <= high <= b2.upper and b2.gap <= TOL
    assert b1.witness["q2"] == pytest.approx(0.0, abs=1e-6)


def test_planar_constants_reach_the_tolerance(planar) -> None:
    results = compute_constants(planar(), tol=TOL)
    assert set(results) == set(CONSTANT_NAMES)
    for bound in results.values():
        assert bound.stopped_by == "tolerance" and bound.gap <= TOL
        assert bound.lower <= bound.estimate <= bound.upper
    # Hand values: sup ||G|| at q = 0 is g sqrt((m1 lc1 + m2 l1 + m2 lc2)^2 + (m2 lc2)^2).
    g = 9.81
    assert results["l_g"].lower <= g * math.hypot(1.0, 0.25) <= results["l_g"].upper
    # The paper's entrywise form bounds the spectral norm.
    assert results["g_m_paper"].upper >= results["g_m"].lower


def test_planar_loaded_model_agrees_with_the_direct_one(planar, loaded) -> None:
    direct = compute_constants(planar(), names=["beta1", "k_c"])
    from_file = compute_constants(loaded("planar2"), names=["beta1", "k_c"])
    for name in direct:
        assert direct[name].lower <= from_file[name].upper
        assert from_file[name].lower <= direct[name].upper


def test_parameter_intervals_enter_as_box_variables(planar) -> None:
    exact = beta2(planar())
    wider = planar({"m2": (sp.Rational(9, 10), sp.Rational(11, 10))})
    bound = beta2(wider)
    assert bound.upper > exact.upper and bound.gap <= TOL
    assert bound.witness["m2"] == pytest.approx(1.1)
    # The same by an envelope override of the exact model.
    envelope = Envelope.from_model(planar(), parameters={"m2": (0.9, 1.1)})
    assert beta2(planar(), envelope).lower <= bound.upper


def test_many_parameter_intervals_bracket_samples(planar) -> None:
    """Seven box variables besides q2: more than the four treated by vertex enumeration."""
    names = ["m1", "m2", "l1", "lc1", "lc2", "I1", "I2"]
    values = {"m1": 1, "m2": 1, "l1": 0.5, "lc1": 0.25, "lc2": 0.25, "I1": 0.1, "I2": 0.1}
    intervals = {
        n: (
            sp.Rational(values[n]) * sp.Rational(9, 10),
            sp.Rational(values[n]) * sp.Rational(11, 10),
        )
        for n in names
    }
    model = planar(intervals)
    b1, b2 = beta1(model, budget=50_000), beta2(model, budget=50_000)
    rng = np.random.default_rng(11)
    symbols = [model.q[1], *(s for s in model.parameter_symbols if s.name in names)]
    m = sp.lambdify(symbols, model.M.xreplace({sp.Symbol("g", real=True): 0}))
    lo = np.array([-math.pi] + [0.9 * values[n] for n in names])
    hi = np.array([math.pi] + [1.1 * values[n] for n in names])
    points = lo + rng.random((10_000, 8)) * (hi - lo)
    eig = np.linalg.eigvalsh(np.array([np.array(m(*x), dtype=float) for x in points]))
    assert b1.lower <= eig[:, 0].min() and b2.upper >= eig[:, -1].max()
    assert b1.lower > 0.0


def test_nonsymmetric_inertia_uses_the_symmetric_part(planar) -> None:
    model = planar()
    skew = sp.ImmutableMatrix([[0, sp.sin(model.q[1])], [-sp.sin(model.q[1]), 0]])
    tilted = dataclasses.replace(model, M=model.M + skew)
    plain, bent = beta1(model, tol=1e-6), beta1(tilted, tol=1e-6)
    assert bent.lower <= plain.upper and plain.lower <= bent.upper


def test_joint_range_override(planar) -> None:
    envelope = Envelope.from_model(planar(), joints={"q2": (0.5, 1.0)})
    eigenvalues = _grid_eigenvalues(planar())
    grid = np.linspace(-math.pi, math.pi, eigenvalues.shape[0])
    inside = (grid >= 0.5) & (grid <= 1.0)
    bound = beta1(planar(), envelope)
    # lambda_min grows with |q2| here, so the infimum is at the edge q2 = 0.5.
    assert bound.lower <= eigenvalues[inside, 0].min()
    assert bound.witness["q2"] == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("source", ["given C", "Christoffel C"])
def test_puma_constants_reach_the_tolerance(source, puma_constants, loaded) -> None:
    if source == "given C":
        results = compute_constants(loaded("puma560-3"), tol=TOL)
    else:
        results = puma_constants
    for name, bound in results.items():
        assert bound.stopped_by == "tolerance", name
        assert bound.gap <= TOL, name
        assert bound.lower <= bound.estimate <= bound.upper
    # M (hence beta and l_m) is common to both sources.
    assert 1.07 < results["beta1"].lower < 1.09
    assert 7.74 < results["beta2"].upper < 7.77


def test_puma_samples_stay_inside_the_brackets(puma, puma_constants) -> None:
    results = puma_constants
    rng = np.random.default_rng(7)
    q = rng.uniform(-math.pi, math.pi, (10_000, 3))
    m = sp.lambdify(puma.q, puma.M)
    g = sp.lambdify(puma.q, puma.G)
    jacobian = sp.lambdify(puma.q, puma.G.jacobian(puma.q))
    eig = np.array([np.linalg.eigvalsh(np.array(m(*x), dtype=float)) for x in q[:2000]])
    gs = np.array([np.linalg.norm(np.array(g(*x), dtype=float)) for x in q])
    js = np.array([np.array(jacobian(*x), dtype=float) for x in q[:2000]])
    assert results["beta1"].lower <= eig[:, 0].min()
    assert results["beta2"].upper >= eig[:, -1].max()
    assert results["l_g"].upper >= gs.max()
    assert results["g_m"].upper >= np.linalg.norm(js, 2, axis=(1, 2)).max()
    assert results["g_m_paper"].upper >= 3 * np.abs(js).max()
    # k_c from random unit velocities (C is linear in qd).
    k_c_bound = results["k_c"]
    c = sp.lambdify((*puma.q, *puma.qd), puma.C)
    v = rng.standard_normal((2000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    norms = [
        np.linalg.norm(np.array(c(*x, *u), dtype=float), 2) for x, u in zip(q, v, strict=False)
    ]
    assert k_c_bound.upper >= max(norms)


def test_progress_reports_and_budget(planar) -> None:
    calls = []
    compute_constants(planar(), names=["g_m"], progress=lambda *a: calls.append(a))
    assert calls and all(name == "g_m" and 0.0 <= f <= 1.0 for name, f, _ in calls)
    assert calls[-1][1] == 1.0
    rushed = g_m(planar(), tol=1e-12, budget=300)
    assert rushed.stopped_by == "budget" and rushed.lower <= rushed.upper


def test_bound_json_is_plain(planar) -> None:
    bound = g_m_paper(planar())
    data = bound.to_json()
    assert json.loads(json.dumps(data)) == data
    assert data["gap"] == bound.gap and data["witness"]["i"] in (1.0, 2.0)
    open_ended = dataclasses.replace(bound, value=Value(bound.lower, math.inf, bound.estimate))
    assert open_ended.to_json()["upper"] == "inf"
    with pytest.raises(ValueError, match="lower"):
        Bound(name="x", value=Value(1.0, 0.0, 0.0))


def test_zero_gravity_gives_exact_zeros(planar) -> None:
    model = planar({"g": (sp.Integer(0), sp.Integer(0))})
    assert l_g(model).upper == 0.0 and g_m(model).upper == 0.0


def test_velocity_nonlinear_coriolis_is_rejected(planar) -> None:
    model = planar()
    quadratic = dataclasses.replace(
        model, C=model.C + sp.ImmutableMatrix([[model.qd[0] ** 2, 0], [0, 0]])
    )
    with pytest.raises(ComputationError, match="linear"):
        compute_constants(quadratic, names=["k_c"])


def test_unknown_constant_name(planar) -> None:
    with pytest.raises(ValueError, match="unknown"):
        compute_constants(planar(), names=["beta3"])
