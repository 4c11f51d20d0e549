"""Vectorised branch and bound for certified suprema over a box.

:func:`maximize` brackets ``sup_{x in box} phi(x)`` for an objective of
:mod:`verify.bounds.objective`:

1. *Estimate.*  Seeded uniform samples, then a bounded local optimisation
   (projected BFGS, :func:`_descend`) from the best few; the certified value at the best points is
   the first lower bound ``L`` (a value of phi at a point never exceeds the
   supremum).
2. *Bound.*  The box is cut into a uniform starting grid of about 256 boxes
   (never more than a quarter of a budget of 2,048 boxes or more, else never
   more than the budget: then only the widest variables are halved, so that
   most of the budget follows the widths the boxes contribute; a uniform grid
   of 4^5 = 1,024 boxes spent half of l_m's relaxation budget on the six-joint
   PUMA and left its upper end at 97.4 at the default 4,096 boxes against 59.6
   at 2,000; with the quarter rule it is 48.6, and k_c's 88.7 -> 47.1);
   then, step after step, the whole frontier is bounded at once.  A box whose
   upper bound is at most ``L`` cannot hold a larger value and is dropped; a
   box whose upper bound is within 0.9 of the tolerance of ``L`` is *resolved*
   (only the largest such bound is remembered); every other box is bisected
   at the midpoint of the variable with the largest width times sensitivity
   (at most 2048 boxes per step, those of largest bound first; while a step
   has fewer than 512 children they are bisected again, since a step has a
   fixed cost of some thousand numpy calls), and the centres of the
   children raise ``L``.
3. *Stop* when ``(U - L) / min(|U|, |L|) <= tol``, with
   ``U = max(L, resolved bounds, frontier bounds)``; or, at the first step
   boundary at which at least ``budget`` boxes have been bounded (the
   starting grid included); or when no frontier box can be split (every
   one is a single float point).  ``L <= sup <= U`` holds at every step:
   each discarded part of the box had its supremum bounded by ``L`` or by a
   remembered bound.

Batches
-------
Every set of boxes to bound (the starting grid, the children of a step) is
cut into consecutive batches of :data:`BATCH_BOXES` boxes in frontier order;
each batch is bounded by :func:`evaluate_batch` through an executor
(:mod:`verify.bounds.executor`, serial by default) and the results are
concatenated in batch order.  A batch's result depends only on its boxes, so
the bracket is the same whichever executor runs the batches, on how many
workers, in whatever order they finish.  Each box's bounds depend on that box
alone (the arithmetic is elementwise), so the batch size is the executor's
choice (``batch_boxes``, default :data:`BATCH_BOXES`): a serial run takes
whole steps at once, a Dask executor cuts a step into batches of 512 so that
two workers share a step of 1024 boxes (the same brackets, tested).  Measured
on puma560-6's l_m and beta2 at 3,000 boxes: 1.11x faster on 2 workers than
serially, against 1.03x with batches of 1024 and 0.65x with batches of 128
(a batch has a fixed cost of thousands of NumPy calls, whatever its size);
the steps of the frontier, not the workers, bound the speed-up.  So several
constants of a URDF model on several workers run as one task each instead
(:func:`verify.bounds.constants.compute_constants`): all six of puma560-6 at
a budget of 1,000 boxes, in one run at load 12 on 2 cores, serial 67.1 s,
2 workers sharing step batches 93.7 s (0.72x), constants as tasks 58.1 s
(1.16x; k_c alone is 35.7 s of the serial 67.1 s, so the makespan cannot
beat 1.88x), byte-identical JSON; with the relaxation of l_m and k_c
(:mod:`verify.bounds.graph_problems`), at load 3: serial 29.2 s, shared
batches 34.7 s (0.84x), tasks 28.0 s (1.04x), k_c 14.8 s of the serial:
the tasks do not yet reach their makespan bound (not profiled further).
Profiled at 3,000 boxes (load 12), a 512-box batch costs the worker
0.85-0.95 CPU s against 0.70 s in the main process, its transfer and
scheduling under 0.15 s: on a machine loaded past its cores the workers'
wall time, not serialisation, is what is lost.

Relaxations
-----------
A supremum with a relaxation (a larger supremum, often over fewer variables,
whose upper end caps it: ``l_m`` and ``k_c`` of a URDF model,
:mod:`verify.bounds.graph_problems`) is solved by :func:`maximize_capped`,
two :class:`Search` objects sharing one budget: the relaxation runs first on
half of it, then each step goes to the one whose upper end binds (the
relaxation while the capped problem's bracket reaches the cap and the
relaxation has not stopped, else the problem), the cap lowered after each of
the relaxation's steps.  A fixed half each left the cap binding with half the
budget spent on boxes that could not move it: measured at 8,192 boxes each,
uncapped, the unit-vector problems of the UR5 and the PUMA-6 reach l_m <=
10.89 and 3.76, k_c <= 9.83 (UR5), their relaxations 6.01, 2.93 and 4.26, and
the Panda's l_m 35.9 against 11.7.

Determinism
-----------
The budget counts boxes, never seconds, and everything else is a function
of the inputs: the seeded samples, a local descent with fixed iteration
limits and a fixed finite-difference step, and a frontier ordered by
``argpartition`` on the bounds (ties broken by position).  The same inputs
give the same bracket under any load.  No step calls BLAS or LAPACK, whose
OpenBLAS kernels differ in the last bits between processors: the descent
is elementwise (:func:`_descend`), the eigenvalues are Jacobi's
(:func:`verify.bounds.spectral.eigh`); so the bracket is the same on every
OpenBLAS kernel, as long as NumPy's elementary functions (``sin``, ``exp``:
SIMD code chosen per processor) give the same floats (the bracket stays
certified either way).

Unbounded objectives
--------------------
An objective undefined or unbounded on part of the box has an infinite
upper bound on every box that meets that part, so such boxes are never
dropped and the bracket stays infinite; :attr:`Maximum.unbounded_at` is the
centre of the smallest such box, to name the place in the report.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, TypedDict, Unpack

import numpy as np

from verify.bounds.executor import Executor, SerialExecutor
from verify.bounds.objective import BoxBounds
from verify.bounds.result import GAP_FLOOR
from verify.defaults import DEFAULT_BUDGET, GRAPH_BUDGET
from verify.errors import ArgumentError

if TYPE_CHECKING:
    from verify.bounds.objective import EigenObjective, ScalarObjective

    Objective = ScalarObjective | EigenObjective

__all__ = [
    "BATCH_BOXES",
    "DEFAULT_BUDGET",
    "GRAPH_BUDGET",
    "Maximum",
    "Relaxation",
    "Search",
    "SearchOptions",
    "evaluate_batch",
    "maximize",
    "maximize_capped",
    "relative_gap",
]

BATCH_BOXES = 1024
"""Boxes per batch handed to the executor (fixed: the bracket must not depend on it
varying with the number of workers)."""

_TINY = float(np.finfo(float).tiny)
_START_BOXES = 256
_BATCH = 2048
_SAMPLES = 2048
_LOCAL_STARTS = 3
_DESCENT_STEPS = 100  # iterations of one local descent (L-BFGS-B's maxiter was 100)
_HALVINGS = 30  # step halvings of one line search
_SMALL_STEP = 512  # fewer children than this in a step: bisect them again
_RESOLVE = 0.9  # resolved boxes keep the final gap at most 0.9 tol


def relative_gap(lower: float, upper: float) -> float:
    """``(upper - lower) / max(min(|upper|, |lower|), GAP_FLOOR)``, the stopping measure.

    It bounds the gap of the reported constant whichever of ``lower`` and
    ``upper`` becomes its upper end (infima are negated suprema).
    """
    if not (math.isfinite(lower) and math.isfinite(upper)):
        return math.inf
    return (upper - lower) / max(min(abs(upper), abs(lower)), GAP_FLOOR)


@dataclass(frozen=True)
class Maximum:
    """Outcome of :func:`maximize`.

    Attributes
    ----------
    lower, upper : float
        Certified bracket of the supremum.
    estimate : float
        Best float value of the objective found at a point.
    point : numpy.ndarray
        The point of ``estimate``.
    stopped_by : {"tolerance", "budget", "resolution"}
        The gap reached ``tol``; the box budget ran out first; or no box could
        be split any further.
    boxes : int
        Number of boxes bounded.
    iterations : int
        Number of branch-and-bound steps.
    unbounded_at : numpy.ndarray or None
        When ``upper`` is infinite, the centre of the smallest box whose
        objective has no finite upper bound.
    history : tuple of (int, float, float)
        ``(boxes, lower, upper)``: the certified bracket after the starting grid, at
        every doubling of the boxes bounded since, and on stopping (:func:`_record`):
        the measured rate at which more boxes narrow it.
    """

    lower: float
    upper: float
    estimate: float
    point: np.ndarray
    stopped_by: Literal["tolerance", "budget", "resolution"]
    boxes: int
    iterations: int
    unbounded_at: np.ndarray | None = None
    history: tuple[tuple[int, float, float], ...] = ()


class _Best:
    """The best certified lower bound and the best float estimate seen so far."""

    def __init__(self, d: int) -> None:
        self.lower = -math.inf
        self.estimate = -math.inf
        self.point = np.zeros(d)

    def offer(self, points: np.ndarray, lower: np.ndarray, value: np.ndarray) -> None:
        if lower.size:
            self.lower = max(self.lower, float(lower.max()))
            k = int(np.argmax(value))
            if value[k] > self.estimate:
                self.estimate = float(value[k])
                self.point = points[k].copy()


def _local_search(
    objective: Objective, lo: np.ndarray, hi: np.ndarray, best: _Best, rng: np.random.Generator
) -> None:
    d = lo.shape[0]
    samples = lo + rng.random((_SAMPLES, d)) * (hi - lo)
    samples = np.vstack([samples, 0.5 * (lo + hi)])
    values = objective.values(samples)
    best.offer(samples, np.full(len(samples), -np.inf), values)
    starts = samples[np.argsort(-values)[:_LOCAL_STARTS]]
    step = 1e-7 * np.maximum(1.0, hi - lo)
    eye = np.eye(d)

    def negative_with_gradient(z: np.ndarray) -> tuple[float, np.ndarray]:
        # Central differences, one-sided at the bounds, all points in one batch.
        forward = np.minimum(z + step, hi)
        backward = np.maximum(z - step, lo)
        points = np.vstack([z, z + eye * (forward - z), z + eye * (backward - z)])
        v = objective.values(points)
        if not np.isfinite(v).all():
            return math.inf, np.zeros(d)
        spacing = np.where(forward > backward, forward - backward, 1.0)
        return -float(v[0]), -(v[1 : d + 1] - v[d + 1 :]) / spacing

    found = [starts]
    for x0 in starts:
        found.append(_descend(negative_with_gradient, x0, lo, hi)[None, :])
    points = np.vstack(found)
    best.offer(points, objective.lower_at(points), objective.values(points))


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return float((a * b).sum())


def _descend(
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
    x0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
) -> np.ndarray:
    """A local minimum of ``fun`` (value and gradient) in the box from ``x0``: projected BFGS.

    Replaces SciPy's L-BFGS-B, whose BLAS calls run on OpenBLAS's kernels and
    took other paths on other processors (``OPENBLAS_CORETYPE=Haswell``: the
    six-joint PUMA's witnesses moved by 1e-6 and the certified ends computed
    at them in the last digits).  Here every operation is elementwise or a
    NumPy sum (no BLAS), so the path is the same on every processor.  The
    variables at a bound whose gradient points outward are held; the inverse
    Hessian approximation ``H`` is updated by BFGS where the curvature
    ``s^T y`` is positive; the step is halved until Armijo's condition holds
    along the projected path.  It stops as L-BFGS-B did by default: projected
    gradient below 1e-5, relative decrease below 1e7 eps, or
    :data:`_DESCENT_STEPS` iterations.
    """
    d = x0.shape[0]
    eye = np.eye(d)
    inverse = eye.copy()
    x = np.clip(x0, lo, hi)
    value, gradient = fun(x)
    for _ in range(_DESCENT_STEPS):
        held = ((x <= lo) & (gradient > 0.0)) | ((x >= hi) & (gradient < 0.0))
        projected = np.where(held, 0.0, gradient)
        if not np.isfinite(value) or np.abs(projected).max(initial=0.0) <= 1e-5:
            break
        direction = np.where(held, 0.0, -(inverse * projected[None, :]).sum(axis=1))
        if not _dot(direction, projected) < 0.0:  # not downhill: restart from the gradient
            inverse, direction = eye.copy(), -projected
        step = 1.0
        for _ in range(_HALVINGS):
            trial = np.clip(x + step * direction, lo, hi)
            trial_value, trial_gradient = fun(trial)
            if trial_value <= value + 1e-4 * _dot(gradient, trial - x):
                break
            step *= 0.5
        else:
            break
        s, y = trial - x, trial_gradient - gradient
        curvature = _dot(s, y)
        if curvature > 1e-12 * math.sqrt(_dot(s, s) * _dot(y, y)):
            left = eye - np.outer(s, y) / curvature
            inverse = _product(_product(left, inverse), left.T) + np.outer(s, s) / curvature
        decrease = value - trial_value
        x, value, gradient = trial, trial_value, trial_gradient
        if decrease <= 1e7 * 2.0**-52 * max(abs(value), abs(value + decrease), 1.0):
            break
    return x


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` as a NumPy sum, not a BLAS call (see :func:`_descend`)."""
    return (a[:, :, None] * b[None, :, :]).sum(axis=1)


