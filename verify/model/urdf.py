"""URDF robots and their TOML overlays, read into a :class:`RobotModel` with a dynamics graph.

Reading a URDF file
-------------------
1. The bytes are refused past a size limit, then screened by ``defusedxml``
   with every DOCTYPE forbidden: entity expansion (a "billion laughs") and
   external entities never reach a parser that would honour them.
2. The screened text is parsed by ``yourdfpy`` (a maintained URDF parser; see
   the README for the measurements behind the choice) without loading any mesh;
   what it read is kept in the user's cache (:mod:`verify.model.urdf_tree`).
3. The tree is read as a serial chain of moving joints
   (:mod:`verify.model.urdf_chain`): fixed subtrees (frames, sensors, a
   flange) are lumped exactly into the body they hang from, the base's
   bodies (the root's inertial included) are ignored, moving side branches
   and mimic joints are refused with the overlay key that locks them, and
   each lumped moving body must be physical (positive mass, principal
   moments obeying the triangle inequalities), decided exactly.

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

    lock = { finger_joint1 = 0.02, finger_joint2 = 0.02 }  # top level: fixed at these values
    repair_inertia = "nearest"      # top level: repair CAD-rounded inertias (a changed input)

The ``[joints.<name>]`` range is applied before the file's is checked, so it
gives a range to a revolute joint the file leaves at ``lower = upper``.

Interval quantities become :class:`~verify.model.symbolic.Parameter` objects
(``m_payload``, ``c_payload_x`` ..., ``m_<link>``), inputs ``p`` of the graph.
"""

from __future__ import annotations

import dataclasses
import io
import os
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import sympy as sp

from verify.errors import InputError
from verify.model.chain import Body, ChainDynamics, ChainModel
from verify.model.paths import resolve_beside
from verify.model.reader import ModelFileReader
from verify.model.symbolic import Joint, Parameter, RobotModel
from verify.model.urdf_chain import TreeOptions, serial_chain
from verify.model.urdf_tree import stored_robot

__all__ = ["DEFAULT_MAX_BYTES", "chain_from_urdf", "load_overlay", "load_urdf"]

DEFAULT_MAX_BYTES = 8 * 1024 * 1024
"""Largest URDF file read (``VERIFY_URDF_MAX_BYTES`` in the environment raises it)."""

_GRAVITY = (sp.Integer(0), sp.Integer(0), sp.Rational(Fraction(-9.81)))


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


def _point_mass(name: str, mass: sp.Expr, com: Sequence[sp.Expr]) -> Body:
    return Body.from_com(name, mass, com, sp.zeros(3, 3))


def chain_from_urdf(
    path: Path,
    gravity: Sequence[sp.Expr] = _GRAVITY,
    parameters: Sequence[sp.Symbol] = (),
    options: TreeOptions | None = None,
) -> tuple[ChainModel, str, list[str], tuple[str, ...]]:
    """The :class:`ChainModel` of a URDF file, its robot name, the reading notes, the changes.

    The changes are the inputs an overlay's option changed (a repaired inertia).

    Raises
    ------
    InputError
        For hostile or malformed XML, a moving side branch, a mimic or
        unsupported joint, a missing or non-physical moving body (the message
        names the element, and the overlay key that fixes it where one does).
    """
    raw = _screen(path)
    robot = stored_robot(raw, lambda: _parse(path, raw))  # parsed once per file and code
    reading = serial_chain(robot, str(path), options)
    chain = ChainModel(reading.joints, tuple(gravity), tuple(parameters))
    return chain, robot.name, list(reading.notes), reading.changed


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
    chain, robot, notes, _ = chain_from_urdf(path)  # no overlay: no changed input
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


