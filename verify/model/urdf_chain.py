"""The serial chain of moving joints in a URDF tree, with everything fixed lumped into its bodies.

Robots ship URDF files as trees: a massless ``base`` frame beside the first
joint, a tool flange, an F/T sensor, a gripper whose fingers are joints of
their own.  The dynamics built here (:mod:`verify.model.chain`) is that of a
serial chain, so the tree is read as Pinocchio's fixed-base model reads it,
and refused where that model is not a serial chain.

Plan
----
1. **The tree.**  One root link; every other link has one parent joint.
   Joint kinds: ``revolute``, ``continuous`` (range one full turn,
   ``[-pi, pi]``) and ``prismatic`` move; ``fixed`` does not; anything else
   (``floating``, ``planar``) is refused.  An overlay's ``lock = { joint =
   value }`` makes a moving joint fixed at that value: its motion at the value
   becomes part of its origin (a rotation ``cos v``, ``sin v`` kept exact as
   sympy values; a translation ``v axis``).
2. **One path of moving joints.**  At every link at most one child subtree may
   hold moving joints.  Otherwise the other subtrees (the side branches: the
   fingers of a gripper, the second arm of a torso) are refused in one line
   that names their moving joints and the overlay key that locks them.  The
   chain continues into the subtree with strictly the most moving joints;
   when several tie, into the first of them, unless they hold one joint each
   (fingers), in which case all are locked and the chain ends at that link.
3. **Mimic joints** (``<mimic>`` on a moving joint) are not independent
   coordinates and are not modelled: one left moving is refused with its
   leader and the lock key.  A fixed or locked joint that declares a
   ``<mimic>`` of a joint that moves (the fingers of a gripper written as
   fixed joints for a simulator's plugin) is refused with the key that locks
   the leader: read as fixed, the fingers would not follow it.
4. **Lumping.**  Every link is attached, in a depth-first walk in the file's
   joint order, to the last moving joint above it (its body, expressed in the
   joint's frame by the exact accumulated transform of the fixed and locked
   joints between), or to the base when no moving joint is above it.  The
   base never moves: the root's inertial and everything fixed to it are
   ignored (a note says so).  Links may have no inertial or a massless one (a
   frame); a negative mass or a non-finite number is refused wherever it is.
   For a serial chain this is the same walk, in the same order, as the chain
   reader it replaces, so the bodies, and every data value of the graph, are
   unchanged.
5. **Physicality of each moving body, after lumping** (a point mass fixed to
   a massive link is fine; what enters M is the lumped body): its mass
   positive and its inertia about its centre of mass, ``I_c``, with principal
   moments satisfying the triangle inequalities, decided exactly on
   ``m I_c = m I_O - (|h|^2 1 - h h^T)`` (``tr/2 - I`` positive semidefinite is
   the triangle inequalities, which imply ``I_c`` positive semidefinite: a thin
   rod or a point mass is physical).  A violation is refused with the
   principal moments and the overlay option ``repair_inertia = "nearest"``.
6. **The repair** raises the two smaller principal moments by half the
   deficit ``c - a - b`` each, axes kept: the nearest tensor (Frobenius) of
   the same axes whose moments satisfy the inequalities.  So that it holds
   exactly, the added tensor is ``s (1 - u u^T / |u|^2)`` with ``u`` the
   largest moment's axis rounded to rationals and ``s`` the exact least value
   (``-|u|^2 / (u^T T^-1 u)`` for ``T = tr(I_c)/2 - I_c``, by the matrix
   determinant lemma); the change is reported as a changed input.

Signs of values containing the cosine of a lock angle are decided by sympy's
evaluation at 60 significant digits (a value below 1e-50 in magnitude counts
as zero); all other values are rationals and are decided exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from verify.errors import InputError
from verify.model.chain import Body, ChainJoint

__all__ = ["ChainReading", "TreeOptions", "serial_chain"]

_MOVING = ("revolute", "continuous", "prismatic")


class _NotFinite(ValueError):
    """A NaN or infinite number in the file (reported with the element it was in)."""


def _exact(value: float) -> sp.Rational:
    """A finite double as the rational it is exactly."""
    if not math.isfinite(float(value)):
        raise _NotFinite(value)
    f = Fraction(float(value))
    return sp.Rational(f.numerator, f.denominator)


@dataclass(frozen=True)
class TreeOptions:
    """What an overlay adds to the reading of a tree (module docstring).

    Attributes
    ----------
    lock : mapping of joint name to its value (rad or m)
    repair_inertia : bool
        ``repair_inertia = "nearest"``: repair a moving body that violates the
        triangle inequality instead of refusing it.
    ranges : mapping of joint name to (lower, upper), either None when not given
        The overlay's joint range, which replaces the file's before it is checked.
    extra : mapping of link name to Body
        Bodies added to a link (a payload).
    scale : mapping of link name to a factor on its mass and inertia
    """

    lock: Mapping[str, sp.Rational] = field(default_factory=dict)
    repair_inertia: bool = False
    ranges: Mapping[str, tuple[float | None, float | None]] = field(default_factory=dict)
    extra: Mapping[str, Body] = field(default_factory=dict)
    scale: Mapping[str, sp.Expr] = field(default_factory=dict)


@dataclass(frozen=True)
class ChainReading:
    """The moving joints with their lumped bodies, the reading notes and the changed inputs."""

    joints: tuple[ChainJoint, ...]
    notes: tuple[str, ...]
    changed: tuple[str, ...]


def _sign(value: sp.Expr) -> int:
    """-1, 0 or 1 (exact for rationals; see the module docstring otherwise)."""
    value = sp.sympify(value)
    if value.is_Rational:
        return int(sp.sign(value))
    number = value.evalf(60)
    if abs(number) < sp.Float("1e-50"):
        return 0
    return 1 if number > 0 else -1


def _transform(matrix: Any) -> tuple[sp.Matrix, sp.Matrix]:
    if matrix is None:
        return sp.eye(3), sp.zeros(3, 1)
    rows = np.asarray(matrix, dtype=float)
    R = sp.Matrix(3, 3, [_exact(v) for v in rows[:3, :3].ravel()])
    t = sp.Matrix([_exact(v) for v in rows[:3, 3]])
    return R, t


def _rotation(axis: Sequence[sp.Expr], angle: sp.Expr) -> sp.Matrix:
    """The exact rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    if angle == 0:
        return sp.eye(3)
    x, y, z = axis
    K = sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return sp.eye(3) + sp.sin(angle) * K + (1 - sp.cos(angle)) * (K * K)


