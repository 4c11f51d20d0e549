"""Trajectory constants of a case on a graph (URDF) model: w_r, dw_d and l_c.

The same constants as :mod:`verify.bounds.trajectory`, which builds them from
sympy closed forms a URDF model does not have; here they are tapes of the
model's CasADi graph composed with the desired trajectory (its sympy
expressions in ``t`` converted to SX, their constants as enclosed data,
:func:`verify.bounds.graph_problems.sympy_to_casadi`):

* ``w_r(t) = M(q_d) qdd_d + C(q_d, qd_d) qd_d + G(q_d)`` by the Newton-Euler
  pass of the chain (:meth:`verify.model.chain.ChainDynamics.inverse_dynamics`,
  O(n) against the O(n^3) of forming C), each component's sup and inf over
  ``t`` in ``[0, T]`` and the parameter box by branch and bound;
* ``dw_d <= dt sup_t |wdot_r(t)|`` (mean-value inequality), ``wdot_r`` by
  CasADi's derivative of the same tape; the lower end is the largest sampled
  sample-and-hold error, evaluated in interval arithmetic;
* ``l_c <= sup_q sqrt(sum_jk ||dC_k/dq_j||_F^2)`` (Cauchy-Schwarz for each q,
  ``C = sum_k v_k C_k``): one supremum of the sum, which is at most the sum
  of the suprema that :func:`verify.bounds.trajectory.coriolis_lipschitz`
  adds; the lower end is the norm at the best of seeded samples ``(q, u,
  v)``, in interval arithmetic.  The upper end is a formula, not refined
  toward the tolerance: ``stopped_by = "formula"`` unless the gap is reached.

Free parameters (an interval payload) are box variables of w_r and l_c; the
sampled lower ends take them at the centre of their box, which is one of
the points the suprema range over.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds.branch import DEFAULT_BUDGET
from verify.bounds.compile import Tape, hessian_pairs
from verify.bounds.envelope import Envelope
from verify.bounds.executor import Executor
from verify.bounds.graph_problems import (
    GraphSetup,
    enclosure,
    sympy_to_casadi,
)
from verify.bounds.graph_problems import upper_triangle as _upper
from verify.bounds.objective import BoxBounds, ScalarObjective
from verify.bounds.problem import Problem, solve
from verify.bounds.result import Bound
from verify.bounds.spectral import sum_up
from verify.bounds.trajectory import _norm_lower, _status
from verify.bounds.value import Value
from verify.errors import ComputationError
from verify.linalg import largest_singular

__all__ = [
    "SecondDerivativeNorm",
    "coriolis_lipschitz",
    "discretisation_error",
    "repetitive_signal_bounds",
]


class _Composed:
    """The case's trajectory on the graph of its model: t, the SX of w_r, and their tapes."""

    def __init__(self, setup: GraphSetup, trajectory) -> None:
        self.setup, self.T = setup, float(trajectory.T)
        self.t = ca.SX.sym("t")
        exprs = [*trajectory.q, *trajectory.qd, *trajectory.qdd]
        outputs, data, values = sympy_to_casadi(exprs, {trajectory.t: self.t})
        n = setup.n
        q, qd, qdd = (ca.vertcat(*outputs[k * n : (k + 1) * n]) for k in range(3))
        graph = setup.graph
        self.w = ca.substitute(graph.signal(qd, qdd), graph.q, q)
        self.data = ca.vertcat(setup.data, data)
        self.enclosures = setup.enclosures + [enclosure(v) for v in values]
        self.time = (self.t, sp.Symbol(str(trajectory.t), real=True), 0.0, self.T)

    def tape(self, expr: ca.SX) -> tuple[Tape, tuple[sp.Symbol, ...], np.ndarray, np.ndarray]:
        return self.setup.tape(expr, [self.time], data=(self.data, self.enclosures))

    def point(self, variables, t: float) -> np.ndarray:
        """A point of the tape's variables: time ``t``, free parameters at their centres."""
        centre = {c[1]: 0.5 * c[2] + 0.5 * c[3] for c in self.setup.candidates}
        return np.array([t if v is self.time[1] else centre[v] for v in variables], dtype=float)