def _grid(lo: np.ndarray, hi: np.ndarray, budget: int) -> tuple[np.ndarray, np.ndarray]:
    d = lo.shape[0]
    pieces = [max(1, math.ceil(_START_BOXES ** (1.0 / d)))] * d
    # The budget counts the starting grid too: in many dimensions (a 7-joint arm's k_c has 12)
    # the uniform grid alone would take most of the budget, its boxes cut without regard to
    # what they contribute, so past a quarter of it halve only the widest variables instead;
    # a budget too small to hold a few of the smallest steps after the grid is the grid's.
    limit = budget // 4 if budget >= 4 * _SMALL_STEP else budget
    if pieces[0] ** d > limit:
        halved = np.argsort(-(hi - lo), kind="stable")[: int(math.log2(limit))]
        pieces = [2 if j in halved else 1 for j in range(d)]
    edges = [np.linspace(lo[j], hi[j], pieces[j] + 1) for j in range(d)]
    for j in range(d):  # linspace may miss the end points by rounding
        edges[j][0], edges[j][-1] = lo[j], hi[j]
    index = np.indices(pieces).reshape(d, -1).T
    box_lo = np.stack([edges[j][index[:, j]] for j in range(d)], axis=1)
    box_hi = np.stack([edges[j][index[:, j] + 1] for j in range(d)], axis=1)
    return box_lo, box_hi


