"""Tayebi's adaptive ILC laws (2)-(3), (15)-(16) and (22)-(23) (schemes ``ailc-1`` .. ``ailc-3``).

Decisions on the transcription slips of the paper:

* Theorems 1-3: the sign terms act on the velocity error ``qtildedot_k`` as
  in the proofs (8)-(10) and (17)-(21), not on ``qddot_k`` (Theorem 1) or
  ``qtilde_k`` (Theorem 2) as printed; W_k of (24) integrates
  ``(delta - deltahat_k)^2``.
* Remark 7: the sign vector sgn(qtildedot) of the laws is replaced by the
  saturation ``x / max(eps, ||x||)`` of the vector
  (:func:`verify.simulate.plant.saturate`).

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


class TayebiLaw(Scheme):
    """Tayebi's adaptive ILC laws (2)-(3), (15)-(16) and (22)-(23).

    With ``qtilde = q_d - q`` and ``f(x) = x / max(eps, ||x||)`` the
    Remark 7 saturation of the vector standing in for sgn (of the velocity
    error, as in the proofs):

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
        f = self.plant.saturate(qtd, f"sgn(qtildedot) of {self.equations.split(',')[0]}")
        if self.law_number == 1:
            model = self.case.model
            symbols = {s: ctx.q[i] for i, s in enumerate(model.q)}
            symbols |= {s: ctx.qd[i] for i, s in enumerate(model.qd)}
            phi = ca.horzcat(matrix_to_casadi(self.case.psi, symbols), f)
            zeta = ctx.signals.add("zeta", self._zeta(ctx.signals.t))
            theta = ca.vertcat(zeta, self.constants["beta"])
        elif self.law_number == 2:
            phi = ca.horzcat(qtd, f)
            theta = ca.DM([self.alpha, self.delta])
        else:
            phi = f
            theta = ca.DM([self.delta])
        theta_hat = ctx.u + ca.DM(self.Gamma) @ (phi.T @ qtd)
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
        out = super().settings()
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
