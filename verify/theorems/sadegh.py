r"""Sadegh, Horowitz, Kao and Tomizuka (1990): ``dccl``, ``dcal``, ``rcl``, ``hrcl``.

The paper leaves the gains "sufficiently large"; this module computes the
thresholds from the certified constants, following the proof of Theorem 3.2
with every step written out, because the transcription garbles several
symbols.

Notation: e = x_p - x_d, v_p = xdot_d - lambda_p e, e_v = xdot_p - v_p,
F_p = sigma_p^2 I, V = sup |xdot_d|, A = sup |xddot_d| on [0, T],
beta_1 = inf lambda_min(M) (the paper's underline-lambda_m^2),
beta_2 = sup lambda_max(M) (bar-lambda_m^2), k_c = sup_{q,|v|=1} |C(q, v)|,
l_m, g_m the Lipschitz constants of M and G, and
l_c = sup_{q,|u|=|v|=1} |sum_j u_j dC(q, v)/dq_j| that of C(., v) per unit v.

Lemma 3.1: b1, b2, b3
---------------------
With x_p = x_d + e, xdot_p = xdot_d + e_v - lambda_p e and
u = d v_p / dt = xddot_d - lambda_p e_v + lambda_p^2 e,

    W(x_p, xdot_p, v_p, u) Theta - W(x_d, xdot_d, xdot_d, xddot_d) Theta
      = -lambda_p M(x_p) e_v + lambda_p^2 M(x_p) e + DeltaW~,

    DeltaW~ = [M(x_p) - M(x_d)] xddot_d + [g(x_p) - g(x_d)]
              + [C(x_p, xdot_d) - C(x_d, xdot_d)] xdot_d
              + C(x_p, e_v) xdot_d - lambda_p C(x_p, xdot_d) e - lambda_p C(x_p, e) xdot_d
              - lambda_p C(x_p, e_v) e + lambda_p^2 C(x_p, e) e,

expanding C(x_p, xdot_p) v_p bilinearly.  Bounding term by term with
|C(q, x) y| <= k_c |x| |y| (no symmetry of C is needed) and the mean-value
theorem on the segment from x_d to x_p (inside the joint box, which is
convex):

    |DeltaW~| <= b1 |e_v| + b2 |e| + b3 (|e_v| |e| + lambda_p |e|^2),
    b1 = k_c V,
    b2 = l_m A + g_m + l_c V^2 + 2 lambda_p k_c V,
    b3 = lambda_p k_c.

So b1, b2 depend on the trajectory (as the paper says) and b2, b3 on
lambda_p as well.  :func:`verify.theorems.sadegh.lemma_residual` evaluates
both sides, and the tests check (3.13) at random e, e_v.

Theorem 3.2: Q and Q-bar
------------------------
V = 1/2 e_v^T M e_v + 1/2 sigmabar_p^2 |e|^2 with
sigmabar_p^2 = sigma_p^2 + lambdahat_m^2 lambda_p^2, lambdahat_m^2 =
(beta_1 + beta_2)/2.  Along (3.10) with w_d = 0, using Mdot - 2C skew
(``skew_symmetric``) and e_v^T F_v e_v >= sigma_v e_v^T M e_v,

    dV/dt <= -(sigma_v - lambda_p)|ebar_v|^2 - lambda_p |ebar_p|^2
             + lambda_p^2 |e_v| |M - lambdahat_m^2 I| |e| + |e_v| |DeltaW~| - sigma_n |e|^2 |e_v|^2,

with |ebar_v|^2 = e_v^T M e_v >= beta_1 |e_v|^2, |ebar_p| = sigmabar_p |e| and
|M - lambdahat_m^2 I| <= (beta_2 - beta_1)/2.  The cubic terms are split as
ab <= a^2/4 + b^2 (the split that gives the paper's b3/4 terms), so that
sigma_n >= (1 + lambda_p) b3 absorbs the quartic ones, leaving

    dV/dt <= -[|ebar_v| |ebar_p|] Q [|ebar_v| |ebar_p|]^T,
    Q11 = sigma_v - lambda_p - (4 b1 + b3) / (4 beta_1),
    Q22 = lambda_p - lambda_p b3 / (4 sigmabar_p^2),
    Q12 = -(b2 + lambda_p^2 (beta_2 - beta_1)/2) / (2 sqrt(beta_1) sigmabar_p).

The paper's off-diagonal (3.21) has lambda_p^2 (beta_2 - beta_1) without the
1/2 that its own bound |M - lambdahat_m^2 I| <= (beta_2 - beta_1)/2 gives.
Both are declared as readings of Q12 (:class:`verify.theorems.core.Reading`):
the printed one is the reading of record, and the smaller entry derived
here, which certifies gains the printed theorem does not, is evaluated
beside it (and is of record only when asked for, ``--reading derived``).
With the split (3.22)
sigma_v = sigmabar_v + sigmatilde_v, lambda_p = lambdabar_p + lambdatilde_p,
Q = diag(sigmabar_v, lambdabar_p) + Qbar and Qbar is Q with sigma_v,
lambda_p replaced by sigmatilde_v, lambdatilde_p on the diagonal (the
printed (3.21) has the bars and tildes exchanged on the diagonal).
Qbar >= 0 with sigmabar_v, lambdabar_p > 0 gives (3.23).

A split exists exactly when, with c = lambda_p b3 / (4 sigmabar_p^2),
d = sigma_v - lambda_p - (4 b1 + b3)/(4 beta_1) and a = lambda_p - c,

    x* = ((a - d) + sqrt((a - d)^2 + 4 Q12^2)) / 2  <  a,

that is (squaring, for a > 0) when d - Q12^2 / a > 0: the form the
condition is evaluated in, because x* - a subtracts two nearly equal large
terms when d is large, so its interval would be too wide to certify
anything (found while tuning F_v), while d - Q12^2 / a has no cancellation;
and lambdatilde_p = c + x*, sigmatilde_v = sigma_v - (a - x*) is the split
that maximises the rate gamma = min(sigmabar_v, lambdabar_p) = a - x*
(Qbar is then singular: the boundary).  The theorem's condition is the
existence of a split, so ``split_exists`` is the condition; the split
*reported* (with its rate) is chosen from the unfavourable ends of the
intervals (a and d at their lower, Q12^2 at its upper end) at half the
largest rate they certify, and Qbar is then evaluated on the intervals at
that split.  A split chosen at the estimates could miss the intervals'
admissible set even where existence is certified (the audit found
sigma_n = 15, lambda_p = 2, F_v in 22 500-43 100 on sadegh-scara undecided).

sigma_v is bounded below by lambda_min(F_v) / beta_2 (exact for F_v a
multiple of I): e_v^T F_v e_v >= lambda_min(F_v) |e_v|^2 >=
lambda_min(F_v)/beta_2 e_v^T M e_v.

HRCL (Theorem 6.1)
------------------
F_v = F_v1 + F_v2 (3.24) with F_v2 = sigmatilde_v beta2_hi I, beta2_hi the
certified upper end of beta_2, which gives (3.25) since
lambda(M^{-1/2} F_v2 M^{-1/2}) >= sigmatilde_v beta2_hi / beta_2 >=
sigmatilde_v.  Then lambda_v = lambda_min(F_v1 - dt K_L / 2) (6.13: the
printed sigma_min is read as the smallest eigenvalue, which (A.12)-(A.15)
need: F_v1 - dt K_L / 2 - h^-2 I > 0 with h^2 = 2 / lambda_v; a negative
definite matrix has a positive sigma_min).  Since F_v2 is a multiple of I,
lambda_v = lambda_min(F_v - dt K_L / 2) - sigmatilde_v beta2_hi exactly, and
it decreases in sigmatilde_v: the split of Theorem 6.1 takes the least
sigmatilde_v the Qbar condition admits, approached as lambdabar_p -> 0
(lambdabar_p = 1e-3 a at the unfavourable ends is used).  The condition
``lambda_v_positive`` asks for *some* admissible split with lambda_v > 0;
its value is enclosed by lambda_v at that split (below) and by
lambda_min(F_v - dt K_L / 2) - sigmatilde_v* beta_2 with the infimum
sigmatilde_v* (above), so it fails only when no split can work.
rho = max(beta_2 / lambda_v, 1 / lambda_p) (6.14: the printed lambdabar_m /
lambda_v is read as the appendix's lambdabar_m^2 / lambda_v, a time as
(6.17) needs), epsilon = Deltaw_d / lambda_v (6.15),
beta_1' = 2 (rho + sqrt(rho dt) + dt), beta_2' = 2 r_w sqrt(rho dt) / lambda_v
(6.17) and the ultimate bound beta_1' epsilon^2 + beta_2' epsilon (6.16),
with r_w = (sum_i (wbar_ri - wunder_ri + delta)^2)^{1/2} the Euclidean bound
of the projected estimate's error that (A.19)-(A.20) use.  (Theorem 6.1's
beta_1, beta_2 are not the inertia bounds; they are written beta1_hrcl,
beta2_hrcl here.)

Unperturbed hypotheses
----------------------
Theorem 3.2 is proved for w_d = 0, and by (3.11) w_d = W Theta-tilde + d_u:
the law must use the true parameters (a case says so with
``law_parameters = "true"``; a law at the nominal values of a parameter
interval does not meet it) and every disturbance must be the known d_m the
law compensates.  The DCAL theorem and Theorem 5.1 (and so 6.1) assume
d_u = 0.  Both are assumptions that fail, with the reason, otherwise.

This module declares the four theorems; the splits of Theorems 3.2 and 6.1,
chosen numerically on the certified intervals, and HRCL's quantities of a
split are computed in :mod:`verify.theorems.sadegh_split`.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from verify.theorems.common import INERTIA_BOUNDS, SKEW_SYMMETRY, stated
from verify.theorems.core import (
    PRINTED,
    Assumption,
    AssumptionOutcome,
    Condition,
    GainSpec,
    Quantity,
    Reading,
    Theorem,
)
from verify.theorems.sadegh_split import (
    _dccl_split,
    _fv2_scale,
    _hrcl_split,
    _r_w,
    _split_quantities,
    _velocity_quantity,
)
from verify.theorems.symbolic import (
    integer_ratio,
    lambda_max,
    lambda_min,
    matrix,
    scalar,
)

if TYPE_CHECKING:
    from verify.model.workspace import ModelData

__all__ = ["DCAL", "DCCL", "HRCL", "RCL", "lemma_residual"]

PAPER = (
    "N. Sadegh, R. Horowitz, W.-W. Kao, M. Tomizuka, A unified approach to the design of "
    "adaptive and repetitive controllers for robotic manipulators, ASME JDSMC (1990)"
)

(beta1, beta2, k_c, l_c, l_m, g_m, sup_qd, sup_qdd, dw_d, T) = map(
    scalar, ("beta1", "beta2", "k_c", "l_c", "l_m", "g_m", "sup_qd", "sup_qdd", "dw_d", "T")
)
lambda_p, sigma_n, dt = map(scalar, ("lambda_p", "sigma_n", "dt"))
(sigma_p2, sigma_v, b1, b2, b3, sigma_bar_p2, Q12, c_split, d_split) = map(
    scalar,
    ("sigma_p2", "sigma_v", "b1", "b2", "b3", "sigma_bar_p2", "Q12", "c_split", "d_split"),
)
lambda_p_tilde, sigma_v_tilde = scalar("lambda_p_tilde"), scalar("sigma_v_tilde")
lambda_v, rho, epsilon, r_w = map(scalar, ("lambda_v", "rho", "epsilon", "r_w"))
beta1_hrcl, beta2_hrcl = scalar("beta1_hrcl"), scalar("beta2_hrcl")
N, F_v1_min, lambda_v_sup = scalar("N"), scalar("F_v1_min"), scalar("lambda_v_sup")

# the expressions keep the tree as written (symbolic.evaluate: the written order of the
# interval operations)
with sp.evaluate(False):
    VELOCITY_TERM = lambda_p + (4 * b1 + b3) / (4 * beta1)
    """lambda_p + (4 b1 + b3) / (4 beta1): Qbar_11 = sigmatilde_v minus this."""
    _A = lambda_p - c_split
    """a = lambda_p - c of the split."""


def _dccl_quantities() -> tuple[Quantity, ...]:
    with sp.evaluate(False):
        return _dccl_quantity_list()


def _dccl_quantity_list() -> tuple[Quantity, ...]:
    return (
        Quantity(
            "sigma_p2",
            r"\sigma_p^2 = \lambda_{\min}(F_p)",
            "(3.4), F_p = \\sigma_p^2 I",
            lambda_min(matrix("F_p")),
            symbol=r"\sigma_p^2",
        ),
        Quantity(
            "sigma_v",
            r"\sigma_v \ge \lambda_{\min}(F_v) / \beta_2",
            "(3.4): sigma_v = min eig of M^{-T/2} F_v M^{-1/2}",
            lambda_min(matrix("F_v")) / beta2,
            symbol=r"\sigma_v",
        ),
        Quantity("b1", r"b_1 = k_c V", "Lemma 3.1 (derived)", k_c * sup_qd, symbol="b_1"),
        Quantity(
            "b2",
            r"b_2 = l_m A + g_m + l_c V^2 + 2 \lambda_p k_c V",
            "Lemma 3.1 (derived)",
            l_m * sup_qdd + g_m + l_c * sup_qd**2 + 2 * lambda_p * k_c * sup_qd,
            symbol="b_2",
        ),
        Quantity("b3", r"b_3 = \lambda_p k_c", "Lemma 3.1 (derived)", lambda_p * k_c, symbol="b_3"),
        Quantity(
            "sigma_bar_p2",
            r"\bar\sigma_p^2 = \sigma_p^2 + \hat\lambda_m^2 \lambda_p^2",
            "(3.16)",
            sigma_p2 + (beta1 + beta2) / 2 * lambda_p**2,
            symbol=r"\bar\sigma_p^2",
        ),
        Quantity(
            "Q12",
            "",
            "(3.21)",
            readings={
                PRINTED: Reading(
                    (b2 + lambda_p**2 * (beta2 - beta1))
                    / (2 * sp.sqrt(beta1) * sp.sqrt(sigma_bar_p2)),
                    r"\bar Q_{12} = \frac{b_2}{2 \bar\sigma_p \underline{\lambda}_m} + "
                    r"\frac{\underline{\lambda}_m \lambda_p^2}{2 \bar\sigma_p}\Big("
                    r"\frac{\bar\lambda_m^2}{\underline{\lambda}_m^2} - 1\Big) = "
                    r"\frac{b_2 + \lambda_p^2 (\beta_2 - \beta_1)}{2 \sqrt{\beta_1}\,"
                    r"\bar\sigma_p}",
                    "(3.21) as printed, lambda_p^2 (lambdabar_m^2 - lambda_m^2) / "
                    "(2 sigmabar_p lambda_m)",
                ),
                "derived": Reading(
                    (b2 + lambda_p**2 * (beta2 - beta1) / 2)
                    / (2 * sp.sqrt(beta1) * sp.sqrt(sigma_bar_p2)),
                    r"\bar Q_{12} = \frac{b_2 + \lambda_p^2 (\beta_2 - \beta_1)/2}"
                    r"{2 \sqrt{\beta_1}\,\bar\sigma_p}",
                    "half the printed lambda_p^2 term, re-derived from the paper's own bound "
                    "|M - lambdahat_m^2 I| <= (lambdabar_m^2 - lambda_m^2)/2 (derivation in "
                    "verify/theorems/sadegh.py); weaker than the printed condition",
                ),
            },
            symbol=r"\bar Q_{12}",
        ),
        Quantity(
            "c_split",
            r"c = \lambda_p b_3 / (4 \bar\sigma_p^2)",
            "(3.21)",
            lambda_p * b3 / (4 * sigma_bar_p2),
            symbol="c",
        ),
        Quantity(
            "d_split",
            r"d = \sigma_v - \lambda_p - (4 b_1 + b_3)/(4 \beta_1)",
            "(3.21)",
            sigma_v - VELOCITY_TERM,
            symbol="d",
        ),
        Quantity(
            "x_star",
            r"x^* = \tfrac12\big((a - d) + \sqrt{(a-d)^2 + 4 \bar Q_{12}^2}\big),\ "
            r"a = \lambda_p - c",
            "(3.21)-(3.22), derived",
            ((_A - d_split) + sp.sqrt((_A - d_split) ** 2 + 4 * Q12**2)) / 2,
            symbol="x^*",
        ),
    )


def _fp_scalar(ev) -> AssumptionOutcome:
    return ev.identity_multiple("F_p", "(3.4)")


def _no_unmodelled_disturbance(ev) -> AssumptionOutcome:
    """d_u = 0: every disturbance is the known d_m the law (3.7) compensates exactly."""
    holds, detail = ev.case.disturbance.compensation()
    return AssumptionOutcome("holds" if holds else "fails", detail)


def _exact_compensation(ev) -> AssumptionOutcome:
    """w_d = W Theta-tilde + d_u = 0 (3.11): true parameters in the law and d_u = 0."""
    disturbance = _no_unmodelled_disturbance(ev)
    if disturbance.verdict != "holds":
        return AssumptionOutcome("fails", f"w_d != 0: {disturbance.detail}")
    case = ev.case
    uncertain = [p for p in case.model.parameters if not p.is_exact]
    if case.law_parameters == "true":
        reason = "the law uses the true parameters (stated in the case: law_parameters = 'true')"
    elif not uncertain:
        reason = "the law uses the model's parameters, which are exact"
    elif case.envelope.parameters == "nominal":
        reason = "the robot is at its nominal parameters (envelope.parameters = 'nominal')"
    else:
        names = ", ".join(
            f"{p.name} in [{float(p.lower):g}, {float(p.upper):g}]" for p in uncertain
        )
        return AssumptionOutcome(
            "fails",
            f"w_d = W Theta-tilde != 0: the law uses the nominal parameters while {names}; "
            "state law_parameters = 'true' if the law knows the robot's own",
        )
    return AssumptionOutcome("holds", f"w_d = 0: {reason}; {disturbance.detail}")


_SKEW = stated(SKEW_SYMMETRY, "Sec. 2, used in (3.18)")
_P1 = stated(INERTIA_BOUNDS, "(3.14)")
_FP = Assumption("F_p_scalar", r"F_p = \sigma_p^2 I_n", "(3.4)", _fp_scalar)
_TRAJ = Assumption(
    "trajectory",
    r"x_d, \dot x_d, \ddot x_d \text{ bounded}",
    "Sec. 3",
    lambda ev: ev.bounded_trajectory(),
)
_LINEAR = Assumption(
    "linear_parametrization",
    r"W(v_1, v_2, v_3, v_4)\Theta = M(v_1) v_4 + C(v_1, v_2) v_3 + g(v_1)",
    "(2.9)",
    lambda ev: ev.exact_property("linear_parametrization", "regressor W Theta"),
)
_WD = Assumption(
    "w_d_zero",
    r"w_d = W \tilde\Theta + d_u = 0",
    "Theorem 3.2, (3.10)-(3.11)",
    _exact_compensation,
)
_DU = Assumption(
    "d_u_zero",
    r"d_u = 0 \text{ (unperturbed error dynamics)}",
    "Sec. 4 theorem; Theorem 5.1",
    _no_unmodelled_disturbance,
)

with sp.evaluate(False):
    _DCCL_CONDITIONS = (
        Condition(
            "sigma_n",
            r"\sigma_n \ge (1 + \lambda_p) b_3",
            "proof of Theorem 3.2, before (3.19)",
            sigma_n,
            (1 + lambda_p) * b3,
        ),
        Condition(
            "split_a_positive",
            r"a = \lambda_p - \lambda_p b_3 / (4 \bar\sigma_p^2) > 0",
            "(3.21), derived",
            _A,
            sp.Integer(0),
            relation=">",
        ),
        Condition(
            "split_exists",
            r"\exists\ \text{split (3.22)}: \bar Q \succeq 0,\ \bar\sigma_v, \bar\lambda_p > 0"
            r"\iff d - \bar Q_{12}^2 / a > 0",
            "(3.20)-(3.22), derived",
            d_split - Q12**2 / _A,
            sp.Integer(0),
            relation=">",
        ),
    )

_DCCL_GAINS = (
    GainSpec("F_v", "n", "pd", "velocity feedback gain", "F_v", "(3.7)"),
    GainSpec(
        "F_p",
        "n",
        "pd",
        "position feedback gain F_p = sigma_p^2 I",
        "F_p",
        "(3.4)",
        held="enters sigmabar_p^2, hence Q12 and c of (3.21), nonlinearly",
    ),
    GainSpec("sigma_n", "scalar", "positive", "nonlinear gain of q_n (3.9)", r"\sigma_n", "(3.9)"),
    GainSpec(
        "lambda_p",
        "scalar",
        "positive",
        "reference-velocity gain",
        r"\lambda_p",
        "(3.2)",
        held="enters b2, b3 (Lemma 3.1), Q12 and c (3.21) nonlinearly",
    ),
)
e_max, edot_max = scalar("e_max"), scalar("edot_max")
with sp.evaluate(False):
    _TORQUE = (
        lambda_max(matrix("F_v")) * (edot_max + lambda_p * e_max)
        + lambda_max(matrix("F_p")) * e_max
        + sigma_n * e_max**2 * (edot_max + lambda_p * e_max)
    )
    """|F_v e_v + F_p e + sigma_n |e|^2 e_v| over the envelope, e_v = edot + lambda_p e."""
_DCCL_READING = (
    "(3.15) reads M^2 e_v where (3.17) needs M^{1/2} e_v",
    "the diagonal of (3.21) carries sigmatilde_v, lambdatilde_p (bars and tildes exchanged)",
    "b1, b2, b3 derived here (module docstring); b2, b3 depend on lambda_p",
    "Q12 of (3.21) has two readings: as printed (the verdict of record) and derived, with half "
    "the printed lambda_p^2 (beta_2 - beta_1) term; where they differ both verdicts are shown",
    "the condition is the existence of a split (3.22), decided exactly by d - Q12^2 / a > 0; "
    "the split reported is chosen from the unfavourable ends of the constants",
)

DCCL = Theorem(
    id="dccl",
    scheme="dccl",
    axes=("F_v", "sigma_n"),
    title="Desired compensation control law (Theorem 3.2 with Lemma 3.1)",
    paper=PAPER,
    source="Theorem 3.2, Lemma 3.1, proof (3.14)-(3.23)",
    law="(3.7)-(3.9)",
    gains=_DCCL_GAINS,
    torque=_TORQUE,
    quantities=(*_dccl_quantities(), *_split_quantities(_dccl_split, "reported split")),
    assumptions=(_P1, _SKEW, _FP, _TRAJ, _WD),
    conditions=_DCCL_CONDITIONS,
    conclusion=r"e(t), e_v(t) \to 0 \text{ exponentially with rate } \gamma = "
    r"\min(\bar\sigma_v, \bar\lambda_p)",
    reading=(
        *_DCCL_READING,
        "w_d = 0 (3.11) needs the law's parameters to be the true ones and d_u = 0; a law using "
        "the nominal values of a parameter interval does not meet it",
    ),
)

DCAL = dataclasses.replace(
    DCCL,
    id="dcal",
    scheme="dcal",
    title="Desired compensation adaptive law (Sec. 4 theorem, numbered (2.2))",
    source="Sec. 4 theorem (printed as (2.2)), with the DCCL conditions",
    law="(4.1)-(4.2)",
    gains=(
        *_DCCL_GAINS,
        GainSpec("Gamma", "m", "pd", "adaptation gain, m x m", r"\Gamma", "(4.2)"),
    ),
    assumptions=(_P1, _SKEW, _FP, _TRAJ, _LINEAR, _DU),
    parameter_count=lambda case: _regressor_size(case),
    conclusion=r"x_d - x_p \to 0,\ \dot x_d - \dot x_p \to 0",
    reading=(
        *_DCCL_READING,
        "Sec. 4 writes W(x_d, xdot_d, xddot_d) for W(x_d, xdot_d, xdot_d, xddot_d)",
        "the theorem is stated for d_u = 0",
    ),
)


def _regressor_size(case) -> int:
    from verify.properties import regressor

    reg = regressor(case.model)
    return 1 if reg is None else len(reg.theta)


def _periodic(ev) -> AssumptionOutcome:
    traj = ev.case.trajectory
    horizon = traj.T_exact
    t = traj.t
    for label, entries in (("q_d", traj.q), ("qdot_d", traj.qd), ("qddot_d", traj.qdd)):
        for i, e in enumerate(entries):
            gap = sp.simplify(sp.expand_trig(e.subs(t, t + horizon) - e))
            if gap != 0:
                return AssumptionOutcome(
                    "fails", f"{label}[{i + 1}](t + T) - {label}[{i + 1}](t) = {gap} is not zero"
                )
    return AssumptionOutcome(
        "holds", f"x_d, xdot_d, xddot_d are T-periodic exactly (T = {traj.T:g})"
    )


def _wr_known(ev) -> AssumptionOutcome:
    names = sorted(k for k in ev.constants if k.startswith("w_r_"))
    parts = [f"{k} in [{ev.constants[k].lo:.6g}, {ev.constants[k].hi:.6g}]" for k in names]
    return AssumptionOutcome(
        "holds",
        "certified componentwise bounds of w_r(t) over [0, T] and the parameter box: "
        + "; ".join(parts),
    )


_RCL_GAINS = (
    *_DCCL_GAINS,
    GainSpec("K_L", "n", "pd", "learning gain", "K_L", "(5.5)"),
    GainSpec("delta", "scalar", "positive", "projection margin", r"\delta", "(5.6)"),
)

RCL = dataclasses.replace(
    DCCL,
    id="rcl",
    scheme="rcl",
    title="Repetitive control law (Theorem 5.1)",
    source="Theorem 5.1, proof (5.10)-(5.15)",
    law="(5.4)-(5.6)",
    gains=_RCL_GAINS,
    assumptions=(
        _P1,
        _SKEW,
        _FP,
        _TRAJ,
        _DU,
        Assumption("periodic", r"x_d(t + T) = x_d(t)", "(5.1)", _periodic),
        Assumption(
            "w_r_bounds",
            r"\underline{w}_{r_i} < w_{r_i}(t) < \bar w_{r_i}",
            "(5.3)",
            _wr_known,
            constants=("w_r",),
        ),
    ),
    conclusion=r"x_d - x_p \to 0,\ \dot x_d - \dot x_p \to 0",
    reading=(
        *_DCCL_READING,
        "Theorem 5.1 is stated for the unperturbed error dynamics, d_u = 0",
        "the lower bounds of (5.6) lost their underline in the transcription",
    ),
)


with sp.evaluate(False):
    HRCL = dataclasses.replace(
        RCL,
        id="hrcl",
        title="Hybrid repetitive control law (Theorem 6.1)",
        source="Theorem 6.1, (6.1)-(6.17)",
        law="(6.3)-(6.7)",
        gains=(
            *_RCL_GAINS,
            GainSpec(
                "dt",
                "scalar",
                "positive",
                "learning update period",
                r"\Delta t",
                "(6.1)",
                held="sets N = T / dt (6.1), an integer, and lambda_v through a numeric split",
            ),
        ),
        quantities=(
            *_dccl_quantities(),
            *_split_quantities(_hrcl_split, "split of Theorem 6.1"),
            Quantity("N", r"N = T / \Delta t", "(6.1)", integer_ratio(T, dt), symbol="N"),
            Quantity(
                "F_v2_scale",
                r"F_{v2} = \tilde\sigma_v \beta_2 I",
                "(3.24)-(3.25), beta_2 at its certified upper end",
                function=_fv2_scale,
                inputs=("qbar_schur", "sigma_v_tilde", "beta2"),
            ),
            _velocity_quantity(
                "F_v1_min",
                r"\sup_{\text{split}} \lambda_{\min}(F_v - F_{v2})",
                "(3.24)-(3.25)",
                "F_v1",
                over_splits=True,
                symbol=r"\sup \lambda_{\min}(F_{v1})",
            ),
            _velocity_quantity(
                "lambda_v_sup",
                r"\sup_{\text{split}} \lambda_{\min}(F_{v1} - \tfrac12 \Delta t K_L)",
                "(6.13)",
                "lambda_v",
                over_splits=True,
                symbol=r"\sup \lambda_v",
            ),
            _velocity_quantity(
                "lambda_v",
                r"\lambda_v = \lambda_{\min}(F_{v1} - \tfrac12 \Delta t K_L)",
                "(6.13), read as the smallest eigenvalue as (A.12)-(A.15) need",
                "lambda_v",
                over_splits=False,
                symbol=r"\lambda_v",
            ),
            Quantity(
                "rho",
                r"\rho = \max(\beta_2 / \lambda_v, 1/\lambda_p)",
                "(6.14), read as (A.19)-(A.20) need",
                sp.Max(beta2 / lambda_v, 1 / lambda_p),
                symbol=r"\rho",
            ),
            Quantity(
                "epsilon",
                r"\epsilon = \overline{\Delta w_d} / \lambda_v",
                "(6.15)",
                dw_d / lambda_v,
                symbol=r"\epsilon",
            ),
            Quantity(
                "r_w",
                r"r_w = \big(\sum_i (\bar w_{r_i} - \underline{w}_{r_i} + \delta)^2\big)^{1/2}",
                "(5.3b), as the Euclidean bound (A.19)-(A.20) use",
                function=_r_w,
                inputs=("delta", "w_r_max_*", "w_r_min_*"),
                symbol="r_w",
            ),
            Quantity(
                "beta1_hrcl",
                r"\beta_1 = 2(\rho + \sqrt{\rho \Delta t} + \Delta t)",
                "(6.17)",
                2 * (rho + sp.sqrt(rho * dt) + dt),
                symbol=r"\beta_1'",
            ),
            Quantity(
                "beta2_hrcl",
                r"\beta_2 = 2 r_w \sqrt{\rho \Delta t} / \lambda_v",
                "(6.17)",
                2 * r_w * sp.sqrt(rho * dt) / lambda_v,
                symbol=r"\beta_2'",
            ),
            Quantity(
                "ultimate_bound",
                r"\overline{\lim}\, \bar e^{*2} \le \beta_1 \epsilon^2 + \beta_2 \epsilon",
                "(6.16)",
                beta1_hrcl * epsilon**2 + beta2_hrcl * epsilon,
            ),
            Quantity(
                "kappa_p",
                r"\kappa_p = \bar\lambda_p / \lambda_v",
                "(6.6b)",
                (lambda_p - lambda_p_tilde) / lambda_v,
                symbol=r"\kappa_p",
            ),
        ),
        conditions=(
            *_DCCL_CONDITIONS,
            Condition(
                "T_multiple_of_dt",
                r"T = N \Delta t,\ N \in \mathbb{N}",
                "(6.1)",
                N,
                sp.Integer(1),
            ),
            Condition(
                "F_v1_positive",
                r"\exists\ \text{split}: F_{v1} = F_v - F_{v2} \succ 0",
                "(3.24)",
                F_v1_min,
                sp.Integer(0),
                ">",
            ),
            Condition(
                "lambda_v_positive",
                r"\exists\ \text{split}: \lambda_v = "
                r"\lambda_{\min}(F_{v1} - \tfrac12 \Delta t K_L) > 0",
                "(6.13), (A.12)-(A.15)",
                lambda_v_sup,
                sp.Integer(0),
                ">",
            ),
        ),
        scheme="hrcl",
        conclusion=r"\overline{\lim}_{j\to\infty} \bar e^{*2}(t_{jk}) \le \beta_1 \epsilon^2 + "
        r"\beta_2 \epsilon",
        reading=(
            *RCL.reading,
            "(6.13) prints a smallest singular value; (A.12)-(A.15) need the smallest eigenvalue",
            "(6.14) prints lambdabar_m / lambda_v; (A.19)-(A.20) need beta_2 / lambda_v (a time)",
            "r_w of (5.3b) enters (A.19)-(A.20) as a bound of the Euclidean norm",
            "(A.21) prints alpha_2 twice where alpha_1 eps^2 + alpha_2 eps is meant",
            "F_v2 = sigmatilde_v beta_2 I (3.24)-(3.25), with the split that nearly maximises "
            "lambda_v (lambdabar_p = 1e-3 (lambda_p - c))",
            "Theorem 6.1's beta_1, beta_2 are written beta1_hrcl, beta2_hrcl",
        ),
    )


def lemma_residual(
    model,
    trajectory,
    t: float,
    e: np.ndarray,
    e_v: np.ndarray,
    lambda_p: float,
    data: ModelData | None = None,
):
    """|DeltaW~| of Lemma 3.1 at one time and error, evaluated from the model (nominal Theta).

    DeltaW~ = W(x_p, xdot_p, v_p, u) Theta - W(x_d, xdot_d, xdot_d, xddot_d) Theta
    + lambda_p M(x_p) e_v - lambda_p^2 M(x_p) e, with the definitions of the
    module docstring; used to check (3.13) by sampling.  ``data`` is the model's
    :class:`verify.model.workspace.ModelData` at its nominal parameters, built
    here when not given: a caller sampling many errors builds it once (each
    build compiles M, C and G anew, most of one evaluation's time).
    """
    from verify.model.workspace import ModelData

    if data is None:
        data = ModelData(model)
    xd = trajectory.evaluate(np.array([t]), 0)[0]
    xdd = trajectory.evaluate(np.array([t]), 1)[0]
    xddd = trajectory.evaluate(np.array([t]), 2)[0]
    xp = xd + e
    vp = xdd - lambda_p * e
    xpd = vp + e_v
    u = xddd - lambda_p * (e_v - lambda_p * e)

    def w(q, qd, v, a):
        return data.M(q) @ a + data.C(q, qd) @ v + data.G(q)

    dw = w(xp, xpd, vp, u) - w(xd, xdd, xdd, xddd)
    mp = data.M(xp)
    return float(np.linalg.norm(dw + lambda_p * mp @ e_v - lambda_p**2 * mp @ e))
