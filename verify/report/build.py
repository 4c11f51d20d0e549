"""Assemble a report: check the case, gather provenance, render the one HTML document.

:func:`build_report` runs the checks (or takes results already computed),
turns them into the context of the Jinja2 template ``templates/report.html.j2``
shipped inside the package, and returns a :class:`Report` holding the HTML
and the same content as plain data.  The HTML is self-contained: the
stylesheet is inlined, every equation and figure is an inline SVG drawn by
matplotlib, and nothing refers to a file or a network address, so the page
opens offline and WeasyPrint prints it to the PDF (each picture handed over
as an image of the same SVG: :func:`verify.report.write.printable_html`).

What a report costs, and what is done about it (``benchmarks/bench_report.py``):
the constants come from the constants cache (:mod:`verify.bounds.cached`);
the equations are drawn once per user and kept in the user's cache
(:func:`cached_equation`), and so are the simulation figures, by the hash of
the result they draw (:func:`cached_figures`; SVG only, with their text as
text: :func:`svg_document`), the region figures by the hash of the map
(:func:`cached_region_figure`) and the property checks of a model file
(:func:`cached_properties`); the property residuals are a short table,
their full text an appendix shown on screen only.  The check's constants
are handed to the advice, the tuning and the region maps, none of which
certifies anything again.  The simulations, which need the case alone, run
in a forked process beside the check and the drawing where a second core is
free (:mod:`verify.report.aside`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import functools
import hashlib
import importlib.metadata
import io
import json
import os
import platform
import re
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import jinja2
import numpy as np
from markupsafe import Markup

from verify.case import Case, load_case
from verify.check import CheckReport, check_case
from verify.errors import ArgumentError, InputError
from verify.model.files import file_sha256
from verify.progress import Progress
from verify.properties import (
    PropertyReport,
    PropertyResult,
    ResidualEntry,
    check_properties,
)
from verify.properties import fingerprint as properties_fingerprint
from verify.report.advice import Advice, advise
from verify.report.aside import aside
from verify.report.equations import MATH_SIZE, MathRenderer, expression_latex, render_svg
from verify.report.svg import inline_svg
from verify.tables import number

if TYPE_CHECKING:
    from verify.model.symbolic import RobotModel
    from verify.region import RegionMap
    from verify.simulate import SimulationResult

__all__ = ["Report", "build_report"]

TOOLKIT = "verify"

_ENV = jinja2.Environment(
    loader=jinja2.PackageLoader("verify.report", "templates"),
    autoescape=jinja2.select_autoescape(["html", "j2"], default_for_string=True),
    undefined=jinja2.StrictUndefined,
    trim_blocks=True,
    lstrip_blocks=True,
)


@dataclass(frozen=True)
class Report:
    """A built report: the HTML document and the data it shows.

    Attributes
    ----------
    case : Case
    html : str
        The self-contained HTML document (also the source of the PDF).
    data : dict
        The report's content as JSON types: ``case``, ``summary`` (verdicts,
        tightest margins and the advice), ``provenance``, ``check``
        (:meth:`CheckReport.to_json`), ``properties``, ``simulation`` (a list
        of :meth:`SimulationResult.to_json`, or None when not simulated) and
        ``simulation_skipped`` (the theorems the simulator could not run, why).
    check : CheckReport
    properties : PropertyReport
    simulations : tuple of SimulationResult
    seconds : float
        Wall-clock time of :func:`build_report`, checks included.
    """

    case: Case
    html: str
    data: dict[str, Any]
    check: CheckReport
    properties: PropertyReport
    simulations: tuple[SimulationResult, ...]
    seconds: float


# -- equations, drawn once per user ------------------------------------------------

EQUATION_FOLDER = "equations"
"""Subfolder of the user's cache (:func:`verify.cache.cache_dir`) keeping drawn equations."""


@functools.cache
def _renderer_fingerprint() -> str:
    """What a drawing depends on besides its LaTeX: the drawing code and matplotlib's version."""
    import matplotlib

    from verify.cache import source_digest
    from verify.report import equations

    return source_digest([Path(equations.__file__)], matplotlib.__version__)


