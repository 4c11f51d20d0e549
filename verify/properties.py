"""Stage 2: structural properties of the robot dynamics, checked exactly.

The theorems assume properties of M, C and G that a model file may or may
not have: the printed entries of a paper are often rounded, and a C that
is not the Christoffel matrix of M breaks the skew-symmetry of Mdot - 2C
on which the Lyapunov arguments rest.  Each check here is exact (an
identity decided by :func:`verify.model.algebra.is_zero`, for every value of
the parameters at once: proved, refuted by a canonical form or a certified
nonzero value at a rational point, or reported as not decided) except
``inertia_positive_definite_sampled``, which
samples (certified bounds on the eigenvalues are the bounds stage's job),
and the residual magnitudes reported with a failed identity, which are
largest values over seeded random states.

Property ids
------------
``inertia_symmetric``
    M = M^T identically.
``inertia_positive_definite_sampled``
    lambda_min(M(q)) > 0 at seeded samples of the joint box (nominal parameters).
``inertia_positive_by_structure``
    M(q) is positive definite for every q, proved from the chain's bodies
    (:func:`inertia_positive_by_structure`; serial chains of bodies only).
``skew_symmetric``
    N = Mdot - 2C is skew-symmetric (Tayebi's P2): N + N^T = 0 identically.
``christoffel_consistent``
    C equals the Christoffel matrix of M, both as C qdot and as a matrix.
``gravity_is_gradient``
    dG_i/dq_j = dG_j/dq_i, i.e. G is the gradient of a potential.
``coriolis_symmetric``
    C(q, x) y = C(q, y) x for all x, y: the symmetry W(v1, v2, v3, v4) =
    W(v1, v3, v2, v4) of Sadegh et al.'s regressor, on which their
    desired-compensation laws rely.
``linear_parametrization``
    A regressor Y(q, qdot, v, a) and parameter vector theta with
    Y theta = M a + C v + G identically (models with parameters).

Tayebi's P3 depends on a case (the regressor Psi), so it is the separate
function :func:`regressor_span`.
"""

from __future__ import annotations

import functools
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from verify import cache
from verify.errors import ArgumentError, InputError
from verify.linalg import eigh
from verify.model.algebra import is_zero, trig_coefficients, trig_normal_form
from verify.model.chain import by_construction
from verify.model.files import file_sha256
from verify.model.positivity import positive_by_structure
from verify.model.stored import code_fingerprint, stored_expressions
from verify.model.symbolic import RobotModel, christoffel_matrix, inertia_derivative
from verify.model.workspace import ModelData, lambdify_matrix, sample_states

__all__ = [
    "PROPERTY_IDS",
    "PropertyReport",
    "PropertyResult",
    "Regressor",
    "ResidualEntry",
    "check_properties",
    "regressor",
    "regressor_span",
    "stored_regressor",
]


@dataclass(frozen=True)
class ResidualEntry:
    """One entry of a failed identity's residual, with its size over the sampled states.

    Attributes
    ----------
    label : str
        Which entry (``"N+N^T[1,2]"``).
    latex : str
        The entry as reduced by the exact check, in LaTeX.
    terms : tuple of str
        Its additive terms, each in LaTeX with its sign (to break a long entry into lines).
    magnitude : float
        Largest absolute value over the sampled states (nominal parameters,
        velocities and extra vectors in [-1, 1] per component): sampled, not
        certified, like ``PropertyResult.max_residual``.
    witness : dict of str to float
        The sampled state attaining ``magnitude``.
    """

    label: str
    latex: str
    terms: tuple[str, ...]
    magnitude: float
    witness: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        """Plain-data form for JSON output."""
        return {
            "label": self.label,
            "latex": self.latex,
            "magnitude": self.magnitude,
            "witness": dict(self.witness),
        }


