"""Soundness of the interval primitives, refereed by python-flint at 200 bits."""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest

from verify.bounds import elementary
from verify.bounds import interval as ia

flint.ctx.prec = 200
RNG_SEED = 20240601


def _random_intervals(n: int, scale: float, seed: int) -> ia.Interval:
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-scale, scale, n)
    # Widths from tiny to very wide, including exact points.
    width = np.where(rng.random(n) < 0.1, 0.0, 10.0 ** rng.uniform(-12, 1.2, n))
    return centre - width * rng.random(n), centre + width * rng.random(n)


def _contains(lo: float, hi: float, ball: flint.arb) -> bool:
    """Whether [lo, hi] certainly contains the ball."""
    return bool(flint.arb(lo) <= ball) and bool(ball <= flint.arb(hi))


def _assert_encloses(result: ia.Interval, balls: list[flint.arb]) -> None:
    lo, hi = result
    bad = [i for i, b in enumerate(balls) if not _contains(float(lo[i]), float(hi[i]), b)]
    assert not bad, (
        f"{len(bad)} enclosures miss, e.g. [{lo[bad[0]]}, {hi[bad[0]]}] vs {balls[bad[0]]}"
    )


UNARY = {
    "sin": (ia.sin, lambda x: x.sin(), 30.0),
    "cos": (ia.cos, lambda x: x.cos(), 30.0),
    "exp": (ia.exp, lambda x: x.exp(), 20.0),
    "sqr": (ia.sqr, lambda x: x * x, 1e3),
    "abs": (ia.abs_, abs, 1e3),
    "cube": (lambda a: ia.pow_int(a, 3), lambda x: x**3, 50.0),
    "fourth": (lambda a: ia.pow_int(a, 4), lambda x: x**4, 50.0),
    "fifth": (lambda a: ia.pow_int(a, 5), lambda x: x**5, 20.0),
}


@pytest.mark.parametrize("name", sorted(UNARY))
def test_unary_encloses_the_range(name: str) -> None:
    """Every primitive contains the exact image of its argument interval.

    flint's ball arithmetic on the hull of [lo, hi] is itself an enclosure
    of the range that may be wider than the truth, so the test checks the
    exact values at the endpoints, at interior points and at the extrema of
    sin and cos, which together span the range.
    """
    ours, theirs, scale = UNARY[name]
    lo, hi = _random_intervals(400, scale, RNG_SEED)
    result = ours((lo, hi))
    rng = np.random.default_rng(1)
    for t in (0.0, 1.0, *rng.random(3)):
        points = lo + t * (hi - lo)
        balls = [theirs(flint.arb(float(p))) for p in np.clip(points, lo, hi)]
        _assert_encloses(result, balls)
    if name in ("sin", "cos"):
        # The extrema (k + 1/2) pi of sin and k pi of cos inside [lo, hi] span the rest.
        offset = 0.5 if name == "sin" else 0.0
        for i in range(lo.size):
            k = np.arange(np.floor(lo[i] / np.pi) - 1, np.ceil(hi[i] / np.pi) + 2)
            for kk in k:
                x = (flint.arb(float(kk)) + offset) * flint.arb.pi()
                if flint.arb(lo[i]) <= x <= flint.arb(hi[i]):
                    extremum = flint.arb(1.0 if int(kk) % 2 == 0 else -1.0)  # exactly +-1
                    _assert_encloses((result[0][i : i + 1], result[1][i : i + 1]), [extremum])


def _exact(name: str, x: flint.arb, y: flint.arb) -> flint.arb:
    if name == "add":
        return x + y
    if name == "sub":
        return x - y
    if name == "mul":
        return x * y
    return x / y


@pytest.mark.parametrize("name", ["add", "sub", "mul", "div"])
def test_binary_encloses_all_combinations(name: str) -> None:
    ours = {"add": ia.add, "sub": ia.sub, "mul": ia.mul, "div": ia.div}[name]
    a = _random_intervals(300, 100.0, 2)
    b = _random_intervals(300, 100.0, 3)
    lo, hi = ours(a, b)
    bounded = np.isfinite(lo) & np.isfinite(hi)
    assert name == "div" or bounded.all()
    for ta in (0.0, 0.3, 1.0):
        for tb in (0.0, 0.7, 1.0):
            x = np.clip(a[0] + ta * (a[1] - a[0]), *a)
            y = np.clip(b[0] + tb * (b[1] - b[0]), *b)
            keep = np.flatnonzero(bounded)
            balls = [_exact(name, flint.arb(float(x[i])), flint.arb(float(y[i]))) for i in keep]
            _assert_encloses((lo[keep], hi[keep]), balls)


