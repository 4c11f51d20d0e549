"""Reading robot model files (TOML) into :class:`RobotModel`.

A model file is data.  Its layout::

    [model]
    name = "planar2"            # identifier (defaults to the file name)
    title = "..."
    source = "..."              # where the numbers come from
    form = "closed"             # or "links"
    gravity = [0, "-g", 0]      # links form only: gravitational acceleration

    [[joints]]
    name = "q1"                 # position symbol
    velocity = "qd1"            # velocity symbol (default: q1 -> qd1)
    type = "revolute"           # or "prismatic"
    range = ["-pi", "pi"]       # default: a full turn for revolute joints

    [parameters.m1]
    value = 1.0
    interval = [0.9, 1.1]       # optional; default the single nominal value
    unit = "kg"
    description = "mass of link 1"

    [abbreviations]             # optional, in order; each may use earlier ones
    c2 = "cos(q2)"

    [closed_form]               # form = "closed"
    M = [["m11", "m12"], ["m21", "m22"]]   # rows, or a table {"11" = ..., "12" = ...}
    C = [[...], [...]]          # or "christoffel" to derive C from M
    G = ["g1", "g2"]

    [[links]]                   # form = "links", base to tip, one per joint
    joint = "q1"
    a = "l1"                    # DH link length (planar: the link length)
    alpha = 0                   # DH twist
    d = 0                       # DH offset along z
    offset = 0                  # joint-variable offset
    mass = "m1"
    com = ["lc1 - l1", 0, 0]    # centre of mass in link frame i (DH: at the far joint)
    inertia = "I1"              # Izz only, or [Ixx, Iyy, Izz], or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]

A matrix given as a table of entries ``"ij"`` may give only one of ``ij``
and ``ji`` (the other is filled in by symmetry); if both are given they must
agree exactly, and a matrix given by rows must be symmetric, otherwise the
file is rejected.  Every expression goes through the whitelisting parser
:func:`verify.model.expr.parse_expression`.

Checks at load, each refusing the file with the field and the reason:

* declared names must be in NFKC normal form (Python's parser normalises
  identifiers, so ``ｑ1`` would silently be ``q1``);
* no entry may hold a complex number or divide by an expression that is
  identically zero (decided exactly by :func:`verify.model.algebra.is_zero`);
* every entry of M, C and G must be a finite real number at the centre,
  the two extreme corners and seeded random points of the model's own box
  (joint ranges, parameter intervals, velocities in [-1, 1]): a point where
  it is not is a witness that the dynamics are undefined or overflow there;
* a link's mass must not be negative and its inertia tensor I must be
  physical: ``tr(I)/2 - I`` positive semidefinite (equivalently, I positive
  semidefinite with principal moments obeying the triangle inequalities),
  decided exactly at the nominal parameters and at each end of their
  intervals.

Files are found by :mod:`verify.model.paths` (bundled names, paths as the
user spelled them; its functions are named here too, where callers have
always found them); what the readers of model files share is
:class:`verify.model.reader.ModelFileReader`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import unicodedata
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from verify.model.algebra import is_zero
from verify.model.expr import CONSTANTS, FUNCTIONS, echo, parse_expression
from verify.model.paths import (
    bundled_models,
    existing_file,
    file_sha256,
    models_dir,
    read_toml,
    resolve_path,
    spelled_as_path,
)
from verify.model.reader import ModelFileReader
from verify.model.stored import code_fingerprint, stored_expressions
from verify.model.symbolic import (
    Joint,
    Link,
    Parameter,
    RobotModel,
    christoffel_matrix,
    link_dynamics,
)

__all__ = [
    "bundled_models",
    "existing_file",
    "file_sha256",
    "load_model",
    "models_dir",
    "read_toml",
    "resolve_path",
    "spelled_as_path",
    "stored_link_dynamics",
]

_TOP_KEYS = {"model", "joints", "parameters", "abbreviations", "closed_form", "links"}
_MODEL_KEYS = {"name", "title", "source", "form", "gravity", "notes"}
_JOINT_KEYS = {"name", "velocity", "type", "range"}
_PARAM_KEYS = {"value", "interval", "unit", "description"}
_LINK_KEYS = {"joint", "a", "alpha", "d", "offset", "mass", "com", "inertia"}
_RESERVED = set(FUNCTIONS) | set(CONSTANTS) | {"t"}
_SAMPLES = 32  # seeded points per model at which every entry must be a finite real number


def load_model(name_or_path: str | os.PathLike[str]) -> RobotModel:
    """Load a robot model from a bundled name, a TOML file or a URDF file.

    A ``.urdf`` file, or a TOML overlay with ``form = "urdf"``, is read by
    :mod:`verify.model.urdf` into a model whose dynamics is a CasADi graph.

    Parameters
    ----------
    name_or_path : str or path
        A bundled model name (see ``verify models``) or a path to a file.

    Returns
    -------
    RobotModel

    Raises
    ------
    InputError
        If the file is missing, malformed, or inconsistent; the message names
        the file, the field and the reason.
    """
    path = resolve_path(name_or_path)
    if path.suffix.lower() == ".urdf":
        from verify.model.urdf import load_urdf

        return load_urdf(path)
    data = read_toml(path)
    if isinstance(data.get("model"), Mapping) and data["model"].get("form") == "urdf":
        from verify.model.urdf import load_overlay

        return load_overlay(data, path)
    return model_from_data(data, path)


DYNAMICS_FOLDER = "dynamics"
"""Subfolder of the user's cache (:func:`verify.cache.cache_dir`) keeping derived dynamics."""


