"""The splits (3.22) of Sadegh et al.'s Theorems 3.2 and 6.1, chosen on certified intervals.

A split sigma_v = sigmabar_v + sigmatilde_v, lambda_p = lambdabar_p +
lambdatilde_p is a choice, not a quantity with a closed form: Theorem 3.2's
*reported* split (:func:`_dccl_split`: half the largest rate certified at the
unfavourable ends of the intervals) and Theorem 6.1's (:func:`_hrcl_split`:
the one that nearly maximises lambda_v), each with Qbar evaluated on the
intervals at that split (:func:`_split_quantities` declares them), and
HRCL's quantities of a split: F_v2 = sigmatilde_v beta2_hi I and lambda_v at
the split and over every admissible split (:func:`_at_split`,
:func:`_over_splits`), and the Euclidean bound r_w of the estimate error.
The derivation is in :mod:`verify.theorems.sadegh`.

The split search and its parts are kept by the exact key of their inputs
(:func:`verify.theorems.symbolic.recent`): the four split quantities read one
split, and a threshold search of the advice calls them again with every
input but the varied one unchanged.
"""

from __future__ import annotations

import math

import sympy as sp

from verify.theorems.core import UNDEFINED, Quantity, Value
from verify.theorems.symbolic import Inputs, recent, scalar
from verify.theorems.values import eigen_value, exact_matrix

lambda_p, sigma_v = scalar("lambda_p"), scalar("sigma_v")
lambda_p_tilde, sigma_v_tilde = scalar("lambda_p_tilde"), scalar("sigma_v_tilde")

# HRCL split: lambdabar_p = _HRCL_THETA * a (a small share of lambda_p - c keeps lambda_v within
# that share of its supremum), and Qbar_11 exceeds Q12^2 / Qbar_22 by _BACK_OFF (relative), so
# that the Schur complement of Qbar is certified positive despite rounding.
_HRCL_THETA = 1e-3
_BACK_OFF = 1e-6

_VELOCITY_INPUTS = ("lambda_p", "b1", "b3", "beta1")
_SPLIT_INPUTS = (*_VELOCITY_INPUTS, "c_split", "d_split", "Q12")


@recent(_VELOCITY_INPUTS)
def _velocity_term(q: Inputs) -> Value:
    return q.lambda_p + (4 * q.b1 + q.b3) / (4 * q.beta1)


def _worst(q: Inputs) -> tuple[float, float, float] | None:
    """(a, d, Q12^2) at their unfavourable ends, or None when no split is certified there."""
    a = (q.lambda_p - q.c_split).lo
    d = q.d_split.lo
    q12 = (q.Q12**2).hi
    if not (math.isfinite(a) and math.isfinite(d) and math.isfinite(q12)):
        return None
    if not (a > 0 and d > 0 and a * d > q12):
        return None
    return a, d, q12


def _split_at(q: Inputs, x: float, y: float) -> dict[str, Value]:
    """The split with worst-case Qbar_22 = x and Qbar_11 = y, and Qbar evaluated on it.

    lambdatilde_p = sup c + x, sigmatilde_v = sup(velocity term) + y: both
    exact numbers (a choice), whose Qbar is then evaluated on the intervals.
    """
    lam_t = Value.exact(q.c_split.hi + x)
    sig_t = Value.exact(_velocity_term(q).hi + y)
    q11 = sig_t - _velocity_term(q)
    q22 = lam_t - q.c_split
    schur = q22 - q.Q12**2 / q11 if q11.lo > 0 else UNDEFINED
    return {"lambda_p_tilde": lam_t, "sigma_v_tilde": sig_t, "qbar_11": q11, "qbar_schur": schur}


_SPLIT_NAMES = ("lambda_p_tilde", "sigma_v_tilde", "qbar_11", "qbar_schur")


@recent(_SPLIT_INPUTS)
def _dccl_split(q: Inputs) -> dict[str, Value]:
    """The reported split of Theorem 3.2: half the largest rate certified at the worst ends.

    With a, d, Q12^2 at their unfavourable ends, the rate gamma = min(a - x,
    d - y) over Qbar_22 = x, Qbar_11 = y, xy >= Q12^2 is largest at
    gamma* = ((a + d) - sqrt((a - d)^2 + 4 Q12^2)) / 2; the split backs off to
    gamma*/2 so that Qbar is definite with room for rounding.
    """
    worst = _worst(q)
    if worst is None:
        return dict.fromkeys(_SPLIT_NAMES, UNDEFINED)
    a, d, q12 = worst
    rate = ((a + d) - math.sqrt((a - d) ** 2 + 4 * q12)) / 4
    return _split_at(q, a - rate, d - rate)


@recent(_SPLIT_INPUTS)
def _hrcl_split(q: Inputs) -> dict[str, Value]:
    """The split of Theorem 6.1 that (nearly) maximises lambda_v.

    lambda_v = lambda_min(F_v - dt K_L / 2) - sigmatilde_v beta_2 decreases in
    sigmatilde_v, whose least admissible value Q12^2 / Qbar_22 + (velocity
    term) is approached as Qbar_22 -> a (lambdabar_p -> 0); the split takes
    lambdabar_p = _HRCL_THETA a (worst ends) and Qbar_11 = (1 + _BACK_OFF) Q12^2 / Qbar_22.
    """
    worst = _worst(q)
    if worst is None:
        return dict.fromkeys(_SPLIT_NAMES, UNDEFINED)
    a, _, q12 = worst
    x = a * (1 - _HRCL_THETA)
    return _split_at(q, x, (1 + _BACK_OFF) * q12 / x if q12 > 0 else _BACK_OFF * a)


