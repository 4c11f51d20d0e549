"""Every trial against the envelope the constants are certified over: the first exit."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from verify.cli import main
from verify.simulate import simulate
from verify.simulate.envelope import TrialEnvelope


def test_a_trial_that_leaves_the_joint_box_is_reported_and_decides_nothing(masses, capsys):
    """A load of -5 N m holds each mass 0.25 rad above q_d = sin t on the first trial (no
    estimate yet): q passes the joint box's upper end 1.05 rad, which q_d (at most 1)
    does not.  The sequence falls, but the theorem's hypothesis is violated."""
    case = masses(-5.0, 4, 3, box=1.05)
    result = simulate(case)
    assert result.finished and np.all(np.diff(result.lyapunov) < 0)
    left = result.envelope_exit
    assert (left.trial, left.joint, left.quantity, left.bound) == (1, "q1", "position", "upper")
    assert left.limit == 1.05 and left.value > 1.05
    q = result.trials[0].signals["q"][:, 0]
    first = int(np.argmax(q > 1.05))
    assert left.time == pytest.approx(result.times[first]) and 0.5 < left.time < 1.6
    assert result.verdict == "not resolved"
    assert "the theorem's hypothesis (every trial stays in the envelope" in result.verdict_reason
    assert left.describe() in result.verdict_reason
    document = json.loads(json.dumps(result.to_json()))
    assert document["envelope"]["exit"] == left.to_json()
    assert document["envelope"]["joints"] == [[-1.05, 1.05]] * 2
    assert main(["simulate", str(case.path)]) == 1
    assert f"envelope: {left.describe()}" in capsys.readouterr().out


def test_a_trial_inside_the_boxes_has_no_exit(masses):
    result = simulate(masses(-5.0, 4, 2))
    assert result.envelope_exit is None
    assert result.to_json()["envelope"]["exit"] is None


def test_velocities_are_bounded_where_the_case_states_an_envelope(masses):
    """The case states velocity_margin = 1: qdot_d = cos t ranges over [cos 2, 1] on [0, 2]."""
    envelope = TrialEnvelope(masses(0.0, 4, 1))
    assert envelope.velocity_hypothesis == "the case states a velocity envelope"
    np.testing.assert_allclose(envelope.velocity, [[np.cos(2.0) - 1.0, 2.0]] * 2, atol=2e-3)
    times = np.array([0.0, 0.5, 1.0])
    qd = np.array([[0.0, 0.0], [0.0, -1.5], [2.5, 0.0]])
    left = envelope.exit(2, times, np.zeros((3, 2)), qd)
    assert (left.trial, left.time, left.joint, left.quantity, left.bound) == (
        2,
        0.5,
        "q2",
        "velocity",
        "lower",
    )


def test_velocities_are_free_where_no_constant_depends_on_them(case):
    """tayebi-thm2 states no velocity envelope and its disturbance depends on time only."""
    envelope = TrialEnvelope(case("tayebi-thm2"))
    assert envelope.velocity_hypothesis is None
    assert np.all(np.isinf(envelope.velocity))
    friction = case("bouakrif-puma560")
    assert TrialEnvelope(friction).velocity_hypothesis == "the case states a velocity envelope"
    # without its [envelope]: l_d is still bounded over a velocity box, so the box binds
    unstated = dataclasses.replace(
        friction, envelope=dataclasses.replace(friction.envelope, velocity_margin=None)
    )
    envelope = TrialEnvelope(unstated)
    assert envelope.velocity_hypothesis == (
        "the friction disturbance depends on the velocity (l_d is bounded over the box)"
    )
    assert np.all(np.isfinite(envelope.velocity))
