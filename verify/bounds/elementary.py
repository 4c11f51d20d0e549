"""sin, cos, tan and exp of float arrays from IEEE 754 basic operations only.

Why not the platform's
----------------------
NumPy's ``sin`` and ``cos`` are glibc's, and glibc picks its code by the
processor (an FMA variant where the processor has FMA); NumPy's own ``exp``,
``exp2`` and ``tan`` switch to SVML on AVX-512.  Measured on this project's
reference machine: over 10^6 arguments in [-50, 50], the bits of
``np.cos`` with glibc's FMA and AVX variants turned off
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-AVX512F``) differ from
those with them, and ``np.exp`` differs between ``NPY_DISABLE_CPU_FEATURES``
with and without AVX-512.  An enclosure widened by a proven bound stays
sound on any of them, but its ends, and through them the branch and bound's
choices and the certified numbers, would depend on the processor.  Here
every result is a fixed sequence of additions, subtractions,
multiplications, divisions, ``rint`` and ``ldexp``, each correctly rounded
(or exact) in IEEE 754 whatever the vector width, and NumPy applies them one
ufunc at a time, so nothing is contracted into an FMA: the same bits on
every processor.

sin and cos (``|x| <= 2^20``)
-----------------------------
Reduction (Cody and Waite): ``k = rint(x * fl(2/pi))`` and ``r = ((x - k P1)
- k P2) - k P3``, where ``P1`` and ``P2`` hold 32 bits each of ``pi/2`` (so
``k P1`` and ``k P2`` are exact for ``|k| < 2^21``) and ``P3`` is the double
nearest the rest (``|pi/2 - P1 - P2 - P3| <= 2^-117``); the three are derived
at import from mpmath's ``pi`` at 300 bits.  With ``u = 2^-53``:
``|x * 2/pi - k| <= 1/2 + 2^-32``, so ``|x - k pi/2| <= pi/4 + 2^-31``, each
of the three subtractions has a result of magnitude at most 0.786 and a
rounding error of at most ``0.786 u``, and the constants' residual costs
``2^20 2^-117``: ``|r - (x - k pi/2)| <= 2.4 u`` and ``|r| <= 0.7854``.

Polynomials: Taylor to ``r^17`` for sin and ``r^18`` for cos, evaluated as
``r + r z S(z)`` and ``1 + z C(z)`` with ``z = fl(r^2)`` and Horner's rule
for ``S`` (degree 7) and ``C`` (degree 8).  Truncation: ``0.7854^19 / 19!
< 2^-63`` and ``0.7854^20 / 20! < 2^-67``.  Evaluation (Higham, Accuracy and
Stability, Sec. 5.1: Horner's rule of degree ``n`` errs by at most
``gamma_{2n}`` times the polynomial of the coefficients' magnitudes, plus
``n u`` relative for the rounding of ``z``): ``S`` errs by at most ``22 u
0.172``, so ``r z S`` by ``2.1 u``, and the final addition and the
coefficients' own rounding add ``0.9 u``; ``C`` errs by at most ``25 u
0.526``, so ``z C`` by ``8.8 u``, plus ``1.3 u``.  With the reduction's
``2.4 u`` carried through (both functions are 1-Lipschitz), the absolute
error is at most ``5.4 u`` for sin and ``12.5 u`` for cos of ``r``: every
result here is within :data:`TRIG_ERROR` ``= 2^-49 = 16 u`` of the truth.
The quadrant ``k mod 4`` picks ``+-sin r`` or ``+-cos r``.  Beyond ``2^20``
the reduction is not exact; the interval functions answer ``[-1, 1]``
there and these return NaN.

exp
---
``k = rint(x * fl(1/ln 2))``, ``r = (x - k L1) - k L2`` (``L1`` 32 bits of
``ln 2``, ``L2`` the rest to a double): ``|r| <= 0.3466`` with error ``0.7
u``.  ``e^r`` by Horner's rule on its Taylor polynomial of degree 14
(truncation ``0.3466^15 / 15! < 2^-63``, evaluation at most ``gamma_28 e^0.35
<= 40 u`` against ``e^r >= 0.707``, so relative ``57 u``), then ``ldexp(p,
k)``, exact unless the result is subnormal (then off by at most ``2^-1075``
absolutely).  So ``exp`` is within relative :data:`EXP_ERROR` ``= 2^-46``
plus ``2^-1074`` absolute; it is ``inf`` above 709.79 and 0 below -745.2.

log
---
Floats only, for searches (no enclosure uses it, and no error bound is
claimed).  ``y = m 2^e`` by ``frexp`` (exact), ``m`` moved into ``[1/sqrt 2,
sqrt 2)``; ``log m = 2 atanh(s)``, ``s = (m - 1) / (m + 1)``, ``|s| <=
0.1716``, by its odd Taylor series to ``s^23`` (truncation ``0.1716^25 / 25 <
2^-66``); then ``e ln 2`` with ``ln 2`` in two parts.  Measured: within 3 u
relative away from ``y = 1``.  NaN below 0, ``-inf`` at 0.

tan
---
``sin / cos`` in floats.  The interval ``tan`` does not use it: it divides
the enclosures of sin and cos as intervals (``verify.bounds.interval``).

The tests compare each function with python-flint at 200 bits on 2 10^4
arguments and at multiples of ``pi/2`` (``tests/bounds/test_elementary.py``);
the largest errors measured are far inside the bounds.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np

__all__ = ["EXP_ERROR", "TRIG_ERROR", "TRIG_LIMIT", "cos", "exp", "log", "sin", "sincos", "tan"]

TRIG_ERROR = 2.0**-49
"""Bound on the absolute error of :func:`sin` and :func:`cos` for ``|x| <= TRIG_LIMIT``."""
EXP_ERROR = 2.0**-46
"""Bound on the relative error of :func:`exp` where its result is normal."""
TRIG_LIMIT = 2.0**20
"""Largest ``|x|`` the reduction of :func:`sin` and :func:`cos` is exact for."""


def _split(value: mpmath.mpf, parts: int) -> tuple[float, ...]:
    """``value`` as ``parts`` doubles, each but the last truncated to 32 significant bits."""
    pieces = []
    rest = value
    for _ in range(parts - 1):
        exponent = int(mpmath.floor(mpmath.log(abs(rest), 2))) + 1
        piece = math.ldexp(int(mpmath.floor(mpmath.ldexp(rest, 32 - exponent))), exponent - 32)
        pieces.append(piece)
        rest -= mpmath.mpf(piece)
    pieces.append(float(rest))
    return tuple(pieces)


with mpmath.workprec(300):
    _P1, _P2, _P3 = _split(mpmath.pi / 2, 3)
    _L1, _L2 = _split(mpmath.log(2), 2)
    _TWO_OVER_PI = float(2 / mpmath.pi)
    _LOG2E = float(1 / mpmath.log(2))
    # Taylor coefficients, nearest doubles: S for (sin r - r) / r^3, C for (cos r - 1) / r^2
    _S = tuple(float((-1) ** i / mpmath.factorial(2 * i + 1)) for i in range(1, 9))
    _C = tuple(float((-1) ** i / mpmath.factorial(2 * i)) for i in range(1, 10))
    _E = tuple(float(1 / mpmath.factorial(i)) for i in range(15))
    _A = tuple(float(mpmath.mpf(2) / (2 * i + 1)) for i in range(12))  # 2 atanh(s) / s in s^2
    _SQRT_HALF = float(mpmath.sqrt(0.5))

_EXP_HIGH = 709.79  # above: e^x exceeds the largest double
_EXP_LOW = -745.2  # below: e^x is under half the smallest subnormal


def _horner(coefficients: tuple[float, ...], z: np.ndarray) -> np.ndarray:
    """``sum_i c_i z^i`` by Horner's rule, lowest coefficient first."""
    value = np.full_like(z, coefficients[-1])
    for c in coefficients[-2::-1]:
        value = value * z + c
    return value