def _format(value: float) -> str:
    return f"{value:.6g}"


class _Tree:
    """A parsed URDF tree as links, parent joints and children (module docstring, step 1)."""

    def __init__(self, robot, file: str, options: TreeOptions) -> None:
        self.file = file
        self.options = options
        self.links = {link.name: link for link in robot.links}
        self.joints = {joint.name: joint for joint in robot.joints}
        self.children: dict[str, list] = {name: [] for name in self.links}
        parents: dict[str, str] = {}
        for joint in robot.joints:
            for end in (joint.parent, joint.child):
                if end not in self.links:
                    raise InputError(file, f"joint[{joint.name}]", f"unknown link {end!r}")
            if joint.child in parents:
                raise InputError(file, f"link[{joint.child}]", "has two parent joints")
            parents[joint.child] = joint.name
            self.children[joint.parent].append(joint)
        roots = [name for name in self.links if name not in parents]
        if len(roots) != 1:
            raise InputError(file, "robot", f"expected one root link, found {len(roots)}")
        self.root = roots[0]
        for name in options.lock:
            joint = self.joints.get(name)
            if joint is None:
                raise InputError(file, f"lock.{name}", "no such joint in the URDF")
            if joint.type not in _MOVING:
                raise InputError(file, f"lock.{name}", f"a {joint.type} joint cannot be locked")
        for joint in robot.joints:
            if joint.type not in (*_MOVING, "fixed"):
                raise InputError(
                    file, f"joint[{joint.name}].type", f"{joint.type!r} joints are not supported"
                )
        self.moving_below: dict[str, int] = {}
        self._count()

    def moves(self, joint) -> bool:
        """A joint that is a coordinate of the chain: moving and not locked."""
        return joint.type in _MOVING and joint.name not in self.options.lock

    def _count(self) -> None:
        """``moving_below[link]``: the moving joints in the subtree below each link."""
        # iterative post-order: a file may nest links deeper than Python's recursion limit
        order, stack = [], [self.root]
        while stack:
            name = stack.pop()
            order.append(name)
            stack.extend(j.child for j in self.children[name])
        for name in reversed(order):
            self.moving_below[name] = sum(
                self.moves(j) + self.moving_below[j.child] for j in self.children[name]
            )

    def branch_moving(self, joint) -> list[str]:
        """The moving joints of the subtree that ``joint`` starts, itself included."""
        found, stack = [], [joint]
        while stack:
            j = stack.pop()
            if self.moves(j):
                found.append(j.name)
            stack.extend(reversed(self.children[j.child]))
        return found

    def path(self) -> list:
        """The joints from the root along the chain of moving joints (step 2), or a refusal."""
        side: list = []
        where = None
        link = self.root
        path = []
        while True:
            below = self.children[link]
            branches = [j for j in below if self.moves(j) or self.moving_below[j.child]]
            if not branches:
                break
            if len(branches) > 1:
                counts = [self.moves(j) + self.moving_below[j.child] for j in branches]
                top = max(counts)
                tied = [j for j, c in zip(branches, counts, strict=True) if c == top]
                main = None if len(tied) > 1 and top == 1 else tied[0]
                side += [j for j in branches if j is not main]
                where = where or link
                if main is None:
                    break
                branches = [main]
            path.append(branches[0])
            link = branches[0].child
        if side:
            names = [n for j in side for n in self.branch_moving(j)]
            raise InputError(
                self.file,
                f"link[{where}]",
                "moving side branches beside the chain (only a serial chain of moving joints "
                "is supported): lock them in a TOML overlay: lock = { "
                + ", ".join(f"{n} = {self.suggested(n)}" for n in names)
                + " }",
            )
        return path

    def suggested(self, name: str) -> str:
        """A value to lock a joint at in a refusal's example: 0, or the nearer end of its range."""
        limit = self.joints[name].limit
        if self.joints[name].type == "continuous" or limit is None:
            return "0"
        lower = limit.lower if limit.lower is not None else 0.0
        upper = limit.upper if limit.upper is not None else 0.0
        return _format(min(max(0.0, lower), upper))


