"""The three-valued verdict on a Lyapunov-like sequence, from values and error estimates."""

from __future__ import annotations

import numpy as np
import pytest

from verify.simulate import verdict as verdict_module
from verify.simulate.result import SimulationDiverged


def _judge(values, errors, **given):
    options = {"measured": True, "diverged": None, "left": None, "integrator": {}} | given
    return verdict_module.judge(np.array(values, float), np.array(errors, float), **options)


def test_a_constant_sequence_resolved_to_1e_3_is_non_increasing():
    judged = _judge([5.0, 5.0, 5.0], [1e-12] * 3)
    assert judged.verdict == "non-increasing"
    assert judged.resolution == pytest.approx(2e-13)
    assert "estimates, not certificates" in judged.reason


def test_a_rise_beyond_the_two_errors_rises():
    judged = _judge([5.0, 4.0, 4.5], [0.1, 0.1, 0.1])
    assert judged.verdict == "rises"
    assert judged.max_increase == pytest.approx(0.5)
    assert judged.reason.startswith("V_3 - V_2 = 0.5 exceeds")


def test_no_rise_at_a_coarse_resolution_is_not_resolved():
    """No rise exceeds e_k + e_{k+1}, but the errors are 1 % of V: nothing is decided."""
    judged = _judge([5.0, 4.0, 4.1], [0.05, 0.05, 0.05])
    assert judged.verdict == "not resolved"
    assert judged.resolution == pytest.approx(0.01)
    assert "r = 0.01 of the largest V, above 0.001" in judged.reason
    as_large = _judge([1e-20, 2e-20], [3e-20, 3e-20])
    assert as_large.verdict == "not resolved"
    assert as_large.reason == "the error is as large as V (r = 1.5)"


def test_an_unmeasured_error_a_stop_or_an_unresolved_integrator_is_not_resolved():
    assert _judge([5.0, 4.0], [0.0, 0.0], measured=False).verdict == "not resolved"
    stopped = SimulationDiverged(3, 0.5, "position error 101 rad of joint 2 exceeds 100 rad")
    judged = _judge([5.0, 4.0], [1e-12, 1e-12], diverged=stopped)
    assert judged.verdict == "not resolved"
    assert "a run that does not finish is never non-increasing" in judged.reason
    judged = _judge([5.0, 4.0], [1e-12, 1e-12], integrator={"cvodes_position_deviation": 0.15})
    assert judged.verdict == "not resolved"
    assert "the integrator does not resolve the loop" in judged.reason
    assert _judge([], [], measured=True).verdict == "not resolved"
