"""Bouakrif et al.'s disturbance observer based ILC, (13)-(14) (scheme ``doilc``).

Decision on the transcription: the sum in (14) is empty on the first trial,
so it runs without an estimate.
"""

from __future__ import annotations

import casadi as ca

from verify.simulate.loop import Context, Law
from verify.simulate.schemes.scheme import Scheme, quadratic, register

__all__ = ["DoIlc"]


@register
class DoIlc(Scheme):
    """Bouakrif et al.'s disturbance observer based ILC, (13)-(14).

    ``tau = M(q) [qddot_d + K_v edot + K_p e + S_k(t)] + C(q, qdot) qdot``
    with ``dhat_k(t) = M(q_k(t)) S_k(t)``, ``S_k = sum_{j<k} eta z_j`` (14),
    ``z_j = edot_j + sigma e_j``, ``e = q_d - q``.  ``S_k`` is the learning
    input: stored on the grid, linear in between; empty (zero) on the first
    trial.  Lyapunov-like value: ``V_k(T) = int_0^T z_k^T eta z_k`` (22).
    K_p is the case's (the paper has K_p = sigma K_v; sigma K_v is used when
    K_p is absent).
    """

    id = "doilc"
    equations = "Bouakrif et al. (13)-(14), V_k(T) of (22)"
    lyapunov_unit = "rad²/s²"
    n_quad = 1
    plot_signals = ("q", "qd", "q_d", "qd_d")

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        super().__init__(case, plant, times, constants, theorem)
        self.n_input = self.n
        self.sigma = self.scalar("sigma")
        self.K_v = self.gain("K_v")
        self.K_p = self.gain("K_p") if "K_p" in case.gains else self.sigma * self.K_v
        self.eta = self.gain("eta")

    def law(self, ctx: Context) -> Law:
        e = ctx.q_d - ctx.q
        ed = ctx.qd_d - ctx.qd
        a = ctx.qdd_d + ca.DM(self.K_v) @ ed + ca.DM(self.K_p) @ e + ctx.u
        tau = self.plant.M(ctx.q) @ a + self.plant.coriolis_vector(ctx.q, ctx.qd)
        z = ed + self.sigma * e
        return Law(tau, ca.SX(0, 1), quadratic(z, self.eta), {"z": z, "lyap": ctx.quad[0]})

    def next_input(self, U, Y):
        return U + Y["z"] @ self.eta.T
