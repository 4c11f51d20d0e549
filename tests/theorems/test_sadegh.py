"""Sadegh et al.: the audit's reproducers of false verdicts, and the conditions' thresholds."""

from __future__ import annotations

import math
from decimal import Decimal

import pytest

from verify.theorems import catalogue
from verify.theorems.sadegh import PAPER
from verify.theorems.sadegh_split import _BACK_OFF, _HRCL_THETA

SADEGH = [t.id for t in catalogue() if t.paper == PAPER]


def test_negative_definite_matrix_has_no_positive_lambda_v(recheck_sadegh):
    # F_v1 - dt K_L / 2 is about -5e4 I here: a positive sigma_min, a negative eigenvalue
    r = recheck_sadegh("hrcl", gains={"F_v": 5e4, "sigma_n": 15, "K_L": 1e7})
    v = r.verdicts
    assert v["lambda_v_positive"] == "fails" and r.verdict == "fails"
    assert r.quantities["lambda_v_sup"].hi < -1e4


def test_bundled_hrcl_lambda_v_is_an_eigenvalue(recheck_sadegh):
    r = recheck_sadegh("hrcl")
    # no split exists (F_v = 40): lambda_v is not reported as a positive number
    assert not r.quantities["lambda_v"].lo > 0
    assert r.verdicts["lambda_v_positive"] == "fails"


@pytest.mark.parametrize("theorem", SADEGH)
def test_unmodelled_disturbance_fails_the_unperturbed_hypotheses(recheck_sadegh, theorem):
    r = recheck_sadegh(
        theorem,
        gains={"F_v": 43100, "sigma_n": 15},
        disturbance={"kind": "tayebi", "amplitude": 1000},
        case={"law_parameters": "true"},
    )
    hypothesis = "w_d_zero" if theorem == "dccl" else "d_u_zero"
    assert r.verdicts[hypothesis] == "fails" and r.verdict == "fails"


def test_dccl_with_nominal_parameters_of_an_interval_fails_w_d(recheck_sadegh):
    r = recheck_sadegh("dccl", gains={"F_v": 30000, "sigma_n": 15})
    assert r.verdicts["w_d_zero"] == "fails"
    detail = next(a.detail for a in r.assumptions if a.id == "w_d_zero")
    assert "me in [" in detail and "law_parameters" in detail


@pytest.mark.parametrize("f_v", [22500, 30000, 43100])
def test_certified_split_is_not_undecided(recheck_sadegh, f_v):
    """The audit's sigma_n = 15, lambda_p = 2, F_v in 22 500 - 43 100: a split of the derived
    reading of Q12 exists (the printed reading's is the test below)."""
    r = recheck_sadegh(
        "dccl", "derived", gains={"F_v": f_v, "sigma_n": 15}, case={"law_parameters": "true"}
    )
    assert r.verdict == "holds", r.verdicts
    q = r.quantities
    assert q["qbar_11"].lo > 0 and q["qbar_schur"].lo > 0 and q["rate"].lo > 0


def test_hrcl_split_nearly_maximises_lambda_v(recheck_sadegh):
    r = recheck_sadegh("hrcl", gains={"F_v": 43100, "sigma_n": 15}, case={"law_parameters": "true"})
    q = r.quantities
    assert r.verdicts["lambda_v_positive"] == "holds" and r.verdict == "holds"
    # lambda_v at the split against the supremum over the splits at the same (unfavourable) ends
    # of the constants: lambda_min(F_v - dt K_L / 2) - beta2 (velocity term + Q12^2 / a)
    c = recheck_sadegh.constants
    velocity = 2 + (4 * q["b1"].hi + q["b3"].hi) / (4 * c["beta1"].lower)
    a = 2 - q["c_split"].hi
    sup = (43100 - 0.01 * 40 / 2) - c["beta2"].upper * (velocity + (q["Q12"] ** 2).hi / a)
    assert 0 < q["lambda_v"].lo <= q["lambda_v"].hi <= q["lambda_v_sup"].hi
    # lambdabar_p = theta a and the back-off cost a share of order theta of it
    assert 0 <= sup - q["lambda_v"].lo < 2 * (_HRCL_THETA + _BACK_OFF) * sup


def test_hrcl_rho_is_a_time_and_r_w_euclidean(recheck_sadegh):
    r = recheck_sadegh("hrcl", gains={"F_v": 43100, "sigma_n": 15}, case={"law_parameters": "true"})
    q, c = r.quantities, recheck_sadegh.constants
    lam_v = q["lambda_v"].est
    assert q["rho"].est == pytest.approx(max(c["beta2"].estimate / lam_v, 1 / 2), rel=1e-12)
    widths = [c[f"w_r_max_{i}"].upper - c[f"w_r_min_{i}"].lower + 0.1 for i in (1, 2)]
    assert q["r_w"].hi >= math.hypot(*widths) * (1 - 1e-12)
    assert q["r_w"].lo <= math.hypot(*widths) * (1 + 1e-12)


