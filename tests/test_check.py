"""Checking cases: hand-computed margins, the bundled cases' real verdicts, Lemma 3.1."""

from __future__ import annotations

import json

import numpy as np
import pytest

from verify.case import load_case
from verify.check import check_case
from verify.cli import main
from verify.model.workspace import ModelData
from verify.theorems import Quantities, TheoremInstance, Value, get_theorem
from verify.theorems.sadegh import lemma_residual


def quantities(theorem, values, matrices):
    """Gains and constants given by hand (no case), and the theorem's quantities on them."""
    q = Quantities({k: Value.exact(v) for k, v in values.items()}, matrices)
    return TheoremInstance(theorem, None, {}).environment(base=q, read=())


def evaluate(theorem, q, cid):
    outcome = TheoremInstance(theorem, None, {}).evaluate(conditions=(cid,), env=q)[cid]
    return outcome.verdict, outcome.margin, outcome.tight


def test_doilc_margins_by_hand():
    theorem = get_theorem("doilc")
    # psi = 10/2 + 1 (20 + 20) / 4 = 15, so sigma^2 - 2 psi = 625 - 30
    q = quantities(
        theorem,
        {"sigma": 25, "g_m": 10, "beta1": 2, "l_m": 1, "l_d": 20, "l_g": 20},
        {"K_v": 30 * np.eye(2), "K_p": 750 * np.eye(2), "eta": np.diag([4.0, 6.0])},
    )
    verdict, margin, _ = evaluate(theorem, q, "sigma2_ge_2psi")
    assert verdict == "holds" and margin.known == 595
    # lambda_min(K_v - sigma I) = 5 >= lambda_max(eta) / 2 = 3
    verdict, margin, _ = evaluate(theorem, q, "kv_sigma_eta")
    assert verdict == "holds" and margin.known == 2
    # eta = diag(4, 6) is not a multiple of K_v
    assert evaluate(theorem, q, "eta_mu_kv")[0] == "fails"
    assert evaluate(theorem, q, "kp_sigma_kv")[0] == "holds"


def test_ailc3_alpha_by_hand():
    theorem = get_theorem("ailc-3")
    q = quantities(
        theorem,
        {"gamma": 10, "k_c": 0.2, "sup_qd": 2 * np.pi},
        {"K_P": 10 * np.eye(2), "K_D": np.array([[3.0, 1.0], [1.0, 3.0]])},
    )
    verdict, margin, _ = evaluate(theorem, q, "KD_alpha_psd")
    # lambda_min(K_D) = 2, alpha = 0.2 * 2 pi
    assert verdict == "holds" and margin.est == pytest.approx(2 - 0.4 * np.pi)
    assert margin.lo <= 2 - 0.4 * np.pi <= margin.hi


def _sadegh(values):
    theorem = get_theorem("dccl")
    base = {
        "sigma_n": 100,
        "lambda_p": 1.0,
        "beta1": 1.0,
        "beta2": 2.0,
        "k_c": 0.1,
        "l_c": 0.1,
        "l_m": 0.5,
        "g_m": 1.0,
        "sup_qd": 1.0,
        "sup_qdd": 2.0,
    }
    base |= values
    return theorem, quantities(theorem, base, {"F_v": 60 * np.eye(2), "F_p": 25 * np.eye(2)})


def test_dccl_split_matches_brute_force():
    theorem, q = _sadegh({})
    # b1 = 0.1, b2 = 0.5*2 + 1 + 0.1 + 2*0.1 = 2.3, b3 = 0.1
    assert q.b2.est == pytest.approx(2.3)
    for cid in ("sigma_n", "split_a_positive", "split_exists"):
        assert evaluate(theorem, q, cid)[0] == "holds", cid
    # the rate-optimal split from the closed form against a grid search over lambdatilde_p
    lam, c, d, q12 = 1.0, q.c_split.est, q.d_split.est, q.Q12.est
    grid = np.linspace(c + 1e-9, lam - 1e-9, 200001)
    rate = np.minimum(d - q12**2 / (grid - c), lam - grid)
    optimum = lam - c - q.x_star.est
    # a grid can only approach the supremum from below
    assert optimum - 1e-4 <= rate.max() <= optimum + 1e-12
    # the reported split (exact numbers) has a certified positive semidefinite Q-bar and half
    # the optimal rate
    assert q.qbar_11.lo > 0 and q.qbar_schur.lo > 0
    assert q.rate.lo > 0 and q.rate.est == pytest.approx(optimum / 2, rel=1e-9)


