"""The report's simulation section: every theorem of the case simulated, and its view.

:func:`simulations` runs the simulator on each theorem of the case (the
reason where it cannot) and builds each result's view: the Lyapunov-like
sequence trial by trial, the integrator's record, the verdict and the
figures (drawn once: :func:`verify.report.cached.cached_figures`).  It is
the work :mod:`verify.report.simulation_process` runs beside the rest of
the report.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from verify.case import Case
from verify.errors import InputError
from verify.progress import Progress
from verify.report.cached import cached_figures
from verify.report.formatting import figure_markup, num

if TYPE_CHECKING:
    from verify.simulate import SimulationResult

__all__ = ["simulations"]


def simulations(
    case: Case, progress: Progress
) -> tuple[list[SimulationResult], list[str], list[dict[str, Any]]]:
    """Simulate every theorem of the case: the results, the reasons for those the simulator
    cannot run, and the results' views in the report (figures drawn)."""
    # imported here: the simulation stage (CasADi, a C compiler) is only needed with --simulate
    from verify.simulate import simulate

    results, skipped = [], []
    for theorem in case.theorems:
        running = f"{case.name}: simulate {theorem}"
        progress.stage(running)

        def stage(what: str, running: str = running) -> None:
            progress.stage(f"{running}: {what}")

        try:
            results.append(simulate(case, scheme=theorem, progress=progress.trials, stage=stage))
        except InputError as exc:
            skipped.append(f"{theorem}: {exc.reason}")
    return results, skipped, [_simulation_view(r, i) for i, r in enumerate(results)]


def _figures(result: SimulationResult, index: int) -> list[dict[str, Any]]:
    figures = []
    # in plot's order: the trials first, then the sequences over the trials
    for n, (name, document) in enumerate(cached_figures(result)):
        label = f"{result.title}: {name.replace('-', ' ')}"
        figures.append({"name": name, "svg": figure_markup(document, f"f{index}-{n}-", label)})
    return figures


_VERDICT_CLASS = {"non-increasing": "holds", "rises": "fails", "not resolved": "undecided"}
"""The verdict's colour: the three verdicts of the sequence as the check's three."""


def _box(bounds: list[float]) -> str:
    """``"[lo, hi]"``, with a winding joint's unbounded box as ``"any (winds)"``."""
    lo, hi = bounds
    if lo == -math.inf and hi == math.inf:
        return "any (winds)"
    return f"[{num(lo)}, {num(hi)}]"


def _span(values: list[int]) -> str:
    """``"4"``, ``"1 to 8"``, or ``"-"`` for no values."""
    if not values:
        return "-"
    low, high = min(values), max(values)
    return str(low) if low == high else f"{low} to {high}"


def _check_rows(integ: dict[str, Any]) -> list[tuple[str, str]]:
    """The fixed-step run's methods and its checks: the half-step run and CVODES."""
    rows = [
        ("substeps per step", _span(integ.get("substeps") or [])),
        ("half-step deviation (state)", num(integ.get("half_step_deviation"))),
        ("half-step deviation (positions)", num(integ.get("half_step_position_deviation"))),
        (
            "CVODES check",
            f"trials {', '.join(str(k) for k in integ.get('cvodes_trials') or []) or 'none'}, "
            f"tolerance {num(integ.get('cvodes_tolerance'))}",
        ),
        ("CVODES method", str(integ.get("cvodes_method") or "not run")),
        ("CVODES deviation (state)", num(integ.get("cvodes_deviation"))),
        ("CVODES deviation (positions)", num(integ.get("cvodes_position_deviation"))),
        ("CVODES deviation (Lyapunov-like value)", num(integ.get("cvodes_lyapunov_deviation"))),
    ]
    if integ.get("cvodes_error"):
        rows.append(("CVODES error", str(integ["cvodes_error"])))
    if integ.get("resolve_error"):
        rows.append(("resolving run", str(integ["resolve_error"])))
    return rows


def _simulation_view(result: SimulationResult, index: int) -> dict[str, Any]:
    integ = result.integrator
    tolerances = integ.get("tolerances") or []
    rises = {r["k"]: r for r in result.increases}
    trials = []
    for i, t in enumerate(result.trials):
        rise = rises.get(t.k)
        trials.append(
            {
                "k": t.k,
                "error": ", ".join(num(v) for v in t.error_sup),
                "velocity_error": ", ".join(num(v) for v in t.velocity_error_sup),
                "lyapunov": num(t.lyapunov),
                "tolerance": num(tolerances[i]) if i < len(tolerances) else "-",
                "rise": "" if rise is None else num(rise["rise"]),
                "significant": bool(rise and rise.get("significant")),
            }
        )
    law = result.settings.get("sign_law")
    integrator = [
        *(
            [
                ("sign law", law["law"]),
                ("which promise it confirms", law["promise"]),
                ("how the sign is integrated", law["resolution"]),
            ]
            if law is not None
            else []
        ),
        ("method", str(integ.get("method"))),
        ("step", f"{num(integ.get('step'))} s"),
        (
            "sign smoothed",
            f"saturation of width eps = {num(integ['eps'])}: {', '.join(integ['smoothed'])}"
            if integ.get("eps") is not None
            else "no sign term smoothed",
        ),
    ]
    resolved = integ.get("resolved_by")
    if resolved:
        fixed = integ["fixed_step"]
        integrator += [
            ("resolving run", str(resolved)),
            (
                f"deviation from CVODES at tolerance {num(integ['looser_tolerance'])} (positions)",
                num(integ.get("looser_position_deviation")),
            ),
            ("fixed-step run", f"{fixed['method']}: {fixed['verdict']}: {fixed['reason']}"),
        ]
    else:
        integrator += _check_rows(integ)
    integrator += [
        ("quadrature error of V_k (largest)", num(integ.get("quadrature_error"))),
        ("largest error estimate e_k of the verdict", num(integ.get("tolerance"))),
    ]
    constants = result.settings.get("constants", {})
    if constants:
        integrator.append(
            (
                "model constants of the Lyapunov-like value",
                ", ".join(f"{k} = {num(v)}" for k, v in constants.items()),
            )
        )
    envelope = result.envelope
    boxes = [
        ("envelope: joint box", ", ".join(_box(b) for b in envelope["joints"])),
        ("envelope: velocity box", ", ".join(_box(b) for b in envelope["velocity"])),
        ("envelope: assumed", "; ".join(envelope["stated"])),
        (
            "envelope: first exit",
            "none: every trial stays inside at every grid point"
            if result.envelope_exit is None
            else result.envelope_exit.describe(),
        ),
    ]
    return {
        "scheme": result.scheme,
        "equations": result.equations,
        "joints": ", ".join(result.joints),
        "completed": len(result.trials),
        "requested": result.requested,
        "diverged": None
        if result.diverged is None
        else f"trial {result.diverged.trial} at t = {num(result.diverged.time)} s: "
        f"{result.diverged.reason}",
        "verdict": result.verdict,
        "verdict_class": _VERDICT_CLASS[result.verdict],
        "detail": result.verdict_reason,
        "resolution": num(result.resolution),
        "max_increase": num(result.max_increase),
        "envelope": boxes,
        "envelope_exit": None if result.envelope_exit is None else result.envelope_exit.describe(),
        "trials": trials,
        "integrator": integrator,
        "seconds": f"{result.seconds:.1f}",
        "figures": _figures(result, index),
    }
