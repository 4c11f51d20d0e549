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
1/2 that its own bound |M - lambdahat_m^2 I| <= (beta_2 - beta_1)/2 gives; the
smaller, still valid, entry is used.  With the split (3.22)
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
(Qbar is then singular: the boundary).  The split reported backs off to
the midpoint between that boundary and the no-margin point so that Qbar is
definite, and its definiteness is then checked on the intervals.

sigma_v is bounded below by lambda_min(F_v) / beta_2 (exact for F_v a
multiple of I): e_v^T F_v e_v >= lambda_min(F_v) |e_v|^2 >=
lambda_min(F_v)/beta_2 e_v^T M e_v.

HRCL (Theorem 6.1)
------------------
F_v = F_v1 + F_v2 (3.24) with F_v2 = sigmatilde_v beta_2 I, which gives
(3.25) since lambda(M^{-1/2} F_v2 M^{-1/2}) >= sigmatilde_v beta_2 / beta_2;
then lambda_v = sigma_min(F_v1 - dt K_L / 2) (6.13), rho = max(sqrt(beta_2)
/ lambda_v, 1 / lambda_p) (6.14), epsilon = Deltaw_d / lambda_v (6.15),
beta_1' = 2 (rho + sqrt(rho dt) + dt), beta_2' = 2 r_w sqrt(rho dt) / lambda_v
(6.17) and the ultimate bound beta_1' epsilon^2 + beta_2' epsilon (6.16),
with r_w = max_i (wbar_ri - wunder_ri) + delta covering the projection's
margin.  (Theorem 6.1's beta_1, beta_2 are not the inertia bounds; they
are written beta1_hrcl, beta2_hrcl here.)
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import sympy as sp

from verify.theorems.core import (
    Assumption,
    AssumptionOutcome,
    Condition,
    GainSpec,
    Quantities,
    Quantity,
    Theorem,
    Value,
    eigen_value,
    singular_min,
)

__all__ = ["DCAL", "DCCL", "HRCL", "RCL", "lemma_residual"]

PAPER = (
    "N. Sadegh, R. Horowitz, W.-W. Kao, M. Tomizuka, A unified approach to the design of "
    "adaptive and repetitive controllers for robotic manipulators, ASME JDSMC (1990)"
)


def _sigma_p(q: Quantities) -> Value:
    fp = q.m("F_p")
    return Value.exact(float(fp[0, 0])).sqrt()


def _split(q: Quantities) -> tuple[float, float]:
    """The reported split (lambdatilde_p, sigmatilde_v), chosen at the estimates."""
    lam = q.lambda_p.est
    c, d, q12 = q.c_split.est, q.d_split.est, q.Q12.est
    a = lam - c
    x = ((a - d) + np.sqrt((a - d) ** 2 + 4 * q12**2)) / 2
    if not x < a:
        # no split at the estimates: report the boundary one, whose check then fails
        return lam, q.sigma_v.est
    # back off from the rate-optimal boundary split x* to the middle of (x*, a), and put
    # sigmatilde_v in the middle of its admissible range: Qbar is then definite with
    # sigmabar_v = (d - Q12^2 / x_mid) / 2 > 0 and lambdabar_p = (a - x*) / 2 > 0
    x_mid = (x + a) / 2
    sigma_t = q.sigma_v.est - (d - q12**2 / x_mid) / 2
    return c + x_mid, float(sigma_t)


def _qbar_11(q: Quantities) -> Value:
    return q.sigma_v_tilde.est - q.lambda_p - (4 * q.b1 + q.b3) / (4 * q.beta1)


def _qbar_schur(q: Quantities) -> Value:
    # Qbar >= 0 iff Qbar_11 > 0 and the Schur complement Qbar_22 - Q12^2 / Qbar_11 >= 0; this
    # form has no cancellation of large terms, unlike lambda_min of the 2 x 2 matrix.  Where
    # Qbar_11 < 0 Qbar is not semidefinite, which Qbar_11 itself (negative) reports; where its
    # sign is not certified neither is the verdict.
    q11 = q.qbar_11
    if q11.hi < 0:
        return q11
    if q11.lo <= 0:
        return Value(-math.inf, math.inf, q11.est)
    return q.lambda_p_tilde.est - q.c_split - q.Q12**2 / q11