def test_dccl_without_split_fails():
    theorem, q = _sadegh({"beta1": 0.01, "k_c": 5.0})
    assert evaluate(theorem, q, "split_exists")[0] == "fails"


@pytest.fixture(scope="module")
def reports(shared_cache):
    names = [
        "bouakrif-puma560",
        "tayebi-thm1",
        "tayebi-thm2",
        "tayebi-thm3",
        "tayebi-thm4",
        "sadegh-scara",
    ]
    with shared_cache():  # the constants the check table tests (test_cli_output.py) print
        return {n: check_case(load_case(n)) for n in names}


def verdicts(report):
    return {t.id: t.verdict for t in report.theorems}


def conditions(report, tid):
    t = next(t for t in report.theorems if t.id == tid)
    return {c.id: c.verdict for c in t.conditions}, {a.id: a.verdict for a in t.assumptions}


def test_bouakrif_published_gains_fail(reports):
    r = reports["bouakrif-puma560"]
    assert verdicts(r) == {"doilc": "fails"}
    conds, assumptions = conditions(r, "doilc")
    # sigma^2 = 625 against 2 psi of about 3000; condition 2 is met with equality (27 - 25 = 4/2)
    assert conds == {
        "sigma_positive": "holds",
        "K_v_pd": "holds",
        "K_p_pd": "holds",
        "eta_pd": "holds",
        "sigma2_ge_2psi": "fails",
        "kv_sigma_eta": "holds",
        "kp_sigma_kv": "holds",
        "eta_mu_kv": "holds",
    }
    assert assumptions["A1"] == "fails" and assumptions["A2"] == "holds"
    tight = next(c for c in r.theorems[0].conditions if c.id == "kv_sigma_eta")
    assert tight.tight
    audit = {a.name: a.verdict for a in r.audit}
    assert audit == {"g_m": "valid", "l_g": "invalid", "beta1": "invalid", "l_d": "invalid"}
    for name in ("beta1", "beta2", "l_m", "g_m", "l_g"):
        assert r.constants[name].gap <= 1e-3


@pytest.mark.parametrize("name", ["tayebi-thm1", "tayebi-thm2", "tayebi-thm3", "tayebi-thm4"])
def test_tayebi_cases_hold(reports, name):
    r = reports[name]
    assert all(v == "holds" for v in verdicts(r).values())


def test_sadegh_published_gains_fail_on_the_stand_in(reports):
    r = reports["sadegh-scara"]
    assert verdicts(r) == dict.fromkeys(["dccl", "dcal", "rcl", "hrcl"], "fails")
    conds, assumptions = conditions(r, "dccl")
    assert conds["sigma_n"] == "fails" and conds["split_exists"] == "fails"
    # the DCCL law runs at the nominal parameters of the payload intervals: w_d != 0
    assert assumptions["w_d_zero"] == "fails"
    for tid in ("dcal", "rcl", "hrcl"):
        assert conditions(r, tid)[1]["d_u_zero"] == "holds"
    hrcl, assumptions = conditions(r, "hrcl")
    assert hrcl["T_multiple_of_dt"] == "holds"
    # no split gives F_v1 - dt K_L / 2 a positive smallest eigenvalue: F_v = 40 is far too small
    assert hrcl["lambda_v_positive"] == "fails"
    assert assumptions["periodic"] == "holds"


