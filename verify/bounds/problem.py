"""A constant as one supremum over a box, and its certified solution.

A :class:`Problem` holds an objective of :mod:`verify.bounds.objective`,
the box of its variables and the monotone map from the objective's
supremum to the constant (identity, negation for infima, square root for
norms computed as ``sqrt(lambda_max(A^T A))``, a positive factor).
:func:`solve` runs :func:`verify.bounds.branch.maximize` and maps the
certified bracket with outward rounding.

The builders here are generic (sympy expressions and matrices over a box);
:mod:`verify.bounds.constants` builds the robot constants with them.

Unit vectors
------------
``sup_{|u|=1} ||sum_j u_j A_j||`` only involves the ``A_j`` that are not
structurally zero (the norm is homogeneous in u, so the other components
of a maximiser vanish).  With k of them the sphere is parametrised by
hyperspherical angles that join the box (an angle range slightly beyond
``[0, pi]`` still maps onto the sphere):

* all ``A_j`` symmetric and ``k >= 2``: ``||S|| = max(lambda_max(S),
  lambda_max(-S))`` and ``S(-u) = -S(u)``, so the supremum of
  ``lambda_max(sum_j u_j A_j)`` over the full sphere is the constant;
* otherwise ``||A||^2 = lambda_max(A^T A)`` is even in u, so the
  hemisphere (last angle in ``[0, pi]``) suffices, and the constant is
  the square root of the supremum.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, TypedDict, Unpack

import numpy as np
import sympy as sp

from verify.bounds import elementary
from verify.bounds import interval as ia
from verify.bounds.branch import (
    DEFAULT_BUDGET,
    Maximum,
    Relaxation,
    SearchOptions,
    maximize,
    maximize_capped,
)
from verify.bounds.compile import Tape
from verify.bounds.executor import Executor
from verify.bounds.objective import EigenObjective, ScalarObjective
from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.errors import ComputationError

__all__ = [
    "DEFAULT_BUDGET",
    "Box",
    "Problem",
    "ProgressCallback",
    "SolveOptions",
    "as_relaxation",
    "eigenvalue_problem",
    "expression_problem",
    "max_eigenvalue",
    "maximize_expression",
    "min_eigenvalue",
    "solve",
    "unit_combination_form",
    "unit_combination_norm",
    "unit_combination_problem",
    "unit_combination_witness",
]

ProgressCallback = Callable[[str, float, float], None]
"""``progress(name, fraction, gap)``: the constant being computed, the fraction of
its work done (in [0, 1]; by gap or by budget, whichever is further) and its
current relative gap."""

Box = Mapping[sp.Symbol, tuple[float, float]]
Transform = Literal["identity", "negate", "sqrt", "scale"]


def shown_zero(expr: sp.Expr) -> bool:
    """Whether expansion alone shows ``expr`` to vanish identically.

    True is a proof; False only means "not shown" (never a refutation): a
    cheap structural test for skipping work, unlike
    :func:`verify.model.algebra.is_zero`, which decides (proved, refuted with
    a witness, or undecided) at the cost of a trigonometric normal form.
    """
    return expr == 0 or sp.expand(expr) == 0


def is_zero_matrix(a: sp.MatrixBase) -> bool:
    """Whether every entry passes :func:`shown_zero`."""
    return all(shown_zero(e) for e in a)


def is_symmetric(a: sp.MatrixBase) -> bool:
    """Whether ``a`` is square and structurally symmetric."""
    n = a.shape[0]
    return a.shape[0] == a.shape[1] and all(
        shown_zero(a[i, j] - a[j, i]) for i in range(n) for j in range(i + 1, n)
    )


def _variables(exprs: Iterable[sp.Expr], box: Box) -> tuple[sp.Symbol, ...]:
    """The box variables the expressions depend on, in the box's order."""
    free: set[sp.Symbol] = set()
    for e in exprs:
        free |= e.free_symbols
    unknown = free - set(box)
    if unknown:
        names = ", ".join(sorted(str(s) for s in unknown))
        raise ComputationError(f"no range for the symbol(s) {names}")
    return tuple(v for v in box if v in free)


def _upper_triangle(matrix: sp.MatrixBase) -> list[sp.Expr]:
    n = matrix.shape[0]
    return [matrix[i, j] for i in range(n) for j in range(i, n)]


