"""Tayebi (2004): adaptive iterative learning control (``ailc-1`` .. ``ailc-4``).

Theorem 1, law (2)-(3): tau = K_P qt + K_D qtdot + phi thetahat,
thetahat_k = thetahat_{k-1} + Gamma phi^T qtdot, phi = [Psi(q, qdot), sgn(qtdot)].
Theorem 2, law (15)-(16): phi replaced by eta = [qtdot, sgn(qtdot)], Gamma 2 x 2.
Theorem 3, law (22)-(23): one estimate deltahat with gain gamma, under
K_D - alpha I >= 0, alpha = k_c sup |qdot_d|.
Theorem 4: any of them with the alignment condition V_k(0) = V_{k-1}(T)
instead of resetting, for trajectories with q_d(0) = q_d(T),
qdot_d(0) = qdot_d(T); the error then converges to a finite epsilon that
shrinks as lambda_min(K_P) grows.

Reading of the paper
--------------------
* Theorem 1 and Sec. 4 write the last column of phi as sgn(qddot_k); the
  proof (8)-(10) uses sgn of the velocity error, which is what guarantees
  convergence and what is used here.
* Theorem 2 defines eta(qt) = [qt, sgn(qtdot)]; the proof (17)-(21) uses
  eta = [qtdot, sgn(qtdot)], used here.
* In (24) the integrand is the estimation error (delta - deltahat_k)^2.
* Remark 7's saturation in place of sgn changes the conclusion to a
  neighbourhood; the conditions checked here are those of the theorems.
"""

from __future__ import annotations

import dataclasses

from verify.theorems.common import INERTIA_BOUNDS, SKEW_SYMMETRY, stated
from verify.theorems.core import (
    Assumption,
    AssumptionOutcome,
    Condition,
    GainSpec,
    Quantity,
    Theorem,
)
from verify.theorems.symbolic import lambda_min, matrix, scalar

__all__ = ["AILC1", "AILC2", "AILC3", "alignment_variant"]

PAPER = (
    "A. Tayebi, Adaptive iterative learning control for robot manipulators, Automatica 40 (2004)"
)

_KP = GainSpec("K_P", "n", "pd", "proportional gain", "K_P", "Theorems 1-3", "position")
_KD = GainSpec("K_D", "n", "pd", "derivative gain", "K_D", "Theorems 1-3", "velocity")


_P1 = stated(INERTIA_BOUNDS, "(P1)")
_P2 = stated(SKEW_SYMMETRY, "(P2)")
_P4 = Assumption(
    "P4",
    r"\|C(q, \dot q)\| \le k_c \|\dot q\|,\ \|G(q)\| < k_g",
    "(P4)",
    lambda ev: ev.finite("k_c", "l_g", meaning="certified k_c and k_g (= l_g)"),
    constants=("k_c", "l_g"),
)
_A1 = Assumption(
    "A1",
    r"q_d, \dot q_d, \ddot q_d, d_k \text{ bounded on } [0, T]",
    "(A1)",
    lambda ev: _bounded(ev),
    constants=("l_d",),
)
_A2 = Assumption(
    "A2",
    r"\dot q_d(0) - \dot q_k(0) = q_d(0) - q_k(0) = 0",
    "(A2)",
    lambda ev: ev.resetting(),
)


def _bounded(ev):
    traj = ev.bounded_trajectory()
    dist = ev.finite("l_d", meaning="disturbance")
    verdict = "holds" if traj.verdict == dist.verdict == "holds" else "undecided"
    return AssumptionOutcome(verdict, f"{traj.detail}; {dist.detail}")


def _p3(ev):
    span = ev.span
    if span is None:
        return AssumptionOutcome("fails", "the case gives no regressor Psi ([regressor] Psi)")
    verdict = {True: "holds", False: "fails", None: "undecided"}[span.holds]
    return AssumptionOutcome(verdict, span.detail)