def test_lemma_3_1_bound_holds_at_random_errors(reports):
    case = load_case("sadegh-scara")
    r = reports["sadegh-scara"]
    c = {k: b.upper for k, b in r.constants.items()}
    rng = np.random.default_rng(7)
    lam = 2.0
    b1 = c["k_c"] * c["sup_qd"]
    b2 = (
        c["l_m"] * c["sup_qdd"]
        + c["g_m"]
        + c["l_c"] * c["sup_qd"] ** 2
        + 2 * lam * c["k_c"] * c["sup_qd"]
    )
    b3 = lam * c["k_c"]
    data = ModelData(case.model)  # compiled once for the 300 evaluations
    worst = 0.0
    for _ in range(300):
        t = rng.uniform(0, case.trajectory.T)
        e = rng.normal(size=2) * rng.choice([0.01, 0.3, 2.0])
        ev = rng.normal(size=2) * rng.choice([0.01, 0.3, 2.0])
        left = lemma_residual(case.model, case.trajectory, t, e, ev, lam, data=data)
        ne, nv = np.linalg.norm(e), np.linalg.norm(ev)
        right = b1 * nv + b2 * ne + b3 * (nv * ne + lam * ne**2)
        assert left <= right * (1 + 1e-9) + 1e-9
        worst = max(worst, left / right)
    assert worst > 0.05  # the bound is not vacuous