@dataclass(frozen=True, eq=False)
class Problem:
    """A constant reduced to ``transform(sup_{x in [lo, hi]} objective(x))``.

    Attributes
    ----------
    name, method : str
        The constant and a description of the formulation.
    objective : ScalarObjective or EigenObjective or None
        None when the constant is structurally zero.
    variables : tuple of sympy.Symbol
        The box variables, in the column order of ``lo`` and ``hi``.
    lo, hi : numpy.ndarray
        The box.
    transform : {"identity", "negate", "sqrt", "scale"}
        Map from the supremum to the constant (``scale`` multiplies by
        ``factor > 0``).
    witness : callable, optional
        Maps the maximising point to the witness dict; by default the
        variables by name.
    guards : tuple of sympy.Expr
        Expressions the constant is derived from (``G`` for ``g_m = sup
        ||dG/dq||``): the constant exists only where they are defined and
        finite, which a symbolic derivative may hide (the derivative of
        ``1/(sin^2 + cos^2 - 1)`` cancels to 0).  :func:`solve` proves them
        finite on the whole box or reports no finite upper bound.
    guard_label : str
        What the guards are, for the reason of an infinite bound (``"G"``).
    guard_box : mapping of sympy.Symbol to (float, float)
        Ranges of the guards' symbols.
    search : bool
        Start with sampling and local optimisation (see
        :func:`verify.bounds.branch.maximize`).
    cap : float
        A certified upper bound of the supremum known from the structure of
        the problem (e.g. ``-min armature`` for ``-lambda_min(M)``).
    relaxation : Problem, optional
        A problem whose constant is at least this one's, in fewer variables:
        :func:`solve` gives it half the budget first and caps this problem's
        boxes by its certified upper end (identity or sqrt transforms only).
    """

    name: str
    method: str
    objective: ScalarObjective | EigenObjective | None
    variables: tuple[sp.Symbol, ...] = ()
    lo: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    transform: Transform = "identity"
    factor: float = 1.0
    witness: Callable[[np.ndarray], dict[str, float]] | None = None
    guards: tuple[sp.Expr, ...] = ()
    guard_label: str = ""
    guard_box: Box = field(default_factory=dict)
    search: bool = True
    cap: float = math.inf
    relaxation: Problem | None = None

    def tolerance(self, tol: float) -> float:
        """Tolerance for the supremum that gives relative gap ``tol`` on the constant."""
        if self.transform == "sqrt":
            # 1 - sqrt(L/U) <= tol  <=  1 - L/U <= tol (2 - tol); 0.999 absorbs rounding.
            return 0.999 * tol * (2.0 - tol)
        return tol

    def bracket(self, m: Maximum) -> tuple[float, float, float]:
        """``(lower, upper, estimate)`` of the constant from those of the supremum."""
        if self.transform == "negate":
            return -m.upper, -m.lower, -m.estimate
        if self.transform == "sqrt":
            lower = max(float(ia.down(math.sqrt(m.lower))), 0.0) if m.lower > 0 else 0.0
            upper = float(ia.up(math.sqrt(max(m.upper, 0.0))))
            return lower, upper, math.sqrt(max(m.estimate, 0.0))
        if self.transform == "scale":
            f = self.factor
            return float(ia.down(f * m.lower)), float(ia.up(f * m.upper)), f * m.estimate
        return m.lower, m.upper, m.estimate

    def point_witness(self, point: np.ndarray) -> dict[str, float]:
        """The variables at ``point``, by name."""
        return {str(v): float(x) for v, x in zip(self.variables, point, strict=True)}