AILC1 = Theorem(
    id="ailc-1",
    title="Adaptive ILC with a known regressor (Theorem 1)",
    paper=PAPER,
    source="Theorem 1, proof (4)-(14)",
    law="(2)-(3)",
    gains=(_KP, _KD, GainSpec("Gamma", "m", "pd", "learning gain, m x m", r"\Gamma")),
    quantities=(),
    assumptions=(
        _P1,
        _P2,
        Assumption(
            "P3",
            r"G(q) + C(q, \dot q)\dot q_d = \Psi(q, \dot q)\zeta(t)",
            "(P3)",
            _p3,
        ),
        _A1,
        _A2,
    ),
    # the theorem's conditions are the law's requirements on the gains (all_conditions)
    conditions=(),
    conclusion=r"\lim_{k\to\infty} \tilde q_k(t) = \lim_{k\to\infty} \dot{\tilde q}_k(t) = 0,"
    r"\ t \in [0, T]",
    parameter_count=lambda case: (case.psi.shape[1] + 1) if case.psi is not None else 1,
    scheme="ailc-1",
    reading=("phi = [Psi, sgn(qtildedot_k)] as in the proof (8)-(10), not sgn(qddot_k)",),
)

AILC2 = Theorem(
    id="ailc-2",
    title="Adaptive ILC with two iterative parameters (Theorem 2)",
    paper=PAPER,
    source="Theorem 2, proof (17)-(21)",
    law="(15)-(16)",
    gains=(_KP, _KD, GainSpec("Gamma", "m", "pd", "learning gain, 2 x 2", r"\Gamma")),
    quantities=AILC1.quantities,
    assumptions=(_P1, _P2, _P4, _A1, _A2),
    conditions=AILC1.conditions,
    conclusion=AILC1.conclusion,
    parameter_count=lambda case: 2,
    scheme="ailc-2",
    reading=("eta = [qtildedot_k, sgn(qtildedot_k)] as in the proof (17)-(21)",),
)

AILC3 = Theorem(
    id="ailc-3",
    title="Adaptive ILC with one iterative parameter (Theorem 3)",
    paper=PAPER,
    source="Theorem 3, proof (24)-(26)",
    law="(22)-(23)",
    gains=(_KP, _KD, GainSpec("gamma", "scalar", "positive", "learning gain", r"\gamma")),
    quantities=(
        Quantity("lmin_K_D", r"\lambda_{\min}(K_D)", "Theorem 3", lambda_min(matrix("K_D"))),
        Quantity(
            "alpha",
            r"\alpha = k_c \sup_{t \in [0,T]} \|\dot q_d(t)\|",
            "Theorem 3; (18)",
            scalar("k_c") * scalar("sup_qd"),
            symbol=r"\alpha",
        ),
    ),
    assumptions=(_P1, _P2, _P4, _A1, _A2),
    conditions=(
        Condition(
            "KD_alpha_psd",
            r"K_D - \alpha I \succeq 0",
            "Theorem 3; (26)",
            scalar("lmin_K_D"),
            scalar("alpha"),
        ),
    ),
    conclusion=AILC1.conclusion,
    scheme="ailc-3",
    symbols={"lmin_K_D": r"\lambda_{\min}(K_D)"},
    reading=("W_k of (24) integrates (delta - deltahat_k)^2, the estimation error",),
)

BASE_LAWS = {t.id: t for t in (AILC1, AILC2, AILC3)}


def alignment_variant(base: Theorem) -> Theorem:
    """Theorem 4: the base theorem with the alignment condition instead of (A2)."""
    assumptions = tuple(
        Assumption(
            "alignment",
            r"V_k(0) = V_{k-1}(T),\ q_d(0) = q_d(T),\ \dot q_d(0) = \dot q_d(T)",
            "Theorem 4",
            lambda ev: ev.alignment(),
        )
        if a.id == "A2"
        else a
        for a in base.assumptions
    )
    return dataclasses.replace(
        base,
        id="ailc-4",
        title=f"Adaptive ILC with alignment (Theorem 4) over {base.id}",
        source=f"Theorem 4 with {base.source}",
        assumptions=assumptions,
        conclusion=r"\lim_{k\to\infty} \tilde q_k(t) = \varepsilon,\ \varepsilon \to 0 "
        r"\text{ as } \lambda_{\min}(K_P) \to \infty",
        reading=(*base.reading, "the first trial starts at the case's initial state"),
        # the base law's scheme, run with alignment: the declaration simulate reads
        alignment="Theorem 4",
    )
