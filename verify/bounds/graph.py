"""Interval tapes of the dynamics graph of a URDF model (:mod:`verify.model.chain`).

The constants of :mod:`verify.bounds.constants` need, over the envelope, the
entries of ``M``, of its partial derivatives ``dM/dq_j``, of the velocity
coefficients ``C_j = dC/dqdot_j`` (C is linear in the velocities), of ``G``
and of ``dG/dq``.  For a URDF model all of them come from the one CasADi SX
graph: the derivatives by CasADi's algorithmic differentiation, the tapes by
:meth:`verify.bounds.compile.Tape.from_casadi`.  The box variables are the
joint positions, then the parameters with a nondegenerate interval; single
point parameters and the model's data enter as enclosed constants, so a tape
encloses the model exactly as read (see :mod:`verify.model.chain`).

These tapes are the referee's view of the graph (the tests hold them against
Pinocchio entry by entry); the constants themselves are bounded by
:mod:`verify.bounds.graph_problems`, which builds one tape per objective on
the same graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from verify.bounds import interval as ia
from verify.bounds.compile import Tape
from verify.bounds.envelope import Envelope
from verify.errors import ComputationError
from verify.model.symbolic import RobotModel

__all__ = ["GraphTapes", "graph_tapes"]


@dataclass(frozen=True)
class GraphTapes:
    """Interval tapes of one URDF model over an envelope.

    Attributes
    ----------
    variables : tuple of sympy.Symbol
        Box variables: joint positions, then the interval parameters.
    lo, hi : numpy.ndarray
        The box.
    M : Tape
        Upper triangle of M, row by row (``numpy.triu_indices`` order).
    dM : tuple of Tape
        ``dM/dq_j``, all n x n entries column by column, one tape per joint.
    C : tuple of Tape
        ``C_j = dC/dqdot_j``, n x n column by column, one tape per joint.
    G, dG : Tape
        ``G`` (n entries) and ``dG/dq`` (n x n, column by column).
    """

    variables: tuple[sp.Symbol, ...]
    lo: np.ndarray
    hi: np.ndarray
    M: Tape
    dM: tuple[Tape, ...]
    C: tuple[Tape, ...]
    G: Tape
    dG: Tape


def _enclosure(value: sp.Expr) -> tuple[float, float]:
    if isinstance(value, sp.Rational):
        return ia.const(Fraction(int(value.p), int(value.q)))
    # an irrational datum (a normalised axis): enclosed by the interval primitives
    jets = Tape([value], []).enclose(np.zeros((1, 0)), np.zeros((1, 0)))
    return float(jets.value[0][0, 0]), float(jets.value[1][0, 0])


def graph_tapes(model: RobotModel, envelope: Envelope | None = None) -> GraphTapes:
    """The tapes of a URDF model's M, dM/dq, C_j, G and dG/dq over an envelope.

    Raises
    ------
    ComputationError
        If the model has no dynamics graph.
    """
    graph = model.dynamics
    if graph is None:
        raise ComputationError(f"model {model.name} has no dynamics graph")
    envelope = Envelope.from_model(model) if envelope is None else envelope
    q, qd, p = graph.q, graph.qd, graph.p
    free, names, lo, hi = [], [], [], []
    fixed_p, fixed_values = [], []
    for symbol, joint in zip(model.q, model.joints, strict=True):
        names.append(symbol)
        a, b = envelope.joints[joint.name]
        lo.append(a)
        hi.append(b)
    for k, parameter in enumerate(model.parameters):
        a, b = envelope.parameters[parameter.name]
        if a == b:
            fixed_p.append(p[k])
            fixed_values.append(_enclosure(sp.Rational(a)))
        else:
            free.append(p[k])
            names.append(sp.Symbol(parameter.name, real=True))
            lo.append(ia.const(Fraction(a))[0])
            hi.append(ia.const(Fraction(b))[1])
    x = ca.vertcat(q, *free)
    data = ca.vertcat(graph.data, *fixed_p)
    enclosures = [_enclosure(v) for v in graph.data_values] + fixed_values
    n = model.n

    def tape(*exprs: ca.SX) -> Tape:
        function = ca.Function("f", [x, data], [ca.vec(e) for e in exprs])
        return Tape.from_casadi(function, names, enclosures)

    rows, cols = np.triu_indices(n)
    upper = ca.vertcat(*(graph.M[int(i), int(j)] for i, j in zip(rows, cols, strict=True)))
    C = graph.C
    return GraphTapes(
        variables=tuple(names),
        lo=np.array(lo, dtype=float),
        hi=np.array(hi, dtype=float),
        M=tape(upper),
        dM=tuple(tape(ca.jacobian(ca.vec(graph.M), q[j])) for j in range(n)),
        C=tuple(tape(ca.jacobian(ca.vec(C), qd[j])) for j in range(n)),
        G=tape(graph.G),
        dG=tape(ca.jacobian(graph.G, q)),
    )
