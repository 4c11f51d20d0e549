"""Certified constants that depend on a case's desired trajectory.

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
  constant of C(., v) per unit v.  Writing C(q, v) = sum_k v_k C_k(q),
  |sum_jk u_j v_k dC_k/dq_j| <= sum_jk |u_j| |v_k| |dC_k/dq_j|_F <=
  sqrt(sum_jk sup_q |dC_k/dq_j|_F^2) by Cauchy-Schwarz (sum_jk u_j^2 v_k^2 =
  1): a certified but not tight upper bound; the estimate is the largest
  value at seeded random (q, u, v), so the reported gap says how loose it is.

Lower ends at sampled points (l_c, dw_d) are certified by evaluating the
expressions at the best sample in interval arithmetic (:func:`_norm_lower`):
a float evaluation is an estimate, never a bound.  A constant whose gap
stays above ``tol`` because its upper end is a one-shot formula says so
(``stopped_by = "formula"``); one whose branch and bound ran out of boxes
says ``"budget"``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import sympy as sp

from verify.bounds import Bound, Envelope, maximize_expression
from verify.bounds import interval as ia
from verify.bounds.branch import DEFAULT_BUDGET
from verify.bounds.compile import Tape
from verify.bounds.value import Value
from verify.linalg import largest_singular

__all__ = [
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


def repetitive_signal_bounds(
    model, trajectory, envelope: Envelope, tol: float = 1e-3, budget: int = DEFAULT_BUDGET
) -> dict[str, Bound]:
    """Certified bounds of each component of w_r(t) over [0, T] and the parameter box.

    Returns ``w_r_max_i`` (sup of component i) and ``w_r_min_i`` (inf of it),
    for i = 1 .. n; ``budget`` boxes each.
    """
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


def _point_enclosure(exprs: Sequence[sp.Expr], variables, point: np.ndarray) -> ia.Interval:
    """Interval enclosures of ``exprs`` at one point: two arrays of shape (len(exprs),)."""
    tape = Tape(list(exprs), list(variables))
    at = np.asarray(point, dtype=float)[None, :]
    value = tape.enclose(at, at).value
    return value[0][0], value[1][0]


def discretisation_error(
    model,
    trajectory,
    envelope: Envelope,
    dt: float,
    tol: float = 1e-3,
    samples: int = 20,
    budget: int = DEFAULT_BUDGET,
) -> Bound:
    """Bound of (6.10): max_t |w_r(t) - w_r(t_jk)| for a sample-and-hold of period dt.

    The certified upper end is dt sup |wdot_r| (``budget`` boxes); the
    estimate is the largest error found at ``samples`` points inside every
    period of the hold, at the nominal parameters, and the lower end is that
    error at the best point evaluated in interval arithmetic.
    """
    start = time.perf_counter()
    w = repetitive_signal(model, trajectory)
    rate = norm_sup(
        [_nominal(e, envelope).diff(trajectory.t) for e in w],
        _box(trajectory, envelope),
        "wdot_r",
        tol,
        budget=budget,
    )
    upper = float(
        ia.mul((np.asarray(rate.upper), np.asarray(rate.upper)), (np.asarray(dt), np.asarray(dt)))[
            1
        ]
    )
    nominal = w.xreplace(model.nominal_values())
    funcs = [sp.lambdify(trajectory.t, e, modules="numpy") for e in nominal]
    holds = np.arange(0.0, float(trajectory.T), dt)
    offsets = np.linspace(0.0, dt, samples, endpoint=False)[1:]
    times = (holds[:, None] + offsets[None, :]).ravel()
    held = np.repeat(holds, len(offsets))

    def evaluate(ts):
        return np.stack([np.broadcast_to(f(ts), ts.shape) for f in funcs], axis=-1)

    errors = np.linalg.norm(evaluate(times) - evaluate(held), axis=-1)
    k = int(np.argmax(errors))
    estimate = min(float(errors[k]), upper)
    now = _point_enclosure(list(nominal), [trajectory.t], np.array([times[k]]))
    then = _point_enclosure(list(nominal), [trajectory.t], np.array([held[k]]))
    difference = ia.sub(now, then)
    column = (difference[0][:, None], difference[1][:, None])
    lower = min(_norm_lower(column, np.ones(1)), upper)
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "dw_d",
        Value(lower, upper, min(max(estimate, lower), upper)),
        {"t": float(times[k])},
        f"upper: dt * certified sup |wdot_r| ({rate.upper:.6g}); lower: the largest of "
        f"{len(times)} sampled errors (nominal parameters), in interval arithmetic",
        time.perf_counter() - start,
        _status(gap, tol, [rate]),
        rate.boxes,
        rate.reason,
    )


def coriolis_lipschitz(
    model,
    envelope: Envelope,
    tol: float = 1e-3,
    samples: int = 4000,
    seed: int = 0,
    budget: int = DEFAULT_BUDGET,
) -> Bound:
    """l_c = sup_{q,|u|=|v|=1} |sum_j u_j dC(q, v)/dq_j|: certified upper end (Cauchy-Schwarz).

    Each ``sup_q |dC_k/dq_j|_F^2`` gets ``budget`` boxes.  The estimate is the
    largest value at ``samples`` seeded random (q, u, v) at the nominal
    parameters, and the lower end that value in interval arithmetic.
    """
    start = time.perf_counter()
    fixed = {sp.Symbol(k, real=True): lo for k, (lo, hi) in envelope.parameters.items() if lo == hi}
    C = model.C.xreplace(fixed)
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
    gap = (upper - lower) / max(abs(upper), 1e-300)
    return Bound(
        "l_c",
        Value(lower, upper, min(max(best, lower), upper)),
        witness,
        "upper: Cauchy-Schwarz over the unit vectors with certified sup |dC_k/dq_j|_F; "
        f"lower: largest of {samples} seeded samples (nominal parameters), in interval "
        "arithmetic",
        time.perf_counter() - start,
        _status(gap, tol, parts),
        sum(p.boxes for p in parts),
        "; ".join(p.reason for p in parts if p.reason),
    )