class _Overlay(ModelFileReader):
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

    def tree_options(
        self, data: Mapping[str, Any], extra: Mapping[str, Body], scale: Mapping[str, sp.Expr]
    ) -> TreeOptions:
        """The overlay's ``lock``, ``repair_inertia`` and joint ranges, for reading the tree."""
        lock = {
            joint: self.number(value, f"lock.{joint}")
            for joint, value in self.table(data.get("lock", {}), "lock").items()
        }
        repair = data.get("repair_inertia")
        if repair not in (None, "nearest"):
            raise self.fail("repair_inertia", 'the one repair is "nearest"')
        ranges = {}
        for joint, table in self.table(data.get("joints", {}), "joints").items():
            entry = self.table(table, f"joints.{joint}")
            ends = [
                float(self.number(entry[k], f"joints.{joint}.{k}")) if k in entry else None
                for k in ("lower", "upper")
            ]
            ranges[joint] = (ends[0], ends[1])
        return TreeOptions(lock, repair == "nearest", ranges, extra, scale)

    def read(self) -> RobotModel:
        data = self.table(
            self.data, "", {"model", "joints", "payload", "links", "lock", "repair_inertia"}
        )
        meta = self.table(data.get("model", {}), "model", _OVERLAY_MODEL_KEYS)
        urdf_path = self.urdf_file(meta)
        gravity = self.gravity(meta)
        notes = self.strings(meta.get("notes", []), "model.notes")
        scale = self.link_scales(data.get("links", {}))
        extra = self.payload(data["payload"]) if "payload" in data else {}
        symbols = [sp.Symbol(p.name, real=True) for p in self.parameters]
        options = self.tree_options(data, extra, scale)
        chain, robot, reading, changed = chain_from_urdf(urdf_path, gravity, symbols, options)
        reading += [f"changed input: {c}" for c in changed]
        ranges, armature = self.joint_overrides(data.get("joints", {}), chain)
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

    def urdf_file(self, meta: Mapping[str, Any]) -> Path:
        """``model.file``: beside the overlay, else a bundled URDF."""
        raw_file = meta.get("file")
        if not isinstance(raw_file, str):
            raise self.fail("model.file", "expected the URDF file name")
        if not raw_file:
            raise self.fail("model.file", "expected the URDF file name")
        try:
            # beside the overlay, then a bundled URDF: never the working directory
            urdf_path = resolve_beside(raw_file, self.path.parent, "model.file")
        except InputError as exc:
            raise self.fail("model.file", exc.reason) from None
        if urdf_path.suffix.lower() != ".urdf":
            raise self.fail("model.file", f"{raw_file!r} is not a .urdf file")
        return urdf_path

    def gravity(self, meta: Mapping[str, Any]) -> tuple[sp.Expr, ...]:
        """``model.gravity``: three numbers (default: -9.81 along the base z axis)."""
        if "gravity" not in meta:
            return _GRAVITY
        g = meta["gravity"]
        if not isinstance(g, list) or len(g) != 3:
            raise self.fail("model.gravity", "expected three numbers")
        return tuple(self.number(v, f"model.gravity[{k + 1}]") for k, v in enumerate(g))

    def strings(self, value: Any, field: str) -> list[str]:
        """``value`` as a list of strings."""
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise self.fail(field, "expected a list of strings")
        return value

    def link_scales(self, value: Any) -> dict[str, sp.Expr]:
        """``[links.NAME] mass``: a positive factor (or interval of them) on a link's mass."""
        scale: dict[str, sp.Expr] = {}
        for link, table in self.table(value, "links").items():
            entry = self.table(table, f"links.{link}", {"mass"})
            if "mass" not in entry:
                continue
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
        return scale

    def payload(self, value: Any) -> dict[str, Body]:
        """``[payload]``: a point mass (number or interval) at a centre on a link."""
        table = self.table(value, "payload", {"link", "mass", "nominal", "com"})
        link = table.get("link")
        if not isinstance(link, str):
            raise self.fail("payload.link", "expected a link name")
        if "mass" not in table:
            raise self.fail("payload.mass", "missing")
        mass = self.quantity(
            table["mass"], "payload.mass", "m_payload", "kg", "payload mass", table.get("nominal")
        )
        lo = self.parameters[-1].lower if isinstance(mass, sp.Symbol) else mass
        if lo < 0:
            raise self.fail("payload.mass", "a mass cannot be negative")
        com_raw = table.get("com", [0, 0, 0])
        if not isinstance(com_raw, list) or len(com_raw) != 3:
            raise self.fail("payload.com", "expected three coordinates")
        com = [
            self.quantity(v, f"payload.com[{k + 1}]", f"c_payload_{'xyz'[k]}", "m", "payload com")
            for k, v in enumerate(com_raw)
        ]
        return {link: _point_mass("payload", mass, com)}

    def joint_overrides(
        self, value: Any, chain: ChainModel
    ) -> tuple[dict[str, tuple[float, float]], dict[str, sp.Expr]]:
        """``[joints.NAME]``: each moving joint's range and armature."""
        by_name = {j.name: j for j in chain.joints}
        ranges: dict[str, tuple[float, float]] = {}
        armature: dict[str, sp.Expr] = {}
        for joint, table in self.table(value, "joints").items():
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
                number = self.number(entry["armature"], f"{field}.armature")
                if number < 0:
                    raise self.fail(f"{field}.armature", "must be nonnegative")
                armature[joint] = number
        return ranges, armature


def load_overlay(data: Mapping[str, Any], path: Path) -> RobotModel:
    """A TOML overlay (``form = "urdf"``, see the module docstring) as a RobotModel."""
    return _Overlay(data, path).read()
