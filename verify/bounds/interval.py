"""Vectorised interval arithmetic with outward rounding, on numpy arrays.

An interval is a pair ``(lo, hi)`` of float64 arrays (or Python floats for
constants) of a common broadcast shape; every function here returns a pair
that encloses the exact real range of the operation over the input
intervals.  NumPy cannot switch the rounding mode, so each rounded result
is pushed outward after the fact.

Rounding
--------
For a result ``x = fl(s)`` of one correctly rounded operation (``+ - * /``
and ``sqrt`` are correctly rounded in IEEE 754), ``|s - x| <= max(2^-53 |x|,
2^-1075)``.  :func:`down` returns ``x - (2^-51 |x| + 2^-1022)``; with the
roundings of that expression itself it stays at least ``2^-53 |x| +
2^-1075`` below ``x`` (the factor 4 in the relative term and the normal
number in the absolute term leave room for them), so ``down(x) <= s``;
likewise ``up(x) >= s``.  This costs two ulps of width where ``nextafter``
would cost one, but on 4 10^4 elements it takes 61 us against 459 us for
``np.nextafter`` on this machine.  Both helpers are nondecreasing in ``x``, which makes
``down(min_i fl(p_i)) <= min_i p_i`` for the products of :func:`mul`.

Elementary functions
--------------------
``sin``, ``cos`` and ``exp`` of the endpoints come from
:mod:`verify.bounds.elementary`, built from IEEE basic operations alone, so
that the enclosures have the same bits on every processor (the platform's
``sin``, ``cos`` and ``exp`` are not, there is why); their proven errors,
``2^-49`` absolute for sin and cos (``|x| <= 2^20``; beyond, the enclosure
is ``[-1, 1]``) and ``2^-46`` relative for exp, are widened by twice as much,
which also covers the rounding of the widening itself.  ``tan`` divides
the enclosures of sin and cos at its endpoints as intervals.

Extrema of sin and cos (and poles of tan) inside an interval are located
with a test that errs towards "inside": an extremum within ``2^-40 (1 +
|lo| + |hi|)`` of the interval counts as inside, which only widens.

Overflow and infinities
-----------------------
An infinite end means "unbounded".  A lower end is never ``+inf`` and an
upper end never ``-inf``: a finite real that overflows to ``inf`` is at
least the largest finite float, so :func:`down` maps ``+inf`` to it (and
:func:`up` maps ``-inf`` to its negative).  ``exp([710, 710])`` is thus
``[1.797e308, inf]``, not ``[inf, inf]``.  With that invariant, ``add`` and
``sub`` never meet ``inf - inf``; ``mul`` takes ``0 * inf`` as 0 (each real
of the other factor times 0 is 0); ``div`` takes ``inf / inf`` as the
unbounded range of the right sign.  The audit of every primitive against
python-flint, at both ends and with overflowing and infinite arguments, is
``tests/bounds/test_interval.py``.

Undefined results
-----------------
Division and ``tan`` return ``[-inf, inf]`` where the denominator or a pole
may lie in the interval; ``sqrt`` of an interval reaching below 0 is NaN
(undefined on part of it: a sound enclosure of the defined part would let a
constant be certified over an envelope where its expression is undefined).
Every function here propagates NaN, and :func:`sanitize` turns a NaN bound
into the infinite one, which is the sound reading of "undefined".

Why NumPy rather than python-flint
----------------------------------
Measured with ``benchmarks/bench_bounds.py`` on the six distinct PUMA 560
inertia entries over 10^4 random boxes, on the 2-core reference machine:
this module 6.6-7.5 ms (plus 4 ms to compile the tape once), python-flint
``arb`` balls 384-387 ms, a factor of 51-58, and that with flint given the
favourable setting of a ``lambdify``-generated function per box (its
rational coefficients then enter as floats).  The enclosure widths agree
(mean largest width 0.205 here, 0.213 with flint).  Branch and bound bounds
tens of thousands of boxes per constant, so NumPy does the work and flint
is the independent referee of the tests.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from verify.bounds import elementary

__all__ = [
    "PI_HI",
    "PI_LO",
    "Interval",
    "abs_",
    "add",
    "const",
    "cos",
    "div",
    "down",
    "exp",
    "intersect",
    "mag",
    "mid",
    "mig",
    "mul",
    "mul_point",
    "neg",
    "pow_int",
    "sanitize",
    "scale",
    "sign",
    "sin",
    "sin_cos",
    "sqr",
    "sqrt",
    "sub",
    "tan",
    "up",
]

Interval = tuple[np.ndarray, np.ndarray]

_REL = 2.0**-51
_ABS = 2.0**-1022
_TRIG_ABS = 2.0 * elementary.TRIG_ERROR  # the proven error plus room for the widening's rounding
_EXP_REL = 2.0 * elementary.EXP_ERROR
_TRIG_LIMIT = elementary.TRIG_LIMIT
_LATTICE_SLACK = 2.0**-40
PI_LO = float(np.pi)
"""The float below pi (3.141592653589793 < pi)."""
PI_HI = float(np.nextafter(np.pi, np.inf))
"""The float above pi."""
_TWO_PI = 2.0 * PI_LO
_HALF_PI = 0.5 * PI_LO
_MAX = float(np.finfo(float).max)


def down(x):
    """A float at most the exact result that rounded to ``x`` (see module docstring).

    ``+inf`` (an overflow) becomes the largest finite float.
    """
    with np.errstate(invalid="ignore"):
        return np.where(x == np.inf, _MAX, x - (np.abs(x) * _REL + _ABS))


def up(x):
    """A float at least the exact result that rounded to ``x``; ``-inf`` becomes ``-max``."""
    with np.errstate(invalid="ignore"):
        return np.where(x == -np.inf, -_MAX, x + (np.abs(x) * _REL + _ABS))


def const(value: Fraction | int | float) -> tuple[float, float]:
    """Enclosure of an exact rational (or float) number by two floats.

    Parameters
    ----------
    value : fractions.Fraction, int or float
        The exact value; sympy Rationals should be passed as
        ``Fraction(p, q)``.

    Returns
    -------
    (float, float)
        ``lo <= value <= hi``, equal when the value is a float.
    """
    exact = Fraction(value)
    nearest = float(exact)  # int / int true division is correctly rounded
    if Fraction(nearest) == exact:
        return nearest, nearest
    if Fraction(nearest) < exact:
        return nearest, float(np.nextafter(nearest, np.inf))
    return float(np.nextafter(nearest, -np.inf)), nearest


def mid(a: Interval):
    """Midpoint of the interval (a float inside it, not rounded outward)."""
    return 0.5 * a[0] + 0.5 * a[1]


def mag(a: Interval):
    """Magnitude ``max |x|`` over the interval (exact)."""
    return np.maximum(-a[0], a[1])


def mig(a: Interval):
    """Mignitude ``min |x|`` over the interval (exact)."""
    return np.maximum(np.maximum(a[0], -a[1]), 0.0)


def sanitize(a: Interval) -> Interval:
    """Replace NaN bounds by the infinite bound on the same side."""
    lo, hi = a
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


def intersect(a: Interval, b: Interval) -> Interval:
    """Intersection of two enclosures of the same quantity (both sound, so is this)."""
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def _outward(lo, hi) -> Interval:
    """``(down(lo), up(hi))`` for freshly computed bounds, in place where they are arrays."""
    if not (isinstance(lo, np.ndarray) and isinstance(hi, np.ndarray)):
        return down(lo), up(hi)
    # Same arithmetic as down/up, without the temporaries (this is the innermost loop).
    overflow_lo = lo == np.inf
    overflow_hi = hi == -np.inf
    t = np.abs(lo)
    t *= _REL
    t += _ABS
    lo -= t
    np.abs(hi, out=t)
    t *= _REL
    t += _ABS
    hi += t
    if overflow_lo.any():
        lo[overflow_lo] = _MAX
    if overflow_hi.any():
        hi[overflow_hi] = -_MAX
    return lo, hi


def neg(a: Interval) -> Interval:
    """``-a`` (exact)."""
    return -a[1], -a[0]


def add(a: Interval, b: Interval) -> Interval:
    """``a + b``."""
    lo, hi = a[0] + b[0], a[1] + b[1]
    if np.shape(lo) != np.shape(hi):  # one bound broadcast wider than the other
        return down(lo), up(hi)
    return _outward(lo, hi)


def sub(a: Interval, b: Interval) -> Interval:
    """``a - b``."""
    lo, hi = a[0] - b[1], a[1] - b[0]
    if np.shape(lo) != np.shape(hi):
        return down(lo), up(hi)
    return _outward(lo, hi)


def _defined(x, *operands):
    """``x`` with NaN replaced by 0 where no operand is NaN (``0 * inf`` of endpoints)."""
    nan_input = np.zeros(np.shape(x), dtype=bool)
    for o in operands:
        nan_input = nan_input | np.isnan(o)
    return np.where(np.isnan(x) & ~nan_input, 0.0, x)


def mul(a: Interval, b: Interval) -> Interval:
    """``a * b`` from the four endpoint products (``0 * inf`` counts as 0)."""
    p1 = a[0] * b[0]
    p2 = a[0] * b[1]
    p3 = a[1] * b[0]
    p4 = a[1] * b[1]
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    if np.isnan(lo).any() or np.isnan(hi).any():
        # Rare (an unbounded factor times one containing 0): redo with 0 * inf = 0.
        ends = (a[0], a[1], b[0], b[1])
        p1, p2, p3, p4 = (_defined(p, *ends) for p in (p1, p2, p3, p4))
        lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
        hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return _outward(lo, hi)


def mul_point(x, b: Interval) -> Interval:
    """``x * b`` for a point factor ``x`` (floats): the bounds of ``mul((x, x), b)``.

    With equal ends of ``x`` two of the four endpoint products of :func:`mul`
    are repeats, so two are computed.
    """
    p, q = x * b[0], x * b[1]
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    if np.isnan(lo).any() or np.isnan(hi).any():
        return mul((x, x), b)  # 0 * inf or a NaN operand: mul's own rules
    return _outward(lo, hi)


def scale(a: Interval, c: tuple[float, float]) -> Interval:
    """``c * a`` for a constant interval ``c`` that does not contain zero in its interior.

    With ``c`` of one sign only two of the four products of :func:`mul` per
    bound are candidates.
    """
    c_lo, c_hi = c
    if c_lo == c_hi == 0.0:
        zero = np.zeros(np.broadcast_shapes(np.shape(a[0]), np.shape(a[1])))
        nan = np.isnan(a[0]) | np.isnan(a[1])
        return np.where(nan, np.nan, zero), np.where(nan, np.nan, zero)
    if c_lo == c_hi:
        if c_lo >= 0.0:
            return down(c_lo * a[0]), up(c_lo * a[1])
        return down(c_lo * a[1]), up(c_lo * a[0])
    if c_lo >= 0.0:
        lo = np.minimum(c_lo * a[0], c_hi * a[0])
        hi = np.maximum(c_lo * a[1], c_hi * a[1])
    elif c_hi <= 0.0:
        lo = np.minimum(c_lo * a[1], c_hi * a[1])
        hi = np.maximum(c_lo * a[0], c_hi * a[0])
    else:
        return mul(a, (c_lo, c_hi))
    return down(lo), up(hi)


def sqr(a: Interval) -> Interval:
    """``a**2``, tight even when ``a`` contains zero."""
    m = mig(a)
    big = mag(a)
    return np.maximum(down(m * m), 0.0), up(big * big)


def _pow_nonneg(x, k: int, rounding):
    """``x**k`` for ``x >= 0`` by binary powering, each product rounded with ``rounding``."""
    result = None
    base = x
    while k:
        if k & 1:
            result = base if result is None else rounding(result * base)
        k >>= 1
        if k:
            base = rounding(base * base)
    return result


def _down0(x):
    return np.maximum(down(x), 0.0)


def pow_int(a: Interval, k: int) -> Interval:
    """``a**k`` for an integer ``k >= 1`` (even powers use mignitude and magnitude)."""
    if k < 1:
        raise ValueError("pow_int needs an exponent >= 1")
    if k == 1:
        return a
    if k == 2:
        return sqr(a)
    if k % 2 == 0:
        return _pow_nonneg(mig(a), k, _down0), _pow_nonneg(mag(a), k, up)
    lo, hi = a
    # Odd powers are increasing: bound each endpoint's power in the right direction.
    lo_pow = np.where(
        lo >= 0.0, _pow_nonneg(np.abs(lo), k, _down0), -_pow_nonneg(np.abs(lo), k, up)
    )
    hi_pow = np.where(
        hi >= 0.0, _pow_nonneg(np.abs(hi), k, up), -_pow_nonneg(np.abs(hi), k, _down0)
    )
    return lo_pow, hi_pow


def div(a: Interval, b: Interval) -> Interval:
    """``a / b``; ``[-inf, inf]`` wherever ``b`` may contain zero.

    An endpoint quotient ``inf / inf`` stands for the unbounded range of its
    sign: ``[0, inf]`` or ``[-inf, 0]``.
    """
    b_lo, b_hi = b
    safe = (b_lo > 0.0) | (b_hi < 0.0)
    # Put 1 in place of an unsafe denominator so that no spurious warning or NaN arises there.
    d_lo = np.where(safe, b_lo, 1.0)
    d_hi = np.where(safe, b_hi, 1.0)
    pairs = [(a[0], d_lo), (a[0], d_hi), (a[1], d_lo), (a[1], d_hi)]
    nan_input = np.isnan(a[0]) | np.isnan(a[1]) | np.isnan(b_lo) | np.isnan(b_hi)
    low, high = [], []
    for x, y in pairs:
        q = x / y
        both = np.isinf(x) & np.isinf(y)
        positive = np.sign(x) * np.sign(y) > 0
        low.append(np.where(both, np.where(positive, 0.0, -np.inf), q))
        high.append(np.where(both, np.where(positive, np.inf, 0.0), q))
    lo = down(np.minimum(np.minimum(low[0], low[1]), np.minimum(low[2], low[3])))
    hi = up(np.maximum(np.maximum(high[0], high[1]), np.maximum(high[2], high[3])))
    lo = np.where(nan_input, np.nan, np.where(safe, lo, -np.inf))
    hi = np.where(nan_input, np.nan, np.where(safe, hi, np.inf))
    return lo, hi


def sqrt(a: Interval) -> Interval:
    """``sqrt(a)``; NaN where ``a`` reaches below 0 (undefined on part of it)."""
    negative = np.logical_not(np.asarray(a[0]) >= 0.0)  # NaN ends count as negative
    lo = np.where(negative, 0.0, a[0])
    hi = np.where(negative, 0.0, a[1])
    with np.errstate(invalid="ignore"):
        root_lo, root_hi = _down0(np.sqrt(lo)), up(np.sqrt(hi))
    return np.where(negative, np.nan, root_lo), np.where(negative, np.nan, root_hi)


def exp(a: Interval) -> Interval:
    """``exp(a)``, from :func:`verify.bounds.elementary.exp` widened by its proven error."""
    lo = elementary.exp(a[0])
    hi = elementary.exp(a[1])
    # exp of a finite argument that overflows is a finite real at least the largest float
    lo = np.where(lo == np.inf, _MAX, lo)
    return np.maximum(lo * (1.0 - _EXP_REL) - _ABS, 0.0), hi * (1.0 + _EXP_REL) + _ABS


def abs_(a: Interval) -> Interval:
    """``|a|`` (exact)."""
    return mig(a), mag(a)


def sign(a: Interval) -> Interval:
    """``sign(a)`` with ``sign(0) = 0`` (exact: sign is nondecreasing)."""
    return np.sign(a[0]), np.sign(a[1])


def _may_contain_lattice(lo, hi, offset: float, period: float):
    """True where some ``offset + k * period`` may lie in ``[lo, hi]`` (errs towards True).

    ``k`` is the smallest integer whose point can be at or above ``lo``, found
    with a margin of 1e-9 periods (far above the rounding of the quotient for
    ``|lo| <= 2^20``); if that point is in fact just below ``lo`` the answer
    is a harmless True.
    """
    k = np.ceil((lo - offset) / period - 1e-9)
    point = offset + k * period
    slack = _LATTICE_SLACK * (1.0 + np.abs(lo) + np.abs(hi))
    return point <= hi + slack


def _trig_range(a: Interval, f_lo, f_hi, max_offset: float, min_offset: float) -> Interval:
    """``sin`` or ``cos`` over ``a`` from its float values ``f_lo, f_hi`` at the two ends."""
    lo, hi = a
    low = np.minimum(f_lo, f_hi) - _TRIG_ABS
    high = np.maximum(f_lo, f_hi) + _TRIG_ABS
    wide = (hi - lo >= _TWO_PI) | (np.maximum(np.abs(lo), np.abs(hi)) > _TRIG_LIMIT)
    has_max = wide | _may_contain_lattice(lo, hi, max_offset, _TWO_PI)
    has_min = wide | _may_contain_lattice(lo, hi, min_offset, _TWO_PI)
    # np.where keeps NaN of the endpoint values only where no extremum is found; a NaN
    # input gives False comparisons, NaN endpoint values and so NaN bounds.
    low = np.where(has_min, -1.0, np.maximum(low, -1.0))
    high = np.where(has_max, 1.0, np.minimum(high, 1.0))
    nan = np.isnan(lo) | np.isnan(hi)
    return np.where(nan, np.nan, low), np.where(nan, np.nan, high)


def _ends(a: Interval) -> tuple[np.ndarray, np.ndarray]:
    """``sin`` and ``cos`` of both ends, stacked (2, ...): one call, half the overhead."""
    return elementary.sincos(np.stack(np.broadcast_arrays(*a)))


def sin(a: Interval) -> Interval:
    """``sin(a)`` for intervals of any width."""
    s, _ = _ends(a)
    return _trig_range(a, s[0], s[1], _HALF_PI, -_HALF_PI)


def cos(a: Interval) -> Interval:
    """``cos(a)`` for intervals of any width."""
    _, c = _ends(a)
    return _trig_range(a, c[0], c[1], 0.0, PI_LO)


def sin_cos(a: Interval) -> tuple[Interval, Interval]:
    """``(sin(a), cos(a))``: the bounds of :func:`sin` and :func:`cos`, from one evaluation."""
    s, c = _ends(a)
    return _trig_range(a, s[0], s[1], _HALF_PI, -_HALF_PI), _trig_range(a, c[0], c[1], 0.0, PI_LO)


def tan(a: Interval) -> Interval:
    """``tan(a)``; ``[-inf, inf]`` where a pole ``pi/2 + k pi`` may lie in ``a``."""
    lo, hi = a
    pole = (
        (hi - lo >= PI_LO)
        | (np.maximum(np.abs(lo), np.abs(hi)) > _TRIG_LIMIT)
        | _may_contain_lattice(lo, hi, _HALF_PI, PI_LO)
    )
    # tan at each end lies in the quotient of the enclosures of sin and cos there
    ends_lo = np.where(pole, 0.0, lo)
    ends_hi = np.where(pole, 0.0, hi)
    t_lo = div(sin((ends_lo, ends_lo)), cos((ends_lo, ends_lo)))[0]
    t_hi = div(sin((ends_hi, ends_hi)), cos((ends_hi, ends_hi)))[1]
    nan = np.isnan(lo) | np.isnan(hi)
    return (
        np.where(pole | nan, np.where(nan, np.nan, -np.inf), t_lo),
        np.where(pole | nan, np.where(nan, np.nan, np.inf), t_hi),
    )
