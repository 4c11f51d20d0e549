"""The report's sections built from the check, as the data of the template.

The summary (verdicts, tightest conditions, advice grouped by condition),
the provenance (versions, file hashes, command, date), the model and the
case, the property checks, the certified constants, each theorem (gains,
quantities, assumptions, conditions, its certified region map) and the
tuned gains.  The simulation section is :mod:`verify.report.simulation_section`.
"""

from __future__ import annotations

import datetime as dt
import importlib.metadata
import platform
import re
import shlex
import sys
from pathlib import Path
from typing import Any

import numpy as np

from verify.case import Case
from verify.check import CheckReport
from verify.errors import InputError
from verify.model.files import file_sha256
from verify.properties import PropertyReport
from verify.report.advice import Advice
from verify.report.cached import TOOLKIT, cached_region_figure
from verify.report.equations import MathRenderer, expression_latex
from verify.report.formatting import figure_markup, gain_text, interval, num

__all__ = [
    "LINES_PER_ENTRY",
    "REGION_SIZE",
    "RESIDUAL_ENTRIES",
    "TERMS_PER_LINE",
    "assumption_consequence",
    "constants_view",
    "model_view",
    "properties_view",
    "provenance",
    "source_note",
    "summary",
    "theorem_views",
    "tuning_view",
]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*")


def _versions() -> list[tuple[str, str]]:
    """The toolkit's own version and those of its declared (non-extra) dependencies."""
    rows = [(TOOLKIT, importlib.metadata.version(TOOLKIT))]
    for requirement in importlib.metadata.requires(TOOLKIT) or []:
        if "extra ==" in requirement:
            continue
        match = _NAME.match(requirement)
        if match is None:
            continue
        name = match.group(0)
        try:
            rows.append((name, importlib.metadata.version(name)))
        except importlib.metadata.PackageNotFoundError:
            rows.append((name, "not installed"))
    return rows


def provenance(case: Case, command: str | None, simulated: str) -> dict[str, Any]:
    model = case.model
    files = [{"role": "case", "path": str(case.path), "sha256": case.sha256}]
    if case.gains_file is not None:
        path, digest = case.gains_file
        files.append({"role": "gains (in place of the case's)", "path": path, "sha256": digest})
    if model.path is not None:
        files.append(
            {"role": "model", "path": str(model.path), "sha256": file_sha256(Path(model.path))}
        )
    return {
        "versions": [{"name": n, "version": v} for n, v in _versions()],
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "platform": platform.platform(),
        "files": files,
        "command": command if command is not None else shlex.join(sys.argv),
        "date": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "simulation": simulated,
    }


def assumption_consequence(verdict: str) -> str:
    """What the summary's advice says after an assumption that does not hold.

    Only a failed assumption makes the case change; an undecided one is not known to
    fail (its detail says what would decide it, "refine beta1"), so it must not be told
    both that the case must change and that a constant should be refined.
    """
    if verdict == "fails":
        return (
            "This does not depend on the gains: the case (model, disturbance, trials) must change."
        )
    return (
        "This does not depend on the gains, so tuning cannot decide it; it is not known to "
        "fail, so the case need not change on this evidence."
    )


def summary(check: CheckReport, advice: list[Advice]) -> dict[str, Any]:
    theorems = []
    for t in check.theorems:
        tight = t.tightest
        theorems.append(
            {
                "id": t.id,
                "title": t.theorem.title,
                "verdict": t.verdict,
                "readings": t.verdict_text() if t.readings else "",
                "tightest": None
                if tight is None
                else {
                    "id": tight.id,
                    "verdict": tight.verdict,
                    "margin": tight.margin.lo,
                    "relative": tight.to_json()["relative_margin"],
                },
            }
        )
    assumptions = [
        {
            "theorem": t.id,
            "id": a.id,
            "verdict": a.verdict,
            "detail": a.detail,
            "consequence": assumption_consequence(a.verdict),
        }
        for t in check.theorems
        for a in t.assumptions
        if a.verdict != "holds"
    ]
    audit = {v: sum(a.verdict == v for a in check.audit) for v in ("valid", "invalid", "undecided")}
    failed = [t.id for t in check.theorems if t.verdict == "fails"]
    open_ = [t.id for t in check.theorems if t.verdict == "undecided"]
    if not failed and not open_:
        headline = "Every theorem holds for these gains."
    else:
        parts = []
        if failed:
            parts.append(f"{', '.join(failed)} {'fails' if len(failed) == 1 else 'fail'}")
        if open_:
            parts.append(f"{', '.join(open_)} undecided")
        headline = "; ".join(parts) + "."
    return {
        "headline": headline,
        "holds": check.holds,
        "theorems": theorems,
        "assumptions": assumptions,
        "advice": _grouped(advice),
        "audit": audit if check.audit else None,
    }


