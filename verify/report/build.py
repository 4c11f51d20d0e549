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
(:func:`~verify.report.cached.cached_equation`), and so are the simulation
figures, by the hash of the result they draw
(:func:`~verify.report.cached.cached_figures`; SVG only, with their text as
text: :func:`~verify.report.cached.svg_document`), the region figures by the
hash of the map (:func:`~verify.report.cached.cached_region_figure`) and the
property checks of a model file
(:func:`~verify.report.cached.cached_properties`); the property residuals are a short table,
their full text an appendix shown on screen only.  The check's constants
are handed to the advice, the tuning and the region maps, none of which
certifies anything again.  The simulations, which need the case alone, run
in a forked process beside the check and the drawing where a second core is
free (:mod:`verify.report.simulation_process`).
"""

from __future__ import annotations

import contextlib
import functools
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import jinja2
from markupsafe import Markup

from verify.case import Case, load_case
from verify.check import CheckReport, check_case
from verify.errors import ArgumentError
from verify.progress import Progress
from verify.properties import PropertyReport
from verify.report import sections, simulation_section
from verify.report.advice import advise
from verify.report.cached import cached_equation, cached_properties
from verify.report.equations import MathRenderer
from verify.report.formatting import num
from verify.report.simulation_process import SimulationProcess, start_simulation
from verify.theorems import PRINTED

if TYPE_CHECKING:
    from verify.simulate import SimulationResult

__all__ = ["Report", "build_report"]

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


def _checked(
    case: Case,
    check: CheckReport | None,
    properties: PropertyReport | None,
    properties_cached: bool,
    tol: float,
    progress: Progress,
    reading: str,
) -> tuple[CheckReport, PropertyReport, bool]:
    """The check and the property checks of the case: those given (of this case), else made.

    Raises
    ------
    ArgumentError
        When ``check`` or ``properties`` belong to another case or model.
    """
    if check is None:
        progress.stage(f"{case.name}: check")
        check = check_case(case, tol=tol, progress=progress, reading=reading)
    elif check.case is not case:
        raise ArgumentError("check", "was computed for another case")
    if properties is None:
        progress.stage(f"{case.name}: property checks of {case.model.name}")
        properties, properties_cached = cached_properties(case.model)
    elif properties.model != case.model.name:
        raise ArgumentError("properties", "were computed for another model")
    return check, properties, properties_cached


def _simulated(
    simulating: SimulationProcess | None, simulate: bool | None, printing: bool, progress: Progress
) -> tuple[list[SimulationResult], list[str], list[dict[str, Any]] | None, str]:
    """The simulations' results, the theorems skipped, their views and the provenance's line."""
    if simulating is None:
        if simulate is None:
            return [], [], None, "not run (the case has no [simulation] table)"
        return [], [], None, "not run (switched off: --no-simulate)"
    _prepare(printing)
    simulations, skipped, views = simulating.result(progress)
    return (
        simulations,
        skipped,
        views,
        f"run for {', '.join(r.scheme for r in simulations) or 'no scheme'}",
    )


def _stylesheet() -> Markup:
    return Markup(_ENV.loader.get_source(_ENV, "report.css")[0])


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
    reading: str = PRINTED,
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
        (:func:`~verify.report.cached.cached_properties`), as the report then says.
    parallel : bool, optional
        Simulate in a forked process beside the check and the drawing (True),
        or here, one after the other (False); default: when this process may
        use two cores and is not a pool's worker
        (:func:`verify.report.simulation_process.start_simulation`).
        The report is the same either way.
    printing : bool
        The caller will print the report's PDF (:func:`verify.report.write_pdf`):
        WeasyPrint is imported while the simulations finish, rather than after.
    reading : str
        The reading of record when ``check`` is computed here
        (:data:`verify.theorems.READINGS`, the printed one by default); the tuning and the
        region maps follow the check's.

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
    simulating = (
        start_simulation(functools.partial(simulation_section.simulations, case), parallel)
        if run
        else None
    )
    try:
        check, properties, properties_cached = _checked(
            case, check, properties, properties_cached, tol, progress, reading
        )
        if tune:
            progress.stage(f"{case.name}: tune {tune}")
        tuning = sections.tuning_view(case, tune, check) if tune else None
        progress.stage(f"{case.name}: draw the equations and figures")
        math_renderer = MathRenderer(render=cached_equation)
        advice = advise(check)
        model_view = sections.model_view(case, math_renderer)
        properties_view = sections.properties_view(properties, math_renderer)
        theorem_views = sections.theorem_views(check, math_renderer, tuning)
        simulations, skipped, simulation_views, simulated = _simulated(
            simulating, simulate, printing, progress
        )
        summary = sections.summary(check, advice)
        provenance = sections.provenance(case, command, simulated)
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
                "tol": num(check.tol),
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
            "constants": sections.constants_view(check),
            "constants_source": sections.source_note(check),
            "audit": [
                {
                    "name": a.name,
                    "reported": num(a.reported),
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
