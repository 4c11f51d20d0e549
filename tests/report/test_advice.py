"""The summary's advice: thresholds that make a failed condition hold, and filled numbers."""

from __future__ import annotations

import math
import re

import pytest

from verify.report.advice import TheoremModel, advise
from verify.report.equations import MathRenderer
from verify.theorems import verdict_of


def test_doilc_advice_raises_sigma_to_the_certified_threshold(checked):
    _, check, _ = checked("bouakrif-puma560")
    (advice,) = [a for a in advise(check) if a.condition == "sigma2_ge_2psi"]
    assert advice.verdict == "fails" and "must reach" in advice.text
    result = next(c for c in check.theorems[0].conditions if c.id == "sigma2_ge_2psi")
    assert "625" in advice.text and f"{result.rhs.hi:.6g}" in advice.text
    sigma = next(r for r in advice.remedies if r.variable == "sigma")
    # sigma^2 >= 2 psi at the certified upper end of psi: sigma >= sqrt(rhs.hi) = 54.83
    assert sigma.direction == "raise" and sigma.further
    assert math.sqrt(result.rhs.hi) <= sigma.value <= 1.01 * math.sqrt(result.rhs.hi)
    assert sigma.value == pytest.approx(54.9)
    # raising sigma alone breaks lambda_min(K_v - sigma I) >= ... and K_p = sigma K_v
    assert set(sigma.breaks) == {"kv_sigma_eta", "kp_sigma_kv"}
    psi = next(r for r in advice.remedies if r.variable == "psi")
    assert psi.direction == "lower" and psi.kind == "quantity"
    assert 2 * psi.value <= result.lhs.lo and psi.value == pytest.approx(312)


def test_a_threshold_is_a_certified_holds(checked):
    _, check, _ = checked("bouakrif-puma560")
    model = TheoremModel(check, check.theorems[0])
    for remedy in advise(check)[0].remedies:
        if remedy.kind == "gain":
            q = model.quantities(scalars={remedy.variable: remedy.value})
        else:
            q = model.with_quantity(remedy.variable, remedy.value)
        # the instance's own evaluation, and the condition's expressions evaluated directly
        assert model.verdict(q, "sigma2_ge_2psi") == "holds"
        condition = model.theorem.condition("sigma2_ge_2psi")
        assert verdict_of(*condition.sides(q), condition.relation)[0] == "holds"


def test_no_advice_when_everything_holds(checked):
    _, check, _ = checked("tayebi-thm2")
    assert check.holds and advise(check) == []


def test_reevaluation_reproduces_the_check(checked, case_name):
    _, check, _ = checked(case_name)
    for result in check.theorems:
        model = TheoremModel(check, result)
        assert model.consistent
        for quantity, value in result.quantities.items():
            assert model.current[quantity] == value


def test_every_condition_is_shown_with_its_numbers(checked, case_name):
    _, check, _ = checked(case_name)
    renderer = MathRenderer()
    for result in check.theorems:
        for c in result.conditions:
            numbers = c.numbers
            assert numbers and not re.search(r"\{[A-Za-z_]\w*\}", numbers), numbers
            assert renderer(numbers).startswith("<svg ")


def test_numbers_with_latex_braces_are_filled(checked):
    _, check, _ = checked("tayebi-thm2")
    c = next(c for c in check.theorems[0].conditions if c.id == "K_P_pd")
    assert c.numbers == r"\lambda_{\min}(K_P) = 10 > 0"


def test_the_shared_memo_changes_no_remedy(checked):
    from verify.report.advice import _remedies
    from verify.theorems.instance import Memo

    _, check, _ = checked("bouakrif-puma560")
    memo = Memo()
    for result in check.theorems:
        for c in (c for c in result.conditions if c.verdict == "fails"):
            alone = _remedies(TheoremModel(check, result), c)
            assert _remedies(TheoremModel(check, result, memo), c) == alone
            # a second search answered from the memo finds the same again
            hits = memo.hits
            assert _remedies(TheoremModel(check, result, memo), c) == alone
            assert memo.hits > hits
