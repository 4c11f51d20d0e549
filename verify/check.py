"""Stage 5: check a case against the theorem catalogue, with three-valued verdicts.

For each theorem the case lists, :func:`check_case`

1. validates the form of the gains the law takes (present, of the right size:
   violations are input errors, exit code 2) and reads them as the exact
   rationals the file writes;
2. turns the case's envelope into boxes (refusing a case whose desired
   trajectory or initial state leaves them) and computes every constant the
   conditions need as a certified interval (:mod:`verify.bounds`), plus the
   trajectory bounds sup |qdot_d|, sup |qddot_d| and the disturbance bound;
3. evaluates the theorem's quantities and conditions (the gains'
   requirements first) on those values through a
   :class:`verify.theorems.TheoremInstance`, exactly where every input is
   exact, and decides each assumption; what each condition depends on is
   derived from its expressions (:meth:`verify.theorems.Theorem.needs`);
4. audits the constants the paper reports, if the case lists them.

A condition holds when it holds at the unfavourable end of the intervals,
fails when it fails even at the favourable end, and is undecided in
between, in which case the report names the constant whose refinement
would narrow the margin most.  A theorem holds when all its assumptions and
conditions hold, fails when any fails, and is undecided otherwise.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from verify import bounds as bnd
from verify.bounds import cached
from verify.bounds import trajectory as trj
from verify.bounds.constants import model_parts
from verify.bounds.registry import case_constant_names, kind_of
from verify.case import Case
from verify.errors import ArgumentError, InputError
from verify.theorems import Outcome, Theorem, TheoremInstance, Value, get_theorem
from verify.theorems.core import Quantities
from verify.theorems.evidence import Evidence

__all__ = [
    "CASE_CONSTANTS",
    "AuditResult",
    "CheckReport",
    "ConditionResult",
    "TheoremResult",
    "base_values",
    "case_constants",
    "check_case",
    "envelope_of",
    "evaluate_case",
    "number_text",
    "validate_case",
]


@dataclass(frozen=True)
class ConditionResult(Outcome):
    """One evaluated condition: the instance's :class:`verify.theorems.Outcome` with the
    statement, the numbers line, the dependencies and a note."""

    latex: str
    numbers: str
    source: str
    note: str
    needs: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """JSON form; ``lhs``/``rhs``/``margin`` at the unfavourable end, intervals beside."""
        return {
            "id": self.id,
            "latex": self.latex,
            "numbers": self.numbers,
            "source": self.source,
            "lhs": self.lhs.lo,
            "rhs": self.rhs.hi,
            "margin": self.margin.lo,
            "relative_margin": _relative(self.margin.lo, self.lhs, self.rhs),
            "relation": self.relation,
            "verdict": self.verdict,
            "tight": self.tight,
            "note": self.note,
            "needs": list(self.needs),
            "intervals": {
                "lhs": self.lhs.to_json(),
                "rhs": self.rhs.to_json(),
                "margin": self.margin.to_json(),
            },
        }


def _relative(margin: float, lhs: Value, rhs: Value) -> float:
    scale = max(abs(lhs.est), abs(rhs.est), 1e-300)
    return margin / scale


@dataclass(frozen=True)
class AssumptionResult:
    """One decided assumption."""

    id: str
    latex: str
    source: str
    verdict: str
    detail: str

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "id": self.id,
            "latex": self.latex,
            "source": self.source,
            "verdict": self.verdict,
            "detail": self.detail,
        }


@dataclass(frozen=True)
class TheoremResult:
    """Verdict of one theorem on a case."""

    theorem: Theorem
    verdict: str
    assumptions: tuple[AssumptionResult, ...]
    conditions: tuple[ConditionResult, ...]
    quantities: dict[str, Value]

    @property
    def id(self) -> str:
        """The theorem id."""
        return self.theorem.id

    @property
    def verdicts(self) -> dict[str, str]:
        """Verdict of each assumption and condition by id."""
        return {r.id: r.verdict for r in (*self.assumptions, *self.conditions)}

    @property
    def tightest(self) -> ConditionResult | None:
        """The condition with the smallest relative margin."""
        if not self.conditions:
            return None
        return min(self.conditions, key=lambda c: _relative(c.margin.lo, c.lhs, c.rhs))

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        t = self.theorem
        return {
            "id": t.id,
            "title": t.title,
            "paper": t.paper,
            "source": t.source,
            "law": t.law,
            "verdict": self.verdict,
            "conclusion": t.conclusion,
            "reading": list(t.reading),
            "assumptions": [a.to_json() for a in self.assumptions],
            "conditions": [c.to_json() for c in self.conditions],
            "quantities": {k: v.to_json() for k, v in self.quantities.items()},
        }


@dataclass(frozen=True)
class AuditResult:
    """Whether a constant reported by a paper is a valid bound of the right kind."""

    name: str
    reported: float
    kind: str
    verdict: str
    detail: str

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "reported": self.reported,
            "kind": self.kind,
            "verdict": self.verdict,
            "detail": self.detail,
        }


@dataclass(frozen=True)
class CheckReport:
    """Everything :func:`check_case` established about a case."""

    case: Case
    theorems: tuple[TheoremResult, ...]
    constants: dict[str, bnd.Bound]
    audit: tuple[AuditResult, ...]
    assumptions_made: tuple[str, ...]
    seconds: float
    tol: float
    envelope: Any = field(repr=False, default=None)
    budget: int = bnd.DEFAULT_BUDGET

    @property
    def holds(self) -> bool:
        """True when every theorem holds."""
        return all(t.verdict == "holds" for t in self.theorems)

    def to_json(self, timings: bool = True) -> dict[str, Any]:
        """``{"case", "model", "theorems": [...], "constants": {...}, ...}``.

        Without ``timings`` the seconds are left out, so that the dict depends
        only on the inputs and the budget (byte-identical under any load).
        """
        data = {
            "case": self.case.name,
            "model": self.case.model.name,
            "theorems": [t.to_json() for t in self.theorems],
            "constants": {k: v.to_json(timings) for k, v in self.constants.items()},
            "audit": {a.name: a.to_json() for a in self.audit},
            "assumptions_made": list(self.assumptions_made),
            "tol": self.tol,
            "budget": self.budget,
        }
        if timings:
            data["seconds"] = self.seconds
        return data

    def _repr_html_(self) -> str:
        """Each theorem's verdict and conditions, then the constants, as tables (notebooks).

        A condition's row shows the ends its margin is computed from, as the
        command line's table does: ``lhs.lo - rhs.hi``, rounded down.
        """
        from verify.tables import CONSTANTS_HEADER, constants_rows, html_table, number

        parts = [f"<p><b>{self.case.name}</b>: {'holds' if self.holds else 'does not hold'}</p>"]
        header = ("condition", "lhs (low end)", "rel", "rhs (high end)", "margin", "verdict")
        for t in self.theorems:
            rows = [
                (
                    c.id,
                    number(c.lhs.lo),
                    "=" if c.tight else c.relation,
                    number(c.rhs.hi),
                    "0 (exact)" if c.tight else number(c.margin.lo),
                    c.verdict,
                )
                for c in t.conditions
            ]
            rows += [(a.id, "", "", "", "", a.verdict) for a in t.assumptions]
            caption = f"{t.id}: {t.theorem.title}: {t.verdict}"
            parts.append(html_table(header, rows, caption=caption))
        parts.append(
            html_table(CONSTANTS_HEADER, constants_rows(self.constants), caption="constants")
        )
        return "".join(parts)


# -- envelope and constants -----------------------------------------------------


def case_fingerprint(case: Case) -> str | None:
    """SHA-256 of the case file's bytes and of the case inputs the constants use.

    The inputs are hashed besides the file so that a case changed in memory
    (other gains, another disturbance) never meets the entry of its file.
    None for a case not read from a file or whose model cannot be keyed.
    """
    model = cached.model_fingerprint(case.model)
    if not case.sha256 or model is None:
        return None
    traj = case.trajectory
    digest = hashlib.sha256()
    for part in (
        case.sha256,
        model,
        float(traj.T).hex(),
        repr(traj.exact_T),
        *(sp.srepr(m) for m in (traj.q, traj.qd, traj.qdd, traj.qddd)),
        repr(case.envelope),
        repr(case.disturbance),
        json.dumps({k: np.asarray(v, dtype=float).tolist() for k, v in sorted(case.gains.items())}),
        repr(sorted(case.exact_gains.items())),
        case.law_parameters,
    ):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()


def _case_step(case: Case, step: str, parts: dict[str, object] | None) -> dict[str, object] | None:
    fingerprint = case_fingerprint(case)
    if parts is None or fingerprint is None:
        return None
    return {**parts, "case": fingerprint, "step": step}


def _velocity_range(case: Case, index: int, tol: float, budget: int) -> tuple[float, float]:
    """The certified range of one desired-velocity component over [0, T] (kept in the cache)."""
    fingerprint = case_fingerprint(case)
    step = None
    if fingerprint is not None:
        step = {"case": fingerprint, "tol": float(tol).hex(), "budget": budget}
        step["step"] = f"velocity range {index}"

    def compute() -> cached.Payload:
        expr = case.trajectory.qd[index]
        lo, hi = trj.component_range(expr, _time_box(case), tol, budget)
        found = bnd.Bound("range", Value(lo, hi, math.nan), method="range of a desired velocity")
        return {"range": found}, []

    found = cached.cached_steps(step, compute)[0]["range"]
    return found.lower, found.upper


def _time_box(case: Case) -> dict:
    return {case.trajectory.t: (0.0, float(case.trajectory.T))}


def base_values(constants: dict[str, bnd.Bound], case: Case) -> dict[str, Value]:
    """The values the theorems are evaluated on: every constant's own ``bound.value``
    (the interval type the conditions compute with, handed on as it is), the
    horizon ``T`` and, when the repetitive signal is bounded,
    ``w_r_width = max_i (sup w_r,i - inf w_r,i)``.
    """
    values = {k: b.value for k, b in constants.items()}
    values["T"] = Value.of_exact(case.trajectory.T_exact)
    widths = [
        values[f"w_r_max_{i}"] - values[f"w_r_min_{i}"]
        for i in range(1, case.model.n + 1)
        if f"w_r_max_{i}" in values
    ]
    if widths:
        width = widths[0]
        for w in widths[1:]:
            width = width.maximum(w)
        values["w_r_width"] = width
    return values


def envelope_of(
    case: Case, tol: float = 1e-3, budget: int | None = None
) -> tuple[bnd.Envelope, list[str]]:
    """The bounds envelope of a case, with the assumptions it states.

    ``budget`` (boxes, default :data:`verify.bounds.DEFAULT_BUDGET`) bounds the
    work of the desired velocity's range when the envelope is "desired plus a
    margin".

    Returns
    -------
    envelope : verify.bounds.Envelope
    stated : list of str
        Plain-language statements of what the envelope assumes.
    """
    model = case.model
    spec = case.envelope
    stated = []
    joints = None
    if spec.joints is not None:
        joints = {j.name: box for j, box in zip(model.joints, spec.joints, strict=True)}
        stated.append("joint positions stay in the case's envelope.joints box")
    else:
        stated.append("joint positions range over the model's joint ranges")
    velocity = None
    if spec.velocity is not None:
        velocity = {j.velocity: box for j, box in zip(model.joints, spec.velocity, strict=True)}
        stated.append("joint velocities stay in the case's envelope.velocity box on every trial")
    elif spec.velocity_margin is not None:
        velocity = {}
        for i, j in enumerate(model.joints):
            lo, hi = _velocity_range(case, i, tol, bnd.DEFAULT_BUDGET if budget is None else budget)
            velocity[j.velocity] = (lo - spec.velocity_margin, hi + spec.velocity_margin)
        stated.append(
            f"joint velocities stay within {spec.velocity_margin:g} of the desired velocity's "
            "range, per joint, on every trial"
        )
    parameters = None
    if spec.parameters == "nominal":
        parameters = {p.name: (p.nominal, p.nominal) for p in model.parameters}
        stated.append("parameters at their nominal values")
    elif any(not p.is_exact for p in model.parameters):
        stated.append("parameters range over the model's intervals")
    envelope = bnd.Envelope.from_model(
        model, velocity=velocity, joints=joints, parameters=parameters, source=str(case.path)
    )
    _require_inside(case, envelope)
    return envelope, stated


def _full_turn_joints(model, envelope: bnd.Envelope) -> set[str]:
    """Revolute joints whose box is a full turn and on which the dynamics depend 2 pi-periodically.

    For those every angle is equivalent to one in the box (the constants over
    the box are their suprema over all angles), so a trajectory may wind.  The
    dependence is periodic when the joint's symbol occurs only in arguments of
    sin and cos that are linear in it with an integer coefficient; in a
    chain's graph (URDF models) a revolute joint enters only through the
    rotation by its angle, so it always is.
    """
    if model.M is None:
        return {
            j.name
            for j in model.joints
            if j.kind == "revolute"
            and envelope.joints[j.name][1] - envelope.joints[j.name][0] >= 2 * math.pi
        }
    entries = [*model.M, *model.C, *model.G]
    trig = set().union(*(e.atoms(sp.sin, sp.cos) for e in entries))
    found = set()
    for joint, q in zip(model.joints, model.q, strict=True):
        lo, hi = envelope.joints[joint.name]
        if joint.kind != "revolute" or hi - lo < 2 * math.pi:
            continue
        args = [f.args[0] for f in trig if f.args[0].has(q)]
        linear = all(sp.diff(a, q, 2) == 0 and sp.diff(a, q).is_integer for a in args if a.has(q))
        hidden = {f: sp.Dummy() for f in trig}
        outside = any(e.xreplace(hidden).has(q) for e in entries)
        if linear and not outside:
            found.add(joint.name)
    return found


# The containment of q_d in the envelope is a one-dimensional supremum: cheap to certify tightly.
_CONTAINMENT_TOL = 1e-12


def _require_inside(case: Case, envelope: bnd.Envelope) -> None:
    """Refuse a case whose desired trajectory or initial state leaves the envelope.

    The constants are suprema over the envelope; a trajectory outside it would
    be checked against constants of the wrong box.  Each joint's q_d (and
    qdot_d where the case gives a velocity box) is bounded over [0, T] with
    certified bounds; a time where it is outside is named, and so is a bound
    that cannot be certified inside.

    Raises
    ------
    InputError
    """
    file, traj = str(case.path), case.trajectory
    spec = case.envelope
    turning = _full_turn_joints(case.model, envelope)
    checks = [("envelope.joints", "q_d", traj.q, envelope.joints, case.initial_q, "initial.q")]
    if spec.velocity is not None:
        checks.append(
            (
                "envelope.velocity",
                "qdot_d",
                traj.qd,
                envelope.velocity,
                case.initial_qd,
                "initial.qd",
            )
        )
    for field_name, label, desired, boxes, initial, initial_field in checks:
        for i, (joint, expr) in enumerate(zip(case.model.joints, desired, strict=True)):
            if label == "q_d" and joint.name in turning:
                continue
            key = joint.name if label == "q_d" else joint.velocity
            lo, hi = boxes[key]
            where = f"{label}[{i + 1}]"
            for sign, edge in ((1, hi), (-1, lo)):
                if not expr.free_symbols:
                    value = float(expr)
                    if sign * value > sign * edge:
                        raise InputError(
                            file, field_name, f"{where} = {value:.6g} is outside [{lo:g}, {hi:g}]"
                        )
                    continue
                top = bnd.maximize_expression(sign * expr, _time_box(case), tol=_CONTAINMENT_TOL)
                if top.upper <= sign * edge:
                    continue
                if top.estimate > sign * edge:
                    t = top.witness.get(str(traj.t), math.nan)
                    raise InputError(
                        file,
                        field_name,
                        f"{where}(t = {t:.6g}) = {sign * top.estimate:.6g} is outside the "
                        f"envelope [{lo:g}, {hi:g}] of joint {joint.name}",
                    )
                raise InputError(
                    file,
                    field_name,
                    f"{where} cannot be certified to stay within [{lo:g}, {hi:g}] "
                    f"(certified bound {sign * top.upper:.6g}); widen the envelope",
                )
            if initial is not None and not lo <= initial[i] <= hi:
                raise InputError(
                    file,
                    initial_field,
                    f"{initial_field}[{i + 1}] = {initial[i]:g} is outside [{lo:g}, {hi:g}]",
                )


def _disturbance_bound(case: Case, envelope: bnd.Envelope) -> tuple[bnd.Bound, list[str]]:
    """Certified sup |d| of the case's disturbance, with its stated assumptions."""
    return case.disturbance.bound(
        n=case.model.n,
        T=case.trajectory.T,
        velocity=[envelope.velocity[j.velocity] for j in case.model.joints],
        source=str(case.path),
    )


