"""The envelope over which the dynamics constants are bounded."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from numbers import Real
from typing import TYPE_CHECKING

import sympy as sp

from verify.bounds import interval as ia
from verify.errors import InputError

if TYPE_CHECKING:
    from verify.model.symbolic import RobotModel

__all__ = ["DEFAULT_VELOCITY", "Envelope"]

DEFAULT_VELOCITY = (-1.0, 1.0)
"""Velocity range of every joint when none is given."""


def _number(value: object, source: str, field: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, Real | sp.Number):
        raise InputError(source, field, f"expected a number, got {type(value).__name__}")
    if isinstance(value, sp.Number):
        if not value.is_finite:
            raise InputError(source, field, f"bound {value} is not finite")
        exact = sp.Rational(value)  # a sympy Float converts exactly
        return Fraction(int(exact.p), int(exact.q))
    number = float(value)
    if not math.isfinite(number):
        raise InputError(source, field, f"bound {value!r} is not finite")
    return Fraction(value) if isinstance(value, int) else Fraction(number)


def _range(value: object, source: str, field: str) -> tuple[Fraction, Fraction]:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 2:
        raise InputError(source, field, "expected a pair (lower, upper)")
    lower = _number(value[0], source, f"{field}.lower")
    upper = _number(value[1], source, f"{field}.upper")
    if lower > upper:
        raise InputError(source, field, f"empty range: lower {float(lower)} > upper {float(upper)}")
    return lower, upper


def _merge(names, defaults, overrides, source: str, field: str):
    ranges = {name: _range(defaults[name], source, f"{field}.{name}") for name in names}
    if overrides is None:
        return ranges
    if not isinstance(overrides, Mapping):
        raise InputError(source, field, "expected a mapping from name to (lower, upper)")
    for name, value in overrides.items():
        if name not in ranges:
            known = ", ".join(names) or "none"
            raise InputError(source, f"{field}.{name}", f"unknown name (known: {known})")
        ranges[name] = _range(value, source, f"{field}.{name}")
    return ranges


def _float_box(ranges: Mapping[str, tuple[Fraction, Fraction]]) -> dict[str, tuple[float, float]]:
    # Outward rounding: the float box contains the exact one.
    return {name: (ia.const(lo)[0], ia.const(hi)[1]) for name, (lo, hi) in ranges.items()}


@dataclass(frozen=True)
class Envelope:
    """Boxes of joint positions, joint velocities and parameters.

    Attributes
    ----------
    joints : dict of str to (float, float)
        Position range of each joint, keyed by the joint's position symbol.
    velocity : dict of str to (float, float)
        Velocity range of each joint, keyed by the velocity symbol; used by
        the constants that depend on velocities (not by ``k_c``, which is
        per unit velocity).
    parameters : dict of str to (sympy.Rational, sympy.Rational)
        Exact interval of each parameter; a single-point interval makes the
        parameter a constant, any other one a box variable.
    source : str
        Where the ranges came from, for error messages.
    """

    joints: Mapping[str, tuple[float, float]]
    velocity: Mapping[str, tuple[float, float]]
    parameters: Mapping[str, tuple[sp.Rational, sp.Rational]]
    source: str = "<arguments>"

    @classmethod
    def from_model(
        cls,
        model: RobotModel,
        velocity: Mapping[str, tuple[float, float]] | None = None,
        joints: Mapping[str, tuple[float, float]] | None = None,
        parameters: Mapping[str, tuple[object, object]] | None = None,
        source: str = "<arguments>",
    ) -> Envelope:
        """The envelope of a model: its joint ranges and parameter intervals, with overrides.

        Parameters
        ----------
        model : verify.model.RobotModel
        velocity : mapping, optional
            Velocity ranges by velocity symbol name; unnamed joints get
            ``DEFAULT_VELOCITY``.
        joints : mapping, optional
            Position ranges overriding the model's, by joint symbol name.
        parameters : mapping, optional
            Parameter intervals overriding the model's, by parameter name.
        source : str
            Reported as the file of an :class:`~verify.errors.InputError`.

        Raises
        ------
        InputError
            For an unknown name, a range that is not a pair of finite
            numbers, or an empty range (lower > upper).
        """
        model_file = str(model.path) if model.path is not None else model.name
        q_names = [str(s) for s in model.q]
        qd_names = [str(s) for s in model.qd]
        joint_defaults = {}
        for name, joint in zip(q_names, model.joints, strict=True):
            joint_defaults[name] = (joint.lower, joint.upper)
            _range(joint_defaults[name], model_file, f"joints.{name}")
        joint_ranges = _merge(q_names, joint_defaults, joints, source, "joints")
        velocity_ranges = _merge(
            qd_names, dict.fromkeys(qd_names, DEFAULT_VELOCITY), velocity, source, "velocity"
        )
        parameter_defaults = {}
        for p in model.parameters:
            parameter_defaults[p.name] = (p.lower, p.upper)
            _range(parameter_defaults[p.name], model_file, f"parameters.{p.name}")
        parameter_ranges = _merge(
            [p.name for p in model.parameters],
            parameter_defaults,
            parameters,
            source,
            "parameters",
        )
        return cls(
            joints=_float_box(joint_ranges),
            velocity=_float_box(velocity_ranges),
            parameters={
                name: (
                    sp.Rational(lo.numerator, lo.denominator),
                    sp.Rational(hi.numerator, hi.denominator),
                )
                for name, (lo, hi) in parameter_ranges.items()
            },
            source=source,
        )
