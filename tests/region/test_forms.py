"""verify.region.forms: exact forms of the conditions over the axes."""

from __future__ import annotations

import sympy as sp

from verify.check import base_values
from verify.region.decide import PointChecker
from verify.region.forms import ExactForm
from verify.region.intervals import AXES
from verify.region.ties import GainLaw
from verify.theorems import get_theorem


def test_doilc_tied_condition_has_its_exact_form(puma, doilc_constants):
    # kv_sigma_eta reads k_v - sigma >= 2 k_v / 27 here (eta = mu k_v tied, mu = 4/27)
    theorem = get_theorem("doilc")
    law = GainLaw(puma, theorem, "sigma", "K_v")
    ev = PointChecker(law, base_values(doilc_constants, puma))
    c = next(c for c in theorem.all_conditions if c.id == "kv_sigma_eta")
    form = ExactForm(law, ev.base, set(law.deps), c)
    x, y = AXES["x"], AXES["y"]
    assert sp.simplify(form.margin - (sp.Rational(25, 27) * y - x)) == 0
    assert form.exact_at(sp.Integer(25), sp.Integer(27)) == 1  # on the line: holds, exactly
