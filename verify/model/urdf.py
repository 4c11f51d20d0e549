"""URDF robots and their TOML overlays, read into a :class:`RobotModel` with a dynamics graph.

Reading a URDF file
-------------------
1. The bytes are refused past a size limit, then screened by ``defusedxml``
   with every DOCTYPE forbidden: entity expansion (a "billion laughs") and
   external entities never reach a parser that would honour them.
2. The screened text is parsed by ``yourdfpy`` (a maintained URDF parser; see
   the README for the measurements behind the choice) without loading any mesh;
   what it read is kept in the user's cache (:mod:`verify.model.urdf_tree`).
3. The tree must be a serial chain: one root, every link with at most one
   child joint.  Joints may be revolute, continuous (range: one full turn,
   ``[-pi, pi]``), prismatic or fixed; a fixed joint's child is lumped into
   the body of the last moving joint before it (bodies before the first
   moving joint are part of the base and do not move).
4. Every link that moves must have an ``<inertial>``; its mass must be
   positive and its inertia tensor positive definite and satisfy the
   triangle inequalities of the principal moments, both decided exactly in
   rational arithmetic (``tr(I)/2 - I`` positive semidefinite is the triangle
   inequalities).  A frame-only link (a tool flange) fixed to a moving link
   may have none.

Numbers
-------
Every number enters as the double the parser produced (origins as its
double-precision homogeneous matrices), taken exactly: the tapes of the
bounds engine enclose the model so read, and Pinocchio, reading the same
file, agrees with it to rounding.

Overlays
--------
A TOML file with ``form = "urdf"`` names a URDF file (relative to the TOML
file, or a bundled one) and adds what URDF cannot say::

    [model]
    form = "urdf"
    file = "ur5.urdf"
    name = "ur5-payload"            # optional; title, source, notes likewise
    gravity = [0, 0, -9.81]         # optional; the default

    [joints.elbow_joint]            # overrides, per joint name
    lower = -2.0
    upper = 2.0
    armature = 0.05                 # motor inertia reflected to the joint, kg m^2

    [payload]                       # a point mass on a link
    link = "tool"
    mass = [0, 5]                   # an interval, or one number
    nominal = 2.5                   # optional (default: the midpoint)
    com = [0, 0, [0.0, 0.1]]        # each coordinate a number or an interval

    [links.link3]
    mass = [0.9, 1.1]               # factors of the link's mass; its inertia scales with it

Interval quantities become :class:`~verify.model.symbolic.Parameter` objects
(``m_payload``, ``c_payload_x`` ..., ``m_<link>``), inputs ``p`` of the graph.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from verify.errors import InputError
from verify.model.chain import Body, ChainDynamics, ChainJoint, ChainModel
from verify.model.files import TableReader
from verify.model.symbolic import Joint, Parameter, RobotModel
from verify.model.urdf_tree import stored_robot

__all__ = ["DEFAULT_MAX_BYTES", "chain_from_urdf", "load_overlay", "load_urdf"]

DEFAULT_MAX_BYTES = 8 * 1024 * 1024
"""Largest URDF file read (``VERIFY_URDF_MAX_BYTES`` in the environment raises it)."""

_GRAVITY = (sp.Integer(0), sp.Integer(0), sp.Rational(Fraction(-9.81)))


class _NotFinite(ValueError):
    """A NaN or infinite number in the file (reported with the element it was in)."""


def _exact(value: float) -> sp.Rational:
    if not math.isfinite(float(value)):
        raise _NotFinite(value)
    f = Fraction(float(value))
    return sp.Rational(f.numerator, f.denominator)


def _max_bytes() -> int:
    raw = os.environ.get("VERIFY_URDF_MAX_BYTES")
    if raw is None:
        return DEFAULT_MAX_BYTES
    try:
        value = int(raw)
    except ValueError:
        raise InputError("<environment>", "VERIFY_URDF_MAX_BYTES", "expected an integer") from None
    if value <= 0:
        raise InputError("<environment>", "VERIFY_URDF_MAX_BYTES", "must be positive")
    return value


def _screen(path: Path) -> bytes:
    """The file's bytes, after refusing oversized files and any DOCTYPE (module docstring)."""
    import defusedxml
    import defusedxml.ElementTree as safe_et

    file = str(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(file, "file", f"cannot read: {exc.strerror}") from None
    limit = _max_bytes()
    if size > limit:
        raise InputError(
            file, "file", f"{size} bytes exceed the limit of {limit} (VERIFY_URDF_MAX_BYTES)"
        )
    raw = path.read_bytes()
    try:
        root = safe_et.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except defusedxml.DTDForbidden:
        raise InputError(
            file, "DOCTYPE", "refused: a URDF needs no DTD (entity expansion, external entities)"
        ) from None
    except defusedxml.DefusedXmlException as exc:
        raise InputError(file, "xml", f"refused: {type(exc).__name__}") from None
    except safe_et.ParseError as exc:
        raise InputError(file, "xml", f"malformed XML: {exc}") from None
    if root.tag != "robot":
        raise InputError(file, "xml", f"root element is <{root.tag}>, expected <robot>")
    return raw


def _parse(path: Path, raw: bytes):
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(raw),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # the parser's own exceptions are not a documented set
        raise InputError(str(path), "xml", f"not a valid URDF: {exc}") from None
    return urdf.robot


def _physical(file: str, link: str, mass: sp.Rational, inertia: sp.Matrix) -> None:
    field = f"link[{link}].inertial"
    if not mass > 0:
        raise InputError(file, f"{field}.mass", f"mass {float(mass)!r} is not positive")
    if inertia != inertia.T:
        raise InputError(file, f"{field}.inertia", "inertia tensor is not symmetric")
    minors = [inertia[:k, :k].det() for k in (1, 2, 3)]
    if not all(m > 0 for m in minors):
        raise InputError(file, f"{field}.inertia", "inertia tensor is not positive definite")
    # principal moments a, b, c satisfy a + b >= c etc. iff tr(I)/2 - I is positive semidefinite
    second = inertia.trace() / 2 * sp.eye(3) - inertia
    principal = [second[i, i] for i in range(3)]
    principal += [second.extract([i, j], [i, j]).det() for i, j in ((0, 1), (0, 2), (1, 2))]
    principal.append(second.det())
    if not all(m >= 0 for m in principal):
        raise InputError(
            file,
            f"{field}.inertia",
            "principal moments violate the triangle inequality (no rigid body has them)",
        )


def _transform(matrix: np.ndarray | None) -> tuple[sp.ImmutableMatrix, tuple]:
    if matrix is None:
        return sp.ImmutableMatrix(sp.eye(3)), (sp.Integer(0),) * 3
    R = sp.ImmutableMatrix(3, 3, [_exact(v) for v in np.asarray(matrix)[:3, :3].ravel()])
    t = tuple(_exact(v) for v in np.asarray(matrix)[:3, 3])
    return R, t


def _body(file: str, link) -> Body | None:
    try:
        return _body_of(file, link)
    except _NotFinite:
        raise InputError(
            file, f"link[{link.name}].inertial", "a number is NaN or infinite"
        ) from None


def _body_of(file: str, link) -> Body | None:
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return None
    mass = _exact(inertial.mass)
    raw = inertial.inertia if inertial.inertia is not None else np.zeros((3, 3))
    inertia = sp.Matrix(3, 3, [_exact(v) for v in np.asarray(raw).ravel()])
    _physical(file, link.name, mass, inertia)
    R, t = _transform(inertial.origin)
    return Body.from_com(link.name, mass, t, inertia, R)


class _Chain:
    """The serial chain of a parsed URDF robot (module docstring, steps 3 and 4)."""

    def __init__(self, robot, file: str) -> None:
        self.file = file
        self.links = {link.name: link for link in robot.links}
        children: dict[str, list] = {name: [] for name in self.links}
        parents: dict[str, str] = {}
        for joint in robot.joints:
            for end in (joint.parent, joint.child):
                if end not in self.links:
                    raise InputError(file, f"joint[{joint.name}]", f"unknown link {end!r}")
            if joint.child in parents:
                raise InputError(file, f"link[{joint.child}]", "has two parent joints")
            parents[joint.child] = joint.name
            children[joint.parent].append(joint)
        roots = [name for name in self.links if name not in parents]
        if len(roots) != 1:
            raise InputError(file, "robot", f"expected one root link, found {len(roots)}")
        for name, below in children.items():
            if len(below) > 1:
                raise InputError(
                    file,
                    f"link[{name}]",
                    "non-serial tree: child joints "
                    + ", ".join(j.name for j in below)
                    + " (only serial chains are supported)",
                )
        self.order = []
        link = roots[0]
        self.root = link
        while children[link]:
            joint = children[link][0]
            self.order.append(joint)
            link = joint.child

    def build(
        self, extra: Mapping[str, Body] | None = None, scale: Mapping[str, sp.Expr] | None = None
    ) -> tuple[list[ChainJoint], list[tuple[float, float]], list[str]]:
        """Moving joints with their lumped bodies; ``extra`` bodies and mass ``scale`` per link."""
        extra = extra or {}
        scale = scale or {}
        notes: list[str] = []
        joints: list[dict[str, Any]] = []
        # transform from the frame of the last moving joint (or the base) to the current link
        R_acc, t_acc = sp.eye(3), sp.zeros(3, 1)

        def attach(name: str, R, t) -> None:
            body = _body(self.file, self.links[name])
            if name in scale:
                if body is None:
                    raise InputError(self.file, f"links.{name}", "the link has no inertial")
                body = _scaled(body, scale[name])
            if name in extra:
                body = extra[name] if body is None else body.plus(extra[name])
            if not joints:
                if body is not None:
                    notes.append(f"link {name} is fixed to the base: it does not enter M, C, G")
                return
            if body is None:
                notes.append(f"link {name} has no inertial: a frame only")
                return
            if R != sp.eye(3) or t != sp.zeros(3, 1):
                body = body.transformed(R, t)
            current = joints[-1]
            current["body"] = body if current["body"] is None else current["body"].plus(body)
            if name != current["child"]:
                notes.append(f"link {name} lumped into {current['child']} (fixed joint)")

        attach(self.root, R_acc, t_acc)
        for joint in self.order:
            try:
                R0, t0 = _transform(joint.origin)
                axis = self._axis(joint) if joint.type != "fixed" else None
            except _NotFinite:
                raise InputError(
                    self.file, f"joint[{joint.name}]", "a number is NaN or infinite"
                ) from None
            t_acc = t_acc + R_acc * sp.Matrix(t0)
            R_acc = R_acc * sp.Matrix(R0)
            kind = joint.type
            if kind in ("revolute", "continuous", "prismatic"):
                lower, upper = self._limits(joint)
                joints.append(
                    {
                        "name": joint.name,
                        "kind": "prismatic" if kind == "prismatic" else "revolute",
                        "rotation": R_acc,
                        "translation": t_acc,
                        "axis": axis,
                        "range": (lower, upper),
                        "body": None,
                        "child": joint.child,
                    }
                )
                R_acc, t_acc = sp.eye(3), sp.zeros(3, 1)
                if kind == "continuous":
                    notes.append(f"continuous joint {joint.name}: range one full turn [-pi, pi]")
            elif kind != "fixed":  # a fixed joint's child is lumped by attach below
                raise InputError(
                    self.file, f"joint[{joint.name}].type", f"{kind!r} joints are not supported"
                )
            attach(joint.child, R_acc, t_acc)
        if not joints:
            raise InputError(self.file, "robot", "no moving joint")
        chain = []
        for j in joints:
            if j["body"] is None:
                raise InputError(
                    self.file, f"link[{j['child']}].inertial", "missing (a moving link needs one)"
                )
            chain.append(
                ChainJoint(
                    name=j["name"],
                    kind=j["kind"],
                    rotation=sp.ImmutableMatrix(j["rotation"]),
                    translation=tuple(j["translation"]),
                    axis=j["axis"],
                    body=j["body"],
                    lower=j["range"][0],
                    upper=j["range"][1],
                )
            )
        return chain, [j["range"] for j in joints], notes

    def _limits(self, joint) -> tuple[float, float]:
        if joint.type == "continuous":
            return -math.pi, math.pi
        limit = joint.limit
        if limit is None or limit.lower is None or limit.upper is None:
            raise InputError(self.file, f"joint[{joint.name}].limit", "missing lower/upper")
        lower, upper = float(limit.lower), float(limit.upper)
        if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
            raise InputError(
                self.file, f"joint[{joint.name}].limit", f"need lower < upper, got {lower}, {upper}"
            )
        return lower, upper

    def _axis(self, joint) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        raw = joint.axis if joint.axis is not None else np.array([1.0, 0.0, 0.0])
        axis = [_exact(v) for v in np.asarray(raw, dtype=float)]
        norm2 = sum(a * a for a in axis)
        if norm2 == 0:
            raise InputError(self.file, f"joint[{joint.name}].axis", "is the zero vector")
        if norm2 != 1:
            norm = sp.sqrt(norm2)
            axis = [a / norm for a in axis]
        return tuple(axis)


def _scaled(body: Body, factor: sp.Expr) -> Body:
    return Body(
        body.name,
        body.mass * factor,
        tuple(h * factor for h in body.first_moment),
        sp.ImmutableMatrix(sp.Matrix(body.inertia) * factor),
    )


def _point_mass(name: str, mass: sp.Expr, com: Sequence[sp.Expr]) -> Body:
    return Body.from_com(name, mass, com, sp.zeros(3, 3))


def chain_from_urdf(
    path: Path,
    gravity: Sequence[sp.Expr] = _GRAVITY,
    extra: Mapping[str, Body] | None = None,
    scale: Mapping[str, sp.Expr] | None = None,
    parameters: Sequence[sp.Symbol] = (),
) -> tuple[ChainModel, str, list[str]]:
    """The :class:`ChainModel` of a URDF file, its robot name and the reading notes.

    Raises
    ------
    InputError
        For hostile or malformed XML, a non-serial tree, an unsupported joint,
        a missing or non-physical inertial (the message names the link).
    """
    raw = _screen(path)
    robot = stored_robot(raw, lambda: _parse(path, raw))  # parsed once per file and code
    chain_reader = _Chain(robot, str(path))
    for name in list(extra or {}) + list(scale or {}):
        if name not in chain_reader.links:
            raise InputError(str(path), f"links.{name}", "no such link in the URDF")
    joints, _, notes = chain_reader.build(extra, scale)
    chain = ChainModel(tuple(joints), tuple(gravity), tuple(parameters))
    return chain, robot.name, notes


def _robot_model(
    chain: ChainModel,
    *,
    name: str,
    title: str,
    source: str,
    parameters: Sequence[Parameter],
    path: Path,
    notes: Sequence[str],
    ranges: Mapping[str, tuple[float, float]] | None = None,
) -> RobotModel:
    ranges = ranges or {}
    joints = []
    for j in chain.joints:
        lower, upper = ranges.get(j.name, (j.lower, j.upper))
        joints.append(Joint(_identifier(j.name), f"{_identifier(j.name)}_d", j.kind, lower, upper))
    q = tuple(sp.Symbol(j.name, real=True) for j in joints)
    qd = tuple(sp.Symbol(j.velocity, real=True) for j in joints)
    dynamics = ChainDynamics(chain)
    return RobotModel(
        name=name,
        title=title,
        source=source,
        form="urdf",
        joints=tuple(joints),
        parameters=tuple(parameters),
        q=q,
        qd=qd,
        M=None,
        C=None,
        G=None,
        c_origin="christoffel",
        path=path,
        notes=tuple(notes),
        dynamics=dynamics,
    )


def _identifier(name: str) -> str:
    text = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
    return text if text and not text[0].isdigit() else f"j_{text}"


def _source(path: Path) -> str:
    """The first comment of a URDF file (the bundled files cite their sources there)."""
    text = path.read_text(encoding="utf-8", errors="replace")
    start = text.find("<!--")
    end = text.find("-->", start)
    if start < 0 or end < 0:
        return ""
    return " ".join(text[start + 4 : end].split())


def load_urdf(path: Path) -> RobotModel:
    """A URDF file as a :class:`RobotModel` whose dynamics is a :class:`ChainDynamics` graph."""
    chain, robot, notes = chain_from_urdf(path)
    notes.append("gravity (0, 0, -9.81) m/s^2 along the base z axis (URDF states none)")
    return _robot_model(
        chain,
        name=path.stem,
        title=f"{robot} (URDF)",
        source=_source(path),
        parameters=(),
        path=path,
        notes=notes,
    )


_OVERLAY_MODEL_KEYS = {"form", "file", "name", "title", "source", "notes", "gravity"}


class _Overlay(TableReader):
    def __init__(self, data: Mapping[str, Any], path: Path) -> None:
        super().__init__(data, path)
        self.parameters: list[Parameter] = []

    def quantity(
        self, value: Any, field: str, name: str, unit: str, what: str, nominal: Any = None
    ) -> sp.Expr:
        """A number, or an interval ``[lo, hi]`` that becomes a Parameter named ``name``."""
        if not isinstance(value, list):
            if nominal is not None:
                raise self.fail(field, "a nominal value needs an interval")
            return self.number(value, field)
        if len(value) != 2:
            raise self.fail(field, "an interval is [lower, upper]")
        lo, hi = (self.number(v, f"{field}[{k + 1}]") for k, v in enumerate(value))
        if not lo <= hi:
            raise self.fail(field, f"lower {float(lo)} exceeds upper {float(hi)}")
        mid = (lo + hi) / 2 if nominal is None else self.number(nominal, f"{field}.nominal")
        if not lo <= mid <= hi:
            raise self.fail(f"{field}.nominal", "outside the interval")
        self.parameters.append(Parameter(name, mid, lo, hi, unit, what))
        return sp.Symbol(name, real=True)

    def read(self) -> RobotModel:
        from verify.model.files import resolve_path

        data = self.table(self.data, "", {"model", "joints", "payload", "links"})
        meta = self.table(data.get("model", {}), "model", _OVERLAY_MODEL_KEYS)
        raw_file = meta.get("file")
        if not isinstance(raw_file, str):
            raise self.fail("model.file", "expected the URDF file name")
        local = (self.path.parent / raw_file).resolve()
        urdf_path = local if local.is_file() else resolve_path(raw_file)
        if urdf_path.suffix.lower() != ".urdf":
            raise self.fail("model.file", f"{raw_file!r} is not a .urdf file")
        gravity = _GRAVITY
        if "gravity" in meta:
            g = meta["gravity"]
            if not isinstance(g, list) or len(g) != 3:
                raise self.fail("model.gravity", "expected three numbers")
            gravity = tuple(self.number(v, f"model.gravity[{k + 1}]") for k, v in enumerate(g))
        notes = meta.get("notes", [])
        if not isinstance(notes, list) or not all(isinstance(x, str) for x in notes):
            raise self.fail("model.notes", "expected a list of strings")

        scale: dict[str, sp.Expr] = {}
        for link, table in self.table(data.get("links", {}), "links").items():
            entry = self.table(table, f"links.{link}", {"mass"})
            if "mass" in entry:
                factor = self.quantity(
                    entry["mass"],
                    f"links.{link}.mass",
                    f"s_{_identifier(link)}",
                    "",
                    f"factor on the mass (and inertia) of link {link}",
                )
                if isinstance(factor, sp.Rational) and not factor > 0:
                    raise self.fail(f"links.{link}.mass", "factor must be positive")
                if self.parameters and self.parameters[-1].lower <= 0:
                    raise self.fail(f"links.{link}.mass", "factor interval must be positive")
                scale[link] = factor

        extra: dict[str, Body] = {}
        if "payload" in data:
            table = self.table(data["payload"], "payload", {"link", "mass", "nominal", "com"})
            link = table.get("link")
            if not isinstance(link, str):
                raise self.fail("payload.link", "expected a link name")
            if "mass" not in table:
                raise self.fail("payload.mass", "missing")
            mass = self.quantity(
                table["mass"],
                "payload.mass",
                "m_payload",
                "kg",
                "payload mass",
                table.get("nominal"),
            )
            lo = self.parameters[-1].lower if isinstance(mass, sp.Symbol) else mass
            if lo < 0:
                raise self.fail("payload.mass", "a mass cannot be negative")
            com_raw = table.get("com", [0, 0, 0])
            if not isinstance(com_raw, list) or len(com_raw) != 3:
                raise self.fail("payload.com", "expected three coordinates")
            com = [
                self.quantity(
                    v, f"payload.com[{k + 1}]", f"c_payload_{'xyz'[k]}", "m", "payload com"
                )
                for k, v in enumerate(com_raw)
            ]
            extra[link] = _point_mass("payload", mass, com)

        symbols = [sp.Symbol(p.name, real=True) for p in self.parameters]
        chain, robot, reading = chain_from_urdf(urdf_path, gravity, extra, scale, symbols)
        by_name = {j.name: j for j in chain.joints}
        ranges: dict[str, tuple[float, float]] = {}
        armature: dict[str, sp.Expr] = {}
        for joint, table in self.table(data.get("joints", {}), "joints").items():
            field = f"joints.{joint}"
            if joint not in by_name:
                raise self.fail(field, "no such moving joint in the URDF")
            entry = self.table(table, field, {"lower", "upper", "armature"})
            base = by_name[joint]
            lower = float(self.number(entry.get("lower", base.lower), f"{field}.lower"))
            upper = float(self.number(entry.get("upper", base.upper), f"{field}.upper"))
            if not lower < upper:
                raise self.fail(field, f"need lower < upper, got {lower}, {upper}")
            ranges[joint] = (lower, upper)
            if "armature" in entry:
                value = self.number(entry["armature"], f"{field}.armature")
                if value < 0:
                    raise self.fail(f"{field}.armature", "must be nonnegative")
                armature[joint] = value
        if armature:
            chain = ChainModel(
                tuple(
                    dataclasses.replace(j, armature=armature.get(j.name, j.armature))
                    for j in chain.joints
                ),
                chain.gravity,
                chain.parameters,
            )
        text = {k: meta.get(k) for k in ("name", "title", "source")}
        for key, value in text.items():
            if value is not None and not isinstance(value, str):
                raise self.fail(f"model.{key}", "expected a string")
        return _robot_model(
            chain,
            name=text["name"] or self.path.stem,
            title=text["title"] or f"{robot} (URDF with overlay)",
            source=text["source"] or _source(urdf_path),
            parameters=self.parameters,
            path=self.path,
            notes=[*notes, *reading, f"URDF: {urdf_path.name}"],
            ranges=ranges,
        )


def load_overlay(data: Mapping[str, Any], path: Path) -> RobotModel:
    """A TOML overlay (``form = "urdf"``, see the module docstring) as a RobotModel."""
    return _Overlay(data, path).read()
