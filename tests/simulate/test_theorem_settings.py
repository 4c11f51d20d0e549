"""RCL and HRCL set their law as Theorems 5.1 and 6.1 do, or say they are outside them.

HRCL: F_v1 = F_v - F_v2_scale I (3.24), lambda_v the smallest *eigenvalue*
of the symmetric F_v1 - dt K_L / 2 (6.13; a negative definite matrix has a
positive smallest singular value), kappa_p = lambdabar_p / lambda_v,
eps = dw_d / lambda_v (6.15).  RCL and HRCL: the projection (5.6) uses the
certified outer ends of w_r's componentwise bounds.  Scheme-level tests use
explicit constants (fast, deterministic); one test takes them from the
checker, as ``verify simulate`` does.
"""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest

import verify.check
from verify.bounds import Bound
from verify.bounds.envelope import Envelope
from verify.simulate import constants as constants_module
from verify.simulate import simulate
from verify.simulate.constants import hrcl_split, model_constants, w_r_names
from verify.simulate.plant import Plant
from verify.simulate.schemes import make_scheme, required_constants
from verify.theorems.core import Value

CASE = "sadegh-scara"

# w_r of sadegh-scara spans about [-112.7, 98.8] x [-24.4, 44.1] N m; these ends contain it.
ENDS = {"w_r_min_1": -120.0, "w_r_max_1": 105.0, "w_r_min_2": -30.0, "w_r_max_2": 50.0}


def _with_gain(case, name: str, value):
    return dataclasses.replace(case, gains=dict(case.gains) | {name: np.array(value)})


def _scheme(case, constants, scheme="hrcl"):
    plant = Plant.from_case(case, 0.05)
    times = np.linspace(0.0, case.trajectory.T, round(case.trajectory.T / 1e-3) + 1)
    return make_scheme(case, scheme, plant, times, constants)


@pytest.fixture(scope="module")
def scara(case, sampled_constants):
    return case(CASE), sampled_constants(CASE)


def test_hrcl_takes_the_split_and_lambda_v_as_the_theorem_computes_them(scara):
    case, sampled = scara
    theorem = {"F_v2_scale": 20.0, "lambda_p_tilde": 0.5, "dw_d": 6.0} | ENDS
    law = _scheme(case, sampled | theorem)
    np.testing.assert_array_equal(law.F_v1, 20.0 * np.eye(2))  # F_v = 40 I
    # F_v1 - dt K_L / 2 = (20 - 0.01 * 40 / 2) I
    assert law.lambda_v == pytest.approx(19.8, rel=1e-15)
    assert law.kappa_p == pytest.approx(1.5 / 19.8, rel=1e-15)
    assert law.eps == pytest.approx(6.0 / 19.8, rel=1e-15)
    settings = law.settings()
    assert settings["theorem"].startswith("the law as Theorem 6.1 sets it")
    assert settings["dead_zone"] == law.eps
    assert settings["projection"].startswith("certified")


def test_lambda_v_is_the_smallest_eigenvalue_not_singular_value(scara):
    """F_v = diag(41, 39), F_v2 = 39.9 I: F_v1 - dt K_L / 2 = diag(0.9, -1.1).

    Its smallest singular value is 0.9, its smallest eigenvalue -1.1: the
    matrix is indefinite, (A.12)-(A.15) fail, and the scheme says so.
    """
    case, sampled = scara
    case = _with_gain(case, "F_v", np.diag([41.0, 39.0]))
    theorem = {"F_v2_scale": 39.9, "lambda_p_tilde": 0.5, "dw_d": 6.0} | ENDS
    law = _scheme(case, sampled | theorem)
    assert law.lambda_v == pytest.approx(-1.1, rel=1e-13)
    assert law.eps is None and law.kappa_p is None
    settings = law.settings()
    assert settings["theorem"].startswith("outside Theorem 6.1")
    assert "lambda_v" in settings["theorem"]
    assert settings["dead_zone"] is None


def test_negative_definite_matrix_gives_negative_lambda_v_and_the_run_says_so(scara):
    """F_v1 - dt K_L / 2 = -0.2148 I (the bundled case's split with F_v1 = -0.0148 I).

    sigma_min would be +0.2148; lambda_v is -0.2148, no positive value of it
    is reported, and the law still runs (without a dead zone) for two periods.
    """
    case, sampled = scara
    theorem = {"F_v2_scale": 40.0148, "lambda_p_tilde": 2.0, "dw_d": 6.0} | ENDS
    law = _scheme(case, sampled | theorem)
    assert law.lambda_v == pytest.approx(-0.2148, rel=1e-12)
    result = simulate(case, 2, constants=sampled | theorem, scheme="hrcl", check=False)
    assert result.finished
    settings = result.settings
    assert settings["lambda_v"] == pytest.approx(-0.2148, rel=1e-12)
    assert settings["theorem"].startswith("outside Theorem 6.1")
    assert "-0.2148" in settings["theorem"]
    assert "lambda_bar_p = 0 is not positive" not in settings["theorem"]  # no dead zone, no test
    numbers = [v for v in settings.values() if isinstance(v, float)]
    assert not any(v == pytest.approx(0.2148, rel=1e-6) for v in numbers)


