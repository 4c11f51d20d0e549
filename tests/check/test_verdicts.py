"""Tests of :mod:`verify.check.verdicts`: what an undecided condition's note advises."""

from __future__ import annotations

import numpy as np

from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.case import load_case
from verify.check import case_constants
from verify.check.verdicts import evaluate_case, validate_case


def test_an_undecided_condition_names_what_narrows_its_constant_as_measured():
    """The note said "larger --budget if its bound stopped by budget" whatever the bound's
    record (the UR5's beta1: 40,000 boxes moved its lower end from -259 to -55.7, issue 28);
    it now states the measured movement and that the budget will not close the gap (here a
    tenfold budget moved the lower end from 0.3 to 0.5: the gap 0.72 -> 0.54)."""
    case = load_case("bouakrif-puma560")
    # sigma^2 = 3600 above 2 psi at beta1's upper end (about 3,000), not at its lower
    case = case.with_gains({**case.gains, "sigma": np.array(60.0)})
    catalogue = validate_case(case)
    needed = {c for t in catalogue for c in t.constants}
    constants, _, _ = case_constants(case, needed)
    top = constants["beta1"].upper
    history = ((256, 0.1, top), (4096, 0.3, top), (40000, 0.5, top))
    constants["beta1"] = Bound(
        "beta1", Value(0.5, top, top), stopped_by="budget", boxes=40000, history=history
    )
    result = evaluate_case(case, constants, catalogue, tol=1e-3)[0]
    condition = next(c for c in result.conditions if c.id == "sigma2_ge_2psi")
    assert condition.verdict == "undecided"
    assert condition.note.startswith("undecided: refine beta1 (stopped by its budget after 40,000")
    assert "[0.3, 1.08115] to [0.5, 1.08115]" in condition.note
    assert "a larger --budget will not close it at the observed rate" in condition.note
    assert "if its bound stopped by budget" not in condition.note
