"""Certified bounds of lambda_min(M) and lambda_max(M) by the articulated-body (reverse LDL^T)
recursion.

Why this recursion
------------------
For a serial chain with armatures ``a_i``, the articulated-body algorithm
run from the tip is Gaussian elimination of ``M`` from its last row (the
Schur complements of the trailing joints): with ``I^A_i`` the articulated
inertia of body ``i`` in its own frame (its own spatial inertia ``I_i`` plus
what its child passes on), ``s_i`` its joint's unit motion,

    D_i = s_i^T I^A_i s_i + a_i,   U_i = I^A_i s_i,
    I^A_{i-1} = I_{i-1} + X_i^T (I^A_i - U_i U_i^T / D_i) X_i,

the ``D_i`` are the pivots of the reverse LDL^T factorisation of ``M``
(Featherstone, Rigid Body Dynamics Algorithms, Sec. 6.2 and 7.3).  With
armatures ``a_i - beta`` it factorises ``M - beta I``, which is positive
definite exactly when every pivot is positive.  So ``lambda_min(M(q)) >
beta`` on a box once an interval evaluation of the recursion over the box
has positive lower ends of all its pivots (every member's pivots lie in the
interval pivots), and a box's bound is the largest ``beta`` so proved, by
bisection (:class:`verify.bounds.pivot_search.PivotObjective`).

How it encloses
---------------
Each step reads one joint: ``X_i`` is the fixed URDF origin (exact data
enclosed) times the rotation by ``q_i`` about a coordinate axis.  The
rotated entries are harmonic in ``q_i`` (``a0 + a1 cos phi + a2 sin phi``,
``phi = q_i`` or ``2 q_i``), each enclosed by its exact range for the
midpoint coefficients plus the coefficients' radii (:mod:`verify.bounds.harmonic`),
so a point matrix rotated over an interval angle loses nothing but rounding.
The rank-one update uses forms without repeated operands where it matters
(``I^A_pp (a - beta) / D``, increasing in both operands).  At points the
pivots are Pinocchio's to 1e-12 (tests/bounds/test_inertia.py); the wrist
pivots, which decide lambda_min, stay exact over wide boxes, because the
small wrist inertias are never differences of large shoulder numbers.

Dropping
--------
What bounds the plain recursion is the arm: over a box, the articulated
inertia of the shoulder and elbow bodies is the sum of large, wrapped
terms, and their pivots (true range 0.36-0.81 kg m^2 on the UR5 over a box
of half-width 0.3 rad in every joint) are enclosed as [-0.29, 2.06].  Any
matrix below ``I^A_i - U U^T / D`` in the Loewner order may be passed on
instead (the reduced quadratic form only decreases, so its positivity still
proves the original's).  Writing ``I^A_i = I_i + Delta`` (the body plus what
its child passes), ``I^A_i - U U^T / D = (I_i - U0 U0^T / D0) + Delta'`` with
``U0 = I_i s_i``, ``D0 = s_i^T I_i s_i + a_i``: the first part is positive
semidefinite for a physical body, so the *dropping* recursion passes on
``Delta' = Delta - g (l0 dU^T + dU l0^T - dD l0 l0^T) - dU dU^T / D`` alone
(``l0 = U0 / D0`` and ``D0`` constants of the body, ``dU = Delta s_i``, ``dD
= D - D0``, ``g = D0 / D``): no wrapping from the arm's large terms, at the
price of the coupling the dropped parts carried.

The identity holds at every joint whatever its child passed, so each joint
may choose: the recursion of *depth* ``m`` drops at the last ``m`` joints
(the wrist) and eliminates exactly above them, and a box is proved when any
depth ``0 .. n - 1`` proves it (depth 0 is the plain recursion, ``n - 1``
the fully dropping one).  Dropping at the wrist stops the wrist's
coupling, whose interval enclosure grows with every rotation it is carried
through, from reaching the shoulder; the shoulder's own bodies, eliminated
exactly, keep their pivots large.  Measured (ratio of the proved ``beta`` to
``lambda_min`` at the centre, three random boxes, every joint widened by the
half-width; depths 0 and ``n - 1`` only / all depths): UR5 0.96-1.0 /
0.98-1.0 at 0.1 rad, 0.17-0.22 / 0.6-0.9 at 0.3 rad (best depth 2), 0.07 /
0.26-0.43 at 1 rad (depth 4); Panda 0.005-0.05 / 0.08-0.53 at 0.02 rad
(depths 2-3), 0.003-0.007 / 0.03-0.14 at 0.05 rad; the PUMA with its motor
inertias 1.0 at 1 rad at every depth.  The Panda stays hard: its
lambda_min (0.0035-0.0049) is a third of its wrist bodies' own axial
inertias, so dropping their coupling leaves little, and the plain recursion
wraps in the arm.

Tried and not kept: passing on, after each transfer, one point matrix below
every member (the centre minus the diagonal majorant ``sum_j R_ij w_j /
w_i`` of the radius, any positive weights): on the UR5 at 0.1 rad the
transferred forearm matrix has radii as large as its diagonal (0.5 against
0.11 kg m^2), and the shoulder pivot went to -1 .. -5; and enclosing the
transfer ``X R(q) A R(q)^T X^T`` as one trigonometric polynomial of ``q``
(cancellations across entries kept) changed the proved ratios by under
0.01 at twice the cost: the loss is in the elimination's interval rank-one
updates, not in a single rotation.

Not built for ``lambda_min``: the preconditioned test (a box's interval M
congruent to the inverse Cholesky factor of its midpoint, then an interval
Cholesky test, Sylvester's law of inertia).  It needs an entrywise
enclosure of M first, and the issue's Pinocchio measure of its spread (0.84
on the UR5 at half-width 0.1 rad, against the 4 % the recursion loses there)
made it the weaker start; for ``lambda_max`` it was built and measured
(below), on the graph of M in base coordinates that :mod:`verify.model.chain`
built then.

The largest eigenvalue
----------------------
The same recursion with armatures ``a_i - t`` factorises ``M - t I``, which
is negative definite, i.e. ``t I - M`` positive definite and ``lambda_max(M)
< t``, exactly when every pivot is negative (Sylvester's law of inertia; the
elimination is Gaussian elimination of ``M - t I`` whatever the sign of its
pivots, and the rank-one update's forms stay enclosures where ``D < 0``).
So ``beta2`` gets box bounds from :meth:`ArticulatedChain.proves_above`, ``t``
by bisection (:class:`verify.bounds.pivot_search.CeilingObjective`), and the
whole envelope a certified ceiling the same way
(:func:`verify.bounds.pivot_search.eigenvalue_ceiling`).  No dropping is needed or
used: for ``t`` near ``lambda_max`` the wrist pivots are about ``-t``, so the
rank-one updates ``U U^T / |D|`` of the wrist are small and the elimination
passes on little more than the composite inertia; bodies need not be
physical.

Chosen by measurement against the alternatives the issue names (upper bound
proved by bisection on ``t`` at 40 steps; the box centred at the best of
20,000 samples; half-width in every joint / the shoulder and elbow at 0.05
and the three wrist joints at the half-width given):

======================  ========  =======  =======  =========  =========
PUMA-6 (sampled 5.556)  all 0.05  all 0.2  all 0.8  wrist 0.8  wrist 3.2
======================  ========  =======  =======  =========  =========
pivots of M - t I       5.5582    5.5719   5.6567   5.5619     5.5657
interval LDL^T of M(X)  5.5664    5.7516   27.449   5.9616     -
preconditioned LDL^T    5.5664    5.7516   27.462   5.9616     -
preconditioned Gersh.   5.5705    5.8307   37.807   6.1424     -
tape (Taylor, shift)    5.5664    5.7517   27.45    5.9621     6.4939
======================  ========  =======  =======  =========  =========

On the UR5 (sampled 4.286) the same columns read 4.2896, 4.3198, 5.0828,
4.359 for the pivots against 4.303, 8.15, 260.8, 8.00 for the tape, and
4.303, 8.15, 260.8, 8.00 for the (preconditioned or not) interval LDL^T of
the entrywise enclosure ``M(X)`` of the CasADi graph (the preconditioner
``P = L^-1`` of ``t I - mid M(X)``, computed in floats, any nonsingular ``P``
being sound).  Preconditioning changes nothing: what the entrywise enclosure
loses is the wrapping of the CRBA graph in base coordinates (every shoulder
entry reads every wrist angle), which no congruence of ``M(X)`` recovers;
the recursion reads one joint per step, and the entries that decide
``lambda_max`` (the shoulder's composite inertia) stay sharp over wide
wrist boxes, where ``lambda_max`` hardly varies and which the branch and bound
must otherwise cover with small boxes.  Only on small boxes of the Panda is
the tape sharper (half-width 0.01: 3.864 against 3.943, sampled 3.858);
taking the smaller of both bounds per box changed no gap at the default
budget (UR5 0.126, Panda 0.594: the budget ends among wide boxes), at 1.7x
the time, so the tape's bound is not computed.  These comparisons were
measured on that base-coordinate graph; the chain's graph is now built in the
bodies' own frames (:mod:`verify.model.chain`), whose entrywise enclosures
are far sharper (the UR5's widest entry of M over a box of half-width 0.8:
473 -> 13.3, true spread 2.92), and they have not been measured again: the
pivots still decide beta1 and beta2 of every bundled URDF arm.

``M`` is ``2 pi`` periodic in every revolute joint, so the search is cut
to one period of a wider range (the UR5's ``+-2 pi``, the PUMA's wrist
``+-4.64``; :func:`verify.bounds.graph_problems.one_period`, for every
constant): beta2's UR5 gap 0.224 -> 0.126 at the default budget.  What
bounds the rest (UR5, Panda): the last two pivots of ``M - t I`` for ``t``
near ``lambda_max`` are small differences (their product with the others is
``det(M - t I)``), and over a box they are
enclosed from the wrapped composite inertia of the whole arm, which varies
truly over wide shoulder and elbow boxes (the UR5's yaw inertia ``M_11``
with ``q2``, the Panda's nearly double top eigenvalue, 3.27 and 3.86): the
Panda's pivots lose 2 % at a half-width of 0.01 rad.  Ten search steps
instead of seven gave 0.115 on the UR5 (they are the default now, see
"Cost");
bisecting the widest variable instead of the pivots' sensitivity 0.224.

Cost
----
A box's bound is :data:`verify.bounds.pivot_search.SEARCH_STEPS` tests of a
level, each the recursion at every depth for ``lambda_min``; what the tests share is computed once
(each box's arithmetic is its own, so a subset of boxes is exact):

- a box stops at its first pivot not proved: nothing after it is computed
  (before, its later matrices were carried as infinite, and ``0 * inf``
  sent every interval product to its slow path);
- depth ``m + 1`` shares its first ``m`` dropping steps with depth ``m``:
  the dropping prefix advances one joint per depth, on the boxes still
  open, and a box whose prefix fails is done with every deeper depth;
- the origin transform ``T`` is sparse (6 to 17 nonzero entries of 36 on
  the bundled arms, all but a few of them exact floats): ``T A T^T`` sums
  only the nonzero terms, a point factor by two products (the skipped terms
  were exact zeros, whose outward rounding only widened: every pivot is
  inside the previous code's, tighter by at most ``3e-11`` relative on 400
  random boxes of each arm, and :meth:`ArticulatedChain.proves` the same);
- :func:`verify.bounds.harmonic.harmonic` takes ``sin`` and ``cos`` of an
  angle and of its two ends from one evaluation each
  (:func:`verify.bounds.interval.sin_cos`, the same bits);
- the envelope's ceiling (:func:`verify.bounds.pivot_search.eigenvalue_ceiling`,
  one box) tests the 15 points four bisections may reach in one batch and replays the four: the
  same ceiling, beta2's setup 1.8 -> 1.0 CPU s;
- within a box's search, a depth that failed at a level where another depth
  proved it is not tried again (every later level lies above a proved one,
  and the exact pivots decrease in ``beta``).  Counted over the branch and
  bound at the default budget, only depth ``n - 2`` proved boxes of the UR5
  and the Panda and only depth 0 those of the PUMA, while depths 0 to ``n -
  3`` made three quarters of the joint steps; the certified numbers at the
  default budget are bit for bit those of trying every depth at every level.

Measured on the bundled arms at the default budget (``benchmarks/README.md``):
at seven steps the same intervals as before in 4.2-7.4x less CPU time for
beta1 (the Panda's 5,103 boxes 67.9 -> 9.2 CPU s) and 1.3-2.3x for beta2
(one recursion, no depths to share, and a fixed setup); the time saved
buys ten search steps (seven before): beta1's UR5 gap 0.595 -> 0.536,
beta2's 0.126 -> 0.115, the Panda's beta2 0.594 -> 0.571; fourteen steps
gave 0.535 and 0.112 for 1.1x more.  Tried and not kept: dropping at any
subset of the joints, not only at the last ``m`` (every one of the 32
subsets of the UR5 on 60 random boxes of half-width 0.3 and 0.15 rad, the
64 of the Panda on 40 of 0.05 rad, each ``beta`` bisected to ``2^-14``): no
subset proved more than the best suffix; the sensitivity taken from the
pivots of depth ``n - 2`` (the one that proves the UR5's and the Panda's
boxes) instead of depth 0: the UR5's beta1 gap 0.687 against 0.536.
Not built: starting a child box's search from its parent's proved
``beta`` (valid, the child lying inside the parent): the branch and bound
hands an objective its boxes alone, so it needs a hook in
:mod:`verify.bounds.branch`; with the search precision already beyond what
bounds the gaps (fourteen steps against ten above), it would buy little.

Scope
-----
Revolute joints about a coordinate axis (``+-x``, ``+-y``, ``+-z``, which
every bundled URDF arm has after the URDF reader) with bodies of fixed
parameters, for ``lambda_min`` proved physical by the caller (the armature
floor of :mod:`verify.bounds.graph_problems`); any other chain gets ``None`` from
:meth:`ArticulatedChain.from_chain` and keeps the eigenvalue formulation.
Joints ``M`` does not depend on (structurally, by the graph) are held at 0:
the pivots are functions of ``M`` alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds.harmonic import rotate

__all__ = ["ArticulatedChain"]

Interval = ia.Interval


def _point(value: sp.Expr) -> tuple[float, float]:
    from verify.bounds.graph_problems import enclosure

    return enclosure(sp.sympify(value))


def _enclose_matrix(matrix: sp.Matrix) -> Interval:
    rows, cols = matrix.shape
    lo, hi = np.zeros((rows, cols)), np.zeros((rows, cols))
    for i in range(rows):
        for j in range(cols):
            lo[i, j], hi[i, j] = _point(matrix[i, j])
    return lo, hi


def _numbers(joint) -> list[sp.Expr]:
    body = joint.body
    return [body.mass, *body.first_moment, *body.inertia, joint.armature, *joint.axis]


def _skew(v: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _rows(matrix: Interval) -> tuple[tuple[tuple[int, float, float], ...], ...]:
    """The nonzero entries ``(k, lo, hi)`` of each row of a constant interval matrix."""
    lo, hi = matrix
    return tuple(
        tuple(
            (k, float(lo[i, k]), float(hi[i, k]))
            for k in range(lo.shape[1])
            if lo[i, k] != 0.0 or hi[i, k] != 0.0
        )
        for i in range(lo.shape[0])
    )


def _term(entry: tuple[int, float, float], rows: Interval) -> Interval:
    """``T_ik`` times row ``k`` of a batch of interval matrices, rounded outward."""
    k, t_lo, t_hi = entry
    lo, hi = rows[0][:, k, :], rows[1][:, k, :]
    if t_lo == t_hi:  # a point factor: two products, already ordered by its sign
        low, high = (t_lo * lo, t_lo * hi) if t_lo > 0.0 else (t_lo * hi, t_lo * lo)
        return ia.down(low), ia.up(high)
    return ia.mul((t_lo, t_hi), (lo, hi))


def _left(rows: tuple[tuple[tuple[int, float, float], ...], ...], a: Interval) -> Interval:
    """``T a`` for a constant ``T`` given by its nonzero entries (:func:`_rows`), ``a`` (N, 6, 6).

    The exact zeros of ``T`` contribute exact zeros, so only the nonzero
    terms are summed (outward rounded, in the order of ``k``).
    """
    out_lo, out_hi = np.empty_like(a[0]), np.empty_like(a[1])
    for i, row in enumerate(rows):
        total = _term(row[0], a)
        for entry in row[1:]:
            total = ia.add(total, _term(entry, a))
        out_lo[:, i, :], out_hi[:, i, :] = total
    return out_lo, out_hi


def _transpose(a: Interval) -> Interval:
    return np.swapaxes(a[0], -1, -2), np.swapaxes(a[1], -1, -2)


@dataclass(frozen=True)
class _Link:
    """One joint and its body: everything in the joint's (moving) frame."""

    axis: int  # 0, 1, 2: the coordinate axis of the rotation
    sign: float  # +1 or -1: the axis' direction
    transform: Interval  # (6, 6) force transform of the fixed origin: joint frame -> parent
    rows: tuple  # the transform's nonzero entries per row (:func:`_rows`)
    inertia: Interval  # (6, 6) the body's spatial inertia (angular, linear) about the origin
    armature: tuple[float, float]