def _sup(
    name: str, objective, variables, lo, hi, tol, budget, executor, transform="identity"
) -> Bound:
    problem = Problem(
        name=name,
        method="graph tapes (CasADi) of the dynamics along the trajectory, branch and bound",
        objective=objective,
        variables=variables,
        lo=lo,
        hi=hi,
        transform=transform,
    )
    return solve(problem, tol=tol, budget=budget, executor=executor)


def repetitive_signal_bounds(
    model,
    trajectory,
    envelope: Envelope,
    tol: float = 1e-3,
    budget: int = DEFAULT_BUDGET,
    executor: Executor | None = None,
) -> dict[str, Bound]:
    """Certified ``w_r_max_i``, ``w_r_min_i`` of each component of w_r over [0, T] and p.

    As :func:`verify.bounds.trajectory.repetitive_signal_bounds`; ``budget`` boxes each.
    """
    composed = _Composed(GraphSetup(model, envelope), trajectory)
    result = {}
    for i in range(model.n):
        tape, variables, lo, hi = composed.tape(composed.w[i])
        objective = ScalarObjective.from_tape(tape)
        top = _sup(f"w_r_max_{i + 1}", objective, variables, lo, hi, tol, budget, executor)
        tape, variables, lo, hi = composed.tape(-composed.w[i])
        bottom = _sup(
            f"w_r_min_{i + 1}",
            ScalarObjective.from_tape(tape),
            variables,
            lo,
            hi,
            tol,
            budget,
            executor,
            transform="negate",
        )
        result[top.name], result[bottom.name] = top, bottom
    return result


def discretisation_error(
    model,
    trajectory,
    envelope: Envelope,
    dt: float,
    tol: float = 1e-3,
    samples: int = 20,
    budget: int = DEFAULT_BUDGET,
    executor: Executor | None = None,
) -> Bound:
    """Bound of (6.10), ``max_t |w_r(t) - w_r(t_jk)|`` for a hold of period dt (module doc)."""
    start = time.perf_counter()
    composed = _Composed(GraphSetup(model, envelope), trajectory)
    rate = ca.jacobian(composed.w, composed.t)
    tape, variables, lo, hi = composed.tape(ca.dot(rate, rate))
    square = _sup(
        "wdot_r",
        ScalarObjective.from_tape(tape),
        variables,
        lo,
        hi,
        2 * tol,
        budget,
        executor,
        transform="sqrt",
    )
    step = (np.float64(dt), np.float64(dt))
    upper = float(ia.mul((np.float64(square.upper),) * 2, step)[1])
    w_tape, w_variables, _, _ = composed.tape(composed.w)
    holds = np.arange(0.0, composed.T, dt)
    offsets = np.linspace(0.0, dt, samples, endpoint=False)[1:]
    times = (holds[:, None] + offsets[None, :]).ravel()
    held = np.repeat(holds, len(offsets))
    now = np.stack([composed.point(w_variables, t) for t in times])
    then = np.stack([composed.point(w_variables, t) for t in held])
    errors = np.linalg.norm(w_tape.floats(now) - w_tape.floats(then), axis=1)
    k = int(np.argmax(errors))
    a = w_tape.enclose(now[k : k + 1], now[k : k + 1]).value
    b = w_tape.enclose(then[k : k + 1], then[k : k + 1]).value
    difference = ia.sub((a[0][0], a[1][0]), (b[0][0], b[1][0]))
    lower = min(_norm_lower((difference[0][:, None], difference[1][:, None]), np.ones(1)), upper)
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "dw_d",
        Value(lower, upper, min(max(float(errors[k]), lower), upper)),
        {"t": float(times[k])},
        f"upper: dt * certified sup |wdot_r| ({square.upper:.6g}) on graph tapes; lower: the "
        f"largest of {len(times)} sampled errors, in interval arithmetic",
        time.perf_counter() - start,
        _status(gap, tol, [square]),
        square.boxes,
        square.reason,
    )


