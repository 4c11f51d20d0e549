"""Tayebi's adaptive ILC laws (2)-(3), (15)-(16) and (22)-(23) (schemes ``ailc-1`` .. ``ailc-3``).

Decisions on the transcription slips of the paper:

* Theorems 1-3: the sign terms act on the velocity error ``qtildedot_k`` as
  in the proofs (8)-(10) and (17)-(21), not on ``qddot_k`` (Theorem 1) or
  ``qtilde_k`` (Theorem 2) as printed; W_k of (24) integrates
  ``(delta - deltahat_k)^2``.
* sgn is the signum of every element, as Theorem 1 defines it (the proofs
  use ``x^T sgn(x) = ||x||_1 >= ||x||_2``), and a run uses it by default,
  its sliding modes resolved as :mod:`verify.simulate.sliding` describes.
  Remark 7's saturation ``x / max(eps, ||x||)`` (a different law: its
  promise is a neighbourhood of zero, not convergence) runs only when the
  case's ``simulation.sign`` or ``--sign`` asks for it, read on the vector
  as printed (``remark7-vector``) or per element (``remark7-elementwise``);
  :meth:`TayebiLaw.settings` names the law that ran and what it confirms.

Theorem 4 (alignment) runs one of these laws with each trial starting where
the previous one ended (:class:`~verify.simulate.schemes.scheme.Scheme`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from verify.case import T_SYMBOL
from verify.errors import ComputationError, InputError
from verify.model.expr import parse_expression
from verify.properties import regressor_span
from verify.simulate.expressions import matrix_to_casadi
from verify.simulate.loop import Context, Law
from verify.simulate.schemes.scheme import Scheme, quadratic, register

__all__ = ["TayebiLaw", "TayebiLaw1", "TayebiLaw2", "TayebiLaw3"]

CONVERGENCE = "convergence of the tracking error to zero"
"""The conclusion of Theorems 1-3."""

ALIGNED = "convergence of the tracking error to a limit that vanishes as lambda_min(K_P) grows"
"""The conclusion of Theorem 4 (alignment instead of resetting)."""


class TayebiLaw(Scheme):
    """Tayebi's adaptive ILC laws (2)-(3), (15)-(16) and (22)-(23).

    With ``qtilde = q_d - q`` and ``f`` the plant's reading of sgn of the
    velocity error (as in the proofs): the elementwise signum by default,
    or a Remark 7 saturation (:meth:`verify.simulate.plant.Plant.sign`):

    * law 1, (2)-(3): ``tau = K_P qtilde + K_D qtildedot + phi thetahat_k``,
      ``phi = [Psi(q, qdot), f(qtildedot)]``,
      ``thetahat_k = thetahat_{k-1} + Gamma phi^T qtildedot``;
      theta = [zeta(t); beta] with zeta of P3 (``regressor_span``);
    * law 2, (15)-(16): the same with ``eta = [qtildedot, f(qtildedot)]``
      (n x 2), theta = [alpha, delta] of (18);
    * law 3, (22)-(23): ``tau = K_P qtilde + K_D qtildedot + deltahat_k f``,
      ``deltahat_k = deltahat_{k-1} + gamma qtildedot^T f``; theta = delta.

    ``thetahat_{k-1}(t)`` is the learning input (zero before the first
    trial, ``thetahat_{-1} = 0``).  Lyapunov-like value: W_k(T) of (4)-(5),
    ``1/2 qtildedot^T M(q) qtildedot + 1/2 qtilde^T K_P qtilde`` at T plus
    ``1/2 int_0^T (theta - thetahat_k)^T Gamma^{-1} (theta - thetahat_k)``,
    with alpha = k_c sup|qdot_d| and delta = beta + k_g + k_c sup|qdot_d|^2.

    The policy is the case's (resetting, A2), or alignment where the theorem
    declares it (Theorem 4 over any of the three laws: each trial starts
    where the previous one ended).  One subclass per law
    (:class:`TayebiLaw1` .. :class:`TayebiLaw3`).
    """

    plot_signals = ("q", "qd", "q_d", "qd_d")
    n_quad = 1
    law_number = 0
    needs = ("beta", "k_c", "k_g")

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        self.policy = case.initial_policy
        super().__init__(case, plant, times, constants, theorem)
        law = self.law_number
        self.K_P = self.gain("K_P")
        self.K_D = self.gain("K_D")
        if law == 1:
            if case.psi is None:
                raise InputError(str(case.path), "regressor.Psi", f"missing ({self.id} needs it)")
            self.m = case.psi.shape[1] + 1
        else:
            self.m = 2 if law == 2 else 1
        self.n_input = self.m
        self.Gamma = self.gain("Gamma", self.m) if law != 3 else np.array([[self.scalar("gamma")]])
        self.Gamma_inv = np.linalg.inv(self.Gamma)
        c = self.constants
        if law != 1:
            speed = self.sup_norm(1)
            self.alpha = c["k_c"] * speed
            self.delta = c["beta"] + c["k_g"] + c["k_c"] * speed**2

    def _zeta(self, t: ca.SX) -> ca.SX:
        """zeta(t) of P3 at the nominal parameters, as a function of time."""
        model = self.case.model
        span = regressor_span(model, self.case.psi)
        if not span.holds:
            raise ComputationError(f"P3 fails for {self.case.name}: {span.detail}")
        traj = self.case.trajectory
        names: dict[str, sp.Expr] = {f"qdot_d{i + 1}": traj.qd[i] for i in range(model.n)}
        names |= {p.name: p.nominal for p in model.parameters}
        rows = [
            parse_expression(text, names, file=str(self.case.path), field="zeta")
            for text in span.data["zeta"]
        ]
        return matrix_to_casadi(sp.ImmutableMatrix(rows), {T_SYMBOL: t})

    def law(self, ctx: Context) -> Law:
        qt = ctx.q_d - ctx.q
        qtd = ctx.qd_d - ctx.qd
        # f^T qtildedot is written out (||qtildedot||_1 for sgn), so that the learned
        # parameters do not depend on a set-valued sign (verify.simulate.sliding)
        f, inner = self.plant.sign(qtd, f"sgn(qtildedot) of {self.equations.split(',')[0]}")
        if self.law_number == 1:
            model = self.case.model
            symbols = {s: ctx.q[i] for i, s in enumerate(model.q)}
            symbols |= {s: ctx.qd[i] for i, s in enumerate(model.qd)}
            psi = matrix_to_casadi(self.case.psi, symbols)
            phi = ca.horzcat(psi, f)
            projected = ca.vertcat(psi.T @ qtd, inner)
            zeta = ctx.signals.add("zeta", self._zeta(ctx.signals.t))
            theta = ca.vertcat(zeta, self.constants["beta"])
        elif self.law_number == 2:
            phi = ca.horzcat(qtd, f)
            projected = ca.vertcat(ca.dot(qtd, qtd), inner)
            theta = ca.DM([self.alpha, self.delta])
        else:
            phi = f
            projected = inner
            theta = ca.DM([self.delta])
        theta_hat = ctx.u + ca.DM(self.Gamma) @ projected
        tau = ca.DM(self.K_P) @ qt + ca.DM(self.K_D) @ qtd + phi @ theta_hat
        error = theta - theta_hat
        energy = 0.5 * ca.dot(qtd, self.plant.M(ctx.q) @ qtd) + 0.5 * quadratic(qt, self.K_P)
        return Law(
            tau,
            ca.SX(0, 1),
            quadratic(error, self.Gamma_inv),
            {"theta_hat": theta_hat, "lyap": energy + 0.5 * ctx.quad[0]},
        )

    def next_input(self, U, Y):
        return Y["theta_hat"].copy()

    def settings(self):
        """The scheme's settings, with the sign law that ran and the promise it confirms."""
        out = super().settings()
        theorem, promise = f"Theorem {self.law_number}", CONVERGENCE
        if self.policy == "alignment":
            theorem, promise = f"Theorem 4 over Theorem {self.law_number}'s law", ALIGNED
        out["sign_law"] = self.plant.sign_law.describe(theorem, promise, self.plant.eps)
        if self.law_number != 1:
            out |= {"alpha": self.alpha, "delta": self.delta}
        return out


@register
class TayebiLaw1(TayebiLaw):
    """Tayebi's law (2)-(3) of Theorem 1 (see :class:`TayebiLaw`)."""

    id = "ailc-1"
    law_number = 1
    needs = ("beta",)
    equations = "Tayebi (2)-(3), W_k of (4)-(5)"


@register
class TayebiLaw2(TayebiLaw):
    """Tayebi's law (15)-(16) of Theorem 2 (see :class:`TayebiLaw`)."""

    id = "ailc-2"
    law_number = 2
    equations = "Tayebi (15)-(16), W_k of (4)-(5)"


@register
class TayebiLaw3(TayebiLaw):
    """Tayebi's law (22)-(23) of Theorem 3 (see :class:`TayebiLaw`)."""

    id = "ailc-3"
    law_number = 3
    equations = "Tayebi (22)-(23), W_k of (24) with (delta - deltahat_k)^2"