def test_without_theorem_constants_the_schemes_say_they_are_outside(scara):
    case, sampled = scara
    for scheme, theorem in (("rcl", "Theorem 5.1"), ("hrcl", "Theorem 6.1")):
        law = _scheme(case, sampled, scheme)
        settings = law.settings()
        assert settings["theorem"].startswith(f"outside {theorem}")
        assert "sampled at the nominal parameters" in settings["theorem"]
        np.testing.assert_array_equal(law.w_lower, law.w_fine.min(axis=0))
    hrcl = _scheme(case, sampled)
    assert hrcl.settings()["split"].startswith("limit")
    np.testing.assert_array_equal(hrcl.F_v1, hrcl.F_v)


def test_the_checkers_lambda_v_is_cross_checked(scara):
    case, sampled = scara
    theorem = {"F_v2_scale": 40.0148, "lambda_p_tilde": 2.0, "dw_d": 6.0} | ENDS
    # A singular-value lambda_v ((6.13) as printed; the proof needs lambda_min) misses -0.2148.
    wrong = _scheme(case, sampled | theorem | {"lambda_v_lo": 0.2148, "lambda_v_hi": 0.2148})
    assert "does not contain" in wrong.settings()["theorem"]
    right = _scheme(case, sampled | theorem | {"lambda_v_lo": -0.215, "lambda_v_hi": -0.2147})
    assert "does not contain" not in right.settings()["theorem"]


@pytest.mark.parametrize("scheme", ["rcl", "hrcl"])
def test_projection_bounds_are_the_given_certified_ends(scara, scheme):
    case, sampled = scara
    law = _scheme(case, sampled | ENDS, scheme)
    np.testing.assert_array_equal(law.w_lower, [ENDS["w_r_min_1"], ENDS["w_r_min_2"]])
    np.testing.assert_array_equal(law.w_upper, [ENDS["w_r_max_1"], ENDS["w_r_max_2"]])
    settings = law.settings()
    assert "projection bounds" not in settings["theorem"]  # HRCL: outside for want of a split
    assert settings["projection_lower"] == law.w_lower.tolist()
    assert settings["w_r_lower"] == law.w_fine.min(axis=0).tolist()  # the sampled ones, reported


def test_remark_2_dead_zone_is_beyond_theorem_5_1(scara):
    case, sampled = scara
    plant = Plant.from_case(case, 0.05)
    times = np.linspace(0.0, case.trajectory.T, 3001)
    law = make_scheme(case, "rcl", plant, times, sampled | ENDS, dead_zone=0.05)
    assert law.settings()["theorem"].startswith("outside Theorem 5.1: Remark 2's dead zone")


def test_hrcl_split_reads_f_v2_scale_or_falls_back_to_sigma_v_tilde():
    exact = Value.exact
    named = {"F_v2_scale": exact(12.5), "sigma_v_tilde": exact(3.0), "lambda_p_tilde": exact(1.0)}
    assert hrcl_split(named, 7.8)["F_v2_scale"] == 12.5
    older = {"sigma_v_tilde": exact(3.0), "lambda_p_tilde": exact(1.0)}
    older["lambda_v"] = Value(0.2, 0.3, 0.25)
    assert hrcl_split(older, 7.8) == {
        "F_v2_scale": 3.0 * 7.8,
        "lambda_p_tilde": 1.0,
        "lambda_v_lo": 0.2,
        "lambda_v_hi": 0.3,
    }
    # A non-finite end is left out, so the scheme runs outside the theorem and says so.
    assert "lambda_v_lo" not in hrcl_split({"lambda_v": Value(-np.inf, 1.0, 0.5)}, 7.8)


def _bound(name, lower, upper):
    return Bound(name, Value(lower, upper, 0.5 * (lower + upper)))


def _fake_check(case, envelope, calls):
    """A check_case stand-in returning fixed bounds over ``envelope``, counting its calls."""
    constants = {
        "beta1": _bound("beta1", 0.12, 0.125),
        "beta2": _bound("beta2", 7.8, 8.0),
        "dw_d": _bound("dw_d", 5.4, 6.9),
        "w_r_min_1": _bound("w_r_min_1", -112.8, -112.6),
        "w_r_max_1": _bound("w_r_max_1", 98.8, 98.9),
        "w_r_min_2": _bound("w_r_min_2", -24.4, -24.3),
        "w_r_max_2": _bound("w_r_max_2", 44.0, 44.1),
    }
    quantities = {"sigma_v_tilde": Value.exact(5.0), "lambda_p_tilde": Value.exact(2.0)}

    def check_case(c, *, theorems, reading):
        calls.append(("check_case", tuple(theorems), reading))
        result = types.SimpleNamespace(quantities=quantities)
        return types.SimpleNamespace(constants=constants, envelope=envelope, theorems=[result])

    def case_constants(c, names):
        calls.append(("case_constants", tuple(sorted(names))))
        return constants, envelope, []

    return check_case, case_constants


