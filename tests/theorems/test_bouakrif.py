"""Bouakrif et al.'s DO-ILC: exact equalities, the thresholds of each condition, an underflow."""

from __future__ import annotations

from decimal import Decimal

import numpy as np
import pytest
import sympy as sp

from verify.case import load_case
from verify.check import check_case

D = Decimal


def test_published_condition_2_holds_with_exact_equality(recheck_bouakrif):
    r = recheck_bouakrif("doilc")
    c = next(c for c in r.conditions if c.id == "kv_sigma_eta")
    # 27 - 25 = 4 / 2 exactly
    assert c.verdict == "holds" and c.tight and c.margin.known == 0
    assert c.margin.lo == c.margin.hi == 0.0 and "exact" in c.note


@pytest.mark.parametrize(
    ("eta", "expected"),
    [
        (D(4), "holds"),
        (D("4.000000000000001"), "fails"),  # 1e-15 above the threshold
        (D("4.000000004"), "fails"),  # 1e-9 relative
        (float(np.nextafter(4.0, 5.0)), "fails"),  # one ulp
        (D("3.96"), "holds"),  # 1e-2 on the passing side
    ],
)
def test_kv_sigma_eta_threshold(recheck_bouakrif, eta, expected):
    r = recheck_bouakrif("doilc", gains={"eta": [eta] * 3})
    assert r.verdicts["kv_sigma_eta"] == expected


def test_audit_reproducer_eta_just_above(recheck_bouakrif):
    # sigma = 30, K_v = 32, eta = 4.000000000001 I: lambda_min(K_v - sigma I) = 2 < eta / 2
    r = recheck_bouakrif(
        "doilc", gains={"sigma": 30, "K_v": 32, "K_p": 960, "eta": D("4.000000000001")}
    )
    v = r.verdicts
    assert v["kv_sigma_eta"] == "fails" and v["kp_sigma_kv"] == "holds"
    margin = next(c for c in r.conditions if c.id == "kv_sigma_eta").margin
    assert margin.known == -sp.Rational(1, 2 * 10**12) and margin.hi < 0


@pytest.mark.parametrize(
    ("k_p", "expected"),
    [(D("0.3"), "holds"), (D("0.30000000000000004"), "fails"), (0.1 * 3, "fails")],
)
def test_kp_sigma_kv_is_an_exact_equality(recheck_bouakrif, k_p, expected):
    # 0.3 = 0.1 * 3 as decimals; the float product 0.1 * 3 is 0.30000000000000004
    r = recheck_bouakrif("doilc", gains={"sigma": D("0.1"), "K_v": 3, "K_p": k_p, "eta": 3})
    assert r.verdicts["kp_sigma_kv"] == expected


def test_eta_mu_kv_is_an_exact_equality(recheck_bouakrif):
    assert recheck_bouakrif("doilc", gains={"eta": [4, 4, 4]}).verdicts["eta_mu_kv"] == "holds"
    r = recheck_bouakrif("doilc", gains={"eta": [4, 4, D("4.000000001")]})
    assert r.verdicts["eta_mu_kv"] == "fails"


def test_sigma_threshold_against_certified_psi(recheck_bouakrif):
    psi = recheck_bouakrif("doilc").quantities["psi"]
    below = float(np.sqrt(2 * psi.lo)) * (1 - 1e-9)
    above = float(np.sqrt(2 * psi.hi)) * (1 + 1e-2)
    assert recheck_bouakrif("doilc", gains={"sigma": below}).verdicts["sigma2_ge_2psi"] in (
        "fails",
        "undecided",
    )
    assert recheck_bouakrif("doilc", gains={"sigma": above}).verdicts["sigma2_ge_2psi"] == "holds"


@pytest.mark.parametrize(
    ("gains", "condition"),
    [
        ({"sigma": 0}, "sigma_positive"),
        ({"K_v": -27}, "K_v_pd"),
        ({"eta": [4, 0, 4]}, "eta_pd"),
        ({"K_p": [[675, 1, 0], [0, 675, 0], [0, 0, 675]]}, "K_p_pd"),
    ],
)
def test_gains_violating_the_law_fail(recheck_bouakrif, gains, condition):
    r = recheck_bouakrif("doilc", gains=gains)
    assert r.verdicts[condition] == "fails"


@pytest.mark.parametrize(
    ("gains", "needle"),
    [
        ({"K_v": [[28, 1, 0], [1, 28, 0], [0, 0, 28]]}, "K_v is not a multiple of I"),
        ({"K_v": [27, 28, 27], "K_p": [675, 700, 675]}, "diagonal entry 2 = 28"),
        ({"K_p": [675, 675, D("675.000000000000001")]}, "K_p is not a multiple of I"),
    ],
)
def test_the_law_takes_scalar_gains(recheck_bouakrif, gains, needle):
    # (13): K_v = k_v I, K_p = k_p I; a symmetric positive definite K_v is not enough
    r = recheck_bouakrif("doilc", gains=gains)
    (form,) = (a for a in r.assumptions if a.id == "gain_form")
    assert form.verdict == "fails" and needle in form.detail
    assert r.verdict == "fails"


def test_the_published_gains_have_the_law_s_form(recheck_bouakrif):
    (form,) = (a for a in recheck_bouakrif("doilc").assumptions if a.id == "gain_form")
    assert form.verdict == "holds" and "K_v = 27 I" in form.detail


MODEL = """
[model]
name = "tiny-inertia"
title = "constant inertia of 1e-160 with gravity"
source = "issue 10: beta1^2 underflows"
form = "closed"

[[joints]]
name = "q1"

[[joints]]
name = "q2"

[closed_form]
M = [["2e-160", "0"], ["0", "1e-160"]]
C = [["0", "0"], ["0", "0"]]
G = ["0.98*sin(q1)", "0"]
"""

CASE = """
[case]
name = "tiny-inertia-doilc"
model = "tiny.toml"
theorems = ["doilc"]

[gains]
sigma = 1
K_v = 3
K_p = 3
eta = 1

[trajectory]
T = 1
q_d = ["sin(t)", "0"]

[envelope]
velocity_margin = 1
"""


def test_underflowing_inertia_never_holds(tmp_path):
    (tmp_path / "tiny.toml").write_text(MODEL)
    (tmp_path / "case.toml").write_text(CASE)
    report = check_case(load_case(tmp_path / "case.toml"))
    # the truth: sigma^2 = 1 < 2 psi = 1.96e160 (g_m = 0.98, beta1 = 1e-160)
    result = report.theorems[0]
    assert result.verdicts["sigma2_ge_2psi"] == "fails" and result.verdict == "fails"
    assert result.quantities["psi"].lo > 9e159
