"""The three-valued verdict on a run's Lyapunov-like sequence.

:func:`judge` reads the values ``V_k``, their error estimates ``e_k`` and the
run's record (whether it finished, whether every trial stayed in the
envelope, what the integrator checks found) and says **rises**,
**non-increasing** or **not resolved**, with the reason
(:mod:`verify.simulate.run` says how the estimates are measured and what
each verdict requires).  It is apart from the loop so that the rule a
reader checks against the theorem is in one short module.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from verify.simulate.envelope import EnvelopeExit
from verify.simulate.result import SimulationDiverged

__all__ = [
    "MAX_LISTED",
    "NON_INCREASING",
    "NOT_RESOLVED",
    "RESOLUTION",
    "RESOLVED_DEVIATION",
    "RISES",
    "Judged",
    "judge",
    "unresolved_integrator",
]

MAX_LISTED = 10_000
"""Most rises of the Lyapunov-like sequence listed one by one (every significant one first)."""

NON_INCREASING, RISES, NOT_RESOLVED = "non-increasing", "rises", "not resolved"
"""The three verdicts on the Lyapunov-like sequence."""

RESOLUTION = 1e-3
"""Largest resolution ``r = max_k e_k / max_k |V_k|`` of a sequence called non-increasing.

Above it the error estimates are too large a part of the values for "no rise beyond
the errors" to say that the sequence does not rise."""

RESOLVED_DEVIATION = 1e-3
"""Largest deviation (rad) of the positions from the half-step run or CVODES of a loop the
fixed-step path resolves; beyond it an unresolved verdict names the integrator."""


@dataclass(frozen=True)
class Judged:
    verdict: str
    resolution: float
    reason: str
    max_increase: float
    increases: list[dict]


def _rises(values: np.ndarray, tolerances: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
    """The rises, the allowance of each (e_k + e_{k+1}) and the listed ones."""
    rises = np.diff(values)
    allowed = tolerances[:-1] + tolerances[1:]
    significant = rises > allowed
    # every significant rise, then the others in order, at most MAX_LISTED in all
    others = np.flatnonzero((rises > 0) & ~significant)
    listed = np.sort(np.concatenate([np.flatnonzero(significant), others])[:MAX_LISTED])
    increases = [
        {
            "k": int(k + 2),
            "rise": float(rises[k]),
            "tolerance": float(allowed[k]),
            "significant": bool(significant[k]),
        }
        for k in listed
    ]
    return rises, allowed, increases


def _resolution(values: np.ndarray, tolerances: np.ndarray) -> float:
    """``max_k e_k / max_k |V_k|``: 0 for no error, infinite for an error over a zero sequence."""
    error = float(tolerances.max()) if len(tolerances) else 0.0
    scale = float(np.abs(values).max()) if len(values) else 0.0
    if error == 0.0:
        return 0.0
    return error / scale if scale > 0.0 else math.inf


def unresolved_integrator(integrator: Mapping[str, Any], stopped: bool) -> str | None:
    """Why the integrator does not resolve the loop, from the checks' records, or None.

    ``stopped``: the main run diverged (then a half-step run that did too says nothing).
    """
    for key, what in (
        ("half_step_diverged", "the half-step run"),
        ("looser_diverged", "CVODES at the looser tolerance"),
    ):
        other = integrator.get(key)
        if other is not None and not stopped:
            return (
                f"the integrator does not resolve the loop: {what} diverged in trial "
                f"{other['trial']} ({other['reason']}) where the main run did not"
            )
    deviations = [
        (integrator.get("cvodes_position_deviation"), "CVODES"),
        (integrator.get("half_step_position_deviation"), "the half-step run"),
        (integrator.get("looser_position_deviation"), "CVODES at the looser tolerance"),
    ]
    for value, what in deviations:
        if value is not None and not value <= RESOLVED_DEVIATION:
            return (
                f"the integrator does not resolve the loop: the positions deviate by "
                f"{value:.3g} rad from {what} (resolved below {RESOLVED_DEVIATION:g} rad)"
            )
    return None


def judge(
    values: np.ndarray,
    tolerances: np.ndarray,
    *,
    measured: bool,
    diverged: SimulationDiverged | None,
    left: EnvelopeExit | None,
    integrator: Mapping[str, Any],
) -> Judged:
    """Judge the Lyapunov-like sequence: non-increasing, rises, or not resolved (and why).

    ``tolerances`` are the error estimates e_k of the values; ``measured``
    says whether a half-step run or a CVODES check measured them (else
    they are the floating-point floor alone).
    """
    rises, allowed, increases = _rises(values, tolerances)
    largest = float(max(rises.max(initial=0.0), 0.0)) if len(rises) else 0.0
    r = _resolution(values, tolerances)
    hypothesis = (
        f"{left.describe()}, so the theorem's hypothesis (every trial stays in the envelope "
        "its constants are certified over) is violated"
        if left is not None
        else None
    )
    significant = rises > allowed
    if significant.any():
        i = int(np.argmax(np.where(significant, rises, -np.inf)))
        reason = (
            f"V_{i + 2} - V_{i + 1} = {rises[i]:.3g} exceeds the error estimates of the two "
            f"trials, e_{i + 1} + e_{i + 2} = {allowed[i]:.3g} (estimates, not certificates)"
        )
        if hypothesis is not None:
            reason += f"; {hypothesis}, and the rise does not contradict the theorem"
        return Judged(RISES, r, reason, largest, increases)
    why = []
    if diverged is not None:
        why.append(
            f"the run stopped in trial {diverged.trial} at t = {diverged.time:.6g} s "
            f"({diverged.reason}): a run that does not finish is never non-increasing"
        )
    if hypothesis is not None:
        why.append(hypothesis)
    if not len(values):
        why.append("no trial completed")
    elif not measured:
        why.append("the numerical error of V_k was not measured (no half-step run or CVODES check)")
    else:
        integrator_reason = unresolved_integrator(integrator, diverged is not None)
        if integrator_reason is not None:
            why.append(integrator_reason)
        if not r <= RESOLUTION:
            why.append(
                f"the error is as large as V (r = {r:.3g})"
                if r >= 1.0
                else f"the error estimates reach r = {r:.3g} of the largest V, above {RESOLUTION:g}"
            )
    if why:
        return Judged(NOT_RESOLVED, r, "; ".join(why), largest, increases)
    reason = (
        "no rise exceeds the error estimates of its two trials, "
        f"at resolution r = {r:.3g} <= {RESOLUTION:g} (e_k from the half-step run and the "
        "CVODES checks: estimates, not certificates)"
    )
    return Judged(NON_INCREASING, r, reason, largest, increases)
