"""Bouakrif et al.'s disturbance observer based ILC, (13)-(14) (scheme ``doilc``).

Decision on the transcription: the sum in (14) is empty on the first trial,
so it runs without an estimate.

The Lyapunov-like value ``V_k(T) = int_0^T z_k^T eta z_k`` is a quadrature
of the integrand on the grid (:func:`~verify.simulate.schemes.scheme.grid_quadrature`),
not an integral carried along in the RK4 stages: a stage state is only a
first- or second-order estimate of the motion, so the square z^T eta z at
the stages adds a positive O(h^4) bias to the value (a loop whose error is
exactly zero had V_k = 6.0e-13 at dt = 1e-3 and 3.8e-14 at 5e-4 on two unit
masses with eta = 4 I; from the grid, 3.4e-23 and 1.3e-25).  At the grid
points the states carry the method's own global error, and the
quadrature's error is estimated and joins e_k.
"""

from __future__ import annotations

import casadi as ca

from verify.simulate.loop import Context, Law
from verify.simulate.schemes.scheme import Scheme, grid_quadrature, quadratic, register

__all__ = ["DoIlc"]


@register
class DoIlc(Scheme):
    """Bouakrif et al.'s disturbance observer based ILC, (13)-(14).

    ``tau = M(q) [qddot_d + K_v edot + K_p e + S_k(t)] + C(q, qdot) qdot``
    with ``dhat_k(t) = M(q_k(t)) S_k(t)``, ``S_k = sum_{j<k} eta z_j`` (14),
    ``z_j = edot_j + sigma e_j``, ``e = q_d - q``.  ``S_k`` is the learning
    input: stored on the grid, linear in between; empty (zero) on the first
    trial.  Lyapunov-like value: ``V_k(T) = int_0^T z_k^T eta z_k`` (22), by
    Simpson's rule over the grid (see the module docstring).
    K_p is the case's (the paper has K_p = sigma K_v; sigma K_v is used when
    K_p is absent).
    """

    id = "doilc"
    equations = "Bouakrif et al. (13)-(14), V_k(T) of (22)"
    lyapunov_unit = "rad²/s²"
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
        return Law(tau, ca.SX(0, 1), ca.SX(0, 1), {"z": z, "energy": quadratic(z, self.eta)})

    def next_input(self, U, Y):
        return U + Y["z"] @ self.eta.T

    def lyapunov(self, Y, U_next):
        return grid_quadrature(Y["energy"][:, 0], self.times)[0]

    def lyapunov_error(self, Y):
        return grid_quadrature(Y["energy"][:, 0], self.times)[1]