def _audit(case: Case, constants: dict[str, bnd.Bound]) -> tuple[AuditResult, ...]:
    results = []
    for name, reported in case.reported.items():
        if name not in constants:
            results.append(
                AuditResult(
                    name,
                    reported,
                    "unknown",
                    "undecided",
                    f"{name} is not a constant the toolkit computes",
                )
            )
            continue
        b = constants[name]
        if kind_of(name) == "lower":
            kind = "lower"
            if reported <= b.lower:
                verdict, why = "valid", f"{reported:g} <= certified lower end {b.lower:.6g}"
            elif reported > b.upper:
                verdict, why = (
                    "invalid",
                    f"{reported:g} > certified upper end {b.upper:.6g}: "
                    f"not a lower bound (the true value is below it)",
                )
            else:
                verdict, why = "undecided", f"{reported:g} lies in [{b.lower:.6g}, {b.upper:.6g}]"
        else:
            kind = "upper"
            if reported >= b.upper:
                verdict, why = "valid", f"{reported:g} >= certified upper end {b.upper:.6g}"
            elif reported < b.lower:
                verdict, why = (
                    "invalid",
                    f"{reported:g} < certified lower end {b.lower:.6g}: "
                    f"not an upper bound (the true value exceeds it)",
                )
            else:
                verdict, why = "undecided", f"{reported:g} lies in [{b.lower:.6g}, {b.upper:.6g}]"
        if name == "g_m" and "g_m_paper" in constants:
            paper = constants["g_m_paper"]
            why += (
                f"; the paper's formula n sup|dG_i/dq_j| gives [{paper.lower:.6g}, "
                f"{paper.upper:.6g}]"
            )
        results.append(AuditResult(name, reported, kind, verdict, why))
    return tuple(results)


