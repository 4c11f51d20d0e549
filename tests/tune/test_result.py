"""What tune returns: a TuneResult is the programs' Solution with the case and its re-check."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from verify.tune import Solution, TuneResult


def _solution(status: str) -> Solution:
    return Solution(status, {"K_P": np.eye(2)}, ("K_P",), 1.5, ("cap:K_P",), ("a note",), 0.25)


def _result(solution: Solution) -> TuneResult:
    """As :func:`verify.tune.tune` makes it before any re-check."""
    carried = {field.name: getattr(solution, field.name) for field in dataclasses.fields(solution)}
    return TuneResult(
        case="arm", theorem="ailc-1", objective="nearest", source=Path("arm.toml"), **carried
    )


def test_a_result_carries_its_solution_whole():
    solution = _solution("optimal")
    result = _result(solution)
    assert isinstance(result, Solution) and result.found
    for field in dataclasses.fields(Solution):
        assert getattr(result, field.name) is getattr(solution, field.name)


def test_a_result_without_gains_has_no_case_and_keeps_its_json_order():
    result = _result(_solution("infeasible"))
    assert not result.found and not result.verified
    assert (result.text, result.recheck, result.conditions, result.failing_assumptions) == (
        None,
        None,
        (),
        (),
    )
    data = result.to_json()
    assert list(data) == [
        "case",
        "theorem",
        "objective",
        "status",
        "verified",
        "gains",
        "tuned",
        "conditions",
        "failing_assumptions",
        "conflicts",
        "notes",
        "objective_value",
        "seconds",
        "recheck",
        "case_text",
    ]
    assert data["gains"] == {"K_P": [[1.0, 0.0], [0.0, 1.0]]}
    assert (data["recheck"], data["case_text"], data["conflicts"]) == (None, None, ["cap:K_P"])