def _dccl_quantities() -> tuple[Quantity, ...]:
    return (
        Quantity("sigma_p", r"\sigma_p = \sqrt{F_p}", "(3.4), F_p = \\sigma_p^2 I", _sigma_p),
        Quantity(
            "sigma_v",
            r"\sigma_v \ge \lambda_{\min}(F_v) / \beta_2",
            "(3.4): sigma_v = min eig of M^{-T/2} F_v M^{-1/2}",
            lambda q: eigen_value(q.m("F_v"), "min") / q.beta2,
        ),
        Quantity("b1", r"b_1 = k_c V", "Lemma 3.1 (derived)", lambda q: q.k_c * q.sup_qd),
        Quantity(
            "b2",
            r"b_2 = l_m A + g_m + l_c V^2 + 2 \lambda_p k_c V",
            "Lemma 3.1 (derived)",
            lambda q: (
                q.l_m * q.sup_qdd + q.g_m + q.l_c * q.sup_qd**2 + 2 * q.lambda_p * q.k_c * q.sup_qd
            ),
        ),
        Quantity("b3", r"b_3 = \lambda_p k_c", "Lemma 3.1 (derived)", lambda q: q.lambda_p * q.k_c),
        Quantity(
            "sigma_bar_p2",
            r"\bar\sigma_p^2 = \sigma_p^2 + \hat\lambda_m^2 \lambda_p^2",
            "(3.16)",
            lambda q: q.sigma_p**2 + (q.beta1 + q.beta2) / 2 * q.lambda_p**2,
        ),
        Quantity(
            "Q12",
            r"\bar Q_{12} = \frac{b_2 + \lambda_p^2 (\beta_2 - \beta_1)/2}{2 \sqrt{\beta_1}\,"
            r"\bar\sigma_p}",
            "(3.21), derived",
            lambda q: (
                (q.b2 + q.lambda_p**2 * (q.beta2 - q.beta1) / 2)
                / (2 * q.beta1.sqrt() * q.sigma_bar_p2.sqrt())
            ),
        ),
        Quantity(
            "c_split",
            r"c = \lambda_p b_3 / (4 \bar\sigma_p^2)",
            "(3.21)",
            lambda q: q.lambda_p * q.b3 / (4 * q.sigma_bar_p2),
        ),
        Quantity(
            "d_split",
            r"d = \sigma_v - \lambda_p - (4 b_1 + b_3)/(4 \beta_1)",
            "(3.21)",
            lambda q: q.sigma_v - q.lambda_p - (4 * q.b1 + q.b3) / (4 * q.beta1),
        ),
        Quantity(
            "x_star",
            r"x^* = \tfrac12\big((a - d) + \sqrt{(a-d)^2 + 4 \bar Q_{12}^2}\big),\ "
            r"a = \lambda_p - c",
            "(3.21)-(3.22), derived",
            lambda q: (
                (
                    (q.lambda_p - q.c_split - q.d_split)
                    + ((q.lambda_p - q.c_split - q.d_split) ** 2 + 4 * q.Q12**2).sqrt()
                )
                / 2
            ),
        ),
        Quantity(
            "lambda_p_tilde",
            r"\tilde\lambda_p",
            "(3.22), reported split",
            lambda q: Value.exact(_split(q)[0]),
        ),
        Quantity(
            "sigma_v_tilde",
            r"\tilde\sigma_v",
            "(3.22), reported split",
            lambda q: Value.exact(_split(q)[1]),
        ),
        Quantity(
            "qbar_11",
            r"\bar Q_{11} = \tilde\sigma_v - \lambda_p - (4 b_1 + b_3)/(4 \beta_1)",
            "(3.21) at the reported split",
            _qbar_11,
        ),
        Quantity(
            "qbar_schur",
            r"\bar Q_{22} - \bar Q_{12}^2 / \bar Q_{11}",
            "(3.21) at the reported split",
            _qbar_schur,
        ),
    )


def _fp_scalar(ev) -> AssumptionOutcome:
    fp = ev.case.gains.get("F_p")
    if fp is not None and fp.ndim > 0:
        values = np.diag(fp) if fp.ndim == 2 else fp
        off = fp - np.diag(np.diag(fp)) if fp.ndim == 2 else np.zeros(1)
        if np.any(values != values[0]) or np.any(off != 0):
            return AssumptionOutcome("fails", "F_p must be sigma_p^2 I (a multiple of I)")
    return AssumptionOutcome("holds", "F_p = sigma_p^2 I as (3.4) requires")


_SKEW = Assumption(
    "skew",
    r"\dot M - 2C \text{ skew-symmetric}",
    "Sec. 2, used in (3.18)",
    lambda ev: ev.exact_property("skew_symmetric", "Mdot - 2C skew-symmetric"),
)
_P1 = Assumption(
    "inertia",
    r"0 < \beta_1 \le \lambda(M) \le \beta_2",
    "(3.14)",
    lambda ev: ev.inertia_bounded(),
)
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