# -- evaluation -----------------------------------------------------------------


def number_text(x: float) -> str:
    """A number as printed beside the verdicts: six significant digits, never "-0"."""
    return f"{x + 0.0:.6g}"


def _most_sensitive(
    instance: TheoremInstance, condition: str, env: Quantities, names: Sequence[str]
) -> str | None:
    """The constant whose collapse to its estimate narrows the margin most."""
    best, best_width = None, math.inf
    for name in names:
        if name not in env or env[name].is_exact:
            continue
        trial = instance.evaluate(
            conditions=(condition,), base=env, read=(), values={name: Value.exact(env[name].est)}
        )
        width = trial[condition].margin.width
        if width < best_width:
            best, best_width = name, width
    return best


def _evaluate(instance: TheoremInstance, evidence: Evidence) -> TheoremResult:
    theorem = instance.theorem
    env = instance.environment()
    symbols = theorem.latex_symbols
    derived = {q.id for q in theorem.quantities}
    conditions = []
    for c in theorem.all_conditions:
        o = instance.evaluate(conditions=(c.id,), env=env)[c.id]
        needs = theorem.needs(c.id)
        note = "met with equality (exact)" if o.tight else ""
        if o.verdict == "undecided":
            constants = [n for n in needs if n in instance.values]
            refine = _most_sensitive(instance, c.id, env, constants)
            # a bound stopped by its budget narrows with --budget, one stopped at --tol with --tol
            note = (
                f"undecided: refine {refine} (smaller --tol, or larger --budget if its bound "
                "stopped by budget)"
                if refine
                else "undecided"
            )
        conditions.append(
            ConditionResult(
                **vars(o),
                latex=c.latex,
                numbers=c.numbers(env, symbols, derived),
                source=c.source,
                note=note,
                needs=needs,
            )
        )
    assumptions = []
    for a in theorem.assumptions:
        outcome = a.evaluate(evidence)
        assumptions.append(
            AssumptionResult(a.id, a.latex, a.source, outcome.verdict, outcome.detail)
        )
    verdicts = [r.verdict for r in (*assumptions, *conditions)]
    if all(v == "holds" for v in verdicts):
        overall = "holds"
    elif "fails" in verdicts:
        overall = "fails"
    else:
        overall = "undecided"
    derived = {q.id: env[q.id] for q in theorem.quantities}
    return TheoremResult(theorem, overall, tuple(assumptions), tuple(conditions), derived)