class SecondDerivativeNorm:
    """``sum_{a,b,k,j} (d^2 M_ab / dq_k dq_j)^2`` from the order-2 jets of M's tape.

    The objective of l_c's upper end.  Its box bound is the natural enclosure
    of the Hessian jets (no derivative of the objective itself, which would
    need fourth derivatives of the graph: its boxes are split along their
    widest side); point values are the same jets at points.

    Parameters
    ----------
    tape : Tape
        Outputs: the upper triangle of the symmetric M, row by row.
    n : int
    """

    def __init__(self, tape: Tape, n: int) -> None:
        self.tape = tape
        rows, cols = np.triu_indices(n)
        j, k = hessian_pairs(tape.dim)
        # each off-diagonal entry of M and each mixed partial stands for two (exact doubling)
        self.weight = np.where(rows == cols, 1.0, 2.0)[:, None] * np.where(j == k, 1.0, 2.0)

    @property
    def dim(self) -> int:
        """Number of variables."""
        return self.tape.dim

    def _sum(self, hessian: ia.Interval, lower: bool) -> np.ndarray:
        n_boxes = hessian[0].shape[0]
        if lower:
            small = ia.mig(hessian)
            terms = ia.down(ia.sqr((small, small))[0] * self.weight)
            return -sum_up(-terms.reshape(n_boxes, -1))
        terms = ia.up(ia.sqr(hessian)[1] * self.weight)
        return sum_up(terms.reshape(n_boxes, -1))

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> BoxBounds:
        """Bounds over the boxes ``[lo, hi]`` of shape (N, d)."""
        c = 0.5 * lo + 0.5 * hi
        at_centre = self.tape.enclose(c, c, order=2).hessian
        upper = self._sum(self.tape.enclose(lo, hi, order=2).hessian, lower=False)
        value = self._value(at_centre)
        return BoxBounds(
            upper=np.where(np.isnan(upper), np.inf, upper),
            lower=self._sum(at_centre, lower=True),
            value=value,
            sensitivity=np.ones_like(lo),
        )

    def _value(self, hessian: ia.Interval) -> np.ndarray:
        middle = ia.mid(hessian)
        return (middle * middle * self.weight).reshape(middle.shape[0], -1).sum(axis=1)

    def values(self, x: np.ndarray) -> np.ndarray:
        """Float values at points ``x`` (N, d)."""
        return self._value(self.tape.enclose(x, x, order=2).hessian)

    def lower_at(self, x: np.ndarray) -> np.ndarray:
        """Certified lower bounds at points ``x`` (N, d)."""
        return self._sum(self.tape.enclose(x, x, order=2).hessian, lower=True)


def coriolis_lipschitz(
    model,
    envelope: Envelope,
    tol: float = 1e-3,
    samples: int = 4000,
    seed: int = 0,
    budget: int = DEFAULT_BUDGET,
    executor: Executor | None = None,
) -> Bound:
    """``l_c = sup_{q,|u|=|v|=1} |sum_j u_j dC(q, v)/dq_j|``: certified upper end.

    With ``H_{ab,kj} = d^2 M_ab / dq_k dq_j`` and the Christoffel symbols,
    ``(sum_j u_j dC(q, v)/dq_j)_ka = sum_ij u_j v_i T_ikaj``, ``T_ikaj = (H_{ka,ij}
    + H_{ki,aj} - H_{ia,kj}) / 2``; Cauchy-Schwarz (``|u (x) v| = 1``) and ``(x + y
    - z)^2 <= 3 (x^2 + y^2 + z^2)`` give ``l_c <= sqrt(sum T^2) <= (3/2) sqrt(sup_q
    sum H^2)``, one branch and bound (``budget`` boxes) on the Hessian jets of
    M's tape; the tape of ``sum_jk |dC_k/dq_j|_F^2`` itself has 158,000
    operations for the six-joint PUMA, against M's 1,174.  The lower end is
    the norm at the best of ``samples`` seeded ``(q, u, v)``, in interval
    arithmetic.  Valid for the Christoffel C of a graph (chain) model.
    """
    if model.dynamics is None:
        raise ComputationError(
            f"{model.name}: the l_c bound of the graph needs the Christoffel C of a chain model"
        )
    start = time.perf_counter()
    setup = GraphSetup(model, envelope)
    n = setup.n
    # free parameters are tape variables too: their second derivatives only raise the sum
    tape, variables, lo, hi = setup.tape(_upper(setup.M))
    if tape.dim == 0:
        return Bound("l_c", Value(0.0, 0.0, 0.0), {}, "M is constant: dC/dq is identically zero")
    problem = Problem(
        name="l_c",
        method="sqrt of sup sum (d^2 M / dq^2)^2 on the Hessian jets of M's graph tape",
        objective=SecondDerivativeNorm(tape, n),
        variables=variables,
        lo=lo,
        hi=hi,
        transform="sqrt",
        search=False,
    )
    square = solve(problem, tol=2 * tol, budget=budget, executor=executor)
    upper = float(ia.mul((np.float64(square.upper),) * 2, (np.float64(1.5),) * 2)[1])
    lower, estimate, witness = _coriolis_sample(setup, samples, seed, upper)
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "l_c",
        Value(lower, upper, min(max(estimate, lower), upper)),
        witness,
        "upper: Cauchy-Schwarz, 3/2 sqrt of a certified sup of sum (d^2 M_ab/dq_k dq_j)^2 on "
        f"graph tapes; lower: largest of {samples} seeded samples, in interval arithmetic",
        time.perf_counter() - start,
        _status(gap, tol, [square]),
        square.boxes,
        square.reason,
    )


