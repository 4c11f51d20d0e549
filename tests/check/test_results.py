"""The JSON forms of the check's results: their fields, in the order the schema shows them."""

from __future__ import annotations

import json

from verify.check.results import AssumptionResult, AuditResult


def test_an_assumption_is_written_with_all_its_fields_in_order():
    result = AssumptionResult("A2", r"\dot q(0) = 0", "(A2)", "holds", "stated in the case")
    assert json.dumps(result.to_json()) == json.dumps(
        {
            "id": "A2",
            "latex": r"\dot q(0) = 0",
            "source": "(A2)",
            "verdict": "holds",
            "detail": "stated in the case",
        }
    )


def test_an_audit_is_written_without_the_name_that_keys_it():
    result = AuditResult("l_g", 9.81, "upper", "invalid", "below the certified 12.5")
    assert json.dumps(result.to_json()) == json.dumps(
        {
            "reported": 9.81,
            "kind": "upper",
            "verdict": "invalid",
            "detail": "below the certified 12.5",
        }
    )
