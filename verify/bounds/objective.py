"""Objectives for branch and bound: box bounds, certified point values, float values.

Every objective is a function ``phi(x)`` on a box of variables to be
*maximised* (an infimum is the negated supremum of the negated function).
Its :meth:`bounds` method returns, for each box ``X`` with centre ``c`` and
half-widths ``r`` (``|x - c| <= r``),

* ``upper``: a certified upper bound of ``sup_{x in X} phi(x)``;
* ``lower``: a certified lower bound of ``phi(c)``, hence of the supremum;
* ``value``: a float estimate of ``phi(c)``;
* ``sensitivity``: per variable, the magnitude of the derivative over ``X``
  (bisection weight).

Two expansions of each function ``f`` about ``c`` are used, with ``t = x - c``,
all enclosures taken over ``X`` (``f'(X)``, ``f''(X)``) or at ``c`` by the
interval tapes of :mod:`verify.bounds.compile`:

* mean value: ``f(x) ∈ f(c) + sum_j t_j f_j'(X)``;
* Taylor: ``f(x) ∈ f(c) + sum_j t_j f_j'(c) + Q``, ``Q = sum_{j<=k} w_jk
  [t_j t_k] f_jk''(X)`` with ``w_jj = 1/2``, ``w_jk = 1`` and
  ``[t_j^2] = [0, r_j^2]``, ``[t_j t_k] = [-r_j r_k, r_j r_k]``.

Both overestimate by O(width^2); the Taylor form's constant tends to that
of the exact second-order term (the natural enclosure of ``f''`` converges
to ``f''(c)``), the mean-value form's to a multiple of it.

:class:`ScalarObjective`
    ``phi = max_k f_k`` or ``max_k |f_k|``; each ``f_k(X)`` is enclosed by
    the intersection of the natural, mean-value and Taylor forms.

:class:`EigenObjective`
    ``phi = lambda_max(S(x))`` for a symmetric matrix function ``S``.  With
    ``A0``, ``B_j`` the float midpoints of the enclosures of ``S(c)`` and
    ``dS/dx_j(c)`` and ``Qm`` the midpoint of the Taylor term,

        S(x) = A0 + Qm + sum_j t_j B_j + R(x),   |R_ab| <= rho_ab,

    where ``rho`` is the entrywise smaller of the two bounds the expansions
    give for the same remainder.  Weyl's inequality and the convexity of
    ``t -> lambda_max(A0 + Qm + sum_j t_j B_j)`` (a maximum of linear
    functions) give

        lambda_max(S(x)) <= max_{t_j = +-r_j, j in V} lambda_max(A0 + Qm + sum_{j in V} t_j B_j)
                            + rho(P),   P = rho + sum_{j not in V} r_j |B_j|,

    ``V`` being the (at most ``vertex_limit``) variables of largest
    ``r_j ||B_j||`` in each box.  The vertex eigenvalues are verified on
    interval enclosures of the vertex matrices
    (:func:`verify.bounds.spectral.max_eig_upper`) and ``rho(P)`` is bounded
    by :func:`verify.bounds.spectral.nonnegative_norm_upper`.  Gershgorin on
    the natural enclosure ``S(X)`` is the alternative on large boxes.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds import spectral
from verify.bounds.compile import Jets, Tape, hessian_pairs
from verify.linalg import eigh

__all__ = ["BoxBounds", "EigenObjective", "ScalarObjective", "centre_radius"]


@dataclass(frozen=True)
class BoxBounds:
    """Bounds of an objective over a batch of N boxes (see the module docstring)."""

    upper: np.ndarray
    lower: np.ndarray
    value: np.ndarray
    sensitivity: np.ndarray


def centre_radius(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Float centres of the boxes and half-widths rounded up so that ``|x - c| <= r``."""
    c = 0.5 * lo + 0.5 * hi
    r = np.maximum(ia.up(hi - c), ia.up(c - lo))
    return c, np.where(hi > lo, r, 0.0)


def _sum(a: ia.Interval) -> ia.Interval:
    """Enclosure of the sum over the last axis."""
    lo, hi = a
    if lo.shape[-1] == 0:
        return np.zeros(lo.shape[:-1]), np.zeros(lo.shape[:-1])
    total = (lo[..., 0], hi[..., 0])
    for j in range(1, lo.shape[-1]):
        total = ia.add(total, (lo[..., j], hi[..., j]))
    return total