class ArticulatedChain:
    """The enclosed data of a serial chain for the pivot recursion (module docstring).

    Use :meth:`from_chain`; ``None`` for a chain outside the scope.
    """

    def __init__(self, links: tuple[_Link, ...]) -> None:
        self.links = links
        self.n = len(links)

    @classmethod
    def from_chain(cls, chain) -> ArticulatedChain | None:
        """The recursion's data of a :class:`verify.model.chain.ChainModel`, or None.

        The caller proves the bodies physical (the floor of
        :class:`verify.bounds.pivot_search.PivotObjective`); the recursion itself
        needs only fixed parameters and coordinate axes.
        """
        if not chain.joints:
            return None
        links = []
        for joint in chain.joints:
            nonzero = [k for k, a in enumerate(joint.axis) if a != 0]
            values = _numbers(joint)
            if (
                joint.kind != "revolute"
                or len(nonzero) != 1
                or any(sp.sympify(v).free_symbols for v in values)
            ):
                return None
            k = nonzero[0]
            if abs(sp.sympify(joint.axis[k])) != 1:
                return None
            R = sp.Matrix(joint.rotation)
            t = sp.Matrix(joint.translation)
            force = sp.zeros(6, 6)
            force[:3, :3] = R
            force[3:, 3:] = R
            force[:3, 3:] = _skew(t) * R
            body = joint.body
            h = sp.Matrix(body.first_moment)
            spatial = sp.zeros(6, 6)
            spatial[:3, :3] = sp.Matrix(body.inertia)
            spatial[:3, 3:] = _skew(h)
            spatial[3:, :3] = _skew(h).T
            spatial[3:, 3:] = sp.sympify(body.mass) * sp.eye(3)
            links.append(
                _Link(
                    axis=k,
                    sign=1.0 if sp.sympify(joint.axis[k]) > 0 else -1.0,
                    transform=(transform := _enclose_matrix(force)),
                    rows=_rows(transform),
                    inertia=_enclose_matrix(spatial),
                    armature=_point(joint.armature),
                )
            )
        return cls(tuple(links))

    def _transfer(self, i: int, matrix: Interval, q_lo: np.ndarray, q_hi: np.ndarray) -> Interval:
        """A matrix of joint ``i``'s frame seen in its parent's frame, over the joint's range."""
        link = self.links[i]
        theta = (q_lo[:, i], q_hi[:, i]) if link.sign > 0 else (-q_hi[:, i], -q_lo[:, i])
        rotated = rotate(matrix, link.axis, theta)
        # T R A R^T T^T = (T (T (R A R^T))^T)^T: the sparse T (6 to 17 nonzero entries of
        # 36 on the bundled arms) applied twice from the left
        once = _transpose(_left(link.rows, rotated))
        return self._symmetric(_transpose(_left(link.rows, once)))

    def _body(self, i: int, count: int) -> Interval:
        inertia = self.links[i].inertia
        return (
            np.broadcast_to(inertia[0], (count, 6, 6)).copy(),
            np.broadcast_to(inertia[1], (count, 6, 6)).copy(),
        )

    def pivots_above(self, q_lo: np.ndarray, q_hi: np.ndarray, t: np.ndarray) -> list[Interval]:
        """Interval pivots of ``M - t I`` over the boxes ``[q_lo, q_hi]`` (N, n), tip first.

        The plain recursion with armatures ``a_i - t`` (``t`` (N,) exact):
        all pivots negative proves ``M - t I`` negative definite on the box,
        i.e. ``lambda_max(M) < t`` (module docstring, "The largest
        eigenvalue").  A pivot whose interval is not negative makes the rest
        meaningless: they are ``[-inf, inf]``; callers test ``all(hi < 0)``.
        """
        return self._walk(q_lo, q_hi, t, self.n - 1, 0, None, False, True)[0]

    def pivots(
        self, q_lo: np.ndarray, q_hi: np.ndarray, beta: np.ndarray, dropped: int = 0
    ) -> list[Interval]:
        """Interval pivots of ``M - beta I`` over the boxes ``[q_lo, q_hi]`` (N, n), tip first.

        ``beta`` (N,) is exact (a float).  Each of the last ``dropped`` joints
        (the tip's) passes on only the defect of its articulated inertia from
        its own body's positive semidefinite ``I_i - U0 U0^T / D0`` (module
        docstring, "Dropping"), the others eliminate exactly: the pivots
        are then those of a matrix below ``M - beta I``, so positive ones
        still prove it positive definite.  A pivot whose interval is not
        positive makes the rest meaningless: they are ``[-inf, inf]``, so
        that callers test ``all(lo > 0)``.
        """
        split = self.n - min(dropped, self.n)  # joints >= split drop
        if split == self.n:
            return self._walk(q_lo, q_hi, beta, self.n - 1, 0, None, False, False)[0]
        found, alive, passed = self._walk(q_lo, q_hi, beta, self.n - 1, split, None, True, False)
        if split == 0:
            return found
        rest, _, _ = self._walk(
            q_lo[alive], q_hi[alive], beta[alive], split - 1, 0, passed, False, False
        )
        for pivot in rest:
            full = _unbounded(q_lo.shape[0])
            full[0][alive], full[1][alive] = pivot
            found.append(full)
        return found

    def _walk(self, q_lo, q_hi, beta, first: int, last: int, passed, drop: bool, negative: bool):
        """The recursion over joints ``first, first - 1, ..., last`` (module docstring).

        ``passed`` is what enters joint ``first`` (None: nothing, the tip),
        ``drop`` whether these joints pass on defects (module docstring,
        "Dropping"), ``negative`` whether the pivots are to be proved
        negative (else positive).  A box stops at its first pivot not so
        proved: its later pivots are ``[-inf, inf]`` and nothing more is
        computed for it (each box's arithmetic is its own, so a subset is
        exact).  Returns the pivots (tip first, (N,) each), the boxes whose
        pivots were all proved and, for them, what joint ``last`` passes on
        (None when ``last`` is 0).
        """
        count = q_lo.shape[0]
        alive = np.arange(count)
        found = []
        with np.errstate(all="ignore"):  # unbounded ends: 0 * inf
            for i in range(first, last - 1, -1):
                pivot, decided, passed = self._step(
                    i, passed, q_lo[alive], q_hi[alive], beta[alive], drop, negative
                )
                full = _unbounded(count)
                full[0][alive], full[1][alive] = pivot
                found.append(full)
                alive = alive[decided]
                if alive.size == 0:
                    found += [_unbounded(count) for _ in range(i - last)]
                    return found, alive, None
        return found, alive, passed

    def _step(self, i: int, passed, q_lo, q_hi, beta, drop: bool, negative: bool):
        """Joint ``i``'s pivot, where it is proved, and (for those boxes) what it passes on."""
        count = q_lo.shape[0]
        link, p = self.links[i], self.links[i].axis
        body = self._body(i, count)
        articulated = body if passed is None else ia.add(body, passed)
        a = link.armature
        shift = (ia.down(a[0] - beta), ia.up(a[1] - beta))
        x = (articulated[0][:, p, p], articulated[1][:, p, p])
        pivot = ia.add(x, shift)
        decided = pivot[1] < 0.0 if negative else pivot[0] > 0.0
        if i == 0:
            return pivot, decided, None
        keep = np.flatnonzero(decided)
        pick = lambda m: (m[0][keep], m[1][keep])  # noqa: E731
        if drop:
            body = pick(body)
            own = ia.add((body[0][:, p, p], body[1][:, p, p]), a)
            ratio = ia.div((body[0][:, :, p], body[1][:, :, p]), (own[0][:, None], own[1][:, None]))
            zero = np.zeros((keep.size, 6, 6))
            defect = (zero, zero) if passed is None else pick(passed)
            eliminated = self._defect(defect, p, own, ratio, ia.sub(pick(pivot), own), pick(pivot))
        else:
            eliminated = self._eliminate(pick(articulated), p, pick(x), pick(shift), pick(pivot))
        return pivot, decided, self._transfer(i, eliminated, q_lo[keep], q_hi[keep])

    @staticmethod
    def _defect(defect: Interval, p: int, d0: Interval, l0: Interval, change: Interval, pivot):
        """The eliminated defect ``dA - g (l0 dU^T + dU l0^T - dD l0 l0^T) - dU dU^T / D``.

        With ``A = A0 + dA`` (``A0`` at ``beta = 0``), ``U = U0 + dU``, ``D =
        D0 + dD``: ``A - U U^T / D - (A0 - U0 U0^T / D0)`` is this, ``g = D0 / D
        = 1 / (1 + dD / D0)`` and ``l0 = U0 / D0``.  Every term is a product
        with a small defect, so the wide enclosures of the ``beta = 0``
        quantities of an arm's large bodies are only scaled by it.
        """
        column = (defect[0][:, :, p], defect[1][:, :, p])
        g = ia.div((1.0, 1.0), ia.add((1.0, 1.0), ia.div(change, d0)))
        g = (g[0][:, None, None], g[1][:, None, None])

        def outer(u: Interval, v: Interval) -> Interval:
            return ia.mul(
                (u[0][:, :, None], u[1][:, :, None]), (v[0][:, None, :], v[1][:, None, :])
            )

        cross = ia.add(outer(l0, column), outer(column, l0))
        along = outer(l0, l0)
        along = ia.mul(along, (change[0][:, None, None], change[1][:, None, None]))
        bracket = ia.mul(g, ia.sub(cross, along))
        square = ia.div(outer(column, column), (pivot[0][:, None, None], pivot[1][:, None, None]))
        return ia.sub(defect, ia.add(bracket, square))

    @staticmethod
    def _symmetric(a: Interval) -> Interval:
        """The intersection of an enclosure of a symmetric matrix with its transpose."""
        return np.maximum(a[0], np.swapaxes(a[0], -1, -2)), np.minimum(
            a[1], np.swapaxes(a[1], -1, -2)
        )

    @staticmethod
    def _eliminate(articulated: Interval, p: int, x: Interval, shift: Interval, pivot: Interval):
        """``I^A - U U^T / D`` with ``U = I^A e_p``, ``D = x + shift``, ``x = I^A_pp``."""
        lo, hi = articulated
        out_lo, out_hi = lo.copy(), hi.copy()
        column = (lo[:, :, p], hi[:, :, p])
        scaled = ia.div(column, (pivot[0][:, None], pivot[1][:, None]))
        update = ia.mul(
            (column[0][:, :, None], column[1][:, :, None]),
            (scaled[0][:, None, :], scaled[1][:, None, :]),
        )
        out_lo, out_hi = ia.sub((out_lo, out_hi), update)
        squares = ia.div(ia.sqr(column), (pivot[0][:, None], pivot[1][:, None]))
        rows = np.arange(6)
        diag = ia.sub((lo[:, rows, rows], hi[:, rows, rows]), squares)
        out_lo[:, rows, rows], out_hi[:, rows, rows] = diag
        # column p: I^A_jp (1 - x / D) = I^A_jp shift / D
        ratio = ia.div(shift, pivot)
        col = ia.mul(column, (ratio[0][:, None], ratio[1][:, None]))
        out_lo[:, :, p], out_hi[:, :, p] = col
        out_lo[:, p, :], out_hi[:, p, :] = col
        # entry pp: x shift / (x + shift), increasing in x and in shift (partial derivatives
        # shift^2 / D^2 and x^2 / D^2) on the box, where D = x + shift keeps its sign
        low = ia.div(
            ia.mul((x[0], x[0]), (shift[0], shift[0])), ia.add((x[0], x[0]), (shift[0], shift[0]))
        )
        high = ia.div(
            ia.mul((x[1], x[1]), (shift[1], shift[1])), ia.add((x[1], x[1]), (shift[1], shift[1]))
        )
        out_lo[:, p, p] = np.maximum(low[0], col[0][:, p])
        out_hi[:, p, p] = np.minimum(high[1], col[1][:, p])
        return out_lo, out_hi

    def proves(self, q_lo: np.ndarray, q_hi: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """True where ``M(q) - beta I`` is proved positive definite on the whole box.

        Any depth's proof suffices (module docstring, "Dropping"): the plain
        recursion is exact at points and tight on narrow boxes, dropping at
        the wrist keeps its wrapping from the shoulder.
        """
        return self.attempt(q_lo, q_hi, beta, np.ones((q_lo.shape[0], self.n), dtype=bool))[0]

    def attempt(
        self, q_lo: np.ndarray, q_hi: np.ndarray, beta: np.ndarray, tried: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`proves` by the depths ``tried`` (N, n) of each box alone; which of them failed.

        Each depth runs only on the boxes the shallower ones left.  Depth ``m
        + 1`` shares its first ``m`` dropping steps with depth ``m``, so they
        are computed once: the dropping prefix advances by one joint per
        depth, on the boxes still unproved that try a deeper depth and whose
        prefix pivots are all positive (the others cannot be proved at any
        deeper depth).  Returns the proved boxes and, per box and depth,
        whether that depth ran (or its prefix) and failed.
        """
        count = q_lo.shape[0]
        proved = np.zeros(count, dtype=bool)
        failed = np.zeros((count, self.n), dtype=bool)
        deeper = np.flip(np.logical_or.accumulate(np.flip(tried, axis=1), axis=1), axis=1)
        prefix, passed = np.arange(count), None  # after m dropping steps: entering n - 1 - m
        # joint 0 passes nothing on, so n - 1 dropped joints is the fully dropping recursion
        for m in range(self.n):
            joint = self.n - 1 - m
            now = prefix[~proved[prefix] & tried[prefix, m]]
            rows = np.searchsorted(prefix, now)
            if now.size:
                _, alive, _ = self._walk(
                    q_lo[now],
                    q_hi[now],
                    beta[now],
                    joint,
                    0,
                    None if passed is None else (passed[0][rows], passed[1][rows]),
                    False,
                    False,
                )
                proved[now[alive]] = True
                failed[now, m] = True
                failed[now[alive], m] = False
            if joint == 0:
                break
            keep = np.flatnonzero(~proved[prefix] & deeper[prefix, m + 1])
            prefix = prefix[keep]
            if prefix.size == 0:
                break
            passed = None if passed is None else (passed[0][keep], passed[1][keep])
            _, alive, passed = self._walk(
                q_lo[prefix], q_hi[prefix], beta[prefix], joint, joint, passed, True, False
            )
            dead = np.delete(prefix, alive)
            failed[dead, m + 1 :] = tried[dead, m + 1 :]  # the prefix failed: deeper ones too
            prefix = prefix[alive]
        return proved, failed

    def proves_above(self, q_lo: np.ndarray, q_hi: np.ndarray, t: np.ndarray) -> np.ndarray:
        """True where ``t I - M(q)`` is proved positive definite on the whole box.

        That is ``lambda_max(M(q)) < t`` for every ``q`` of the box: every
        pivot of :meth:`pivots_above` is negative.
        """
        _, alive, _ = self._walk(q_lo, q_hi, t, self.n - 1, 0, None, False, True)
        proved = np.zeros(q_lo.shape[0], dtype=bool)
        proved[alive] = True
        return proved


def _unbounded(count: int) -> Interval:
    return np.full(count, -np.inf), np.full(count, np.inf)
