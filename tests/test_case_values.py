"""The values of a case file's fields: each form refused names the file, the field and why."""

from __future__ import annotations

from decimal import Decimal
from pathlib import Path

import pytest
import sympy as sp

from verify.case_values import MAX_DIGITS, MAX_MAGNITUDE, CaseValueReader
from verify.errors import InputError

FILE = Path("values.toml")


def reader(data=None) -> CaseValueReader:
    return CaseValueReader(data or {}, FILE)


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        (True, "expected a number, got bool"),
        ("1", "expected a number, got str"),
        (Decimal("NaN"), "NaN is not finite"),
        (float("inf"), "inf is not finite"),
        (10**400, "is too large for a float"),
        (Decimal("1e101"), f"exceeds the limit {MAX_MAGNITUDE:g}"),
        (Decimal("1." + "1" * MAX_DIGITS), f"(at most {MAX_DIGITS})"),
        (Decimal("1e-99999"), "(its denominator is 10**99999)"),
        (0, "must be positive, got 0"),
    ],
)
def test_a_number_of_the_wrong_form_is_refused_with_its_field(value, reason):
    with pytest.raises(InputError) as info:
        reader().number(value, "gains.K", positive=True)
    assert (info.value.file, info.value.field) == (str(FILE), "gains.K")
    assert reason in info.value.reason


def test_numbers_are_the_exact_rationals_written():
    r = reader()
    assert r.exact_number(Decimal("0.1"), "x") == sp.Rational(1, 10)
    assert r.exact_number(7, "x") == sp.Integer(7)
    assert r.exact_number(0.5, "x") == sp.Rational(1, 2)
    assert r.exact_vector([Decimal("0.3"), 2], "x", 2) == (sp.Rational(3, 10), sp.Integer(2))
    assert r.number(Decimal("0.1"), "x") == 0.1


@pytest.mark.parametrize(
    ("value", "field", "reason"),
    [
        ([[0, 1]], "envelope.joints", "expected 2 intervals [lower, upper], one per joint"),
        ([[0, 1], [2]], "envelope.joints[2]", "expected [lower, upper]"),
        ([[0, 1], [2, 2]], "envelope.joints[2]", "empty interval: lower 2 is not below upper 2"),
        ([[0, 1], [0, "a"]], "envelope.joints[2]", "expected a number, got str"),
    ],
)
def test_intervals_are_one_non_empty_pair_per_joint(value, field, reason):
    with pytest.raises(InputError) as info:
        reader().boxes(value, "envelope.joints", 2)
    assert (info.value.field, info.value.reason) == (field, reason)


def test_lists_and_tables_are_checked_for_their_length_and_keys():
    r = reader({"envelope": {"joints": [], "extra": 1}, "notes": 3})
    with pytest.raises(InputError, match="expected a list of 2 numbers"):
        r.vector([1.0], "initial.q", 2)
    assert r.vector([1, 2], "initial.q", 2).tolist() == [1.0, 2.0]
    with pytest.raises(InputError, match="expected a list of strings"):
        r.strings(["a", 1], "case.notes")
    assert r.table("initial", {"q"}) == {}
    with pytest.raises(InputError, match="missing"):
        r.table("trajectory", {"T"}, required=True)
    with pytest.raises(InputError) as info:
        r.table("envelope", {"joints"})
    assert info.value.field == "envelope.extra"
    with pytest.raises(InputError, match="expected a table, got int"):
        r.table("notes", set())