@dataclass(frozen=True)
class PropertyResult:
    """Outcome of one property check.

    Attributes
    ----------
    id : str
    holds : bool or None
        None when the property does not apply to the model, or when it was
        neither proved nor refuted (then ``exact`` is False and ``detail``
        says "not decided").
    exact : bool
        True when ``holds`` was decided: proved symbolically, or refuted by a
        canonical form or a certified witness.
    detail : str
        One or two sentences for a reader.
    residual : dict of str to str
        Nonzero entries of the residual (entry label -> expression), when an
        identity fails.
    max_residual : float or None
        Largest absolute residual entry over the sampled states, with
        velocities in [-1, 1] per joint.
    witness : dict of str to float or None
        The sampled state attaining ``max_residual`` (or the smallest
        eigenvalue of M).
    data : dict
        Extra, property-specific results (e.g. the regressor's size).
    largest : tuple of ResidualEntry
        The entries of ``residual`` whose size was sampled, largest first (a
        report shows the first few in LaTeX, the full text elsewhere).
    """

    id: str
    holds: bool | None
    exact: bool
    detail: str
    residual: dict[str, str] = field(default_factory=dict)
    max_residual: float | None = None
    witness: dict[str, float] | None = None
    data: dict[str, Any] = field(default_factory=dict)
    largest: tuple[ResidualEntry, ...] = ()

    @property
    def verdict(self) -> str:
        """``"holds"``, ``"fails"``, ``"undecided"`` (neither proved nor refuted) or ``"n/a"``
        (the property does not apply to the model: decided, with no truth value)."""
        if self.holds is not None:
            return "holds" if self.holds else "fails"
        return "n/a" if self.exact else "undecided"

    def to_json(self) -> dict[str, Any]:
        """Plain-data form for JSON output."""
        return {
            "holds": self.holds,
            "verdict": self.verdict,
            "exact": self.exact,
            "detail": self.detail,
            "residual": dict(self.residual),
            "max_residual": self.max_residual,
            "witness": self.witness,
            **({"largest": [e.to_json() for e in self.largest]} if self.largest else {}),
            **({"data": self.data} if self.data else {}),
        }


@dataclass(frozen=True)
class PropertyReport:
    """All property checks of one model."""

    model: str
    properties: dict[str, PropertyResult]
    samples: int
    seed: int

    def to_json(self) -> dict[str, Any]:
        """``{"model": name, "properties": {id: {...}}, "sampling": {...}}``."""
        return {
            "model": self.model,
            "properties": {k: v.to_json() for k, v in self.properties.items()},
            "sampling": {"samples": self.samples, "seed": self.seed},
        }

    def _repr_html_(self) -> str:
        """Each property's verdict, how it was decided and why, as a table (notebooks)."""
        from verify.tables import html_table

        rows = [
            (pid, r.verdict, "exact" if r.exact else "sampled", r.detail)
            for pid, r in self.properties.items()
        ]
        caption = f"properties of {self.model}"
        return html_table(("property", "verdict", "how", "detail"), rows, caption=caption)


def _angles(model: RobotModel) -> list[sp.Symbol]:
    return [q for q, j in zip(model.q, model.joints, strict=True) if j.kind == "revolute"]


class _Sampler:
    """Seeded states shared by the checks of one report, evaluated at nominal parameters."""

    def __init__(self, model: RobotModel, samples: int, seed: int):
        self.model = model
        self.q, self.qd = sample_states(model, samples, seed)
        self.values = {s: sp.Float(float(v), 17) for s, v in model.nominal_values().items()}

    def entry_maxima(
        self, labelled: dict[str, sp.Expr], extra: Sequence[sp.Symbol] = (), seed: int = 1
    ) -> list[tuple[str, float, dict[str, float]]]:
        """Per entry: (label, largest |entry| over the samples, the state attaining it).

        ``extra`` symbols are drawn in [-1, 1] (seeded), one value per sample.
        """
        model = self.model
        symbols = [*model.q, *model.qd, *extra]
        matrix = sp.Matrix([e.xreplace(self.values) for e in labelled.values()])
        evaluate = lambdify_matrix(symbols, matrix)
        rng = np.random.default_rng(seed)
        columns = [*self.q.T, *self.qd.T, *rng.uniform(-1, 1, size=(len(extra), len(self.q)))]
        values = np.abs(evaluate(*columns)[..., 0])  # samples x entries
        maxima = []
        for index, label in enumerate(labelled):
            k = int(np.argmax(values[:, index]))
            witness = {s.name: float(c[k]) for s, c in zip(symbols, columns, strict=True)}
            maxima.append((label, float(values[k, index]), witness))
        return maxima


