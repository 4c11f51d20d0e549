"""Bouakrif, Boukhetala and Boudjema: disturbance-observer based ILC (``doilc``).

Law (13)-(14):
    tau = M(q)[qddot_d + K_v edot + K_p e] + C(q, qdot) qdot + dhat,
    dhat_{k+1}(t) = M_{k+1} sum_{j=1}^{k} eta z_j(t),  z = edot + sigma e,
with K_v = k_v I, K_p = k_p I, k_p = sigma k_v and eta = mu K_v.

Theorem (Sec. 3): under A1-A2, if sigma^2 >= 2 psi and
lambda_min(K_v - sigma I) >= lambda_max(eta) / 2, with
psi = g_m / beta_1 + l_m (l_d + l_g) / beta_1^2, then e_k, edot_k -> 0.

Reading of the paper
--------------------
* The proof subtracts the error equations of trials k and k+1 with the same
  d(t) in both (21); A1 ("d is repetitive") is therefore taken literally: a
  disturbance that depends on the trial's own motion, such as the friction
  (30) of the paper's own Sec. 4, does not satisfy it.
* The proof needs K_p = sigma K_v (21); that is checked as a condition
  rather than assumed, and eta = mu K_v likewise.
* The law (13) takes K_v = k_v I and K_p = k_p I: a hypothesis of the
  theorem (``gain_form``), decided on the gains' exact entries, so a
  symmetric positive definite K_v that is not a multiple of I fails it.
* Equation number (16) is used twice in the paper; (16) here is the limit
  dhat -> d + G of the theorem.
"""

from __future__ import annotations

import sympy as sp

from verify.theorems.common import INERTIA_BOUNDS, stated
from verify.theorems.core import (
    Assumption,
    AssumptionOutcome,
    Condition,
    GainSpec,
    Quantity,
    Theorem,
)
from verify.theorems.symbolic import (
    IDENTITY,
    lambda_max,
    lambda_min,
    matrix,
    multiple_gap,
    proportional_gap,
    scalar,
)

__all__ = ["DOILC"]


def _gain_form(evidence) -> AssumptionOutcome:
    """K_v = k_v I and K_p = k_p I, the form the law (13) takes them in."""
    outcomes = [
        evidence.identity_multiple(spec.name, spec.identity)
        for spec in DOILC.gains
        if spec.identity
    ]
    verdict = "holds" if all(o.verdict == "holds" for o in outcomes) else "fails"
    return AssumptionOutcome(verdict, "; ".join(o.detail for o in outcomes))


def _repetitive_disturbance(evidence) -> AssumptionOutcome:
    holds, detail = evidence.case.disturbance.repetition(evidence.constants["l_d"].hi)
    return AssumptionOutcome("holds" if holds else "fails", detail)


sigma, g_m, l_m, l_d, l_g, beta1 = map(scalar, ("sigma", "g_m", "l_m", "l_d", "l_g", "beta1"))
beta2, e_max, edot_max = map(scalar, ("beta2", "e_max", "edot_max"))
psi, lmin_kv_sigma, lmax_eta = map(scalar, ("psi", "lmin_Kv_sigma", "lmax_eta"))
K_v, K_p, eta = map(matrix, ("K_v", "K_p", "eta"))