def _mimic_checks(tree: _Tree, path: Sequence) -> None:
    """Step 3 of the module docstring."""
    on_path = {j.name for j in path if tree.moves(j)}
    for joint in tree.joints.values():
        if joint.mimic is None:
            continue
        leader = joint.mimic.joint
        multiplier = joint.mimic.multiplier if joint.mimic.multiplier is not None else 1.0
        coupling = f"q = {_format(multiplier)} q_{leader} + {_format(joint.mimic.offset or 0.0)}"
        if joint.name in on_path:
            raise InputError(
                tree.file,
                f"joint[{joint.name}].mimic",
                f"mimics {leader} ({coupling}): a mimic joint is not an independent coordinate "
                f"and is not modelled; lock both in a TOML overlay: lock = {{ {leader} = "
                f"{tree.suggested(leader)}, {joint.name} = {tree.suggested(joint.name)} }}",
            )
        if leader in on_path:
            kind = "locked" if joint.name in tree.options.lock else joint.type
            raise InputError(
                tree.file,
                f"joint[{joint.name}].mimic",
                f"a {kind} joint that mimics {leader} ({coupling}), which moves: read as "
                f"{kind} it would not follow; lock {leader} in a TOML overlay: lock = "
                f"{{ {leader} = {tree.suggested(leader)} }}",
            )