def _linear_range(r: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """Upper bound of ``sum_j r_j slope_..j`` for ``r`` (N, d), ``slope >= 0`` (N, K, d)."""
    r = r[:, None, :]
    # A zero half-width contributes nothing, even against an unbounded slope.
    terms = np.where(r == 0.0, 0.0, ia.up(r * slope))
    return _sum((terms, terms))[1]


def _taylor_term(r: np.ndarray, hessian: ia.Interval | None, k: int) -> ia.Interval:
    """Enclosure of ``sum_{j<=k} w_jk [t_j t_k] f_jk''(X)`` (module docstring), (N, K).

    Unbounded without a Hessian (an objective of ``order`` 1: mean-value form only).
    """
    if hessian is None:
        return np.full((r.shape[0], k), -np.inf), np.full((r.shape[0], k), np.inf)
    j, k = hessian_pairs(r.shape[1])
    rr = ia.up(r[:, j] * r[:, k])
    diagonal = j == k
    t_lo = np.where(diagonal, 0.0, -rr)
    t_hi = np.where(diagonal, 0.5 * rr, rr)  # halving is exact
    t_lo = np.where(rr == 0.0, 0.0, t_lo)[:, None, :]
    t_hi = np.where(rr == 0.0, 0.0, t_hi)[:, None, :]
    terms = ia.mul((t_lo, t_hi), hessian)
    # A zero weight times an unbounded second derivative contributes nothing.
    zero = (t_lo == 0.0) & (t_hi == 0.0)
    terms = (np.where(zero, 0.0, terms[0]), np.where(zero, 0.0, terms[1]))
    return _sum(terms)


def _finite(x: np.ndarray, fill: float) -> np.ndarray:
    return np.where(np.isnan(x), fill, x)


def _expansions(r: np.ndarray, at_centre: Jets, over_box: Jets):
    """Mean-value spread and Taylor terms shared by both objectives."""
    mean_value = _linear_range(r, ia.mag(over_box.gradient))
    linear = _linear_range(r, ia.mag(at_centre.gradient))
    quadratic = _taylor_term(r, over_box.hessian, over_box.value[0].shape[1])
    return mean_value, linear, quadratic


class ScalarObjective:
    """``max_k f_k(x)`` (or ``max_k |f_k(x)|`` with ``absolute=True``).

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        The functions f_k.
    variables : sequence of sympy.Symbol
        The box variables.
    absolute : bool
        Maximise the absolute values.
    """

    def __init__(self, exprs, variables, absolute: bool = False) -> None:
        self.tape = Tape(exprs, variables)
        self.absolute = absolute
        self.order = 2

    @classmethod
    def from_tape(cls, tape: Tape, absolute: bool = False, order: int = 2) -> ScalarObjective:
        """The objective of the outputs of a compiled tape (e.g. of a CasADi graph).

        ``order`` 1 drops the Taylor form (no Hessian jets): cheaper boxes, wider bounds.
        """
        objective = cls.__new__(cls)
        objective.tape = tape
        objective.absolute = absolute
        objective.order = order
        return objective

    @property
    def dim(self) -> int:
        """Number of variables."""
        return self.tape.dim

    def _select(self, enclosure: ia.Interval) -> ia.Interval:
        if self.absolute:
            return ia.mig(enclosure), ia.mag(enclosure)
        return enclosure

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> BoxBounds:
        """Bounds over the boxes ``[lo, hi]`` of shape (N, d)."""
        c, r = centre_radius(lo, hi)
        at_centre = self.tape.enclose(c, c, order=1)
        over_box = self.tape.enclose(lo, hi, order=self.order)
        mean_value, linear, quadratic = _expansions(r, at_centre, over_box)
        f_c = at_centre.value
        enclosure = ia.intersect(
            over_box.value, (ia.down(f_c[0] - mean_value), ia.up(f_c[1] + mean_value))
        )
        taylor = ia.add((ia.down(f_c[0] - linear), ia.up(f_c[1] + linear)), quadratic)
        enclosure = self._select(ia.intersect(enclosure, ia.sanitize(taylor)))
        value = ia.mid(f_c)
        if self.absolute:
            value = np.abs(value)
        slope = ia.mag(over_box.gradient)
        return BoxBounds(
            upper=_finite(enclosure[1], np.inf).max(axis=1),
            lower=_finite(self._select(f_c)[0], -np.inf).max(axis=1),
            value=_finite(value, -np.inf).max(axis=1),
            sensitivity=_finite(slope.max(axis=1), np.inf),
        )

    def values(self, x: np.ndarray) -> np.ndarray:
        """Float values of the objective at points ``x`` (N, d)."""
        v = self.tape.floats(x)
        if self.absolute:
            v = np.abs(v)
        return _finite(v, -np.inf).max(axis=1)

    def lower_at(self, x: np.ndarray) -> np.ndarray:
        """Certified lower bounds of the objective at points ``x`` (N, d)."""
        enclosure = self._select(self.tape.enclose(x, x).value)
        return _finite(enclosure[0], -np.inf).max(axis=1)

    def argmax_function(self, x: np.ndarray) -> np.ndarray:
        """Index k of the function attaining the maximum at each point."""
        v = self.tape.floats(x)
        if self.absolute:
            v = np.abs(v)
        return np.argmax(_finite(v, -np.inf), axis=1)


class EigenObjective:
    """``lambda_max(S(x))`` for a symmetric matrix function ``S``.

    Parameters
    ----------
    matrix : sympy.Matrix
        Symmetric n x n matrix; only its upper triangle is read (the lower
        one is taken to be its mirror image).
    variables : sequence of sympy.Symbol
        The box variables.
    vertex_limit : int
        At most this many variables per box get exact first-order treatment
        by vertex enumeration (2**vertex_limit eigenvalue problems per box).
    """

    def __init__(self, matrix: sp.MatrixBase, variables, vertex_limit: int = 4) -> None:
        rows, cols = np.triu_indices(matrix.shape[0])
        tape = Tape([matrix[i, j] for i, j in zip(rows, cols, strict=True)], variables)
        self._setup(tape, matrix.shape[0], vertex_limit, 2)

    def _setup(self, tape: Tape, n: int, vertex_limit: int, order: int) -> None:
        self.order = order
        self.shift_steps = 0
        self.n = n
        self.tape = tape
        self.m = min(vertex_limit, self.tape.dim)
        self._signs = np.array(list(product((-1.0, 1.0), repeat=self.m))).reshape(2**self.m, self.m)

    @classmethod
    def from_tape(cls, tape: Tape, n: int, vertex_limit: int = 4, order: int = 2) -> EigenObjective:
        """The objective of a tape whose outputs are the upper triangle of ``S``, row by row.

        ``order`` 1 drops the Taylor remainder (no Hessian jets): cheaper boxes, wider bounds.
        """
        if tape.n_outputs != n * (n + 1) // 2:
            raise ValueError(
                f"a tape of {tape.n_outputs} outputs is no upper triangle of {n} x {n}"
            )
        objective = cls.__new__(cls)
        objective._setup(tape, n, vertex_limit, order)
        return objective

    @property
    def dim(self) -> int:
        """Number of variables."""
        return self.tape.dim

    def _matrix(self, enclosure: ia.Interval) -> ia.Interval:
        return spectral.assemble(enclosure[0], self.n), spectral.assemble(enclosure[1], self.n)

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> BoxBounds:
        """Bounds over the boxes ``[lo, hi]`` of shape (N, d)."""
        n_boxes, d = lo.shape
        c, r = centre_radius(lo, hi)
        at_centre = self.tape.enclose(c, c, order=1)
        over_box = self.tape.enclose(lo, hi, order=self.order)
        quadratic = _taylor_term(r, over_box.hessian, over_box.value[0].shape[1])
        a0 = ia.mid(at_centre.value)  # (N, K)
        b = ia.mid(at_centre.gradient)  # (N, K, d)
        qm = ia.mid(quadratic)
        qm = np.where(np.isfinite(qm), qm, 0.0)  # an unbounded Taylor term is not used
        offset = ia.mag(ia.sub(at_centre.value, (a0, a0)))
        # Taylor: the B_j stand for the enclosed gradient at c, off by at most
        # sum_j r_j |dS_j(c) - B_j|; the quadratic term is off Qm by its radius.
        gradient_error = _linear_range(r, ia.mag(ia.sub(at_centre.gradient, (b, b))))
        rho_taylor = ia.up(ia.up(offset + gradient_error) + ia.mag(ia.sub(quadratic, (qm, qm))))
        rho_mean = _linear_range(r, ia.mag(ia.sub(over_box.gradient, (b, b))))
        rho_mean = ia.up(ia.up(offset + rho_mean) + np.abs(qm))
        rho = np.fmin(_finite(rho_taylor, np.inf), _finite(rho_mean, np.inf))
        weight = r * np.sqrt((b * b).sum(axis=1))
        chosen = np.argsort(-_finite(weight, np.inf), axis=1)[:, : self.m]  # (N, m)
        rest = np.ones((n_boxes, d), dtype=bool)
        np.put_along_axis(rest, chosen, False, axis=1)
        p = ia.up(rho + _linear_range(r * rest, np.abs(b)))
        base = (ia.down(a0 + qm), ia.up(a0 + qm))
        vertex = self._vertex_bound(base, b, r, chosen)
        centred = ia.up(vertex + spectral.nonnegative_norm_upper(spectral.assemble(p, self.n)))
        natural = spectral.gershgorin_upper(self._matrix(over_box.value))
        upper = np.fmin(_finite(centred, np.inf), _finite(natural, np.inf))
        lower, value = self._centre_values(at_centre.value)
        if self.shift_steps:
            mean_value = _linear_range(r, ia.mag(over_box.gradient))
            linear = _linear_range(r, ia.mag(at_centre.gradient))
            f_c = at_centre.value
            entries = ia.intersect(
                over_box.value, (ia.down(f_c[0] - mean_value), ia.up(f_c[1] + mean_value))
            )
            taylor = ia.add((ia.down(f_c[0] - linear), ia.up(f_c[1] + linear)), quadratic)
            entries = ia.intersect(entries, ia.sanitize(taylor))
            upper = self._shifted(self._matrix(entries), lower, upper)
        slope = ia.mag(over_box.gradient)
        sensitivity = _finite(np.sqrt((slope * slope).sum(axis=1)), np.inf)
        return BoxBounds(upper=upper, lower=lower, value=value, sensitivity=sensitivity)

    def _shifted(self, matrix: ia.Interval, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """``upper`` lowered by bisection on ``mu``: ``mu I - S`` proved positive definite.

        For every symmetric member of the entrywise enclosure ``matrix`` of
        ``S(X)``, a positive definite ``mu I - S`` means ``lambda_max(S) < mu``
        (interval LDL^T, :func:`verify.bounds.spectral.is_positive_definite`).
        The test is invariant under the scaling of the rows and columns that
        Weyl's norm bound is not: a wide entry of a large diagonal block does
        not blur the smallest eigenvalue, which the vertex form's remainder
        norm does.
        """
        finite = np.isfinite(lower) & np.isfinite(upper)
        low = np.where(finite, lower, 0.0)
        high = np.where(finite, upper, 0.0)
        best = upper.copy()
        eye = np.arange(self.n)
        for _ in range(self.shift_steps):
            mu = 0.5 * low + 0.5 * high
            shifted_lo, shifted_hi = -matrix[1], -matrix[0]
            shifted_lo[:, eye, eye] = ia.down(mu[:, None] - matrix[1][:, eye, eye])
            shifted_hi[:, eye, eye] = ia.up(mu[:, None] - matrix[0][:, eye, eye])
            proved = finite & spectral.is_positive_definite((shifted_lo, shifted_hi))
            best = np.where(proved, np.fmin(best, mu), best)
            high = np.where(proved, mu, high)
            low = np.where(proved, low, mu)
        return best

    def _vertex_bound(self, base: ia.Interval, b, r, chosen) -> np.ndarray:
        n_boxes = base[0].shape[0]
        if self.m == 0:
            return spectral.max_eig_upper(self._matrix(base))
        n_vertices = self._signs.shape[0]
        steps = np.zeros((n_boxes, n_vertices, b.shape[2]))
        rows = np.arange(n_boxes)[:, None, None]
        verts = np.arange(n_vertices)[None, :, None]
        r_chosen = np.take_along_axis(r, chosen, axis=1)
        steps[rows, verts, chosen[:, None, :]] = self._signs[None, :, :] * r_chosen[:, None, :]
        shape = (n_boxes, n_vertices, base[0].shape[1])
        acc_lo = np.broadcast_to(base[0][:, None, :], shape)
        acc_hi = np.broadcast_to(base[1][:, None, :], shape)
        for j in np.unique(chosen):
            term = steps[:, :, j, None] * b[:, None, :, j]
            acc_lo = ia.down(acc_lo + ia.down(term))
            acc_hi = ia.up(acc_hi + ia.up(term))
        tops = spectral.max_eig_upper(self._matrix((acc_lo, acc_hi)))  # (N, vertices)
        return tops.max(axis=1)

    def _centre_values(self, s_c: ia.Interval):
        matrices = self._matrix(s_c)
        centre = ia.mid(matrices)
        finite = np.isfinite(centre).all(axis=(1, 2))
        with np.errstate(all="ignore"):
            eigenvalues, vectors = eigh(np.where(finite[:, None, None], centre, 0.0))
        lower = spectral.rayleigh_lower(matrices, vectors[:, :, -1])
        lower = np.where(finite, lower, -np.inf)
        value = np.where(finite, eigenvalues[:, -1], -np.inf)
        return lower, value

    def values(self, x: np.ndarray) -> np.ndarray:
        """Float values of lambda_max at points ``x`` (N, d)."""
        matrices = spectral.assemble(self.tape.floats(x), self.n)
        finite = np.isfinite(matrices).all(axis=(1, 2))
        with np.errstate(all="ignore"):
            safe = np.where(finite[:, None, None], matrices, 0.0)
            top = eigh(safe, vectors=False)[0][:, -1]
        return np.where(finite, top, -np.inf)

    def lower_at(self, x: np.ndarray) -> np.ndarray:
        """Certified lower bounds of lambda_max at points ``x`` (N, d)."""
        return self._centre_values(self.tape.enclose(x, x).value)[0]