def solve(
    problem: Problem,
    *,
    tol: float = 1e-3,
    budget: int = DEFAULT_BUDGET,
    progress: ProgressCallback | None = None,
    started: float | None = None,
    executor: Executor | None = None,
) -> Bound:
    """Certified bound of the constant of ``problem``.

    Parameters
    ----------
    problem : Problem
    tol : float
        Relative gap ``(upper - lower) / |upper|`` to reach.
    budget : int
        Boxes after which branch and bound stops regardless of the gap (the
        proof that the guards are finite has a budget of its own of the same
        size).
    progress : callable, optional
        ``progress(name, fraction, gap)``, see :data:`ProgressCallback`.
    started : float, optional
        ``time.perf_counter()`` when the problem started to be built, so that
        ``seconds`` includes the symbolic work.
    executor : Executor, optional
        Runs the batches of boxes (:mod:`verify.bounds.executor`; serial by
        default); the bound does not depend on it.

    Returns
    -------
    Bound
        With an infinite ``upper`` and a ``reason`` when the objective or a
        guard has no finite enclosure on part of the box.
    """
    start = time.perf_counter() if started is None else started
    guard_boxes, undefined_at = _prove_finite(problem, budget)
    if problem.objective is None:
        if progress is not None:
            progress(problem.name, 1.0, 0.0)
        bound = Bound(
            name=problem.name,
            value=Value(0.0, 0.0, 0.0),
            method=problem.method,
            seconds=time.perf_counter() - start,
            boxes=guard_boxes,
        )
        return _undefined(bound, problem, undefined_at, start, guard_boxes >= budget)
    report = None
    if progress is not None:

        def report(fraction: float, gap: float) -> None:
            progress(problem.name, fraction, gap)

    options = SearchOptions(
        tol=problem.tolerance(tol),
        budget=budget,
        progress=report,
        executor=executor,
        search=problem.search,
        cap=problem.cap,
    )
    relaxed, note = 0, ""
    if problem.relaxation is not None and budget >= 2:
        relaxation = as_relaxation(problem, tol)
        m, r = maximize_capped(problem.objective, problem.lo, problem.hi, relaxation, **options)
        relaxed = r.boxes
        top = problem.relaxation.bracket(r)[1]
        note = f"; capped by {problem.relaxation.method} <= {top:.6g} ({r.boxes} boxes)"
    else:
        m = maximize(problem.objective, problem.lo, problem.hi, **options)
    lower, upper, estimate = problem.bracket(m)
    witness = (problem.witness or problem.point_witness)(m.point)
    reason = ""
    if not math.isfinite(upper) or not math.isfinite(lower):
        reason = (
            f"the objective has no finite enclosure on part of the envelope (undefined or "
            f"unbounded there){_where(problem, m.unbounded_at)}; after {m.boxes} boxes"
        )
    bound = Bound(
        name=problem.name,
        value=Value(lower, upper, min(max(estimate, lower), upper)),
        witness=witness,
        method=f"{problem.method}; {m.boxes} boxes, {m.iterations} steps{note}",
        seconds=time.perf_counter() - start,
        stopped_by=m.stopped_by,
        boxes=m.boxes + relaxed + guard_boxes,
        reason=reason,
        history=_history(problem, m, guard_boxes),
    )
    return _undefined(bound, problem, undefined_at, start, guard_boxes >= budget)


def _history(problem: Problem, m: Maximum, before: int) -> tuple[tuple[int, float, float], ...]:
    """The branch and bound's bracket history (:attr:`Maximum.history`) as brackets of the
    constant, against all the boxes the bound counts (its own and its relaxation's, and
    ``before``: those of the guards, spent first)."""
    history = []
    for boxes, lower, upper in m.history:
        lo, hi, _ = problem.bracket(
            dataclasses.replace(m, lower=lower, upper=upper, estimate=lower)
        )
        history.append((before + boxes, lo, hi))
    return tuple(history)


def as_relaxation(problem: Problem, tol: float) -> Relaxation:
    """``problem``'s relaxation for :func:`verify.bounds.branch.maximize_capped`, with the
    cap its upper ends put on ``problem``'s supremum.

    Raises
    ------
    ValueError
        For a transform of ``problem`` a relaxation cannot cap (neither identity nor sqrt).
    """
    relaxation = problem.relaxation
    if problem.transform == "identity":

        def to_cap(top: float) -> float:
            return _upper_end(relaxation, top)

    elif problem.transform == "sqrt":

        def to_cap(top: float) -> float:
            top = _upper_end(relaxation, top)
            return float(ia.up(top * top)) if math.isfinite(top) else math.inf

    else:
        raise ValueError(f"no relaxation cap for the transform {problem.transform!r}")
    return Relaxation(
        objective=relaxation.objective,
        lo=relaxation.lo,
        hi=relaxation.hi,
        tol=relaxation.tolerance(tol),
        search=relaxation.search,
        cap=relaxation.cap,
        to_cap=to_cap,
    )


def _upper_end(problem: Problem, top: float) -> float:
    """The constant's upper end from an upper end ``top`` of ``problem``'s supremum."""
    m = Maximum(top, top, top, np.zeros(0), "budget", 0, 0)
    return problem.bracket(m)[1]