def _threshold_f_v(recheck, sigma_n=15):
    """Ends of the F_v threshold of split_exists at the favourable and unfavourable constants:
    beta2 (lambda_p + (4 b1 + b3)/(4 beta1) + Q12^2/a)."""
    r = recheck("dccl", gains={"F_v": 40000, "sigma_n": sigma_n}, case={"law_parameters": "true"})
    q = r.quantities
    lam = 2.0
    a = (lam - q["c_split"].hi, lam - q["c_split"].lo)
    beta1, beta2 = recheck.constants["beta1"], recheck.constants["beta2"]
    b1, b3, q12 = q["b1"], q["b3"], q["Q12"]
    favourable = beta2.lower * (lam + (4 * b1.lo + b3.lo) / (4 * beta1.upper) + q12.lo**2 / a[1])
    unfavourable = beta2.upper * (lam + (4 * b1.hi + b3.hi) / (4 * beta1.lower) + q12.hi**2 / a[0])
    return favourable, unfavourable


def test_split_exists_threshold(recheck_sadegh):
    favourable, unfavourable = _threshold_f_v(recheck_sadegh)
    below = favourable * (1 - 1e-9)
    r = recheck_sadegh("dccl", gains={"F_v": below, "sigma_n": 15})
    assert r.verdicts["split_exists"] in ("fails", "undecided")
    above = unfavourable * (1 + 1e-2)
    r = recheck_sadegh("dccl", gains={"F_v": above, "sigma_n": 15})
    assert r.verdicts["split_exists"] == "holds"


def test_sigma_n_threshold(recheck_sadegh):
    r = recheck_sadegh("dccl", gains={"F_v": 40000, "sigma_n": 15})
    b3 = r.quantities["b3"]
    for sigma_n, allowed in (
        (3 * b3.lo * (1 - 1e-9), ("fails", "undecided")),
        (3 * b3.hi * (1 + 1e-2), ("holds",)),
    ):
        r = recheck_sadegh("dccl", gains={"F_v": 40000, "sigma_n": sigma_n})
        assert r.verdicts["sigma_n"] in allowed, sigma_n


@pytest.mark.parametrize(
    ("dt", "expected"),
    # a decimal is the rational it writes; the binary float 0.01 is not 1/100
    [(Decimal("0.01"), "holds"), (Decimal("0.007"), "fails"), (0.01, "fails")],
)
def test_t_multiple_of_dt_is_exact(recheck_sadegh, dt, expected):
    r = recheck_sadegh("hrcl", gains={"dt": dt})
    assert r.verdicts["T_multiple_of_dt"] == expected


@pytest.mark.parametrize(
    ("gain", "value", "condition"),
    [
        ("F_v", -1, "F_v_pd"),
        ("F_p", 0, "F_p_pd"),
        ("sigma_n", 0, "sigma_n_positive"),
        ("K_L", [[1, 2], [2, 1]], "K_L_pd"),
        ("delta", -0.1, "delta_positive"),
    ],
)
def test_gains_violating_the_law_fail_as_conditions(recheck_sadegh, gain, value, condition):
    r = recheck_sadegh("rcl", gains={gain: value})
    v = r.verdicts
    assert v[condition] == "fails" and r.verdict == "fails"


def test_tiny_positive_gain_is_positive(recheck_sadegh):
    r = recheck_sadegh("rcl", gains={"delta": 1e-300})
    assert r.verdicts["delta_positive"] == "holds"


def _velocity_loop(recheck, sign):
    """(lambda_p + (4 b1 + b3)/(4 beta1) + Q12^2 / a) beta2 at the favourable (sign -1) or
    unfavourable (sign 1) ends: the F_v2 the least admissible split needs."""
    q = recheck("hrcl", gains={"F_v": 40000, "sigma_n": 15}).quantities
    c = recheck.constants
    pick = (lambda v: v.hi) if sign > 0 else (lambda v: v.lo)
    beta1 = c["beta1"].lower if sign > 0 else c["beta1"].upper
    beta2 = c["beta2"].upper if sign > 0 else c["beta2"].lower
    a = 2 - (q["c_split"].hi if sign > 0 else q["c_split"].lo)
    q12 = (q["Q12"] ** 2).hi if sign > 0 else (q["Q12"] ** 2).lo
    return beta2 * (2 + (4 * pick(q["b1"]) + pick(q["b3"])) / (4 * beta1) + q12 / a)