def _grouped(advice: list[Advice]) -> list[dict[str, Any]]:
    """The advice, with the theorems that share a condition word for word listed together.

    The laws of one paper often share their conditions (Sadegh et al.'s
    four laws all carry the DCCL conditions), and one item per theorem
    would repeat the same sentence.
    """
    groups: dict[tuple, dict[str, Any]] = {}
    for a in advice:
        remedies = [r.text for r in a.remedies]
        key = (a.condition, a.verdict, a.text, tuple(remedies))
        if key in groups:
            groups[key]["theorems"].append(a.theorem)
            continue
        groups[key] = {
            "theorems": [a.theorem],
            "condition": a.condition,
            "verdict": a.verdict,
            "text": a.text,
            "remedies": remedies,
        }
    return list(groups.values())


def model_view(case: Case, render: MathRenderer) -> dict[str, Any]:
    model = case.model
    entries = []
    for label, matrix in (("M", model.M), ("C", model.C), ("G", model.G)):
        if matrix is None:  # a URDF model's dynamics is a CasADi graph, not formulae
            continue
        rows = []
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                index = f"{i + 1}" if matrix.cols == 1 else f"{i + 1}{j + 1}"
                latex = f"{label}_{{{index}}} = {expression_latex(matrix[i, j], model)}"
                rows.append(render(latex))
        entries.append({"label": label, "rows": rows})
    trajectory = [
        render(f"q_{{d,{i + 1}}}(t) = {expression_latex(e)}")
        for i, e in enumerate(case.trajectory.q)
    ]
    env = case.envelope
    envelope = []
    if env.joints is not None:
        envelope.append(("joints", ", ".join(interval(*b) for b in env.joints)))
    if env.velocity is not None:
        envelope.append(("velocity", ", ".join(interval(*b) for b in env.velocity)))
    if env.velocity_margin is not None:
        default = " (a default: the case states no velocity envelope)" if env.margin_default else ""
        envelope.append(("velocity margin", num(env.velocity_margin) + default))
    envelope.append(("parameters", env.parameters))
    disturbance = [
        (
            label,
            value if isinstance(value, str) else ", ".join(num(v) for v in np.atleast_1d(value)),
        )
        for label, value in case.disturbance.rows()
    ]
    initial = [
        (
            "policy",
            case.initial_policy
            if case.initial_stated
            else f"not stated in the case (the simulation runs {case.initial_policy})",
        )
    ]
    if case.initial_q is not None:
        initial.append(("q(0)", ", ".join(num(v) for v in case.initial_q)))
    if case.initial_qd is not None:
        initial.append(("qdot(0)", ", ".join(num(v) for v in case.initial_qd)))
    return {
        "name": model.name,
        "title": model.title,
        "source": model.source,
        "form": model.form,
        "c_origin": model.c_origin,
        "notes": list(model.notes),
        "joints": [
            {
                "name": j.name,
                "velocity": j.velocity,
                "kind": j.kind,
                "range": interval(j.lower, j.upper),
            }
            for j in model.joints
        ],
        "parameters": [
            {
                "name": p.name,
                "nominal": num(float(p.nominal)),
                "interval": interval(float(p.lower), float(p.upper)),
                "unit": p.unit,
                "description": p.description,
            }
            for p in model.parameters
        ],
        "entries": entries,
        "case": {
            "facts": _case_facts(case, envelope, disturbance, initial),
            "trajectory": trajectory,
            "notes": list(case.notes),
        },
    }


def _case_facts(case: Case, envelope, disturbance, initial) -> list[tuple[str, str]]:
    theorems = ", ".join(case.theorems)
    if case.base_law:
        theorems += f" (base law {case.base_law})"
    facts = [
        ("title", case.title),
        ("source", case.source),
        ("theorems", theorems),
        ("gains", "; ".join(f"{k} = {gain_text(v)}" for k, v in case.gains.items())),
        ("horizon", f"T = {num(case.trajectory.T)} s"),
    ]
    facts += [(f"envelope: {k}", v) for k, v in envelope]
    facts += [(f"disturbance: {k}", v) for k, v in disturbance]
    facts += [(f"initial: {k}", v) for k, v in initial]
    if case.reported:
        facts.append(("reported", "; ".join(f"{k} = {num(v)}" for k, v in case.reported.items())))
    return facts


