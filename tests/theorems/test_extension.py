"""A tenth theorem registered from this module alone works in check, tune, advice and report.

The theorem is Tayebi's Theorem 1 restated under a new id, with its own
quantity and condition written here as expressions (lambda_min(K_D) >= a
certified constant times a gain-free factor); nothing outside this file and
its case (a bundled case with the new id) is touched.  A second theorem,
whose condition is bilinear in two chosen gains (no convex statement, and no
tie that makes one of them a searched scalar), shows tune refusing it as not
supported (exit code 2 from the CLI).
"""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from verify.case import load_case
from verify.check import check_case
from verify.cli import main
from verify.errors import InputError
from verify.report.advice import advise
from verify.report.build import build_report
from verify.theorems import Condition, Quantity, TheoremInstance, get_theorem, register
from verify.theorems import symbolic as sy
from verify.tune import tune

NEW = "ailc-1-restated"
UNSUPPORTED = "ailc-1-bilinear"

base = get_theorem("ailc-1")
kappa = Quantity(
    "kappa",
    r"\kappa = \beta_1 / \beta_2",
    "restated",
    sy.scalar("beta1") / sy.scalar("beta2"),
    symbol=r"\kappa",
)
register(
    dataclasses.replace(
        base,
        id=NEW,
        title="Theorem 1, restated",
        quantities=(kappa,),
        conditions=(
            Condition(
                "KD_kappa",
                r"\lambda_{\min}(K_D) \ge \kappa",
                "restated",
                sy.lambda_min(sy.matrix("K_D")),
                sy.scalar("kappa"),
            ),
        ),
    ),
    replace=True,
)
register(
    dataclasses.replace(
        base,
        id=UNSUPPORTED,
        quantities=(),
        conditions=(
            Condition(
                "KP_KD",
                r"\lambda_{\min}(K_P) \lambda_{\min}(K_D) \ge 1",
                "invented",
                sy.lambda_min(sy.matrix("K_P")) * sy.lambda_min(sy.matrix("K_D")),
                sp.Integer(1),
            ),
        ),
    ),
    replace=True,
)


def _case(tmp_path, theorem: str, kd: str = "10"):
    """The bundled tayebi-thm1 case naming ``theorem``, with K_D = ``kd``."""
    text = load_case("tayebi-thm1").path.read_text(encoding="utf-8")
    text = text.replace('theorems = ["ailc-1"]', f'theorems = ["{theorem}"]')
    text = text.replace("K_D = 10\n", f"K_D = {kd}\n")
    path = tmp_path / f"{theorem}-{kd}.toml"
    path.write_text(text, encoding="utf-8")
    return load_case(path)


def test_check_evaluates_the_new_theorem(tmp_path):
    report = check_case(_case(tmp_path, NEW))
    (result,) = report.theorems
    assert result.id == NEW and result.verdict == "holds"
    condition = next(c for c in result.conditions if c.id == "KD_kappa")
    # lambda_min(K_D) = 10 against kappa = beta1 / beta2 < 1, certified
    beta1, beta2 = report.constants["beta1"], report.constants["beta2"]
    assert condition.verdict == "holds" and condition.lhs.known == 10
    assert condition.rhs.lo <= beta1.upper / beta2.lower and condition.rhs.hi >= 0
    # the dependencies are the expressions' symbols, through the quantity
    assert set(condition.needs) == {"K_D", "kappa", "beta1", "beta2"}
    assert condition.numbers.startswith(r"\lambda_{\min}(K_D) = 10 \ge \kappa = ")
    # the constants the theorem needs come from its expressions and assumptions
    assert {"beta1", "beta2", "l_d"} <= set(result.theorem.constants)


def test_the_instance_takes_gains_as_parameters(tmp_path):
    report = check_case(_case(tmp_path, NEW))
    from verify.check import base_values

    instance = TheoremInstance(
        report.theorems[0].theorem, report.case, base_values(report.constants, report.case)
    )
    assert instance.verdicts()["KD_kappa"] == "holds"
    small = instance.evaluate({"K_D": 1e-6})["KD_kappa"]
    assert small.verdict == "fails" and small.margin.hi < 0
    assert instance.violation({"K_D": 1e-6})["KD_kappa"] == small.margin


def test_tune_generates_the_program_and_the_oracle_verifies(tmp_path):
    case = _case(tmp_path, NEW, kd="0.001")
    assert check_case(case).theorems[0].verdict == "fails"
    result = tune(case, NEW)
    assert result.verified and result.status == "optimal"
    # the program bounds lambda_min(K_D) by kappa's certified upper end, plus the margin
    assert float(result.gains["K_D"]) >= result.recheck.theorems[0].quantities["kappa"].hi


def test_advice_names_the_gain_to_raise(tmp_path):
    report = check_case(_case(tmp_path, NEW, kd="0.001"))
    (advice,) = [a for a in advise(report) if a.condition == "KD_kappa"]
    kd = next(r for r in advice.remedies if r.variable == "K_D")
    assert kd.direction == "raise" and kd.further and kd.kind == "matrix"
    # K_D = 0.001 I scaled by the factor reaches kappa's certified upper end
    assert 0.001 * kd.value >= report.theorems[0].quantities["kappa"].hi
    assert "raise K_D to at least" in kd.text


def test_report_builds(tmp_path):
    case = _case(tmp_path, NEW)
    report = build_report(case, simulate=False, tune=NEW)
    assert NEW in report.html and "KD_kappa" in report.html


def test_a_theorem_without_a_program_is_not_supported(tmp_path, capsys):
    case = _case(tmp_path, UNSUPPORTED)
    assert check_case(case).theorems[0].verdict == "holds"
    with pytest.raises(InputError, match="not supported for this theorem"):
        tune(case, UNSUPPORTED)
    assert main(["tune", str(case.path), "--theorem", UNSUPPORTED]) == 2
    assert "not supported for this theorem" in capsys.readouterr().err
