"""Certified bounds of the dynamics constants of a robot model.

Every constant is a supremum (or, for ``beta1``, an infimum) over the
envelope: the joint-position box, the parameter box (single-point
intervals are substituted exactly, wider ones become box variables) and,
where a unit vector is involved, the unit sphere.  :func:`constant_problem`
reduces each to one :class:`~verify.bounds.problem.Problem`:

``beta1 = inf_q lambda_min(M)``, ``beta2 = sup_q lambda_max(M)``
    ``lambda_min``/``lambda_max`` of ``M_s = (M + M^T) / 2`` (``M`` itself
    when it is structurally symmetric; for a nonsymmetric M these are the
    constants of the quadratic form ``u^T M u``).
``l_m = sup_{q, |u|=1} || sum_j u_j dM/dq_j ||``
    a unit-combination norm of the ``dM/dq_j``.
``k_c = sup_{q, |v|=1} || C(q, v) ||``
    ``C`` is checked to be linear and homogeneous in the velocities,
    ``C = sum_j qd_j C_j`` exactly; then a unit-combination norm of the ``C_j``.
``g_m = sup_q || dG/dq ||``
    ``sqrt(sup lambda_max(J^T J))`` with ``J = dG/dq``.
``g_m_paper = n sup_{q, i, j} |dG_i/dq_j|``
    the entrywise form quoted in the papers (it bounds ``g_m``, since
    ``||J||_2 <= ||J||_F <= n max |J_ij|``).
``l_g = sup_q || G ||``
    ``sqrt(sup sum_i G_i^2)``.

Constants whose defining matrix is structurally zero (``G = 0`` gives
``l_g = g_m = 0``) are reported exactly, without search.

Each constant is *guarded* by the matrix it comes from (M, C or G): that
matrix must be proved finite on the whole envelope, or the constant has no
finite upper end and its ``reason`` says where it may be undefined.  The
objective alone would not do: the derivative of ``1/(sin^2 + cos^2 - 1)``
cancels to 0 and ``sqrt(q)**2`` simplifies to ``q``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from verify.bounds import cached, registry
from verify.bounds import interval as ia
from verify.bounds.branch import GRAPH_BUDGET
from verify.bounds.envelope import Envelope
from verify.bounds.executor import Executor
from verify.bounds.problem import (
    DEFAULT_BUDGET,
    Problem,
    ProgressCallback,
    Transform,
    eigenvalue_problem,
    expression_problem,
    is_symmetric,
    is_zero_matrix,
    shown_zero,
    solve,
    unit_combination_problem,
)
from verify.bounds.result import Bound
from verify.errors import ArgumentError, ComputationError

if TYPE_CHECKING:
    from verify.model.symbolic import RobotModel

__all__ = [
    "CONSTANT_NAMES",
    "beta1",
    "beta2",
    "compute_constants",
    "constant_problem",
    "default_budget",
    "g_m",
    "g_m_paper",
    "k_c",
    "l_g",
    "l_m",
]


def _fraction(value: sp.Rational) -> Fraction:
    return Fraction(int(value.p), int(value.q))


def _diff(a: sp.MatrixBase, symbol: sp.Symbol) -> sp.Matrix:
    # Entry by entry: sympy's matrix-derivative machinery is much slower.
    return sp.Matrix(a.rows, a.cols, [e.diff(symbol) for e in a])


class _Prepared:
    """M, C, G with the fixed parameters substituted, and the box of the rest."""

    def __init__(self, model: RobotModel, envelope: Envelope | None) -> None:
        envelope = Envelope.from_model(model) if envelope is None else envelope
        fixed: dict[sp.Symbol, sp.Rational] = {}
        self.box: dict[sp.Symbol, tuple[float, float]] = {}
        for q in model.q:
            self.box[q] = envelope.joints[str(q)]
        for p, symbol in zip(model.parameters, model.parameter_symbols, strict=True):
            lo, hi = envelope.parameters[p.name]
            if lo == hi:
                fixed[symbol] = sp.Rational(lo)
            else:
                # Outward rounding: the float box contains the exact interval.
                self.box[symbol] = (ia.const(_fraction(lo))[0], ia.const(_fraction(hi))[1])
        self.model = model
        self.M = sp.Matrix(model.M).xreplace(fixed)
        self.C = sp.Matrix(model.C).xreplace(fixed)
        self.G = sp.Matrix(model.G).xreplace(fixed)

    def symmetric_inertia(self) -> sp.Matrix:
        return self.M if is_symmetric(self.M) else (self.M + self.M.T) / 2

    def gravity_jacobian(self) -> sp.Matrix:
        return sp.Matrix(
            self.G.rows, len(self.model.q), [g.diff(q) for g in self.G for q in self.model.q]
        )


def _guarded(problem: Problem, source: sp.MatrixBase, label: str, p: _Prepared) -> Problem:
    """The problem of a constant derived from ``source``, which must be finite on the box."""
    guards = tuple(e for e in source if e.free_symbols or not e.is_finite)
    return dataclasses.replace(problem, guards=guards, guard_label=label, guard_box=p.box)


def _beta1(p: _Prepared) -> Problem:
    problem = eigenvalue_problem(p.symmetric_inertia(), p.box, largest=False, name="beta1")
    return _guarded(problem, p.M, "M", p)


def _beta2(p: _Prepared) -> Problem:
    problem = eigenvalue_problem(p.symmetric_inertia(), p.box, largest=True, name="beta2")
    return _guarded(problem, p.M, "M", p)


def _l_m(p: _Prepared) -> Problem:
    parts = [_diff(p.M, q) for q in p.model.q]
    return _guarded(unit_combination_problem(parts, p.box, name="l_m", label="u"), p.M, "M", p)


def _k_c(p: _Prepared) -> Problem:
    qd = p.model.qd
    at_rest = p.C.xreplace(dict.fromkeys(qd, 0))
    parts = [_diff(p.C, v) for v in qd]
    second = [_diff(part, v) for part in parts for v in qd]
    if not is_zero_matrix(at_rest) or not all(is_zero_matrix(s) for s in second):
        raise ComputationError("C is not shown to be linear in the joint velocities")
    problem = unit_combination_problem(parts, p.box, name="k_c", label="v")
    return _guarded(problem, sp.Matrix.hstack(*parts), "C", p)


def _mapped(
    name: str,
    method: str,
    base: Problem,
    transform: Transform,
    *,
    factor: float = 1.0,
    witness: Callable[[np.ndarray], dict[str, float]] | None = None,
) -> Problem:
    """The constant ``name``: the supremum ``base`` bounds, mapped by ``transform``.

    ``base`` is a builder's problem (no guards, cap or relaxation yet): its
    objective and box are kept, its witness replaced.
    """
    return dataclasses.replace(
        base, name=name, method=method, transform=transform, factor=factor, witness=witness
    )


def _g_m(p: _Prepared) -> Problem:
    jacobian = p.gravity_jacobian()
    if is_zero_matrix(jacobian):
        zero = Problem(name="g_m", method="dG/dq is identically zero", objective=None)
        return _guarded(zero, p.G, "G", p)
    base = eigenvalue_problem(jacobian.T * jacobian, p.box, largest=True, name="g_m")
    method = f"sqrt of lambda_max of J^T J, J = dG/dq, by {base.method}"
    problem = _mapped("g_m", method, base, "sqrt")
    return _guarded(problem, p.G, "G", p)


def _g_m_paper(p: _Prepared) -> Problem:
    jacobian = p.gravity_jacobian()
    n = len(p.model.q)
    entries = [(i, j) for i in range(n) for j in range(n) if not shown_zero(jacobian[i, j])]
    if not entries:
        zero = Problem(name="g_m_paper", method="dG/dq is identically zero", objective=None)
        return _guarded(zero, p.G, "G", p)
    base = expression_problem([jacobian[i, j] for i, j in entries], p.box, absolute=True)

    def witness(point: np.ndarray) -> dict[str, float]:
        found = base.point_witness(point)
        k = int(base.objective.argmax_function(point[None, :])[0])
        found["i"], found["j"] = float(entries[k][0] + 1), float(entries[k][1] + 1)
        return found

    method = f"n times the largest |dG_i/dq_j| (witness entry i, j), by {base.method}"
    problem = _mapped("g_m_paper", method, base, "scale", factor=float(n), witness=witness)
    return _guarded(problem, p.G, "G", p)


def _l_g(p: _Prepared) -> Problem:
    if is_zero_matrix(p.G):
        return Problem(name="l_g", method="G is identically zero", objective=None)
    square = sum((e**2 for e in p.G), sp.Integer(0))
    base = expression_problem(square, p.box, name="l_g")
    problem = _mapped("l_g", f"sqrt of sup G^T G, by {base.method}", base, "sqrt")
    # sympy simplifies sqrt(q)**2 to q: the square may be defined where G is not
    return _guarded(problem, p.G, "G", p)


CONSTANT_NAMES = registry.names("model")
"""The model constants :mod:`verify.bounds.registry` declares, in their default order."""


def constant_problem(name: str, model: RobotModel, envelope: Envelope | None = None) -> Problem:
    """The branch-and-bound problem of one named constant (see the module docstring).

    Raises
    ------
    ArgumentError
        For a name the registry does not declare as a model constant (parameter ``name``).
    ComputationError
        If the constant cannot be formulated (C not linear in the velocities,
        an expression the interval arithmetic cannot enclose).
    """
    known = registry.names("model")
    if name not in known:
        raise ArgumentError("name", f"unknown constant {name!r}; known: {', '.join(known)}")
    return registry.formulation(name, "tape")(_Prepared(model, envelope))


def _compute(
    name: str,
    model: RobotModel,
    envelope: Envelope | None,
    tol: float,
    budget: int,
    progress: ProgressCallback | None,
    executor: Executor | None = None,
) -> Bound:
    start = time.perf_counter()
    problem = constant_problem(name, model, envelope)
    return solve(
        problem, tol=tol, budget=budget, progress=progress, started=start, executor=executor
    )


def model_parts(
    model: RobotModel, envelope: Envelope, tol: float, budget: int
) -> dict[str, object] | None:
    """What every constant of ``model`` over ``envelope`` depends on, for its cache key.

    None when the model cannot be keyed (see :mod:`verify.bounds.cached`).
    """
    fingerprint = cached.model_fingerprint(model)
    if fingerprint is None:
        return None
    return {
        "model": fingerprint,
        "envelope": cached.envelope_text(envelope),
        "tol": float(tol).hex(),
        "budget": int(budget),
    }


def _kept(
    name: str,
    model: RobotModel,
    envelope: Envelope,
    tol: float,
    budget: int,
    progress: ProgressCallback | None,
    executor: Executor | None,
) -> Bound:
    parts = model_parts(model, envelope, tol, budget)
    step = None if parts is None else {**parts, "step": name}
    bounds, _ = cached.cached_steps(
        step,
        lambda: ({name: _compute(name, model, envelope, tol, budget, progress, executor)}, []),
    )
    return bounds[name]


def _one(name: str, summary: str, raises: str = "") -> Callable[..., Bound]:
    """The public function of one constant: :func:`compute_constants` of that name alone."""

    def constant(
        model: RobotModel,
        envelope: Envelope | None = None,
        *,
        tol: float = 1e-3,
        budget: int | None = None,
        progress: ProgressCallback | None = None,
    ) -> Bound:
        return compute_constants(
            model, envelope, names=[name], tol=tol, budget=budget, progress=progress
        )[name]

    constant.__name__ = constant.__qualname__ = name
    constant.__doc__ = (
        f"{summary}\n\n    Parameters are those of :func:`compute_constants` (the same engine,"
        " cache and default budget); returns a :class:`Bound`.\n" + raises
    )
    return constant


beta1 = _one("beta1", "``inf lambda_min(M)`` over the envelope (the theorems use ``lower``).")
beta2 = _one("beta2", "``sup lambda_max(M)`` over the envelope.")
l_m = _one("l_m", "Lipschitz constant of M: ``sup_{q, |u|=1} || sum_j u_j dM/dq_j ||``.")
k_c = _one(
    "k_c",
    "``sup_{q, |v|=1} || C(q, v) ||`` for C linear in the velocities.",
    """
    Raises
    ------
    ComputationError
        If C is not shown to be linear and homogeneous in the velocities.
    """,
)
g_m = _one("g_m", "``sup_q || dG/dq ||_2`` over the envelope.")
g_m_paper = _one(
    "g_m_paper", "``n sup_{q, i, j} |dG_i/dq_j|``, the entrywise bound quoted in the papers."
)
l_g = _one("l_g", "``sup_q || G(q) ||`` over the envelope.")


def default_budget(model: RobotModel) -> int:
    """Boxes per constant when the caller gives no budget: per engine.

    :data:`verify.bounds.branch.GRAPH_BUDGET` for a model with a CasADi dynamics
    graph (a URDF arm, whose six- to twelve-dimensional problems bound tens to
    thousands of boxes a second), :data:`verify.bounds.branch.DEFAULT_BUDGET` for a
    closed-form model (whose bundled cases reach ``tol`` well within it).
    """
    return GRAPH_BUDGET if model.dynamics is not None else DEFAULT_BUDGET


def compute_constants(
    model: RobotModel,
    envelope: Envelope | None = None,
    names: Sequence[str] | None = None,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: ProgressCallback | None = None,
    executor: Executor | None = None,
) -> dict[str, Bound]:
    """Certified bounds of the dynamics constants of a model over an envelope.

    Parameters
    ----------
    model : verify.model.RobotModel
    envelope : Envelope, optional
        Defaults to ``Envelope.from_model(model)``.
    names : sequence of str, optional
        Which of the declared model constants (:data:`CONSTANT_NAMES`) to
        compute (default all), in order.
    tol : float
        Relative gap ``(upper - lower) / |upper|`` to reach.
    budget : int, optional
        Boxes per constant after which its branch and bound stops (see
        :func:`verify.bounds.problem.solve`); default :func:`default_budget`
        of the model.  A bound stopped by it says ``stopped_by == "budget"``.
    progress : callable, optional
        ``progress(name, fraction, gap)``, see
        :data:`verify.bounds.problem.ProgressCallback`.
    executor : Executor, optional
        Runs the batches of boxes of the branch and bound
        (:mod:`verify.bounds.executor`; serial by default).  The bounds do not
        depend on it.

    Returns
    -------
    dict of str to Bound
        Each read from the constants cache when an entry of the same inputs
        exists (``source == "cache"``), else computed and kept there
        (:mod:`verify.bounds.cached`).  For a model with a CasADi dynamics graph
        (URDF) computed on the graph's tapes (:mod:`verify.bounds.graph_problems`).

    Raises
    ------
    ArgumentError
        For an unknown constant name or a nonpositive tolerance or budget
        (naming the parameter: ``names``, ``tol``, ``budget``).
    ComputationError
        If a constant cannot be bounded (e.g. C not linear in the velocities).
    """
    known = registry.names("model")
    names = known if names is None else tuple(names)
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ArgumentError("names", f"unknown constants {unknown}; known: {', '.join(known)}")
    if not tol > 0:
        raise ArgumentError("tol", f"must be positive, got {tol!r}")
    budget = default_budget(model) if budget is None else budget
    if not budget > 0:
        raise ArgumentError("budget", f"must be positive, got {budget!r}")
    budget = int(budget)
    envelope = Envelope.from_model(model) if envelope is None else envelope
    if model.dynamics is None:
        return {
            name: _kept(name, model, envelope, tol, budget, progress, executor) for name in names
        }
    parts = model_parts(model, envelope, tol, budget)
    solver = _GraphSolver(model, envelope, tol, budget, progress, executor)
    steps = [{**parts, "step": name, "engine": "graph"} for name in names]

    def compute(missing: list[int]) -> list[cached.Payload]:
        todo = [names[i] for i in missing]
        return [({n: b}, []) for n, b in zip(todo, solver.many(todo), strict=True)]

    payloads = cached.cached_many(steps, compute)
    return {name: payload[0][name] for name, payload in zip(names, payloads, strict=True)}


def graph_constants(
    model: RobotModel,
    envelope: Envelope | None,
    names: Sequence[str],
    tol: float,
    budget: int,
    progress: ProgressCallback | None = None,
    executor: Executor | None = None,
) -> dict[str, Bound]:
    """The constants of any model by branch and bound on its CasADi graph tapes.

    What :func:`compute_constants` does for URDF models; for a closed-form model
    its sympy M, C, G are converted to a graph first
    (:func:`verify.bounds.graph_problems.dynamics_graph`), which the tests use
    to hold the two engines against each other.
    """
    solver = _GraphSolver(model, envelope, tol, budget, progress, executor)
    return dict(zip(names, solver.many(list(names)), strict=True))


class _GraphSolver:
    """Solves constants on one graph setup, built at the first constant not in the cache.

    On an executor of several workers the constants are independent tasks, each
    a serial branch and bound on one worker, handed out most variables first (a
    worker takes the next when it is free), instead of sharing each step's
    batches: a step's batches wait for the slowest and for the main process's
    frontier work between steps, a whole constant does not.  Which worker runs
    a constant changes nothing in its bound (batches are independent of their
    size, :mod:`verify.bounds.branch`); the progress of a constant computed as
    a task is reported when it finishes.
    """

    def __init__(self, model, envelope, tol, budget, progress, executor) -> None:
        self.model, self.envelope, self.progress = model, envelope, progress
        self.tol, self.budget, self.executor = tol, budget, executor
        self.setup = None

    def _problem(self, name: str) -> Problem:
        from verify.bounds import graph_problems

        if self.setup is None:
            self.setup = graph_problems.GraphSetup(self.model, self.envelope)
        return graph_problems.constant_problem(name, self.setup)

    def many(self, names: list[str]) -> list[Bound]:
        """The bounds of ``names``, in order."""
        workers = getattr(self.executor, "workers", 1) if self.executor is not None else 1
        if len(names) < 2 or workers < 2:
            found = []
            for name in names:
                start = time.perf_counter()  # the first constant's seconds include the setup
                found.append(
                    solve(
                        self._problem(name),
                        tol=self.tol,
                        budget=self.budget,
                        progress=self.progress,
                        started=start,
                        executor=self.executor,
                    )
                )
            return found
        problems = [self._problem(name) for name in names]
        order = sorted(range(len(names)), key=lambda i: (-len(problems[i].lo), i))
        task = functools.partial(_solve_task, self.tol, self.budget)
        # a witness map is a closure on the graph (CasADi SX does not pickle): the task names
        # the maximising point by its variables, exactly (floats), and it is mapped here
        bare = [dataclasses.replace(problems[i], witness=None) for i in order]
        results = self.executor.map(task, bare)
        found: list[Bound | None] = [None] * len(names)
        for i, bound in zip(order, results, strict=True):
            witness = problems[i].witness
            if witness is not None:
                point = np.array(list(bound.witness.values()), dtype=float)
                bound = dataclasses.replace(bound, witness=witness(point))
            found[i] = bound
        if self.progress is not None:
            for bound in found:
                self.progress(bound.name, 1.0, bound.gap)
        return found


def _solve_task(tol: float, budget: int, problem: Problem) -> Bound:
    """One constant's branch and bound, serially (a task on a worker)."""
    return solve(problem, tol=tol, budget=budget)