RESIDUAL_ENTRIES = 3
"""Residual entries of a failed identity shown in LaTeX, the largest first."""

TERMS_PER_LINE = 3
LINES_PER_ENTRY = 2
"""A long residual entry is drawn as lines of its additive terms, this many at most (each
line's glyph outlines are most of what printing the PDF costs)."""


def _residual_lines(terms: tuple[str, ...]) -> tuple[list[str], int]:
    """An entry's terms as LaTeX lines (signs kept), and how many terms were left out."""
    shown = terms[: TERMS_PER_LINE * LINES_PER_ENTRY]
    lines = []
    for start in range(0, len(shown), TERMS_PER_LINE):
        text = ""
        for term in shown[start : start + TERMS_PER_LINE]:
            signed = term.startswith("-")
            text += (" " if signed else " + ") + term if text or start else term
        lines.append(text.strip())
    return lines, len(terms) - len(shown)


def properties_view(properties: PropertyReport, render: MathRenderer) -> list[dict[str, Any]]:
    rows = []
    for pid, p in properties.properties.items():
        verdict = p.verdict
        largest = []
        for entry in p.largest[:RESIDUAL_ENTRIES]:
            lines, more = _residual_lines(entry.terms)
            largest.append(
                {
                    "label": entry.label,
                    "lines": [render(line) for line in lines],
                    "more": more,
                    "magnitude": num(entry.magnitude),
                    "witness": ", ".join(f"{k} = {num(v, 4)}" for k, v in entry.witness.items()),
                }
            )
        rows.append(
            {
                "id": pid,
                "verdict": verdict,
                "method": "exact" if p.exact else "sampled",
                "max_residual": num(p.max_residual),
                "detail": p.detail,
                "residual": sorted(p.residual.items()),
                "largest": largest,
                "entries": len(p.residual),
            }
        )
    return rows


def constants_view(check: CheckReport) -> list[dict[str, Any]]:
    return [
        {
            "name": name,
            "interval": f"[{num(b.lower)}, {num(b.upper)}]",
            "estimate": num(b.estimate),
            "gap": num(b.gap, 3),
            "witness": ", ".join(f"{k} = {num(v)}" for k, v in b.witness.items()),
            "method": b.method,
            "seconds": f"{b.seconds:.3f}",
            "stopped_by": b.stopped_by,
            "source": b.source,
        }
        for name, b in check.constants.items()
    ]


def source_note(check: CheckReport) -> str:
    """Where the constants came from: computed by this run or read from the constants cache."""
    read = sum(b.source == "cache" for b in check.constants.values())
    total = len(check.constants)
    if read == 0:
        return f"All {total} constants were computed for this report."
    if read == total:
        return (
            f"All {total} constants were read from the constants cache (certified by an "
            "earlier run with the same model, case, envelope, tolerance, budget and versions; "
            "the seconds are that run's)."
        )
    return (
        f"{read} of {total} constants were read from the constants cache (marked “cache”; "
        "their seconds are those of the run that computed them), the others computed."
    )


REGION_SIZE = 100  # cells per axis of the report's region maps


def _region_view(
    check: CheckReport, theorem: str, index: int, tuned: dict[str, Any] | None
) -> dict[str, Any]:
    """The theorem's certified region map over its default gains, as inline SVG.

    From the constants and the theorem's result the check certified (nothing
    is recomputed: the assumptions do not depend on the gains, and the case's
    gains are decided by the check); a map the region stage refuses is named
    with the reason instead.
    """
    from verify.region import region_map

    checked = next(t for t in check.theorems if t.id == theorem)
    try:
        region = region_map(
            check.case,
            theorem,
            check.constants,
            size=REGION_SIZE,
            tuned=tuned,
            checked=checked,
            reading=checked.theorem.read_as,
        )
    except InputError as exc:
        return {"svg": None, "reason": exc.reason}
    label = f"certified region of {theorem} over {region.x.gain} and {region.y.gain}"
    counts = {
        w: int((region.verdict == c).sum())
        for w, c in (("holds", 1), ("undecided", 0), ("fails", -1))
    }
    return {
        "svg": figure_markup(cached_region_figure(region), f"r{index}-", label),
        "reason": None,
        "x": region.x.gain,
        "y": region.y.gain,
        "cells": f"{REGION_SIZE} x {REGION_SIZE}",
        "counts": counts,
        "ties": list(region.ties),
        "marks": {name: region.mark_text(name) for name in region.marks},
        "exact_cells": region.exact_cells,
        "seconds": f"{region.seconds:.2f}",
    }