def cached_value(folder: str, parts: dict[str, Any], draw: Callable[[], Any]) -> Any:
    """``draw()``'s JSON-typed result, kept in the user's cache under the hash of ``parts``.

    Each entry is named by the SHA-256 of ``parts`` (everything the drawing
    depends on), with its digest recorded beside it and compared before it is
    read, and is stored only when it reads back equal
    (:func:`verify.cache.stored_value`); a missing or mismatching entry is
    drawn again and rewritten.  With the cache off (``--no-cache``,
    ``VERIFY_NO_CACHE=1``) nothing is read or written.
    """
    from verify.cache import stored_value

    # as JSON reads it back (tuples become lists), so that a stored value compares equal
    return stored_value(folder, parts, lambda: json.loads(json.dumps(draw())), _same, _same)


def _same(value: Any) -> Any:
    return value


def cached_equation(latex: str, size: float = MATH_SIZE) -> tuple[str, float]:
    """:func:`verify.report.equations.render_svg`, kept in the user's cache between runs.

    mathtext parses each formula with pyparsing, a tenth of a second for a
    PUMA inertia entry, and a report draws the same formulas every time.
    Each drawing is an entry named by the SHA-256 of the LaTeX, the size and
    :func:`_renderer_fingerprint` (:func:`cached_value`).

    Parameters
    ----------
    latex : str
    size : float

    Returns
    -------
    (svg, depth)
        As :func:`render_svg`.
    """
    parts = {"latex": latex, "size": float(size), "renderer": _renderer_fingerprint()}
    svg, depth = cached_value(EQUATION_FOLDER, parts, lambda: list(render_svg(latex, size)))
    return svg, float(depth)


FIGURE_FOLDER = "figures"
"""Subfolder of the user's cache keeping the drawn simulation figures."""


@functools.cache
def _drawing_fingerprint(drawing: str) -> str:
    """What a figure depends on besides what it draws: the drawing code (the source file
    ``drawing``), the SVG writer and matplotlib's version."""
    import matplotlib

    from verify.cache import source_digest

    return source_digest([Path(drawing), Path(__file__)], matplotlib.__version__)


def _result_digest(result: SimulationResult) -> str:
    """SHA-256 of everything of a simulation result a figure may show (not its seconds)."""
    digest = hashlib.sha256()
    parts = result.to_json()
    parts.pop("seconds", None)
    head = {"json": parts, "title": result.title, "joints": list(result.joints)}
    digest.update(json.dumps(head, sort_keys=True, default=str).encode())
    digest.update(np.ascontiguousarray(result.times, dtype=float).tobytes())
    for trial in result.trials:
        digest.update(f"trial {trial.k}".encode())
        for name in sorted(trial.signals):
            array = np.ascontiguousarray(trial.signals[name], dtype=float)
            digest.update(f"{name} {array.shape}".encode() + array.tobytes())
    return digest.hexdigest()


def cached_figures(result: SimulationResult) -> list[tuple[str, str]]:
    """The simulation's figures as SVG documents, ``(name, svg)`` in plot's order, kept in the
    user's cache between runs (:func:`cached_value`, keyed by :func:`_result_digest`).

    matplotlib takes seconds to draw and write a report's figures, and a
    simulation gives the same numbers every time its inputs are the same.
    """
    from verify.simulate import plots

    def draw() -> list[list[str]]:
        return [[n, svg_document(f).decode()] for n, f in plots.figures(result).items()]

    parts = {"result": _result_digest(result), "renderer": _drawing_fingerprint(plots.__file__)}
    return [(name, svg) for name, svg in cached_value(FIGURE_FOLDER, parts, draw)]


def cached_region_figure(region: RegionMap) -> str:
    """:func:`verify.region.plot_region` as an SVG document (:func:`svg_document`), kept in the
    user's cache by the hash of the map's JSON (what it draws; not its seconds) and of the
    drawing code: a report draws its theorems' maps again each time, half a second for
    sadegh-scara's four."""
    from verify import region as regions

    data = region.to_json()
    data.pop("seconds")
    drawn = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    parts = {"region": drawn, "renderer": _drawing_fingerprint(regions.__file__)}
    return cached_value(
        FIGURE_FOLDER, parts, lambda: svg_document(regions.plot_region(region)).decode()
    )


