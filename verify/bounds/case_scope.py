"""The formulations of the case-scope constants, as the registry names them.

A constant of scope ``"case"`` (:mod:`verify.bounds.registry`) depends on
the case beyond its model: the desired trajectory, the disturbance, a gain.
Each declaration names one function here per engine (``l_c_tape``,
``l_c_graph``) or one for every model (``sup_qd``); every such function
takes the same :class:`CaseInputs` and returns the step's bounds by name and
the statements they make (a :data:`verify.bounds.cached.Payload`), which
:func:`verify.check.case_constants` keeps in the constants cache under the
constant's name.  The mathematics is in :mod:`verify.bounds.trajectory` and
in the case's disturbance model; these functions only hand the case's
parts to it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from verify.bounds import trajectory
from verify.bounds.cached import Payload
from verify.bounds.envelope import Envelope

__all__ = [
    "CaseInputs",
    "dw_d_graph",
    "dw_d_tape",
    "l_c_graph",
    "l_c_tape",
    "l_d",
    "sup_qd",
    "sup_qdd",
    "w_r_graph",
    "w_r_tape",
]


@dataclass(frozen=True)
class CaseInputs:
    """What a case constant's formulation receives.

    Attributes
    ----------
    case : verify.case.Case
        Read for its model, trajectory, disturbance, gains and path (the
        bounds stage precedes the case's, so it is not imported here).
    envelope : Envelope
        The case's envelope (:func:`verify.check.envelope_of`).
    tol : float
    budget : int
        Boxes of each branch and bound.
    """

    case: Any
    envelope: Envelope
    tol: float
    budget: int

    @property
    def time_box(self) -> dict:
        """The box of the trajectory's time, ``[0, T]``."""
        traj = self.case.trajectory
        return {traj.t: (0.0, float(traj.T))}


def sup_qd(inputs: CaseInputs) -> Payload:
    """``sup_t |qdot_d(t)|`` on the trajectory's expressions (every model)."""
    return _norm_sup(inputs, "sup_qd", inputs.case.trajectory.qd, "|qdot_d|^2")


def sup_qdd(inputs: CaseInputs) -> Payload:
    """``sup_t |qddot_d(t)|`` on the trajectory's expressions (every model)."""
    return _norm_sup(inputs, "sup_qdd", inputs.case.trajectory.qdd, "|qddot_d|^2")


def _norm_sup(inputs: CaseInputs, name: str, exprs: Any, what: str) -> Payload:
    found = trajectory.norm_sup(exprs, inputs.time_box, name, inputs.tol, what, inputs.budget)
    return {name: found}, []


def l_d(inputs: CaseInputs) -> Payload:
    """Certified sup |d| of the case's disturbance, with its stated assumptions."""
    case = inputs.case
    found, stated = case.disturbance.bound(
        n=case.model.n,
        T=case.trajectory.T,
        velocity=[inputs.envelope.velocity[j.velocity] for j in case.model.joints],
        source=str(case.path),
    )
    return {"l_d": found}, stated


def l_c_tape(inputs: CaseInputs) -> Payload:
    """l_c on the closed forms (:func:`verify.bounds.trajectory.coriolis_lipschitz`)."""
    return _l_c(inputs, graph=False)


def l_c_graph(inputs: CaseInputs) -> Payload:
    """l_c on the graph (:func:`verify.bounds.trajectory.coriolis_lipschitz`)."""
    return _l_c(inputs, graph=True)


def _l_c(inputs: CaseInputs, graph: bool) -> Payload:
    model, envelope = inputs.case.model, inputs.envelope
    found = trajectory.coriolis_lipschitz(
        model, envelope, inputs.tol, budget=inputs.budget, graph=graph
    )
    return {"l_c": found}, []


def w_r_tape(inputs: CaseInputs) -> Payload:
    """w_r's pieces on the closed forms (:func:`.trajectory.repetitive_signal_bounds`)."""
    return _w_r(inputs, graph=False)


def w_r_graph(inputs: CaseInputs) -> Payload:
    """w_r's pieces on the graph (:func:`.trajectory.repetitive_signal_bounds`)."""
    return _w_r(inputs, graph=True)


def _w_r(inputs: CaseInputs, graph: bool) -> Payload:
    case = inputs.case
    found = trajectory.repetitive_signal_bounds(
        case.model, case.trajectory, inputs.envelope, inputs.tol, inputs.budget, graph=graph
    )
    return found, []


def dw_d_tape(inputs: CaseInputs) -> Payload:
    """dw_d on the closed forms (:func:`verify.bounds.trajectory.discretisation_error`)."""
    return _dw_d(inputs, graph=False)


def dw_d_graph(inputs: CaseInputs) -> Payload:
    """dw_d on the graph (:func:`verify.bounds.trajectory.discretisation_error`)."""
    return _dw_d(inputs, graph=True)


def _dw_d(inputs: CaseInputs, graph: bool) -> Payload:
    case, dt = inputs.case, float(inputs.case.gains["dt"])
    found = trajectory.discretisation_error(
        case.model,
        case.trajectory,
        inputs.envelope,
        dt,
        inputs.tol,
        budget=inputs.budget,
        graph=graph,
    )
    return {"dw_d": found}, []
