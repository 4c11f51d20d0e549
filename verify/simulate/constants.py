"""Model constants of the Lyapunov-like quantities, from the certified bounds stage.

The simulator takes the constants as an explicit mapping (name -> float);
:func:`model_constants` fills it from :mod:`verify.bounds` when that stage
is importable, and raises :class:`verify.errors.ComputationError` saying so
when it is not.  The bounds are taken over the case's joint ranges with the
parameters at their nominal values, the values the simulated plant has.

=========  ==================================================  ==========================
name       meaning                                             from verify.bounds
=========  ==================================================  ==========================
beta1      inf lambda_min(M) (Sadegh's underlined lambda_m^2)  ``beta1`` estimate
beta2      sup lambda_max(M) (Sadegh's barred lambda_m^2)      ``beta2`` estimate
k_c        Tayebi (P4): ||C(q, qdot)|| <= k_c ||qdot||         ``k_c`` upper bound
k_g        Tayebi (P4): ||G(q)|| < k_g                         ``l_g`` upper bound
beta       Tayebi: ||M(q) qddot_d - d_k|| <= beta               see below
=========  ==================================================  ==========================

Sadegh's lambdahat_m^2 (3.16) is the mean of the two extreme eigenvalues,
a definition rather than a bound, so the best estimates are used; Tayebi's
constants only need to bound, so certified upper bounds are used.
``beta = beta2 sup_t ||qddot_d(t)|| + sup_{t, k} ||d_k(t)||`` (triangle
inequality), the trajectory's supremum sampled densely (it is a known
smooth function of time) and, for Tayebi's disturbance
``d_k = r_k a sin t`` with ``r_k <= 1``, ``sup ||d_k|| = |a| sqrt(n)
sup_[0, T] |sin t|``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from verify.case import Case
from verify.errors import ComputationError

__all__ = ["CONSTANTS", "model_constants"]

CONSTANTS = ("beta1", "beta2", "k_c", "k_g", "beta")
"""Names :func:`model_constants` can compute."""

_SOURCES = {"beta1": "beta1", "beta2": "beta2", "k_c": "k_c", "k_g": "l_g", "beta": "beta2"}

_SAMPLES = 100_001
"""Points of the dense sampling of sup_t ||qddot_d(t)|| and sup_t |sin t| over [0, T]."""


def _bounds_stage():
    try:
        from verify.bounds.constants import compute_constants
        from verify.bounds.envelope import Envelope
    except ImportError as exc:
        raise ComputationError(
            "the model constants come from verify.bounds, which cannot be imported "
            f"({exc}); pass them to simulate() as constants={{name: value}}"
        ) from exc
    return compute_constants, Envelope


def model_constants(case: Case, names: Sequence[str] | None = None) -> dict[str, float]:
    """The constants of :data:`CONSTANTS` a simulation needs, from certified bounds.

    Parameters
    ----------
    case : Case
        Its model, envelope (joint ranges) and disturbance are used.
    names : sequence of str, optional
        Which constants (default all of :data:`CONSTANTS`).

    Returns
    -------
    dict of str to float

    Raises
    ------
    ComputationError
        When verify.bounds cannot be imported or a constant cannot be
        bounded (e.g. Tayebi's beta with a friction disturbance).
    ValueError
        For an unknown name.
    """
    names = tuple(CONSTANTS if names is None else names)
    unknown = [n for n in names if n not in _SOURCES]
    if unknown:
        raise ValueError(f"unknown constants {unknown} (known: {', '.join(CONSTANTS)})")
    if not names:
        return {}
    compute_constants, Envelope = _bounds_stage()
    model = case.model
    joints = None
    if case.envelope.joints is not None:
        joints = {str(s): box for s, box in zip(model.q, case.envelope.joints, strict=True)}
    # The simulated plant has the nominal parameters, so its constants are taken there.
    nominal = {p.name: (p.nominal, p.nominal) for p in model.parameters}
    envelope = Envelope.from_model(model, joints=joints, parameters=nominal, source=str(case.path))
    wanted = sorted({_SOURCES[n] for n in names})
    bounds = compute_constants(model, envelope, wanted)
    values: dict[str, float] = {}
    for name in names:
        bound = bounds[_SOURCES[name]]
        if name in ("beta1", "beta2"):
            values[name] = float(bound.estimate)
        elif name in ("k_c", "k_g"):
            values[name] = float(bound.upper)
        else:
            values[name] = float(bound.upper) * _sup_acceleration(case) + _sup_disturbance(case)
    return values


def _sup_acceleration(case: Case) -> float:
    times = np.linspace(0.0, case.trajectory.T, _SAMPLES)
    return float(np.max(np.linalg.norm(case.trajectory.evaluate(times, 2), axis=1)))


def _sup_disturbance(case: Case) -> float:
    dist = case.disturbance
    if dist.kind == "none":
        return 0.0
    if dist.kind == "tayebi":
        times = np.linspace(0.0, case.trajectory.T, _SAMPLES)
        return abs(dist.amplitude) * math.sqrt(case.model.n) * float(np.max(np.abs(np.sin(times))))
    raise ComputationError(
        "Tayebi's beta bounds ||M qddot_d - d_k||; no bound of the friction torque is "
        "available, so pass beta explicitly"
    )