def test_check_cli_json_and_exit_codes(capsys):
    assert main(["check", "tayebi-thm3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["case"] == "tayebi-thm3" and data["model"] == "planar2"
    theorem = data["theorems"][0]
    assert theorem["id"] == "ailc-3" and theorem["verdict"] == "holds"
    for condition in theorem["conditions"]:
        assert set(condition) >= {"id", "latex", "lhs", "rhs", "margin", "verdict"}
    for assumption in theorem["assumptions"]:
        assert set(assumption) >= {"id", "verdict", "detail"}
    assert {"estimate", "lower", "upper", "witness", "method", "seconds"} <= set(
        data["constants"]["k_c"]
    )
    assert main(["check", "bouakrif-puma560"]) == 1
    out = capsys.readouterr().out
    assert "FAILS" in out and "sigma2_ge_2psi" in out


def test_bad_tolerance_is_input_error(capsys):
    assert main(["check", "tayebi-thm2", "--tol", "-1"]) == 2
    assert "--tol" in capsys.readouterr().err


# The verdict and, where it is exact, the margin of every condition of the bundled cases, as
# the checker gave them before the conditions became expressions (issue 11): the refactor keeps
# them, and the exact ones do not depend on the bounds engine at all.
_BUNDLED = {
    ("bouakrif-puma560", "doilc"): {
        "sigma_positive": ("holds", "25"),
        "K_v_pd": ("holds", "27"),
        "K_p_pd": ("holds", "675"),
        "eta_pd": ("holds", "4"),
        "sigma2_ge_2psi": ("fails", None),
        "kv_sigma_eta": ("holds", "0"),
        "kp_sigma_kv": ("holds", "0"),
        "eta_mu_kv": ("holds", "0"),
    },
    ("tayebi-thm3", "ailc-3"): {
        "K_P_pd": ("holds", "10"),
        "K_D_pd": ("holds", "10"),
        "gamma_positive": ("holds", "10"),
        "KD_alpha_psd": ("holds", None),
    },
    ("sadegh-scara", "hrcl"): {
        "F_v_pd": ("holds", "40"),
        "F_p_pd": ("holds", "20"),
        "sigma_n_positive": ("holds", "10"),
        "lambda_p_positive": ("holds", "2"),
        "K_L_pd": ("holds", "40"),
        "delta_positive": ("holds", "1/10"),
        "dt_positive": ("holds", "1/100"),
        "sigma_n": ("fails", None),
        "split_a_positive": ("holds", None),
        "split_exists": ("fails", None),
        "T_multiple_of_dt": ("holds", "299"),
        "F_v1_positive": ("fails", None),
        "lambda_v_positive": ("fails", None),
    },
}


@pytest.mark.parametrize(("name", "tid"), sorted(_BUNDLED))
def test_bundled_verdicts_and_exact_margins(reports, name, tid):
    t = next(t for t in reports[name].theorems if t.id == tid)
    found = {c.id: (c.verdict, c.margin.to_json()["exact"]) for c in t.conditions}
    assert found == _BUNDLED[name, tid]


def test_the_audit_judges_a_reported_constant_by_its_declared_kind():
    from verify.bounds import Bound
    from verify.bounds.value import Value
    from verify.check.constants import _judged

    bound = Bound("x", Value(1.0, 2.0, 1.5))
    assert [_judged(r, bound, "upper")[0] for r in (0.5, 1.0, 2.0, 3.0)] == [
        "invalid",
        "undecided",
        "valid",
        "valid",
    ]
    assert [_judged(r, bound, "lower")[0] for r in (0.5, 1.0, 2.0, 3.0)] == [
        "valid",
        "valid",
        "undecided",
        "invalid",
    ]
    assert _judged(float("nan"), bound, "lower")[0] == "undecided"  # NaN never validates
    assert _judged(3.0, bound, "lower")[1] == (
        "3 > certified upper end 2: not a lower bound (the true value is below it)"
    )


def test_a_case_constant_without_the_gain_it_declares_is_an_input_error():
    from verify.check import case_constants
    from verify.errors import InputError

    case = load_case("tayebi-thm1")
    assert "dt" not in case.gains
    with pytest.raises(InputError, match=r"gains\.dt.*dw_d needs it"):
        case_constants(case, {"dw_d"})


def test_quantities_of_a_split_that_is_not_certified_are_na_with_the_reason(reports):
    """sadegh-scara printed lambda_p_tilde, rate, rho ... as nan (issue 28)."""
    from verify.cli.text import check_text

    report = reports["sadegh-scara"]  # check_case(load_case("sadegh-scara")), made once
    hrcl = next(t for t in report.theorems if t.id == "hrcl")
    undefined = hrcl.undefined()
    assert {"lambda_p_tilde", "rate", "rho", "ultimate_bound"} <= set(undefined)
    assert set(undefined.values()) == {
        "no split is certified at these numbers (split_exists is not proved)"
    }
    assert "x_star" not in undefined and "N" not in undefined
    text = check_text(report)
    assert "nan" not in text
    assert "   n/a: lambda_p_tilde, sigma_v_tilde, qbar_11, qbar_schur, rate" in text


def test_a_gain_that_is_not_symmetric_says_so(tmp_path):
    """K_P = [[10, 1], [0, 10]] failed K_P_pd with margin -1 and an empty note (issue 28)."""
    from verify.model.paths import cases_dir

    text = (cases_dir() / "tayebi-thm3.toml").read_text(encoding="utf-8")
    path = tmp_path / "asymmetric.toml"
    path.write_text(text.replace("K_P = 10\n", "K_P = [[10, 1], [0, 10]]\n"), encoding="utf-8")
    (theorem,) = check_case(load_case(path)).theorems
    condition = next(c for c in theorem.conditions if c.id == "K_P_pd")
    assert condition.verdict == "fails"
    assert condition.note == "K_P is not symmetric: entry (1, 2) = 1, entry (2, 1) = 0"


def test_an_assumptions_reason_does_not_repeat_its_statement():
    """'Mdot - 2C skew-symmetric: N = Mdot - 2C skew-symmetric ...' (issue 28)."""
    (theorem,) = check_case(load_case("tayebi-thm2")).theorems
    p2 = next(a for a in theorem.assumptions if a.id == "P2")
    assert p2.verdict == "holds" and p2.detail.count("Mdot - 2C skew-symmetric") == 1
