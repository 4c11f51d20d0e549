"""verify.region.ties: the gains at a map's point, the law's ties applied."""

from __future__ import annotations

import sympy as sp

from verify.region import case_at, default_axes
from verify.theorems import get_theorem


def test_doilc_ties_hold_at_every_point(puma):
    # K_p = sigma K_v, eta = mu K_v at the case's mu = 4/27, when the axes are sigma and K_v
    point = case_at(puma, "doilc", "sigma", "K_v", sp.Integer(3), sp.Integer(10))
    gains = point.exact_gains
    assert gains["sigma"][()] == 3 and gains["K_v"][()] == 10
    assert gains["K_p"][()] == 30 and gains["eta"][()] == sp.Rational(40, 27)
    assert default_axes(get_theorem("doilc")) == ("sigma", "K_v")