class _Walk:
    """Steps 4 to 6 of the module docstring along the path of :meth:`_Tree.path`."""

    def __init__(self, tree: _Tree, path: Sequence) -> None:
        self.tree = tree
        self.file = tree.file
        self.options = tree.options
        self.on_path = {j.name for j in path if tree.moves(j)}
        self.notes: list[str] = []
        self.changed: list[str] = []
        self.joints: list[dict[str, Any]] = []
        self.lumped: dict[int, list[str]] = {}

    def link_body(self, name: str) -> tuple[Body | None, Body | None]:
        """A link's body as in the file, and scaled and with its extra bodies (None: none)."""
        link = self.tree.links[name]
        try:
            body = _inertial_body(link)
        except _NotFinite:
            raise InputError(
                self.file, f"link[{name}].inertial", "a number is NaN or infinite"
            ) from None
        if body is not None and _sign(body.mass) < 0:
            raise InputError(
                self.file,
                f"link[{name}].inertial.mass",
                f"mass {float(body.mass)!r} is not positive",
            )
        data = body
        scale, extra = self.options.scale, self.options.extra
        if name in scale:
            if body is None:
                raise InputError(self.file, f"links.{name}", "the link has no inertial")
            body = _scaled(body, scale[name])
        if name in extra:
            body = extra[name] if body is None else body.plus(extra[name])
        return data, body

    def run(self) -> None:
        # (link, owner index or None, R, t from the owner's frame to the link's)
        stack: list[tuple[str, int | None, sp.Matrix, sp.Matrix]] = [
            (self.tree.root, None, sp.eye(3), sp.zeros(3, 1))
        ]
        while stack:
            name, owner, R, t = stack.pop()
            self.attach(name, owner, R, t)
            below = []
            for joint in self.tree.children[name]:
                below.append(self.descend(joint, owner, R, t))
            stack.extend(reversed(below))

    def descend(self, joint, owner: int | None, R: sp.Matrix, t: sp.Matrix):
        """The child link of ``joint`` with its owner and transform."""
        try:
            R0, t0 = _transform(joint.origin)
            axis = self.axis(joint) if joint.type in _MOVING else None
        except _NotFinite:
            raise InputError(
                self.file, f"joint[{joint.name}]", "a number is NaN or infinite"
            ) from None
        t = t + R * t0
        R = R * R0
        if joint.name in self.on_path:
            lower, upper = self.limits(joint)
            self.joints.append(
                {
                    "name": joint.name,
                    "kind": "prismatic" if joint.type == "prismatic" else "revolute",
                    "rotation": R,
                    "translation": t,
                    "axis": axis,
                    "range": (lower, upper),
                    "body": None,
                    "data": None,
                    "child": joint.child,
                }
            )
            if joint.type == "continuous":
                self.notes.append(f"continuous joint {joint.name}: range one full turn [-pi, pi]")
            return joint.child, len(self.joints) - 1, sp.eye(3), sp.zeros(3, 1)
        if joint.name in self.options.lock:
            value = self.options.lock[joint.name]
            self.check_lock(joint, value)
            if joint.type == "prismatic":
                t = t + R * sp.Matrix(axis) * value
            else:
                R = R * _rotation(axis, value)
            self.notes.append(
                f"joint {joint.name} locked at {_format(float(value))} "
                f"({'m' if joint.type == 'prismatic' else 'rad'}): its subtree is lumped"
            )
        return joint.child, owner, R, t

    def attach(self, name: str, owner: int | None, R: sp.Matrix, t: sp.Matrix) -> None:
        data, body = self.link_body(name)
        if owner is None:
            if body is not None:
                self.notes.append(f"link {name} is fixed to the base: it does not enter M, C, G")
            return
        current = self.joints[owner]
        if body is None:
            self.notes.append(f"link {name} has no inertial: a frame only")
            return
        if R != sp.eye(3) or t != sp.zeros(3, 1):
            body = body.transformed(R, t)
            data = data.transformed(R, t) if data is not None else None
        current["body"] = body if current["body"] is None else current["body"].plus(body)
        if data is not None:
            current["data"] = data if current["data"] is None else current["data"].plus(data)
        if name != current["child"]:
            self.lumped.setdefault(owner, []).append(name)
            self.notes.append(f"link {name} lumped into {current['child']} (fixed joint)")

    def check_lock(self, joint, value: sp.Expr) -> None:
        if joint.type == "continuous" or joint.limit is None:
            return
        lower, upper = joint.limit.lower, joint.limit.upper
        if lower is not None and upper is not None and not lower <= float(value) <= upper:
            raise InputError(
                self.file,
                f"lock.{joint.name}",
                f"{_format(float(value))} is outside the joint's range "
                f"[{_format(lower)}, {_format(upper)}]",
            )

    def limits(self, joint) -> tuple[float, float]:
        if joint.type == "continuous":
            return -math.pi, math.pi
        given = self.options.ranges.get(joint.name, (None, None))
        limit = joint.limit
        lower = given[0] if given[0] is not None else (limit.lower if limit else None)
        upper = given[1] if given[1] is not None else (limit.upper if limit else None)
        key = (
            f"[joints.{joint.name}] lower = ..., upper = ... in a TOML overlay "
            f"(or lock = {{ {joint.name} = ... }})"
        )
        if lower is None or upper is None:
            raise InputError(
                self.file, f"joint[{joint.name}].limit", f"missing lower/upper: give them as {key}"
            )
        lower, upper = float(lower), float(upper)
        if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
            fix = f": give the range as {key}" if lower == upper else ""
            raise InputError(
                self.file,
                f"joint[{joint.name}].limit",
                f"need lower < upper, got {lower}, {upper}{fix}",
            )
        return lower, upper

    def axis(self, joint) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        raw = joint.axis if joint.axis is not None else (1.0, 0.0, 0.0)
        axis = [_exact(v) for v in np.asarray(raw, dtype=float)]
        norm2 = sum(a * a for a in axis)
        if norm2 == 0:
            raise InputError(self.file, f"joint[{joint.name}].axis", "is the zero vector")
        if norm2 != 1:
            # URDF axes are unit vectors by convention; the parser's numbers are normalised exactly
            norm = sp.sqrt(norm2)
            axis = [a / norm for a in axis]
        return tuple(axis)

    def chain(self) -> list[ChainJoint]:
        if not self.joints:
            raise InputError(self.file, "robot", "no moving joint")
        out = []
        for k, j in enumerate(self.joints):
            if j["body"] is None:
                raise InputError(
                    self.file, f"link[{j['child']}].inertial", "missing (a moving link needs one)"
                )
            body = self.physical(j, self.lumped.get(k, []))
            out.append(
                ChainJoint(
                    name=j["name"],
                    kind=j["kind"],
                    rotation=sp.ImmutableMatrix(j["rotation"]),
                    translation=tuple(j["translation"]),
                    axis=j["axis"],
                    body=body,
                    lower=j["range"][0],
                    upper=j["range"][1],
                )
            )
        return out

    def physical(self, joint: Mapping[str, Any], lumped: Sequence[str]) -> Body:
        """The joint's body, its file data checked (step 5) or repaired (step 6).

        A payload or a positive mass factor of the overlay keeps a physical
        body physical, so the check is on the numbers of the file.
        """
        body: Body = joint["body"]
        data: Body | None = joint["data"]
        if data is None:  # an overlay's payload only: its mass was checked nonnegative
            return body
        child = joint["child"]
        what = f"link {child}" + (f" with {', '.join(lumped)} lumped" if lumped else "")
        field_ = f"link[{child}].inertial"
        if _sign(data.mass) <= 0:
            raise InputError(
                self.file, f"{field_}.mass", f"mass {float(data.mass)!r} of {what} is not positive"
            )
        scaled = _scaled_com_inertia(data)  # m I_c: the same signs as I_c
        if _triangle(scaled):
            return body
        moments = np.linalg.eigvalsh(np.array(scaled / data.mass, dtype=float))
        a, b, c = (float(v) for v in moments)
        numbers = (
            f"principal moments {a:.5g}, {b:.5g}, {c:.5g} kg m^2 (a + b - c = {a + b - c:.2g})"
        )
        if a < 0:
            problem = f"inertia tensor of {what} is not positive semidefinite: {numbers}"
        else:
            problem = f"principal moments of {what} violate the triangle inequality: {numbers}"
        if a < 0:  # no rigid body is near: the repair is for CAD rounding only
            raise InputError(self.file, f"{field_}.inertia", problem)
        if not self.options.repair_inertia:
            raise InputError(
                self.file,
                f"{field_}.inertia",
                f'{problem}; repair_inertia = "nearest" in a TOML overlay raises them by the '
                "least amount that satisfies the inequalities",
            )
        added, raised = _nearest(scaled / data.mass)
        if not _triangle(scaled + data.mass * added):
            raise InputError(self.file, f"{field_}.inertia", f"{problem}; the repair failed")
        new = np.linalg.eigvalsh(np.array(scaled / data.mass + added, dtype=float))
        self.changed.append(
            f'repair_inertia = "nearest": {what}: principal moments {a:.6g}, {b:.6g}, {c:.6g} '
            f"raised to {new[0]:.6g}, {new[1]:.6g}, {new[2]:.6g} kg m^2 (axes kept, "
            f"+{float(raised):.3g} on each of the two smaller)"
        )
        return Body(
            body.name,
            body.mass,
            body.first_moment,
            sp.ImmutableMatrix(sp.Matrix(body.inertia) + added),
        )