def stored_link_dynamics(
    links: Sequence[Link],
    joints: Sequence[Joint],
    q: Sequence[sp.Symbol],
    qd: Sequence[sp.Symbol],
    gravity: Sequence[sp.Expr],
    parameters: Sequence[sp.Symbol],
) -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix, sp.ImmutableMatrix]:
    """:func:`verify.model.symbolic.link_dynamics`, kept in the user's cache between processes.

    Lagrange's method and the trigsimp of every entry take about a second
    at the start of every command on a link-parameter model.  The entry is
    named after exactly what ``link_dynamics`` reads (the ``sympy.srepr`` of
    the links, gravity and joint symbols, and the joints) and the code's
    fingerprint (:func:`verify.model.stored.code_fingerprint`), not after
    the file's bytes: the reader may be given data that is not a file's, and
    a file edited outside its links derives the same dynamics.  It is read
    back through the whitelisting parser and used only when every entry of
    M, C and G is the tree that was derived (:mod:`verify.model.stored`).
    The stored texts may name only the joint symbols and the ``parameters``.
    """
    n = len(joints)
    parts = {
        "derived": "link_dynamics",
        "links": [[sp.srepr(getattr(x, f.name)) for f in dataclasses.fields(x)] for x in links],
        "joints": [repr(joint) for joint in joints],
        "q": sp.srepr(tuple(q)),
        "qd": sp.srepr(tuple(qd)),
        "gravity": sp.srepr(tuple(gravity)),
        "code": code_fingerprint(),
    }

    def derive() -> dict[str, list[sp.Expr]]:
        M, C, G = link_dynamics(links, joints, q, qd, gravity)
        return {"M": list(M), "C": list(C), "G": list(G)}

    def valid(groups) -> bool:
        sizes = {key: len(value) for key, value in groups.items()}
        return sizes == {"M": n * n, "C": n * n, "G": n}

    symbols = (*q, *qd, *parameters)
    groups = stored_expressions(DYNAMICS_FOLDER, parts, symbols, derive, valid=valid)
    return (
        sp.ImmutableMatrix(n, n, groups["M"]),
        sp.ImmutableMatrix(n, n, groups["C"]),
        sp.ImmutableMatrix(n, 1, groups["G"]),
    )


def model_from_data(data: Mapping[str, Any], path: Path) -> RobotModel:
    """Build a RobotModel from already-parsed TOML data (see module docstring)."""
    return _Reader(data, path).read()