_DCCL_CONDITIONS = (
    Condition(
        "sigma_n",
        r"\sigma_n \ge (1 + \lambda_p) b_3",
        "proof of Theorem 3.2, before (3.19)",
        ("sigma_n", "lambda_p", "b3"),
        lambda q: q.sigma_n,
        lambda q: (1 + q.lambda_p) * q.b3,
        numbers=r"{sigma_n} \ge (1 + {lambda_p}) \cdot {b3}",
    ),
    Condition(
        "split_a_positive",
        r"a = \lambda_p - \lambda_p b_3 / (4 \bar\sigma_p^2) > 0",
        "(3.21), derived",
        ("lambda_p", "c_split"),
        lambda q: q.lambda_p - q.c_split,
        lambda q: 0.0,
        relation=">",
        numbers=r"a = {lambda_p} - {c_split} > 0",
    ),
    Condition(
        "split_exists",
        r"\exists\ \text{split (3.22)}: \bar Q \succeq 0,\ \bar\sigma_v, \bar\lambda_p > 0"
        r"\iff d - \bar Q_{12}^2 / a > 0",
        "(3.20)-(3.22), derived",
        ("d_split", "Q12", "lambda_p", "c_split"),
        lambda q: q.d_split - q.Q12**2 / (q.lambda_p - q.c_split),
        lambda q: 0.0,
        relation=">",
        numbers=r"d - \bar Q_{12}^2 / a = {d_split} - {Q12}^2 / ({lambda_p} - {c_split}) > 0",
    ),
    Condition.positive(
        "qbar_11_positive",
        r"\bar Q_{11}(\tilde\sigma_v) > 0",
        "(3.21) at the reported split",
        "qbar_11",
        r"\bar Q_{11} = {qbar_11} > 0 \text{ at } \tilde\sigma_v = {sigma_v_tilde}",
    ),
    Condition(
        "qbar_psd",
        r"\bar Q(\tilde\sigma_v, \tilde\lambda_p) \succeq 0 \iff "
        r"\bar Q_{22} - \bar Q_{12}^2 / \bar Q_{11} \ge 0",
        "(3.21) at the reported split",
        ("sigma_v_tilde", "lambda_p_tilde", "b1", "b2", "b3"),
        lambda q: q.qbar_schur,
        lambda q: 0.0,
        numbers=r"\bar Q_{22} - \bar Q_{12}^2 / \bar Q_{11} = {qbar_schur} \ge 0 \text{ at } "
        r"\tilde\lambda_p = {lambda_p_tilde}",
    ),
    Condition(
        "sigma_v_bar_positive",
        r"\bar\sigma_v = \sigma_v - \tilde\sigma_v > 0",
        "(3.22)-(3.23)",
        ("sigma_v", "sigma_v_tilde"),
        lambda q: q.sigma_v,
        lambda q: q.sigma_v_tilde,
        relation=">",
        numbers=r"\sigma_v = {sigma_v} > \tilde\sigma_v = {sigma_v_tilde}",
    ),
    Condition(
        "lambda_p_bar_positive",
        r"\bar\lambda_p = \lambda_p - \tilde\lambda_p > 0",
        "(3.22)-(3.23)",
        ("lambda_p", "lambda_p_tilde"),
        lambda q: q.lambda_p,
        lambda q: q.lambda_p_tilde,
        relation=">",
        numbers=r"\lambda_p = {lambda_p} > \tilde\lambda_p = {lambda_p_tilde}",
    ),
)

_DCCL_GAINS = (
    GainSpec("F_v", "n", "pd", "velocity feedback gain", "F_v"),
    GainSpec("F_p", "n", "pd", "position feedback gain F_p = sigma_p^2 I", "F_p"),
    GainSpec("sigma_n", "scalar", "positive", "nonlinear gain of q_n (3.9)", r"\sigma_n"),
    GainSpec("lambda_p", "scalar", "positive", "reference-velocity gain (3.2)", r"\lambda_p"),
)
_DCCL_CONSTANTS = ("beta1", "beta2", "k_c", "l_c", "l_m", "g_m")