def _triangle(scaled: sp.Matrix) -> bool:
    """Whether ``tr/2 - I`` of a symmetric tensor is positive semidefinite (exactly)."""
    if any(_sign(scaled[i, j] - scaled[j, i]) for i, j in ((0, 1), (0, 2), (1, 2))):
        return False
    second = scaled.trace() / 2 * sp.eye(3) - scaled
    return all(_sign(m) >= 0 for m in _principal_minors(second))


def _principal_minors(matrix: sp.Matrix) -> list[sp.Expr]:
    minors = [matrix[i, i] for i in range(3)]
    minors += [matrix.extract([i, j], [i, j]).det() for i, j in ((0, 1), (0, 2), (1, 2))]
    minors.append(matrix.det())
    return minors


def _scaled_com_inertia(body: Body) -> sp.Matrix:
    """``m I_c = m I_O - (|h|^2 1 - h h^T)``: the inertia about the centre of mass, times m."""
    h = sp.Matrix(body.first_moment)
    return sp.expand(body.mass * sp.Matrix(body.inertia) - ((h.T * h)[0, 0] * sp.eye(3) - h * h.T))


def _nearest(inertia_com: sp.Matrix) -> tuple[sp.Matrix, sp.Expr]:
    """Step 6 of the module docstring: the tensor added and the amount ``s``."""
    values, vectors = np.linalg.eigh(np.array(inertia_com, dtype=float))
    u = sp.Matrix([_exact(v) for v in vectors[:, int(np.argmax(values))]])
    norm2 = (u.T * u)[0, 0]
    T = inertia_com.trace() / 2 * sp.eye(3) - inertia_com
    s = -norm2 / (u.T * T.inv() * u)[0, 0]
    return s * (sp.eye(3) - u * u.T / norm2), s


