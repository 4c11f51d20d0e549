"""What the command line prints: the check table's numbers, --version, help texts, theorems."""

from __future__ import annotations

import json
import math

import pytest

from verify.case import bundled_cases, load_case
from verify.check import check_case
from verify.cli import CONDITION_HEADER, condition_rows, main


@pytest.fixture(scope="module", params=sorted(bundled_cases()))
def checked(request, shared_cache):
    case = load_case(request.param)
    # the URDF arms' constants take minutes at their default budget of 4,096 boxes (the
    # seven-joint ones at 2,000 boxes were a third of the suite); the table's arithmetic is
    # what is tested here, the same at any budget, so they run at one box each: certified
    # all the same, rows with finite ends among them (asserted below), and the very constants
    # tests/report/test_layout.py checks its pages with, certified once in the shared cache
    with shared_cache():
        return check_case(case, budget=1 if case.model.dynamics is not None else None)


def test_check_table_margin_is_lhs_minus_rhs_at_the_printed_ends(checked):
    column = {name: k for k, name in enumerate(CONDITION_HEADER)}
    finite = 0
    for theorem in checked.theorems:
        for row in condition_rows(theorem):
            text = " ".join(row)
            assert "-0 " not in text + " " and "e-308" not in text
            lhs = float(row[column["lhs (low end)"]])
            rhs = float(row[column["rhs (high end)"]])
            margin = float(row[column["margin (low end)"]].split()[0])
            if not all(math.isfinite(v) for v in (lhs, rhs, margin)):
                assert not math.isfinite(margin) or not math.isfinite(lhs - rhs)
                continue
            # each printed number carries at most half a unit of its sixth digit
            slack = 5e-6 * (abs(lhs) + abs(rhs) + abs(margin))
            assert abs(lhs - rhs - margin) <= slack, row
            if row[column["rel"]] == "=":
                assert row[column["margin (low end)"]] == "0 (exact)" and lhs == rhs
            finite += 1
    assert finite, "no row with finite ends: the arithmetic was not tested"


def test_version(capsys):
    from verify import __version__

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"verify {__version__}"


@pytest.mark.parametrize(
    "command",
    [
        "models",
        "show",
        "theorems",
        "bounds",
        "check",
        "simulate",
        "tune",
        "report",
        "properties",
        "region",
    ],
)
def test_every_help_states_exit_codes(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "exit codes: 0" in text and "2 bad input" in text
    if "--tol" in text:
        assert "(default 1e-3)" in text


def test_theorems_prints_unicode_and_json_keeps_latex(capsys):
    assert main(["theorems"]) == 0
    text = capsys.readouterr().out
    assert "\\" not in text and "σ² ≥ 2ψ" in text
    assert main(["theorems", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    doilc = next(t for t in data if t["id"] == "doilc")
    assert any(c["latex"] == r"\sigma^2 \ge 2\psi" for c in doilc["conditions"])


def test_theorems_cite_each_source_in_one_pair_of_parentheses(capsys):
    """'A1 ((11))' read as a typo (issue 28); a source of several groups keeps its own."""
    assert main(["theorems"]) == 0
    out = capsys.readouterr().out
    assert "assumption A1 (11): " in out and "((11))" not in out
    assert "condition kp_sigma_kv ((13); used in (21)): " in out


def test_a_cached_constant_shows_no_seconds_of_this_run():
    """A warm run printed the original computation's seconds beside source = cache."""
    import dataclasses

    from verify.bounds import Bound
    from verify.bounds.value import Value
    from verify.cli.text import constants_table

    computed = Bound("beta1", Value(2.25, 2.75, 2.5), stopped_by="budget", seconds=12.34)
    cached = dataclasses.replace(computed, name="beta2", source="cache")
    rows = constants_table({"beta1": computed, "beta2": cached}).splitlines()
    assert "12.34" in rows[2] and "12.34" not in rows[3]
    assert rows[3].split()[5:7] == ["-", "cache"]
