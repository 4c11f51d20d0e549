"""Model constants of the Lyapunov-like quantities, from the certified bounds stage.

The simulator takes the constants as an explicit mapping (name -> float);
:func:`model_constants` fills it from :mod:`verify.bounds`.  The bounds are
taken over the case's joint ranges with the parameters at their nominal
values, the values the simulated plant has.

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

Theorem constants of the repetitive laws
----------------------------------------
RCL and HRCL set their law from quantities of their theorems, so that the
simulation runs what Theorem 5.1 or 6.1 covers.  They are optional: a
scheme given none of them runs with sampled stand-ins and says it is
outside its theorem.  These come from the checker (:mod:`verify.check`),
over the case's own envelope (its parameter intervals included), computed
once per run:

==================  ===========================================================
name                meaning
==================  ===========================================================
w_r_min_i           lower end of the certified inf of w_r,i (5.3), i = 1 .. n
w_r_max_i           upper end of the certified sup of w_r,i
dw_d                upper end of the certified discretisation error (6.10)
F_v2_scale          F_v2 = F_v2_scale I of the HRCL split (3.24)-(3.25)
lambda_p_tilde      lambdatilde_p of the split (3.22)
lambda_v_lo, _hi    the checker's lambda_v interval (6.13), for a cross-check
==================  ===========================================================

RCL's names are computed with :func:`verify.check.case_constants`, HRCL's
with one :func:`verify.check.check_case` of the theorem simulated (the
``theorem`` argument: its constants give the bounds, its quantities the
split).  Where that check already bounded
beta1 and beta2 over the envelope :func:`model_constants` would use (same
joint box, parameters at their nominal values), they are taken from it
rather than computed a second time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from verify.bounds import registry
from verify.bounds.constants import compute_constants
from verify.bounds.envelope import Envelope
from verify.case import Case
from verify.check import case_constants, check_case
from verify.errors import ArgumentError, ComputationError
from verify.theorems import PRINTED

__all__ = ["CONSTANTS", "HRCL_QUANTITIES", "hrcl_split", "model_constants", "w_r_names"]

CONSTANTS = ("beta1", "beta2", "k_c", "k_g", "beta")
"""Names of the model constants :func:`model_constants` can compute."""

HRCL_QUANTITIES = ("F_v2_scale", "lambda_p_tilde", "lambda_v_lo", "lambda_v_hi")
"""Names of the HRCL theorem's quantities :func:`model_constants` can take from the checker."""

# The certified constant each is read from, as the registry names it (k_g is its alias of
# l_g); beta = beta2 sup |qddot_d| + sup |d_k| is built from beta2, not declared.
_SOURCES = {name: registry.constant(name).name for name in CONSTANTS if name != "beta"}
_SOURCES["beta"] = "beta2"

_SAMPLES = 100_001
"""Points of the dense sampling of sup_t ||qddot_d(t)|| and sup_t |sin t| over [0, T]."""


def w_r_names(n: int) -> tuple[str, ...]:
    """Names of the componentwise bounds of w_r of an n-joint case: w_r_min_i, w_r_max_i.

    The pieces of the family ``w_r`` as :mod:`verify.bounds.registry` declares them.
    """
    return registry.constant("w_r").piece_names(n)


def hrcl_split(quantities: Mapping[str, Any], beta2_upper: float) -> dict[str, float]:
    """The HRCL split and lambda_v the checker computed, as floats (the finite ones only).

    The one place that reads the HRCL theorem's quantities for the simulator.

    Parameters
    ----------
    quantities : mapping of str to verify.theorems.core.Value
        ``TheoremResult.quantities`` of ``hrcl``.
    beta2_upper : float
        Upper end of the certified beta2 the check used.

    Returns
    -------
    dict of str to float
        ``F_v2_scale``: the quantity of that name, or, from a theorem module
        that does not name it, ``sigmatilde_v beta2`` with the upper end of
        beta2 (the F_v2 = sigmatilde_v beta_2 I it then takes for (3.24));
        ``lambda_p_tilde``; ``lambda_v_lo`` and ``lambda_v_hi``.
    """
    values = {}
    if "F_v2_scale" in quantities:
        values["F_v2_scale"] = float(quantities["F_v2_scale"].est)
    elif "sigma_v_tilde" in quantities:
        values["F_v2_scale"] = float(quantities["sigma_v_tilde"].est) * float(beta2_upper)
    if "lambda_p_tilde" in quantities:
        values["lambda_p_tilde"] = float(quantities["lambda_p_tilde"].est)
    if "lambda_v" in quantities:
        values["lambda_v_lo"] = float(quantities["lambda_v"].lo)
        values["lambda_v_hi"] = float(quantities["lambda_v"].hi)
    return {k: v for k, v in values.items() if math.isfinite(v)}