def _inertial_body(link) -> Body | None:
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return None
    mass = _exact(inertial.mass)
    raw = inertial.inertia if inertial.inertia is not None else np.zeros((3, 3))
    inertia = sp.Matrix(3, 3, [_exact(v) for v in np.asarray(raw, dtype=float).ravel()])
    R, t = _transform(inertial.origin)
    return Body.from_com(link.name, mass, list(t), inertia, R)


def _scaled(body: Body, factor: sp.Expr) -> Body:
    return Body(
        body.name,
        body.mass * factor,
        tuple(h * factor for h in body.first_moment),
        sp.ImmutableMatrix(sp.Matrix(body.inertia) * factor),
    )


def serial_chain(robot, file: str, options: TreeOptions | None = None) -> ChainReading:
    """The serial chain of a parsed URDF tree (:class:`verify.model.urdf_tree.Robot`).

    Raises
    ------
    InputError
        For a moving side branch, a mimic joint, an unsupported joint, a bad
        range or lock, a missing or non-physical moving body (the message
        names the element and the overlay key that fixes it, if one does).
    """
    options = options or TreeOptions()
    for name in list(options.extra) + list(options.scale):
        if name not in {link.name for link in robot.links}:
            raise InputError(file, f"links.{name}", "no such link in the URDF")
    tree = _Tree(robot, file, options)
    path = tree.path()
    _mimic_checks(tree, path)
    walk = _Walk(tree, path)
    walk.run()
    joints = walk.chain()
    return ChainReading(tuple(joints), tuple(walk.notes), tuple(walk.changed))
