"""The dynamics constants of a graph model as branch-and-bound problems on CasADi tapes.

For a URDF model (:mod:`verify.model.chain`) the constants of
:mod:`verify.bounds.constants` are the same suprema as for a closed-form
model, but the objectives are compiled from the CasADi SX graph of ``M, C,
G`` (:meth:`verify.bounds.compile.Tape.from_casadi`) instead of from sympy
trees, which for six joints cannot even be printed.  The derivatives the
constants need (``dM/dq_j``, ``C_j = dC/dqdot_j``, ``dG/dq``) and the
products of the formulations (``J^T J``, ``sum_j u_j dM/dq_j``, ``G^T G``)
are built on the same graph, so each objective is one tape; the forward-mode
interval jets of the tape give the gradient and Hessian enclosures of the
centred (mean-value) and Taylor forms of :mod:`verify.bounds.objective`.
Every number of the model enters as an enclosed data input, so the tapes
enclose the model as written, rounding included; the branch and bound is
:func:`verify.bounds.problem.solve`, in fixed-size batches through an
executor (:mod:`verify.bounds.branch`).

The formulations are those of :mod:`verify.bounds.constants` (``beta1``,
``beta2`` by verified eigenvalues of M; ``l_m``, ``k_c`` as unit-combination
norms over hyperspherical angles; ``g_m`` as ``sqrt(lambda_max(J^T J))``;
``g_m_paper`` entrywise; ``l_g`` as ``sqrt(sup G^T G)``).  Any model can be
put on a graph: :func:`dynamics_graph` also converts a closed-form model's
sympy ``M, C, G`` (numbers as enclosed data), which is how the tests hold
this engine against the sympy one on the same functions.

Structure exploited
-------------------
*Joints an entry does not depend on.*  Each objective's box holds only the
variables its graph depends on (``casadi.depends_on``).  The chain's graph
is built in the bodies' own frames (:mod:`verify.model.chain`), so ``M_ij``
reads only the joints beyond ``min(i, j)`` and no entry of ``M`` (nor ``C``,
made of derivatives of ``M``) reads ``q1``: moving the first joint of a
serial chain moves every body rigidly, which leaves the kinetic energy
unchanged.  ``G`` reads ``q1`` through the gravity carried into the bodies'
frames, but does not depend on it when the first joint is prismatic or its
axis is parallel to gravity (the potential is invariant under rotations
about the vertical), which :func:`first_joint_free` decides exactly from the
chain's data; then ``q1 = 0`` is substituted before the tapes are built
(for a closed-form model nothing is assumed), and ``dM/dq1 = 0`` drops out
of the unit vector of ``l_m`` (one angle fewer).  A last body symmetric
about its axis leaves ``M`` free of the last joint as well, by the graph's
own dependency (:func:`verify.model.chain._rotated`): for the six-joint PUMA
beta1, beta2 range over 4 joints instead of 6, g_m and l_g over 4 (q6 does
not enter G either), l_m over 4 joints and 3 angles instead of 6 and 5.
The one-box brackets before this (natural enclosures over all six joints,
the base-coordinate graph) were beta2 <= 836, l_g <= 291.5, g_m <= 680;
with q1 substituted and branch and bound, l_g and g_m reach 1e-3 in 3,328
and 4,856 boxes.

*Structure of M.*  ``M(q) - diag(armature)`` is positive semidefinite when
every body is physical (:func:`armature_floor`), so ``lambda_min(M) >= min
armature``: a cap on the branch and bound of beta1.  On the six-joint PUMA
the branch and bound alone still had ``beta1 >= -8.47`` after 23,552 boxes
(Weyl's remainder norm, dominated by the wide shoulder entries of M, blurs
the small wrist eigenvalue); with the cap ``beta1 in [0.170706, 0.171343]``
(gap 3.7e-3), which the remainder of the search cannot close at that rate.

*Pivots of M - t I.*  For a chain of revolute joints about coordinate axes
with fixed parameters, beta2's boxes are bounded by the articulated-body
recursion of ``M - t I`` (:class:`verify.bounds.pivot_search.CeilingObjective`:
every pivot negative proves ``lambda_max(M) < t`` on the box), capped by the
same proof over the whole envelope.  Measured at the default budget
(``benchmarks/bench_arms.py``): the PUMA-6's gap 0.678 -> 3.1e-3, the
UR5's 0.984 -> 0.126, the Panda's 0.994 -> 0.594; the inertia module
says what bounds the last two.

*One period of a revolute joint.*  A chain reads a revolute angle only
through the sine and cosine of its rotation, so every objective here (made
of ``M``, ``C``, ``G`` and their derivatives) is ``2 pi`` periodic in it, and
every constant's box holds one period of a joint whose range is wider
(:func:`one_period`, applied by :meth:`GraphSetup.tape` to every tape, the
relaxations' and the pivots' included): the UR5's five joints of ``+-2 pi``
and the PUMA-6's wrist joints 4 and 6 of ``+-4.64``; no Panda joint is that
wide.  Prismatic joints, velocities and unit vectors keep their ranges.

*Positive-definite shift.*  Eigenvalue boxes also get ``lambda_max(S(X)) <
mu`` from an interval LDL^T proof that ``mu I - S(X)`` is positive definite,
``mu`` by bisection (:data:`SHIFT_STEPS`); it respects the scaling of M's
rows that the norm bound ignores.

*Splitting by width contribution.*  The branch and bound bisects the
variable of largest ``width * |d phi / dx_j|`` over the box (the jets'
gradient enclosure), i.e. the variable whose width contributes most to the
first-order spread of the enclosure.

*Inner computations that are exact.*  For eigenvalue objectives the vertex
form of :class:`verify.bounds.objective.EigenObjective` linearises ``S`` at
the box centre and evaluates verified eigenvalues of the midpoint-plus-step
matrices (Weyl's inequality for the remainder), so for fixed ``q`` (a box of
width 0) the bound is the verified ``lambda_max`` itself, not a Gershgorin
disc.

*Taylor against mean-value form.*  :data:`JET_ORDER` 1 drops the Hessian
jets: on the PUMA-6 at equal boxes beta2's bound was the same within 1.2 %
in 55 % of the time, but g_m no longer reached 1e-3 in 4,000 boxes (gap
5.2e-3 against 8.7e-4).  Budgets count boxes, so order 2 is the default.

*A relaxation over q alone for the unit vector.*  For every unit ``u``,
``||sum_j u_j A_j x|| = ||[A_1 x, ..., A_k x] u|| <= (sum_j |A_j x|^2)^(1/2)``,
so ``l_m, k_c <= sqrt(sup_q lambda_max(sum_j A_j^T A_j))`` (``A_j = dM/dq_j``,
resp. ``C_j``): an eigenvalue problem in the joints only (5 variables instead
of 9 and 10 on the six-joint PUMA).  It is not loose where it matters: its
certified lower end on the PUMA is 2.9245 against l_m's 2.9232.
:func:`verify.bounds.problem.solve` caps the unit-vector problem by its
upper end (the split of the budget below).  Measured on puma560-6 at a budget of
2,000 boxes (tol 1e-2, same run, load 9): l_m [2.923, 295.96] in 3,584 boxes
and 70.6 s without it, [2.923, 59.64] in 2,336 boxes and 63.5 s with it;
k_c [1.847, 590.08] in 3,072 boxes and 97.1 s, [1.847, 57.23] in 2,336 boxes
and 63.4 s.  Tried and not kept: lowering each child's upper bound to its
parent's (the vertex forms are not inclusion-monotone): at 2,000 boxes
beta2, g_m, l_m, k_c of the PUMA came out bit for bit the same.

*Tapes of the body-frame graph.*  The measurements above were made on the
base-coordinate graph.  On the graph built in the bodies' own frames
(:mod:`verify.model.chain`, which says why its tapes wrap less), at the
default budget (``benchmarks/bench_arms.py``, same run as the base-coordinate
tree): l_m's gap on the PUMA-6 0.936 -> 0.073, the UR5's 0.987 -> 0.448, the
Panda's 0.998 -> 0.720; k_c's 0.958 -> 0.173, 0.990 -> 0.531, 0.999 ->
0.770; the UR5's g_m 0.112 -> 0.042 and l_g 0.057 -> 0.014, beta2 0.126 ->
0.074 (the PUMA-6's 3.1e-3 -> 8.9e-4).

*Boxes to the bound that binds.*  At the default budget the cap binds on
every arm: measured at 8,192 boxes each (uncapped), the unit-vector problems
reach l_m <= 10.89 (UR5), 3.76 (PUMA-6), 35.9 (Panda) and k_c <= 9.83,
3.76, their relaxations 6.01, 2.93, 11.7 and 4.26, 2.07, at 5 to 8 times fewer
variables.  So the relaxation takes half the budget first and then every step
for as long as its cap binds and it has not stopped
(:func:`verify.bounds.branch.maximize_capped`); a fixed half each spent the
other half on boxes that could not move the bound.  At the default budget
(``verify bounds ROBOT --only l_m,k_c --no-cache``, serial, same machine):
the PUMA-6's l_m gap 0.073 -> 0.012, k_c 0.173 -> 0.119; the UR5's l_m
0.448 -> 0.396, k_c 0.531 -> 0.487.

What bounds the rest: the relaxation's branch and bound over four to six
joints of full range converges slowly (the UR5's l_m relaxation 7.92 at
1,792 boxes, 6.50 at 5,608, 6.01 at 8,496, its certified lower end 3.9264
against l_m's 3.9256: tight, but slow); for k_c the relaxation is not tight
(its certified lower end on the UR5 2.776 against k_c's 2.365, on the PUMA-6
2.069 against 1.847: floors of 0.15 and 0.107 on the gap), so k_c's goal
needs the unit-vector problem, over 9 and 10 variables, itself, which at
11,776 boxes is still at 9.83 (UR5) and 3.76 (PUMA-6).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds import registry
from verify.bounds.compile import Tape
from verify.bounds.envelope import Envelope
from verify.bounds.inertia import ArticulatedChain
from verify.bounds.objective import EigenObjective, ScalarObjective
from verify.bounds.pivot_search import CeilingObjective, PivotObjective, eigenvalue_ceiling
from verify.bounds.problem import (
    Problem,
    Transform,
    is_symmetric,
    is_zero_matrix,
    unit_combination_form,
    unit_combination_witness,
)
from verify.bounds.problem import shown_zero as sympy_shown_zero
from verify.errors import ComputationError
from verify.model.symbolic import RobotModel

__all__ = [
    "DynamicsGraph",
    "GraphSetup",
    "armature_floor",
    "constant_problem",
    "dynamics_graph",
    "enclosure",
    "first_joint_free",
    "one_period",
    "sympy_to_casadi",
    "upper_triangle",
]


def enclosure(value: sp.Expr) -> tuple[float, float]:
    """Outward float enclosure of an exact constant (a rational, or sqrt(2)/2, pi, ...)."""
    if isinstance(value, sp.Rational):
        return ia.const(Fraction(int(value.p), int(value.q)))
    jets = Tape([value], []).enclose(np.zeros((1, 0)), np.zeros((1, 0)))
    return float(jets.value[0][0, 0]), float(jets.value[1][0, 0])


class _Converter:
    """sympy expressions to SX; every constant but a small integer becomes an enclosed input."""

    def __init__(self, symbols: dict[sp.Symbol, ca.SX]) -> None:
        self.symbols = symbols
        self.values: list[sp.Expr] = []
        self.data: list[ca.SX] = []
        self._memo: dict[sp.Expr, ca.SX] = {}

    def __call__(self, expr: sp.Expr) -> ca.SX:
        expr = sp.sympify(expr)
        cached = self._memo.get(expr)
        if cached is None:
            cached = self._convert(expr)
            self._memo[expr] = cached
        return cached

    def _convert(self, expr: sp.Expr) -> ca.SX:
        if isinstance(expr, sp.Integer) and abs(int(expr)) <= 2:
            return ca.SX(int(expr))
        if not expr.free_symbols:
            symbol = ca.SX.sym(f"c{len(self.values)}")
            self.values.append(expr)
            self.data.append(symbol)
            return symbol
        if isinstance(expr, sp.Symbol):
            if expr not in self.symbols:
                raise ComputationError(f"symbol {expr} has no range in this computation")
            return self.symbols[expr]
        if isinstance(expr, sp.Add):
            total = self(expr.args[0])
            for term in expr.args[1:]:
                total = total + self(term)
            return total
        if isinstance(expr, sp.Mul):
            product = self(expr.args[0])
            for factor in expr.args[1:]:
                product = product * self(factor)
            return product
        if isinstance(expr, sp.Pow) and isinstance(expr.exp, sp.Integer):
            k = int(expr.exp)
            base = self(expr.base)
            result = base if abs(k) == 1 else base ** abs(k)  # casadi: OP_SQ, products
            return 1 / result if k < 0 else result
        if isinstance(expr, sp.Pow) and expr.exp == sp.Rational(1, 2):
            return ca.sqrt(self(expr.base))
        functions = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp}
        if type(expr) in functions:
            return functions[type(expr)](self(expr.args[0]))
        raise ComputationError(f"no graph form for {type(expr).__name__} in {sp.sstr(expr)[:80]}")


def sympy_to_casadi(
    exprs: Sequence[sp.Expr], symbols: dict[sp.Symbol, ca.SX]
) -> tuple[list[ca.SX], ca.SX, list[sp.Expr]]:
    """SX forms of sympy expressions, with their constants as data inputs.

    Returns
    -------
    outputs : list of casadi.SX
    data : casadi.SX
        The constants' input symbols (a column).
    values : list of sympy.Expr
        The exact constant of each data symbol.
    """
    convert = _Converter(symbols)
    outputs = [convert(e) for e in exprs]
    data = ca.vertcat(*convert.data) if convert.data else ca.SX.zeros(0)
    return outputs, data, convert.values


@dataclass(frozen=True)
class DynamicsGraph:
    """``M(q), C(q, qd), G(q)`` of a model as SX in ``q, qd, p`` and the data inputs.

    Attributes
    ----------
    q, qd, p, data : casadi.SX
        Columns of joint positions, velocities, model parameters, data inputs.
    data_values : tuple of sympy.Expr
        Exact value of each data input.
    M, C, G : casadi.SX
    m_free_of_q1, g_free_of_q1 : bool
        Proved by mechanics: M and C (resp. G) do not depend on the first joint.
    signal : callable
        ``signal(qd, qdd) = M qdd + C qd + G`` at ``q`` (Newton-Euler for a chain).
    """

    q: ca.SX
    qd: ca.SX
    p: ca.SX
    data: ca.SX
    data_values: tuple[sp.Expr, ...]
    M: ca.SX
    C: ca.SX
    G: ca.SX
    m_free_of_q1: bool
    g_free_of_q1: bool
    signal: Callable[[ca.SX, ca.SX], ca.SX]


def first_joint_free(chain) -> tuple[bool, bool]:
    """Whether M (and C) and whether G of a serial chain are independent of its first joint.

    M always is: the first joint moves all bodies rigidly, and a rigid motion
    leaves the kinetic energy unchanged.  G is when the first joint is
    prismatic (the potential changes by a function of q1 alone, so only
    ``G_1`` could vary, and it is ``-z . g m_total``, constant) or revolute
    about an axis parallel to gravity (decided exactly on the chain's data).
    """
    if not chain.joints:
        return False, False
    joint = chain.joints[0]
    if joint.kind == "prismatic":
        return True, True
    axis = sp.Matrix(joint.rotation) * sp.Matrix(joint.axis)
    cross = axis.cross(sp.Matrix(chain.gravity))
    return True, all(sp.simplify(e) == 0 for e in cross)


def dynamics_graph(model: RobotModel) -> DynamicsGraph:
    """The SX graph of a model: its chain graph, or its closed forms converted."""
    chain = model.dynamics
    if chain is not None:
        m_free, g_free = first_joint_free(chain.chain)
        return DynamicsGraph(
            q=chain.q,
            qd=chain.qd,
            p=chain.p,
            data=chain.data,
            data_values=tuple(chain.data_values),
            M=chain.M,
            C=chain.C,
            G=chain.G,
            m_free_of_q1=m_free,
            g_free_of_q1=g_free,
            signal=lambda qd, qdd: chain.inverse_dynamics(qd, qdd, gravity=True),
        )
    n = model.n
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    p = ca.SX.sym("p", len(model.parameters))
    symbols = dict(zip(model.q, ca.vertsplit(q), strict=True))
    symbols |= dict(zip(model.qd, ca.vertsplit(qd), strict=True))
    symbols |= dict(zip(model.parameter_symbols, ca.vertsplit(p), strict=True))
    exprs = [*model.M, *model.C, *model.G]
    outputs, data, values = sympy_to_casadi(exprs, symbols)
    M = ca.reshape(ca.vertcat(*outputs[: n * n]), n, n).T  # sympy is row major
    C = ca.reshape(ca.vertcat(*outputs[n * n : 2 * n * n]), n, n).T
    G = ca.vertcat(*outputs[2 * n * n :])
    # Only the graph's own dependency is used for a closed form (no mechanics is assumed).
    return DynamicsGraph(q, qd, p, data, tuple(values), M, C, G, False, False, _signal(qd, M, C, G))


def _signal(velocity: ca.SX, M: ca.SX, C: ca.SX, G: ca.SX):
    def signal(qd: ca.SX, qdd: ca.SX) -> ca.SX:
        return M @ qdd + ca.substitute(C, velocity, qd) @ qd + G

    return signal


def shown_zero_sx(x: ca.SX) -> bool:
    """Whether every entry of ``x`` is a structural zero."""
    return all(x.nz[k].is_zero() for k in range(x.nnz()))


class GraphSetup:
    """The box variables, data and substituted graph of a model over an envelope.

    Parameters
    ----------
    model : RobotModel
    envelope : Envelope, optional
    """

    def __init__(self, model: RobotModel, envelope: Envelope | None = None) -> None:
        envelope = Envelope.from_model(model) if envelope is None else envelope
        graph = dynamics_graph(model)
        self.model, self.graph, self.n = model, graph, model.n
        # (SX symbol, name, lo, hi) of every candidate box variable
        self.candidates: list[tuple[ca.SX, sp.Symbol, float, float]] = []
        for k, (symbol, joint) in enumerate(zip(model.q, model.joints, strict=True)):
            lo, hi = envelope.joints[joint.name]
            self.candidates.append((graph.q[k], symbol, float(lo), float(hi)))
        fixed, fixed_values = [], []
        for k, parameter in enumerate(model.parameters):
            a, b = envelope.parameters[parameter.name]
            if a == b:
                fixed.append(graph.p[k])
                fixed_values.append(enclosure(sp.Rational(a)))
            else:
                lo, hi = ia.const(Fraction(a))[0], ia.const(Fraction(b))[1]
                name = sp.Symbol(parameter.name, real=True)
                self.candidates.append((graph.p[k], name, float(lo), float(hi)))
        # the joints every tape of this setup is 2 pi periodic in (see one_period)
        self.periodic = frozenset(
            symbol
            for symbol, joint in zip(model.q, model.joints, strict=True)
            if model.dynamics is not None and joint.kind == "revolute"
        )
        self.data = ca.vertcat(graph.data, *fixed)
        self.enclosures = [enclosure(v) for v in graph.data_values] + fixed_values
        first = graph.q[0]
        self.M = ca.substitute(graph.M, first, 0) if graph.m_free_of_q1 else graph.M
        self.C = ca.substitute(graph.C, first, 0) if graph.m_free_of_q1 else graph.C
        self.G = ca.substitute(graph.G, first, 0) if graph.g_free_of_q1 else graph.G

    def tape(
        self,
        expr: ca.SX,
        extra: Sequence[tuple[ca.SX, sp.Symbol, float, float]] = (),
        data: tuple[ca.SX, list[tuple[float, float]]] | None = None,
    ) -> tuple[Tape, tuple[sp.Symbol, ...], np.ndarray, np.ndarray]:
        """The tape of ``expr`` (flattened column by column) over the variables it depends on.

        ``extra`` are further box variables (the angles of a unit vector, the
        time), ``data`` the data inputs and their enclosures when ``expr`` has
        more than the model's (a trajectory's constants).  Returns the tape,
        its variables and their box, cut to one period in the revolute joints
        of a chain (:func:`one_period`): ``expr`` is made of ``M, C, G`` of the
        graph, their derivatives and the extra variables, never of a joint
        angle itself.
        """
        inputs, enclosures = (self.data, self.enclosures) if data is None else data
        used = [c for c in [*self.candidates, *extra] if ca.depends_on(expr, c[0])]
        x = ca.vertcat(*(c[0] for c in used)) if used else ca.SX.zeros(0)
        function = ca.Function("f", [x, inputs], [ca.vec(expr)])
        names = tuple(c[1] for c in used)
        tape = Tape.from_casadi(function, names, enclosures)
        lo = np.array([c[2] for c in used], dtype=float)
        hi = np.array([c[3] for c in used], dtype=float)
        hi = one_period(lo, hi, np.array([name in self.periodic for name in names], dtype=bool))
        return tape, names, lo, hi

    def derivatives(self, matrix: ca.SX, wrt: ca.SX) -> list[tuple[int, ca.SX]]:
        """``(j, d matrix / d wrt_j)`` for the components it is not structurally zero for."""
        rows, cols = matrix.shape
        found = []
        for j in range(wrt.shape[0]):
            part = ca.reshape(ca.jacobian(ca.vec(matrix), wrt[j]), rows, cols)
            if not shown_zero_sx(part):
                found.append((j, part))
        return found


def one_period(lo: np.ndarray, hi: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    """Upper ends of a box cut to one period ``2 pi`` in its ``periodic`` variables.

    Where ``periodic`` and ``hi - lo`` exceeds ``2 pi``, ``hi`` becomes
    ``lo + 2 pi`` rounded up; elsewhere it is unchanged.  Sound for the
    supremum (or infimum) of any ``f`` that is ``2 pi`` periodic in those
    variables: every ``x`` of the range ``[lo, hi]`` has ``x - 2 pi k`` (an
    integer ``k``) in ``[lo, lo + 2 pi]``, where ``f`` takes the same value, so
    ``f`` takes the same values on the cut box as on the whole one, and a
    certified bound on the cut box is one on the whole; every point of the
    cut box (a witness) lies in the range.  A chain
    (:mod:`verify.model.chain`) reads a revolute joint's angle only through
    the ``cos`` and ``sin`` of its rotation, so ``M``, ``C`` (at any
    velocity) and ``G``, and every derivative of them, are ``2 pi`` periodic
    in each revolute angle; not in a prismatic joint, a velocity or a unit
    vector's angle, and a closed-form model's sympy terms are not assumed to
    be (a spring term may read the angle itself).

    Parameters
    ----------
    lo, hi : numpy.ndarray
        The box, shape (k,).
    periodic : numpy.ndarray of bool
        Which variables ``f`` is ``2 pi`` periodic in, shape (k,).
    """
    window = ia.up(lo + 2.0 * ia.PI_HI)
    return np.where(periodic & (hi > window), window, hi)


def upper_triangle(matrix: ca.SX) -> ca.SX:
    """The upper triangle of a square SX matrix, row by row (``numpy.triu_indices``)."""
    n = matrix.shape[0]
    rows, cols = np.triu_indices(n)
    return ca.vertcat(*(matrix[int(i), int(j)] for i, j in zip(rows, cols, strict=True)))


_METHOD = "graph tapes (CasADi), "

SHIFT_STEPS = 12
"""Bisection steps of the positive-definite shift bound of eigenvalue boxes
(:meth:`verify.bounds.objective.EigenObjective._shifted`); measured on the six-joint
PUMA at 7,168 boxes: beta2 <= 17.26 with it against 23.03 without (+17 % time), g_m
reaches 1e-3 in 3,864 boxes against 4,856."""

JET_ORDER = 2
"""Derivative order of the box jets: 2 uses the Taylor form (Hessian jets) besides the
mean-value form, 1 the mean-value form alone (see the measurements above)."""


def _eigen(setup: GraphSetup, name: str, matrix: ca.SX, largest: bool) -> Problem:
    sign = 1 if largest else -1
    taped = setup.tape(upper_triangle(sign * matrix))
    kind = "lambda_max" if largest else "lambda_min"
    return _largest_eigenvalue(
        name, kind, taped, matrix.shape[0], "identity" if largest else "negate"
    )


def _largest_eigenvalue(
    name: str,
    form: str,
    taped: tuple[Tape, tuple[sp.Symbol, ...], np.ndarray, np.ndarray],
    size: int,
    transform: Transform,
) -> Problem:
    """``sup lambda_max`` of the ``size`` x ``size`` matrix whose upper triangle is taped.

    ``taped`` is what :meth:`GraphSetup.tape` returns; ``form`` says what the
    eigenvalue is of, in the method.
    """
    tape, variables, lo, hi = taped
    objective = EigenObjective.from_tape(tape, size, order=JET_ORDER)
    objective.shift_steps = SHIFT_STEPS
    return Problem(
        name=name,
        method=f"{_METHOD}branch and bound on {form}: vertex-linearised Taylor form, "
        "verified eigenvalues, positive-definite shift",
        objective=objective,
        variables=variables,
        lo=lo,
        hi=hi,
        transform=transform,
    )


def _sphere(k: int, hemisphere: bool):
    angles = [ca.SX.sym(f"theta{i + 1}") for i in range(k - 1)]
    vector, sines = [], ca.SX(1)
    for theta in angles:
        vector.append(sines * ca.cos(theta))
        sines = sines * ca.sin(theta)
    vector.append(sines)
    ranges = [(0.0, ia.PI_HI)] * len(angles)
    if angles and not hemisphere:
        ranges[-1] = (0.0, 2.0 * ia.PI_HI)
    extra = [
        (theta, sp.Dummy(f"theta{i + 1}", real=True), a, b)
        for i, (theta, (a, b)) in enumerate(zip(angles, ranges, strict=True))
    ]
    return extra, vector


def _unit_combination(
    setup: GraphSetup, name: str, parts: list[tuple[int, ca.SX]], symmetric: bool, label: str
) -> Problem:
    """``sup_{x, |u|=1} ||sum_j u_j A_j(x)||`` (see :mod:`verify.bounds.problem`)."""
    if not parts:
        return Problem(name=name, method="every matrix is identically zero", objective=None)
    full = symmetric and len(parts) >= 2
    extra, vector = _sphere(len(parts), hemisphere=not full)
    combination = sum((u * a for u, (_, a) in zip(vector, parts, strict=True)), ca.SX(0))
    matrix = combination if full else combination.T @ combination
    taped = setup.tape(upper_triangle(matrix), extra)
    form, transform = unit_combination_form(full)
    problem = _largest_eigenvalue(name, form, taped, matrix.shape[0], transform)
    angles, nonzero = [e[1] for e in extra], [j for j, _ in parts]
    witness = unit_combination_witness(problem.variables, angles, nonzero, setup.n, label)
    return dataclasses.replace(problem, witness=witness)


def _symmetric(setup: GraphSetup) -> bool:
    # A chain's M is assembled symmetric (verify.model.chain); a closed form is checked.
    return setup.model.dynamics is not None or is_symmetric(setup.model.M)


def _symmetric_part(setup: GraphSetup) -> ca.SX:
    return setup.M if _symmetric(setup) else (setup.M + setup.M.T) / 2


def _principal_minors(a: sp.Matrix) -> list[sp.Expr]:
    n = a.shape[0]
    subsets = [s for k in range(1, n + 1) for s in combinations(range(n), k)]
    return [a.extract(list(s), list(s)).det() for s in subsets]


def armature_floor(chain) -> float | None:
    """A certified lower bound of ``lambda_min(M(q))`` for every q, or None.

    ``M(q) = diag(armature) + sum_b J_b(q)^T Phi_b J_b(q)`` (the kinetic energy
    of the bodies plus the rotors), so ``M(q) - diag(armature)`` is positive
    semidefinite as soon as every body's spatial inertia ``Phi_b`` is, i.e. its
    mass is positive and its inertia about the centre of mass ``I_c = I_O -
    (|h|^2 1 - h h^T) / m`` positive semidefinite (all principal minors
    ``>= 0``, proved by their interval enclosures); then ``lambda_min(M) >=
    min_i armature_i`` by Weyl.  None when a body has interval parameters or
    is not proved physical.
    """
    minors = []
    for joint in chain.joints:
        body = joint.body
        values = [body.mass, *body.first_moment, *body.inertia, joint.armature]
        if any(sp.sympify(v).free_symbols for v in values):
            return None
        m, h = sp.sympify(body.mass), sp.Matrix(body.first_moment)
        if m == 0:
            if any(e != 0 for e in h):
                return None
            minors += _principal_minors(sp.Matrix(body.inertia))
            continue
        minors.append(m)
        shift = ((h.T * h)[0, 0] * sp.eye(3) - h * h.T) / m
        minors += _principal_minors(sp.Matrix(body.inertia) - shift)
    if minors:
        low = Tape(minors, []).enclose(np.zeros((1, 0)), np.zeros((1, 0))).value[0]
        if not bool(np.all(low >= 0.0)):
            return None
    return min(enclosure(sp.sympify(j.armature))[0] for j in chain.joints)


def _beta1(setup: GraphSetup) -> Problem:
    problem = _eigen(setup, "beta1", _symmetric_part(setup), largest=False)
    chain = setup.model.dynamics
    floor = None if chain is None else armature_floor(chain.chain)
    if floor is None:
        return problem
    articulated = ArticulatedChain.from_chain(chain.chain)
    joints = list(setup.model.q)
    if articulated is not None and all(v in joints for v in problem.variables):
        objective = PivotObjective(
            articulated, problem.objective, [joints.index(v) for v in problem.variables], floor
        )
        problem = dataclasses.replace(
            problem,
            method=f"{_METHOD}branch and bound on lambda_min: M - beta I proved positive "
            "definite by the interval articulated-body pivots (reverse LDL^T, one joint per "
            "step, verify.bounds.inertia), beta by bisection",
            objective=objective,
        )
    if not floor > 0.0:
        return problem
    return dataclasses.replace(
        problem,
        method=f"{problem.method}; lambda_min(M) >= min armature = {floor:.6g} (bodies "
        "proved physical: M - diag(armature) is positive semidefinite)",
        cap=-floor,
    )


def _beta2(setup: GraphSetup) -> Problem:
    problem = _eigen(setup, "beta2", _symmetric_part(setup), largest=True)
    chain = setup.model.dynamics
    articulated = None if chain is None else ArticulatedChain.from_chain(chain.chain)
    joints = list(setup.model.q)
    if articulated is None or not all(v in joints for v in problem.variables):
        return problem
    index = [joints.index(v) for v in problem.variables]
    q_lo, q_hi = np.zeros(articulated.n), np.zeros(articulated.n)
    q_lo[index], q_hi[index] = problem.lo, problem.hi
    centre = problem.objective.values((0.5 * problem.lo + 0.5 * problem.hi)[None, :])[0]
    ceiling = eigenvalue_ceiling(articulated, q_lo, q_hi, max(float(centre), 1.0))
    if ceiling is None:
        return problem
    return dataclasses.replace(
        problem,
        method=f"{_METHOD}branch and bound on lambda_max: t I - M proved positive definite "
        "by the interval articulated-body pivots of M - t I (reverse LDL^T, one joint per "
        f"step, verify.bounds.inertia), t by bisection; lambda_max(M) <= {ceiling:.6g} on "
        "the whole envelope by the same pivots",
        objective=CeilingObjective(articulated, problem.objective, index, ceiling),
        cap=ceiling,
    )


def _relaxed(setup: GraphSetup, problem: Problem, parts: list[tuple[int, ca.SX]]) -> Problem:
    """``problem`` with the relaxation over q alone of :data:`RELAXATION` (module docstring)."""
    if problem.objective is None or len(parts) < 2:
        return problem
    gram = sum((a.T @ a for _, a in parts), ca.SX.zeros(setup.n, setup.n))
    base = _eigen(setup, problem.name, gram, largest=True)
    relaxation = dataclasses.replace(
        base, method="sqrt(lambda_max(sum_j A_j^T A_j))", transform="sqrt"
    )
    return dataclasses.replace(problem, relaxation=relaxation)


def _l_m(setup: GraphSetup) -> Problem:
    parts = setup.derivatives(setup.M, setup.graph.q)
    problem = _unit_combination(setup, "l_m", parts, _symmetric(setup), "u")
    return _relaxed(setup, problem, parts)


def _linear_in_velocities(model: RobotModel) -> bool:
    if model.dynamics is not None:
        return True  # the Christoffel C of a chain is sum_i c_ijk qd_i by construction
    C, qd = sp.Matrix(model.C), model.qd
    at_rest = C.xreplace(dict.fromkeys(qd, 0))
    second = [e.diff(a).diff(b) for e in C for a in qd for b in qd]
    return is_zero_matrix(at_rest) and all(sympy_shown_zero(e) for e in second)


def _k_c(setup: GraphSetup) -> Problem:
    if not _linear_in_velocities(setup.model):
        raise ComputationError("C is not shown to be linear in the joint velocities")
    parts = setup.derivatives(setup.C, setup.graph.qd)
    return _relaxed(setup, _unit_combination(setup, "k_c", parts, False, "v"), parts)


def _jacobian(setup: GraphSetup) -> ca.SX:
    columns = [a for _, a in setup.derivatives(setup.G, setup.graph.q)]
    return ca.horzcat(*columns) if columns else ca.SX.zeros(setup.n, 0)


def _g_m(setup: GraphSetup) -> Problem:
    J = _jacobian(setup)
    if J.shape[1] == 0:
        return Problem(name="g_m", method="dG/dq is identically zero", objective=None)
    base = _eigen(setup, "g_m", J.T @ J, largest=True)
    return Problem(
        name="g_m",
        method=f"sqrt of lambda_max of J^T J, J = dG/dq, by {base.method}",
        objective=base.objective,
        variables=base.variables,
        lo=base.lo,
        hi=base.hi,
        transform="sqrt",
    )


def _scalar(setup: GraphSetup, exprs: ca.SX, absolute: bool):
    tape, variables, lo, hi = setup.tape(exprs)
    return ScalarObjective.from_tape(tape, absolute, JET_ORDER), variables, lo, hi


def _g_m_paper(setup: GraphSetup) -> Problem:
    n = setup.n
    J = ca.reshape(ca.jacobian(setup.G, setup.graph.q), n, n)
    entries = [(i, j) for j in range(n) for i in range(n) if not J[i, j].is_zero()]
    if not entries:
        return Problem(name="g_m_paper", method="dG/dq is identically zero", objective=None)
    objective, variables, lo, hi = _scalar(
        setup, ca.vertcat(*(J[i, j] for i, j in entries)), absolute=True
    )

    def witness(point: np.ndarray) -> dict[str, float]:
        found = {str(v): float(x) for v, x in zip(variables, point, strict=True)}
        k = int(objective.argmax_function(point[None, :])[0])
        found["i"], found["j"] = float(entries[k][0] + 1), float(entries[k][1] + 1)
        return found

    return Problem(
        name="g_m_paper",
        method=f"n times the largest |dG_i/dq_j| (witness entry i, j), by {_METHOD}"
        "branch and bound, natural, mean-value and Taylor interval forms",
        objective=objective,
        variables=variables,
        lo=lo,
        hi=hi,
        transform="scale",
        factor=float(n),
        witness=witness,
    )


def _l_g(setup: GraphSetup) -> Problem:
    if shown_zero_sx(setup.G):
        return Problem(name="l_g", method="G is identically zero", objective=None)
    objective, variables, lo, hi = _scalar(setup, ca.dot(setup.G, setup.G), absolute=False)
    return Problem(
        name="l_g",
        method=f"sqrt of sup G^T G, by {_METHOD}branch and bound, natural, mean-value and "
        "Taylor interval forms",
        objective=objective,
        variables=variables,
        lo=lo,
        hi=hi,
        transform="sqrt",
    )


def constant_problem(name: str, setup: GraphSetup) -> Problem:
    """The branch-and-bound problem of one constant on the graph tapes of ``setup``.

    The constant's graph formulation is the one :mod:`verify.bounds.registry`
    declares (a function of this module taking ``setup``).

    Raises
    ------
    ValueError
        For a name the registry does not declare as a model constant.
    ComputationError
        If the constant cannot be formulated (C not linear in the velocities).
    """
    known = registry.names("model")
    if name not in known:
        raise ValueError(f"unknown constant {name!r}; known: {', '.join(known)}")
    return registry.formulation(name, "graph")(setup)