CASE_CONSTANTS = case_constant_names()
"""Constants of a case beyond the model's: trajectory, disturbance and Sadegh et al.'s."""


def case_constants(
    case: Case,
    names: Sequence[str] | set[str] | None = None,
    *,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    executor: bnd.Executor | None = None,
) -> tuple[dict[str, bnd.Bound], bnd.Envelope, list[str]]:
    """Certified constants of a case over its envelope.

    Parameters
    ----------
    case : verify.case.Case
    names : collection of str, optional
        Model constants (:data:`verify.bounds.CONSTANT_NAMES`) and case constants
        (:data:`CASE_CONSTANTS`; ``w_r`` gives the componentwise bounds of the
        repetitive signal, ``dw_d`` needs the gain ``dt``).  Default: all that apply.
        ``sup_qd`` and ``sup_qdd`` are always computed.
    tol, budget, progress, executor
        As for :func:`verify.bounds.compute_constants`.

    Returns
    -------
    constants : dict of str to Bound
    envelope : verify.bounds.Envelope
    stated : list of str
        What the envelope and the disturbance bound assume about the trials.
    """
    if names is None:
        names = set(bnd.CONSTANT_NAMES) | {"l_d", "l_c", "w_r"}
        if "dt" in case.gains:
            names.add("dw_d")
    names = set(names)
    budget = bnd.default_budget(case.model) if budget is None else budget
    envelope, stated = envelope_of(case, tol, budget)
    model_names = [n for n in bnd.CONSTANT_NAMES if n in names]
    constants = bnd.compute_constants(
        case.model,
        envelope,
        model_names,
        tol=tol,
        progress=progress,
        budget=budget,
        executor=executor,
    )
    traj = case.trajectory
    time_box = _time_box(case)
    parts = model_parts(case.model, envelope, tol, budget)

    def step(name: str, compute: Callable[[], cached.Payload]) -> None:
        found, notes = cached.cached_steps(_case_step(case, name, parts), compute)
        constants.update(found)
        stated.extend(notes)

    def sup(name: str, exprs: sp.MatrixBase, label: str) -> Callable[[], cached.Payload]:
        return lambda: ({name: trj.norm_sup(exprs, time_box, name, tol, label, budget)}, [])

    step("sup_qd", sup("sup_qd", traj.qd, "|qdot_d|^2"))
    step("sup_qdd", sup("sup_qdd", traj.qdd, "|qddot_d|^2"))
    if "l_d" in names:

        def disturbance() -> cached.Payload:
            found, more = _disturbance_bound(case, envelope)
            return {"l_d": found}, more

        step("l_d", disturbance)
    along = trj
    if case.model.dynamics is not None:
        from verify.bounds import graph_trajectory as along  # URDF: on the graph's tapes
    if "l_c" in names:
        step(
            "l_c",
            lambda: (
                {"l_c": along.coriolis_lipschitz(case.model, envelope, tol, budget=budget)},
                [],
            ),
        )
    if "w_r" in names:
        step(
            "w_r",
            lambda: (along.repetitive_signal_bounds(case.model, traj, envelope, tol, budget), []),
        )
    if "dw_d" in names:
        if "dt" not in case.gains:
            raise InputError(str(case.path), "gains.dt", "missing (the constant dw_d needs it)")
        dt = float(case.gains["dt"])
        step(
            "dw_d",
            lambda: (
                {
                    "dw_d": along.discretisation_error(
                        case.model, traj, envelope, dt, tol, budget=budget
                    )
                },
                [],
            ),
        )
    return constants, envelope, stated