def _nominal_envelope(case):
    model = case.model
    nominal = {p.name: (p.nominal, p.nominal) for p in model.parameters}
    return Envelope.from_model(model, parameters=nominal, source=str(case.path))


@pytest.mark.parametrize("nominal", [True, False])
def test_model_constants_take_the_outer_ends_and_compute_nothing_twice(scara, monkeypatch, nominal):
    """One check for HRCL; outer ends of w_r; dw_d's upper end; beta1, beta2 reused if they can.

    The check's beta1, beta2 are the simulation's only when its envelope is
    the simulation's (nominal parameters): then nothing is computed again;
    over the case's parameter intervals they are not, and are computed at
    the nominal parameters.
    """
    case, _ = scara
    envelope = _nominal_envelope(case) if nominal else verify.check.envelope_of(case)[0]
    calls = []
    check_case, case_constants = _fake_check(case, envelope, calls)
    monkeypatch.setattr(constants_module, "check_case", check_case)
    monkeypatch.setattr(constants_module, "case_constants", case_constants)
    computed = []
    real = constants_module.compute_constants

    def spy(model, env, names, *args, **kwargs):
        computed.append(tuple(names))
        return real(model, env, names, *args, **kwargs)

    monkeypatch.setattr(constants_module, "compute_constants", spy)
    values = model_constants(case, required_constants(case, "hrcl"), "hrcl")
    assert calls == [("check_case", ("hrcl",), "printed")]  # the reading of record by default
    assert computed == ([] if nominal else [("beta1", "beta2")])
    assert values["w_r_min_1"] == -112.8 and values["w_r_max_1"] == 98.9
    assert values["w_r_min_2"] == -24.4 and values["w_r_max_2"] == 44.1
    assert values["dw_d"] == 6.9
    assert values["F_v2_scale"] == 5.0 * 8.0  # sigma_v_tilde times the upper end of beta2
    assert values["lambda_p_tilde"] == 2.0
    if nominal:
        assert values["beta1"] == 0.5 * (0.12 + 0.125)  # the check's estimate
    calls.clear()
    rcl = model_constants(case, required_constants(case, "rcl"))
    assert calls == [("case_constants", ("w_r",))]
    assert set(rcl) == {"beta1", "beta2", *w_r_names(2)}


@pytest.fixture(scope="module")
def certified(scara):
    """The theorem constants of sadegh-scara from the checker, as verify simulate gets them."""
    case, _ = scara
    return model_constants(case, required_constants(case, "hrcl"), "hrcl")


def test_certified_projection_bounds_contain_the_sampled_nominal_ones(scara, certified):
    case, sampled = scara
    for scheme in ("rcl", "hrcl"):
        law = _scheme(case, sampled | certified, scheme)
        names = [f"w_r_min_{i}" for i in (1, 2)], [f"w_r_max_{i}" for i in (1, 2)]
        np.testing.assert_array_equal(law.w_lower, [certified[k] for k in names[0]])
        np.testing.assert_array_equal(law.w_upper, [certified[k] for k in names[1]])
        assert np.all(law.w_lower <= law.w_fine.min(axis=0))
        assert np.all(law.w_upper >= law.w_fine.max(axis=0))
    hrcl = _scheme(case, sampled | certified)
    # The certified discretisation error bounds the sampled one of the nominal plant.
    assert certified["dw_d"] >= hrcl.discretisation
    if "F_v2_scale" not in certified:
        # F_v = 40 admits no split (3.22): the simulation runs outside the theorem and says so
        assert hrcl.settings()["theorem"].startswith("outside Theorem 6.1")
        return
    expected = case.gains["F_v"] * np.eye(2) - certified["F_v2_scale"] * np.eye(2)
    np.testing.assert_allclose(hrcl.F_v1, expected, rtol=0, atol=0)
    shifted = hrcl.F_v1 - 0.5 * hrcl.dt_L * hrcl.K_L
    assert hrcl.lambda_v == np.linalg.eigvalsh(shifted)[0]
    if hrcl.lambda_v <= 0:
        assert hrcl.settings()["theorem"].startswith("outside Theorem 6.1")


def test_model_constants_come_in_the_order_asked_for(scara, certified):
    # The run's settings (and JSON) list them so, whatever the string hashing of the process.
    case, _ = scara
    assert list(certified) == [n for n in required_constants(case, "hrcl") if n in certified]