def _where(problem: Problem, point: np.ndarray | None) -> str:
    if point is None or not len(point):
        return ""
    return _named(zip(problem.variables, point, strict=True))


def _named(pairs: Iterable[tuple[sp.Symbol, float]]) -> str:
    text = ", ".join(f"{v} = {x:.6g}" for v, x in pairs)
    return f", e.g. near {text}" if text else ""


def _undefined(
    bound: Bound, problem: Problem, at: str | None, start: float, out_of_budget: bool
) -> Bound:
    """``bound`` with no finite upper end when a guard is not proved finite (``at`` set)."""
    if at is None:
        return bound
    return dataclasses.replace(
        bound,
        value=Value(bound.lower, math.inf, bound.estimate),
        stopped_by="budget" if out_of_budget else "resolution",
        seconds=time.perf_counter() - start,
        reason=(
            f"{problem.guard_label} is not proved defined and finite on the whole envelope"
            f"{at}, so {problem.name} has no certified finite value"
        ),
    )


_GUARD_BATCH = 4096


def _prove_finite(problem: Problem, budget: int) -> tuple[int, str | None]:
    """Prove the guards finite on their box by bisection.

    A box whose natural interval enclosure of every guard is finite is done;
    the others are halved along their widest variable, until none is left, or
    ``budget`` boxes have been bounded, or a bad box is a single point.

    Returns
    -------
    boxes : int
        Boxes bounded.
    where : str or None
        None when proved; else ``", e.g. near q1 = ..."`` naming a smallest bad box.
    """
    if not problem.guards:
        return 0, None
    variables = tuple(
        v for v in problem.guard_box if any(v in e.free_symbols for e in problem.guards)
    )
    unknown = set().union(*(e.free_symbols for e in problem.guards)) - set(variables)
    if unknown:
        names = ", ".join(sorted(str(v) for v in unknown))
        raise ComputationError(f"no range for the symbol(s) {names}")
    tape = Tape(list(problem.guards), variables)
    frontier_lo = np.array([[problem.guard_box[v][0] for v in variables]], dtype=float)
    frontier_hi = np.array([[problem.guard_box[v][1] for v in variables]], dtype=float)
    boxes = 0
    with np.errstate(all="ignore"):
        while frontier_lo.shape[0]:
            lo, hi = frontier_lo[:_GUARD_BATCH], frontier_hi[:_GUARD_BATCH]
            value = tape.enclose(lo, hi).value
            boxes += lo.shape[0]
            bad = ~(np.isfinite(value[0]) & np.isfinite(value[1])).all(axis=1)
            lo, hi = lo[bad], hi[bad]
            width = hi - lo
            if lo.shape[0] and (boxes >= budget or not (width > 0).any(axis=1).all()):
                k = int(np.argmin(width.max(axis=1))) if variables else 0
                centre = 0.5 * lo[k] + 0.5 * hi[k]
                return boxes, _named(zip(variables, centre, strict=True))
            axis = np.argmax(width, axis=1)
            rows = np.arange(lo.shape[0])
            middle = 0.5 * lo[rows, axis] + 0.5 * hi[rows, axis]
            left_hi, right_lo = hi.copy(), lo.copy()
            left_hi[rows, axis] = middle
            right_lo[rows, axis] = middle
            frontier_lo = np.vstack([frontier_lo[_GUARD_BATCH:], lo, right_lo])
            frontier_hi = np.vstack([frontier_hi[_GUARD_BATCH:], left_hi, hi])
    return boxes, None


# -- generic builders ----------------------------------------------------------------------


def expression_problem(
    exprs: sp.Expr | Sequence[sp.Expr],
    box: Box,
    *,
    absolute: bool = False,
    name: str = "sup",
) -> Problem:
    """``sup_x max_k f_k(x)`` (or of ``|f_k|``) over a box.

    With several functions the witness also holds ``"k"``, the index of the
    maximising one.
    """
    exprs = [sp.sympify(exprs)] if isinstance(exprs, sp.Basic) else [sp.sympify(e) for e in exprs]
    variables = _variables(exprs, box)
    objective = ScalarObjective(exprs, variables, absolute=absolute)
    method = "branch and bound, natural, mean-value and Taylor interval forms"
    problem = _on_box(name, method, objective, variables, box)
    if len(exprs) == 1:
        return problem

    def witness(point: np.ndarray) -> dict[str, float]:
        found = problem.point_witness(point)
        found["k"] = float(objective.argmax_function(point[None, :])[0])
        return found

    return dataclasses.replace(problem, witness=witness)