def _no_nan(upper: np.ndarray) -> np.ndarray:
    # A NaN upper bound means "undefined somewhere in the box": it must keep the box (a NaN
    # comparison would drop it) and make the bracket infinite.
    return np.where(np.isnan(upper), np.inf, upper)


def evaluate_batch(task: Objective, boxes: tuple[np.ndarray, np.ndarray]) -> BoxBounds:
    """Bounds of the objective ``task`` over one batch of boxes ``(lo, hi)``, each (N, d).

    A pure top-level function of its arguments, so that an executor may run
    it in another process or on another machine.
    """
    lo, hi = boxes
    with np.errstate(all="ignore"):
        return task.bounds(lo, hi)


def _bound_all(objective: Objective, lo: np.ndarray, hi: np.ndarray, executor: Executor):
    """Bounds over all boxes, batch by batch in order (module docstring, Batches)."""
    size = getattr(executor, "batch_boxes", BATCH_BOXES)
    batches = [(lo[k : k + size], hi[k : k + size]) for k in range(0, len(lo), size)]
    results = executor.map(functools.partial(evaluate_batch, objective), batches)
    if len(results) == 1:
        return results[0]
    return BoxBounds(
        upper=np.concatenate([r.upper for r in results]),
        lower=np.concatenate([r.lower for r in results]),
        value=np.concatenate([r.value for r in results]),
        sensitivity=np.concatenate([r.sensitivity for r in results]),
    )