def test_division_by_an_interval_containing_zero_is_unbounded() -> None:
    lo, hi = ia.div((np.array([1.0]), np.array([2.0])), (np.array([-1.0]), np.array([1.0])))
    assert lo[0] == -np.inf and hi[0] == np.inf


def test_sqrt_and_tan_enclose() -> None:
    lo, hi = _random_intervals(300, 50.0, 4)
    lo, hi = np.abs(lo), np.abs(lo) + (hi - lo)
    result = ia.sqrt((lo, hi))
    _assert_encloses(result, [flint.arb(float(x)).sqrt() for x in lo])
    _assert_encloses(result, [flint.arb(float(x)).sqrt() for x in hi])
    a, b = _random_intervals(300, 3.0, 5)
    t = ia.tan((a, b))
    for x, lo_i, hi_i in zip(a, *t, strict=True):
        if np.isfinite(lo_i):
            assert _contains(float(lo_i), float(hi_i), flint.arb(float(x)).tan())
    # An interval around pi/2 holds a pole.
    pole = ia.tan((np.array([1.5]), np.array([1.6])))
    assert pole[0][0] == -np.inf and pole[1][0] == np.inf


def test_wide_trig_intervals_are_the_full_range() -> None:
    lo, hi = ia.sin((np.array([-100.0, 0.0]), np.array([100.0, 7.0])))
    assert list(lo) == [-1.0, -1.0] and list(hi) == [1.0, 1.0]


def test_trig_enclosures_are_tight() -> None:
    """Away from extrema the width exceeds the exact one by at most twice the widening
    (2 TRIG_ERROR each side) plus the two values' errors (TRIG_ERROR each)."""
    lo = np.linspace(0.1, 1.4, 50)
    result = ia.sin((lo, lo + 0.01))
    exact = np.array([float((flint.arb(x + 0.01)).sin() - flint.arb(x).sin()) for x in lo])
    assert np.all(result[1] - result[0] - exact <= 6 * elementary.TRIG_ERROR)


def test_constants_enclose_exact_rationals() -> None:
    for value in (Fraction(257, 100), Fraction(-1, 3), Fraction(2, 1), Fraction(10**30 + 1, 7)):
        lo, hi = ia.const(value)
        assert Fraction(lo) <= value <= Fraction(hi)
        assert np.nextafter(lo, np.inf) >= hi
    assert ia.const(0.25) == (0.25, 0.25)


def test_rounding_helpers_move_outward() -> None:
    x = np.array([1.0, -1.0, 0.0, 1e-310, 3.5e300])
    assert np.all(ia.down(x) < x) and np.all(ia.up(x) > x)


def test_nan_is_sanitised_to_the_whole_line() -> None:
    """sqrt of an interval reaching below 0 is undefined there: NaN, read as unbounded."""
    lo, hi = ia.sanitize(ia.sqrt((np.array([-1.0]), np.array([4.0]))))
    assert lo[0] == -np.inf and hi[0] == np.inf


def test_sin_cos_and_mul_point_give_the_bits_of_the_audited_primitives() -> None:
    """``sin_cos`` is ``(sin, cos)`` and ``mul_point(x, b)`` is ``mul((x, x), b)``, bit for
    bit, on wide, point, unbounded and NaN arguments (so the audit above covers them)."""

    def same(got: ia.Interval, expected: ia.Interval) -> bool:
        return all(np.array_equal(g, e, equal_nan=True) for g, e in zip(got, expected, strict=True))

    with np.errstate(all="ignore"):  # the unbounded and NaN cases are the point
        a = _random_intervals(2000, 30.0, RNG_SEED + 7)
        specials = (
            np.array([np.nan, -np.inf, 0.0, -1e300, 2.0**21, 1.0]),
            np.array([1.0, 0.0, np.inf, 1e300, 2.0**21, np.nan]),
        )
        for angle in (a, specials):
            sin, cos = ia.sin_cos(angle)
            assert same(sin, ia.sin(angle)) and same(cos, ia.cos(angle))
        x = np.random.default_rng(RNG_SEED).uniform(-5.0, 5.0, 2000)
        x[:6] = [0.0, -0.0, np.inf, -np.inf, np.nan, 1e-310]
        unbounded, zero = (np.full(2000, -np.inf), np.zeros(2000)), (np.zeros(2000),) * 2
        for b in (a, unbounded, zero):
            assert same(ia.mul_point(x, b), ia.mul((x, x), b))
