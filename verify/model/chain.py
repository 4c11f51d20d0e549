"""Scalable dynamics of serial chains: M, C, G built once over a CasADi SX graph.

Why a graph
-----------
The closed forms of :func:`verify.model.symbolic.link_dynamics` are expanded
and simplified sympy expressions: exact and readable for two or three joints,
but their size grows exponentially with the number of joints (the full
six-joint PUMA 560 was still inside ``trigsimp`` after 600 s).  Here the same
mechanics is written once over a CasADi ``SX`` graph, where every
intermediate quantity (a link's rotation, a Jacobian column) is one node
shared by all the entries that use it, so the build is linear in the number
of operations of the algorithm, not in the size of the expanded formulae.

The algorithm (in the standard inertial parameters, each body in its own frame):

* each joint is a fixed transform (the URDF ``origin``: a translation and a
  rotation) followed by the joint motion about or along its unit ``axis``;
  a fixed joint is a transform only, so the bodies it carries are lumped
  into the moving frame of its parent without any preprocessing;
* each body carries the standard parameters of a rigid body in its own
  frame, the mass ``m``, the first moment ``h = m c`` and the inertia about
  the frame origin ``I_O = I_c + m (|c|^2 1 - c c^T)``, all linear in the
  body's mass distribution (adding a payload is adding parameters);
* ``M`` by the composite-rigid-body algorithm in the bodies' own frames:
  from the tip, the composite ``I^C_i = I_i + X_{i+1}^T I^C_{i+1} X_{i+1}``
  of everything beyond joint ``i`` in joint ``i``'s frame (standard
  parameters, so ``X`` acts by a rotation and the parallel-axis shift), and
  with ``s_i`` joint ``i``'s unit motion in its own frame (``(axis, 0)`` for
  a revolute joint, ``(0, axis)`` for a prismatic one), the momentum ``F =
  I^C_i s_i`` is carried back to each joint ``j <= i`` as a wrench, one joint
  at a time, and ``M_ij = M_ji = s_j . F``, plus the armature (motor inertia
  reflected to the joint) on the diagonal;
* ``G_i = dP/dq_i``, the gravity torque of the same composite about axis
  ``i`` (its force along a prismatic axis), with gravity carried into joint
  ``i``'s frame one joint at a time;
* ``C`` is the Christoffel matrix of ``M``, ``C_kj = sum_i c_ijk qdot_i``
  with ``c_ijk = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) / 2``, the partial
  derivatives taken by CasADi's algorithmic differentiation on the same
  graph;
* ``C(q, v) v`` for the plant by the recursive Newton-Euler algorithm in
  base coordinates (:meth:`ChainDynamics.inverse_dynamics`), O(n).

Why the bodies' own frames
--------------------------
Every step of these recursions reads one joint: a transform ``X_i`` holds
``q_i`` and nothing else, so ``M_ij`` (``j <= i``) reads exactly the joints
beyond ``j`` (moving the others moves both axes and every body between them
rigidly), ``q_1`` never enters ``M``, and a shoulder entry reads a wrist
angle only through the wrist's own composite.  The same ``M`` in base
coordinates (the graph this one replaced: composites summed about the base
origin, axes rotated out to the base) reads every joint in every entry
through products of rotations, and interval tapes of it wrap: measured with
the same tapes over one box of half-width 0.05 / 0.2 / 0.8 rad in every joint
(random centres; widest entry's enclosure, against the spread of 4,000
samples), the UR5's M 0.71 / 25.4 / 473 in base coordinates, 0.34 / 3.5 /
13.3 in body frames (before the double angles below; true 0.041 / 1.73 /
2.92); the PUMA-6's 0.49 / 4.3 / 59.3 against 0.19 / 1.7 / 8.7 (true
0.068 / 0.70 / 1.85).  Derivatives inherit it: the
upper bound of the relaxation ``lambda_max(sum_j dM/dq_j^T dM/dq_j)`` of
``l_m`` on such a box of half-width 0.8 fell from 2.3e6 to 318 on the UR5
(sampled 13.6) and from 4.3e4 to 203 on the PUMA-6 (sampled 6.5).  A rotation
about a coordinate axis then turns a composite inertia in double-angle form
(:func:`_rotated`), and a body symmetric about its axis leaves ``M`` free of
that joint structurally (the UR5's last joint, one variable fewer for every
objective of ``M``).  One box over the whole envelope, upper ends of the taped
objectives (base coordinates / body frames / double angles): the UR5's
``l_m`` 1.0e4 / 50.2 / 16.7 (reached 3.93), its relaxation 3.5e7 / 900 / 105
(reached 15.4, a square), ``k_c`` 5.9e7 / 1,182 / 154 (reached 2.37); the
PUMA-6's ``l_m`` 1,172 / 33.3 / 6.58 (reached 2.92), relaxation 5.1e5 / 466
/ 22.9, ``k_c`` 1.6e6 / 695 / 30.2 (reached 1.85).  The graph is smaller too
(operations of M: UR5 433 against 1,382, PUMA-6 508 against 1,262, Panda 998
against 1,974).  At points the two agree to 3e-15 in M and 2e-14 in G.

It is the one graph of a chain (the plant's
``M`` and ``G`` are the same functions, so a second graph for the bounds
engine would only cost its build and keep a wrapping form alive).

Properties that hold by construction
------------------------------------
``M`` is symmetric because it is assembled so (``M_ji`` is ``M_ij``); ``Mdot - 2C`` is
skew-symmetric for the Christoffel ``C`` of any symmetric ``M``; ``M qddot +
C qdot + G`` is linear in the standard parameters ``(m, h, I_O)`` of each
body and in the armatures, because every formula above is.  These are
statements about the algorithm, so :func:`by_construction` reports them
without checking entries (the exact checks of :mod:`verify.properties` stay
in use for the closed forms of small models).

Data as inputs, for sound interval tapes
----------------------------------------
CasADi folds constant subexpressions in double precision.  So that the
interval tapes of the bounds engine enclose the model *as written in the
file* (decimal numbers, ``cos`` of an rpy angle), every number of the
description that is not a small integer enters the graph as an input symbol
(``data``), with its exact value kept as a rational or a sympy expression:
the plant substitutes the nearest doubles, a tape encloses each data value
outward (:meth:`ChainDynamics.data_enclosures`).  Interval parameters (a
payload mass, a scaled link mass) are a second input vector ``p``.

Plan for the bounds engine
--------------------------
Measured on the six-joint PUMA 560: the SX graph of ``M, C, G`` builds in
0.1 s (M 508 operations, C 1,605, G 107; 1,262, 8,556 and 203 in base
coordinates), and converting the base-coordinate
graph to sympy with the sharing kept took 2.5 s for M alone (its first entry
printed as 32,000 characters), but printing or differentiating C as sympy trees did not finish
in 300 s: shared nodes become trees.
So the tapes of the bounds engine are compiled from the SX graph directly
(:meth:`verify.bounds.compile.Tape.from_casadi`), one instruction per SX
node, with the same interval and jet semantics; the derivative functions
the constants need (``dM/dq_j``, ``C_j = dC/dqdot_j``, ``dG/dq``) come from
:meth:`ChainDynamics.functions` by algorithmic differentiation of the same
graph.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import casadi as ca
import numpy as np
import sympy as sp

__all__ = [
    "Body",
    "ChainDynamics",
    "ChainJoint",
    "ChainModel",
    "by_construction",
    "rpy_matrix",
]


def rpy_matrix(rpy: Sequence[sp.Expr]) -> sp.ImmutableMatrix:
    """The exact rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` of a URDF ``rpy`` triple."""
    r, p, y = (sp.nsimplify(v) if not isinstance(v, sp.Basic) else v for v in rpy)
    cr, sr, cp, spp, cy, sy = sp.cos(r), sp.sin(r), sp.cos(p), sp.sin(p), sp.cos(y), sp.sin(y)
    return sp.ImmutableMatrix(
        [
            [cy * cp, cy * spp * sr - sy * cr, cy * spp * cr + sy * sr],
            [sy * cp, sy * spp * sr + cy * cr, sy * spp * cr - cy * sr],
            [-spp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class Body:
    """Standard inertial parameters of a rigid body in a frame (exact sympy values).

    Attributes
    ----------
    name : str
        The link the body belongs to (a lumped fixed link keeps its own name).
    mass : sympy.Expr
    first_moment : tuple of 3 sympy.Expr
        ``h = m c``.
    inertia : sympy.ImmutableMatrix
        ``I_O``, about the frame origin, in the frame's axes.
    """

    name: str
    mass: sp.Expr
    first_moment: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: sp.ImmutableMatrix

    @classmethod
    def from_com(
        cls,
        name: str,
        mass: sp.Expr,
        com: Sequence[sp.Expr],
        inertia_com: sp.MatrixBase,
        rotation: sp.MatrixBase | None = None,
    ) -> Body:
        """A body given by its mass, centre of mass and inertia about the centre of mass.

        ``rotation`` (the URDF inertial ``rpy``) turns the principal frame of
        ``inertia_com`` into the body frame.
        """
        c = sp.Matrix(com)
        Ic = sp.Matrix(inertia_com)
        if rotation is not None:
            R = sp.Matrix(rotation)
            Ic = R * Ic * R.T
        shift = mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
        return cls(
            name,
            mass,
            tuple(mass * ci for ci in c),
            sp.ImmutableMatrix(Ic + shift),
        )

    def transformed(self, rotation: sp.MatrixBase, translation: Sequence[sp.Expr]) -> Body:
        """The same body seen from a parent frame ``x_parent = R x + t``."""
        R, t = sp.Matrix(rotation), sp.Matrix(translation)
        m = self.mass
        h = R * sp.Matrix(self.first_moment)
        # parallel-axis form of I about the new origin: I_O' = R I_O R^T + m(|t|^2 - t t^T)
        # + (2 t.h 1 - t h^T - h t^T) with h = R h_old (the cross terms of |t + x|^2)
        inertia = (
            R * sp.Matrix(self.inertia) * R.T
            + m * ((t.T * t)[0, 0] * sp.eye(3) - t * t.T)
            + 2 * (t.T * h)[0, 0] * sp.eye(3)
            - t * h.T
            - h * t.T
        )
        return Body(self.name, m, tuple(t * m + h), sp.ImmutableMatrix(inertia))

    def plus(self, other: Body) -> Body:
        """Two bodies in the same frame as one (their standard parameters add)."""
        return Body(
            self.name,
            self.mass + other.mass,
            tuple(a + b for a, b in zip(self.first_moment, other.first_moment, strict=True)),
            sp.ImmutableMatrix(sp.Matrix(self.inertia) + sp.Matrix(other.inertia)),
        )


@dataclass(frozen=True)
class ChainJoint:
    """One moving joint of a serial chain and the body it carries.

    Attributes
    ----------
    name : str
    kind : {"revolute", "prismatic"}
    rotation, translation : exact origin of the joint frame in the parent body's frame
    axis : tuple of 3 sympy.Expr, a unit vector in the joint frame
    body : Body
        Everything rigidly attached after the joint (fixed links lumped), in the joint frame.
    lower, upper : float
        Joint range.
    armature : sympy.Expr
        Motor inertia reflected to the joint.
    """

    name: str
    kind: Literal["revolute", "prismatic"]
    rotation: sp.ImmutableMatrix
    translation: tuple[sp.Expr, sp.Expr, sp.Expr]
    axis: tuple[sp.Expr, sp.Expr, sp.Expr]
    body: Body
    lower: float
    upper: float
    armature: sp.Expr = sp.S.Zero


@dataclass(frozen=True)
class ChainModel:
    """A serial chain: the description from which :class:`ChainDynamics` builds the graph.

    Attributes
    ----------
    joints : tuple of ChainJoint, base to tip
    base : Body or None
        Bodies fixed to the base (they do not enter the dynamics; kept for the record).
    gravity : tuple of 3 sympy.Expr, gravitational acceleration in the base frame
    parameters : tuple of sympy.Symbol
        Interval parameters the bodies may depend on.
    """

    joints: tuple[ChainJoint, ...]
    gravity: tuple[sp.Expr, sp.Expr, sp.Expr]
    parameters: tuple[sp.Symbol, ...] = ()
    base: Body | None = None

    @property
    def n(self) -> int:
        """Number of moving joints."""
        return len(self.joints)


def _is_small_integer(value: sp.Expr) -> bool:
    return isinstance(value, sp.Integer) and abs(int(value)) <= 2


@dataclass
class _Graph:
    """Converts exact sympy data into SX, each distinct data value one input symbol."""

    parameters: Mapping[sp.Symbol, ca.SX]
    values: list[sp.Expr] = field(default_factory=list)
    symbols: list[ca.SX] = field(default_factory=list)
    _memo: dict[sp.Expr, ca.SX] = field(default_factory=dict)

    def scalar(self, value: sp.Expr) -> ca.SX:
        value = sp.sympify(value)
        if _is_small_integer(value):
            return ca.SX(int(value))
        if value.free_symbols:
            return self._expression(value)
        cached = self._memo.get(value)
        if cached is None:
            cached = ca.SX.sym(f"d{len(self.values)}")
            self.values.append(value)
            self.symbols.append(cached)
            self._memo[value] = cached
        return cached

    def _expression(self, expr: sp.Expr) -> ca.SX:
        # polynomial in the interval parameters with exact coefficients
        if isinstance(expr, sp.Symbol):
            return self.parameters[expr]
        if isinstance(expr, sp.Add):
            total = ca.SX(0)
            for term in expr.args:
                total = total + self.scalar(term)
            return total
        if isinstance(expr, sp.Mul):
            product = ca.SX(1)
            for factor in expr.args:
                product = product * self.scalar(factor)
            return product
        if isinstance(expr, sp.Pow) and isinstance(expr.exp, sp.Integer) and expr.exp > 0:
            base = self.scalar(expr.base)
            result = base
            for _ in range(int(expr.exp) - 1):
                result = result * base
            return result
        raise ValueError(f"unsupported parameter expression {expr}")

    def vector(self, values: Sequence[sp.Expr]) -> ca.SX:
        return ca.vertcat(*(self.scalar(v) for v in values))

    def matrix(self, values: sp.MatrixBase) -> ca.SX:
        rows = [ca.horzcat(*(self.scalar(values[i, j]) for j in range(3))) for i in range(3)]
        return ca.vertcat(*rows)


def _skew(a: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -a[2], a[1]),
        ca.horzcat(a[2], 0, -a[0]),
        ca.horzcat(-a[1], a[0], 0),
    )


def _shift(m: ca.SX, h: ca.SX, t: ca.SX) -> ca.SX:
    """Change of the inertia about a body's origin to the point ``-t`` from it (base origin).

    ``I_0 = I_o + m (|t|^2 1 - t t^T) + 2 (t . h) 1 - t h^T - h t^T`` for a body whose frame
    origin sits at ``t`` and whose first moment about it is ``h`` (cf. ``Body.transformed``).
    """
    eye = ca.SX.eye(3)
    return m * (ca.dot(t, t) * eye - t @ t.T) + 2 * ca.dot(t, h) * eye - t @ h.T - h @ t.T


def _axis_rotation(axis: ca.SX, angle: ca.SX, unit: int | None) -> ca.SX:
    """Rotation by ``angle`` about a unit ``axis`` (Rodrigues); a coordinate axis directly."""
    c, s = ca.cos(angle), ca.sin(angle)
    if unit is not None:
        sign = 1 if unit > 0 else -1
        k = abs(unit) - 1
        i, j = [m for m in range(3) if m != k]
        R = ca.SX.eye(3)
        R[i, i] = c
        R[j, j] = c
        # right-handed about +e_k: (i, j) cyclic after k
        ss = sign * s if (k, i, j) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -sign * s
        R[i, j] = -ss
        R[j, i] = ss
        return R
    K = _skew(axis)
    return ca.SX.eye(3) + s * K + (1 - c) * (K @ K)


def _unit_axis(axis: Sequence[sp.Expr]) -> int | None:
    """+-(k+1) when ``axis`` is +-e_k exactly, else None."""
    nonzero = [k for k, a in enumerate(axis) if a != 0]
    if len(nonzero) == 1 and abs(axis[nonzero[0]]) == 1:
        k = nonzero[0]
        return (k + 1) if axis[k] > 0 else -(k + 1)
    return None


_Standard = tuple[ca.SX, ca.SX, ca.SX]
"""Standard parameters ``(m, h, I_O)`` of a body in some frame."""


@dataclass(frozen=True)
class _Frame:
    """Joint ``i``'s transform to its parent frame and the body it carries, in its own frame.

    ``x_parent = rotation x + translation``: the rotation reads ``q_i`` for a
    revolute joint, the translation for a prismatic one; nothing else does.
    ``body`` is ``(m, h, I_O)`` of the joint's body in its own frame.  ``turn``
    is ``(fixed, angle, k)`` when ``rotation = fixed R_k(angle)``, a rotation
    about the coordinate axis ``e_k`` (``angle = +-q_i``), else None.
    """

    rotation: ca.SX
    translation: ca.SX
    axis: ca.SX
    revolute: bool
    body: _Standard
    turn: tuple[ca.SX, ca.SX, int] | None = None


def _to_parent(frame: _Frame, body: _Standard) -> _Standard:
    """Standard parameters ``(m, h, I_O)`` in joint ``i``'s frame seen from its parent's."""
    m, h, inertia = body
    R, t = frame.rotation, frame.translation
    h_rotated = R @ h
    # the parallel-axis form of Body.transformed
    shifted = _rotated(frame, inertia) + _shift(m, h_rotated, t)
    return m, h_rotated + m * t, shifted


def _rotated(frame: _Frame, inertia: ca.SX) -> ca.SX:
    """``R I R^T`` of a symmetric ``I``; about a coordinate axis in double-angle form.

    For ``R_k(a)`` the entries in the plane of rotation are ``mean + half cos 2a
    - I_ij sin 2a`` and the like (``mean, half = (I_ii +- I_jj) / 2``), each
    reading ``cos 2a`` and ``sin 2a`` once, where the product form reads ``c^2,
    cs, s^2`` separately and an interval evaluation loses their dependency; and
    a body symmetric about the axis (``I_ii = I_jj``, ``I_ij = 0``, the same
    data) gives entries that structurally do not read the angle at all.
    """
    if frame.turn is None:
        return frame.rotation @ inertia @ frame.rotation.T
    fixed, angle, k = frame.turn
    i, j = (k + 1) % 3, (k + 2) % 3
    C, S = ca.cos(2 * angle), ca.sin(2 * angle)
    c, s = ca.cos(angle), ca.sin(angle)
    mean = (inertia[i, i] + inertia[j, j]) / 2
    half = (inertia[i, i] - inertia[j, j]) / 2
    X = ca.SX.zeros(3, 3)
    X[i, i] = mean + half * C - inertia[i, j] * S
    X[j, j] = mean - half * C + inertia[i, j] * S
    X[i, j] = half * S + inertia[i, j] * C
    X[j, i] = X[i, j]
    X[i, k] = c * inertia[i, k] - s * inertia[j, k]
    X[k, i] = X[i, k]
    X[j, k] = s * inertia[i, k] + c * inertia[j, k]
    X[k, j] = X[j, k]
    X[k, k] = inertia[k, k]
    return fixed @ X @ fixed.T


def _composites(frames: Sequence[_Frame]) -> list[_Standard]:
    """``(m, h, I_O)`` of everything beyond each joint, in that joint's own frame, tip first.

    ``I^C_i = I_i + X_{i+1}^T I^C_{i+1} X_{i+1}``: each step reads one joint.
    """
    composite = [frame.body for frame in frames]
    for i in reversed(range(len(frames) - 1)):
        m, h, inertia = composite[i]
        mc, hc, ic = _to_parent(frames[i + 1], composite[i + 1])
        composite[i] = (m + mc, h + hc, inertia + ic)
    return composite


def _mass_matrix(
    frames: Sequence[_Frame], composites: Sequence[_Standard], armature: Sequence[ca.SX]
) -> ca.SX:
    """``M`` by the composite-rigid-body algorithm in the bodies' own frames.

    Joint ``i``'s unit motion ``s_i`` (``(axis, 0)`` about, ``(0, axis)``
    along its axis through its frame's origin) moves the composite beyond it
    with the spatial momentum ``F = I^C_i s_i`` (angular about the origin,
    linear); ``M_ij = s_j . F`` with ``F`` carried to joint ``j``'s frame one
    joint at a time, as a wrench: ``f' = R f``, ``n' = R n + t x f'``.
    """
    n = len(frames)
    M = ca.SX.zeros(n, n)
    for i, (m, h, inertia) in enumerate(composites):
        axis = frames[i].axis
        if frames[i].revolute:
            moment, force = inertia @ axis, ca.cross(axis, h)
        else:
            moment, force = ca.cross(h, axis), m * axis
        for j in range(i, -1, -1):
            M[i, j] = ca.dot(frames[j].axis, moment if frames[j].revolute else force)
            M[j, i] = M[i, j]
            if j > 0:
                force = frames[j].rotation @ force
                moment = frames[j].rotation @ moment + ca.cross(frames[j].translation, force)
        if not armature[i].is_zero():
            M[i, i] = M[i, i] + armature[i]
    return M


def _gravity_torques(
    frames: Sequence[_Frame], composites: Sequence[_Standard], gravity: ca.SX
) -> ca.SX:
    """``G_i = dP/dq_i``: the gravity torque (force) of the composite about (along) axis ``i``.

    In joint ``i``'s own frame: ``-axis . (h^C_i x g_i)`` for a revolute joint,
    ``-axis . (m^C_i g_i)`` for a prismatic one, with the gravity ``g_i =
    R_i^T g_{i-1}`` carried from the base one joint at a time.
    """
    G = ca.SX.zeros(len(frames))
    local = gravity
    for i, (m, h, _) in enumerate(composites):
        local = frames[i].rotation.T @ local
        axis = frames[i].axis
        G[i] = -ca.dot(axis, ca.cross(h, local)) if frames[i].revolute else -ca.dot(axis, m * local)
    return G


class ChainDynamics:
    """M(q), C(q, qdot), G(q) of a :class:`ChainModel` as one CasADi SX graph.

    Parameters
    ----------
    chain : ChainModel

    Attributes
    ----------
    q, qd : casadi.SX, shape (n, 1)
    p : casadi.SX
        Interval parameters, in the order of ``chain.parameters``.
    data : casadi.SX
        The description's numbers (see the module docstring), values in ``data_values``.
    M, C, G : casadi.SX
        Functions of ``q, qd, p, data``.
    """

    def __init__(self, chain: ChainModel) -> None:
        self.chain = chain
        n = chain.n
        self.q = ca.SX.sym("q", n)
        self.qd = ca.SX.sym("qd", n)
        self.p = ca.SX.sym("p", len(chain.parameters))
        graph = _Graph({s: self.p[k] for k, s in enumerate(chain.parameters)})
        gravity = graph.vector(chain.gravity)

        # Forward kinematics in base coordinates, for the Newton-Euler recursion, and each
        # joint's transform to its parent (``x_parent = E x + t``), for the recursions of
        # M and G in the bodies' own frames.
        R = ca.SX.eye(3)
        o = ca.SX.zeros(3)
        axes: list[ca.SX] = []
        origins: list[ca.SX] = []
        self._bodies: list[_Standard] = []  # (m, h_w, I_w) per joint
        frames: list[_Frame] = []
        for i, joint in enumerate(chain.joints):
            translation = graph.vector(joint.translation)
            rotation = graph.matrix(joint.rotation)
            o = o + R @ translation  # the origin's xyz is in the parent frame
            R = R @ rotation
            axis = graph.vector(joint.axis)
            z = R @ axis
            body = joint.body
            m = graph.scalar(body.mass)
            first_moment = graph.vector(body.first_moment)
            inertia = graph.matrix(body.inertia)
            local = (m, first_moment, inertia)
            if joint.kind == "revolute":
                motion = _axis_rotation(axis, self.q[i], _unit_axis(joint.axis))
                R = R @ motion
                unit = _unit_axis(joint.axis)
                turn = None
                if unit is not None:
                    turn = (rotation, self.q[i] if unit > 0 else -self.q[i], abs(unit) - 1)
                frames.append(_Frame(rotation @ motion, translation, axis, True, local, turn))
            else:
                o = o + z * self.q[i]
                slid = translation + rotation @ axis * self.q[i]
                frames.append(_Frame(rotation, slid, axis, False, local))
            axes.append(z)
            origins.append(o)
            self._bodies.append((m, R @ first_moment, R @ inertia @ R.T))

        armature = [graph.scalar(j.armature) for j in chain.joints]
        composites = _composites(frames)
        self.M = _mass_matrix(frames, composites, armature)
        self.G = _gravity_torques(frames, composites, gravity)
        self._axes, self._origins, self._gravity = axes, origins, gravity
        self._armature = armature
        self.data = ca.vertcat(*graph.symbols) if graph.symbols else ca.SX.zeros(0)
        self.data_values: tuple[sp.Expr, ...] = tuple(graph.values)

    def inverse_dynamics(self, qd: ca.SX, qdd: ca.SX, gravity: bool = True) -> ca.SX:
        """``M(q) qdd + C(q, qd) qd (+ G(q))`` by the recursive Newton-Euler algorithm.

        O(n) in the joints, against the O(n^3) of forming C: the plant's
        closed loops only ever need ``C(q, v) v``, which is this with
        ``qdd = 0`` and no gravity.  Everything is in base coordinates, with
        moments about each body's frame origin; gravity enters as an upward
        acceleration of the base.  ``q`` is ``self.q``.
        """
        n = self.chain.n
        omega = ca.SX.zeros(3)
        alpha = ca.SX.zeros(3)
        accel = -self._gravity if gravity else ca.SX.zeros(3)
        previous = ca.SX.zeros(3)
        wrenches = []
        for i, joint in enumerate(self.chain.joints):
            z, o = self._axes[i], self._origins[i]
            r = o - previous
            # the origin of frame i is carried by body i-1 (and slides along z if prismatic)
            accel = accel + ca.cross(alpha, r) + ca.cross(omega, ca.cross(omega, r))
            if joint.kind == "revolute":
                alpha = alpha + z * qdd[i] + ca.cross(omega, z) * qd[i]
                omega = omega + z * qd[i]
            else:
                accel = accel + z * qdd[i] + 2 * ca.cross(omega, z) * qd[i]
            previous = o
            m, h, inertia = self._bodies[i]
            force = m * accel + ca.cross(alpha, h) + ca.cross(omega, ca.cross(omega, h))
            moment = inertia @ alpha + ca.cross(omega, inertia @ omega) + ca.cross(h, accel)
            wrenches.append((force, moment))
        tau = ca.SX.zeros(n)
        force, moment = ca.SX.zeros(3), ca.SX.zeros(3)
        for i in reversed(range(n)):
            if i < n - 1:
                moment = moment + ca.cross(self._origins[i + 1] - self._origins[i], force)
            force = force + wrenches[i][0]
            moment = moment + wrenches[i][1]
            along = moment if self.chain.joints[i].kind == "revolute" else force
            tau[i] = ca.dot(self._axes[i], along) + self._armature[i] * qdd[i]
        return tau

    @cached_property
    def C(self) -> ca.SX:
        """The Christoffel matrix of ``M``, formed when first asked for.

        Its n^3 derivative terms cost more than M and G together (4 of the
        5.8 s that listing the bundled models took went here), and listing,
        describing or checking a model's hypotheses never reads it.
        """
        n = self.chain.n
        M = self.M
        dM = [ca.jacobian(M, self.q[i]) for i in range(n)]  # each (n*n) x 1, column-major
        dMq = [ca.reshape(d, n, n) for d in dM]
        C = ca.SX.zeros(n, n)
        for k in range(n):
            for j in range(n):
                entry = 0
                for i in range(n):
                    c_ijk = (dMq[i][k, j] + dMq[j][k, i] - dMq[k][i, j]) / 2
                    entry = entry + c_ijk * self.qd[i]
                C[k, j] = entry
        return C

    @cached_property
    def data_floats(self) -> np.ndarray:
        """The data values rounded to the nearest doubles (for the plant)."""
        return np.array([float(sp.N(v, 30)) for v in self.data_values], dtype=float)

    def functions(self) -> dict[str, ca.Function]:
        """CasADi functions of ``(q, qd, p, data)``: M, C, G and ``Cqd = C qdot``."""
        args = [self.q, self.qd, self.p, self.data]
        names = ["q", "qd", "p", "data"]
        out = {}
        for label, expr in (
            ("M", self.M),
            ("C", self.C),
            ("G", self.G),
            ("Cqd", self.C @ self.qd),
        ):
            out[label] = ca.Function(label, args, [expr], names, [label])
        return out

    def evaluate(
        self, name: str, q: np.ndarray, qd: np.ndarray | None = None, parameters=None
    ) -> np.ndarray:
        """``M``, ``C``, ``G`` or ``Cqd`` at states of shape (..., n), vectorised.

        Returns shape (..., n, n) for M and C, (..., n) for G and Cqd.
        """
        fn = self.numeric(parameters)[name]
        q = np.asarray(q, dtype=float)
        shape, n = q.shape[:-1], self.chain.n
        flat = q.reshape(-1, n).T
        count = flat.shape[1]
        args = [flat]
        if name in ("C", "Cqd"):
            args.append(np.broadcast_to(np.asarray(qd, dtype=float), q.shape).reshape(-1, n).T)
        out = np.asarray(fn.map(count)(*args))
        if name in ("M", "C"):
            return out.T.reshape(*shape, n, n).swapaxes(-1, -2) if count else out
        return out.T.reshape(*shape, n)

    def numeric(self, parameters: Sequence[float] | None = None) -> dict[str, ca.Function]:
        """M(q), C(q, qd), G(q), Cqd(q, qd) with parameters and data fixed to floats.

        ``coriolis(q, qd)`` is the same ``C(q, qd) qd`` by :meth:`inverse_dynamics`.
        """
        p = np.zeros(0) if parameters is None else np.asarray(parameters, dtype=float)
        if p.size != self.p.size1():
            raise ValueError(f"expected {self.p.size1()} parameter values, got {p.size}")
        q, qd = self.q, self.qd
        qdd = ca.SX.sym("qdd", self.chain.n)
        fixed = ca.substitute(
            [self.M, self.C, self.G, self.C @ qd, self.inverse_dynamics(qd, qdd * 0, False)],
            [self.p, self.data],
            [ca.DM(p), ca.DM(self.data_floats)],
        )
        return {
            "M": ca.Function("M", [q], [fixed[0]]),
            "C": ca.Function("C", [q, qd], [fixed[1]]),
            "G": ca.Function("G", [q], [fixed[2]]),
            "Cqd": ca.Function("Cqd", [q, qd], [fixed[3]]),
            "coriolis": ca.Function("coriolis", [q, qd], [fixed[4]]),
        }


def by_construction(chain: ChainModel) -> dict[str, str]:
    """Properties of :class:`ChainDynamics` that hold by construction, with the reason.

    Keys are property ids of :mod:`verify.properties`.
    """
    return {
        "inertia_symmetric": (
            "M is assembled symmetric: M_ji is set to M_ij = s_j . (I^C_i s_i) of the "
            "composite-rigid-body algorithm (in the bodies' own frames), plus a diagonal "
            "armature"
        ),
        "skew_symmetric": (
            "C is the Christoffel matrix of the symmetric M (algorithmic derivatives of the "
            "same graph), for which Mdot - 2C is skew-symmetric"
        ),
        "christoffel_consistent": "C is built as the Christoffel matrix of M",
        "gravity_is_gradient": (
            "G_i = dP/dq_i of the potential P = -gravity . sum (m o + R h): the gravity "
            "torque of the composite beyond joint i about its axis"
        ),
        "coriolis_symmetric": (
            "the Christoffel symbols c_ijk are symmetric in i, j, so C(q, x) y = C(q, y) x"
        ),
        "linear_parametrization": (
            f"M qddot + C qdot + G is linear in the standard parameters (m, h, I_O) of each "
            f"of the {chain.n} bodies and in the armatures: every term of the build is one "
            "of them times a function of q, qdot and qddot alone"
        ),
    }
