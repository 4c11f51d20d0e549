"""The envelope a case's constants are certified over, and what keys them in the cache.

:func:`envelope_of` turns the case's ``[envelope]`` into the boxes of
:class:`verify.bounds.Envelope`: the joint box (the case's or the model's
ranges), the velocity box (the case's, or the desired velocity's certified
range per joint plus a margin, 1 rad/s by default, so that the box always
contains the desired velocities the theorems range over) and the parameter box (nominal or the
model's intervals), with a plain-language statement of each assumption.  The
constants are suprema over that envelope, so a case whose desired trajectory
or initial state leaves it is refused (:func:`_require_inside`) with the
time and joint where it does; a revolute joint whose box is a full turn and
on which the dynamics depend 2 pi-periodically may wind.

:func:`case_fingerprint` hashes the case file and every case input the
constants use, the part of a case step's cache key beyond the model's
(:mod:`verify.bounds.cached`).
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import sympy as sp

from verify import bounds as bnd
from verify.bounds import cached
from verify.bounds import trajectory as trj
from verify.case import Case
from verify.errors import InputError
from verify.theorems import Value

__all__ = ["case_fingerprint", "envelope_of", "time_box"]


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


def _velocity_range(case: Case, index: int, tol: float, budget: int) -> tuple[float, float]:
    """The certified range of one desired-velocity component over [0, T] (kept in the cache)."""
    fingerprint = case_fingerprint(case)
    step = None
    if fingerprint is not None:
        step = {"case": fingerprint, "tol": float(tol).hex(), "budget": budget}
        step["step"] = f"velocity range {index}"

    def compute() -> cached.Payload:
        expr = case.trajectory.qd[index]
        lo, hi = trj.component_range(expr, time_box(case), tol, budget)
        found = bnd.Bound("range", Value(lo, hi, math.nan), method="range of a desired velocity")
        return {"range": found}, []

    found = cached.cached_steps(step, compute)[0]["range"]
    return found.lower, found.upper


def time_box(case: Case) -> dict:
    return {case.trajectory.t: (0.0, float(case.trajectory.T))}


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
            + (
                " (a default: the case states neither envelope.velocity nor "
                "envelope.velocity_margin)"
                if spec.margin_default
                else ""
            )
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
                top = bnd.maximize_expression(sign * expr, time_box(case), tol=_CONTAINMENT_TOL)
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