def theorem_views(
    check: CheckReport, render: MathRenderer, tuning: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    views = []
    for index, t in enumerate(check.theorems):
        tuned = None
        if tuning is not None and tuning["theorem"] == t.id and tuning["verified"]:
            tuned = {k: np.asarray(v, dtype=float) for k, v in tuning["json"]["gains"].items()}
        theorem = t.theorem
        gains = []
        for spec in theorem.gains:
            value = check.case.gains.get(spec.name)
            gains.append(
                {
                    "name": spec.name,
                    "math": render(spec.latex) if spec.latex else None,
                    "description": spec.description,
                    "requirement": spec.requirement or "",
                    "value": gain_text(value) if value is not None else "-",
                }
            )
        undefined = t.undefined()
        quantities = [
            {
                "id": quantity.id,
                "math": render(quantity.latex),
                "source": quantity.source,
                "interval": (
                    "n/a"
                    if quantity.id in undefined
                    else interval(t.quantities[quantity.id].lo, t.quantities[quantity.id].hi)
                ),
                "estimate": (
                    f"n/a: {undefined[quantity.id]}"
                    if quantity.id in undefined
                    else num(t.quantities[quantity.id].est)
                ),
            }
            for quantity in theorem.quantities
            if quantity.id in t.quantities
        ]
        assumptions = [
            {
                "id": a.id,
                "math": render(a.latex),
                "source": a.source,
                "verdict": a.verdict,
                "detail": a.detail,
            }
            for a in t.assumptions
        ]
        conditions = []
        for c in t.conditions:
            numbers = c.numbers
            conditions.append(
                {
                    "id": c.id,
                    "math": render(c.latex),
                    "numbers": render(numbers) if numbers else None,
                    "source": c.source,
                    "relation": c.relation,
                    "lhs": interval(c.lhs.lo, c.lhs.hi),
                    "rhs": interval(c.rhs.lo, c.rhs.hi),
                    "margin": interval(c.margin.lo, c.margin.hi),
                    "relative": num(c.to_json()["relative_margin"]),
                    "verdict": c.verdict,
                    "tight": c.tight,
                    "note": c.note,
                    "readings": ", ".join(f"{r}: {v}" for r, v in c.readings.items()),
                }
            )
        views.append(
            {
                "id": t.id,
                "title": theorem.title,
                "paper": theorem.paper,
                "source": theorem.source,
                "law": theorem.law,
                "verdict": t.verdict,
                "conclusion": render(theorem.conclusion),
                "gains": gains,
                "constants": ", ".join(theorem.constants),
                "quantities": quantities,
                "assumptions": assumptions,
                "conditions": conditions,
                "reading": list(theorem.reading),
                "readings": t.reading_text(),
                "reading_notes": [
                    {"name": name, "notes": list(notes)} for name, notes in theorem.readings.items()
                ],
                "region": _region_view(check, t.id, index, tuned),
            }
        )
    return views


def tuning_view(case: Case, theorem: str, check: CheckReport) -> dict[str, Any]:
    """Gains tuned for one theorem of the case, side by side with the case's, and the re-check."""
    from verify.tune import TuningOptions, tune

    # the check certified them already (the theorem's and the case's, e.g. sup_qd); tuned for
    # the check's reading of record
    reading = next(t.theorem.read_as for t in check.theorems if t.id == theorem)
    options = TuningOptions(tol=check.tol, reading=reading)
    result = tune(case, theorem, options, constants=dict(check.constants))
    rows = []
    for name in result.tuned:
        given = case.gains.get(name)
        rows.append(
            {
                "name": name,
                "given": gain_text(given) if given is not None else "(not given)",
                "tuned": gain_text(result.gains[name]),
            }
        )
    conditions = [
        {
            "id": c.id,
            "lhs": num(c.lhs),
            "relation": c.relation,
            "rhs": num(c.rhs),
            "margin": num(c.margin),
            "verdict": c.verdict,
        }
        for c in result.conditions
    ]
    return {
        "theorem": theorem,
        "objective": result.objective,
        "status": result.status,
        "verified": result.verified,
        "gains": rows,
        "conditions": conditions,
        "conflicts": list(result.conflicts),
        "failing_assumptions": [
            f"{a} {verdict}: {why}" for a, verdict, why in result.failing_assumptions
        ],
        "notes": list(result.notes),
        "seconds": f"{result.seconds:.3f}",
        "json": result.to_json(),
    }
