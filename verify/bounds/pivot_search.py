"""The branch-and-bound objectives of beta1 and beta2 on the articulated-body pivots.

:mod:`verify.bounds.inertia` proves, for a box of joints and a level, that
``M - beta I`` is positive definite (every pivot of the reverse LDL^T
recursion positive) or that ``t I - M`` is (every pivot of ``M - t I``
negative).  This module turns those proofs into what the branch and bound
of :func:`verify.bounds.problem.solve` asks of an objective: for a batch of
boxes, a certified bound, a value reached at the centre and the variable to
split.

* A box's bound is the best level proved by :data:`SEARCH_STEPS` bisection
  steps on a logarithmic scale between a floor (the armature floor of beta1,
  or the box's centre value of beta2) and the centre's value (resp. the
  envelope's ceiling), :func:`_search`, shared by both objectives; a level
  refused leaves the bound at the last level proved, so the bound is sound
  whatever the number of steps.
* The box is split along the joint whose narrowing most changes the
  pivots (:meth:`_PivotSearch._sensitivity`), not the widest.
* The whole envelope gets a certified ceiling of ``lambda_max`` first
  (:func:`eigenvalue_ceiling`), which caps beta2's search and its result.

The levels tried are computed from basic operations only
(:func:`verify.bounds.elementary.exp`), so the bounds are the same on every
processor.  What was measured, chosen and tried (steps, depths, costs) is in
:mod:`verify.bounds.inertia`.
"""

from __future__ import annotations

import numpy as np

from verify.bounds import elementary
from verify.bounds.inertia import ArticulatedChain
from verify.bounds.objective import BoxBounds, centre_radius

__all__ = [
    "CEILING_STEPS",
    "SEARCH_STEPS",
    "CeilingObjective",
    "PivotObjective",
    "eigenvalue_ceiling",
]


SEARCH_STEPS = 10
"""Bisection steps of a box's ``beta`` (or ``t``), on a logarithmic scale (see
:class:`PivotObjective`)."""

SEARCH_EXPONENT = 20.0
"""``beta`` is searched from ``2^-21`` of the way above the floor to ``2^-21`` below the
centre's value (``t`` from ``2^-21`` above the centre's value to ``2^-21`` below the
ceiling)."""

CEILING_STEPS = 40
"""Bisection steps of the envelope's ceiling of ``lambda_max`` (:func:`eigenvalue_ceiling`;
a multiple of 4)."""

_DOUBLINGS = 64
"""At most this many doublings of a trial ``t`` before the ceiling is given up."""
_LN2 = 0.6931471805599453  # the double nearest ln 2


