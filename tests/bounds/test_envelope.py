"""Envelope construction and validation."""

from __future__ import annotations

import math

import pytest
import sympy as sp

from verify.bounds import DEFAULT_VELOCITY, Envelope
from verify.errors import InputError


def test_defaults_come_from_the_model(planar) -> None:
    envelope = Envelope.from_model(planar())
    assert envelope.joints["q1"] == (-3.141592653589793, 3.141592653589793)
    assert envelope.velocity == {"qd1": DEFAULT_VELOCITY, "qd2": DEFAULT_VELOCITY}
    assert envelope.parameters["g"] == (sp.Rational(981, 100), sp.Rational(981, 100))


def test_overrides_are_exact_and_rounded_outward(planar) -> None:
    envelope = Envelope.from_model(
        planar(), velocity={"qd2": (-2, 3)}, parameters={"m1": (sp.Rational(1, 3), 1)}
    )
    assert envelope.velocity["qd2"] == (-2.0, 3.0)
    assert envelope.parameters["m1"] == (sp.Rational(1, 3), sp.Integer(1))


@pytest.mark.parametrize(
    ("kwargs", "field", "reason"),
    [
        ({"joints": {"q1": (1.0, 0.0)}}, "joints.q1", "empty range"),
        ({"joints": {"q1": (math.nan, 1.0)}}, "joints.q1.lower", "not finite"),
        ({"velocity": {"qd1": (-math.inf, 1.0)}}, "velocity.qd1.lower", "not finite"),
        ({"velocity": {"qd9": (0.0, 1.0)}}, "velocity.qd9", "unknown name"),
        ({"velocity": {"qd1": (0.0,)}}, "velocity.qd1", "pair"),
        ({"velocity": {"qd1": "0 1"}}, "velocity.qd1", "pair"),
        ({"joints": {"q2": ("a", 1.0)}}, "joints.q2.lower", "number"),
        ({"joints": [("q1", (0, 1))]}, "joints", "mapping"),
        ({"parameters": {"m1": (2, 1)}}, "parameters.m1", "empty range"),
        ({"parameters": {"m1": (sp.nan, 1)}}, "parameters.m1.lower", "not finite"),
    ],
)
def test_bad_envelopes_raise_input_error(planar, kwargs, field, reason) -> None:
    with pytest.raises(InputError) as caught:
        Envelope.from_model(planar(), source="case.toml", **kwargs)
    assert caught.value.file == "case.toml"
    assert caught.value.field == field
    assert reason in caught.value.reason