def _identity(
    pid: str,
    residual: sp.Matrix,
    labels: Sequence[str],
    model: RobotModel,
    sampler: _Sampler,
    what: str,
    extra: Sequence[sp.Symbol] = (),
) -> PropertyResult:
    """Check that every entry of ``residual`` vanishes identically."""
    angles = _angles(model)
    nonzero: dict[str, sp.Expr] = {}
    undecided: list[str] = []
    witnesses: list[str] = []
    methods = set()
    for label, entry in zip(labels, residual, strict=True):
        test = is_zero(entry, angles)
        methods.add(test.method if test.zero is not False or not test.witness else "witness")
        if test.zero is False:
            # the canonical form is cheap and shows what is left after cancellation
            nonzero[label] = trig_normal_form(entry, angles) or entry
            if test.witness:
                at = ", ".join(f"{k} = {v}" for k, v in test.witness.items())
                witnesses.append(f"{label} != 0 at {at}")
        elif test.zero is None:
            undecided.append(label)
    # entries that were literally zero say nothing about how the others were decided
    decided = methods - {"literally zero"}
    how = "decided by " + ", ".join(sorted(decided)) if decided else "every entry is 0 as built"
    if not nonzero and undecided:
        # neither proved nor refuted: a sampled agreement would be no proof
        return PropertyResult(
            pid,
            None,
            False,
            f"{what}: not decided: {', '.join(undecided)} neither proved identically zero "
            "nor refuted by a certified nonzero value",
            residual={k: str(residual[labels.index(k)]) for k in undecided},
        )
    if not nonzero:
        return PropertyResult(pid, True, True, f"{what}: holds identically ({how})")
    maxima = sampler.entry_maxima(nonzero, extra)
    # the first of the largest, as the sampled maximum over all entries at once was
    _, largest, witness = max(maxima, key=lambda m: m[1])
    entries = tuple(
        ResidualEntry(
            label,
            sp.latex(nonzero[label]),
            tuple(sp.latex(t) for t in sp.Add.make_args(nonzero[label])),
            magnitude,
            at,
        )
        for label, magnitude, at in sorted(maxima, key=lambda m: -m[1])
    )
    certified = f"; certified: {'; '.join(witnesses)}" if witnesses else ""
    return PropertyResult(
        pid,
        False,
        True,
        f"{what}: fails; {len(nonzero)} residual entries are not identically zero ({how})"
        f"{certified}; largest |residual| over {len(sampler.q)} sampled states (velocities in "
        f"[-1, 1]): {largest:.6g}",
        residual={k: str(v) for k, v in nonzero.items()},
        max_residual=largest,
        witness=witness,
        largest=entries,
    )


def _labels(name: str, n: int, m: int | None = None) -> list[str]:
    if m is None:
        return [f"{name}[{i + 1}]" for i in range(n)]
    return [f"{name}[{i + 1},{j + 1}]" for i in range(n) for j in range(m)]