def _bisect(lo, hi, sensitivity):
    width = hi - lo
    score = width * (sensitivity + 1e-12 * (sensitivity.max(axis=1, keepdims=True) + _TINY))
    score = np.where(width > 0.0, score, -1.0)
    axis = np.argmax(score, axis=1)
    rows = np.arange(lo.shape[0])
    middle = 0.5 * lo[rows, axis] + 0.5 * hi[rows, axis]
    left_hi = hi.copy()
    left_hi[rows, axis] = middle
    right_lo = lo.copy()
    right_lo[rows, axis] = middle
    return np.vstack([lo, right_lo]), np.vstack([left_hi, hi])


def maximize(
    objective: Objective, lo: np.ndarray, hi: np.ndarray, **options: Unpack[SearchOptions]
) -> Maximum:
    """Certified bracket of the supremum of ``objective`` over the box ``[lo, hi]``.

    A :class:`Search` run to its end: until the gap reaches ``tol``, no box can be
    split, or the budget of boxes is spent.

    Parameters
    ----------
    objective, lo, hi
        As for :class:`Search`.
    **options
        The keyword options of :class:`Search` (:class:`SearchOptions`).

    Returns
    -------
    Maximum
    """
    s = Search(objective, lo, hi, **options)
    while s.stopped_by is None and s.boxes < s.budget:
        s.step()
    return s.result()