DCCL = Theorem(
    id="dccl",
    title="Desired compensation control law (Theorem 3.2 with Lemma 3.1)",
    paper=PAPER,
    source="Theorem 3.2, Lemma 3.1, proof (3.14)-(3.23)",
    law="(3.7)-(3.9)",
    gains=_DCCL_GAINS,
    constants=_DCCL_CONSTANTS,
    quantities=_dccl_quantities(),
    assumptions=(_P1, _SKEW, _FP, _TRAJ),
    conditions=_DCCL_CONDITIONS,
    conclusion=r"e(t), e_v(t) \to 0 \text{ exponentially with rate } \gamma = "
    r"\min(\bar\sigma_v, \bar\lambda_p)",
    reading=(
        "(3.15) reads M^2 e_v where (3.17) needs M^{1/2} e_v",
        "the diagonal of (3.21) carries sigmatilde_v, lambdatilde_p (bars and tildes exchanged)",
        "b1, b2, b3 derived here (module docstring); b2, b3 depend on lambda_p",
    ),
)

DCAL = dataclasses.replace(
    DCCL,
    id="dcal",
    title="Desired compensation adaptive law (Sec. 4 theorem, numbered (2.2))",
    source="Sec. 4 theorem (printed as (2.2)), with the DCCL conditions",
    law="(4.1)-(4.2)",
    gains=(*_DCCL_GAINS, GainSpec("Gamma", "m", "pd", "adaptation gain, m x m", r"\Gamma")),
    assumptions=(_P1, _SKEW, _FP, _TRAJ, _LINEAR),
    parameter_count=lambda case: _regressor_size(case),
    conclusion=r"x_d - x_p \to 0,\ \dot x_d - \dot x_p \to 0",
    reading=(
        *DCCL.reading,
        "Sec. 4 writes W(x_d, xdot_d, xddot_d) for W(x_d, xdot_d, xdot_d, xddot_d)",
    ),
)


def _regressor_size(case) -> int:
    from verify.properties import regressor

    reg = regressor(case.model)
    return 1 if reg is None else len(reg.theta)


def _periodic(ev) -> AssumptionOutcome:
    traj = ev.case.trajectory
    horizon = sp.nsimplify(traj.T, rational=True)
    t = traj.t
    for label, matrix in (("q_d", traj.q), ("qdot_d", traj.qd), ("qddot_d", traj.qdd)):
        for i, e in enumerate(matrix):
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
    GainSpec("K_L", "n", "pd", "learning gain (5.5)", "K_L"),
    GainSpec("delta", "scalar", "positive", "projection margin of (5.6)", r"\delta"),
)

RCL = dataclasses.replace(
    DCCL,
    id="rcl",
    title="Repetitive control law (Theorem 5.1)",
    source="Theorem 5.1, proof (5.10)-(5.15)",
    law="(5.4)-(5.6)",
    gains=_RCL_GAINS,
    constants=(*_DCCL_CONSTANTS, "w_r"),
    assumptions=(
        _P1,
        _SKEW,
        _FP,
        _TRAJ,
        Assumption("periodic", r"x_d(t + T) = x_d(t)", "(5.1)", _periodic),
        Assumption(
            "w_r_bounds",
            r"\underline{w}_{r_i} < w_{r_i}(t) < \bar w_{r_i}",
            "(5.3)",
            _wr_known,
        ),
    ),
    conclusion=r"x_d - x_p \to 0,\ \dot x_d - \dot x_p \to 0",
    reading=(*DCCL.reading, "the lower bounds of (5.6) lost their underline in the transcription"),
)


def _steps(q: Quantities) -> Value:
    """T / dt when it is an integer (exactly, as written), else -1."""
    ratio = Fraction(repr(q.T.est)) / Fraction(repr(q.dt.est))
    return Value.exact(float(ratio) if ratio.denominator == 1 else -1.0)


def _lambda_v(q: Quantities) -> Value:
    n = len(q.m("F_v"))
    fv2 = q.sigma_v_tilde.est * q.beta2.hi
    fv1 = q.m("F_v") - fv2 * np.eye(n)
    return singular_min(fv1 - q.dt.est * q.m("K_L") / 2)


def _fv1_min(q: Quantities) -> Value:
    n = len(q.m("F_v"))
    return eigen_value(q.m("F_v") - q.sigma_v_tilde.est * q.beta2.hi * np.eye(n), "min")


