"""Disturbance bounds l_d in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verify.bounds import coulomb_viscous, elementary, random_sine, revised_friction
from verify.bounds.disturbance import scaled
from verify.errors import InputError

C1 = [1.0, 2.0]
C2 = [0.5, 1.0]
VELOCITY = [(-1.0, 1.0), (0.0, 2.0)]


def _friction(v: np.ndarray) -> np.ndarray:
    return np.array(C1) * np.sign(v) + np.array(C2) * v


def test_coulomb_viscous_by_hand() -> None:
    # Joint 1: |sign(v) + v/2| on [-1, 1] peaks at the ends (1.5); joint 2: at 2 (2 + 2).
    bound = coulomb_viscous(C1, C2, VELOCITY)
    exact = math.hypot(1.5, 4.0)
    assert bound.lower <= exact <= bound.upper
    assert bound.gap < 1e-14


def test_coulomb_limit_at_zero_velocity() -> None:
    """With a negative viscous coefficient the supremum is the limit |c1| at qd -> 0+."""
    bound = coulomb_viscous([1.0], [-3.0], [(0.0, 0.5)])
    assert bound.lower <= 1.0 <= bound.upper
    assert 0.0 < bound.witness["qd[1]"] < 1e-300


def test_revised_friction_bracket_contains_samples() -> None:
    K, scale = 3.0, 0.2
    bound = revised_friction(C1, C2, VELOCITY, K, scale)
    rng = np.random.default_rng(3)
    lo, hi = np.array(VELOCITY).T
    v = lo + rng.random((10_000, 2)) * (hi - lo)
    tau = rng.uniform(-10, 10, (10_000, 2))
    d = _friction(v)
    t_r = np.clip(tau, -K, K)
    d_r = d + (t_r - d) * np.exp(-((v / scale) ** 2))
    assert np.linalg.norm(d_r, axis=1).max() <= bound.upper
    assert bound.upper == pytest.approx(math.hypot(max(1.5, K), max(4.0, K)))
    assert bound.lower <= bound.estimate <= bound.upper
    # 0 lies in both ranges, where exp = 1 and |d_r| reaches K; joint 2 reaches |d| near 2.
    # the lower end is a hypot of two certified per-joint lower ends: at most 16 outward
    # roundings of relative 2 EXP_ERROR (exp's allowance, the largest) below the exact value
    allowance = 2 * elementary.EXP_ERROR
    assert bound.lower >= math.hypot(K, 4.0 * (1 - math.exp(-100))) * (1 - 16 * allowance)


def test_random_sine() -> None:
    assert random_sine(3, 10.0).lower <= math.sqrt(3) <= random_sine(3, 10.0).upper
    short = random_sine(2, 0.5)
    assert short.lower <= math.sqrt(2) * math.sin(0.5) <= short.upper
    # each end of sin(0.5) is widened by 2 TRIG_ERROR; sqrt(2) and the product round each
    # end outward twice more, by 2^-51 relative each (verify.bounds.interval, Rounding)
    assert short.gap < 4 * elementary.TRIG_ERROR / math.sin(0.5) + 4 * 2 * 2.0**-51
    assert short.witness["t"] == 0.5
    at_zero = random_sine(1, 0.0)
    assert at_zero.lower == 0.0 and at_zero.upper < 1e-14  # sin widened by 2^-49


@pytest.mark.parametrize("factor", [1.0, 0.3, 2.5, 0.0])
def test_a_scaled_bound_contains_the_scaled_value(factor) -> None:
    """Tayebi's amplitude times sqrt(2) sin 0.5: the product of the ends, rounded outward."""
    unit = random_sine(2, 0.5)
    bound = scaled(unit, factor, "the amplitude")
    exact = factor * math.sqrt(2) * math.sin(0.5)
    assert bound.lower <= exact <= bound.upper
    # the unit's width times the factor; each end's product rounded (half an ulp) and then
    # widened by 2^-51 of itself and 2^-1022 (verify.bounds.interval): under 3 * 2^-51 of the
    # end and 2^-1021 in all
    width = factor * (unit.upper - unit.lower) * (1 + 2.0**-52)
    assert bound.upper - bound.lower <= width + 3 * 2.0**-51 * factor * unit.upper + 2.0**-1021
    assert bound.lower >= 0.0  # the bound of a norm
    assert bound.method.endswith(f"; times the amplitude {factor:g}")
    assert bound.estimate == unit.estimate * factor


def test_only_a_nonnegative_factor_scales_a_bound() -> None:
    """A bound is of a norm: a negative factor is a caller's error, never a negative l_d."""
    with pytest.raises(ValueError, match="nonnegative"):
        scaled(random_sine(2, 0.5), -2.5, "the amplitude")


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: coulomb_viscous([1.0, 2.0], [1.0], VELOCITY), "c2"),
        (lambda: coulomb_viscous([math.nan, 1.0], C2, VELOCITY), "c1"),
        (lambda: coulomb_viscous(C1, C2, [(1.0, 0.0), (0.0, 1.0)]), "velocity[1]"),
        (lambda: coulomb_viscous(C1, C2, [(0.0, 1.0)]), "velocity"),
        (lambda: revised_friction(C1, C2, VELOCITY, -1.0, 0.1), "K"),
        (lambda: revised_friction(C1, C2, VELOCITY, 1.0, 0.0), "l"),
        (lambda: random_sine(0, 1.0), "n"),
        (lambda: random_sine(2, -1.0), "T"),
        (lambda: random_sine(2, math.inf), "T"),
    ],
)
def test_bad_arguments_raise_input_error(call, field) -> None:
    with pytest.raises(InputError) as caught:
        call()
    assert caught.value.field == field
