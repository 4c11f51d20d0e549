"""Certified bounds ``l_d`` of the disturbance models of the papers.

All three models act joint by joint, with each component depending only on
its own joint's velocity (or on time), and the envelope is a product of
intervals; so ``sup ||d||_2 = sqrt(sum_i sup |d_i|^2)`` and each
component's supremum is found in closed form.  Results are
:class:`~verify.bounds.result.Bound` objects whose ``lower``/``upper`` are
outward-rounded.

Coulomb and viscous friction, ``d_i = c1_i sign(qd_i) + c2_i qd_i``
    On each side of ``qd = 0`` the function is affine, so ``sup |d_i|``
    over ``[a, b]`` is the largest of ``|d_i|`` at the endpoints and, if
    ``a < 0 < b`` or an endpoint is 0, the one-sided limits ``|c1_i|`` at 0
    (``sign(0) = 0``; the supremum is then a limit, not attained).

Revised friction, ``d_r,i = d_i + (T_r,i - d_i) e_i`` with ``e_i = exp(-(qd_i/l)^2)``
    and ``T_r = sat_K(tau)``.  Since ``0 < e_i <= 1``, ``d_r,i = (1 - e_i) d_i +
    e_i T_r,i`` is a convex combination, hence ``|d_r,i| <= (1 - e_i) |d_i| +
    e_i |T_r,i| <= max(|d_i|, K)``: the certified upper bound is
    ``max(sup |d_i|, K)`` per joint.  The supremum over velocities and
    applied torques is ``sup_qd h_i(qd)`` with ``h_i = (1 - e_i) |d_i| + e_i K``
    (a torque with ``T_r,i = K sign(d_i)`` attains the triangle inequality);
    the certified lower bound is the largest ``h_i`` at the candidate
    velocities (endpoints, 0 and the limits at 0), the estimate the largest
    on a fine grid.

Random sine (Tayebi's disturbance), ``d_k(t) = rand(k) sin t`` on ``[0, T]`` with ``rand`` in [0, 1]
    Every component may reach ``sup_t |sin t|``, so ``sup ||d|| =
    sqrt(n) sup_{t in [0, T]} |sin t|``, which is ``sqrt(n)`` once
    ``T >= pi/2`` and ``sqrt(n) sin T`` before; for ``a rand(k) sin t`` it is
    ``|a|`` times that, by :func:`scaled`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from verify.bounds import elementary
from verify.bounds import interval as ia
from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.errors import InputError

__all__ = ["coulomb_viscous", "random_sine", "revised_friction", "scaled"]

_GRID = 4001


def _vector(values, n: int | None, source: str, field: str) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(source, field, "expected a list of numbers") from None
    if n is not None and array.size != n:
        raise InputError(source, field, f"expected {n} values, got {array.size}")
    if not np.isfinite(array).all():
        raise InputError(source, field, "values must be finite")
    return array


def _velocity_box(velocity, n: int, source: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        pairs = [tuple(v) for v in velocity]
    except TypeError:
        raise InputError(source, "velocity", "expected one (lower, upper) pair per joint") from None
    if len(pairs) != n or any(len(p) != 2 for p in pairs):
        raise InputError(source, "velocity", f"expected {n} (lower, upper) pairs")
    lo = _vector([p[0] for p in pairs], n, source, "velocity.lower")
    hi = _vector([p[1] for p in pairs], n, source, "velocity.upper")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            source, f"velocity[{i + 1}]", f"empty range: lower {lo[i]} > upper {hi[i]}"
        )
    return lo, hi


def _candidates(a: float, b: float) -> list[float]:
    """Velocities at which the piecewise-affine friction can attain its supremum.

    The one-sided limits at 0 are represented by the smallest subnormals
    beside 0, where ``sign`` already has the limit's value.
    """
    points = [a, b]
    tiny = float(np.nextafter(0.0, 1.0))
    if a <= 0.0 <= b:
        points.append(0.0)
        if a < 0.0:
            points.append(-tiny)
        if b > 0.0:
            points.append(tiny)
    return points


def _friction_enclosure(c1: float, c2: float, v: float) -> tuple[float, float]:
    """Enclosure of ``|c1 sign(v) + c2 v|`` at a float velocity (a one-sided limit at +-tiny)."""
    s = float(np.sign(v))
    value = ia.add((c1 * s, c1 * s), (ia.down(c2 * v), ia.up(c2 * v)))
    return float(ia.mig(value)), float(ia.mag(value))


def _norm_bound(name: str, lower_parts, upper_parts, estimate_parts, witness, method, start):
    lower_sq = 0.0
    upper_sq = 0.0
    for lo_i, hi_i in zip(lower_parts, upper_parts, strict=True):
        lower_sq = float(ia.down(lower_sq + float(ia.down(lo_i * lo_i))))
        upper_sq = float(ia.up(upper_sq + float(ia.up(hi_i * hi_i))))
    lower = max(float(ia.down(math.sqrt(max(lower_sq, 0.0)))), 0.0)
    upper = float(ia.up(math.sqrt(upper_sq)))
    estimate = math.sqrt(sum(e * e for e in estimate_parts))
    return Bound(
        name=name,
        value=Value(lower, upper, min(max(estimate, lower), upper)),
        witness=witness,
        method=method,
        seconds=time.perf_counter() - start,
        stopped_by="tolerance",
    )


def coulomb_viscous(
    c1: Sequence[float],
    c2: Sequence[float],
    velocity: Sequence[tuple[float, float]],
    *,
    source: str = "<arguments>",
) -> Bound:
    """``l_d = sup ||c1 sign(qd) + c2 qd||`` over a velocity box.

    Parameters
    ----------
    c1, c2 : sequence of float
        Coulomb and viscous coefficients per joint.
    velocity : sequence of (float, float)
        Velocity range per joint (e.g. ``Envelope.velocity.values()``).
    source : str
        Reported as the file of an :class:`~verify.errors.InputError`.

    Returns
    -------
    Bound
        Witness ``qd[i]``: a velocity of each joint attaining its largest
        component (a subnormal beside 0 for the one-sided limit at 0).

    Raises
    ------
    InputError
        For non-finite values, mismatched lengths or an empty range.
    """
    start = time.perf_counter()
    c1 = _vector(c1, None, source, "c1")
    c2 = _vector(c2, c1.size, source, "c2")
    lo, hi = _velocity_box(velocity, c1.size, source)
    lower, upper, estimate, witness = [], [], [], {}
    for i in range(c1.size):
        enclosures = {v: _friction_enclosure(c1[i], c2[i], v) for v in _candidates(lo[i], hi[i])}
        best = max(enclosures, key=lambda v: enclosures[v][1])
        lower.append(max(e[0] for e in enclosures.values()))
        upper.append(max(e[1] for e in enclosures.values()))
        estimate.append(abs(c1[i] * np.sign(best) + c2[i] * best))
        witness[f"qd[{i + 1}]"] = best
    method = "closed form: piecewise affine per joint, endpoints and the limits at qd = 0"
    return _norm_bound("l_d", lower, upper, estimate, witness, method, start)


def revised_friction(
    c1: Sequence[float],
    c2: Sequence[float],
    velocity: Sequence[tuple[float, float]],
    K: float,
    velocity_scale: float,
    *,
    source: str = "<arguments>",
) -> Bound:
    """``l_d`` of the revised friction ``d + (sat_K(tau) - d) exp(-(qd/l)^2)``.

    Parameters
    ----------
    c1, c2, velocity, source
        As for :func:`coulomb_viscous`.
    K : float
        Torque saturation level (``|sat_K(tau)_i| <= K``), nonnegative.
    velocity_scale : float
        The ``l`` of ``exp(-(qd/l)^2)``, positive.

    Returns
    -------
    Bound
        ``upper = sqrt(sum_i max(sup |d_i|, K)^2)`` (module docstring).
    """
    start = time.perf_counter()
    c1 = _vector(c1, None, source, "c1")
    c2 = _vector(c2, c1.size, source, "c2")
    lo, hi = _velocity_box(velocity, c1.size, source)
    K = float(_vector([K], 1, source, "K")[0])
    scale = float(_vector([velocity_scale], 1, source, "l")[0])
    if K < 0.0:
        raise InputError(source, "K", f"torque saturation must be nonnegative, got {K}")
    if scale <= 0.0:
        raise InputError(source, "l", f"velocity scale must be positive, got {scale}")
    lower, upper, estimate, witness = [], [], [], {}
    for i in range(c1.size):
        candidates = _candidates(lo[i], hi[i])
        d_upper = max(_friction_enclosure(c1[i], c2[i], v)[1] for v in candidates)
        upper.append(max(d_upper, K))
        h_lower = [_blend_lower(c1[i], c2[i], v, K, scale) for v in candidates]
        lower.append(max(h_lower))
        grid = np.concatenate([np.linspace(lo[i], hi[i], _GRID), candidates])
        h = _blend(c1[i], c2[i], grid, K, scale)
        k = int(np.argmax(h))
        estimate.append(float(h[k]))
        witness[f"qd[{i + 1}]"] = float(grid[k])
    method = (
        "convex combination: |d_r,i| <= max(sup |d_i|, K) per joint; lower bound at the "
        "endpoints and qd = 0"
    )
    return _norm_bound("l_d", lower, upper, estimate, witness, method, start)


def _blend(c1: float, c2: float, v: np.ndarray, K: float, scale: float) -> np.ndarray:
    e = elementary.exp(-((v / scale) ** 2))
    return (1.0 - e) * np.abs(c1 * np.sign(v) + c2 * v) + e * K


def _blend_lower(c1: float, c2: float, v: float, K: float, scale: float) -> float:
    """Certified lower bound of ``(1 - e) |d| + e K`` at the velocity ``v``."""
    d_abs = _friction_enclosure(c1, c2, v)[0]
    ratio = ia.div((v, v), (scale, scale))
    e = ia.exp(ia.neg(ia.sqr(ratio)))
    e = (max(float(e[0]), 0.0), min(float(e[1]), 1.0))
    one_minus = ia.sub((1.0, 1.0), e)
    h = ia.add(ia.mul(one_minus, (d_abs, d_abs)), ia.mul(e, (K, K)))
    return max(float(h[0]), 0.0)


def random_sine(n: int, T: float, *, source: str = "<arguments>") -> Bound:
    """``l_d = sqrt(n) sup_{t in [0, T]} |sin t|`` for ``d_k(t) = rand(k) sin t``.

    Parameters
    ----------
    n : int
        Number of joints.
    T : float
        Trial length, nonnegative.

    Returns
    -------
    Bound
        Witness ``t``: a time attaining the supremum.
    """
    start = time.perf_counter()
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InputError(source, "n", f"expected a positive number of joints, got {n!r}")
    T = float(_vector([T], 1, source, "T")[0])
    if T < 0.0:
        raise InputError(source, "T", f"trial length must be nonnegative, got {T}")
    # sin is increasing on [0, pi/2] and |sin| <= 1 beyond: the best t is min(T, pi/2).
    t_best = min(T, 0.5 * ia.PI_LO)
    sup = ia.mag(ia.sin((np.float64(0.0), np.float64(T))))
    at_best = ia.sin((np.float64(t_best), np.float64(t_best)))[0]
    root = ia.sqrt((float(n), float(n)))
    root_n = math.sqrt(n)
    lower = max(float(ia.down(float(root[0]) * max(float(at_best), 0.0))), 0.0)
    upper = float(ia.up(float(root[1]) * float(sup)))
    return Bound(
        name="l_d",
        value=Value(lower, upper, min(max(root_n * float(elementary.sin(t_best)), lower), upper)),
        witness={"t": t_best},
        method="closed form: sqrt(n) times the largest |sin t| on [0, T]",
        seconds=time.perf_counter() - start,
        stopped_by="tolerance",
    )


def scaled(bound: Bound, factor: float, what: str) -> Bound:
    """The bound of a norm times an exactly known float ``factor`` >= 0, outward-rounded.

    Parameters
    ----------
    bound : Bound
    factor : float
        Finite and nonnegative (the magnitude of an amplitude, say).
    what : str
        What the factor is, for the method (``"; times <what> <factor>"``).

    Raises
    ------
    ValueError
        For a negative or non-finite factor (a programming error: the caller
        passes a magnitude).
    """
    if not (math.isfinite(factor) and factor >= 0.0):
        raise ValueError(f"a norm is scaled by a nonnegative factor, not {factor!r}")
    with np.errstate(all="ignore"):
        lo, hi = ia.sanitize(
            ia.mul(
                (np.asarray(bound.lower, dtype=float), np.asarray(bound.upper, dtype=float)),
                (np.asarray(factor, dtype=float), np.asarray(factor, dtype=float)),
            )
        )
    return Bound(
        bound.name,
        Value(max(float(lo), 0.0), float(hi), bound.estimate * factor),  # a norm's lower end
        dict(bound.witness),
        f"{bound.method}; times {what} {factor:g}",
        bound.seconds,
    )
