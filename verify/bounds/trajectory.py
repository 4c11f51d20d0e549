"""Certified constants that depend on a case's desired trajectory, on both engines.

* sup over t in [0, T] of |qdot_d(t)|, |qddot_d(t)| (the V and A of the
  Sadegh et al. derivation, Tayebi's sup |qdot_d|), as the square root of a
  certified sup of the squared norm;
* outer bounds of each component of a trajectory expression (for velocity
  envelopes "desired velocity plus a margin");
* the repetitive signal w_r(t) = M(x_d) xddot_d + C(x_d, xdot_d) xdot_d +
  g(x_d) of Sadegh et al. (5.2): certified componentwise bounds over t and
  the parameter box (5.3), and the bound of its discretisation error (6.10),
  max_t |w_r(t) - w_r(t_jk)| <= dt sup_t |wdot_r(t)| by the mean-value
  inequality, the estimate being the largest sampled error;
* l_c = sup_{q, |u| = |v| = 1} |sum_j u_j dC(q, v)/dq_j|, the Lipschitz
  constant of C(., v) per unit v.

The trajectory's suprema are taken on its own sympy expressions in ``t``,
for every model.  The three constants of the dynamics along it (w_r, dw_d,
l_c) have two formulations each, one function per constant
(:func:`repetitive_signal_bounds`, :func:`discretisation_error`,
:func:`coriolis_lipschitz`): on the sympy closed forms of M, C, G, and, with
``graph=True``, on the CasADi graph of a URDF model, which has no closed
forms to print.  Where both formulations do the same steps they share them
(dw_d's skeleton reads the signal through :class:`_ClosedSignal` or
:class:`_Composed`; l_c's through :class:`_ClosedLipschitz` or
:class:`_GraphLipschitz`).  Which one a case's constant takes is the
registry's (:mod:`verify.bounds.registry`, through
:mod:`verify.bounds.case_scope`).  On the graph the trajectory's sympy
expressions in ``t`` are converted to SX, their constants as enclosed data
(:func:`verify.bounds.graph_problems.sympy_to_casadi`), and composed with the
model's graph:

* ``w_r`` by the Newton-Euler pass of the chain
  (:meth:`verify.model.chain.ChainDynamics.inverse_dynamics`, O(n) against
  the O(n^3) of forming C), each component's sup and inf over ``t`` in
  ``[0, T]`` and the parameter box by branch and bound;
* ``wdot_r`` by CasADi's derivative of the same tape;
* l_c from the Hessian jets of M's tape (:class:`SecondDerivativeNorm`).

The closed forms bound l_c by Cauchy-Schwarz: writing C(q, v) = sum_k v_k
C_k(q), |sum_jk u_j v_k dC_k/dq_j| <= sum_jk |u_j| |v_k| |dC_k/dq_j|_F <=
sqrt(sum_jk sup_q |dC_k/dq_j|_F^2) (sum_jk u_j^2 v_k^2 = 1): a certified but
not tight upper bound; the estimate is the largest value at seeded random
(q, u, v), so the reported gap says how loose it is.  The graph's
``sup_q sqrt(sum_jk ||dC_k/dq_j||_F^2)`` is one supremum of the sum, at most
the sum of the suprema the closed forms add.

Lower ends at sampled points (l_c, dw_d) are certified by evaluating the
expressions at the best sample in interval arithmetic (:func:`_norm_lower`):
a float evaluation is an estimate, never a bound.  Free parameters (an
interval payload) are box variables of w_r and l_c; the graph's sampled
lower ends take them at the centre of their box, which is one of the points
the suprema range over.  A constant whose gap stays above ``tol`` because
its upper end is a one-shot formula says so (``stopped_by = "formula"``);
one whose branch and bound ran out of boxes says ``"budget"``.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds.branch import DEFAULT_BUDGET
from verify.bounds.compile import Tape, hessian_pairs
from verify.bounds.envelope import Envelope
from verify.bounds.executor import Executor
from verify.bounds.graph_problems import GraphSetup, enclosure, sympy_to_casadi
from verify.bounds.graph_problems import upper_triangle as _upper
from verify.bounds.objective import BoxBounds, ScalarObjective
from verify.bounds.problem import Problem, maximize_expression, solve
from verify.bounds.result import Bound
from verify.bounds.spectral import sum_up
from verify.bounds.value import Value
from verify.errors import ComputationError
from verify.linalg import largest_singular

__all__ = [
    "SecondDerivativeNorm",
    "component_range",
    "coriolis_lipschitz",
    "discretisation_error",
    "norm_sup",
    "repetitive_signal",
    "repetitive_signal_bounds",
]


def _sqrt_bound(square: Bound, name: str, what: str) -> Bound:
    lo, hi = ia.sqrt((np.asarray(max(square.lower, 0.0)), np.asarray(square.upper)))
    est = float(np.sqrt(max(square.estimate, 0.0)))
    return Bound(
        name,
        Value(float(lo), float(hi), min(max(est, float(lo)), float(hi))),
        dict(square.witness),
        f"square root of a certified sup of {what} ({square.method})",
        square.seconds,
        square.stopped_by,
        square.boxes,
        square.reason,
    )


def _status(gap: float, tol: float, parts: Sequence[Bound]) -> str:
    """``stopped_by`` of a bound assembled from branch-and-bound parts by a formula."""
    if any(p.stopped_by == "budget" for p in parts):
        return "budget"
    return "tolerance" if gap <= tol else "formula"


def _norm_lower(matrices: ia.Interval, x: np.ndarray) -> float:
    """Certified lower bound of ``||A||_2 >= ||A x|| / ||x||`` over interval matrices ``A``.

    ``matrices`` has shape (n, m) per end, ``x`` shape (m,), nonzero.
    """
    lo, hi = (np.asarray(matrices[0], dtype=float), np.asarray(matrices[1], dtype=float))
    square = (np.asarray(0.0), np.asarray(0.0))
    for i in range(lo.shape[0]):
        row = (np.asarray(0.0), np.asarray(0.0))
        for j in range(lo.shape[1]):
            row = ia.add(row, ia.mul((lo[i, j], hi[i, j]), (x[j], x[j])))
        square = ia.add(square, ia.sqr(row))
    length = (np.asarray(0.0), np.asarray(0.0))
    for xj in x:
        length = ia.add(length, ia.sqr((np.asarray(xj), np.asarray(xj))))
    ratio = ia.sanitize(ia.div(square, length))
    return float(max(ia.sqrt(ratio)[0], 0.0)) if ratio[0] > 0 else 0.0


def norm_sup(
    exprs: Sequence[sp.Expr],
    box: dict,
    name: str,
    tol: float = 1e-3,
    what: str = "|.|^2",
    budget: int = DEFAULT_BUDGET,
) -> Bound:
    """Certified sup over a box of the Euclidean norm of a vector of expressions.

    ``budget`` is the number of boxes of the branch and bound.
    """
    squared = sp.expand(sum(sp.expand(e) ** 2 for e in exprs))
    if squared == 0:
        return Bound(name, Value(0.0, 0.0, 0.0), {}, "identically zero")
    # the square root halves the relative gap, so the square needs only 2 tol
    square = maximize_expression(squared, box, name=name, tol=2 * tol, budget=budget)
    return _sqrt_bound(square, name, what)


def component_range(
    expr: sp.Expr, box: dict, tol: float = 1e-3, budget: int = DEFAULT_BUDGET
) -> tuple[float, float]:
    """Certified outer bounds (min lower end, max upper end) of one expression over a box."""
    if not expr.free_symbols:
        value = float(expr)
        return value, value
    top = maximize_expression(expr, box, tol=tol, budget=budget)
    bottom = maximize_expression(-expr, box, tol=tol, budget=budget)
    return -bottom.upper, top.upper


def repetitive_signal(model, trajectory) -> sp.ImmutableMatrix:
    """w_r(t) = M(x_d) xddot_d + C(x_d, xdot_d) xdot_d + g(x_d), in t and the parameters."""
    at = dict(zip(model.q, trajectory.q, strict=True)) | dict(
        zip(model.qd, trajectory.qd, strict=True)
    )
    w = model.M.xreplace(at) * trajectory.qdd + model.C.xreplace(at) * trajectory.qd
    return sp.ImmutableMatrix(w + model.G.xreplace(at))


def _box(trajectory, envelope: Envelope) -> dict:
    box = {trajectory.t: (0.0, float(trajectory.T))}
    for name, (lo, hi) in envelope.parameters.items():
        if lo != hi:
            box[sp.Symbol(name, real=True)] = (float(ia.const(lo)[0]), float(ia.const(hi)[1]))
    return box


def _nominal(expr: sp.Expr, envelope: Envelope) -> sp.Expr:
    fixed = {sp.Symbol(k, real=True): lo for k, (lo, hi) in envelope.parameters.items() if lo == hi}
    return expr.xreplace(fixed)


# -- w_r: the repetitive signal's componentwise bounds ----------------------------


def repetitive_signal_bounds(
    model,
    trajectory,
    envelope: Envelope,
    tol: float = 1e-3,
    budget: int = DEFAULT_BUDGET,
    *,
    graph: bool = False,
    executor: Executor | None = None,
) -> dict[str, Bound]:
    """Certified bounds of each component of w_r(t) over [0, T] and the parameter box.

    Returns ``w_r_max_i`` (sup of component i) and ``w_r_min_i`` (inf of it),
    for i = 1 .. n; ``budget`` boxes each, on the closed forms or, with
    ``graph``, on the graph (:meth:`_Composed.signal_bounds`; ``executor``
    runs its branch and bound).
    """
    if graph:
        return _Composed(GraphSetup(model, envelope), trajectory).signal_bounds(
            tol, budget, executor
        )
    box = _box(trajectory, envelope)
    result = {}
    for i, entry in enumerate(repetitive_signal(model, trajectory)):
        expr = _nominal(entry, envelope)
        if not expr.free_symbols:
            value = float(expr)
            for key in ("max", "min"):
                result[f"w_r_{key}_{i + 1}"] = Bound(
                    f"w_r_{key}_{i + 1}", Value(value, value, value)
                )
            continue
        top = maximize_expression(expr, box, name=f"w_r_max_{i + 1}", tol=tol, budget=budget)
        bottom = maximize_expression(-expr, box, name=f"w_r_min_{i + 1}", tol=tol, budget=budget)
        result[f"w_r_max_{i + 1}"] = top
        result[f"w_r_min_{i + 1}"] = Bound(
            f"w_r_min_{i + 1}",
            # not -bottom.value, whose + 0.0 would turn a -0.0 end into 0.0 in the JSON
            Value(-bottom.upper, -bottom.lower, -bottom.estimate),
            dict(bottom.witness),
            bottom.method,
            bottom.seconds,
            bottom.stopped_by,
            bottom.boxes,
            bottom.reason,
        )
    return result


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

    def signal_bounds(self, tol: float, budget: int, executor: Executor | None) -> dict[str, Bound]:
        """``w_r_max_i``, ``w_r_min_i`` of each component (:func:`repetitive_signal_bounds`)."""
        result = {}
        for i in range(self.setup.n):
            tape, variables, lo, hi = self.tape(self.w[i])
            objective = ScalarObjective.from_tape(tape)
            top = _sup(f"w_r_max_{i + 1}", objective, variables, lo, hi, tol, budget, executor)
            tape, variables, lo, hi = self.tape(-self.w[i])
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

    # dw_d's view of the signal (:func:`discretisation_error`), as in :class:`_ClosedSignal`

    where = " on graph tapes"
    sampled_at = ""

    def rate(self, tol: float, budget: int, executor: Executor | None) -> Bound:
        """Certified sup |wdot_r| from the tape of |dw_r/dt|^2 (``budget`` boxes)."""
        rate = ca.jacobian(self.w, self.t)
        tape, variables, lo, hi = self.tape(ca.dot(rate, rate))
        return _sup(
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

    @functools.cached_property
    def _w_tape(self) -> tuple[Tape, tuple[sp.Symbol, ...]]:
        tape, variables, _, _ = self.tape(self.w)
        return tape, variables

    def floats(self, times: np.ndarray) -> np.ndarray:
        """Float w_r at the times (free parameters at their centres), shape (N, n)."""
        tape, variables = self._w_tape
        return tape.floats(np.stack([self.point(variables, t) for t in times]))

    def enclose(self, t: float) -> ia.Interval:
        """The interval enclosure of w_r at time ``t``: two arrays of shape (n,)."""
        tape, variables = self._w_tape
        at = self.point(variables, t)[None, :]
        value = tape.enclose(at, at).value
        return value[0][0], value[1][0]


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


# -- dw_d: the discretisation error of the learned signal -------------------------


def _point_enclosure(exprs: Sequence[sp.Expr], variables, point: np.ndarray) -> ia.Interval:
    """Interval enclosures of ``exprs`` at one point: two arrays of shape (len(exprs),)."""
    tape = Tape(list(exprs), list(variables))
    at = np.asarray(point, dtype=float)[None, :]
    value = tape.enclose(at, at).value
    return value[0][0], value[1][0]


class _ClosedSignal:
    """w_r on the closed forms, as :func:`discretisation_error` reads it."""

    # what dw_d's method says of the rate's tapes and of the samples' parameters
    where = ""
    sampled_at = " (nominal parameters)"

    def __init__(self, model, trajectory, envelope: Envelope) -> None:
        self.model, self.trajectory, self.envelope = model, trajectory, envelope
        self.T = float(trajectory.T)
        self.w = repetitive_signal(model, trajectory)

    def rate(self, tol: float, budget: int, executor: Executor | None) -> Bound:
        """Certified sup |wdot_r| (``budget`` boxes; the closed forms' run serially)."""
        return norm_sup(
            [_nominal(e, self.envelope).diff(self.trajectory.t) for e in self.w],
            _box(self.trajectory, self.envelope),
            "wdot_r",
            tol,
            budget=budget,
        )

    @functools.cached_property
    def _at_nominal(self) -> sp.ImmutableMatrix:
        return self.w.xreplace(self.model.nominal_values())

    @functools.cached_property
    def _funcs(self) -> list:
        return [sp.lambdify(self.trajectory.t, e, modules="numpy") for e in self._at_nominal]

    def floats(self, times: np.ndarray) -> np.ndarray:
        """Float w_r at the times, nominal parameters, shape (N, n)."""
        return np.stack([np.broadcast_to(f(times), times.shape) for f in self._funcs], axis=-1)

    def enclose(self, t: float) -> ia.Interval:
        """The interval enclosure of w_r at time ``t``, nominal parameters."""
        return _point_enclosure(list(self._at_nominal), [self.trajectory.t], np.array([t]))


def discretisation_error(
    model,
    trajectory,
    envelope: Envelope,
    dt: float,
    tol: float = 1e-3,
    samples: int = 20,
    budget: int = DEFAULT_BUDGET,
    *,
    graph: bool = False,
    executor: Executor | None = None,
) -> Bound:
    """Bound of (6.10): max_t |w_r(t) - w_r(t_jk)| for a sample-and-hold of period dt.

    The certified upper end is dt sup |wdot_r| (``budget`` boxes); the
    estimate is the largest error found at ``samples`` points inside every
    period of the hold, and the lower end that error at the worst sample
    evaluated in interval arithmetic.  On the closed forms the samples take
    the nominal parameters; with ``graph`` on the graph, whose free
    parameters are at the centres of their box (``executor`` runs its branch
    and bound).
    """
    start = time.perf_counter()
    if graph:
        signal = _Composed(GraphSetup(model, envelope), trajectory)
    else:
        signal = _ClosedSignal(model, trajectory, envelope)
    rate = signal.rate(tol, budget, executor)
    step = (np.float64(dt), np.float64(dt))
    upper = float(ia.mul((np.float64(rate.upper),) * 2, step)[1])
    times, held = _hold_samples(signal.T, dt, samples)
    errors = np.linalg.norm(signal.floats(times) - signal.floats(held), axis=-1)
    k = int(np.argmax(errors))
    difference = ia.sub(signal.enclose(times[k]), signal.enclose(held[k]))
    method = (
        f"upper: dt * certified sup |wdot_r| ({rate.upper:.6g}){signal.where}; lower: the "
        f"largest of {len(times)} sampled errors{signal.sampled_at}, in interval arithmetic"
    )
    estimate = min(float(errors[k]), upper)
    return _dw_d_bound(difference, upper, estimate, float(times[k]), method, start, tol, rate)


def _hold_samples(T: float, dt: float, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Times inside every period of a hold of period dt over [0, T], and the held times."""
    holds = np.arange(0.0, T, dt)
    offsets = np.linspace(0.0, dt, samples, endpoint=False)[1:]
    times = (holds[:, None] + offsets[None, :]).ravel()
    return times, np.repeat(holds, len(offsets))


def _dw_d_bound(
    difference: ia.Interval,
    upper: float,
    estimate: float,
    t: float,
    method: str,
    started: float,
    tol: float,
    rate: Bound,
) -> Bound:
    """dw_d from ``w_r(t) - w_r(t_jk)`` enclosed at the worst sample, and dt sup |wdot_r|."""
    lower = min(_norm_lower((difference[0][:, None], difference[1][:, None]), np.ones(1)), upper)
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "dw_d",
        Value(lower, upper, min(max(estimate, lower), upper)),
        {"t": t},
        method,
        time.perf_counter() - started,
        _status(gap, tol, [rate]),
        rate.boxes,
        rate.reason,
    )


# -- l_c: the Lipschitz constant of C(., v) per unit v ----------------------------


def coriolis_lipschitz(
    model,
    envelope: Envelope,
    tol: float = 1e-3,
    samples: int = 4000,
    seed: int = 0,
    budget: int = DEFAULT_BUDGET,
    *,
    graph: bool = False,
    executor: Executor | None = None,
) -> Bound:
    """l_c = sup_{q,|u|=|v|=1} |sum_j u_j dC(q, v)/dq_j|: certified upper end.

    On the closed forms by Cauchy-Schwarz (:class:`_ClosedLipschitz`), with
    ``graph`` on the Hessian jets of M's tape (:class:`_GraphLipschitz`;
    ``executor`` runs its branch and bound).  The estimate is the largest
    value at ``samples`` seeded random (q, u, v), and the lower end that
    value in interval arithmetic.
    """
    start = time.perf_counter()
    lipschitz = (_GraphLipschitz if graph else _ClosedLipschitz)(model, envelope)
    if lipschitz.zero:
        return Bound("l_c", Value(0.0, 0.0, 0.0), {}, lipschitz.zero)
    upper, parts = lipschitz.upper(tol, budget, executor)
    lower, estimate, witness = lipschitz.sample(samples, seed, upper)
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "l_c",
        Value(lower, upper, min(max(estimate, lower), upper)),
        witness,
        lipschitz.method(samples),
        time.perf_counter() - start,
        _status(gap, tol, parts),
        sum(p.boxes for p in parts),
        "; ".join(p.reason for p in parts if p.reason),
    )


class _ClosedLipschitz:
    """l_c on the closed forms: Cauchy-Schwarz (module docstring).

    Each ``sup_q |dC_k/dq_j|_F^2`` gets ``budget`` boxes; the samples take
    the nominal parameters.
    """

    zero = ""

    def __init__(self, model, envelope: Envelope) -> None:
        self.model, self.envelope, self.C = model, envelope, _nominal(model.C, envelope)

    def upper(
        self, tol: float, budget: int, executor: Executor | None
    ) -> tuple[float, list[Bound]]:
        """The certified upper end and the branch-and-bound parts it is summed from."""
        model, envelope, C = self.model, self.envelope, self.C
        box = {sp.Symbol(k, real=True): v for k, v in envelope.joints.items()}
        box |= {
            sp.Symbol(k, real=True): (float(ia.const(lo)[0]), float(ia.const(hi)[1]))
            for k, (lo, hi) in envelope.parameters.items()
            if lo != hi
        }
        total = (np.asarray(0.0), np.asarray(0.0))
        parts = []
        for vk in model.qd:
            Ck = C.diff(vk)
            for qj in model.q:
                entries = [e for e in Ck.diff(qj) if e != 0]
                if not entries:
                    continue
                part = maximize_expression(
                    sp.expand(sum(e**2 for e in entries)), box, tol=tol, budget=budget
                )
                parts.append(part)
                total = ia.add(total, (np.asarray(part.lower), np.asarray(part.upper)))
        upper = float(ia.sqrt(ia.sanitize(total))[1])
        return upper, parts

    def sample(self, samples: int, seed: int, upper: float) -> tuple[float, float, dict]:
        """Certified lower end, estimate and witness at seeded (q, u, v)."""
        model, envelope, C = self.model, self.envelope, self.C
        rng = np.random.default_rng(seed)
        values = model.nominal_values()
        derivatives = [C.diff(qj).xreplace(values) for qj in model.q]
        dC = [sp.lambdify([*model.q, *model.qd], d, modules="numpy") for d in derivatives]
        lows = np.array([envelope.joints[str(s)][0] for s in model.q])
        highs = np.array([envelope.joints[str(s)][1] for s in model.q])
        best, witness, best_point = 0.0, {}, None
        for _ in range(samples):
            q = rng.uniform(lows, highs)
            u = rng.normal(size=model.n)
            v = rng.normal(size=model.n)
            u, v = u / np.sqrt((u * u).sum()), v / np.sqrt((v * v).sum())  # not BLAS ddot
            a = sum(uj * np.asarray(f(*q, *v), dtype=float) for uj, f in zip(u, dC, strict=True))
            value = float(largest_singular(a)[0])
            if value > best:
                best, best_point = value, (q, u, v, a)
                witness = {str(s): float(x) for s, x in zip(model.q, q, strict=True)}
                witness |= {f"u[{i + 1}]": float(x) for i, x in enumerate(u)}
                witness |= {f"v[{i + 1}]": float(x) for i, x in enumerate(v)}
        lower = 0.0
        if best_point is not None:
            q, u, v, a = best_point
            n = model.n
            matrix = (np.zeros((n, n)), np.zeros((n, n)))
            for uj, d in zip(u, derivatives, strict=True):
                lo, hi = _point_enclosure(list(d), [*model.q, *model.qd], np.concatenate([q, v]))
                term = ia.mul((lo.reshape(n, n), hi.reshape(n, n)), (uj, uj))
                matrix = ia.add(matrix, term)
            x = largest_singular(a)[1]
            lower = min(_norm_lower(matrix, x), upper)
        return lower, best, witness

    @staticmethod
    def method(samples: int) -> str:
        return (
            "upper: Cauchy-Schwarz over the unit vectors with certified sup |dC_k/dq_j|_F; "
            f"lower: largest of {samples} seeded samples (nominal parameters), in interval "
            "arithmetic"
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


class _GraphLipschitz:
    """l_c on the graph: the Hessian jets of M's tape.

    With ``H_{ab,kj} = d^2 M_ab / dq_k dq_j`` and the Christoffel symbols,
    ``(sum_j u_j dC(q, v)/dq_j)_ka = sum_ij u_j v_i T_ikaj``, ``T_ikaj = (H_{ka,ij}
    + H_{ki,aj} - H_{ia,kj}) / 2``; Cauchy-Schwarz (``|u (x) v| = 1``) and ``(x + y
    - z)^2 <= 3 (x^2 + y^2 + z^2)`` give ``l_c <= sqrt(sum T^2) <= (3/2) sqrt(sup_q
    sum H^2)``, one branch and bound (``budget`` boxes) on the Hessian jets of
    M's tape; the tape of ``sum_jk |dC_k/dq_j|_F^2`` itself has 158,000
    operations for the six-joint PUMA, against M's 1,174.  The lower end is
    the norm at the best of ``samples`` seeded ``(q, u, v)``, in interval
    arithmetic (:func:`_coriolis_sample`).  Valid for the Christoffel C of a
    graph (chain) model.
    """

    def __init__(self, model, envelope: Envelope) -> None:
        if model.dynamics is None:
            raise ComputationError(
                f"{model.name}: the l_c bound of the graph needs the Christoffel C of a chain model"
            )
        self.setup = GraphSetup(model, envelope)
        # free parameters are tape variables too: their second derivatives only raise the sum
        self.taped = self.setup.tape(_upper(self.setup.M))
        self.zero = "M is constant: dC/dq is identically zero" if self.taped[0].dim == 0 else ""

    def upper(
        self, tol: float, budget: int, executor: Executor | None
    ) -> tuple[float, list[Bound]]:
        """The certified upper end and its one branch and bound."""
        tape, variables, lo, hi = self.taped
        problem = Problem(
            name="l_c",
            method="sqrt of sup sum (d^2 M / dq^2)^2 on the Hessian jets of M's graph tape",
            objective=SecondDerivativeNorm(tape, self.setup.n),
            variables=variables,
            lo=lo,
            hi=hi,
            transform="sqrt",
            search=False,
        )
        square = solve(problem, tol=2 * tol, budget=budget, executor=executor)
        upper = float(ia.mul((np.float64(square.upper),) * 2, (np.float64(1.5),) * 2)[1])
        return upper, [square]

    def sample(self, samples: int, seed: int, upper: float) -> tuple[float, float, dict]:
        """Certified lower end, estimate and witness at seeded (q, u, v)."""
        return _coriolis_sample(self.setup, samples, seed, upper)

    @staticmethod
    def method(samples: int) -> str:
        return (
            "upper: Cauchy-Schwarz, 3/2 sqrt of a certified sup of sum (d^2 M_ab/dq_k dq_j)^2 on "
            f"graph tapes; lower: largest of {samples} seeded samples, in interval arithmetic"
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
