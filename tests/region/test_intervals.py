"""verify.region.intervals: outward enclosures of exact forms on the whole grid."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from verify.region.intervals import AXES, NoForm, enclose, enclosure, oriented


def test_enclosures_contain_the_exact_values():
    x, y = AXES["x"], AXES["y"]
    expr = sp.Max(sp.Abs(1 - x), y**2) / (3 * y) - sp.sqrt(x) / 7
    xs = [sp.Rational(k, 3) for k in range(1, 9)]
    ys = [sp.Rational(k, 5) for k in range(1, 6)]
    leaves = {"x": oriented(enclose(xs), "x"), "y": oriented(enclose(ys), "y")}
    lo, hi = enclosure(expr, leaves)
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            exact = expr.xreplace({x: xv, y: yv})
            assert lo[j, i] <= exact <= hi[j, i]
            assert np.nextafter(lo[j, i], np.inf) < hi[j, i] or lo[j, i] == hi[j, i]


def test_a_node_without_an_interval_meaning_is_no_form():
    leaves = {"x": oriented(enclose([sp.Integer(1)]), "x")}
    with pytest.raises(NoForm):
        enclosure(sp.sin(AXES["x"]), leaves)
    with pytest.raises(NoForm):
        enclosure(AXES["x"] * sp.Float(0.1), leaves)
