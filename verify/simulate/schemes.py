"""The control laws of the three papers, their learning updates and Lyapunov-like values.

Each scheme writes its control law in CasADi SX (:meth:`Scheme.law`, used
inside the integrated ODE), says how the learning input stored on the grid
changes from one trial (or period) to the next (:meth:`Scheme.next_input`,
numpy) and evaluates the Lyapunov-like quantity of its theorem at the end
of a trial (:meth:`Scheme.lyapunov`).  Integrals in those quantities are
integrated with the motion (the ``quad`` states), so the fast path and
CVODES integrate them alike.

Trials are numbered k = 1, 2, ... here.  Tayebi counts from k = 0, so the
paper's W_k is this module's trial k + 1.

Decisions on the transcription slips of the papers:

* Tayebi, Theorems 1-3: the sign terms act on the velocity error
  ``qtildedot_k`` as in the proofs (8)-(10) and (17)-(21), not on
  ``qddot_k`` (Theorem 1) or ``qtilde_k`` (Theorem 2) as printed; W_k of
  (24) integrates ``(delta - deltahat_k)^2``.
* Tayebi, Remark 7: the sign vector sgn(qtildedot) of Tayebi's laws is
  replaced by the saturation ``x / max(eps, ||x||)`` of the vector
  (:func:`verify.simulate.plant.saturate`); the per-joint sign of Coulomb
  friction in Sadegh's d_m stays per joint
  (:func:`verify.simulate.plant.smooth_sign`).
* Bouakrif et al.: the sum in (14) is empty on the first trial, so it runs
  without an estimate.
* Sadegh et al.: the Lyapunov function is (3.17) with ``M^{1/2} e_v`` (not
  the printed ``M^2 e_v`` of (3.15)); W(x_d, xdot_d, xddot_d) is
  W(x_d, xdot_d, xdot_d, xddot_d) of (2.9); the bounds in (5.6) are the
  componentwise lower and upper bounds of w_r (underlined and barred);
  lambda_v of (6.13) is the smallest eigenvalue of the symmetric
  F_v1 - dt K_L / 2, not its smallest singular value, as the proof
  (A.12)-(A.15) needs (a negative definite matrix has a positive sigma_min).

RCL and HRCL run what their theorems cover when the run supplies the
theorem constants of :mod:`verify.simulate.constants` (the certified
bounds of w_r for the projection (5.6), and for HRCL the checker's split
and the certified discretisation error): :func:`required_constants` names
them.  Without them, or where the law's own quantities leave the theorem
(lambda_v <= 0), the scheme still runs with stand-ins and its
``settings()["theorem"]`` says why it is outside the theorem.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping
from typing import Literal

import casadi as ca
import numpy as np
import sympy as sp

from verify.case import T_SYMBOL, Case
from verify.errors import ArgumentError, ComputationError, InputError
from verify.model.expr import parse_expression
from verify.properties import regressor, regressor_span
from verify.simulate.constants import HRCL_QUANTITIES, w_r_names
from verify.simulate.expressions import matrix_to_casadi
from verify.simulate.loop import Context, Law
from verify.simulate.plant import Plant
from verify.theorems import Theorem, get_theorem

__all__ = [
    "SCHEMES",
    "DoIlc",
    "SadeghDcal",
    "SadeghDccl",
    "SadeghHrcl",
    "SadeghRcl",
    "Scheme",
    "TayebiLaw",
    "TayebiLaw1",
    "TayebiLaw2",
    "TayebiLaw3",
    "make_scheme",
    "periodic",
    "required_constants",
]

Policy = Literal["resetting", "alignment", "continuous"]

_FINE = 10
"""Sampling of time-only suprema and bounds: this many points per grid interval."""


def _quadratic(x: ca.SX, matrix: np.ndarray) -> ca.SX:
    return ca.dot(x, ca.DM(matrix) @ x)


class Scheme(abc.ABC):
    """Common part of the schemes.

    Parameters
    ----------
    case : Case
    plant : Plant
    times : numpy.ndarray
        The grid of one trial.
    constants : mapping of str to float
        Model constants the Lyapunov-like quantity needs
        (:func:`required_constants`).
    theorem : Theorem, optional
        The theorem whose law this runs: its id names the run in messages
        (default the scheme's own), and a theorem that declares
        ``alignment`` (Tayebi's Theorem 4) has each trial start where the
        previous one ended.

    The class attribute ``id`` is the scheme's name, the ``scheme`` a
    theorem declares (:attr:`verify.theorems.Theorem.scheme`).
    """

    id = ""
    equations = ""
    lyapunov_unit = "J"
    needs: tuple[str, ...] = ()
    n_input = 0
    n_extra = 0
    n_quad = 0
    hold = False
    restart: int | None = None
    policy: Policy = "resetting"
    plot_signals: tuple[str, ...] = ()

    def __init__(
        self,
        case: Case,
        plant: Plant,
        times: np.ndarray,
        constants: Mapping[str, float],
        theorem: Theorem | None = None,
    ) -> None:
        if theorem is not None:
            self.id = theorem.id
            # a law run period after period already starts each period where the last ended
            if theorem.alignment is not None and self.policy != "continuous":
                self.policy = "alignment"
                self.equations = f"{self.equations}; alignment condition of {theorem.alignment}"
        self.case = case
        self.plant = plant
        self.times = times
        self.n = plant.n
        missing = [name for name in self.needs if name not in constants]
        if missing:
            raise ArgumentError(
                "constants", f"{self.id} needs the model constants {', '.join(missing)}"
            )
        self.constants = {name: float(constants[name]) for name in self.needs}

    @classmethod
    def required(cls, case: Case) -> tuple[str, ...]:
        """The constants a run takes (:func:`required_constants`): by default ``needs``."""
        return cls.needs

    def gain(self, name: str, size: int | None = None) -> np.ndarray:
        """A gain of the case as a square matrix (n x n unless ``size``)."""
        return self.case.gain(name, size or self.n, theorem=self.id)

    def scalar(self, name: str) -> float:
        """A scalar gain of the case."""
        return self.case.scalar(name, theorem=self.id)

    @abc.abstractmethod
    def law(self, ctx: Context) -> Law:
        """The control law and internal dynamics in SX."""

    def initial_input(self) -> np.ndarray:
        """The learning input of the first trial, shape (N + 1, n_input): no estimate yet."""
        return np.zeros((len(self.times), self.n_input))

    def initial_extra(self) -> np.ndarray:
        """Initial value of the scheme's extra states."""
        return np.zeros(self.n_extra)

    def next_input(self, U: np.ndarray, Y: Mapping[str, np.ndarray]) -> np.ndarray:
        """The learning input of the next trial from this trial's input and outputs."""
        return U

    def lyapunov(self, Y: Mapping[str, np.ndarray], U_next: np.ndarray) -> float:
        """The Lyapunov-like value at the end of the trial (the ``lyap`` output at t = T)."""
        return float(Y["lyap"][-1, 0])

    def settings(self) -> dict[str, float | str | list]:
        """Values the run depends on beyond the case (for the report)."""
        return {"equations": self.equations}

    def sup_norm(self, order: int) -> float:
        """sup over [0, T] of the Euclidean norm of the ``order``-th derivative of q_d.

        Sampled on a grid ``_FINE`` times finer than the simulation's.
        """
        fine = np.linspace(self.times[0], self.times[-1], _FINE * (len(self.times) - 1) + 1)
        values = self.plant.desired_on(fine)[order]
        return float(np.max(np.linalg.norm(values, axis=1)))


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
        return Law(tau, ca.SX(0, 1), _quadratic(z, self.eta), {"z": z, "lyap": ctx.quad[0]})

    def next_input(self, U, Y):
        return U + Y["z"] @ self.eta.T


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
        energy = 0.5 * ca.dot(qtd, self.plant.M(ctx.q) @ qtd) + 0.5 * _quadratic(qt, self.K_P)
        return Law(
            tau,
            ca.SX(0, 1),
            _quadratic(error, self.Gamma_inv),
            {"theta_hat": theta_hat, "lyap": energy + 0.5 * ctx.quad[0]},
        )

    def next_input(self, U, Y):
        return Y["theta_hat"].copy()

    def settings(self):
        out = super().settings()
        if self.law_number != 1:
            out |= {"alpha": self.alpha, "delta": self.delta}
        return out


class TayebiLaw1(TayebiLaw):
    """Tayebi's law (2)-(3) of Theorem 1 (see :class:`TayebiLaw`)."""

    id = "ailc-1"
    law_number = 1
    needs = ("beta",)
    equations = "Tayebi (2)-(3), W_k of (4)-(5)"


class TayebiLaw2(TayebiLaw):
    """Tayebi's law (15)-(16) of Theorem 2 (see :class:`TayebiLaw`)."""

    id = "ailc-2"
    law_number = 2
    equations = "Tayebi (15)-(16), W_k of (4)-(5)"


class TayebiLaw3(TayebiLaw):
    """Tayebi's law (22)-(23) of Theorem 3 (see :class:`TayebiLaw`)."""

    id = "ailc-3"
    law_number = 3
    equations = "Tayebi (22)-(23), W_k of (24) with (delta - deltahat_k)^2"


class _Sadegh(Scheme):
    """Common part of Sadegh et al.'s laws.

    ``e = x_p - x_d``, ``v_p = xdot_d - lambda_p e`` (3.2), ``e_v = xdot_p -
    v_p`` (3.3), ``q_n = sigma_n |e|^2 e_v`` (3.9), F_p and F_v the case's
    matrices (F_p = sigma_p^2 I in the paper).  ``d_m`` of (3.7): the
    Coulomb and viscous friction c1 f(xdot_p) + c2 xdot_p when the case
    models friction, zero otherwise.  Lyapunov function (3.17):
    ``1/2 e_v^T M(x_p) e_v + 1/2 e^T (F_p + lambdahat_m^2 lambda_p^2 I) e``
    with ``lambdahat_m^2 = (beta1 + beta2) / 2`` (3.16), beta1 and beta2
    the extreme eigenvalues of M ((3.14): lambda_m underlined and barred,
    squared).  Trials are periods of continuous operation.
    """

    needs = ("beta1", "beta2")
    policy: Policy = "continuous"
    plot_signals = ("q", "qd", "q_d", "qd_d", "ev")

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        super().__init__(case, plant, times, constants, theorem)
        self.F_v = self.gain("F_v")
        self.F_p = self.gain("F_p")
        self.sigma_n = self.scalar("sigma_n")
        self.lambda_p = self.scalar("lambda_p")
        hat = 0.5 * (self.constants["beta1"] + self.constants["beta2"])
        self.P = self.F_p + hat * self.lambda_p**2 * np.eye(self.n)
        fine = np.linspace(times[0], times[-1], _FINE * (len(times) - 1) + 1)
        self.w_fine = self.w_r_on(fine)

    def w_r_expression(self, t: ca.SX) -> ca.SX:
        """w_r(t) = M(x_d) xddot_d + C(x_d, xdot_d) xdot_d + g(x_d), (3.8) and (5.2)."""
        x, v, a = self.plant.desired(t)
        return self.plant.M(x) @ a + self.plant.coriolis_vector(x, v) + self.plant.G(x)

    def w_r_on(self, times: np.ndarray) -> np.ndarray:
        """w_r at the given times, shape (len(times), n)."""
        t = ca.SX.sym("t")
        f = ca.Function("w_r", [t], [self.w_r_expression(t)])
        return np.asarray(f.map(len(times))(np.asarray(times)[None, :])).T

    def errors(self, ctx: Context) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(e, e_v, the feedback part -F_v e_v - F_p e + d_m - q_n of (3.7))."""
        e = ctx.q - ctx.q_d
        ev = ctx.qd - ctx.qd_d + self.lambda_p * e
        qn = self.sigma_n * ca.dot(e, e) * ev
        dm = self.case.disturbance.known_part(ctx.qd, self.plant.smooth_sign)
        feedback = -ca.DM(self.F_v) @ ev - ca.DM(self.F_p) @ e + dm - qn
        return e, ev, feedback

    def energy(self, ctx: Context, e: ca.SX, ev: ca.SX) -> ca.SX:
        """ebar^T ebar = e_v^T M e_v + e^T (F_p + lambdahat^2 lambda_p^2 I) e, twice (3.17)."""
        return ca.dot(ev, self.plant.M(ctx.q) @ ev) + _quadratic(e, self.P)

    def settings(self):
        # w_r of the simulated plant (nominal parameters), sampled: what the law meets.
        return super().settings() | {
            "w_r_lower": self.w_fine.min(axis=0).tolist(),
            "w_r_upper": self.w_fine.max(axis=0).tolist(),
        }


class SadeghDccl(_Sadegh):
    """The desired compensation control law DCCL, (3.7)-(3.9).

    ``q = W(x_d, xdot_d, xdot_d, xddot_d) Theta - F_v e_v - F_p e + d_m - q_n``,
    ``W Theta = M(x_d) xddot_d + C(x_d, xdot_d) xdot_d + g(x_d)`` at the
    nominal parameters (exact compensation along the desired trajectory).
    Lyapunov-like value: (3.17) at the end of each period.
    """

    id = "dccl"
    equations = "Sadegh et al. (3.7)-(3.9), V of (3.17)"

    def law(self, ctx: Context) -> Law:
        e, ev, feedback = self.errors(ctx)
        w_r = ctx.signals.add("w_r", self.w_r_expression(ctx.signals.t))
        lyap = 0.5 * self.energy(ctx, e, ev)
        return Law(w_r + feedback, ca.SX(0, 1), ca.SX(0, 1), {"ev": ev, "lyap": lyap})


class SadeghDcal(_Sadegh):
    """DCAL (4.1)-(4.2): DCCL with an estimate, ``dTheta_hat/dt = -Gamma W^T e_v``.

    W(t) = W(x_d, xdot_d, xdot_d, xddot_d) from the model's linear
    parametrization (:func:`verify.properties.regressor`), Theta its
    parameter combinations at the nominal values; Theta_hat starts from
    zero and runs continuously across periods.  Lyapunov-like value: (3.17)
    plus ``1/2 Theta_tilde^T Gamma^{-1} Theta_tilde`` at the end of each period.
    """

    id = "dcal"
    equations = "Sadegh et al. (4.1)-(4.2), V of (3.17) + Theta_tilde^T Gamma^-1 Theta_tilde / 2"

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        super().__init__(case, plant, times, constants, theorem)
        reg = regressor(case.model)
        if reg is None:
            raise ComputationError(f"{case.model.name} has no linear parametrization for DCAL")
        self.regressor = reg
        values = case.model.nominal_values()
        self.theta = np.array([float(sp.sympify(th).xreplace(values)) for th in reg.theta])
        self.n_extra = len(self.theta)
        self.Gamma = self.gain("Gamma", self.n_extra)
        self.Gamma_inv = np.linalg.inv(self.Gamma)

    def law(self, ctx: Context) -> Law:
        e, ev, feedback = self.errors(ctx)
        x, v, a = self.plant.desired(ctx.signals.t)
        model = self.case.model
        symbols = {s: x[i] for i, s in enumerate(model.q)}
        symbols |= {s: v[i] for i, s in enumerate(model.qd)}
        symbols |= {s: v[i] for i, s in enumerate(self.regressor.v)}
        symbols |= {s: a[i] for i, s in enumerate(self.regressor.a)}
        W = ctx.signals.add("W", matrix_to_casadi(self.regressor.Y, symbols))
        theta_hat = ctx.extra
        error = theta_hat - ca.DM(self.theta)
        lyap = 0.5 * self.energy(ctx, e, ev) + 0.5 * _quadratic(error, self.Gamma_inv)
        return Law(
            W @ theta_hat + feedback,
            -ca.DM(self.Gamma) @ (W.T @ ev),
            ca.SX(0, 1),
            {"ev": ev, "theta_hat": theta_hat, "lyap": lyap},
        )


def _project(w, lower, upper, delta):
    """The projection (5.6): pass inside the bounds widened by delta, else clip to the bounds."""
    if isinstance(w, np.ndarray):
        return np.where(w < lower - delta, lower, np.where(w > upper + delta, upper, w))
    lo, hi = ca.DM(lower), ca.DM(upper)
    return ca.if_else(w < lo - delta, lo, ca.if_else(w > hi + delta, hi, w))


class _Repetitive(_Sadegh):
    """Common part of RCL and HRCL: K_L, the margin delta and the projection bounds of (5.6).

    The bounds are the certified outer ends of w_r's componentwise bounds
    (the constants ``w_r_min_i``, ``w_r_max_i``: lower end of the inf,
    upper end of the sup, over the case's envelope), which contain w_r of
    every parameter the case allows, as (5.3) requires.  Without them they
    are sampled from w_r at the nominal parameters, and the scheme says it
    is outside its theorem.
    """

    theorem = ""

    @classmethod
    def required(cls, case):
        # the certified bounds of w_r that set the projection (5.6), optional
        return (*cls.needs, *w_r_names(case.model.n))

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        super().__init__(case, plant, times, constants, theorem)
        self.n_input = self.n
        self.K_L = self.gain("K_L")
        self.K_L_inv = np.linalg.inv(self.K_L)
        self.delta = self.scalar("delta") if "delta" in case.gains else 0.0
        self.outside: list[str] = []
        names = w_r_names(self.n)
        if all(name in constants for name in names):
            ends = {name: float(constants[name]) for name in names}
            self.w_lower = np.array([ends[f"w_r_min_{i}"] for i in range(1, self.n + 1)])
            self.w_upper = np.array([ends[f"w_r_max_{i}"] for i in range(1, self.n + 1)])
            self.projection = "certified bounds of w_r over the case's envelope (5.3)"
        else:
            self.w_lower = self.w_fine.min(axis=0)
            self.w_upper = self.w_fine.max(axis=0)
            self.projection = "w_r sampled at the nominal parameters"
            self.outside.append(
                "the projection bounds (5.6) are sampled at the nominal parameters, not the "
                "certified bounds of w_r"
            )

    def settings(self):
        if self.outside:
            verdict = f"outside {self.theorem}: " + "; ".join(self.outside)
        else:
            verdict = (
                f"the law as {self.theorem} sets it (whether its conditions hold is the "
                "checker's verdict)"
            )
        return super().settings() | {
            "theorem": verdict,
            "projection": self.projection,
            "projection_lower": self.w_lower.tolist(),
            "projection_upper": self.w_upper.tolist(),
            "delta": self.delta,
        }


class SadeghRcl(_Repetitive):
    id = "rcl"
    equations = "Sadegh et al. (5.4)-(5.6), dead zone of Remark 2, V of (5.10)"
    n_quad = 1
    plot_signals = ("q", "qd", "q_d", "qd_d", "ev", "w_error")

    theorem = "Theorem 5.1"

    def __init__(self, case, plant, times, constants, theorem=None, dead_zone=0.0) -> None:
        super().__init__(case, plant, times, constants, theorem)
        self.dead_zone = dead_zone
        if dead_zone > 0:
            self.outside.append(
                f"Remark 2's dead zone |e_v| < {dead_zone:g} is added to the law of the theorem"
            )

    def law(self, ctx: Context) -> Law:
        e, ev, feedback = self.errors(ctx)
        w_r = ctx.signals.add("w_r", self.w_r_expression(ctx.signals.t))
        learned = _project(ctx.u - ca.DM(self.K_L) @ ev, self.w_lower, self.w_upper, self.delta)
        w_hat = learned
        if self.dead_zone > 0:
            w_hat = ca.if_else(ca.norm_2(ev) < self.dead_zone, ctx.u, learned)
        w_error = w_hat - w_r
        lyap = 0.5 * self.energy(ctx, e, ev) + 0.5 * ctx.quad[0]
        return Law(
            w_hat + feedback,
            ca.SX(0, 1),
            _quadratic(w_error, self.K_L_inv),
            {"ev": ev, "w_hat": w_hat, "w_error": w_error, "lyap": lyap},
        )

    def next_input(self, U, Y):
        return Y["w_hat"].copy()

    def settings(self):
        return super().settings() | {"dead_zone": self.dead_zone}


class SadeghHrcl(_Repetitive):
    """HRCL (6.3)-(6.7): the repetitive estimate updated every dt_L from integrated errors.

    ``q = what_r(t) - F_v e_v - F_p e + d_m - q_n`` (6.3), ``what_r`` held at
    ``what_d(j, k)`` on ``[t_jk, t_j(k+1))`` (6.4);
    ``what_d(j+1, k) = pi(what_d(j, k) - K_L e_v*(j, k))`` (6.5) with
    ``e_v*(j, k) = int e_v`` over the interval (6.6a), unless
    ``ebar*^2(j, k) = int (e_v^T e_v + kappa_p e^T F_p e) <= eps^2 dt_L``
    (6.6b-c, 6.7), when ``what_d(j+1, k) = what_d(j, k)``.
    As Theorem 6.1 computes them: the split (3.22), (3.24)-(3.25) is the
    checker's, ``F_v1 = F_v - F_v2`` with ``F_v2 = F_v2_scale I`` and
    ``lambdabar_p = lambda_p - lambdatilde_p`` (the constants ``F_v2_scale``
    and ``lambda_p_tilde``); ``lambda_v`` is the smallest eigenvalue of the
    symmetric ``F_v1 - dt_L K_L / 2`` (6.13), ``kappa_p = lambdabar_p /
    lambda_v`` (6.6b) and ``eps = dw_d / lambda_v`` (6.15) with dw_d the
    certified upper bound of max |w_r(t) - w_r(t_jk)| (6.10) (the constant
    ``dw_d``).  Without the split the limit F_v1 = F_v, lambdabar_p =
    lambda_p is taken, without dw_d the discretisation error sampled at the
    nominal parameters, and where lambda_v <= 0 (no dead zone is defined)
    the law runs without one (every sample updates); each of these is
    outside the theorem and ``settings()["theorem"]`` says so.  Lyapunov-like
    value: the sequence (6.11) at the start of the next period,
    ``V(j+1, 0) = 1/2 ebar^T ebar + 1/2 sum_s wtilde_d(j+1, s)^T K_L^{-1}
    wtilde_d(j+1, s)`` over the N samples of a period, ``wtilde_d = w_r(s dt_L)
    - what_d``; (5.10) does not fit the sampled law (its integral weighs the
    samples with dt_L, (6.11) does not).
    """

    id = "hrcl"
    equations = "Sadegh et al. (6.3)-(6.7), V(j, 0) of (6.11)"
    hold = True
    plot_signals = ("q", "qd", "q_d", "qd_d", "ev", "w_error")

    theorem = "Theorem 6.1"

    @classmethod
    def required(cls, case):
        return (*super().required(case), "dw_d", *HRCL_QUANTITIES)

    def __init__(self, case, plant, times, constants, theorem=None) -> None:
        super().__init__(case, plant, times, constants, theorem)
        self.n_quad = self.n + 1
        self.dt_L = self.scalar("dt")
        steps = len(times) - 1
        dt = (times[-1] - times[0]) / steps
        ratio = self.dt_L / dt
        self.L = round(ratio)
        if self.L < 1 or abs(ratio - self.L) > 1e-9 * ratio or steps % self.L:
            raise InputError(
                str(case.path),
                "gains.dt",
                f"the learning period {self.dt_L:g} s must be a whole number of simulation "
                f"steps ({dt:g} s) dividing the period",
            )
        self.samples = steps // self.L
        # The held input jumps every L grid intervals; CVODES restarts there.
        self.restart = self.L
        fine = np.linspace(times[0], times[-1], _FINE * steps + 1)
        sample_of = np.minimum(np.floor((fine - times[0]) / self.dt_L + 1e-9), self.samples - 1)
        held = self.w_r_on(times[0] + sample_of * self.dt_L)
        self.discretisation = float(np.max(np.linalg.norm(self.w_fine - held, axis=1)))
        self.w_d = self.w_r_on(times[0] + self.dt_L * np.arange(self.samples))
        self._split(constants)

    def _split(self, constants: Mapping[str, float]) -> None:
        """F_v1, lambda_v, kappa_p and the dead zone eps, as Theorem 6.1 computes them."""
        if "F_v2_scale" in constants and "lambda_p_tilde" in constants:
            self.F_v2_scale = float(constants["F_v2_scale"])
            lambda_p_tilde = float(constants["lambda_p_tilde"])
            self.split = "the checker's split (3.22), (3.24)-(3.25): F_v2 = F_v2_scale I"
        else:
            self.F_v2_scale = lambda_p_tilde = 0.0
            self.split = "limit F_v1 = F_v, lambda_bar_p = lambda_p"
            self.outside.append(f"no split from the checker: the {self.split} is taken")
        self.F_v1 = self.F_v - self.F_v2_scale * np.eye(self.n)
        self.lambda_bar_p = self.lambda_p - lambda_p_tilde
        shifted = self.F_v1 - 0.5 * self.dt_L * self.K_L
        self.lambda_v = float(np.linalg.eigvalsh(0.5 * (shifted + shifted.T))[0])
        if "dw_d" in constants:
            self.dw_d = float(constants["dw_d"])
        else:
            self.dw_d = self.discretisation
            self.outside.append(
                "the discretisation error (6.10) is sampled at the nominal parameters, not "
                "its certified upper bound"
            )
        if "lambda_v_lo" in constants and "lambda_v_hi" in constants:
            lo, hi = float(constants["lambda_v_lo"]), float(constants["lambda_v_hi"])
            if not lo <= self.lambda_v <= hi:
                self.outside.append(
                    f"the checker's lambda_v [{lo:.6g}, {hi:.6g}] does not contain "
                    f"lambda_min(F_v1 - dt K_L / 2) = {self.lambda_v:.6g}"
                )
        self.kappa_p: float | None = None
        self.eps: float | None = None
        if self.lambda_v > 0:
            self.kappa_p = self.lambda_bar_p / self.lambda_v
            self.eps = self.dw_d / self.lambda_v
            if not self.lambda_bar_p > 0:
                self.outside.append(f"lambda_bar_p = {self.lambda_bar_p:.6g} is not positive")
        else:
            self.outside.append(
                f"lambda_v = lambda_min(F_v1 - dt K_L / 2) = {self.lambda_v:.6g} is not "
                "positive (6.13), so there is no dead zone (6.15): every sample updates"
            )

    def law(self, ctx: Context) -> Law:
        e, ev, feedback = self.errors(ctx)
        w_r = ctx.signals.add("w_r", self.w_r_expression(ctx.signals.t))
        energy = self.energy(ctx, e, ev)
        # Without a dead zone ebar*^2 decides nothing; kappa_p = 0 then keeps it finite.
        es = ca.dot(ev, ev) + (self.kappa_p or 0.0) * _quadratic(e, self.F_p)
        return Law(
            ctx.u + feedback,
            ca.SX(0, 1),
            ca.vertcat(ev, es),
            {
                "ev": ev,
                "w_error": ctx.u - w_r,
                "energy": energy,
                "ev_int": ctx.quad[: self.n],
                "es_int": ctx.quad[self.n],
            },
        )

    def _samples_of(self, U: np.ndarray) -> np.ndarray:
        return U[: -1 : self.L]

    def next_input(self, U, Y):
        w_d = self._samples_of(U)
        edges = np.arange(self.samples + 1) * self.L
        ev_star = np.diff(Y["ev_int"][edges], axis=0)
        es_star = np.diff(Y["es_int"][edges, 0])
        learned = _project(w_d - ev_star @ self.K_L.T, self.w_lower, self.w_upper, self.delta)
        if self.eps is None:
            return self._held(learned)
        update = es_star > self.eps**2 * self.dt_L
        return self._held(np.where(update[:, None], learned, w_d))

    def _held(self, w_next: np.ndarray) -> np.ndarray:
        """The grid input holding each sample of ``w_next`` over its L intervals."""
        held = np.repeat(w_next, self.L, axis=0)
        return np.vstack([held, held[-1:]])

    def lyapunov(self, Y, U_next):
        error = self.w_d - self._samples_of(U_next)
        learning = np.einsum("si,ij,sj->", error, self.K_L_inv, error)
        return float(0.5 * Y["energy"][-1, 0] + 0.5 * learning)

    def settings(self):
        return super().settings() | {
            "dt_L": self.dt_L,
            "split": self.split,
            "F_v2_scale": self.F_v2_scale,
            "F_v1": self.F_v1.tolist(),
            "lambda_bar_p": self.lambda_bar_p,
            "lambda_v": self.lambda_v,
            "kappa_p": self.kappa_p,
            "dw_d": self.dw_d,
            "w_r_discretisation": self.discretisation,
            "dead_zone": self.eps,
        }


SCHEME_CLASSES: dict[str, type[Scheme]] = {
    cls.id: cls
    for cls in (
        DoIlc,
        TayebiLaw1,
        TayebiLaw2,
        TayebiLaw3,
        SadeghDccl,
        SadeghDcal,
        SadeghRcl,
        SadeghHrcl,
    )
}
"""The implemented schemes by name: the ``scheme`` a theorem declares selects one."""

SCHEMES = tuple(SCHEME_CLASSES)
"""Names of the implemented schemes (:attr:`verify.theorems.Theorem.scheme`)."""


def _scheme_of(case: Case, theorem_id: str) -> tuple[Theorem, type[Scheme]]:
    """The theorem of the case (over ``case.base_law`` for a variant) and its scheme's class.

    Raises
    ------
    InputError
        For an id the registry does not know, or a variant without its base law.
    ArgumentError
        For a theorem that declares no scheme, or one not implemented here.
    """
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    cls = SCHEME_CLASSES.get(theorem.scheme) if theorem.scheme is not None else None
    if cls is None:
        declared = "declares none" if theorem.scheme is None else f"{theorem.scheme!r} is not one"
        raise ArgumentError(
            "scheme",
            f"{theorem_id} has no simulation scheme ({declared} of {', '.join(SCHEMES)})",
        )
    return theorem, cls


def required_constants(case: Case, theorem_id: str) -> tuple[str, ...]:
    """The constants a run of the theorem's scheme takes (:mod:`verify.simulate.constants`).

    The model constants its Lyapunov-like quantity needs and, for RCL and
    HRCL, the theorem constants that set the law as Theorem 5.1 or 6.1 does
    (optional: without them the scheme runs outside its theorem and says so).

    Raises
    ------
    InputError, ArgumentError
        As :func:`make_scheme`.
    """
    return _scheme_of(case, theorem_id)[1].required(case)


def make_scheme(
    case: Case,
    theorem_id: str,
    plant: Plant,
    times: np.ndarray,
    constants: Mapping[str, float],
    dead_zone: float | None = None,
) -> Scheme:
    """The scheme object that runs a theorem of the case.

    Parameters
    ----------
    case, plant, times, constants
        See :class:`Scheme`.
    theorem_id : str
        A registered theorem id; the scheme its theorem declares runs, with
        alignment where the theorem declares it (``ailc-4`` runs
        ``case.base_law``'s law so).
    dead_zone : float, optional
        RCL only: the width eps of Remark 2's dead zone (default 0: none, the
        law of Theorem 5.1).

    Raises
    ------
    InputError
        For an id the registry does not know, or a variant without its base law.
    ArgumentError
        (parameter ``scheme``) for a theorem without a simulation scheme.
    """
    theorem, cls = _scheme_of(case, theorem_id)
    if issubclass(cls, SadeghRcl):
        return cls(case, plant, times, constants, theorem, dead_zone or 0.0)
    return cls(case, plant, times, constants, theorem)


def periodic(case: Case, tolerance: float = 1e-9) -> bool:
    """Whether q_d and its first two derivatives agree at 0 and T (alignment, (5.1))."""
    T = case.trajectory.T
    for order in range(3):
        start, end = case.trajectory.evaluate(np.array([0.0, T]), order)
        if not np.allclose(start, end, rtol=0.0, atol=tolerance * max(1.0, math.fabs(T))):
            return False
    return True
