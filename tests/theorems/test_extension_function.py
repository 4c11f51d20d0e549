r"""A theorem with a new declared function, added from this module alone, works everywhere.

The function is the spectral radius of a symmetric matrix, declared here in
one definition (:class:`spectral_radius`: its exact meaning, its meaning on a
diagonal matrix, its LaTeX) and nothing else; the theorem is Tayebi's
Theorem 1 with a P-type learning condition ``rho(I - L) < 1`` on a new
learning gain ``L`` added, written as the expression ``1 > rho(I - L)``; its
case is the bundled tayebi-thm1 with the new id and ``L`` written in
tmp_path.  Check decides it exactly, the region map draws it by its exact
form (``L`` is an axis), tune says cleanly that it has no convex statement
(the function declares no cvxpy meaning), and the report's HTML carries it.
No other file is touched.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import pytest
import sympy as sp

from verify.case import load_case
from verify.check import check_case
from verify.cli import main
from verify.errors import InputError
from verify.region import region_map
from verify.report.build import build_report
from verify.theorems import Condition, GainSpec, get_theorem, register
from verify.theorems import symbolic as sy
from verify.theorems.values import Value, eigen_value
from verify.tune import tune

NEW = "ailc-1-learning"


class spectral_radius(sy.Declared):
    r"""``max |lambda_i(A)|`` of a symmetric matrix, exactly (``\rho``)."""

    tex = r"\rho"

    @staticmethod
    def exact(it: Any, a: sp.MatrixBase) -> Value:
        return (-eigen_value(a, "min")).maximum(eigen_value(a, "max"))

    @staticmethod
    def diagonal(it: Any, a: Any) -> sp.Expr:
        # a diagonal matrix's eigenvalues are its entries
        return sp.Max(*(sp.Abs(e) for e in a.entries))


base = get_theorem("ailc-1")
register(
    dataclasses.replace(
        base,
        id=NEW,
        title="Theorem 1 with a P-type learning condition",
        gains=(*base.gains, GainSpec("L", "n", None, "learning gain", "L")),
        axes=("L", "K_D"),
        conditions=(
            *base.conditions,
            Condition(
                "rho_learning",
                r"\rho(I - L) < 1",
                "invented: a P-type ILC contraction",
                sp.Integer(1),
                spectral_radius(sy.IDENTITY - sy.matrix("L")),
                relation=">",
            ),
        ),
    ),
    replace=True,
)


def _case(tmp_path, learning: str):
    """The bundled tayebi-thm1 case naming the new theorem, with L = ``learning``."""
    text = load_case("tayebi-thm1").path.read_text(encoding="utf-8")
    text = text.replace('theorems = ["ailc-1"]', f'theorems = ["{NEW}"]')
    text = text.replace("Gamma = 10\n", f"Gamma = 10\nL = {learning}\n")
    path = tmp_path / f"learning-{learning}.toml"
    path.write_text(text, encoding="utf-8")
    return load_case(path)


@pytest.mark.parametrize(("learning", "verdict"), [("0.5", "holds"), ("2", "fails")])
def test_check_decides_the_new_function_exactly(tmp_path, learning, verdict):
    (result,) = check_case(_case(tmp_path, learning)).theorems
    condition = next(c for c in result.conditions if c.id == "rho_learning")
    # rho((1 - L) I) = |1 - L|, exactly: 1/2 against 1, or 1 against 1 (not < 1)
    assert condition.verdict == verdict
    assert condition.rhs.known == abs(1 - sp.Rational(learning))
    assert condition.numbers.startswith(r"1 > \rho")


def test_region_draws_it_by_its_exact_form(tmp_path, capsys):
    case = _case(tmp_path, "0.5")
    report = check_case(case)
    r = region_map(case, NEW, report.constants, ranges="0,3,0,20", size=6)
    assert r.x.gain == "L" and r.how["rho_learning"].startswith("exact form")
    # |1 - L| < 1 exactly for 0 < L < 2: the cell centres 0.25 .. 2.75
    assert [r.verdict_at(v, 10, "rho_learning") for v in (0.25, 1.75, 2.25)] == [
        "holds",
        "holds",
        "fails",
    ]
    assert main(["region", str(case.path), "--theorem", NEW, "--size", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["x"]["gain"] == "L"


def test_tune_says_it_is_not_supported(tmp_path, capsys):
    case = _case(tmp_path, "0.5")
    with pytest.raises(InputError, match="not supported for this theorem"):
        tune(case, NEW)
    assert main(["tune", str(case.path), "--theorem", NEW]) == 2
    # one line (beside the progress lines), naming the condition and the function
    (line,) = [x for x in capsys.readouterr().err.splitlines() if "error" in x]
    assert "not supported for this theorem" in line and "rho_learning" in line
    assert "no cvxpy form for spectral_radius" in line


def test_report_carries_it(tmp_path):
    report = build_report(_case(tmp_path, "0.5"), simulate=False)
    assert NEW in report.html and "rho_learning" in report.html
    assert "certified region of " + NEW in report.html
