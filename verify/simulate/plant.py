"""The simulated plant: the case's robot at nominal parameters, with its disturbance.

The model's sympy M, C, G (parameters at their nominal values) and the
desired trajectory q_d(t) are rebuilt as CasADi SX graphs by
:mod:`verify.simulate.expressions`.  The plant integrated by every scheme is

    M(q) qddot + C(q, qdot) qdot + G(q) = tau - d_f(qdot, tau) + d_k(t),

where ``-d_f(qdot, tau) + d_k(t)`` is the case's disturbance model's own
CasADi expression (:meth:`verify.disturbance.Disturbance.torque`: the
friction of Bouakrif et al. opposes the motion on the torque side, Tayebi's
``d_k`` is added to it), with the plant's per-joint :func:`smooth_sign` for
the discontinuous ``sgn`` it may need.

The sign terms of a control law (Tayebi's ``sgn(qtildedot)``) are read by
the plant's sign law (:mod:`verify.simulate.sliding`): by default the
theorems' own elementwise signum, kept set-valued (:meth:`Plant.sign`
returns a placeholder that each step of the fast path selects, see
:mod:`verify.simulate.sliding`), or one of Remark 7's saturations.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from verify.case import T_SYMBOL, Case
from verify.simulate.expressions import matrix_to_casadi
from verify.simulate.sliding import DEFAULT_SIGN_LAW, SignLaw, sign_law

__all__ = ["Plant", "saturate", "sgn", "smooth_sign", "spd_solve"]


def sgn(x: ca.SX) -> ca.SX:
    """The signum applied to every element of x (Tayebi, Theorem 1): 1, -1, or 0 at 0.

    The single-valued function; where a law's ``sgn(x)`` makes the
    right-hand side discontinuous the simulation keeps it set-valued at 0
    (:meth:`Plant.sign`).
    """
    return ca.sign(x)


def saturate(x: ca.SX, eps: float) -> ca.SX:
    """Tayebi's Remark 7 saturation of a vector: ``f(x) = x / max(eps, ||x||)``.

    Remark 7 offers it in place of the laws' ``sgn(x)``, which Theorem 1
    defines as the signum of every element (:func:`sgn`; the proofs use
    ``x^T sgn(x) = ||x||_1 >= ||x||_2``).  It is a different law with a
    weaker promise: it equals ``x / ||x||`` where ``||x|| >= eps`` and
    ``x / eps`` inside the ball, so it is continuous and Lipschitz with
    constant 1/eps, and the error converges only to a neighbourhood that
    shrinks with eps (Remark 7).  The norm is ``sqrt(max(|x|^2, 1e-300))``: the same value
    wherever it can exceed eps, and a finite derivative at x = 0 (``norm_2``'s
    is 0 / 0 there, which made the Jacobian of RODAS3 NaN at every trial's start).
    """
    return x / ca.fmax(eps, ca.sqrt(ca.fmax(ca.sumsqr(x), 1e-300)))


def smooth_sign(x: ca.SX, eps: float) -> ca.SX:
    """A per-component ramp in place of sgn: ``x_i / max(eps, |x_i|)``.

    For the Coulomb friction of each joint, which opposes that joint's own
    velocity: ``sgn(x_i)`` where ``|x_i| >= eps``, linear in between, so
    Lipschitz with constant 1/eps.  Applied to a law's sign vector it is
    Remark 7's saturation read per element (``remark7-elementwise``).
    """
    return x / ca.fmax(eps, ca.fabs(x))


def spd_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """``A^{-1} b`` for a symmetric positive definite ``A`` by an LDL^T factorisation.

    No square roots and no pivoting: M(q) is symmetric (model files are
    rejected otherwise) and positive definite (P1), where LDL^T without
    pivoting is stable.  Written out in SX it is cheaper than CasADi's
    symbolic QR, which matters inside the RK4 stages.  Should M lose
    definiteness, a pivot d_i <= 0 yields non-finite or wild states, which
    the divergence check reports.
    """
    n = A.size1()
    L = [[ca.SX(0)] * n for _ in range(n)]
    d = [ca.SX(0)] * n
    for j in range(n):
        d[j] = A[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    y = [ca.SX(0)] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
    x = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


@dataclass(frozen=True, eq=False)
class Plant:
    """The robot of a case as CasADi expressions.

    Attributes
    ----------
    n : int
        Number of joints.
    M, C, G : casadi.Function
        ``M(q)``, ``C(q, qdot)``, ``G(q)`` at the nominal parameters.
    desired : casadi.Function
        ``t -> (q_d, qdot_d, qddot_d)``.
    case : Case
    eps : float
        Width of the saturation (:meth:`saturate`) and of the per-joint ramp
        (:meth:`smooth_sign`) standing in for discontinuous sign terms.
    smoothed : list of str
        What either has been applied to, so a run can say whether its eps
        matters.
    coriolis : casadi.Function or None
        ``(q, v) -> C(q, v) v`` when the model has a faster form (URDF graphs).
    sign_law : SignLaw
        How a law's ``sgn`` is read (:data:`verify.simulate.sliding.SIGN_LAWS`).
    switches : list of (casadi.SX, casadi.SX, str)
        The set-valued sign vectors of the sgn law: each placeholder, the
        vector whose signum it stands for, and where it is used
        (:func:`verify.simulate.loop.closed_loop` resolves them).
    """

    n: int
    M: ca.Function
    C: ca.Function
    G: ca.Function
    desired: ca.Function
    case: Case
    eps: float
    smoothed: list[str] = field(default_factory=list)
    coriolis: ca.Function | None = None
    sign_law: SignLaw = field(default_factory=lambda: sign_law(DEFAULT_SIGN_LAW))
    switches: list[tuple[ca.SX, ca.SX, str]] = field(default_factory=list)

    def coriolis_vector(self, q: ca.SX, v: ca.SX) -> ca.SX:
        """``C(q, v) v``: for URDF models by the graph's recursive Newton-Euler pass.

        Every closed loop needs C only through this product; the recursion
        costs O(n) operations where ``C(q, v) @ v`` costs O(n^3) (at six
        joints about 1,100 against 12,000, which is what gcc must compile).
        """
        if self.coriolis is not None:
            return self.coriolis(q, v)
        return self.C(q, v) @ v

    @classmethod
    def from_case(cls, case: Case, eps: float, sign: str = DEFAULT_SIGN_LAW) -> Plant:
        """Build the plant of a case (nominal parameters) with saturation width ``eps``.

        ``sign`` names the reading of the laws' sign terms
        (:data:`verify.simulate.sliding.SIGN_LAWS`; a name it lacks raises KeyError).
        """
        model = case.model
        n = model.n
        q = ca.SX.sym("q", n)
        qd = ca.SX.sym("qd", n)
        t = ca.SX.sym("t")
        if model.dynamics is not None:
            # URDF models: the plant is the model's own graph at the nominal parameters
            graph = model.dynamics.numeric([float(p.nominal) for p in model.parameters])
            M, C, G, coriolis = graph["M"], graph["C"], graph["G"], graph["coriolis"]
        else:
            coriolis = None
            M_sym, C_sym, G_sym = model.at_nominal()
            symbols = {s: q[i] for i, s in enumerate(model.q)}
            symbols |= {s: qd[i] for i, s in enumerate(model.qd)}
            M = ca.Function("M", [q], [matrix_to_casadi(M_sym, symbols)])
            C = ca.Function("C", [q, qd], [matrix_to_casadi(C_sym, symbols)])
            G = ca.Function("G", [q], [matrix_to_casadi(G_sym, symbols)])
        traj = case.trajectory
        tsym = {T_SYMBOL: t}
        desired = ca.Function(
            "desired",
            [t],
            [matrix_to_casadi(m, tsym) for m in (traj.q, traj.qd, traj.qdd)],
        )
        return cls(n, M, C, G, desired, case, eps, coriolis=coriolis, sign_law=sign_law(sign))

    def _smoothed(self, what: str) -> None:
        if what not in self.smoothed:
            self.smoothed.append(what)

    def saturate(self, x: ca.SX, what: str) -> ca.SX:
        """Remark 7's :func:`saturate` with the plant's eps, for the vector sgn(x) in ``what``."""
        self._smoothed(f"{what} (Remark 7: x / max(eps, |x|))")
        return saturate(x, self.eps)

    def sign(self, x: ca.SX, what: str) -> tuple[ca.SX, ca.SX]:
        """A law's ``sgn(x)`` as the plant's sign law reads it, and ``x^T`` times it.

        The sgn law returns a placeholder for the elementwise signum, which
        stays set-valued where an element is 0 (each step selects its value:
        :mod:`verify.simulate.sliding`), and ``x^T sgn(x) = ||x||_1`` exactly,
        so the learned parameters stay free of the placeholder.  Remark 7's
        laws return the saturation and ``x^T f(x)``.
        """
        name = self.sign_law.name
        if name == "sgn":
            sigma = ca.SX.sym(f"sgn{len(self.switches)}", x.numel())
            self.switches.append((sigma, x, what))
            return sigma, ca.sum1(ca.fabs(x))
        if name == "remark7-vector":
            value = self.saturate(x, what)
        else:
            self._smoothed(f"{what} (Remark 7 per element: x_i / max(eps, |x_i|))")
            value = smooth_sign(x, self.eps)
        return value, ca.dot(x, value)

    def smooth_sign(self, x: ca.SX, what: str) -> ca.SX:
        """The per-joint :func:`smooth_sign` with the plant's eps, for ``sgn(x_i)`` in ``what``."""
        self._smoothed(f"{what} (per joint: x_i / max(eps, |x_i|))")
        return smooth_sign(x, self.eps)

    def disturbance(
        self, signals: Mapping[str, ca.SX], qd: ca.SX, tau: ca.SX, draw: ca.SX
    ) -> ca.SX:
        """The disturbance torque on the actuator side: the case's model's own expression.

        Parameters
        ----------
        signals : the model's time signals (``Disturbance.time_signals``), tabulated
        qd : joint velocities
        tau : applied torque
        draw : the trial's random level (``Disturbance.draws``)
        """
        return self.case.disturbance.torque(
            qd=qd, tau=tau, draw=draw, signals=signals, sign=self.smooth_sign
        )

    def acceleration(
        self, signals: Mapping[str, ca.SX], q: ca.SX, qd: ca.SX, tau: ca.SX, draw: ca.SX
    ) -> ca.SX:
        """qddot of the plant under the applied torque ``tau``."""
        rhs = (
            tau + self.disturbance(signals, qd, tau, draw) - self.coriolis_vector(q, qd) - self.G(q)
        )
        return spd_solve(self.M(q), rhs)

    def desired_on(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, qdot_d, qddot_d on a time grid: three arrays of shape (len(times), n)."""
        values = self.desired.map(len(times))(np.asarray(times, dtype=float)[None, :])
        return tuple(np.asarray(v).T for v in values)