class SearchOptions(TypedDict, total=False):
    """The keyword options of :class:`Search`, handed on by :func:`maximize`."""

    tol: float
    budget: int
    progress: Callable[[float, float], None] | None
    seed: int
    executor: Executor | None
    search: bool
    cap: float


class Search:
    """A branch and bound run step by step: :func:`maximize` runs one to its end, and
    :func:`maximize_capped` interleaves two (module docstring, Relaxations).

    The constructor runs step 1 and bounds the starting grid; :meth:`step` splits and
    bounds the frontier once; :attr:`stopped_by` is set when the gap reached ``tol`` or
    no box can be split (the budget is the caller's to check, on :attr:`boxes`).

    Parameters
    ----------
    objective : ScalarObjective or EigenObjective
        Provides ``bounds``, ``values`` and ``lower_at`` (see
        :mod:`verify.bounds.objective`).
    lo, hi : numpy.ndarray, shape (d,)
        The box (``lo <= hi``, finite).
    tol : float
        Relative gap at which to stop.
    budget : int
        Boxes to bound before stopping regardless of the gap (checked between
        steps, so a step may overshoot it by its own size).
    progress : callable, optional
        Called as ``progress(fraction, gap)`` after every step.
    seed : int
        Seed of the sampling.
    executor : Executor, optional
        Runs the batches of boxes (default :class:`~verify.bounds.executor.SerialExecutor`);
        the result does not depend on it.
    search : bool
        Run the sampling and local optimisation of step 1; without it the first
        lower bound comes from the centres of the starting grid (for an
        objective whose point values cost as much as its box bounds).
    cap : float
        A certified upper bound of the supremum known beforehand (from the
        structure of the problem): every box bound is lowered to it.
    """

    def __init__(
        self,
        objective: Objective,
        lo: np.ndarray,
        hi: np.ndarray,
        *,
        tol: float = 1e-3,
        budget: int = DEFAULT_BUDGET,
        progress: Callable[[float, float], None] | None = None,
        seed: int = 0,
        executor: Executor | None = None,
        search: bool = True,
        cap: float = math.inf,
    ) -> None:
        if not budget > 0:
            raise ArgumentError("budget", f"must be a positive number of boxes, got {budget}")
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        d = lo.shape[0]
        self.objective, self.tol, self.budget, self.progress = objective, tol, budget, progress
        self.executor = SerialExecutor() if executor is None else executor
        self.cap = cap
        self.best = _Best(d)
        with np.errstate(all="ignore"):
            if d:
                if search:
                    _local_search(objective, lo, hi, self.best, np.random.default_rng(seed))
                box_lo, box_hi = _grid(lo, hi, budget)
            else:
                box_lo, box_hi = lo[None, :], hi[None, :]
            bounds = _bound_all(objective, box_lo, box_hi, self.executor)
            self.best.offer(0.5 * box_lo + 0.5 * box_hi, bounds.lower, bounds.value)
        self.box_lo, self.box_hi = box_lo, box_hi
        self.upper, self.sensitivity = np.fmin(_no_nan(bounds.upper), cap), bounds.sensitivity
        self.resolved = -math.inf
        self.boxes = box_lo.shape[0]
        self.iterations = 0
        self.first_gap: float | None = None
        self.history: list[tuple[int, float, float]] = []
        self.stopped_by: Literal["tolerance", "resolution"] | None = None
        self.lower = self.total = -math.inf
        with np.errstate(all="ignore"):
            self._settle()

    def _settle(self) -> None:
        """Drop and resolve boxes against the best lower bound; the bracket; the stop."""
        lower = self.best.lower
        upper = self.upper
        keep = upper > lower
        threshold = lower + _RESOLVE * self.tol * max(abs(lower), GAP_FLOOR)
        done = keep & (upper <= threshold)
        if done.any():
            self.resolved = max(self.resolved, float(upper[done].max()))
        active = keep & ~done
        self.box_lo, self.box_hi = self.box_lo[active], self.box_hi[active]
        self.upper, self.sensitivity = upper[active], self.sensitivity[active]
        upper = self.upper
        total = max(lower, self.resolved, float(upper.max()) if upper.size else -math.inf)
        self.lower, self.total = lower, total
        gap = relative_gap(lower, total)
        _record(self.history, self.boxes, lower, total)
        if self.progress is not None:
            self.progress(_fraction(self.first_gap, gap, self.tol, self.boxes, self.budget), gap)
        if self.first_gap is None:
            self.first_gap = gap
        if gap <= self.tol:
            self.stopped_by = "tolerance"
        elif not (self.box_hi > self.box_lo).any():
            self.stopped_by = "resolution"

    def lower_cap(self, cap: float) -> None:
        """Lower every bound to ``cap``, a certified upper bound of the supremum found since."""
        if cap < self.cap:
            self.cap = cap
            self.upper = np.fmin(self.upper, cap)
            self.resolved = min(self.resolved, cap)
            with np.errstate(all="ignore"):
                self._settle()

    def step(self) -> None:
        """Split the frontier's largest bounds once and bound the children."""
        with np.errstate(all="ignore"):
            self._step()
            self._settle()

    def _step(self) -> None:
        box_lo, box_hi, upper, sensitivity = self.box_lo, self.box_hi, self.upper, self.sensitivity
        order = np.flatnonzero((box_hi > box_lo).any(axis=1))
        if order.size > _BATCH:
            order = order[np.argpartition(-upper[order], _BATCH)[:_BATCH]]
        waiting = np.ones(upper.size, dtype=bool)
        waiting[order] = False
        child_lo, child_hi = _bisect(box_lo[order], box_hi[order], sensitivity[order])
        child_sensitivity = np.vstack([sensitivity[order]] * 2)
        # Few boxes: split further in the same step, trading some extra boxes for fewer
        # steps (each step has a fixed cost of a few thousand numpy calls).
        while child_lo.shape[0] < _SMALL_STEP:
            child_lo, child_hi = _bisect(child_lo, child_hi, child_sensitivity)
            child_sensitivity = np.vstack([child_sensitivity] * 2)
        child = _bound_all(self.objective, child_lo, child_hi, self.executor)
        self.best.offer(0.5 * child_lo + 0.5 * child_hi, child.lower, child.value)
        self.box_lo = np.vstack([box_lo[waiting], child_lo])
        self.box_hi = np.vstack([box_hi[waiting], child_hi])
        self.upper = np.concatenate([upper[waiting], np.fmin(_no_nan(child.upper), self.cap)])
        self.sensitivity = np.vstack([sensitivity[waiting], child.sensitivity])
        self.boxes += child_lo.shape[0]
        self.iterations += 1

    def result(self, history: list[tuple[int, float, float]] | None = None) -> Maximum:
        """The outcome so far (stopped by the budget unless by the gap or the resolution)."""
        history = list(self.history if history is None else history)
        if history[-1][0] != self.boxes:
            history.append((self.boxes, self.lower, self.total))
        unbounded_at = None
        if not math.isfinite(self.total):
            infinite = np.flatnonzero(~np.isfinite(self.upper))
            if infinite.size:
                size = (self.box_hi[infinite] - self.box_lo[infinite]).max(axis=1)
                k = infinite[int(np.argmin(size))]
                unbounded_at = 0.5 * self.box_lo[k] + 0.5 * self.box_hi[k]
        return Maximum(
            lower=self.best.lower,
            upper=self.total,
            estimate=self.best.estimate,
            point=self.best.point,
            stopped_by=self.stopped_by or "budget",
            boxes=self.boxes,
            iterations=self.iterations,
            unbounded_at=unbounded_at,
            history=tuple(history),
        )