def validate_case(case: Case, theorems: Sequence[str] | None = None) -> list[Theorem]:
    """Resolve the theorems of a case and validate their gains, before any bound is computed.

    Raises
    ------
    InputError
        For an unknown theorem id or gains the theorems cannot take.
    """
    ids = tuple(theorems) if theorems else case.theorems
    catalogue = [get_theorem(i, base_law=case.base_law, file=str(case.path)) for i in ids]
    for theorem in catalogue:
        TheoremInstance(theorem, case, {}).read_gains()
        # a learning update period (HRCL's dt) must fit in the period it samples
        if (
            "dt" in theorem.gain_names
            and case.scalar("dt", theorem=theorem.id) >= case.trajectory.T
        ):
            raise InputError(str(case.path), "gains.dt", "must be shorter than the period T")
    return catalogue


def evaluate_case(
    case: Case, constants: dict[str, bnd.Bound], catalogue: Sequence[Theorem]
) -> tuple[TheoremResult, ...]:
    """The theorems' verdicts on a case from constants already certified for it.

    Parameters
    ----------
    case : verify.case.Case
    constants : dict of str to Bound
        As :func:`case_constants` returns them (over the case's envelope).
    catalogue : sequence of Theorem
        As :func:`validate_case` returns them.
    """
    values = base_values(constants, case)
    evidence = Evidence(case, values)
    return tuple(_evaluate(TheoremInstance(t, case, values), evidence) for t in catalogue)