DOILC = Theorem(
    id="doilc",
    title="Disturbance observer based iterative learning control",
    paper="F. Bouakrif, D. Boukhetala, F. Boudjema, Disturbance observer based iterative "
    "learning control for robot manipulators",
    source="Sec. 3, Theorem and proof (16)-(29)",
    law="(13)-(14)",
    gains=(
        GainSpec("sigma", "scalar", "positive", "sigma of z = edot + sigma e", r"\sigma"),
        GainSpec("K_v", "n", "pd", "velocity gain K_v = k_v I", "K_v", identity="(13)"),
        GainSpec("K_p", "n", "pd", "position gain K_p = k_p I", "K_p", identity="(13)"),
        GainSpec("eta", "n", "pd", "learning gain eta = mu K_v", r"\eta"),
    ),
    quantities=(
        Quantity(
            "psi",
            r"\psi = \beta_1^{-1} g_m + \beta_1^{-2} l_m (l_d + l_g)",
            "Theorem, after (16); (28)",
            # evaluated as a division by beta1 twice (symbolic.evaluate), which does not
            # underflow for tiny inertias as beta1^2 would
            g_m / beta1 + l_m * (l_d + l_g) / beta1**2,
            symbol=r"\psi",
        ),
        Quantity(
            "lmin_Kv_sigma",
            r"\lambda_{\min}(K_v - \sigma I_n)",
            "Theorem, condition 2",
            lambda_min(K_v - sigma * IDENTITY),
        ),
        Quantity(
            "lmax_eta",
            r"\lambda_{\max}(\eta)",
            "Theorem, condition 2",
            lambda_max(eta),
        ),
    ),
    assumptions=(
        Assumption(
            "gain_form",
            r"K_v = k_v I_n,\ K_p = k_p I_n",
            "(13)",
            _gain_form,
            "the law's gains are scalar multiples of the identity",
        ),
        Assumption(
            "A1",
            r"d(t) \text{ repetitive}, \ \|d(t)\| \le l_d \ \forall t \in [0, T]",
            "(11)",
            _repetitive_disturbance,
            constants=("l_d",),
        ),
        Assumption(
            "A2",
            r"\dot q_d(0) - \dot q_k(0) = q_d(0) - q_k(0) = 0 \ \forall k",
            "(12)",
            lambda ev: ev.resetting(),
        ),
        stated(INERTIA_BOUNDS, "(4)"),
        Assumption(
            "P2-P3",
            r"\|M(q_1) - M(q_2)\| \le l_m \|q_1 - q_2\|, \ "
            r"\|G(q_1) - G(q_2)\| \le g_m \|q_1 - q_2\|, \ \|G\| \le l_g",
            "(5)-(7)",
            lambda ev: ev.finite(
                "l_m",
                "g_m",
                "l_g",
                meaning="certified Lipschitz and gravity bounds on the envelope",
            ),
            constants=("l_m", "g_m", "l_g"),
        ),
    ),
    conditions=(
        Condition(
            "sigma2_ge_2psi",
            r"\sigma^2 \ge 2\psi",
            "Theorem, condition 1; (28)",
            sigma**2,
            2 * psi,
        ),
        Condition(
            "kv_sigma_eta",
            r"\lambda_{\min}(K_v - \sigma I_n) \ge \tfrac12 \lambda_{\max}(\eta)",
            "Theorem, condition 2; (28)",
            lmin_kv_sigma,
            lmax_eta / 2,
        ),
        Condition(
            "kp_sigma_kv",
            r"K_p = \sigma K_v",
            "(13); used in (21)",
            multiple_gap(K_p, K_v, sigma),
            sp.Integer(0),
        ),
        Condition(
            "eta_mu_kv",
            r"\eta = \mu K_v,\ \mu > 0",
            "(14)",
            proportional_gap(eta, K_v),
            sp.Integer(0),
        ),
    ),
    conclusion=r"\lim_{k\to\infty} e_k(t) = \lim_{k\to\infty} \dot e_k(t) = 0,\ "
    r"\lim_{k\to\infty} \hat d_k(t) = d(t) + G(t),\ t \in [0, T]",
    scheme="doilc",
    axes=("sigma", "K_v"),
    # K_p = sigma K_v (13) and eta = mu K_v (14), mu the case's
    ties=(("K_p", "sigma", "K_v"), ("eta", None, "K_v")),
    # the PD part of (13) sits inside M(q)[K_v edot + K_p e]: |.| <= beta2 (...)
    torque=beta2 * (lambda_max(K_p) * e_max + lambda_max(K_v) * edot_max),
    symbols={
        "beta1": r"\beta_1",
        "lmin_Kv_sigma": r"\lambda_{\min}(K_v - \sigma I_n)",
        "lmax_eta": r"\lambda_{\max}(\eta)",
    },
    reading=(
        "A1 is read literally: a disturbance depending on the trial's own motion is not "
        "repetitive (the proof's step (21) uses the same d on trials k and k+1)",
        "the learning law (14) starts from an empty sum: the first trial runs without estimate",
        "equation number (16) is used twice in the paper",
    ),
)
