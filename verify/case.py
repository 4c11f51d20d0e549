"""Case files: a robot model together with gains, trajectory, envelope and disturbance.

A case is what an engineer hands the toolkit: "this robot, this controller,
these gains, this task; do the theorems apply?"  Like a model file it is
data (TOML), read through the whitelisting parser.  Layout::

    [case]
    name = "bouakrif-puma560"
    title = "..."
    source = "..."                  # paper section the numbers come from
    model = "puma560-3"             # bundled model name, or a path relative to this file
                                    # (then a bundled file name; never the working directory)
    law_parameters = "nominal"      # or "true": the law uses the robot's own parameters
    theorems = ["doilc"]            # theorem ids (see `verify theorems`)
    notes = ["..."]                 # statements of how the paper was read

    [gains]                         # scalar (times I), list (diagonal) or rows (full matrix)
    sigma = 25
    K_v = 27
    eta = [4, 4, 4]

    [trajectory]
    T = 3                           # horizon (ILC) or period (repetitive laws)
    q_d = ["pi/2*sin(2*pi*t) + pi", "..."]   # expressions in t; derivatives are symbolic

    [envelope]                      # where the bounds are taken
    joints = [[-3.2, 3.2], ...]     # optional; default the model's joint ranges
    velocity = [[-11, 11], ...]     # or: velocity_margin = 1.0 around the desired velocity
                                    # (neither: the margin 1.0, stated as a default)
    parameters = "model"            # the model's parameter intervals (default)

    [disturbance]                   # a model of verify.disturbance, by its kind:
    kind = "friction"               # "none", "friction" (Bouakrif (30)-(34)) or "tayebi"
    c1 = [100, 100, 100]            # Coulomb level (friction)
    c2 = [30, 30, 30]               # viscous coefficient (friction)
    l = 0.1                         # velocity width of the revised model (33)
    K = 400                         # torque saturation of the revised model (34)

    [initial]
    policy = "resetting"            # or "alignment" (unstated: resetting is not assumed to hold)
    q = [...]                       # initial state of the first trial (default q_d(0))
    qd = [...]

    [reported]                      # constants a paper reports, for the audit
    g_m = 89.5

    [regressor]                     # Tayebi's Psi for P3 (Theorem 1)
    Psi = [["qd2*sin(q2)", ...], ...]

    [simulation]                    # settings of `verify simulate`
    iterations = 40
    dt = 0.001
    sign = "sgn"                    # Tayebi's sign terms: "sgn" (the theorems' own,
                                    # elementwise), "remark7-vector" or
                                    # "remark7-elementwise" (Remark 7's saturation, width eps)

A *gain file* holds only gains, as the ``[gains]`` table writes them, at its
top level: TOML (``K_P = 10``) or JSON (``{"K_P": 10}``), read as the exact
decimals it writes.  :func:`with_gains` puts its gains in place of the
case's: the names and shapes must be the case's own (an unknown or missing
name is refused with the nearest known one), and the case then names the
gain file and its SHA-256 (:attr:`Case.gains_file`).

Every field is validated here for its *form*, its numbers, lists and
intervals by :class:`verify.case_values.CaseValueReader` (numbers finite, of
bounded digits and magnitude), matrices square and of the right size, names
declared; whether the gains a theorem needs are present, symmetric and
definite is checked by the theorem catalogue, which knows what each theorem
requires.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any, Literal

import numpy as np
import sympy as sp

from verify.case_values import CaseValueReader
from verify.disturbance import Disturbance, read_disturbance
from verify.errors import ArgumentError, InputError
from verify.model.expr import parse_expression
from verify.model.files import load_model
from verify.model.paths import (
    cases_dir,
    existing_file,
    file_sha256,
    read_toml,
    resolve_beside,
    spelled_as_path,
)
from verify.model.symbolic import RobotModel

__all__ = [
    "SIGN_LAW_NAMES",
    "Case",
    "Disturbance",
    "EnvelopeSpec",
    "Trajectory",
    "bundled_cases",
    "case_from_data",
    "load_case",
]

T_SYMBOL = sp.Symbol("t", real=True)

_TOP = {
    "case",
    "gains",
    "trajectory",
    "envelope",
    "disturbance",
    "initial",
    "reported",
    "regressor",
    "simulation",
}
_CASE = {"name", "title", "source", "model", "theorems", "base_law", "law_parameters", "notes"}
_ENVELOPE = {"joints", "velocity", "velocity_margin", "parameters"}
_INITIAL = {"policy", "q", "qd"}
_SIMULATION = {"iterations", "dt", "periods", "eps", "seed", "sign"}
SIGN_LAW_NAMES = ("sgn", "remark7-vector", "remark7-elementwise")
"""What ``simulation.sign`` may name (:data:`verify.simulate.sliding.SIGN_LAWS`)."""
DEFAULT_VELOCITY_MARGIN = 1.0
"""Velocity margin (rad/s or m/s per joint) around the desired velocities' range when the
case states neither ``envelope.velocity`` nor ``envelope.velocity_margin``: the envelope
must contain what the theorem ranges over, the desired velocities, and every bundled case
states this margin."""


@dataclass(frozen=True)
class Trajectory:
    """Desired joint trajectory q_d(t) on [0, T], with symbolic derivatives.

    Attributes
    ----------
    T : float
        Horizon of a trial (ILC) or period (repetitive laws).
    exact_T : sympy.Rational or None
        T exactly as written (a decimal is an exact rational).
    q, qd, qdd, qddd : sympy.ImmutableMatrix
        q_d(t) and its first three time derivatives (n x 1, in ``t``).
    text : tuple of str
        The expressions as written in the case file.
    """

    T: float
    q: sp.ImmutableMatrix
    qd: sp.ImmutableMatrix
    qdd: sp.ImmutableMatrix
    qddd: sp.ImmutableMatrix
    text: tuple[str, ...]
    exact_T: sp.Rational | None = None

    @property
    def T_exact(self) -> sp.Rational:
        """T as the exact rational written in the file (the float's own value otherwise)."""
        return self.exact_T if self.exact_T is not None else sp.Rational(*self.T.as_integer_ratio())

    @property
    def t(self) -> sp.Symbol:
        """The time symbol."""
        return T_SYMBOL

    def evaluate(self, times: np.ndarray, order: int = 0) -> np.ndarray:
        """Values of the ``order``-th derivative at ``times``: shape (len(times), n)."""
        matrix = (self.q, self.qd, self.qdd, self.qddd)[order]
        funcs = [sp.lambdify(T_SYMBOL, e, modules="numpy") for e in matrix]
        times = np.asarray(times, dtype=float)
        return np.stack([np.broadcast_to(f(times), times.shape) for f in funcs], axis=-1)


@dataclass(frozen=True)
class EnvelopeSpec:
    """Where the constants are bounded, as written in the case (turned into boxes by bounds)."""

    joints: tuple[tuple[float, float], ...] | None
    velocity: tuple[tuple[float, float], ...] | None
    velocity_margin: float | None
    parameters: Literal["model", "nominal"]
    margin_default: bool = False
    """Whether ``velocity_margin`` is :data:`DEFAULT_VELOCITY_MARGIN` because the case states
    no velocity envelope (said so among the assumptions made)."""


@dataclass(frozen=True, eq=False)
class Case:
    """A validated case file.

    Attributes
    ----------
    name, title, source : str
    path : pathlib.Path
    model : RobotModel
    theorems : tuple of str
    gains : dict of str to numpy.ndarray
        Each gain as written: 0-d (scalar), 1-d (diagonal) or 2-d (matrix), in floats.
    exact_gains : dict of str to numpy.ndarray
        The same gains as exact rationals (object arrays of sympy.Rational): a
        decimal written in the file is the rational it denotes.
    law_parameters : {"nominal", "true"}
        Whether the law uses the model's nominal parameters or the robot's
        true ones (an assumption the case states; Sadegh et al.'s w_d = 0).
    trajectory : Trajectory
    envelope : EnvelopeSpec
    disturbance : Disturbance
    initial_policy : {"resetting", "alignment"}
        As stated in ``initial.policy``; "resetting" when the case states none
        (``initial_stated`` then False, and no theorem takes it as given).
    initial_q, initial_qd : numpy.ndarray or None
        In floats, for the simulation.
    initial_exact : dict of str to tuple of sympy.Rational
        ``initial.q`` and ``initial.qd`` (keys "q", "qd") as the exact rationals
        written, which the initial conditions are decided on.
    initial_stated : bool
        Whether the case states ``initial.policy``.
    reported : dict of str to float
    psi : sympy.ImmutableMatrix or None
    simulation : dict
    base_law : str or None
        For a theorem registered as a variant over others (Tayebi's Theorem 4,
        ``ailc-4``): the theorem whose law it runs (the registry checks which).
    notes : tuple of str
    sha256 : str
        Hash of the case file's bytes.
    gains_file : tuple of (str, str) or None
        The gain file the gains come from and its SHA-256 (:func:`with_gains`);
        None when they are the case file's own.
    """

    name: str
    title: str
    source: str
    path: Path
    model: RobotModel
    theorems: tuple[str, ...]
    gains: dict[str, np.ndarray]
    trajectory: Trajectory
    envelope: EnvelopeSpec
    disturbance: Disturbance
    initial_policy: Literal["resetting", "alignment"]
    initial_q: np.ndarray | None
    initial_qd: np.ndarray | None
    reported: dict[str, float]
    psi: sp.ImmutableMatrix | None
    simulation: dict[str, Any] = field(default_factory=dict)
    base_law: str | None = None
    notes: tuple[str, ...] = ()
    sha256: str = ""
    exact_gains: dict[str, np.ndarray] = field(default_factory=dict)
    law_parameters: Literal["nominal", "true"] = "nominal"
    initial_exact: dict[str, tuple[sp.Rational, ...]] = field(default_factory=dict)
    initial_stated: bool = True
    gains_file: tuple[str, str] | None = None

    def exact_initial(self, label: Literal["q", "qd"]) -> tuple[sp.Rational, ...] | None:
        """``initial.q`` or ``initial.qd`` as exact rationals (None when the case gives none).

        The file's rationals while the floats are still theirs; a case whose
        floats were replaced in memory gets the floats' own binary rationals.
        """
        floats = self.initial_q if label == "q" else self.initial_qd
        if floats is None:
            return None
        exact = self.initial_exact.get(label)
        if exact is not None and [float(v) for v in exact] == list(floats):
            return exact
        return tuple(sp.Rational(*float(v).as_integer_ratio()) for v in floats)

    def gain(self, name: str, size: int, *, theorem: str) -> np.ndarray:
        """A gain as a ``size`` x ``size`` matrix (scalar -> s I, list -> diagonal).

        Raises
        ------
        InputError
            If the gain is missing or has the wrong size for the theorem.
        """
        field_name = f"gains.{name}"
        if name not in self.gains:
            raise InputError(str(self.path), field_name, f"missing (theorem {theorem} needs it)")
        value = self.gains[name]
        if value.ndim == 0:
            return float(value) * np.eye(size)
        if value.ndim == 1:
            if value.size != size:
                raise InputError(
                    str(self.path),
                    field_name,
                    f"has {value.size} diagonal entries, theorem {theorem} needs {size}",
                )
            return np.diag(value)
        if value.shape != (size, size):
            raise InputError(
                str(self.path),
                field_name,
                f"is {value.shape[0]}x{value.shape[1]}, theorem {theorem} needs {size}x{size}",
            )
        return value.copy()

    def scalar(self, name: str, *, theorem: str) -> float:
        """A scalar gain (e.g. sigma, gamma)."""
        value = self.gains.get(name)
        if value is None:
            raise InputError(
                str(self.path), f"gains.{name}", f"missing (theorem {theorem} needs it)"
            )
        if value.ndim != 0:
            raise InputError(str(self.path), f"gains.{name}", "must be a scalar")
        return float(value)

    def with_gains(self, gains: dict[str, np.ndarray]) -> Case:
        """The case with other gains, given as floats.

        A float gain stands for the decimal it prints as (``repr``), which is
        what a case file written from it says; gains equal to the case's keep
        their exact form.
        """
        exact = {}
        for k, v in gains.items():
            value = np.asarray(v, dtype=float)
            if k in self.gains and np.array_equal(value, self.gains[k]) and k in self.exact_gains:
                exact[k] = self.exact_gains[k]
            else:
                exact[k] = np.vectorize(_printed_decimal, otypes=[object])(value)
        floats = {k: np.asarray(v, dtype=float) for k, v in gains.items()}
        return dataclasses.replace(self, gains=floats, exact_gains=exact)

    def _exact(self, name: str) -> np.ndarray:
        if name in self.exact_gains:
            return self.exact_gains[name]
        # a case built from floats: each float is the binary rational it is
        floats = self.gains[name]
        return np.vectorize(lambda x: sp.Rational(*float(x).as_integer_ratio()), otypes=[object])(
            floats
        )

    def exact_scalar(self, name: str, *, theorem: str) -> sp.Rational:
        """A scalar gain as the exact rational written in the file."""
        self.scalar(name, theorem=theorem)
        return self._exact(name)[()]

    def exact_gain(self, name: str, size: int, *, theorem: str) -> sp.ImmutableMatrix:
        """A gain as an exact ``size`` x ``size`` matrix of rationals (see :meth:`gain`)."""
        self.gain(name, size, theorem=theorem)
        value = self._exact(name)
        if value.ndim == 0:
            return sp.ImmutableMatrix(value[()] * sp.eye(size))
        if value.ndim == 1:
            return sp.ImmutableMatrix(sp.diag(*value))
        return sp.ImmutableMatrix(value.tolist())


def _printed_decimal(x: float) -> sp.Rational:
    """The exact rational of the decimal a float prints as (ArgumentError for NaN/infinity)."""
    if not math.isfinite(x):
        raise ArgumentError("gains", f"gain {x} is not a finite number")
    return sp.Rational(repr(float(x)))


def bundled_cases() -> dict[str, Path]:
    """Bundled case files by name: the case files of :func:`verify.model.paths.cases_dir`."""
    found = {}
    folder = cases_dir()
    if folder.is_dir():
        # by name, not file name: "puma560.toml" sorts after "puma560-6.toml" ('.' > '-')
        for path in sorted(folder.glob("*.toml"), key=lambda p: p.stem):
            try:
                if "case" in read_toml(path):
                    found[path.stem] = path
            except InputError:
                continue
    return found


def resolve_case(name_or_path: str | os.PathLike[str]) -> Path:
    """Path of a bundled case name or of an existing case file (as
    :func:`verify.model.paths.resolve_path`)."""
    text = os.fspath(name_or_path)
    if spelled_as_path(text) or isinstance(name_or_path, os.PathLike):
        return existing_file(text, "case")
    cases = bundled_cases()
    if text in cases:
        return cases[text]
    if os.path.lexists(text):
        return existing_file(text, "case")
    raise InputError(text, "case", f"unknown case (bundled: {', '.join(cases) or 'none'})")


def with_gains(case: Case, path: str | os.PathLike[str]) -> Case:
    """The case with the gains of a gain file in place of its own (see the module docstring).

    Raises
    ------
    InputError
        For a missing or malformed file, a name the case's gains do not have
        or lack (with the nearest known name), or a shape other than the
        case's, naming the gain file and the field.
    """
    target = existing_file(os.fspath(path), "gains")
    if target.suffix.lower() == ".json":
        data = _json_gains(target)
    else:
        data = read_toml(target, parse_float=Decimal)
    reader = _CaseReader(data, target)
    gains, exact = reader.read_gains(data, prefix="")
    # a name the case lacks first: a typo also leaves the name it meant missing
    for name in [*sorted(set(gains) - set(case.gains)), *sorted(set(case.gains) - set(gains))]:
        if name in gains:
            nearest = difflib.get_close_matches(name, sorted(case.gains), n=1)
            hint = f"; did you mean {nearest[0]}?" if nearest else ""
            reason = f"not a gain of {case.name} (its gains: {', '.join(sorted(case.gains))}){hint}"
        else:
            reason = f"missing: {case.name} has the gain {name}, which the file must give"
        raise reader.fail(name, reason)
    for name, value in gains.items():
        if np.shape(value) != np.shape(case.gains[name]):
            raise reader.fail(
                name,
                f"shape {np.shape(value)} where {case.name} writes {np.shape(case.gains[name])}",
            )
    return dataclasses.replace(
        case, gains=gains, exact_gains=exact, gains_file=(str(target), file_sha256(target))
    )


def _json_gains(path: Path) -> dict[str, Any]:
    """A JSON gain file, its numbers as the exact decimals written; NaN and infinities refused."""
    import json

    def refuse(token: str) -> None:
        raise InputError(str(path), "file", f"{token} is not a number a gain may take")

    try:
        data = json.loads(
            path.read_bytes().decode("utf-8"), parse_float=Decimal, parse_constant=refuse
        )
    except UnicodeDecodeError:
        raise InputError(str(path), "file", "not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise InputError(str(path), "file", f"malformed JSON: {exc}") from None
    except OSError as exc:
        raise InputError(str(path), "file", f"cannot read: {exc.strerror}") from None
    if not isinstance(data, dict):
        raise InputError(str(path), "file", "expected an object of gains by name")
    return data


def load_case(name_or_path: str | os.PathLike[str]) -> Case:
    """Load and validate a case from a bundled name or a TOML file.

    Parameters
    ----------
    name_or_path : str or path

    Returns
    -------
    Case

    Raises
    ------
    InputError
        For a missing, malformed or inconsistent case file, naming the file,
        the field and the reason.
    """
    path = resolve_case(name_or_path)
    # decimals as written, so that gains are the exact rationals the file denotes
    return case_from_data(read_toml(path, parse_float=Decimal), path)


def case_from_data(data: dict[str, Any], path: Path) -> Case:
    """Build a Case from already-parsed TOML data (see the module docstring).

    ``path`` is the file named in errors and the base of a relative model path.
    """
    return _CaseReader(data, path).read()


class _CaseReader(CaseValueReader):
    def read(self) -> Case:
        unknown = sorted(set(self.data) - _TOP)
        if unknown:
            raise self.fail(unknown[0], f"unknown table (allowed: {', '.join(sorted(_TOP))})")
        meta = self.table("case", _CASE, required=True)
        name = meta.get("name", self.path.stem)
        if not isinstance(name, str):
            raise self.fail("case.name", "expected a string")
        model = self.read_model(meta.get("model"))
        n = model.n
        theorems = self.strings(meta.get("theorems", []), "case.theorems")
        if not theorems:
            raise self.fail("case.theorems", "list at least one theorem id")
        repeated = sorted({t for t in theorems if theorems.count(t) > 1})
        if repeated:
            raise self.fail("case.theorems", f"{repeated[0]!r} is listed twice")
        gains, exact_gains = self.read_gains()
        trajectory = self.read_trajectory(n)
        return Case(
            name=name,
            title=str(meta.get("title", name)),
            source=str(meta.get("source", "")),
            path=self.path,
            model=model,
            theorems=theorems,
            gains=gains,
            exact_gains=exact_gains,
            law_parameters=self.read_law_parameters(meta),
            trajectory=trajectory,
            envelope=self.read_envelope(n),
            disturbance=self.read_disturbance(n),
            **self.read_initial(n),
            reported=self.read_reported(),
            psi=self.read_psi(model),
            simulation=self.read_simulation(),
            base_law=self.read_base_law(meta),
            notes=self.strings(meta.get("notes", []), "case.notes"),
            sha256=file_sha256(self.path),
        )

    def read_law_parameters(self, meta: dict[str, Any]) -> str:
        law_parameters = meta.get("law_parameters", "nominal")
        if law_parameters not in ("nominal", "true"):
            raise self.fail(
                "case.law_parameters",
                f"expected 'nominal' or 'true' (the robot's own), got {law_parameters!r}",
            )
        return law_parameters

    def read_base_law(self, meta: dict[str, Any]) -> str | None:
        # Only its form: which theorems run over a base law, and over which, is the theorem
        # registry's to say (verify.theorems.get_theorem refuses a missing or wrong one).
        base = meta.get("base_law")
        if base is None:
            return None
        if not isinstance(base, str) or not base:
            raise self.fail("case.base_law", f"expected a theorem id, got {base!r}")
        return base

    def read_model(self, value: Any) -> RobotModel:
        if not isinstance(value, str) or not value:
            raise self.fail("case.model", "expected a bundled model name or a relative path")
        # beside the case file, then a bundled model: never the working directory
        try:
            target = resolve_beside(value, self.path.parent, "case.model")
        except InputError as exc:
            raise self.fail("case.model", exc.reason) from None
        try:
            return load_model(target)
        except InputError as exc:
            if exc.field == "model":
                raise self.fail("case.model", exc.reason) from None
            raise

    def read_gains(
        self, table: dict[str, Any] | None = None, prefix: str = "gains."
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The gains (floats, and exact) of the ``[gains]`` table, or of ``table`` whose
        fields are named ``prefix + key``."""
        table = self.table("gains", set()) if table is None else table
        gains, exact = {}, {}
        for key, value in table.items():
            field_name = f"{prefix}{key}"
            if isinstance(value, list) and value and all(isinstance(r, list) for r in value):
                rows = [
                    [
                        self.exact_number(v, f"{field_name}[{i + 1},{j + 1}]")
                        for j, v in enumerate(r)
                    ]
                    for i, r in enumerate(value)
                ]
                if any(len(r) != len(rows) for r in rows):
                    raise self.fail(field_name, "a matrix gain must be square")
                array = np.empty((len(rows), len(rows)), dtype=object)
                array[:, :] = rows
            elif isinstance(value, list):
                if not value:
                    raise self.fail(field_name, "empty list")
                array = np.empty(len(value), dtype=object)
                array[:] = [
                    self.exact_number(v, f"{field_name}[{i + 1}]") for i, v in enumerate(value)
                ]
            else:
                array = np.empty((), dtype=object)
                array[()] = self.exact_number(value, field_name)
            exact[key] = array
            gains[key] = array.astype(float)
        return gains, exact

    def read_trajectory(self, n: int) -> Trajectory:
        table = self.table("trajectory", {"T", "q_d"}, required=True)
        if "T" not in table:
            raise self.fail("trajectory.T", "missing")
        horizon = self.number(table["T"], "trajectory.T", positive=True)
        exact_T = self.exact_number(table["T"], "trajectory.T")
        raw = table.get("q_d")
        if not isinstance(raw, list) or len(raw) != n:
            raise self.fail("trajectory.q_d", f"expected {n} expressions in t, one per joint")
        exprs = [
            parse_expression(
                text, {"t": T_SYMBOL}, file=self.file, field=f"trajectory.q_d[{i + 1}]"
            )
            for i, text in enumerate(raw)
        ]
        q = sp.ImmutableMatrix(exprs)
        qd = q.diff(T_SYMBOL)
        qdd = qd.diff(T_SYMBOL)
        for order, matrix in enumerate((q, qd, qdd), start=0):
            for i, e in enumerate(matrix):
                if e.has(sp.sign, sp.Abs):
                    raise self.fail(
                        f"trajectory.q_d[{i + 1}]",
                        f"derivative {order} uses abs or sign; the theorems need smooth q_d",
                    )
        return Trajectory(
            horizon, q, qd, qdd, qdd.diff(T_SYMBOL), tuple(str(r) for r in raw), exact_T
        )

    def read_envelope(self, n: int) -> EnvelopeSpec:
        table = self.table("envelope", _ENVELOPE)
        joints = self.boxes(table["joints"], "envelope.joints", n) if "joints" in table else None
        velocity = (
            self.boxes(table["velocity"], "envelope.velocity", n) if "velocity" in table else None
        )
        margin, default = None, velocity is None and "velocity_margin" not in table
        if default:
            margin = DEFAULT_VELOCITY_MARGIN
        elif "velocity_margin" in table:
            if velocity is not None:
                raise self.fail(
                    "envelope.velocity_margin", "give velocity or velocity_margin, not both"
                )
            margin = self.number(table["velocity_margin"], "envelope.velocity_margin")
            if margin < 0:
                raise self.fail("envelope.velocity_margin", "must not be negative")
        params = table.get("parameters", "model")
        if params not in ("model", "nominal"):
            raise self.fail("envelope.parameters", "expected 'model' (the intervals) or 'nominal'")
        return EnvelopeSpec(joints, velocity, margin, params, default)

    def read_disturbance(self, n: int) -> Disturbance:
        # the model's own keys are checked by the model's class, once its kind is known
        return read_disturbance(self.table("disturbance", set()), self, n)

    def read_initial(self, n: int) -> dict[str, Any]:
        table = self.table("initial", _INITIAL)
        policy = table.get("policy", "resetting")
        if policy not in ("resetting", "alignment"):
            raise self.fail("initial.policy", f"expected resetting or alignment, got {policy!r}")
        exact = {
            label: self.exact_vector(table[label], f"initial.{label}", n)
            for label in ("q", "qd")
            if label in table
        }
        floats = {label: np.array([float(v) for v in values]) for label, values in exact.items()}
        return {
            "initial_policy": policy,
            "initial_q": floats.get("q"),
            "initial_qd": floats.get("qd"),
            "initial_exact": exact,
            "initial_stated": "policy" in table,
        }

    def read_reported(self) -> dict[str, float]:
        table = self.table("reported", set())
        return {k: self.number(v, f"reported.{k}") for k, v in table.items()}

    def read_psi(self, model: RobotModel) -> sp.ImmutableMatrix | None:
        table = self.table("regressor", {"Psi"})
        if "Psi" not in table:
            return None
        raw = table["Psi"]
        if (
            not isinstance(raw, list)
            or len(raw) != model.n
            or not all(isinstance(r, list) for r in raw)
        ):
            raise self.fail("regressor.Psi", f"expected {model.n} rows of expressions")
        width = len(raw[0])
        names = {j.name: q for j, q in zip(model.joints, model.q, strict=True)}
        names |= {j.velocity: v for j, v in zip(model.joints, model.qd, strict=True)}
        rows = []
        for i, row in enumerate(raw):
            if len(row) != width or width == 0:
                raise self.fail(f"regressor.Psi[{i + 1}]", f"expected {width} entries like row 1")
            rows.append(
                [
                    parse_expression(
                        v, names, file=self.file, field=f"regressor.Psi[{i + 1},{j + 1}]"
                    )
                    for j, v in enumerate(row)
                ]
            )
        return sp.ImmutableMatrix(rows)

    def read_simulation(self) -> dict[str, Any]:
        table = self.table("simulation", _SIMULATION)
        result: dict[str, Any] = {}
        for key in ("iterations", "periods", "seed"):
            if key in table:
                value = table[key]
                # zero trials would simulate nothing and report an empty sequence as non-increasing
                least = 0 if key == "seed" else 1
                if isinstance(value, bool) or not isinstance(value, int) or value < least:
                    kind = "a non-negative" if least == 0 else "a positive"
                    raise self.fail(f"simulation.{key}", f"expected {kind} integer")
                result[key] = value
        for key in ("dt", "eps"):
            if key in table:
                result[key] = self.number(table[key], f"simulation.{key}", positive=True)
        if "sign" in table:
            value = table["sign"]
            if not isinstance(value, str) or value not in SIGN_LAW_NAMES:
                raise self.fail(
                    "simulation.sign", f"expected one of {', '.join(SIGN_LAW_NAMES)}, got {value!r}"
                )
            result["sign"] = value
        return result
