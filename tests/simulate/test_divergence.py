"""A run that blows up is reported, with the trial and the time, not raised."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from verify.simulate import POSITION_BOUND, SimulationDiverged, simulate
from verify.simulate.integrate import STIFF_SUBSTEPS


def _with_gain(case, name: str, value: float):
    gains = dict(case.gains)
    gains[name] = np.array(value)
    return dataclasses.replace(case, gains=gains)


def test_huge_gain_blows_up_the_fixed_step_and_is_reported(case, sampled_constants):
    """K_D = 1e6 makes the loop too stiff even for 64 RK4 steps per 1 ms interval.

    With RK4 held at its cap (``substeps=64``: the switch to RODAS3 only
    weighs steps above the caller's floor), RK4 leaves its stability region,
    the state overflows within the first grid interval, and the run stops
    there.
    """
    thm3 = _with_gain(case("tayebi-thm3"), "K_D", 1e6)
    result = simulate(thm3, 3, constants=sampled_constants("tayebi-thm3"), substeps=64)
    assert not result.finished
    assert isinstance(result.diverged, SimulationDiverged)
    assert result.diverged.trial == 1
    assert result.diverged.time == 0.001
    assert "not finite" in result.diverged.reason
    assert result.trials == []
    document = result.to_json()
    assert document["iterations"] == []
    assert document["integrator"]["diverged"] == result.diverged.to_json()
    json.dumps(document)


def test_huge_gain_runs_on_the_stiff_method(case, sampled_constants):
    """Without the floor, the same loop (||J||_inf about 2e7 1/s) runs RODAS3 and finishes.

    RK4 would need 2e7 * 1e-3 / 2.5 = 8700 steps per interval; L-stable
    RODAS3 decays where the loop does, at STIFF_SUBSTEPS steps per interval.
    """
    thm3 = _with_gain(case("tayebi-thm3"), "K_D", 1e6)
    result = simulate(thm3, 3, constants=sampled_constants("tayebi-thm3"))
    assert result.finished
    assert list(result.integrator["methods"]) == ["RODAS3"] * 3
    assert list(result.integrator["substeps"]) == [STIFF_SUBSTEPS] * 3
    assert min(result.integrator["stiffness"]) * 1e-3 / 64 > 2.5
    assert result.integrator["method"].startswith("RODAS3")
    assert np.isfinite(result.lyapunov).all()


def test_unstable_loop_leaves_the_bound(case, sampled_constants):
    """A negative K_P destabilises the true motion: the error grows past the stated bound."""
    thm3 = _with_gain(case("tayebi-thm3"), "K_P", -500.0)
    result = simulate(thm3, 3, constants=sampled_constants("tayebi-thm3"))
    assert not result.finished
    assert result.diverged.trial == 1
    assert 0.0 < result.diverged.time < 1.0
    assert f"exceeds {POSITION_BOUND:g} rad" in result.diverged.reason