HRCL = dataclasses.replace(
    RCL,
    id="hrcl",
    title="Hybrid repetitive control law (Theorem 6.1)",
    source="Theorem 6.1, (6.1)-(6.17)",
    law="(6.3)-(6.7)",
    gains=(
        *_RCL_GAINS,
        GainSpec("dt", "scalar", "positive", "learning update period (6.1)", r"\Delta t"),
    ),
    constants=(*_DCCL_CONSTANTS, "w_r", "dw_d"),
    quantities=(
        *_dccl_quantities(),
        Quantity("N", r"N = T / \Delta t", "(6.1)", _steps),
        Quantity(
            "F_v1_min",
            r"\lambda_{\min}(F_{v1}),\ F_{v1} = F_v - \tilde\sigma_v \beta_2 I",
            "(3.24)-(3.25)",
            _fv1_min,
        ),
        Quantity(
            "lambda_v",
            r"\lambda_v = \sigma_{\min}(F_{v1} - \tfrac12 \Delta t K_L)",
            "(6.13)",
            _lambda_v,
        ),
        Quantity(
            "rho",
            r"\rho = \max(\bar\lambda_m / \lambda_v, 1/\lambda_p)",
            "(6.14)",
            lambda q: (q.beta2.sqrt() / q.lambda_v).maximum(1 / q.lambda_p),
        ),
        Quantity(
            "epsilon",
            r"\epsilon = \overline{\Delta w_d} / \lambda_v",
            "(6.15)",
            lambda q: q.dw_d / q.lambda_v,
        ),
        Quantity(
            "r_w",
            r"r_w = \max_i (\bar w_{r_i} - \underline{w}_{r_i}) + \delta",
            "(5.3b)",
            lambda q: q.w_r_width + q.delta,
        ),
        Quantity(
            "beta1_hrcl",
            r"\beta_1 = 2(\rho + \sqrt{\rho \Delta t} + \Delta t)",
            "(6.17)",
            lambda q: 2 * (q.rho + (q.rho * q.dt).sqrt() + q.dt),
        ),
        Quantity(
            "beta2_hrcl",
            r"\beta_2 = 2 r_w \sqrt{\rho \Delta t} / \lambda_v",
            "(6.17)",
            lambda q: 2 * q.r_w * (q.rho * q.dt).sqrt() / q.lambda_v,
        ),
        Quantity(
            "ultimate_bound",
            r"\overline{\lim}\, \bar e^{*2} \le \beta_1 \epsilon^2 + \beta_2 \epsilon",
            "(6.16)",
            lambda q: q.beta1_hrcl * q.epsilon**2 + q.beta2_hrcl * q.epsilon,
        ),
        Quantity(
            "kappa_p",
            r"\kappa_p = \bar\lambda_p / \lambda_v",
            "(6.6b)",
            lambda q: (q.lambda_p - q.lambda_p_tilde) / q.lambda_v,
        ),
    ),
    conditions=(
        *_DCCL_CONDITIONS,
        Condition(
            "T_multiple_of_dt",
            r"T = N \Delta t,\ N \in \mathbb{N}",
            "(6.1)",
            ("N",),
            lambda q: q.N,
            lambda q: 1.0,
            numbers=r"N = T/\Delta t = {N} \ge 1 \text{ (integer; -1 when not)}",
        ),
        Condition.positive(
            "F_v1_positive",
            r"F_{v1} = F_v - F_{v2} \succ 0",
            "(3.24)",
            "F_v1_min",
            r"\lambda_{\min}(F_{v1}) = {F_v1_min} > 0",
        ),
        Condition.positive(
            "lambda_v_positive",
            r"\lambda_v = \sigma_{\min}(F_{v1} - \tfrac12 \Delta t K_L) > 0",
            "(6.13)",
            "lambda_v",
            r"\lambda_v = {lambda_v} > 0",
        ),
    ),
    conclusion=r"\overline{\lim}_{j\to\infty} \bar e^{*2}(t_{jk}) \le \beta_1 \epsilon^2 + "
    r"\beta_2 \epsilon",
    reading=(
        *RCL.reading,
        "(A.21) prints alpha_2 twice where alpha_1 eps^2 + alpha_2 eps is meant",
        "F_v2 = sigmatilde_v beta_2 I is the split (3.24)-(3.25) taken",
        "Theorem 6.1's beta_1, beta_2 are written beta1_hrcl, beta2_hrcl",
    ),
)


def lemma_residual(model, trajectory, t: float, e: np.ndarray, e_v: np.ndarray, lambda_p: float):
    """|DeltaW~| of Lemma 3.1 at one time and error, evaluated from the model (nominal Theta).

    DeltaW~ = W(x_p, xdot_p, v_p, u) Theta - W(x_d, xdot_d, xdot_d, xddot_d) Theta
    + lambda_p M(x_p) e_v - lambda_p^2 M(x_p) e, with the definitions of the
    module docstring; used to check (3.13) by sampling.
    """
    from verify.model.workspace import ModelData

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