def test_lambda_v_threshold(recheck_sadegh):
    # lambda_min(F_v - dt K_L / 2) = F_v - 0.2 for F_v a multiple of I, K_L = 40, dt = 0.01
    below = (0.2 + _velocity_loop(recheck_sadegh, -1)) * (1 - 1e-9)
    above = (0.2 + _velocity_loop(recheck_sadegh, 1)) * (1 + 1e-2)
    law = {"law_parameters": "true"}
    r = recheck_sadegh("hrcl", gains={"F_v": below, "sigma_n": 15}, case=law)
    assert r.verdicts["lambda_v_positive"] in ("fails", "undecided")
    r = recheck_sadegh("hrcl", gains={"F_v": above, "sigma_n": 15}, case=law)
    assert r.verdicts["lambda_v_positive"] == r.verdicts["F_v1_positive"] == "holds"
    assert r.verdict == "holds"


def test_split_a_positive_fails_for_a_slow_position_loop(recheck_sadegh):
    # c = lambda_p b3 / (4 sigmabar_p^2) -> k_c / (4 lambdahat_m^2) (about 0.15) as F_p -> 0, so
    # lambda_p = 0.01 leaves a = lambda_p - c < 0, lambda_p = 2 does not
    r = recheck_sadegh("dccl", gains={"F_p": Decimal("1e-6"), "lambda_p": Decimal("0.01")})
    assert r.verdicts["split_a_positive"] == "fails"
    assert recheck_sadegh("dccl").verdicts["split_a_positive"] == "holds"


def test_q12_is_declared_once_with_its_two_readings():
    # (3.21) prints b2 / (2 sigmabar_p lambda_m) + lambda_m lambda_p^2 / (2 sigmabar_p)
    # (lambdabar_m^2 / lambda_m^2 - 1): with lambda_m^2 = beta1, lambdabar_m^2 = beta2
    import sympy as sp

    from verify.theorems import get_theorem

    b2, lam, beta1, beta2 = 3, 2, sp.Rational(1, 8), 7
    sbp = sp.sqrt(35)
    values = {"b2": b2, "lambda_p": lam, "beta1": beta1, "beta2": beta2, "sigma_bar_p2": 35}
    printed = b2 / (2 * sbp * sp.sqrt(beta1)) + sp.sqrt(beta1) * lam**2 / (2 * sbp) * (
        beta2 / beta1 - 1
    )
    half = (b2 + lam**2 * (beta2 - beta1) / 2) / (2 * sp.sqrt(beta1) * sbp)

    def at(q):
        return sp.nsimplify(q.expr.subs({s: values[s.name] for s in q.expr.free_symbols}))

    for theorem in SADEGH:
        t = get_theorem(theorem)
        q12 = {r: next(q for q in t.under(r).quantities if q.id == "Q12") for r in t.readings}
        assert set(q12) == {"printed", "derived"} and t.read_as == "printed"
        assert sp.simplify(at(q12["printed"]) - printed) == 0
        # the derived reading halves the lambda_p^2 (beta2 - beta1) term: weaker
        assert sp.simplify(at(q12["derived"]) - half) == 0 and half < printed


@pytest.mark.parametrize("theorem", ["dcal", "rcl", "hrcl"])
def test_issue_example_in_both_readings(recheck_sadegh, theorem):
    """sadegh-scara at F_v = 23 000 I, sigma_n = 15: the derived Q12 certifies a split; the
    printed one does not (the low end of d - Q12^2 / a is negative at the constants' gaps)."""
    gains = {"F_v": 23000, "sigma_n": 15}
    printed = recheck_sadegh(theorem, gains=gains)
    derived = recheck_sadegh(theorem, "derived", gains=gains)
    assert printed.theorem.read_as == "printed" and derived.theorem.read_as == "derived"
    assert printed.verdict == "undecided" and derived.verdict == "holds"
    assert printed.readings == {"printed": "undecided", "derived": "holds"}
    assert derived.readings == {"derived": "holds", "printed": "undecided"}
    split = {c.id: c for c in printed.conditions}["split_exists"]
    assert split.verdict == "undecided" and split.margin.lo < 0
    assert split.readings == {"printed": "undecided", "derived": "holds"}
    data = printed.to_json()
    assert data["reading_of_record"] == "printed"
    assert data["verdicts_by_reading"] == {"printed": "undecided", "derived": "holds"}
    by_id = {c["id"]: c for c in data["conditions"]}
    assert by_id["split_exists"]["readings"] == {"printed": "undecided", "derived": "holds"}
    # a condition the readings agree on carries no readings
    assert "readings" not in by_id["sigma_n"]


def test_readings_that_agree_show_one_verdict(recheck_sadegh):
    r = recheck_sadegh("dcal")
    assert r.verdict == "fails" and r.readings == {}
    assert r.to_json()["verdicts_by_reading"] == {}