def _theorem_constants(
    case: Case, names: set[str], theorem: str | None, reading: str = PRINTED
) -> tuple[dict[str, float], dict, Any]:
    """The theorem constants among ``names`` (see the module docstring), the theorem's
    quantities under ``reading``.

    Returns the values, the certified bounds computed on the way (name ->
    Bound) and the envelope they are over.
    """
    if names & set(HRCL_QUANTITIES):
        if theorem is None:
            raise ArgumentError(
                "theorem",
                f"{', '.join(sorted(names & set(HRCL_QUANTITIES)))} come from the check of the "
                "theorem whose law takes them: name it",
            )
        report = check_case(case, theorems=[theorem], reading=reading)
        bounds, envelope = report.constants, report.envelope
        values = hrcl_split(report.theorems[0].quantities, bounds["beta2"].upper)
    else:
        wanted = {"dw_d"} & names | ({"w_r"} if names - {"dw_d"} else set())
        bounds, envelope, _ = case_constants(case, wanted)
        values = {}
    for name in sorted(names - set(HRCL_QUANTITIES)):
        # the outer end: the lower end of an infimum, the upper end of a supremum
        bound = bounds[name]
        values[name] = float(bound.lower if registry.kind_of(name) == "lower" else bound.upper)
    return {k: v for k, v in values.items() if math.isfinite(v)}, bounds, envelope


def model_constants(
    case: Case,
    names: Sequence[str] | None = None,
    theorem: str | None = None,
    reading: str = PRINTED,
) -> dict[str, float]:
    """The constants a simulation needs, from certified bounds.

    Parameters
    ----------
    case : Case
        Its model, envelope (joint ranges) and disturbance are used.
    names : sequence of str, optional
        Which constants: of :data:`CONSTANTS`, :func:`w_r_names`, ``dw_d``
        and :data:`HRCL_QUANTITIES` (default all of :data:`CONSTANTS`).
        A theorem constant that comes out infinite or NaN is left out.
    theorem : str, optional
        The theorem of the case whose check gives :data:`HRCL_QUANTITIES`
        (the theorem simulated); needed only for those.
    reading : str
        The reading of record (:data:`verify.theorems.READINGS`) under which the
        check computes :data:`HRCL_QUANTITIES` (its split reads Q12 of (3.21)).

    Returns
    -------
    dict of str to float

    Raises
    ------
    ComputationError
        When a constant cannot be bounded (e.g. Tayebi's beta with a friction
        disturbance).
    ArgumentError
        For an unknown name (parameter ``names``), or HRCL quantities without
        ``theorem``.
    """
    names = tuple(CONSTANTS if names is None else names)
    from_theorem = {*w_r_names(case.model.n), "dw_d", *HRCL_QUANTITIES}
    unknown = [n for n in names if n not in _SOURCES and n not in from_theorem]
    if unknown:
        raise ArgumentError(
            "names",
            f"unknown constants {unknown} (known: {', '.join(CONSTANTS)}, "
            f"{', '.join(sorted(from_theorem))})",
        )
    if not names:
        return {}
    values: dict[str, float] = {}
    known: dict = {}
    model = case.model
    joints = None
    if case.envelope.joints is not None:
        joints = {str(s): box for s, box in zip(model.q, case.envelope.joints, strict=True)}
    # The simulated plant has the nominal parameters, so its constants are taken there.
    nominal = {p.name: (p.nominal, p.nominal) for p in model.parameters}
    envelope = Envelope.from_model(model, joints=joints, parameters=nominal, source=str(case.path))
    if set(names) & from_theorem:
        values, bounds, checked = _theorem_constants(
            case, set(names) & from_theorem, theorem, reading
        )
        if checked.joints == envelope.joints and checked.parameters == envelope.parameters:
            # beta1, beta2 depend on q and the parameters only: the check's are these.
            known = {k: bounds[k] for k in ("beta1", "beta2") if k in bounds}
    model_names = [n for n in names if n in _SOURCES]
    wanted = sorted({_SOURCES[n] for n in model_names} - set(known))
    bounds = known | (compute_constants(model, envelope, wanted) if wanted else {})
    for name in model_names:
        bound = bounds[_SOURCES[name]]
        if name in ("beta1", "beta2"):
            values[name] = float(bound.estimate)
        elif name in ("k_c", "k_g"):
            values[name] = float(bound.upper)
        else:
            values[name] = float(bound.upper) * _sup_acceleration(case) + _sup_disturbance(case)
    # In the order asked for, whatever order the sets above visited them in (stable JSON).
    return {name: values[name] for name in names if name in values}


def _sup_acceleration(case: Case) -> float:
    times = np.linspace(0.0, case.trajectory.T, _SAMPLES)
    return float(np.max(np.linalg.norm(case.trajectory.evaluate(times, 2), axis=1)))


def _sup_disturbance(case: Case) -> float:
    dist = case.disturbance
    times = np.linspace(0.0, case.trajectory.T, _SAMPLES)
    sup = dist.sup_on(case.model.n, times)
    if sup is None:
        raise ComputationError(
            f"Tayebi's beta bounds ||M qddot_d - d_k||; the {dist.kind} disturbance depends on "
            f"the motion, so no bound of the {dist.kind} torque along the trajectory is "
            "available: pass beta explicitly"
        )
    return sup