def sincos(x) -> tuple[np.ndarray, np.ndarray]:
    """``(sin x, cos x)``, each within :data:`TRIG_ERROR`; NaN where ``|x| > TRIG_LIMIT``."""
    x = np.asarray(x, dtype=float)
    inside = np.abs(x) <= TRIG_LIMIT  # False for NaN
    x = np.where(inside, x, 0.0)
    k = np.rint(x * _TWO_OVER_PI)
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    sin_r = r + r * (z * _horner(_S, z))
    cos_r = 1.0 + z * _horner(_C, z)
    quadrant = k - 4.0 * np.floor(0.25 * k)  # k mod 4, exact for |k| < 2^50
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sin_x = np.where(odd, cos_r, sin_r)
    cos_x = np.where(odd, sin_r, cos_r)
    sin_x = np.where(quadrant >= 2.0, -sin_x, sin_x)
    cos_x = np.where((quadrant == 1.0) | (quadrant == 2.0), -cos_x, cos_x)
    return np.where(inside, sin_x, np.nan), np.where(inside, cos_x, np.nan)


def sin(x) -> np.ndarray:
    """``sin(x)`` within :data:`TRIG_ERROR`; NaN where ``|x| > TRIG_LIMIT`` or ``x`` is NaN."""
    return sincos(x)[0]


def cos(x) -> np.ndarray:
    """``cos(x)`` within :data:`TRIG_ERROR`; NaN where ``|x| > TRIG_LIMIT`` or ``x`` is NaN."""
    return sincos(x)[1]


def tan(x) -> np.ndarray:
    """``sin(x) / cos(x)`` in floats (an estimate; the interval ``tan`` encloses)."""
    s, c = sincos(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        return s / c


def exp(x) -> np.ndarray:
    """``e^x`` within relative :data:`EXP_ERROR` (plus ``2^-1074``); ``inf`` and 0 outside."""
    x = np.asarray(x, dtype=float)
    finite = (x <= _EXP_HIGH) & (x >= _EXP_LOW)
    y = np.where(finite, x, 0.0)
    k = np.rint(y * _LOG2E)
    r = (y - k * _L1) - k * _L2
    value = np.ldexp(_horner(_E, r), k.astype(np.int64))
    value = np.where(x > _EXP_HIGH, np.inf, np.where(x < _EXP_LOW, 0.0, value))
    return np.where(np.isnan(x), np.nan, value)


def log(x) -> np.ndarray:
    """Natural logarithm of floats (module docstring); NaN below 0, ``-inf`` at 0."""
    x = np.asarray(x, dtype=float)
    positive = (x > 0.0) & np.isfinite(x)
    mantissa, exponent = np.frexp(np.where(positive, x, 1.0))
    low = mantissa < _SQRT_HALF
    mantissa = np.where(low, 2.0 * mantissa, mantissa)
    e = (exponent - low).astype(float)
    s = (mantissa - 1.0) / (mantissa + 1.0)
    value = (e * _L1 + (e * _L2 + s * _horner(_A, s * s))).astype(float)
    value = np.where(x == 0.0, -np.inf, np.where(x == np.inf, np.inf, value))
    return np.where(positive | (x == 0.0) | (x == np.inf), value, np.nan)
