"""The envelope as a hypothesis on the trials: where a simulated trial first leaves it.

The constants of a case (and the friction bound l_d) are certified over its
envelope (:func:`verify.check.envelope.envelope_of`): the joint box and the
velocity box.  A verdict of the check holds only for motions that stay in
them, so every trial of a simulation is checked against the same boxes, at
every grid point, and the first exit is recorded (:class:`EnvelopeExit`).
A revolute joint whose box is a full turn and on which the dynamics depend
2 pi-periodically may wind (as the check lets q_d do), so its position is
not bounded.

The velocity box is a hypothesis where the case states one (``velocity``
or ``velocity_margin``) or where the disturbance depends on the velocity
(its bound l_d is certified over that box); otherwise no constant depends
on it (``k_c`` is per unit velocity) and the velocities are not bounded.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from verify.case import Case
from verify.check.envelope import _full_turn_joints, envelope_of

__all__ = ["EnvelopeExit", "TrialEnvelope"]


@dataclass(frozen=True)
class EnvelopeExit:
    """The first grid point of a run outside the certified envelope.

    Attributes
    ----------
    trial : int
        Trial (or period), from 1.
    time : float
        Time within the trial, s.
    joint : str
        The joint's name.
    quantity : {"position", "velocity"}
    bound : {"lower", "upper"}
        Which end of the joint's box the value is beyond.
    value, limit : float
        The value (rad or rad/s) and that end of the box.
    """

    trial: int
    time: float
    joint: str
    quantity: Literal["position", "velocity"]
    bound: Literal["lower", "upper"]
    value: float
    limit: float

    def describe(self) -> str:
        """One line: which trial, when, which joint, which bound."""
        unit = "rad" if self.quantity == "position" else "rad/s"
        relation = ">" if self.bound == "upper" else "<"
        return (
            f"trial {self.trial} leaves the certified envelope at t = {self.time:.6g} s: "
            f"the {self.quantity} of joint {self.joint} is {self.value:.9g} {unit} "
            f"{relation} its {self.bound} bound {self.limit:.9g} {unit}"
        )

    def to_json(self) -> dict[str, Any]:
        """Plain dict, the fields in their order."""
        return dataclasses.asdict(self)


class TrialEnvelope:
    """The joint and velocity boxes of a case's check, and the test of a trial against them.

    Parameters
    ----------
    case : Case

    Attributes
    ----------
    joints, velocity : numpy.ndarray, shape (n, 2)
        The boxes per joint (a winding joint's position box is (-inf, inf), and
        so is every velocity box where the velocities are no hypothesis).
    velocity_hypothesis : str or None
        Why the velocities are bounded (None where they are not).
    stated : list of str
        The check's statement of what the envelope assumes.

    Raises
    ------
    InputError
        Where the check refuses the case's envelope (q_d or the initial state outside it).
    """

    def __init__(self, case: Case) -> None:
        model = case.model
        envelope, self.stated = envelope_of(case)
        winding = _full_turn_joints(model, envelope)
        self.names = [j.name for j in model.joints]
        self.joints = np.array(
            [
                (-np.inf, np.inf) if j.name in winding else envelope.joints[str(q)]
                for j, q in zip(model.joints, model.q, strict=True)
            ],
            dtype=float,
        )
        self.velocity_hypothesis = _velocity_hypothesis(case)
        self.velocity = np.array(
            [
                envelope.velocity[j.velocity]
                if self.velocity_hypothesis is not None
                else (-np.inf, np.inf)
                for j in model.joints
            ],
            dtype=float,
        )

    def exit(self, k: int, times: np.ndarray, q: np.ndarray, qd: np.ndarray) -> EnvelopeExit | None:
        """The first grid point of trial k (positions ``q``, velocities ``qd``) outside, or None.

        Where a position and a velocity leave at the same grid point, the position is named.
        """
        found = [
            e
            for e in (
                self._first(k, times, q, self.joints, "position"),
                self._first(k, times, qd, self.velocity, "velocity"),
            )
            if e is not None
        ]
        return min(found, key=lambda e: e.time) if found else None

    def _first(
        self,
        k: int,
        times: np.ndarray,
        values: np.ndarray,
        box: np.ndarray,
        quantity: Literal["position", "velocity"],
    ) -> EnvelopeExit | None:
        below = values < box[:, 0]
        above = values > box[:, 1]
        # a NaN compares false: divergence is the trial loop's to report, not an exit
        outside = below | above
        rows = outside.any(axis=1)
        if not rows.any():
            return None
        i = int(np.argmax(rows))
        j = int(np.argmax(outside[i]))
        upper = bool(above[i, j])
        return EnvelopeExit(
            k,
            float(times[i]),
            self.names[j],
            quantity,
            "upper" if upper else "lower",
            float(values[i, j]),
            float(box[j, 1 if upper else 0]),
        )

    def to_json(self) -> dict[str, Any]:
        """The boxes and the statement of the assumptions."""
        return {
            "joints": [[float(lo), float(hi)] for lo, hi in self.joints],
            "velocity": [[float(lo), float(hi)] for lo, hi in self.velocity],
            "velocity_hypothesis": self.velocity_hypothesis,
            "stated": list(self.stated),
        }


def _velocity_hypothesis(case: Case) -> str | None:
    """Why the trials' velocities must stay in the velocity box, or None where nothing needs it."""
    spec = case.envelope
    # the default margin is the reader's, not the case's: it binds only where a constant reads it
    if spec.velocity is not None or (spec.velocity_margin is not None and not spec.margin_default):
        return "the case states a velocity envelope"
    n = case.model.n
    qd = ca.SX.sym("qd", n)
    torque = case.disturbance.torque(
        qd=qd,
        tau=ca.SX.sym("tau", n),
        draw=ca.SX.sym("draw"),
        signals=case.disturbance.time_signals(ca.SX.sym("t")),
        sign=lambda x, what: x / ca.fmax(1.0, ca.fabs(x)),
    )
    if ca.depends_on(torque, qd):
        kind = case.disturbance.kind
        return f"the {kind} disturbance depends on the velocity (l_d is bounded over the box)"
    return None