def svg_document(figure) -> bytes:
    """A matplotlib figure as an SVG document with its text kept as text.

    With ``svg.fonttype: none`` a label is one ``<text>`` element set in the
    page's fonts (DejaVu Sans, matplotlib's default, or the reader's sans-serif)
    instead of one outline per glyph: WeasyPrint lays out and paints a
    figure several times faster, and the text stays selectable.  The
    equations keep their outlines: mathtext's STIX fonts are not installed
    system-wide, and the formulas must look the same everywhere.
    """
    import matplotlib

    from verify.simulate.plots import SAVE_OPTIONS

    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": TOOLKIT}):
        figure.savefig(buffer, format="svg", metadata={"Date": None}, **SAVE_OPTIONS)
    return buffer.getvalue()


PROPERTY_FOLDER = "properties"
"""Subfolder of the user's cache keeping the property checks of model files."""


def cached_properties(model: RobotModel) -> tuple[PropertyReport, bool]:
    """:func:`verify.properties.check_properties` of a model file, kept in the user's cache.

    sympy takes seconds to decide a model's identities (the regressor alone
    is 3 s for the planar arm), and they depend on the model file alone: an
    entry is named by the file's SHA-256, its name, the sampling and
    :func:`verify.properties.fingerprint` (:func:`cached_value`).  A model built in code
    (no file) or from a URDF graph is checked every time.

    Returns
    -------
    (PropertyReport, bool)
        The checks and whether they were read from the cache.
    """
    samples, seed = 2000, 0  # check_properties' defaults, which a report uses
    if model.path is None or model.dynamics is not None:
        return check_properties(model, samples=samples, seed=seed), False
    computed = []

    def check() -> dict[str, Any]:
        computed.append(True)
        report = check_properties(model, samples=samples, seed=seed)
        return {pid: dataclasses.asdict(r) for pid, r in report.properties.items()}

    parts = {
        "model": model.name,
        "file": file_sha256(Path(model.path)),
        "samples": samples,
        "seed": seed,
        "code": properties_fingerprint(),
    }
    stored = cached_value(PROPERTY_FOLDER, parts, check)
    results = {}
    for pid, fields in stored.items():
        largest = tuple(
            ResidualEntry(**{**e, "terms": tuple(e["terms"])}) for e in fields["largest"]
        )
        results[pid] = PropertyResult(**{**fields, "largest": largest})
    return PropertyReport(model.name, results, samples, seed), not computed


# -- formatting -----------------------------------------------------------------


_num = number  # a number as the report prints it, as the notebook tables do


def _interval(lo: float, hi: float) -> str:
    """``[lo, hi]``, or one number when the ends agree to the digits printed."""
    low, high = _num(lo), _num(hi)
    return low if low == high else f"[{low}, {high}]"


def _gain_text(value: np.ndarray) -> str:
    """A gain as written in the case: scalar (times I), diagonal list, or rows."""
    if value.ndim == 0:
        return _num(float(value))
    if value.ndim == 1:
        return "diag(" + ", ".join(_num(v) for v in value) + ")"
    return "[" + "; ".join(", ".join(_num(v) for v in row) for row in value) + "]"


# -- provenance -------------------------------------------------------------------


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


def _provenance(case: Case, command: str | None, simulated: str) -> dict[str, Any]:
    model = case.model
    files = [{"role": "case", "path": str(case.path), "sha256": case.sha256}]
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


# -- sections ---------------------------------------------------------------------