def inertia_symmetric(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """M(q) = M(q)^T identically."""
    return _identity(
        "inertia_symmetric",
        model.M - model.M.T,
        _labels("M-M^T", model.n, model.n),
        model,
        sampler,
        "M = M^T",
    )


def inertia_positive_definite_sampled(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """lambda_min(M(q)) > 0 at the sampled joint positions (nominal parameters)."""
    data = ModelData(model)
    eig = eigh(data.M(sampler.q), vectors=False)[0]  # the same floats on every processor
    lowest = eig[:, 0]
    k = int(np.argmin(lowest))
    witness = {s.name: float(v) for s, v in zip(model.q, sampler.q[k], strict=True)}
    holds = bool(lowest.min() > 0)
    return PropertyResult(
        "inertia_positive_definite_sampled",
        holds,
        False,
        f"smallest eigenvalue of M over {len(sampler.q)} sampled joint positions: "
        f"{lowest.min():.6g}, largest eigenvalue: {eig[:, -1].max():.6g} (sampled, not "
        "certified: see `verify bounds` for beta1, beta2)",
        witness=witness,
        data={"min_eigenvalue": float(lowest.min()), "max_eigenvalue": float(eig[:, -1].max())},
    )


def inertia_positive_by_structure(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """M(q) > 0 for every q, from the bodies of a serial chain, decided exactly.

    The proof is :func:`verify.model.positivity.positive_by_structure`'s; models
    without a chain of bodies (closed forms) are not decided here: their P1 rests
    on beta1's certified lower end alone.
    """
    pid = "inertia_positive_by_structure"
    if model.dynamics is None:
        return PropertyResult(
            pid, None, True, "applies to serial chains of bodies (URDF models) only"
        )
    holds, detail = positive_by_structure(model.dynamics.chain)
    return PropertyResult(pid, holds, holds is True, detail)


def skew_symmetric(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """Mdot - 2C is skew-symmetric (Tayebi P2)."""
    N = inertia_derivative(model.M, model.q, model.qd) - 2 * model.C
    return _identity(
        "skew_symmetric",
        N + N.T,
        _labels("N+N^T", model.n, model.n),
        model,
        sampler,
        "N = Mdot - 2C skew-symmetric (N + N^T = 0)",
    )


def christoffel_consistent(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """C equals the Christoffel matrix of M, as C qdot and as a matrix."""
    Ccr = christoffel_matrix(model.M, model.q, model.qd)
    qd = sp.Matrix(model.qd)
    vector = _identity(
        "christoffel_consistent",
        (model.C - Ccr) * qd,
        _labels("(C-Ccr)qd", model.n),
        model,
        sampler,
        "C qdot = Christoffel C qdot",
    )
    matrix = _identity(
        "christoffel_consistent",
        model.C - Ccr,
        _labels("C-Ccr", model.n, model.n),
        model,
        sampler,
        "C = Christoffel C",
    )
    holds = vector.holds and matrix.holds
    residual = {**vector.residual, **matrix.residual}
    worst = max(
        (r for r in (vector, matrix) if r.max_residual is not None),
        key=lambda r: r.max_residual,
        default=None,
    )
    return PropertyResult(
        "christoffel_consistent",
        holds,
        vector.exact and matrix.exact,
        f"{vector.detail}. {matrix.detail}",
        residual=residual,
        max_residual=worst.max_residual if worst else None,
        witness=worst.witness if worst else None,
        data={"c_qdot_matches": vector.holds, "matrix_matches": matrix.holds},
        largest=tuple(sorted((*vector.largest, *matrix.largest), key=lambda e: -e.magnitude)),
    )


def gravity_is_gradient(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """dG/dq is symmetric, so G is the gradient of a potential energy."""
    J = model.G.jacobian(list(model.q))
    return _identity(
        "gravity_is_gradient",
        J - J.T,
        _labels("dG/dq-(dG/dq)^T", model.n, model.n),
        model,
        sampler,
        "dG_i/dq_j = dG_j/dq_i",
    )


def coriolis_symmetric(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """C(q, x) y = C(q, y) x for all x, y (Sadegh's W(v1,v2,v3,v4) = W(v1,v3,v2,v4))."""
    ys = [sp.Symbol(f"y{i + 1}", real=True) for i in range(model.n)]
    y = sp.Matrix(ys)
    swap = dict(zip(model.qd, ys, strict=True)) | dict(zip(ys, model.qd, strict=True))
    cy = model.C * y
    residual = cy - cy.xreplace(swap)
    return _identity(
        "coriolis_symmetric",
        residual,
        _labels("C(q,qd)y-C(q,y)qd", model.n),
        model,
        sampler,
        "C(q, x) y = C(q, y) x",
        extra=ys,
    )


@dataclass(frozen=True)
class Regressor:
    """A linear parametrization Y(q, qdot, v, a) theta = M a + C v + G.

    Attributes
    ----------
    Y : sympy.ImmutableMatrix
        n x p regressor in q, qd, v, a (no parameters).
    theta : tuple of sympy.Expr
        The p parameter combinations (products of the model's parameters).
    v, a : tuple of sympy.Symbol
        The symbols standing for the velocity and acceleration arguments.
    """

    Y: sp.ImmutableMatrix
    theta: tuple[sp.Expr, ...]
    v: tuple[sp.Symbol, ...]
    a: tuple[sp.Symbol, ...]


_REGRESSORS: weakref.WeakKeyDictionary[RobotModel, Regressor | None] = weakref.WeakKeyDictionary()


def regressor(model: RobotModel) -> Regressor | None:
    """Linear parametrization of the model in products of its parameters.

    Every entry of M a + C v + G is expanded as a polynomial in the parameter
    symbols; each monomial is a component of theta and its coefficient a
    column of Y.  Columns that are constant multiples of one another are
    merged, so theta has no redundant components of that kind.  A model
    without parameters has the one column M a + C v + G and theta = (1,).
    Returns None when the dynamics are not polynomial in the parameters.

    A model whose dynamics are a computation graph (a URDF) has no
    closed-form M, C and G to expand: it is refused (InputError naming the
    model file), so that a law that needs Y (Sadegh et al.'s DCAL) is refused
    with one line rather than failing inside sympy.

    Found once per model object (a model is immutable): the check, the region
    maps, the advice, the simulation of DCAL and the property checks of one
    report each ask for it, and sympy takes seconds to find it.  Between
    processes it is kept in the user's cache (:func:`stored_regressor`).
    """
    if model.M is None:
        raise InputError(
            str(model.path or model.name),
            "model",
            "its dynamics are a URDF's computation graph, with no closed-form M, C and G to "
            "expand into a regressor Y(q, qdot, v, a) theta (DCAL's law (4.1)-(4.2) needs one): "
            "give the model as a TOML file with closed-form dynamics",
        )
    if model not in _REGRESSORS:
        _REGRESSORS[model] = stored_regressor(model)
    return _REGRESSORS[model]


REGRESSOR_FOLDER = "regressors"
"""Subfolder of the user's cache (:func:`verify.cache.cache_dir`) keeping found regressors."""


@functools.cache
def fingerprint() -> str:
    """What the checks here depend on besides the model file: this module's code, the model
    readers' and the versions of sympy, numpy and Python
    (:func:`verify.model.stored.code_fingerprint`)."""
    return code_fingerprint(Path(__file__))


def stored_regressor(model: RobotModel) -> Regressor | None:
    """:func:`regressor` of a model file, kept in the user's cache between processes.

    The start of every command on a case with a Sadegh theorem needs the
    number of regressor columns, and sympy's simplifications take over a
    second to find them.  An entry is named by the SHA-256 of the model's
    name, its file's bytes and :func:`fingerprint`, and kept as every stored
    derivation is (:func:`verify.model.stored.stored_expressions`): its
    digest compared before it is read, the text of every entry of Y and
    theta read back by the whitelisting parser (over the model's symbols and
    those of v and a) and used only when every parsed expression is the very
    tree that was found, so what follows computes the same as with a
    regressor found in this process.  A missing, tampered or mismatching
    entry is found again and rewritten.  A model built in code or from a
    URDF graph, or with the cache off (``--no-cache``, ``VERIFY_NO_CACHE=1``),
    is not stored.
    """
    if model.path is None or model.dynamics is not None or not cache.enabled():
        return _regressor(model)
    parts = {"model": model.name, "file": file_sha256(Path(model.path)), "code": fingerprint()}
    v, a = _regressor_symbols(model)

    def derive() -> dict[str, tuple[sp.Expr, ...]] | None:
        reg = _regressor(model)
        return None if reg is None else {"Y": tuple(reg.Y), "theta": reg.theta}

    def valid(groups: dict[str, tuple[sp.Expr, ...]]) -> bool:
        if set(groups) != {"Y", "theta"}:
            return False
        return len(groups["Y"]) == model.n * len(groups["theta"])

    symbols = (*model.q, *model.qd, *v, *a, *model.parameter_symbols)
    groups = stored_expressions(REGRESSOR_FOLDER, parts, symbols, derive, valid=valid)
    if groups is None:
        return None
    theta = groups["theta"]
    return Regressor(sp.ImmutableMatrix(model.n, len(theta), groups["Y"]), theta, v, a)


def _regressor_symbols(model: RobotModel) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    v = tuple(sp.Symbol(f"v{i + 1}", real=True) for i in range(model.n))
    a = tuple(sp.Symbol(f"a{i + 1}", real=True) for i in range(model.n))
    return v, a


def _regressor(model: RobotModel) -> Regressor | None:
    params = model.parameter_symbols
    v, a = _regressor_symbols(model)
    tau = model.M * sp.Matrix(a) + model.C * sp.Matrix(v) + model.G
    if not params:  # nothing unknown: tau itself is the one column, theta = (1,)
        return Regressor(sp.ImmutableMatrix(tau), (sp.Integer(1),), v, a)
    columns: dict[sp.Expr, list[sp.Expr]] = {}
    for i, entry in enumerate(tau):
        try:
            poly = sp.Poly(sp.expand(entry), *params)
        except sp.PolynomialError:
            return None
        for monom, coeff in poly.terms():
            key = sp.Mul(*(p**k for p, k in zip(params, monom, strict=True)))
            columns.setdefault(key, [sp.Integer(0)] * model.n)[i] = coeff
    merged: list[tuple[sp.Expr, list[sp.Expr]]] = []
    angles = _angles(model)
    for key, col in columns.items():
        for index, (other_key, other) in enumerate(merged):
            ratio = _constant_ratio(col, other, angles)
            if ratio is not None:
                merged[index] = (other_key + ratio * key, other)
                break
        else:
            merged.append((key, col))
    Y = sp.ImmutableMatrix([[col[i] for _, col in merged] for i in range(model.n)])
    return Regressor(Y, tuple(k for k, _ in merged), v, a)


def _constant_ratio(col: Sequence[sp.Expr], other: Sequence[sp.Expr], angles) -> sp.Expr | None:
    """r with col = r * other identically, r a number, or None."""
    pivot = next((k for k, e in enumerate(other) if e != 0), None)
    if pivot is None:
        return None
    ratio = sp.simplify(col[pivot] / other[pivot])
    if not ratio.is_number:
        return None
    if all(is_zero(c - ratio * o, angles).zero for c, o in zip(col, other, strict=True)):
        return ratio
    return None


def linear_parametrization(model: RobotModel, sampler: _Sampler) -> PropertyResult:
    """Y(q, qdot, v, a) theta = M a + C v + G with Y free of parameters."""
    pid = "linear_parametrization"
    if not model.parameters:
        return PropertyResult(
            pid,
            None,
            True,
            "not applicable: the model declares no parameters (its numbers are fixed)",
        )
    reg = regressor(model)
    if reg is None:
        return PropertyResult(
            pid,
            False,
            True,
            "the dynamics are not polynomial in the parameters, so no "
            "regressor linear in parameter products exists by this construction",
        )
    tau = model.M * sp.Matrix(reg.a) + model.C * sp.Matrix(reg.v) + model.G
    check = _identity(
        pid,
        reg.Y * sp.Matrix(reg.theta) - tau,
        _labels("Y theta - tau", model.n),
        model,
        sampler,
        "Y theta = M a + C v + G",
        extra=[*reg.v, *reg.a],
    )
    theta = [str(t) for t in reg.theta]
    return PropertyResult(
        pid,
        check.holds,
        check.exact,
        f"{check.detail}; regressor {model.n}x{len(theta)}, theta = [{', '.join(theta)}]",
        residual=check.residual,
        max_residual=check.max_residual,
        witness=check.witness,
        data={"theta": theta, "columns": len(theta)},
        largest=check.largest,
    )


_CHECKS = {
    "inertia_symmetric": inertia_symmetric,
    "inertia_positive_definite_sampled": inertia_positive_definite_sampled,
    "inertia_positive_by_structure": inertia_positive_by_structure,
    "skew_symmetric": skew_symmetric,
    "christoffel_consistent": christoffel_consistent,
    "gravity_is_gradient": gravity_is_gradient,
    "coriolis_symmetric": coriolis_symmetric,
    "linear_parametrization": linear_parametrization,
}

PROPERTY_IDS = tuple(_CHECKS)
"""The ids of the property checks, in the order they run."""


def check_properties(
    model: RobotModel,
    only: Sequence[str] | None = None,
    *,
    samples: int = 2000,
    seed: int = 0,
) -> PropertyReport:
    """Run the structural property checks on a model.

    Parameters
    ----------
    model : RobotModel
    only : sequence of str, optional
        Property ids to run (default: all of :data:`PROPERTY_IDS`).
    samples : int
        Number of seeded random states for sampled quantities.
    seed : int
        Seed of the random states.

    Returns
    -------
    PropertyReport
    """
    ids = list(only) if only else list(PROPERTY_IDS)
    unknown = [i for i in ids if i not in _CHECKS]
    if unknown:
        raise KeyError(f"unknown property id {unknown[0]!r}")
    sampler = _Sampler(model, samples, seed)
    if model.dynamics is not None:
        # A CasADi-graph model has no closed forms to decide identities on: what holds by
        # the construction of the graph is reported as such (verify.model.chain).
        reasons = by_construction(model.dynamics.chain)
        results = {
            pid: _CHECKS[pid](model, sampler)
            if pid not in reasons
            else PropertyResult(pid, True, True, f"holds by construction: {reasons[pid]}")
            for pid in ids
        }
        return PropertyReport(model.name, results, samples, seed)
    return PropertyReport(
        model.name, {pid: _CHECKS[pid](model, sampler) for pid in ids}, samples, seed
    )


def regressor_span(
    model: RobotModel, psi: sp.Matrix, qdot_d: Sequence[sp.Symbol] | None = None
) -> PropertyResult:
    """Tayebi's P3: G(q) + C(q, qdot) qdot_d = Psi(q, qdot) zeta for some zeta(t).

    zeta may depend on time (through qdot_d) and on the parameters but not on
    the state (q, qdot).  Both sides are brought to their canonical
    trigonometric-polynomial form and their coefficients in the state are
    matched, which turns P3 into a linear system for zeta: P3 holds exactly
    when that system is solvable.

    Parameters
    ----------
    model : RobotModel
    psi : sympy.Matrix
        n x p matrix in the model's q and qd symbols.
    qdot_d : sequence of sympy.Symbol, optional
        Symbols standing for the desired velocity (default ``qdot_d1`` ...).

    Returns
    -------
    PropertyResult
        With ``data["zeta"]`` the solution (as strings) when it holds.
    """
    pid = "regressor_span"
    n, p = psi.shape
    if n != model.n:
        raise ArgumentError("psi", f"Psi has {n} rows, the model has {model.n} joints")
    vd = list(qdot_d) if qdot_d else [sp.Symbol(f"qdot_d{i + 1}", real=True) for i in range(n)]
    zeta = [sp.Symbol(f"zeta{j + 1}") for j in range(p)]
    target = model.G + model.C * sp.Matrix(vd)
    residual = target - psi * sp.Matrix(zeta)
    angles = _angles(model)
    state = [q for q in model.q if q not in angles] + list(model.qd)
    equations = []
    for i, entry in enumerate(residual):
        coeffs = trig_coefficients(entry, angles, state)
        if coeffs is None:
            return PropertyResult(
                pid,
                None,
                False,
                f"row {i + 1} of G + C qdot_d - Psi zeta is not a trigonometric polynomial in "
                "the state; the span was not decided",
            )
        equations.extend(coeffs.values())
    solutions = sp.linsolve(equations, zeta)
    if solutions == sp.EmptySet:
        return PropertyResult(
            pid,
            False,
            True,
            f"G + C qdot_d is not in the column span of the given {n}x{p} Psi with a "
            "state-independent zeta (the coefficient-matching system has no solution)",
        )
    solution = next(iter(solutions))
    free = sorted({s.name for e in solution for s in e.free_symbols if s in zeta})
    text = [str(sp.factor(e)) for e in solution]
    note = f"; zeta is not unique (free: {', '.join(free)})" if free else ""
    return PropertyResult(
        pid,
        True,
        True,
        f"G + C qdot_d = Psi zeta identically with zeta = [{', '.join(text)}]{note}",
        data={"zeta": text},
    )