def _split_quantities(choose, where: str) -> tuple[Quantity, ...]:
    def part(name: str, latex: str, source: str, symbol: str) -> Quantity:
        return Quantity(
            name,
            latex,
            source,
            function=lambda q: choose(q)[name],
            inputs=_SPLIT_INPUTS,
            symbol=symbol,
            undefined="no split is certified at these numbers (split_exists is not proved)",
        )

    with sp.evaluate(False):
        rate = sp.Min(sigma_v - sigma_v_tilde, lambda_p - lambda_p_tilde)
    return (
        part("lambda_p_tilde", r"\tilde\lambda_p", f"(3.22), {where}", r"\tilde\lambda_p"),
        part("sigma_v_tilde", r"\tilde\sigma_v", f"(3.22), {where}", r"\tilde\sigma_v"),
        part(
            "qbar_11",
            r"\bar Q_{11} = \tilde\sigma_v - \lambda_p - (4 b_1 + b_3)/(4 \beta_1)",
            f"(3.21) at the {where}",
            r"\bar Q_{11}",
        ),
        part(
            "qbar_schur",
            r"\bar Q_{22} - \bar Q_{12}^2 / \bar Q_{11}",
            f"(3.21) at the {where}",
            r"\bar S",
        ),
        Quantity(
            "rate",
            r"\gamma = \min(\bar\sigma_v, \bar\lambda_p)",
            f"(3.23) at the {where}",
            rate,
            symbol=r"\gamma",
        ),
    )


def _fv2_scale(q: Inputs) -> Value:
    """F_v2 = scale I with scale = sigmatilde_v beta2_hi (3.24)-(3.25), an exact number.

    beta2_hi is the certified upper end of beta_2, so (3.25) holds.  Without a
    split whose Qbar is certified positive semidefinite there is no F_v2.
    """
    if not q.qbar_schur.lo >= 0:
        return UNDEFINED
    # the exact product, so that F_v2 >= sigmatilde_v beta_2 I holds without a rounding doubt
    return Value.exact(q.sigma_v_tilde.est) * Value.exact(q.beta2.hi)


def _velocity_matrix(q: Inputs, which: str):
    """F_v (for F_v1) or F_v - dt K_L / 2 (for lambda_v), exactly."""
    matrix = exact_matrix(q.m("F_v"))
    if which == "lambda_v":
        matrix = matrix - q.dt.number() * exact_matrix(q.m("K_L")) / 2
    return matrix


@recent(("F_v", "K_L", "dt"))
def _velocity_min(q: Inputs, which: str) -> Value:
    """lambda_min of :func:`_velocity_matrix`, exactly."""
    return eigen_value(_velocity_matrix(q, which), "min")


def _at_split(q: Inputs, which: str) -> Value:
    """lambda_min(matrix - F_v2) at the HRCL split: lambda_min(matrix) - scale, exactly."""
    if not q.F_v2_scale.is_exact:
        return UNDEFINED
    return _velocity_min(q, which) - q.F_v2_scale


def _over_splits(q: Inputs, which: str) -> Value:
    """The supremum of lambda_min(matrix - F_v2) over every admissible split.

    Enclosed below by its value at the HRCL split (where that split is
    certified) and above by lambda_min(matrix) - sigmatilde_v* beta_2, with
    sigmatilde_v* = (velocity term) + Q12^2 / a the infimum of the admissible
    sigmatilde_v; so the condition on it fails only when no split can work.
    """
    split = _at_split(q, which)
    best = (
        _velocity_min(q, which)
        - (_velocity_term(q) + q.Q12**2 / (q.lambda_p - q.c_split)) * q.beta2
    )
    if not best.hi < math.inf:
        return UNDEFINED
    hi = best.hi if not math.isfinite(split.lo) else max(best.hi, split.lo)
    return Value(split.lo, hi, split.est if math.isfinite(split.est) else best.est)


_AT_SPLIT = ("F_v", "K_L", "dt", "F_v2_scale")
_OVER_SPLITS = (*_AT_SPLIT, *_VELOCITY_INPUTS, "Q12", "c_split", "beta2")


def _velocity_quantity(
    name: str, latex: str, source: str, which: str, *, over_splits: bool, symbol: str
) -> Quantity:
    """lambda_min of F_v1 (``which="F_v1"``) or of F_v1 - dt K_L / 2 (``"lambda_v"``): at the
    HRCL split (:func:`_at_split`), or its supremum over every split (:func:`_over_splits`)."""
    measure, inputs = (_over_splits, _OVER_SPLITS) if over_splits else (_at_split, _AT_SPLIT)
    return Quantity(
        name, latex, source, function=lambda q: measure(q, which), inputs=inputs, symbol=symbol
    )


def _r_w(q: Inputs) -> Value:
    """Euclidean bound of the estimate error: sqrt(sum_i (wbar_ri - wunder_ri + delta)^2)."""
    total = Value.exact(0)
    i = 1
    while f"w_r_max_{i}" in q:
        total = total + (q[f"w_r_max_{i}"] - q[f"w_r_min_{i}"] + q.delta) ** 2
        i += 1
    return total.sqrt()
