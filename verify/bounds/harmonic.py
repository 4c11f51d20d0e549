"""Interval enclosures of harmonic functions of an angle, and of rotated spatial matrices.

A rotation by ``q`` about a coordinate axis turns each entry of a spatial
(6 x 6) matrix into ``a0 + a1 cos phi + a2 sin phi`` with ``phi = q`` or
``2 q`` (:func:`rotate`).  :func:`harmonic` encloses such a sum by its exact
range for the midpoint coefficients plus the coefficients' radii, so a point
matrix rotated over an interval angle loses nothing but rounding; the
natural enclosure of the sum, which wraps (``cos`` and ``sin`` are enclosed
independently), is only intersected with it.  The pivot recursion of
:mod:`verify.bounds.inertia` rotates every articulated inertia with it, one
joint per step.
"""

from __future__ import annotations

import numpy as np

from verify.bounds import interval as ia

__all__ = ["harmonic", "rotate"]

Interval = ia.Interval

_HARMONIC_WIDTH = 3.0
"""Angle intervals narrower than this (below pi) get the exact harmonic range."""


def _radius(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = ia.mid((lo, hi))
    return m, np.maximum(ia.up(hi - m), ia.up(m - lo))


def harmonic(a0: Interval, a1: Interval, a2: Interval, phi: Interval) -> Interval:
    """Enclosure of ``a0 + a1 cos(phi) + a2 sin(phi)`` over interval coefficients and angle.

    The midpoint coefficients ``m1, m2`` give ``h(phi) = m1 cos phi + m2 sin phi``,
    a sinusoid of amplitude ``rho = |(m1, m2)|``.  Over an angle interval
    narrower than pi its derivative has at most one zero, so ``h`` is monotone
    unless the derivative's enclosures at the two ends allow a sign change,
    and then the extremum is ``+-rho``; on wider angles ``|h| <= rho``.  The
    coefficients' radii add ``r1 |cos phi| + r2 |sin phi|``, and the natural
    enclosure ``a1 cos(phi) + a2 sin(phi)`` is intersected with the result.
    """
    lo, hi = phi
    sin, cos = ia.sin_cos(phi)
    natural = ia.add(ia.mul(a1, cos), ia.mul(a2, sin))
    m1, r1 = _radius(*a1)
    m2, r2 = _radius(*a2)
    ends = np.stack(np.broadcast_arrays(lo, hi))
    s, c = ia.sin_cos((ends, ends))  # both ends at once, each a point angle
    (v0, d0), (v1, d1) = (
        (
            ia.add(ia.mul_point(m1, (c[0][e], c[1][e])), ia.mul_point(m2, (s[0][e], s[1][e]))),
            ia.sub(ia.mul_point(m2, (c[0][e], c[1][e])), ia.mul_point(m1, (s[0][e], s[1][e]))),
        )
        for e in (0, 1)
    )
    rho = ia.up(np.sqrt(ia.up(ia.up(m1 * m1) + ia.up(m2 * m2))))
    low = np.minimum(v0[0], v1[0])
    high = np.maximum(v0[1], v1[1])
    high = np.where((d0[1] >= 0.0) & (d1[0] <= 0.0), rho, high)
    low = np.where((d0[0] <= 0.0) & (d1[1] >= 0.0), -rho, low)
    spread = ia.up(ia.up(r1 * ia.mag(cos)) + ia.up(r2 * ia.mag(sin)))
    spread = np.where((r1 == 0.0) & (r2 == 0.0), 0.0, spread)
    narrow = hi - lo < _HARMONIC_WIDTH
    low, high = np.where(narrow, low, -rho), np.where(narrow, high, rho)
    sharp = (ia.down(low - spread), ia.up(high + spread))
    return ia.add(a0, ia.intersect(natural, sharp))


def _half(a: Interval) -> Interval:
    return 0.5 * a[0], 0.5 * a[1]  # exact (no underflow at these magnitudes)


_BLOCKS = ((0, 0), (0, 3), (3, 0), (3, 3))


def rotate(spatial: Interval, k: int, theta: Interval) -> Interval:
    """``diag(R, R) P diag(R, R)^T`` for the rotation ``R`` by ``theta`` (N,) about axis ``k``.

    With ``(k, i, j)`` cyclic, each 3 x 3 block ``B`` of ``P`` becomes
    ``B_kk``; ``B_ik cos - B_jk sin`` and its three like entries (harmonic in
    ``theta``); ``(B_ii + B_jj)/2 + (B_ii - B_jj)/2 cos 2theta - (B_ij +
    B_ji)/2 sin 2theta`` and its three like entries (harmonic in ``2 theta``),
    all blocks' entries enclosed by two calls of :func:`harmonic`.
    """
    lo, hi = spatial
    i, j = (k + 1) % 3, (k + 2) % 3

    def e(a: int, b: int) -> Interval:
        rows = np.array([r + a for r, _ in _BLOCKS])
        cols = np.array([c + b for _, c in _BLOCKS])
        return lo[:, rows, cols], hi[:, rows, cols]

    def cat(*parts: Interval) -> Interval:
        return np.concatenate([p[0] for p in parts], axis=1), np.concatenate(
            [p[1] for p in parts], axis=1
        )

    ik, jk, ki, kj = e(i, k), e(j, k), e(k, i), e(k, j)
    zero = np.zeros((lo.shape[0], 16))
    single = harmonic(
        (zero, zero),
        cat(ik, jk, ki, kj),
        cat(ia.neg(jk), ik, ia.neg(kj), ki),
        (theta[0][:, None], theta[1][:, None]),
    )
    ii, jj, ij, ji = e(i, i), e(j, j), e(i, j), e(j, i)
    mean = _half(ia.add(ii, jj))
    diff = _half(ia.sub(ii, jj))
    cross = _half(ia.add(ij, ji))
    skew = _half(ia.sub(ij, ji))
    double = harmonic(
        cat(mean, mean, skew, ia.neg(skew)),
        cat(diff, ia.neg(diff), cross, cross),
        cat(ia.neg(cross), cross, diff, diff),
        (2.0 * theta[0][:, None], 2.0 * theta[1][:, None]),
    )
    out_lo, out_hi = lo.copy(), hi.copy()  # the kk entries stay
    for found, pairs in (
        (single, ((i, k), (j, k), (k, i), (k, j))),
        (double, ((i, i), (j, j), (i, j), (j, i))),
    ):
        # entry 4 n + m of a result is pair n of block m
        rows = np.array([r + a for a, _ in pairs for r, _ in _BLOCKS])
        cols = np.array([c + b for _, b in pairs for _, c in _BLOCKS])
        out_lo[:, rows, cols], out_hi[:, rows, cols] = found
    return out_lo, out_hi