def check_case(
    case: Case,
    *,
    tol: float = 1e-3,
    budget: int | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    theorems: Sequence[str] | None = None,
) -> CheckReport:
    """Check every theorem a case lists (or those in ``theorems``).

    Parameters
    ----------
    case : verify.case.Case
    tol : float
        Relative gap to which the constants are bounded.
    budget : int, optional
        Boxes per constant for the branch and bound (default
        :func:`verify.bounds.default_budget` of the model); the verdicts depend on it and on
        nothing machine-dependent.
    progress : callable, optional
        ``progress(name, fraction, gap)`` while constants are computed.
    theorems : sequence of str, optional
        Theorem ids to check instead of the case's list.

    Returns
    -------
    CheckReport

    Raises
    ------
    InputError
        For gains the theorems cannot take, an unknown theorem id, or a bad envelope.
    """
    start = time.perf_counter()
    if not tol > 0 or not math.isfinite(tol):
        raise ArgumentError("tol", f"must be a positive number, got {tol}")
    catalogue = validate_case(case, theorems)

    needed = {c for t in catalogue for c in t.constants} | set(case.reported)
    if "g_m" in case.reported:
        needed.add("g_m_paper")  # the formula the paper quotes, shown beside the audit
    constants, envelope, stated = case_constants(
        case, needed, tol=tol, budget=budget, progress=progress
    )
    results = evaluate_case(case, constants, catalogue)
    return CheckReport(
        case=case,
        theorems=results,
        constants=constants,
        audit=_audit(case, constants),
        assumptions_made=tuple(stated) + case.notes,
        seconds=time.perf_counter() - start,
        tol=tol,
        envelope=envelope,
        budget=bnd.default_budget(case.model) if budget is None else budget,
    )