def _summary(check: CheckReport, advice: list[Advice]) -> dict[str, Any]:
    theorems = []
    for t in check.theorems:
        tight = t.tightest
        theorems.append(
            {
                "id": t.id,
                "title": t.theorem.title,
                "verdict": t.verdict,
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
        {"theorem": t.id, "id": a.id, "verdict": a.verdict, "detail": a.detail}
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


def _model_view(case: Case, render: MathRenderer) -> dict[str, Any]:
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
        envelope.append(("joints", ", ".join(_interval(*b) for b in env.joints)))
    if env.velocity is not None:
        envelope.append(("velocity", ", ".join(_interval(*b) for b in env.velocity)))
    if env.velocity_margin is not None:
        envelope.append(("velocity margin", _num(env.velocity_margin)))
    envelope.append(("parameters", env.parameters))
    disturbance = [
        (
            label,
            value if isinstance(value, str) else ", ".join(_num(v) for v in np.atleast_1d(value)),
        )
        for label, value in case.disturbance.rows()
    ]
    initial = [("policy", case.initial_policy)]
    if case.initial_q is not None:
        initial.append(("q(0)", ", ".join(_num(v) for v in case.initial_q)))
    if case.initial_qd is not None:
        initial.append(("qdot(0)", ", ".join(_num(v) for v in case.initial_qd)))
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
                "range": _interval(j.lower, j.upper),
            }
            for j in model.joints
        ],
        "parameters": [
            {
                "name": p.name,
                "nominal": _num(float(p.nominal)),
                "interval": _interval(float(p.lower), float(p.upper)),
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
        ("gains", "; ".join(f"{k} = {_gain_text(v)}" for k, v in case.gains.items())),
        ("horizon", f"T = {_num(case.trajectory.T)} s"),
    ]
    facts += [(f"envelope: {k}", v) for k, v in envelope]
    facts += [(f"disturbance: {k}", v) for k, v in disturbance]
    facts += [(f"initial: {k}", v) for k, v in initial]
    if case.reported:
        facts.append(("reported", "; ".join(f"{k} = {_num(v)}" for k, v in case.reported.items())))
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


def _properties_view(properties: PropertyReport, render: MathRenderer) -> list[dict[str, Any]]:
    rows = []
    for pid, p in properties.properties.items():
        verdict = {True: "holds", False: "fails", None: "n/a"}[p.holds]
        largest = []
        for entry in p.largest[:RESIDUAL_ENTRIES]:
            lines, more = _residual_lines(entry.terms)
            largest.append(
                {
                    "label": entry.label,
                    "lines": [render(line) for line in lines],
                    "more": more,
                    "magnitude": _num(entry.magnitude),
                    "witness": ", ".join(f"{k} = {_num(v, 4)}" for k, v in entry.witness.items()),
                }
            )
        rows.append(
            {
                "id": pid,
                "verdict": verdict,
                "method": "exact" if p.exact else "sampled",
                "max_residual": _num(p.max_residual),
                "detail": p.detail,
                "residual": sorted(p.residual.items()),
                "largest": largest,
                "entries": len(p.residual),
            }
        )
    return rows


def _constants_view(check: CheckReport) -> list[dict[str, Any]]:
    return [
        {
            "name": name,
            "interval": f"[{_num(b.lower)}, {_num(b.upper)}]",
            "estimate": _num(b.estimate),
            "gap": _num(b.gap, 3),
            "witness": ", ".join(f"{k} = {_num(v)}" for k, v in b.witness.items()),
            "method": b.method,
            "seconds": f"{b.seconds:.3f}",
            "stopped_by": b.stopped_by,
            "source": b.source,
        }
        for name, b in check.constants.items()
    ]


def _source_note(check: CheckReport) -> str:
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

    From the constants and the assumption verdicts the check certified (nothing
    is recomputed: the assumptions do not depend on the gains); a map the region
    stage refuses is named with the reason instead.
    """
    from verify.region import region_map

    decided = {r.id: r.verdict for t in check.theorems if t.id == theorem for r in t.assumptions}
    try:
        region = region_map(
            check.case,
            theorem,
            check.constants,
            size=REGION_SIZE,
            tuned=tuned,
            assumptions=decided or None,
        )
    except InputError as exc:
        return {"svg": None, "reason": exc.reason}
    label = f"certified region of {theorem} over {region.x.gain} and {region.y.gain}"
    svg = inline_svg(cached_region_figure(region), f"r{index}-", label=label)
    counts = {
        w: int((region.verdict == c).sum())
        for w, c in (("holds", 1), ("undecided", 0), ("fails", -1))
    }
    return {
        "svg": Markup(svg.replace("<svg ", '<svg class="figure" ', 1)),
        "reason": None,
        "x": region.x.gain,
        "y": region.y.gain,
        "cells": f"{REGION_SIZE} x {REGION_SIZE}",
        "counts": counts,
        "ties": list(region.ties),
        "exact_cells": region.exact_cells,
        "seconds": f"{region.seconds:.2f}",
    }


def _theorem_views(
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
                    "value": _gain_text(value) if value is not None else "-",
                }
            )
        quantities = [
            {
                "id": quantity.id,
                "math": render(quantity.latex),
                "source": quantity.source,
                "interval": _interval(t.quantities[quantity.id].lo, t.quantities[quantity.id].hi),
                "estimate": _num(t.quantities[quantity.id].est),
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
                    "lhs": _interval(c.lhs.lo, c.lhs.hi),
                    "rhs": _interval(c.rhs.lo, c.rhs.hi),
                    "margin": _interval(c.margin.lo, c.margin.hi),
                    "relative": _num(c.to_json()["relative_margin"]),
                    "verdict": c.verdict,
                    "tight": c.tight,
                    "note": c.note,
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
                "region": _region_view(check, t.id, index, tuned),
            }
        )
    return views


# -- simulation -------------------------------------------------------------------


def _simulations(
    case: Case, progress: Progress
) -> tuple[list[SimulationResult], list[str], list[dict[str, Any]]]:
    """Simulate every theorem of the case: the results, the reasons for those the simulator
    cannot run, and the results' views in the report (figures drawn)."""
    # imported here: the simulation stage (CasADi, a C compiler) is only needed with --simulate
    from verify.simulate import simulate

    results, skipped = [], []
    for theorem in case.theorems:
        progress.stage(f"{case.name}: simulate {theorem}")
        try:
            results.append(simulate(case, scheme=theorem, progress=progress.trials))
        except InputError as exc:
            skipped.append(f"{theorem}: {exc.reason}")
    return results, skipped, [_simulation_view(r, i) for i, r in enumerate(results)]


def _prepare(printing: bool) -> None:
    """Import what follows the simulations, while they finish in their own process.

    The PDF imports WeasyPrint (Pango: about 0.65 s); this process has
    nothing else to do meanwhile.  (Not before the fork: the child needs
    none of it.)
    """
    # without Pango the import fails: write_pdf says so, after the HTML is written
    if printing:
        with contextlib.suppress(ImportError, OSError):
            import weasyprint  # noqa: F401


def _figures(result: SimulationResult, index: int) -> list[dict[str, Any]]:
    figures = []
    # in plot's order: the trials first, then the sequences over the trials
    for n, (name, document) in enumerate(cached_figures(result)):
        label = f"{result.title}: {name.replace('-', ' ')}"
        svg = inline_svg(document, f"f{index}-{n}-", label=label)
        figures.append(
            {"name": name, "svg": Markup(svg.replace("<svg ", '<svg class="figure" ', 1))}
        )
    return figures


def _span(values: list[int]) -> str:
    """``"4"``, ``"1 to 8"``, or ``"-"`` for no values."""
    if not values:
        return "-"
    low, high = min(values), max(values)
    return str(low) if low == high else f"{low} to {high}"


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
                "error": ", ".join(_num(v) for v in t.error_sup),
                "velocity_error": ", ".join(_num(v) for v in t.velocity_error_sup),
                "lyapunov": _num(t.lyapunov),
                "tolerance": _num(tolerances[i]) if i < len(tolerances) else "-",
                "rise": "" if rise is None else _num(rise["rise"]),
                "significant": bool(rise and rise.get("significant")),
            }
        )
    substeps = integ.get("substeps") or []
    integrator = [
        ("method", str(integ.get("method"))),
        ("step", f"{_num(integ.get('step'))} s"),
        ("substeps per step", _span(substeps)),
        (
            "sign smoothed",
            f"saturation of width eps = {_num(integ['eps'])}: {', '.join(integ['smoothed'])}"
            if integ.get("eps") is not None
            else "no sign term smoothed",
        ),
        ("half-step deviation (state)", _num(integ.get("half_step_deviation"))),
        (
            "CVODES check",
            f"trials {', '.join(str(k) for k in integ.get('cvodes_trials') or []) or 'none'}, "
            f"tolerance {_num(integ.get('cvodes_tolerance'))}",
        ),
        ("CVODES method", str(integ.get("cvodes_method") or "not run")),
        ("CVODES deviation (state)", _num(integ.get("cvodes_deviation"))),
        ("CVODES deviation (positions)", _num(integ.get("cvodes_position_deviation"))),
        ("CVODES deviation (Lyapunov-like value)", _num(integ.get("cvodes_lyapunov_deviation"))),
        ("largest per-trial tolerance of the verdict", _num(integ.get("tolerance"))),
    ]
    if integ.get("cvodes_error"):
        integrator.append(("CVODES error", str(integ["cvodes_error"])))
    constants = result.settings.get("constants", {})
    if constants:
        integrator.append(
            (
                "model constants of the Lyapunov-like value",
                ", ".join(f"{k} = {_num(v)}" for k, v in constants.items()),
            )
        )
    if result.lyapunov_nonincreasing:
        verdict = "non-increasing"
        detail = (
            "every rise of the sequence stays within the integration tolerance of its trials"
            if result.increases
            else "the sequence never rose"
        )
    else:
        verdict = "increasing"
        detail = f"largest rise {_num(result.max_increase)} exceeds the integration tolerance"
    return {
        "scheme": result.scheme,
        "equations": result.equations,
        "joints": ", ".join(result.joints),
        "completed": len(result.trials),
        "requested": result.requested,
        "diverged": None
        if result.diverged is None
        else f"trial {result.diverged.trial} at t = {_num(result.diverged.time)} s: "
        f"{result.diverged.reason}",
        "verdict": verdict,
        "detail": detail,
        "max_increase": _num(result.max_increase),
        "trials": trials,
        "integrator": integrator,
        "seconds": f"{result.seconds:.1f}",
        "figures": _figures(result, index),
    }


