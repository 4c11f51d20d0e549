"""The sign laws of Tayebi's schemes and the implicit selection that resolves sgn's sliding."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from verify.case import SIGN_LAW_NAMES, load_case
from verify.errors import ArgumentError, InputError
from verify.model.paths import cases_dir
from verify.simulate import simulate
from verify.simulate.plant import Plant, sgn
from verify.simulate.sliding import DEFAULT_SIGN_LAW, SIGN_LAWS, SLIDING_SUBSTEPS, select


def _values(expression, symbol, x) -> np.ndarray:
    return np.asarray(ca.Function("f", [symbol], [expression])(np.asarray(x))).ravel()


def test_sgn_is_the_signum_of_every_element():
    x = ca.SX.sym("x", 3)
    np.testing.assert_array_equal(_values(sgn(x), x, [1.0, -2.0, 0.0]), [1.0, -1.0, 0.0])
    # not the unit vector x / ||x|| (which would give 0.6, 0.8, 0)
    np.testing.assert_array_equal(_values(sgn(x), x, [3.0, 4.0, -1e-300]), [1.0, 1.0, -1.0])


def test_the_default_law_is_the_theorems_sgn():
    assert DEFAULT_SIGN_LAW == "sgn"
    assert tuple(SIGN_LAWS) == SIGN_LAW_NAMES


@pytest.mark.parametrize(
    ("law", "x", "value", "inner"),
    [
        # Remark 7 on the vector: x / max(eps, ||x||)
        ("remark7-vector", [3.0, -4.0], [0.6, -0.8], 5.0),
        ("remark7-vector", [0.01, 0.0], [0.2, 0.0], 0.002),
        # Remark 7 per element: x_i / max(eps, |x_i|)
        ("remark7-elementwise", [3.0, -4.0], [1.0, -1.0], 7.0),
        ("remark7-elementwise", [0.01, 0.3], [0.2, 1.0], 0.302),
    ],
)
def test_remark7_laws_values(case, law, x, value, inner):
    plant = Plant.from_case(case("tayebi-thm3"), 0.05, law)
    e = ca.SX.sym("e", 2)
    f, dot = plant.sign(e, "test")
    np.testing.assert_allclose(_values(f, e, x), value, rtol=1e-15)
    np.testing.assert_allclose(_values(dot, e, x), [inner], rtol=1e-15)
    assert plant.switches == [] and "Remark 7" in plant.smoothed[0]


def test_sgn_law_leaves_a_placeholder_and_the_one_norm(case):
    plant = Plant.from_case(case("tayebi-thm3"), 0.05)
    e = ca.SX.sym("e", 2)
    sigma, dot = plant.sign(e, "test")
    # x^T sgn(x) = ||x||_1, written without the set-valued sign
    np.testing.assert_allclose(_values(dot, e, [1.0, -2.0]), [3.0])
    assert not ca.depends_on(dot, sigma)
    assert len(plant.switches) == 1 and plant.switches[0][0] is sigma
    assert plant.smoothed == []  # eps plays no part in the sgn law


def test_unknown_sign_law_is_refused(case):
    with pytest.raises(ArgumentError) as info:
        simulate(case("tayebi-thm3"), 1, sign="sign", check=False)
    assert info.value.field == "sign" and "remark7-vector" in info.value.reason


def _brute_force(G: np.ndarray, a: np.ndarray) -> np.ndarray:
    """sigma in Sgn(a - G sigma), |sigma| <= 1, by trying every pattern of fixed and free parts."""
    n = len(a)
    found = []
    for pattern in itertools.product((-1.0, 0.0, 1.0), repeat=n):
        free = [i for i in range(n) if pattern[i] == 0.0]
        sigma = np.array(pattern)
        if free:
            fixed = [i for i in range(n) if pattern[i] != 0.0]
            rhs = a[free] - G[np.ix_(free, fixed)] @ sigma[fixed]
            sigma[free] = np.linalg.solve(G[np.ix_(free, free)], rhs)
        e = a - G @ sigma
        ok = all(
            (abs(sigma[i]) <= 1 + 1e-12 and abs(e[i]) <= 1e-10)
            if pattern[i] == 0.0
            else sigma[i] * e[i] >= -1e-12
            for i in range(n)
        )
        if ok:
            found.append(sigma)
    assert found, "no selection: G is not positive definite"
    return found[0]


def test_selection_solves_the_implicit_step_exactly():
    """The projected Gauss-Seidel sweeps and the active-set solve against an exhaustive search."""
    G_sym = ca.SX.sym("G", 3, 3)
    a_sym = ca.SX.sym("a", 3)
    solve = ca.Function("select", [G_sym, a_sym], [select(G_sym, a_sym)])
    rng = np.random.default_rng(25)
    patterns = set()
    for _ in range(200):
        A = rng.normal(size=(3, 3))
        G = A @ A.T + 0.05 * np.eye(3)  # condition numbers up to ~1e3
        a = rng.normal(scale=2.0, size=3)
        got = np.asarray(solve(G, a)).ravel()
        expected = _brute_force(G, a)
        np.testing.assert_allclose(got, expected, atol=1e-9)
        patterns.add(tuple(np.abs(expected) < 1 - 1e-12))
    # sliding on none, some and all of the components was exercised
    assert len(patterns) >= 4


def test_selection_without_attraction_takes_the_predicted_sign():
    G_sym = ca.SX.sym("G", 2, 2)
    a_sym = ca.SX.sym("a", 2)
    solve = ca.Function("select", [G_sym, a_sym], [select(G_sym, a_sym)])
    # c = 0 (the first trial at rest): the selection is irrelevant, and finite
    np.testing.assert_array_equal(np.asarray(solve(np.zeros((2, 2)), [0.0, -1.0])).ravel(), [0, -1])
    np.testing.assert_array_equal(np.asarray(solve(-np.eye(2), [2.0, -3.0])).ravel(), [1, -1])


def test_a_bundled_tayebi_case_runs_and_names_the_theorems_sgn(case, sampled_constants):
    c = case("tayebi-thm3")
    result = simulate(c, 2, constants=sampled_constants("tayebi-thm3"), check=False)
    law = result.settings["sign_law"]
    assert law["name"] == "sgn"
    assert law["law"] == "sgn (Theorem 3, elementwise)"
    assert law["promise"] == "convergence of the tracking error to zero (Theorem 3)"
    assert result.to_json()["sign_law"] == law
    assert result.integrator["eps"] is None  # nothing was smoothed
    assert np.all(result.error_sup()[1] < result.error_sup()[0])


def test_remark7_is_named_with_its_width_and_weaker_promise(case, sampled_constants):
    c = case("tayebi-thm3")
    result = simulate(
        c, 1, constants=sampled_constants("tayebi-thm3"), sign="remark7-vector", check=False
    )
    law = result.settings["sign_law"]
    assert law["law"] == "Remark 7 saturation, eps = 0.05, vector: x / max(eps, ||x||)"
    assert law["promise"].startswith("convergence to a neighbourhood of zero")
    assert "not Theorem 3's convergence" in law["promise"]
    assert result.integrator["eps"] == 0.05


def test_the_sgn_law_converges_as_the_step_shrinks(case, sampled_constants):
    """The implicit selection converges to the fine-step solution, and takes 4 steps at least.

    Measured on tayebi-thm3, two trials, against 256 steps per 1 ms interval:
    position gaps 6.6e-6, 5.9e-6, 7.5e-7 at 4, 8, 16 steps (1 step is raised
    to SLIDING_SUBSTEPS = 4).  How much a step errs at a switch depends on
    where in the step the switch falls, so the gaps fall irregularly, not as
    a power of h.
    """
    c = case("tayebi-thm3")
    constants = sampled_constants("tayebi-thm3")

    def positions(m):
        result = simulate(c, 2, constants=constants, substeps=m, check=False)
        assert list(result.integrator["substeps"]) == [max(m, SLIDING_SUBSTEPS)] * 2
        return np.array([t.signals["q"] for t in result.trials])

    reference = positions(256)
    np.testing.assert_array_equal(positions(1), positions(SLIDING_SUBSTEPS))
    coarse, fine = (np.abs(positions(m) - reference).max() for m in (4, 16))
    assert coarse > 4 * fine  # at least first order over the fourfold refinement
    assert fine < 2e-6


def test_the_sgn_law_converges_to_the_cvodes_reference(case, sampled_constants):
    """The fast path's sgn solution against CVODES on the narrow regularisation (width 1e-6).

    The two are computed independently (the implicit selection of each fixed
    step against a BDF integration of a continuous law), so their agreement
    as the step shrinks is evidence that both approach the sliding solution.
    Measured on tayebi-thm3 (two trials, states): 4.0e-4 and 5.7e-5 at 4 and
    16 steps per 1 ms interval.
    """
    c = case("tayebi-thm3")
    constants = sampled_constants("tayebi-thm3")
    deviations = []
    for m in (4, 16):
        result = simulate(c, 2, constants=constants, substeps=m, cvodes_trials=[1, 2])
        integrator = result.integrator
        assert "regularised as x_i / max(1e-06, |x_i|)" in integrator["cvodes_method"]
        deviations.append(integrator["cvodes_deviation"])
    assert deviations[0] > 4 * deviations[1]
    assert deviations[1] < 1e-4


def test_a_sign_inside_a_torque_dependent_disturbance_is_refused(tmp_path):
    """Bouakrif's revised friction saturates the torque, so sgn would enter non-affinely.

    The implicit selection needs the predicted velocity error affine in the
    sign vector; the run refuses the sgn law with the field to change rather
    than integrate something it cannot resolve, and Remark 7 still runs.
    """
    text = (cases_dir() / "tayebi-thm3.toml").read_text()
    text = text.replace(
        'kind = "tayebi"\namplitude = 1.0\nseed = 2004',
        'kind = "friction"\nc1 = [1, 1]\nc2 = [0.3, 0.3]\nl = 0.1\nK = 1',
    )
    path = tmp_path / "friction.toml"
    path.write_text(text)
    case = load_case(path)
    constants = {"beta": 30.0, "k_c": 1.0, "k_g": 10.0}
    with pytest.raises(InputError) as info:
        simulate(case, 1, constants=constants, check=False)
    assert info.value.file == str(path) and info.value.field == "simulation.sign"
    assert "choose a Remark 7 law" in info.value.reason
    result = simulate(case, 1, constants=constants, sign="remark7-elementwise", check=False)
    assert result.settings["sign_law"]["name"] == "remark7-elementwise"