def _coriolis_sample(setup: GraphSetup, samples: int, seed: int, upper: float):
    """Certified lower end, estimate and witness of l_c at seeded (q, u, v)."""
    n, graph = setup.n, setup.graph
    u, v = ca.SX.sym("u", n), ca.SX.sym("v", n)
    C_v = ca.substitute(setup.C, graph.qd, v)
    A = ca.jacobian(ca.vec(C_v), graph.q) @ u  # vec of sum_j u_j dC(q, v)/dq_j
    names = [sp.Dummy(f"u{j}") for j in range(n)] + [sp.Dummy(f"v{j}") for j in range(n)]
    extra = [(u[j], names[j], -1.0, 1.0) for j in range(n)]
    extra += [(v[j], names[n + j], -1.0, 1.0) for j in range(n)]
    a_tape, a_variables, a_lo, a_hi = setup.tape(A, extra)
    rng = np.random.default_rng(seed)
    points = rng.uniform(a_lo, a_hi, size=(samples, len(a_lo)))
    index = {name: k for k, name in enumerate(a_variables)}
    blocks = [
        [index[s] for s in names[:n] if s in index],
        [index[s] for s in names[n:] if s in index],
    ]
    for cols in blocks:  # unit u and v (in floats; their norms are bounded below)
        if cols:
            norms = np.linalg.norm(points[:, cols], axis=1, keepdims=True)
            points[:, cols] = points[:, cols] / np.where(norms > 0, norms, 1.0)
    matrices = a_tape.floats(points).reshape(-1, n, n).swapaxes(1, 2)  # column-major vec
    values, tops = largest_singular(matrices)
    k = int(np.argmax(values))
    at = points[k : k + 1]
    enclosure = a_tape.enclose(at, at).value
    # A is bilinear in (u, v): ||A(u/|u|, v/|v|)|| = ||A(u, v)|| / (|u| |v|)
    scale = (np.float64(1.0), np.float64(1.0))
    for cols in blocks:
        if cols:
            squares = ia.sqr((at[0, cols], at[0, cols]))[1]
            scale = ia.mul(scale, ia.sqrt((np.float64(0.0), np.float64(_sum_up(squares)))))
    x = tops[k]
    raw = _norm_lower((enclosure[0][0].reshape(n, n).T, enclosure[1][0].reshape(n, n).T), x)
    lower = float(ia.div((np.float64(raw),) * 2, (scale[1], scale[1]))[0]) if raw > 0 else 0.0
    lower = min(max(lower, 0.0), upper)
    witness = {str(s): float(at[0, index[s]]) for s in a_variables if s not in names}
    for j in range(n):
        for label, block in (("u", names[:n]), ("v", names[n:])):
            witness[f"{label}[{j + 1}]"] = (
                float(at[0, index[block[j]]]) if block[j] in index else 0.0
            )
    return lower, float(values[k]), witness


def _sum_up(values: np.ndarray) -> float:
    total = (np.float64(0.0), np.float64(0.0))
    for x in values:
        total = ia.add(total, (np.float64(x), np.float64(x)))
    return float(total[1])