def _record(history: list[tuple[int, float, float]], boxes: int, lower: float, upper: float):
    """Keep the bracket of the first step and of every step that has at least doubled the
    boxes of the last one kept: some twenty points for a million boxes, evenly spread on
    the logarithmic scale on which the gap's rate of decrease is read."""
    if not history or boxes >= 2 * history[-1][0]:
        history.append((boxes, lower, upper))


def _fraction(first_gap, gap, tol, boxes, budget) -> float:
    by_work = boxes / budget
    by_gap = 0.0
    if first_gap is not None and math.isfinite(gap) and math.isfinite(first_gap):
        if gap <= tol:
            by_gap = 1.0
        elif first_gap > tol and gap < first_gap:
            by_gap = math.log(first_gap / gap) / math.log(first_gap / tol)
    return min(1.0, max(by_gap, by_work))


@dataclass(frozen=True)
class Relaxation:
    """A maximisation whose certified upper end caps another's (:func:`maximize_capped`).

    Attributes
    ----------
    objective : ScalarObjective or EigenObjective
    lo, hi : numpy.ndarray
        Its box.
    tol : float
        Its tolerance (reached, it gets no more boxes).
    search : bool
        As in :func:`maximize`.
    cap : float
        Its own cap, as in :func:`maximize`.
    to_cap : callable
        The cap on the other supremum implied by an upper end of this one (monotone).
    """

    objective: Objective
    lo: np.ndarray
    hi: np.ndarray
    tol: float
    search: bool
    cap: float
    to_cap: Callable[[float], float]


