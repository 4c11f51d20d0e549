"""The hypotheses Evidence decides: on the exact numbers the file writes, and only if stated."""

from __future__ import annotations

from decimal import Decimal

import pytest
import sympy as sp

from verify.case import case_from_data, resolve_case
from verify.model.files import read_toml
from verify.theorems.core import AssumptionOutcome
from verify.theorems.evidence import Evidence, _all_zero

from .conftest import variant

# q_d[1](0) = 1e16 + 1, whose float is 1e16: a float comparison calls the start on it
_FAR = {"q_d": ["sin(2*pi*t) + 10000000000000001", "cos(2*pi*t)"]}
# q_d[1](1) = q_d[1](0) = 0 and qdot_d[1](1) = qdot_d[1](0), but q_d[1](1 + 1e-17) = pi exactly
_PI_AFTER_ONE = "pi*10**34/(1 + 10**-17)**2*t**2*(t - 1)**2"


def _without(name: str, table: str):
    path = resolve_case(name)
    data = read_toml(path, parse_float=Decimal)
    del data[table]
    return case_from_data(data, path)


def test_resetting_compares_the_written_start_exactly():
    case = variant("tayebi-thm2", trajectory=_FAR, initial={"q": [Decimal("1e16"), 1]})
    outcome = Evidence(case, {}).resetting()
    assert outcome.verdict == "fails"
    assert "initial.q[1] = 10000000000000000" in outcome.detail
    assert "q_d[1](0) = 10000000000000001" in outcome.detail


def test_resetting_holds_on_an_exactly_equal_start():
    case = variant("tayebi-thm2", trajectory=_FAR, initial={"q": [10000000000000001, 1]})
    outcome = Evidence(case, {}).resetting()
    assert outcome.verdict == "holds", outcome.detail
    assert "equals them exactly" in outcome.detail


def test_resetting_not_stated_is_undecided():
    outcome = Evidence(_without("tayebi-thm2", "initial"), {}).resetting()
    assert outcome.verdict == "undecided"
    assert "not stated in the case (add [initial] policy = " in outcome.detail


def test_resetting_names_each_start_off_the_trajectory_with_its_difference():
    case = variant("tayebi-thm2", initial={"q": [Decimal("0.5"), 1], "qd": [2, 0]})
    outcome = Evidence(case, {}).resetting()
    assert outcome == AssumptionOutcome(
        "fails",
        "the initial state is not on the trajectory: initial.q[1] = 0.5 against q_d[1](0) = 0 "
        "(difference -0.500000); initial.qd[1] = 2 against qdot_d[1](0) = 2*pi "
        "(difference 4.28319)",
    )


def test_all_zero_fails_on_any_nonzero_gap_and_holds_on_none():
    gaps = [("a", sp.Integer(0)), ("b", sp.Rational(1, 3)), ("c", sp.sin(sp.pi))]
    words = {"nonzero": "{text} = {gap}", "fails": "off: ", "undecided": "open: ", "holds": "ok"}
    assert _all_zero(gaps, **words) == AssumptionOutcome("fails", "off: b = 0.333333")
    assert _all_zero(gaps[::2], **words) == AssumptionOutcome("holds", "ok")


def test_alignment_uses_the_written_horizon():
    case = variant(
        "tayebi-thm4",
        trajectory={"T": Decimal("1.00000000000000001"), "q_d": [_PI_AFTER_ONE, "cos(2*pi*t)"]},
    )
    outcome = Evidence(case, {}).alignment()
    assert outcome.verdict == "fails"
    assert "T = 1.00000000000000001" in outcome.detail
    assert "q_d[1](T) - q_d[1](0) = 3.14159" in outcome.detail
    # at T = 1, the float of the written horizon, the same trajectory is aligned
    aligned = variant("tayebi-thm4", trajectory={"q_d": [_PI_AFTER_ONE, "cos(2*pi*t)"]})
    assert Evidence(aligned, {}).alignment().verdict == "holds"


def test_alignment_not_stated_is_undecided():
    outcome = Evidence(_without("tayebi-thm4", "initial"), {}).alignment()
    assert outcome.verdict == "undecided"
    assert "not stated in the case" in outcome.detail


@pytest.mark.parametrize(
    ("F_p", "verdict", "needle"),
    [
        (20, "holds", "F_p = 20 I"),
        ([20, 20], "holds", "F_p = 20 I"),
        ([20, Decimal("20.0000000000000001")], "fails", "entry 2 = 20.0000000000000001"),
        ([[20, Decimal("1e-16")], [Decimal("1e-16"), 20]], "fails", "(1, 2) = 0.0000000000000001"),
    ],
)
def test_a_multiple_of_the_identity_is_decided_on_exact_entries(F_p, verdict, needle):
    case = variant("sadegh-scara", gains={"F_p": F_p})
    outcome = Evidence(case, {}).identity_multiple("F_p", "(3.4)")
    assert outcome.verdict == verdict
    assert needle in outcome.detail