def _search(
    floor: np.ndarray, ceiling: np.ndarray, proves, upward: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The bisection of :data:`SEARCH_STEPS` steps shared by beta1 and beta2, per box.

    Levels ``floor + (ceiling - floor) t(s)`` (:func:`_fraction`) are tried; ``upward``
    (beta1) keeps the largest proved level, starting from ``floor``, and moves up when one
    is proved; otherwise (beta2) the smallest, from ``ceiling``, moving down.  Returns the
    best proved level and the closest level refused beyond it (``+-inf`` where none was).
    """
    low = np.full(floor.shape, -SEARCH_EXPONENT)
    high = np.full(floor.shape, SEARCH_EXPONENT)
    best = (floor if upward else ceiling).copy()
    refused = np.full(floor.shape, np.inf if upward else -np.inf)
    for _ in range(SEARCH_STEPS):
        s = 0.5 * low + 0.5 * high
        level = floor + (ceiling - floor) * _fraction(s)
        proved = proves(level) & ((level > best) if upward else (level < best))
        closer = np.minimum(refused, level) if upward else np.maximum(refused, level)
        refused = np.where(proved, refused, closer)
        best = np.where(proved, level, best)
        # proved: the next level lies beyond it; refused: between the best and it
        low, high = (
            (np.where(proved, s, low), np.where(proved, high, s))
            if upward
            else (np.where(proved, low, s), np.where(proved, s, high))
        )
    return best, refused


def _fraction(s: np.ndarray) -> np.ndarray:
    """``t(u) = 1 - 2^(-u-1)`` for ``u >= 0``, ``2^(u-1)`` below: in (0, 1), logarithmic."""
    # exp from basic operations: the levels tried, hence the bounds, the same on every processor
    return np.where(s >= 0.0, 1.0 - _exp2(-s - 1.0), _exp2(s - 1.0))


def _exp2(s: np.ndarray) -> np.ndarray:
    return elementary.exp(s * _LN2)


def eigenvalue_ceiling(
    chain: ArticulatedChain, q_lo: np.ndarray, q_hi: np.ndarray, start: float
) -> float | None:
    """A certified upper bound of ``lambda_max(M(q))`` over one box ``[q_lo, q_hi]`` (n,).

    The smallest ``t`` proved by :meth:`ArticulatedChain.proves_above`,
    found by doubling ``start`` (a positive guess, e.g. the value at the
    centre) until one is proved, then :data:`CEILING_STEPS` bisections of
    ``[high / 2, high]``, four at a time: every point that four bisections
    of the bracket may test (15 middles of nested brackets, computed as the
    bisection computes them) in one batch, then the four replayed on those
    results, so the ceiling is bit for bit that of one bisection at a time
    (the test need not be monotone in ``t`` at the last bits; one batch of
    15 costs about one box).  None when no ``t`` below ``2^64 start`` is
    proved.
    """
    lo, hi = q_lo[None, :], q_hi[None, :]

    def proved(t: np.ndarray) -> np.ndarray:
        count = t.size
        return chain.proves_above(np.repeat(lo, count, 0), np.repeat(hi, count, 0), t)

    high = float(start)
    for _ in range(_DOUBLINGS):
        if proved(np.array([high]))[0]:
            break
        high *= 2.0
    else:
        return None
    low = 0.5 * high
    for _ in range(CEILING_STEPS // 4):
        levels = [low] + [0.0] * 15 + [high]
        for size in (16, 8, 4, 2):  # each bracket's middle as the bisection computes it
            for first in range(0, 16, size):
                levels[first + size // 2] = 0.5 * levels[first] + 0.5 * levels[first + size]
        ok = proved(np.array(levels[1:16]))
        below, above = 0, 16
        for _ in range(4):  # the four bisections, replayed on the points tested
            middle = (below + above) // 2
            below, above = (below, middle) if ok[middle - 1] else (middle, above)
        low, high = float(levels[below]), float(levels[above])
    return high


class _PivotSearch:
    """What both pivot objectives share: box variables, box bounds, sensitivity, point values.

    Subclasses say which pivots prove a level (:meth:`_margins`: positive
    entries are proved) and what the boxes' proved levels bound
    (:meth:`_proved_upper`).
    """

    def __init__(self, chain: ArticulatedChain, eigen, joints) -> None:
        self.chain = chain
        self.eigen = eigen
        self.joints = np.asarray(joints, dtype=int)

    @property
    def dim(self) -> int:
        """Number of variables."""
        return self.eigen.dim

    def _joint_boxes(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q_lo = np.zeros((lo.shape[0], self.chain.n))
        q_hi = np.zeros((lo.shape[0], self.chain.n))
        q_lo[:, self.joints] = lo
        q_hi[:, self.joints] = hi
        return q_lo, q_hi

    def _margins(self, q_lo: np.ndarray, q_hi: np.ndarray, level: np.ndarray) -> np.ndarray:
        """Per pivot (tip first) and box, a number that is positive where the pivot is proved."""
        raise NotImplementedError

    def _proved_upper(
        self, q_lo: np.ndarray, q_hi: np.ndarray, value: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Certified upper bounds of the objective over the joint boxes, by :func:`_search`.

        ``value`` is the objective's float value at each box's centre; also
        returns the levels refused closest to the ones proved.
        """
        raise NotImplementedError

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> BoxBounds:
        """Bounds over the boxes ``[lo, hi]`` of shape (N, d)."""
        c, _ = centre_radius(lo, hi)
        lower, value = self.eigen.lower_at(c), self.eigen.values(c)
        upper, refused = self._proved_upper(*self._joint_boxes(lo, hi), value)
        return BoxBounds(
            upper=upper,
            lower=lower,
            value=value,
            sensitivity=self._sensitivity(lo, hi, refused),
        )

    def _sensitivity(self, lo: np.ndarray, hi: np.ndarray, refused: np.ndarray) -> np.ndarray:
        """What each variable's width costs the first pivot that failed, per unit width.

        At the level refused closest to the one proved (finite where a test
        failed), the recursion is run again with each variable in turn held
        at its centre (one batch of N d boxes); the rise of the failing
        pivot's margin over its width is the variable's weight.  Boxes where
        every test passed weigh their variables alike.
        """
        count, d = lo.shape
        sensitivity = np.ones((count, d))
        failing = np.flatnonzero(np.isfinite(refused))
        if failing.size == 0 or d == 0:
            return sensitivity
        lo_f, hi_f, level = lo[failing], hi[failing], refused[failing]
        q_lo, q_hi = self._joint_boxes(lo_f, hi_f)
        lowest = self._margins(q_lo, q_hi, level)  # (n, F), tip first
        step = np.argmax(~(lowest > 0.0), axis=0)  # the first pivot not proved
        rows = np.arange(failing.size)
        base = lowest[step, rows]
        held_lo = np.repeat(lo_f[:, None, :], d, axis=1)
        held_hi = np.repeat(hi_f[:, None, :], d, axis=1)
        centre = 0.5 * lo_f + 0.5 * hi_f
        index = np.arange(d)
        held_lo[:, index, index] = centre
        held_hi[:, index, index] = centre
        q_lo, q_hi = self._joint_boxes(held_lo.reshape(-1, d), held_hi.reshape(-1, d))
        held = self._margins(q_lo, q_hi, np.repeat(level, d))
        held_lowest = held.reshape(len(held), failing.size, d)
        rise = held_lowest[step, rows, :] - base[:, None]
        rise = np.where(np.isfinite(rise), np.maximum(rise, 0.0), 0.0)
        width = hi_f - lo_f
        weight = np.where(width > 0.0, rise / np.where(width > 0.0, width, 1.0), 0.0)
        sensitivity[failing] = weight + 1e-9 * (weight.max(axis=1, keepdims=True) + 1e-300)
        return sensitivity

    def values(self, x: np.ndarray) -> np.ndarray:
        """Float values of the objective at points ``x`` (N, d)."""
        return self.eigen.values(x)

    def lower_at(self, x: np.ndarray) -> np.ndarray:
        """Certified lower bounds of the objective at points ``x`` (N, d)."""
        return self.eigen.lower_at(x)


class PivotObjective(_PivotSearch):
    """``phi(x) = -lambda_min(M(x))`` with box bounds from the pivot recursion.

    Point values and certified point bounds are those of the eigenvalue
    objective of ``-M`` (``eigen``, an :class:`verify.bounds.objective.EigenObjective`
    on the same box variables).  A box's upper bound is ``-beta`` for the
    largest ``beta`` proved by :meth:`ArticulatedChain.proves`, searched as
    ``beta = floor + (lambda_c - floor) t(u)`` with ``lambda_c`` the float
    ``lambda_min`` at the box's centre, ``t(u) = 1 - 2^(-u-1)`` for ``u >= 0``
    and ``2^(u-1)`` below, ``u`` bisected in ``[-20, 20]``
    (:data:`SEARCH_STEPS` tests): both the deficit below the centre value and
    a small proved fraction of it are found to within a factor ``2^(40/1024)``.
    ``floor`` is a certified lower bound of ``lambda_min`` on the whole
    envelope (the armature floor), returned where nothing larger is proved.

    Parameters
    ----------
    chain : ArticulatedChain
    eigen : EigenObjective
        ``lambda_max(-M(x))`` on the box variables.
    joints : sequence of int
        The chain joint of each box variable; the other joints are held at 0
        (``M`` does not depend on them).
    floor : float
    """

    def __init__(self, chain: ArticulatedChain, eigen, joints, floor: float) -> None:
        super().__init__(chain, eigen, joints)
        self.floor = float(floor)

    def _margins(self, q_lo, q_hi, level):
        return np.array([p[0] for p in self.chain.pivots(q_lo, q_hi, level)])

    def _proved_upper(self, q_lo, q_hi, value):
        """``-beta``, ``beta`` searched up from the floor to the centre's ``lambda_min = -value``.

        The levels refused are the smallest ``beta`` not proved (``inf`` where every test passed).
        """
        floor = np.full(q_lo.shape[0], self.floor)
        centre = -value
        ceiling = np.where(np.isfinite(centre), np.maximum(centre, floor), floor)
        possible = np.ones((q_lo.shape[0], self.chain.n), dtype=bool)

        def proves(beta: np.ndarray) -> np.ndarray:
            proved, failed = self.chain.attempt(q_lo, q_hi, beta, possible)
            # every later level lies above a proved one, where (the pivots decreasing in
            # beta) a depth that failed here fails again: it is not tried (verify.bounds.inertia,
            # "Cost")
            possible[proved[:, None] & failed] = False
            return proved

        minimum, refused = _search(floor, ceiling, proves, True)
        return -minimum, refused


class CeilingObjective(_PivotSearch):
    """``phi(x) = lambda_max(M(x))`` with box bounds from the pivots of ``M - t I``.

    Point values and certified point bounds are those of the eigenvalue
    objective of ``M`` (``eigen``).  A box's upper bound is the smallest
    ``t`` proved by :meth:`ArticulatedChain.proves_above`, searched as ``t =
    lambda_c + (ceiling - lambda_c) t(u)`` (``lambda_c`` the float
    ``lambda_max`` at the box's centre, ``t(u)`` as in
    :class:`PivotObjective`, :data:`SEARCH_STEPS` tests): the excess over the
    centre value is found to within a factor ``2^(40/1024)``.  ``ceiling`` is
    a certified upper bound of ``lambda_max`` on the whole envelope
    (:func:`eigenvalue_ceiling`), returned where nothing smaller is proved.

    Parameters
    ----------
    chain : ArticulatedChain
    eigen : EigenObjective
        ``lambda_max(M(x))`` on the box variables.
    joints : sequence of int
        The chain joint of each box variable; the other joints are held at 0.
    ceiling : float
    """

    def __init__(self, chain: ArticulatedChain, eigen, joints, ceiling: float) -> None:
        super().__init__(chain, eigen, joints)
        self.ceiling = float(ceiling)

    def _margins(self, q_lo, q_hi, level):
        return np.array([-p[1] for p in self.chain.pivots_above(q_lo, q_hi, level)])

    def _proved_upper(self, q_lo, q_hi, value):
        """``t`` searched down from the ceiling to the centre's ``lambda_max = value``.

        The levels refused are the largest ``t`` not proved (``-inf`` where every test passed).
        """
        ceiling = np.full(q_lo.shape[0], self.ceiling)
        floor = np.where(np.isfinite(value), np.minimum(value, ceiling), ceiling)
        return _search(floor, ceiling, lambda t: self.chain.proves_above(q_lo, q_hi, t), False)
