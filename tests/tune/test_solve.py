"""The scalar searches of tuning end for every margin, however fine."""

from __future__ import annotations

import pytest

from verify.tune.solve import _bisect, _scale_factor


@pytest.mark.parametrize("rel", [1e-9, 1e-301, 0.0])
def test_bisection_ends_at_the_float_resolution(rel):
    # `tune --margin 1e-300` asks the scale search for a tenth of the margin: no float
    # pair is that close, and the loop once ran for ever
    calls = []

    def pred(x: float) -> bool:
        calls.append(x)
        return x >= 1.2345

    found = _bisect(pred, 1.0, 2.0, rel)
    assert 1.2345 <= found <= 1.2345 * (1 + max(rel, 1e-15))
    assert len(calls) < 200


def test_the_scale_factor_ends_for_a_margin_of_1e_300():
    assert _scale_factor(lambda k: k >= 3.0, 1e-301) == pytest.approx(3.0, rel=1e-15)