def eigenvalue_problem(
    matrix: sp.MatrixBase, box: Box, *, largest: bool = True, name: str = "lambda"
) -> Problem:
    """``sup lambda_max(S)`` (``largest``) or ``inf lambda_min(S)`` over a box.

    Only the upper triangle of the symmetric matrix ``S`` is read.
    """
    sign = 1 if largest else -1
    kind = "lambda_max" if largest else "lambda_min"
    return _largest_eigenvalue(
        name, kind, sign * sp.ImmutableMatrix(matrix), box, "identity" if largest else "negate"
    )


def _on_box(
    name: str,
    method: str,
    objective: ScalarObjective | EigenObjective,
    variables: tuple[sp.Symbol, ...],
    box: Box,
    transform: Transform = "identity",
) -> Problem:
    """The problem over the ranges ``box`` gives ``variables``."""
    lo = np.array([box[v][0] for v in variables], dtype=float)
    hi = np.array([box[v][1] for v in variables], dtype=float)
    return Problem(
        name=name,
        method=method,
        objective=objective,
        variables=variables,
        lo=lo,
        hi=hi,
        transform=transform,
    )


def _largest_eigenvalue(
    name: str, form: str, matrix: sp.MatrixBase, box: Box, transform: Transform
) -> Problem:
    """``sup lambda_max(matrix)`` over a box, on the upper triangle's variables.

    ``form`` says what the eigenvalue is of, in the method.
    """
    variables = _variables(_upper_triangle(matrix), box)
    objective = EigenObjective(sp.ImmutableMatrix(matrix), variables)
    method = f"branch and bound on {form}: vertex-linearised Taylor form, verified eigenvalues"
    return _on_box(name, method, objective, variables, box, transform)


def _sphere(k: int, hemisphere: bool):
    """Angles, their ranges and the unit vector they parametrise (hyperspherical)."""
    angles = [sp.Dummy(f"theta{i + 1}", real=True) for i in range(k - 1)]
    vector = []
    sines = sp.Integer(1)
    for theta in angles:
        vector.append(sines * sp.cos(theta))
        sines = sines * sp.sin(theta)
    vector.append(sines)
    ranges = {theta: (0.0, ia.PI_HI) for theta in angles}
    if angles and not hemisphere:
        ranges[angles[-1]] = (0.0, 2.0 * ia.PI_HI)
    return angles, ranges, vector


def unit_vector(angles: Sequence[float]) -> np.ndarray:
    """The unit vector of hyperspherical angles (the parametrisation of the sphere here)."""
    vector = []
    sines = 1.0
    for theta in angles:
        vector.append(sines * float(elementary.cos(theta)))
        sines *= float(elementary.sin(theta))
    vector.append(sines)
    return np.array(vector)


def unit_combination_problem(
    matrices: Sequence[sp.MatrixBase], box: Box, *, name: str = "norm", label: str = "u"
) -> Problem:
    """``sup_{x, |u|=1} || sum_j u_j A_j(x) ||_2`` over a box (module docstring).

    The witness holds the unit vector as ``"{label}[1]"``, ... .
    """
    nonzero = [j for j, a in enumerate(matrices) if not is_zero_matrix(a)]
    if not nonzero:
        return Problem(name=name, method="every matrix is identically zero", objective=None)
    parts = [sp.Matrix(matrices[j]) for j in nonzero]
    symmetric = len(parts) >= 2 and all(is_symmetric(a) for a in parts)
    angles, angle_ranges, vector = _sphere(len(parts), hemisphere=not symmetric)
    combination = sp.zeros(*parts[0].shape)
    for u, a in zip(vector, parts, strict=True):
        combination += u * a
    matrix = combination if symmetric else combination.T * combination
    form, transform = unit_combination_form(symmetric)
    problem = _largest_eigenvalue(name, form, matrix, {**box, **angle_ranges}, transform)
    witness = unit_combination_witness(problem.variables, angles, nonzero, len(matrices), label)
    return dataclasses.replace(problem, witness=witness)


