"""Sadegh et al.'s laws DCCL, DCAL, RCL and HRCL (schemes ``dccl``, ``dcal``, ``rcl``, ``hrcl``).

Decisions on the transcription slips of the paper: the Lyapunov function is
(3.17) with ``M^{1/2} e_v`` (not the printed ``M^2 e_v`` of (3.15));
W(x_d, xdot_d, xddot_d) is W(x_d, xdot_d, xdot_d, xddot_d) of (2.9); the
bounds in (5.6) are the componentwise lower and upper bounds of w_r
(underlined and barred); lambda_v of (6.13) is the smallest eigenvalue of
the symmetric F_v1 - dt K_L / 2, not its smallest singular value, as the
proof (A.12)-(A.15) needs (a negative definite matrix has a positive
sigma_min).  The per-joint sign of Coulomb friction in d_m stays per joint
(:func:`verify.simulate.plant.smooth_sign`).

RCL and HRCL run what their theorems cover when the run supplies the
theorem constants of :mod:`verify.simulate.constants` (the certified
bounds of w_r for the projection (5.6), and for HRCL the checker's split
and the certified discretisation error):
:func:`~verify.simulate.schemes.scheme.required_constants` names them.
Without them, or where the law's own quantities leave the theorem
(lambda_v <= 0), the scheme still runs with stand-ins and its
``settings()["theorem"]`` says why it is outside the theorem.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np
import sympy as sp

from verify.errors import ComputationError, InputError
from verify.properties import regressor
from verify.simulate.constants import HRCL_QUANTITIES, w_r_names
from verify.simulate.expressions import matrix_to_casadi
from verify.simulate.loop import Context, Law
from verify.simulate.schemes.scheme import Policy, Scheme, quadratic, register

__all__ = ["SadeghDcal", "SadeghDccl", "SadeghHrcl", "SadeghRcl"]


class _SadeghLaw(Scheme):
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
        self.w_fine = self.w_r_on(self.fine_times())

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
        return ca.dot(ev, self.plant.M(ctx.q) @ ev) + quadratic(e, self.P)

    def settings(self):
        # w_r of the simulated plant (nominal parameters), sampled: what the law meets.
        return super().settings() | {
            "w_r_lower": self.w_fine.min(axis=0).tolist(),
            "w_r_upper": self.w_fine.max(axis=0).tolist(),
        }


@register
class SadeghDccl(_SadeghLaw):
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


@register
class SadeghDcal(_SadeghLaw):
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
        lyap = 0.5 * self.energy(ctx, e, ev) + 0.5 * quadratic(error, self.Gamma_inv)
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


class _RepetitiveLaw(_SadeghLaw):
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


@register
class SadeghRcl(_RepetitiveLaw):
    id = "rcl"
    equations = "Sadegh et al. (5.4)-(5.6), dead zone of Remark 2, V of (5.10)"
    n_quad = 1
    plot_signals = ("q", "qd", "q_d", "qd_d", "ev", "w_error")

    theorem = "Theorem 5.1"

    @classmethod
    def create(cls, case, plant, times, constants, theorem, dead_zone=None):
        return cls(case, plant, times, constants, theorem, dead_zone or 0.0)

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
            quadratic(w_error, self.K_L_inv),
            {"ev": ev, "w_hat": w_hat, "w_error": w_error, "lyap": lyap},
        )

    def next_input(self, U, Y):
        return Y["w_hat"].copy()

    def settings(self):
        return super().settings() | {"dead_zone": self.dead_zone}


@register
class SadeghHrcl(_RepetitiveLaw):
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
        fine = self.fine_times()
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
        es = ca.dot(ev, ev) + (self.kappa_p or 0.0) * quadratic(e, self.F_p)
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