class _Reader(ModelFileReader):
    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(field, f"expected a string, got {type(value).__name__}")
        return value

    def identifier(self, value: Any, field: str) -> str:
        name = self.text(value, field)
        if not name.isidentifier() or name.startswith("_"):
            raise self.fail(field, f"{echo(name)} is not a valid name")
        normal = unicodedata.normalize("NFKC", name)
        if normal != name:
            # Python's parser reads identifiers in NFKC form: 'ｑ1' would silently be 'q1'.
            raise self.fail(
                field, f"{name!r} is not in NFKC normal form (it reads as {normal!r}); write that"
            )
        if name in _RESERVED:
            raise self.fail(field, f"{name!r} is reserved")
        return name

    def read(self) -> RobotModel:
        if "case" in self.data:
            raise self.fail("case", "this is a case file, not a model file")
        data = self.table(self.data, "", _TOP_KEYS)
        meta = self.table(data.get("model", {}), "model", _MODEL_KEYS)
        name = self.text(meta.get("name", self.path.stem), "model.name")
        title = self.text(meta.get("title", name), "model.title")
        source = self.text(meta.get("source", ""), "model.source")
        form = meta.get("form", "closed")
        if form not in ("closed", "links"):
            raise self.fail("model.form", f"expected 'closed' or 'links', got {form!r}")
        notes = meta.get("notes", [])
        if not isinstance(notes, list) or not all(isinstance(x, str) for x in notes):
            raise self.fail("model.notes", "expected a list of strings")

        self.names: dict[str, sp.Expr] = {}
        joints, q, qd = self.read_joints(data.get("joints"))
        parameters = self.read_parameters(data.get("parameters", {}))
        self.position_names = dict(zip([j.name for j in joints], q, strict=True))
        self.velocity_names = dict(zip([j.velocity for j in joints], qd, strict=True))
        params = {p.name: sp.Symbol(p.name, real=True) for p in parameters}
        self.names = {**self.position_names, **self.velocity_names, **params}
        angles = [qi for qi, j in zip(q, joints, strict=True) if j.kind == "revolute"]
        self.angles = angles
        self.read_abbreviations(data.get("abbreviations", {}))

        links: tuple[Link, ...] = ()
        if form == "closed":
            if "links" in data:
                raise self.fail("links", "a closed-form model has no [[links]]; set model.form")
            if "gravity" in meta:
                raise self.fail("model.gravity", "only link-parameter models take a gravity vector")
            M, C, G, c_origin = self.read_closed_form(data.get("closed_form"), len(joints), angles)
            if c_origin == "christoffel":
                self.require_differentiable(M, q)
                C = christoffel_matrix(M, q, qd)
        else:
            if "closed_form" in data:
                raise self.fail("closed_form", "a link-parameter model has no [closed_form]")
            links = self.read_links(data.get("links"), joints)
            gravity = self.vector(meta.get("gravity"), "model.gravity", 3)
            self.check_links(links, parameters)
            M, C, G = stored_link_dynamics(links, joints, q, qd, gravity, list(params.values()))
            c_origin = "christoffel"
        prefix = "closed_form." if form == "closed" else "dynamics from the links: "
        self.check_finite(
            {f"{prefix}{k}": v for k, v in (("M", M), ("C", C), ("G", G))}, joints, parameters
        )
        return RobotModel(
            name=name,
            title=title,
            source=source,
            form=form,
            joints=joints,
            parameters=parameters,
            q=q,
            qd=qd,
            M=M,
            C=C,
            G=G,
            c_origin=c_origin,
            path=self.path,
            links=links,
            notes=tuple(notes),
        )

    def read_joints(self, value: Any) -> tuple[tuple[Joint, ...], tuple, tuple]:
        if not isinstance(value, list) or not value:
            raise self.fail("joints", "expected a non-empty array of [[joints]] tables")
        joints, seen = [], set()
        for i, raw in enumerate(value):
            field = f"joints[{i + 1}]"
            entry = self.table(raw, field, _JOINT_KEYS)
            if "name" not in entry:
                raise self.fail(f"{field}.name", "missing")
            name = self.identifier(entry["name"], f"{field}.name")
            default_velocity = f"qd{name[1:]}" if name.startswith("q") else f"{name}_dot"
            velocity = self.identifier(entry.get("velocity", default_velocity), f"{field}.velocity")
            kind = entry.get("type", "revolute")
            if kind not in ("revolute", "prismatic"):
                raise self.fail(
                    f"{field}.type", f"expected 'revolute' or 'prismatic', got {kind!r}"
                )
            if "range" in entry:
                lower, upper = self.interval(entry["range"], f"{field}.range")
            elif kind == "revolute":
                lower, upper = -math.pi, math.pi
            else:
                raise self.fail(f"{field}.range", "a prismatic joint needs a range")
            for ident, sub in ((name, "name"), (velocity, "velocity")):
                if ident in seen:
                    raise self.fail(f"{field}.{sub}", f"duplicate name {ident!r}")
                seen.add(ident)
            joints.append(Joint(name, velocity, kind, lower, upper))
        q = tuple(sp.Symbol(j.name, real=True) for j in joints)
        qd = tuple(sp.Symbol(j.velocity, real=True) for j in joints)
        self.joint_names = seen
        return tuple(joints), q, qd

    def interval(self, value: Any, field: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(field, "expected [lower, upper]")
        ends = []
        for k, end in enumerate(value):
            expr = parse_expression(end, {}, file=self.file, field=f"{field}[{k + 1}]")
            if not expr.is_real or not expr.is_finite:
                raise self.fail(f"{field}[{k + 1}]", "not a finite real number")
            ends.append(float(expr))
        if not ends[0] < ends[1]:
            raise self.fail(field, f"lower end {ends[0]} is not below upper end {ends[1]}")
        return ends[0], ends[1]

    def read_parameters(self, value: Any) -> tuple[Parameter, ...]:
        table = self.table(value, "parameters")
        params = []
        for name, raw in table.items():
            field = f"parameters.{name}"
            self.identifier(name, field)
            if name in self.joint_names:
                raise self.fail(field, f"{name!r} is already a joint name")
            entry = self.table(raw, field, _PARAM_KEYS)
            if "value" not in entry:
                raise self.fail(f"{field}.value", "missing")
            nominal = self.number(entry["value"], f"{field}.value")
            lower = upper = nominal
            if "interval" in entry:
                ends = entry["interval"]
                if not isinstance(ends, list) or len(ends) != 2:
                    raise self.fail(f"{field}.interval", "expected [lower, upper]")
                lower = self.number(ends[0], f"{field}.interval[1]")
                upper = self.number(ends[1], f"{field}.interval[2]")
                if not lower <= nominal <= upper:
                    raise self.fail(
                        f"{field}.interval",
                        f"[{float(lower)}, {float(upper)}] does not contain the value "
                        f"{float(nominal)}",
                    )
            unit = self.text(entry.get("unit", ""), f"{field}.unit")
            description = self.text(entry.get("description", ""), f"{field}.description")
            params.append(Parameter(name, nominal, lower, upper, unit, description))
        return tuple(params)

    def read_abbreviations(self, value: Any) -> None:
        for name, text in self.table(value, "abbreviations").items():
            field = f"abbreviations.{name}"
            self.identifier(name, field)
            if name in self.names:
                raise self.fail(field, f"{name!r} is already declared")
            self.names[name] = parse_expression(text, self.names, file=self.file, field=field)

    def expression(self, value: Any, field: str, static: bool = True) -> sp.Expr:
        """Parse one expression; a static one (M, G, links) may not use velocities."""
        expr = parse_expression(value, self.names, file=self.file, field=field)
        if static and expr.free_symbols & set(self.velocity_names.values()):
            raise self.fail(field, "may not depend on the joint velocities")
        self.check_defined(expr, field)
        return expr

    def check_defined(self, expr: sp.Expr, field: str) -> None:
        """Refuse a complex constant or a division by an expression that is identically zero."""
        if expr.has(sp.I):
            raise self.fail(field, "is not real: it contains a complex number (e.g. sqrt(-1))")
        if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            raise self.fail(field, "is undefined or infinite (a division by zero)")
        for power in expr.atoms(sp.Pow):
            if power.exp.is_negative and power.base.free_symbols:
                test = is_zero(power.base, self.angles)
                if test.zero and test.exact:
                    raise self.fail(
                        field,
                        f"divides by zero: the denominator {echo(sp.sstr(power.base))} "
                        "is identically zero",
                    )

    def sample_points(self, symbols: list, joints, parameters) -> np.ndarray:
        """Seeded points of the model's own box: joint ranges, parameter intervals, |qd| <= 1."""
        ranges = {}
        for j in joints:
            ranges[j.name] = (j.lower, j.upper)
            ranges[j.velocity] = (-1.0, 1.0)
        for p in parameters:
            ranges[p.name] = (float(p.lower), float(p.upper))
        lower = np.array([ranges[s.name][0] for s in symbols])
        upper = np.array([ranges[s.name][1] for s in symbols])
        k = len(symbols)
        # the centre, the lower and the upper corner, then seeded random points
        unit = np.vstack([np.full((1, k), 0.5), np.zeros((1, k)), np.ones((1, k))])
        unit = np.vstack([unit, np.random.default_rng(0).random((_SAMPLES, k))])
        return lower + unit * (upper - lower)

    def check_finite(self, matrices: dict[str, sp.Matrix], joints, parameters) -> None:
        """Refuse an entry that is not a finite real number at some point of the model's box.

        Such a point is a witness: the dynamics are undefined (NaN) or overflow
        the floating-point range there, so nothing about them can be certified.
        """
        symbols = sorted(
            {s for m in matrices.values() for s in m.free_symbols}, key=lambda s: s.name
        )
        points = self.sample_points(symbols, joints, parameters) if symbols else np.zeros((1, 0))
        entries = []
        for label, matrix in matrices.items():
            for i in range(matrix.rows):
                for j in range(matrix.cols):
                    index = f"{i + 1}" if matrix.cols == 1 else f"{i + 1},{j + 1}"
                    entries.append((f"{label}[{index}]", matrix[i, j]))

        def evaluate(exprs: list) -> list[np.ndarray]:
            # one generated function for all entries: lambdify's code generation dominates
            f = sp.lambdify(symbols, exprs, modules="numpy")
            with np.errstate(all="ignore"):
                return [np.broadcast_to(v, len(points)) for v in f(*points.T)]

        try:
            values = evaluate([e for _, e in entries])
        except (OverflowError, ZeroDivisionError, ValueError, TypeError):
            values = []
            for _, expr in entries:  # find the entry that raised
                try:
                    values.extend(evaluate([expr]))
                except (OverflowError, ZeroDivisionError, ValueError, TypeError):
                    values.append(np.full(len(points), np.nan))
        for (field, _), value in zip(entries, values, strict=True):
            bad = ~np.isfinite(value)
            if bad.any():
                k = int(np.argmax(bad))
                at = ", ".join(f"{s.name}={v:.4g}" for s, v in zip(symbols, points[k], strict=True))
                raise self.fail(
                    field,
                    f"is not a finite real number at {at or 'every point'} "
                    "(undefined, or beyond the floating-point range)",
                )

    def check_links(self, links, parameters) -> None:
        """Refuse a negative mass or a physically impossible inertia tensor (exactly, at the
        nominal parameters and at the ends of their intervals)."""
        for k, link in enumerate(links):
            field = f"links[{k + 1}]"
            for values in self.parameter_points(parameters, link):
                where = ", ".join(f"{n}={float(v):g}" for n, v in values.items())
                where = f" at {where}" if where else ""
                sub = {sp.Symbol(n, real=True): v for n, v in values.items()}
                mass = link.mass.xreplace(sub)
                if mass.is_number and mass.is_negative:
                    raise self.fail(f"{field}.mass", f"is negative ({float(mass):g}){where}")
                inertia = link.inertia.xreplace(sub)
                if not all(e.is_number for e in inertia):
                    continue
                if (
                    inertia[0, 0] == 0
                    and inertia[1, 1] == 0
                    and not any(inertia[a, b] for a in range(3) for b in range(3) if a != b)
                ):
                    # Izz only (a planar link): only its sign can be checked
                    if inertia[2, 2].is_negative:
                        raise self.fail(f"{field}.inertia", f"Izz is negative{where}")
                    continue
                second = sp.eye(3) * inertia.trace() / 2 - inertia
                minors = [second[r, r] for r in range(3)]
                minors += [
                    second.extract(list(rc), list(rc)).det() for rc in ((0, 1), (0, 2), (1, 2))
                ]
                minors.append(second.det())
                if any(m.is_negative for m in minors):
                    raise self.fail(
                        f"{field}.inertia",
                        "is not a physical inertia tensor" + where + ": it must be positive "
                        "semidefinite with principal moments obeying the triangle inequalities "
                        "(I1 + I2 >= I3)",
                    )

    def parameter_points(self, parameters, link) -> list[dict[str, sp.Rational]]:
        """Nominal values, then each parameter of the link at the ends of its interval."""
        used = {s.name for e in (link.mass, *link.inertia) for s in e.free_symbols}
        chosen = [p for p in parameters if p.name in used]
        nominal = {p.name: p.nominal for p in chosen}
        points = [nominal]
        for p in chosen:
            if not p.is_exact:
                points += [nominal | {p.name: p.lower}, nominal | {p.name: p.upper}]
        return points

    def vector(self, value: Any, field: str, n: int, static: bool = True) -> list:
        if not isinstance(value, list):
            raise self.fail(field, f"expected an array of {n} expressions")
        if len(value) != n:
            raise self.fail(field, f"expected {n} entries, got {len(value)}")
        return [self.expression(v, f"{field}[{i + 1}]", static) for i, v in enumerate(value)]

    def matrix(
        self, value: Any, field: str, n: int, angles: list, *, static: bool, symmetric: bool
    ) -> sp.ImmutableMatrix:
        if isinstance(value, list):
            if len(value) != n or not all(isinstance(r, list) for r in value):
                raise self.fail(
                    field, f"expected {n} rows of {n} entries (the robot has {n} joints)"
                )
            rows = []
            for i, row in enumerate(value):
                if len(row) != n:
                    raise self.fail(f"{field}[{i + 1}]", f"expected {n} entries, got {len(row)}")
                rows.append(
                    [
                        self.expression(v, f"{field}[{i + 1},{j + 1}]", static)
                        for j, v in enumerate(row)
                    ]
                )
            result = sp.Matrix(rows)
            if symmetric:
                for i in range(n):
                    for j in range(i + 1, n):
                        if not is_zero(result[i, j] - result[j, i], angles).zero:
                            raise self.fail(
                                f"{field}[{j + 1},{i + 1}]",
                                f"matrix is not symmetric: entry ({i + 1},{j + 1}) differs from "
                                f"({j + 1},{i + 1})",
                            )
            return sp.ImmutableMatrix(result)
        table = self.table(value, field)
        entries: dict[tuple[int, int], sp.Expr] = {}
        for key, raw in table.items():
            if not (isinstance(key, str) and len(key) == 2 and key.isdigit()):
                raise self.fail(f"{field}.{key}", "entry keys are two digits 'ij' (1-based)")
            i, j = int(key[0]) - 1, int(key[1]) - 1
            if not (0 <= i < n and 0 <= j < n):
                raise self.fail(f"{field}.{key}", f"index outside a {n}x{n} matrix")
            entries[(i, j)] = self.expression(raw, f"{field}.{key}", static)
        result = sp.zeros(n, n)
        for (i, j), expr in entries.items():
            result[i, j] = expr
        if symmetric:
            for (i, j), expr in entries.items():
                if (j, i) in entries:
                    if i < j and not is_zero(expr - entries[(j, i)], angles).zero:
                        raise self.fail(
                            f"{field}.{j + 1}{i + 1}",
                            f"conflicting duplicate entries: {i + 1}{j + 1} and {j + 1}{i + 1} "
                            "differ",
                        )
                else:
                    result[j, i] = expr
        return sp.ImmutableMatrix(result)

    def require_differentiable(self, M: sp.Matrix, q: tuple[sp.Symbol, ...]) -> None:
        """Refuse C = "christoffel" from an M that is not differentiable in the joints.

        The Christoffel symbols are derivatives of M: sign of a joint
        expression differentiates to a Dirac delta and abs to a jump, which no
        bound or simulation can evaluate.
        """
        for (i, j), entry in np.ndenumerate(np.array(M.tolist(), dtype=object)):
            kinks = [f for f in entry.atoms(sp.sign, sp.Abs) if f.args[0].free_symbols & set(q)]
            if kinks:
                raise self.fail(
                    f"closed_form.M[{i + 1},{j + 1}]",
                    f"uses {kinks[0]} of a joint position, which C = 'christoffel' would "
                    "differentiate (not differentiable there); write C explicitly",
                )

    def read_closed_form(self, value: Any, n: int, angles: list):
        table = self.table(value, "closed_form", {"M", "C", "G"})
        for key in ("M", "C", "G"):
            if key not in table:
                raise self.fail(f"closed_form.{key}", "missing")
        M = self.matrix(table["M"], "closed_form.M", n, angles, static=True, symmetric=True)
        G = sp.ImmutableMatrix(self.vector(table["G"], "closed_form.G", n))
        raw_c = table["C"]
        if raw_c == "christoffel":
            return M, None, G, "christoffel"
        if isinstance(raw_c, str):
            raise self.fail("closed_form.C", "expected a matrix or the word 'christoffel'")
        C = self.matrix(raw_c, "closed_form.C", n, angles, static=False, symmetric=False)
        self.check_linear_in_velocity(C, "closed_form.C")
        return M, C, G, "given"

    def check_linear_in_velocity(self, C: sp.Matrix, field: str) -> None:
        qd = list(self.velocity_names.values())
        at_rest = C.xreplace({v: 0 for v in qd})
        for i in range(C.rows):
            for j in range(C.cols):
                entry = C[i, j]
                if sp.expand(at_rest[i, j]) != 0 or any(
                    sp.expand(entry.diff(a, b)) != 0 for a in qd for b in qd
                ):
                    raise self.fail(
                        f"{field}[{i + 1},{j + 1}]",
                        "C must be linear and homogeneous in the joint velocities",
                    )

    def read_links(self, value: Any, joints: tuple[Joint, ...]) -> tuple[Link, ...]:
        if not isinstance(value, list) or len(value) != len(joints):
            raise self.fail("links", f"expected {len(joints)} [[links]] tables, one per joint")
        links = []
        for i, raw in enumerate(value):
            field = f"links[{i + 1}]"
            entry = self.table(raw, field, _LINK_KEYS)
            joint = entry.get("joint", joints[i].name)
            if joint != joints[i].name:
                raise self.fail(
                    f"{field}.joint", f"expected {joints[i].name!r} (links follow joints)"
                )
            for key in ("a", "mass", "com", "inertia"):
                if key not in entry:
                    raise self.fail(f"{field}.{key}", "missing")

            def scalar(key: str, default: Any = 0) -> sp.Expr:
                return self.expression(entry.get(key, default), f"{field}.{key}")  # noqa: B023

            com = self.vector(entry["com"], f"{field}.com", 3)
            inertia = self.inertia(entry["inertia"], f"{field}.inertia")
            links.append(
                Link(
                    joint,
                    scalar("a"),
                    scalar("alpha"),
                    scalar("d"),
                    scalar("offset"),
                    scalar("mass"),
                    tuple(com),
                    inertia,
                )
            )
        return tuple(links)

    def inertia(self, value: Any, field: str) -> sp.ImmutableMatrix:
        if not isinstance(value, list):
            return sp.ImmutableMatrix(sp.diag(0, 0, self.expression(value, field)))
        if len(value) == 3:
            return sp.ImmutableMatrix(sp.diag(*self.vector(value, field, 3)))
        if len(value) == 6:
            xx, yy, zz, xy, xz, yz = self.vector(value, field, 6)
            return sp.ImmutableMatrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        raise self.fail(field, "expected Izz, [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]")