# -- the report ---------------------------------------------------------------------


def _stylesheet() -> Markup:
    return Markup(_ENV.loader.get_source(_ENV, "report.css")[0])


def _tuning_view(case: Case, theorem: str, check: CheckReport) -> dict[str, Any]:
    """Gains tuned for one theorem of the case, side by side with the case's, and the re-check."""
    from verify.tune import tune

    # the check certified them already (the theorem's and the case's, e.g. sup_qd)
    result = tune(case, theorem, tol=check.tol, constants=dict(check.constants))
    rows = []
    for name in result.tuned:
        given = case.gains.get(name)
        rows.append(
            {
                "name": name,
                "given": _gain_text(given) if given is not None else "(not given)",
                "tuned": _gain_text(result.gains[name]),
            }
        )
    conditions = [
        {
            "id": c.id,
            "lhs": _num(c.lhs),
            "relation": c.relation,
            "rhs": _num(c.rhs),
            "margin": _num(c.margin),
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
        "failing_assumptions": [f"{a}: {why}" for a, why in result.failing_assumptions],
        "notes": list(result.notes),
        "seconds": f"{result.seconds:.3f}",
        "json": result.to_json(),
    }


def _gain_text(value) -> str:
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return _num(float(array))
    if array.ndim == 2 and np.count_nonzero(array - np.diag(np.diag(array))) == 0:
        array = np.diag(array)
    return "[" + ", ".join(_gain_text(v) for v in array) + "]"


def build_report(
    case: Case | str | os.PathLike[str],
    *,
    simulate: bool | None = None,
    tune: str | None = None,
    command: str | None = None,
    check: CheckReport | None = None,
    properties: PropertyReport | None = None,
    tol: float = 1e-3,
    progress: Progress | None = None,
    properties_cached: bool = False,
    parallel: bool | None = None,
    printing: bool = False,
) -> Report:
    """Check a case and build its report.

    Parameters
    ----------
    case : Case, or a bundled case name or case file path
    simulate : bool, optional
        Simulate the case's schemes and show the figures; default: when the
        case has a ``[simulation]`` table.
    tune : str, optional
        A theorem of the case to tune the gains for (:func:`verify.tune.tune`,
        its default objective: the nearest certified gains); the tuned gains are
        shown beside the case's with the re-check of every condition.
    command : str, optional
        The command line to record; default the running process's arguments.
    check : CheckReport, optional
        Results of :func:`verify.check.check_case` for ``case``, to reuse.
    properties : PropertyReport, optional
        Results of :func:`verify.properties.check_properties` for the case's
        model, to reuse.
    tol : float
        Relative gap of the constants when ``check`` is computed here.
    progress : verify.progress.Progress, optional
        Where the stages (check, properties, each simulation, tuning,
        drawing) and the bars of the constants and trials are shown.
    properties_cached : bool
        Whether the given ``properties`` were read from the cache
        (:func:`cached_properties`), as the report then says.
    parallel : bool, optional
        Simulate in a forked process beside the check and the drawing (True),
        or here, one after the other (False); default: when this process may
        use two cores and is not a pool's worker (:func:`verify.report.aside.aside`).
        The report is the same either way.
    printing : bool
        The caller will print the report's PDF (:func:`verify.report.write_pdf`):
        WeasyPrint is imported while the simulations finish, rather than after.

    Returns
    -------
    Report

    Raises
    ------
    InputError
        For a case the checks cannot take.  A theorem the simulator cannot
        run raises nothing: the report says why it was not simulated.
    ArgumentError
        When ``check`` or ``properties`` belong to another case or model.
    """
    start = time.perf_counter()
    progress = Progress(quiet=True) if progress is None else progress
    if not isinstance(case, Case):
        case = load_case(case)
    run = bool(case.simulation) if simulate is None else simulate
    if run:
        # imported here (CasADi, matplotlib: 0.5 s), before the simulations may be forked: the
        # child has it without importing it again, and this process needs it to unpickle their
        # results, which would otherwise import it while the child computes
        import verify.simulate  # noqa: F401
    # the simulations need the case alone: started first, beside the rest where they may be
    simulating = aside(functools.partial(_simulations, case), parallel) if run else None
    try:
        if check is None:
            progress.stage(f"{case.name}: check")
            check = check_case(case, tol=tol, progress=progress)
        elif check.case is not case:
            raise ArgumentError("check", "was computed for another case")
        if properties is None:
            progress.stage(f"{case.name}: property checks of {case.model.name}")
            properties, properties_cached = cached_properties(case.model)
        elif properties.model != case.model.name:
            raise ArgumentError("properties", "were computed for another model")
        if tune:
            progress.stage(f"{case.name}: tune {tune}")
        tuning = _tuning_view(case, tune, check) if tune else None
        progress.stage(f"{case.name}: draw the equations and figures")
        math_renderer = MathRenderer(render=cached_equation)
        advice = advise(check)
        model_view = _model_view(case, math_renderer)
        properties_view = _properties_view(properties, math_renderer)
        theorem_views = _theorem_views(check, math_renderer, tuning)
        if simulating is None:
            simulated = (
                "not run (the case has no [simulation] table)"
                if simulate is None
                else "not run (switched off: --no-simulate)"
            )
            simulations, skipped, simulation_views = [], [], None
        else:
            _prepare(printing)
            simulations, skipped, simulation_views = simulating.result(progress)
            simulated = f"run for {', '.join(r.scheme for r in simulations) or 'no scheme'}"
        summary = _summary(check, advice)
        provenance = _provenance(case, command, simulated)
        context = {
            "title": case.title,
            "case_name": case.name,
            "stylesheet": _stylesheet(),
            "summary": summary,
            "provenance": provenance,
            "dependencies": ", ".join(
                f"{v['name']} {v['version']}" for v in provenance["versions"][1:]
            ),
            "check": {
                "tol": _num(check.tol),
                "seconds": f"{check.seconds:.2f}",
                "assumptions_made": list(check.assumptions_made),
            },
            "model": model_view,
            "properties": properties_view,
            "property_sampling": f"{properties.samples} samples, seed {properties.seed}"
            + (
                " (read from the cache: checked by an earlier run of the same code on the same "
                "model file)"
                if properties_cached
                else ""
            ),
            "constants": _constants_view(check),
            "constants_source": _source_note(check),
            "audit": [
                {
                    "name": a.name,
                    "reported": _num(a.reported),
                    "kind": a.kind,
                    "verdict": a.verdict,
                    "detail": a.detail,
                }
                for a in check.audit
            ],
            "theorems": theorem_views,
            "simulations": simulation_views,
            "simulation_skipped": skipped,
            "tuning": tuning,
        }
        html = _ENV.get_template("report.html.j2").render(context)
        data = {
            "case": case.name,
            "disturbance": case.disturbance.to_json(),
            "summary": summary,
            "provenance": provenance,
            "check": check.to_json(),
            "properties": properties.to_json(),
            "simulation": [r.to_json() for r in simulations] if simulating is not None else None,
            "simulation_skipped": skipped,
            "tuning": tuning["json"] if tuning else None,
        }
        return Report(
            case=case,
            html=html,
            data=data,
            check=check,
            properties=properties,
            simulations=tuple(simulations),
            seconds=time.perf_counter() - start,
        )
    finally:
        if simulating is not None:
            simulating.close()