def unit_combination_form(symmetric: bool) -> tuple[str, Transform]:
    """What a unit-combination problem maximises (for its method) and its transform.

    The combination itself over the whole sphere when ``symmetric`` (all
    ``A_j`` symmetric, at least two), else ``A(u)^T A(u)`` over the
    hemisphere, whose supremum is the square of the constant (module docstring).
    """
    if symmetric:
        return "lambda_max of the symmetric combination over the sphere", "identity"
    return "sqrt of lambda_max of A(u)^T A(u) over the hemisphere", "sqrt"


def unit_combination_witness(
    variables: Sequence[sp.Symbol],
    angles: Sequence[sp.Symbol],
    nonzero: Sequence[int],
    count: int,
    label: str,
) -> Callable[[np.ndarray], dict[str, float]]:
    """The witness of a unit-combination problem over ``variables``.

    The variables other than the sphere's ``angles`` by name, and the unit
    vector of all ``count`` matrices as ``"{label}[1]"``, ...: the components
    of the ``nonzero`` ones from the angles (:func:`unit_vector`), 0 for the
    others.
    """

    def witness(point: np.ndarray) -> dict[str, float]:
        values = dict(zip(variables, point, strict=True))
        found = {str(v): float(x) for v, x in values.items() if v not in angles}
        u = unit_vector([float(values.get(theta, 0.0)) for theta in angles])
        for j in range(count):
            found[f"{label}[{j + 1}]"] = float(u[nonzero.index(j)]) if j in nonzero else 0.0
        return found

    return witness


# -- one-call forms ------------------------------------------------------------------------


class SolveOptions(TypedDict, total=False):
    """What the one-call forms hand on to :func:`solve` (its defaults where absent)."""

    tol: float
    budget: int
    progress: ProgressCallback | None


def _solved(build: Callable[[], Problem], options: SolveOptions) -> Bound:
    """:func:`solve` of the problem ``build`` makes, the building counted in ``seconds``."""
    start = time.perf_counter()
    return solve(build(), started=start, **options)


def maximize_expression(
    exprs: sp.Expr | Sequence[sp.Expr],
    box: Box,
    *,
    absolute: bool = False,
    name: str = "sup",
    **options: Unpack[SolveOptions],
) -> Bound:
    """Certified ``sup_x max_k f_k(x)`` (or of ``|f_k|``) over a box.

    Parameters
    ----------
    exprs : sympy.Expr or sequence of them
        The functions.
    box : mapping of sympy.Symbol to (float, float)
        Range of every symbol the functions use.
    absolute : bool
        Maximise ``|f_k|``.
    name : str
        The bound's name.
    **options
        ``tol``, ``budget``, ``progress`` (:class:`SolveOptions`).
    """
    return _solved(lambda: expression_problem(exprs, box, absolute=absolute, name=name), options)


def max_eigenvalue(
    matrix: sp.MatrixBase, box: Box, *, name: str = "lambda_max", **options: Unpack[SolveOptions]
) -> Bound:
    """Certified ``sup_x lambda_max(S(x))`` of a symmetric matrix function over a box."""
    return _solved(lambda: eigenvalue_problem(matrix, box, largest=True, name=name), options)


def min_eigenvalue(
    matrix: sp.MatrixBase, box: Box, *, name: str = "lambda_min", **options: Unpack[SolveOptions]
) -> Bound:
    """Certified ``inf_x lambda_min(S(x))`` of a symmetric matrix function over a box."""
    return _solved(lambda: eigenvalue_problem(matrix, box, largest=False, name=name), options)


def unit_combination_norm(
    matrices: Sequence[sp.MatrixBase],
    box: Box,
    *,
    name: str = "norm",
    label: str = "u",
    **options: Unpack[SolveOptions],
) -> Bound:
    """Certified ``sup_{x, |u|=1} || sum_j u_j A_j(x) ||_2`` over a box.

    Parameters
    ----------
    matrices : sequence of sympy.Matrix
        The ``A_j``, all of one shape.
    box : mapping of sympy.Symbol to (float, float)
        Range of every symbol the matrices use.
    name : str
        The bound's name.
    label : str
        Name of the unit vector in the witness.
    **options
        ``tol``, ``budget``, ``progress`` (:class:`SolveOptions`).
    """
    return _solved(lambda: unit_combination_problem(matrices, box, name=name, label=label), options)