def maximize_capped(
    objective: Objective,
    lo: np.ndarray,
    hi: np.ndarray,
    relaxation: Relaxation,
    *,
    tol: float,
    budget: int,
    progress: Callable[[float, float], None] | None = None,
    executor: Executor | None = None,
    search: bool = True,
    cap: float = math.inf,
) -> tuple[Maximum, Maximum]:
    """:func:`maximize` of ``objective`` capped by a relaxation that shares its budget.

    The relaxation runs first on half the budget, then the objective starts under
    its cap; each further step goes to the relaxation while the cap is the binding
    upper end (the objective's bracket reaches it) and the relaxation has not stopped,
    else to the objective, until ``budget`` boxes (both counted) have been bounded.
    Every choice depends on the brackets alone, so the outcome does on the inputs.

    Parameters
    ----------
    objective, lo, hi, tol, search, cap
        The problem, as in :func:`maximize`.
    relaxation : Relaxation
        The maximisation whose upper ends cap it.
    budget : int
        Boxes of both, checked between steps.
    progress : callable, optional
        ``progress(fraction, gap)`` of the capped problem after its first step and every
        step since, against the boxes of both.
    executor : Executor, optional
        Runs the batches of both (the result does not depend on it).

    Returns
    -------
    (Maximum, Maximum)
        The objective's, its history against the boxes of both, and the relaxation's.
    """
    half = budget // 2
    r = Search(
        relaxation.objective,
        relaxation.lo,
        relaxation.hi,
        tol=relaxation.tol,
        budget=half,
        executor=executor,
        search=relaxation.search,
        cap=relaxation.cap,
    )
    while r.stopped_by is None and r.boxes < half:
        r.step()
    m = Search(
        objective,
        lo,
        hi,
        tol=tol,
        budget=budget - half,
        executor=executor,
        search=search,
        cap=min(cap, relaxation.to_cap(r.total)),
    )
    history: list[tuple[int, float, float]] = []
    first_gap = relative_gap(m.lower, m.total)

    def record() -> None:
        # the history and the progress against the boxes of both
        _record(history, r.boxes + m.boxes, m.lower, m.total)
        if progress is not None:
            gap = relative_gap(m.lower, m.total)
            progress(_fraction(first_gap, gap, tol, r.boxes + m.boxes, budget), gap)

    record()
    while m.stopped_by is None and r.boxes + m.boxes < budget:
        if r.stopped_by is None and m.total >= m.cap:
            r.step()
            m.lower_cap(relaxation.to_cap(r.total))
        else:
            m.step()
        record()
    if history[-1][0] != r.boxes + m.boxes:
        history.append((r.boxes + m.boxes, m.lower, m.total))
    return dataclasses.replace(m.result(), history=tuple(history)), r.result()
