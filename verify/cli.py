"""Command-line interface: a thin layer over the Python API.

Every subcommand loads its inputs with the API, calls one API function and
prints the result object either as a table or as JSON.  Input errors
(:class:`verify.errors.InputError`) become one line on stderr and exit
code 2; ``--debug`` shows the traceback instead.  So do an output that
cannot be written (checked before the work starts), an operating-system
error on a file no caller named, and running out of memory; Ctrl-C exits
with 130 and one line.  Everything heavy is imported inside the
subcommands, so that an interrupt almost always arrives inside
:func:`main`'s handlers.  ``--max-memory`` sets the limit of
:mod:`verify.resources` for the run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from verify.errors import ARGUMENTS, COMMAND_LINE, ArgumentError, InputError, VerifyError
from verify.resources import format_bytes, memory_limit, parse_bytes, set_memory_limit

__all__ = ["main"]


def _cmd_models(args: argparse.Namespace) -> int:
    from verify.case import bundled_cases, load_case
    from verify.model import bundled_models, load_model

    rows = []
    for name, path in bundled_models().items():
        model = load_model(path)
        rows.append((name, str(model.n), model.form, model.title))
    print(_table(("model", "joints", "form", "title"), rows))
    rows = []
    for name, path in bundled_cases().items():
        case = load_case(path)
        rows.append((name, case.model.name, ", ".join(case.theorems), case.title))
    print()
    print(_table(("case", "model", "theorems", "title"), rows))
    return 0


def _cmd_theorems(args: argparse.Namespace) -> int:
    from verify.textmath import to_unicode
    from verify.theorems import catalogue

    if args.json:
        data = [
            {
                "id": t.id,
                "title": t.title,
                "paper": t.paper,
                "source": t.source,
                "law": t.law,
                "assumptions": [
                    {"id": a.id, "source": a.source, "latex": a.latex} for a in t.assumptions
                ],
                "conditions": [
                    {"id": c.id, "source": c.source, "latex": c.latex, "relation": c.relation}
                    for c in t.all_conditions
                ],
                "conclusion": t.conclusion,
            }
            for t in catalogue()
        ]
        print(json.dumps(data, indent=2))
        return 0
    for theorem in catalogue():
        print(f"{theorem.id}: {theorem.title}")
        print(f"  {theorem.paper}; {theorem.source}; law {theorem.law}")
        for a in theorem.assumptions:
            print(f"  assumption {a.id} ({a.source}): {to_unicode(a.latex)}")
        for c in theorem.all_conditions:
            print(f"  condition {c.id} ({c.source}): {to_unicode(c.latex)}")
        print(f"  then: {to_unicode(theorem.conclusion)}")
    return 0


def _progress(args: argparse.Namespace):
    """The command's progress on stderr (:mod:`verify.progress`), silent with ``--quiet``."""
    from verify.progress import Progress

    return Progress(quiet=getattr(args, "quiet", False))


def _theorem_constants(case, theorem_id: str, tol: float, progress):
    """The certified constants one theorem of the case uses, with their progress shown."""
    from verify.check import case_constants
    from verify.theorems import get_theorem

    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    return case_constants(case, set(theorem.constants), tol=_tolerance(tol), progress=progress)[0]


def _note_shadowed(name: str, used: Path) -> None:
    """Say which file was used when a bare name is both bundled and a file or folder here."""
    from verify.model.files import spelled_as_path

    if spelled_as_path(name) or not os.path.lexists(name):
        return
    if Path(name).absolute() != used.absolute():
        print(
            f"verify: note: using the bundled {used} for {name!r}; write ./{name} for the "
            "one in this folder",
            file=sys.stderr,
        )


def _model(name: str):
    from verify.model import load_model
    from verify.model.files import resolve_path

    path = resolve_path(name)
    _note_shadowed(name, path)
    return load_model(path)


def _case(name: str):
    from verify.case import load_case, resolve_case

    path = resolve_case(name)
    _note_shadowed(name, path)
    return load_case(path)


def _load_model_or_case(name: str):
    """A case when ``name`` is one, else a model; returns (model, case or None)."""
    from verify.case import bundled_cases
    from verify.model.files import read_toml, resolve_path, spelled_as_path

    if not spelled_as_path(name) and name in bundled_cases():
        case = _case(name)
        return case.model, case
    path = resolve_path(name)
    _note_shadowed(name, path)
    if path.suffix.lower() != ".urdf" and "case" in read_toml(path):
        case = _case(str(path))
        return case.model, case
    return _model(str(path)), None


def _corner_memory(model, file: str) -> None:
    """Refuse a model whose joint box has too many corners for the bounds engine.

    The engine evaluates its enclosures at the 2**n corners of the joint box
    in one batch, each with the n(n+1)/2 + n entries of M and G and their
    gradients in the n joints (interval pairs of floats): for 20 joints the
    gradient array alone is 2**20 x 210 x 20 doubles, 32.8 GiB per end.
    """
    from verify.resources import require

    n = model.n
    entries = n * (n + 1) / 2 + n
    per_corner = 16.0 * entries * (1 + n)
    require(2.0**n * per_corner, file, "joints", f"{n} joints ({2**n} corners of the joint box)")


def _cmd_bounds(args: argparse.Namespace) -> int:
    from verify import bounds as bnd
    from verify.check import CASE_CONSTANTS, case_constants

    model, case = _load_model_or_case(args.target)
    _corner_memory(model, str(model.path))
    tol = _tolerance(args.tol)
    known = list(bnd.CONSTANT_NAMES) + (list(CASE_CONSTANTS) if case else [])
    names = None if case else known
    if args.only:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        unknown = [n for n in names if n not in known]
        if unknown:
            raise InputError(
                "<command line>",
                "--only",
                f"unknown constant {unknown[0]!r} (known: {', '.join(known)})",
            )
    budget = bnd.default_budget(model) if args.budget is None else args.budget
    with _progress(args) as progress, bnd.open_executor(args.workers, args.scheduler) as executor:
        work = {"tol": tol, "budget": budget, "progress": progress, "executor": executor}
        if case is None:
            constants = bnd.compute_constants(model, None, names, **work)
        else:
            constants = case_constants(case, names, **work)[0]
    if args.json:
        timings = not args.no_timings
        data = {
            "model": model.name,
            "constants": {k: v.to_json(timings) for k, v in constants.items()},
            "tol": tol,
            "budget": budget,
        }
        if case is not None:
            data["case"] = case.name
        print(json.dumps(data, indent=2))
        return 0
    print(f"{model.name}: {model.title}" + (f" (envelope of case {case.name})" if case else ""))
    print(_constants_table(constants))
    return 0


def _budget(text: str) -> int:
    """``--budget``: a positive number of boxes per constant."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive whole number of boxes, got {text!r}")
    return value


def _stop_flag(b) -> str:
    """The ``stopped by`` cell: anything but "tolerance" is flagged as short of the gap."""
    if b.stopped_by == "tolerance":
        return "tolerance"
    if b.reason:
        return f"{b.stopped_by} (NOT FINITE)"
    return f"{b.stopped_by} (gap > tol)"


def _constants_table(constants) -> str:
    from verify.check import number_text

    rows = []
    notes = [f"{name}: {b.reason}" for name, b in constants.items() if b.reason]
    for name, b in constants.items():
        witness = ", ".join(f"{k}={v:.4g}" for k, v in b.witness.items())
        rows.append(
            (
                name,
                number_text(b.lower),
                number_text(b.estimate),
                number_text(b.upper),
                f"{b.gap:.1e}",
                f"{b.seconds:.2f}",
                b.source,
                str(b.boxes),
                _stop_flag(b),
                witness,
            )
        )
    table = _table(
        (
            "constant",
            "lower",
            "estimate",
            "upper",
            "gap",
            "s",
            "source",
            "boxes",
            "stopped by",
            "witness",
        ),
        rows,
    )
    return "\n".join([table, *(f"  ! {n}" for n in notes)])


def _tolerance(text: float) -> float:
    if not (text > 0 and text < 1):
        raise InputError("<command line>", "--tol", f"must be in (0, 1), got {text}")
    return text


def _cmd_check(args: argparse.Namespace) -> int:
    from verify.check import check_case

    case = _case(args.case)
    _corner_memory(case.model, str(case.model.path))
    with _progress(args) as progress:
        report = check_case(case, tol=_tolerance(args.tol), budget=args.budget, progress=progress)
    if args.json:
        print(json.dumps(report.to_json(timings=not args.no_timings), indent=2))
    else:
        print(_check_text(report))
    return 0 if report.holds else 1


def _cmd_simulate(args: argparse.Namespace) -> int:
    from verify.atomic import check_folder
    from verify.simulate import plot, simulate

    case = _case(args.case)
    if args.plots:
        check_folder(args.plots, field="--plots", parents=True)
    if args.scheme is not None and args.scheme not in case.theorems:
        raise InputError(
            "<command line>",
            "--scheme",
            f"{args.scheme!r} is not a theorem of {case.name} ({', '.join(case.theorems)})",
        )
    with _progress(args) as progress:
        progress.stage(f"simulate {args.scheme or case.theorems[0]}")
        result = simulate(
            case,
            args.iterations,
            progress=progress.trials,
            scheme=args.scheme,
            # only the figures use the signals of the trials between the first and the last
            all_signals=bool(args.plots),
        )
        if args.plots:
            progress.stage("draw the figures")
        figures = plot(result, Path(args.plots)) if args.plots else []
    if args.json:
        # written piece by piece: a run of a million trials is not built as one string
        for piece in result.iter_json(indent=2):
            sys.stdout.write(piece)
        sys.stdout.write("\n")
    else:
        print(f"{case.name}: {result.title} ({result.scheme}, {result.equations})")
        header = (
            "k",
            "sup |e| per joint",
            "sup |edot| per joint",
            f"Lyapunov [{result.lyapunov_unit}]",
        )
        n = len(result.joints)
        # fixed widths, so that the rows can be printed as the trials are read, not held
        widths = (
            max(1, len(str(len(result.trials)))),
            max(len(header[1]), 10 * n - 1),
            max(len(header[2]), 10 * n - 1),
        )
        print(_row(header, widths))
        print("  ".join("-" * w for w in widths) + "  " + "-" * len(header[3]))
        for t in result.trials:
            cells = (
                str(t.k),
                " ".join(f"{e:<9.3g}" for e in t.error_sup).rstrip(),
                " ".join(f"{e:<9.3g}" for e in t.velocity_error_sup).rstrip(),
                f"{t.lyapunov:.6g}",
            )
            print(_row(cells, widths))
        verdict = "non-increasing" if result.lyapunov_nonincreasing else "INCREASES"
        print(f"Lyapunov-like sequence: {verdict} (largest rise {result.max_increase:.3g})")
        integ = result.integrator
        print(
            f"integrator: {integ.get('method')}, step {integ.get('step')}; {result.seconds:.2f} s"
        )
        for path in figures:
            print(f"figure: {path}")
    if result.diverged is not None:
        d = result.diverged
        print(
            f"verify: simulation stopped: trial {d.trial}, t = {d.time:.6g} s: {d.reason}",
            file=sys.stderr,
        )
    return 0 if result.finished and result.lyapunov_nonincreasing else 1


def _caps(items: Sequence[str] | None) -> dict[str, float] | None:
    if not items:
        return None
    caps = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not sep or not name or not (number > 0 and number < float("inf")):
            raise InputError("<command line>", "--cap", f"expected NAME=VALUE > 0, got {item!r}")
        caps[name] = number
    return caps


def _cmd_tune(args: argparse.Namespace) -> int:
    import tomllib

    from verify.atomic import check_writable
    from verify.tune import check_destination, tune, write_case

    case = _case(args.case)
    target = Path(args.out or f"{case.name}-{args.theorem}-tuned.toml")
    check_writable(target, field="--out")
    if target.exists() and not args.force:
        raise InputError("<command line>", "--out", f"{target} exists; --force to overwrite it")
    # the model path as the case file writes it (the loaded case holds it resolved)
    written_model = tomllib.loads(Path(case.path).read_text(encoding="utf-8"))["case"]["model"]
    check_destination(written_model, case.path, target)
    _corner_memory(case.model, str(case.model.path))
    with _progress(args) as progress:
        # the constants first, with their bars; tune reuses them
        constants = _theorem_constants(case, args.theorem, args.tol, progress)
        progress.stage(f"tune {args.theorem} ({args.objective})")
        result = tune(
            case,
            args.theorem,
            objective=args.objective,
            margin=args.margin,
            caps=_caps(args.cap),
            tol=_tolerance(args.tol),
            constants=constants,
            free_lambda_p=args.free_lambda_p,
        )
    written = None
    if result.verified:
        try:
            written = write_case(result, target, force=args.force)
        except FileExistsError:
            raise InputError(
                "<command line>", "--out", f"{target} exists; --force to overwrite it"
            ) from None
    if args.json:
        data = result.to_json()
        data["written"] = str(written) if written else None
        print(json.dumps(data, indent=2, default=str))
    else:
        print(result.summary())
        if written:
            print(f"wrote {written} (re-checked: {args.theorem} holds)")
        else:
            print(f"no case file written: {result.status}, not verified by a re-check")
    return 0 if result.verified else 1


def _cmd_region(args: argparse.Namespace) -> int:
    from verify.atomic import check_writable
    from verify.case import load_case
    from verify.region import check_arguments, plot_region, region_map

    case = load_case(args.case)
    if args.theorem not in case.theorems:
        raise InputError(
            "<command line>",
            "--theorem",
            f"{args.theorem!r} is not a theorem of {case.name} ({', '.join(case.theorems)})",
        )
    tuned = load_case(args.tuned).gains if args.tuned else None
    out = args.out
    if out is None and not args.json:
        out = f"{case.name}-{args.theorem}-region.svg"
    if out is not None:
        if Path(out).suffix not in (".svg", ".png"):
            raise InputError("<command line>", "--out", "the figure must be a .svg or .png file")
        check_writable(out, field="--out")  # before the work, not after it
    check_arguments(case, args.theorem, x=args.x, y=args.y, ranges=args.range, size=args.size)
    with _progress(args) as progress:
        constants = _theorem_constants(case, args.theorem, args.tol, progress)
        progress.stage(f"map {args.theorem} ({args.size} x {args.size} cells)")
        region = region_map(
            case,
            args.theorem,
            constants,
            x=args.x,
            y=args.y,
            ranges=args.range,
            size=args.size,
            tuned=tuned,
            max_cells=args.max_cells,
        )
        if out is not None:
            progress.stage(f"draw {out}")
            plot_region(region, out)
    if args.json:
        data = region.to_json()
        data["figure"] = out
        print(json.dumps(data))
        return 0
    x, y = region.x, region.y
    print(
        f"{case.name} / {region.theorem}: {x.gain} in [{x.lo:g}, {x.hi:g}], "
        f"{y.gain} in [{y.lo:g}, {y.hi:g}], {len(x.values)} x {len(y.values)} cells"
    )
    for tie in region.ties:
        print(f"  tied by the law: {tie}")
    counts = {
        w: int((region.verdict == c).sum())
        for w, c in (("holds", 1), ("undecided", 0), ("fails", -1))
    }
    print("  cells: " + ", ".join(f"{n} {w}" for w, n in counts.items()))
    rows = [
        (cid, ",".join(region.depends[cid]) or "-", region.how[cid]) for cid in region.conditions
    ]
    print(_table(("condition", "axes", "decided by"), rows))
    for name, (mx, my) in region.marks.items():
        verdict = (
            region.verdict_at(mx, my)
            if x.lo <= mx <= x.hi and y.lo <= my <= y.hi
            else "off the map"
        )
        print(f"  {name} gains at ({mx:.6g}, {my:.6g}): {verdict}")
    failing = [f"{a} {v}" for a, v in region.assumptions.items() if v != "holds"]
    if failing:
        print(f"  assumptions (independent of the gains): {', '.join(failing)}")
    print(f"  {region.seconds:.2f} s for the map; figure: {out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from verify.report import (
        build_report,
        report_paths,
        write_bundled_reports,
        write_html,
        write_pdf,
    )

    command = " ".join(["verify", *sys.argv[1:]]) if sys.argv else "verify report"
    if args.all:
        if args.case or args.html or args.pdf or args.tune:
            raise InputError("<command line>", "--all", "takes no CASE, --html, --pdf or --tune")
        with _progress(args) as progress:
            written = write_bundled_reports(
                simulate=args.simulate,
                command=command,
                progress=progress,
                processes=args.processes,
            )
        for path in written:
            print(f"wrote {path}")
        return 0
    if args.processes is not None:
        raise InputError("<command line>", "--processes", "is for --all")
    if not args.case:
        raise InputError("<command line>", "CASE", "name a case, or give --all")
    from verify.atomic import check_writable

    case = _case(args.case)
    html, pdf = report_paths(case.name, args.html, args.pdf)
    for path, option in ((html, "--html"), (pdf, "--pdf")):
        if path is not None:
            check_writable(path, field=option, parents=True)
    _corner_memory(case.model, str(case.model.path))
    if args.tune is not None and args.tune not in case.theorems:
        raise InputError(
            "<command line>",
            "--tune",
            f"{args.tune!r} is not a theorem of {case.name} ({', '.join(case.theorems)})",
        )
    with _progress(args) as progress:
        report = build_report(
            case,
            simulate=args.simulate,
            tune=args.tune,
            command=command,
            progress=progress,
            printing=pdf is not None,
        )
        written = []
        for path, write, what in ((html, write_html, "write"), (pdf, write_pdf, "print")):
            if path is not None:
                progress.stage(f"{case.name}: {what} {path}")
                written.append(write(report, path))
    for path in written:
        print(f"wrote {path}")
    verdicts = ", ".join(f"{t.id}: {t.verdict}" for t in report.check.theorems)
    print(f"{case.name}: {verdicts} ({report.seconds:.1f} s)")
    return 0


CONDITION_HEADER = (
    "condition",
    "lhs (low end)",
    "rel",
    "rhs (high end)",
    "margin (low end)",
    "margin interval",
    "verdict",
    "note",
)


def condition_rows(result) -> list[tuple[str, ...]]:
    """The check table's rows of one theorem: the numbers the margin is computed from.

    The margin's unfavourable (low) end is ``lhs.lo - rhs.hi`` rounded down, so those
    two ends are printed beside it; an exact margin says so, an equality decided exactly
    reads ``=`` and ``0 (exact)``, and an interval margin shows its interval.
    """
    from verify.check import number_text

    rows = []
    for c in result.conditions:
        relation = "=" if c.tight else c.relation
        if c.tight:
            margin, interval = "0 (exact)", ""
        elif c.margin.is_exact:
            margin, interval = f"{number_text(c.margin.lo)} (exact)", ""
        else:
            margin = number_text(c.margin.lo)
            interval = f"[{number_text(c.margin.lo)}, {number_text(c.margin.hi)}]"
        rows.append(
            (
                c.id,
                number_text(c.lhs.lo),
                relation,
                number_text(c.rhs.hi),
                margin,
                interval,
                c.verdict,
                c.note,
            )
        )
    return rows


def _check_text(report) -> str:
    from verify.check import number_text

    case = report.case
    out = [f"{case.name}: {case.title}", f"model: {case.model.name}"]
    for t in report.theorems:
        out.append("")
        out.append(f"== {t.id}: {t.theorem.title} -> {t.verdict.upper()}")
        out.append(f"   {t.theorem.paper}; {t.theorem.source}")
        rows = [(a.id, a.verdict, a.detail) for a in t.assumptions]
        out.append(_table(("assumption", "verdict", "detail"), rows))
        out.append(_table(CONDITION_HEADER, condition_rows(t)))
        if t.quantities:
            text = ", ".join(f"{k} = {number_text(v.est)}" for k, v in t.quantities.items())
            out.append(f"   quantities: {text}")
    if report.audit:
        out.append("")
        out.append("reported constants (audit):")
        rows = [(a.name, f"{a.reported:g}", a.kind, a.verdict, a.detail) for a in report.audit]
        out.append(_table(("constant", "reported", "kind", "verdict", "detail"), rows))
    out.append("")
    out.append("certified constants:")
    out.append(_constants_table(report.constants))
    out.append("")
    out.append("assumptions made about the case:")
    out.extend(f"  - {a}" for a in report.assumptions_made)
    verdicts = ", ".join(f"{t.id}: {t.verdict}" for t in report.theorems)
    out.append("")
    out.append(f"verdict: {verdicts} ({report.seconds:.1f} s, tol {report.tol:g})")
    return "\n".join(out)


def _cmd_show(args: argparse.Namespace) -> int:
    import sympy as sp

    model = _model(args.model)
    render = sp.latex if args.latex else sp.sstr
    print(f"{model.name}: {model.title}")
    if model.source:
        print(f"source: {model.source}")
    print(f"form: {model.form}; C: {model.c_origin}")
    joints = [(j.name, j.velocity, j.kind, f"[{j.lower:.6g}, {j.upper:.6g}]") for j in model.joints]
    print(_table(("joint", "velocity", "type", "range"), joints))
    if model.parameters:
        params = [
            (
                p.name,
                f"{float(p.nominal):.6g}",
                f"[{float(p.lower):.6g}, {float(p.upper):.6g}]",
                p.unit,
                p.description,
            )
            for p in model.parameters
        ]
        print(_table(("parameter", "value", "interval", "unit", "description"), params))
    if model.dynamics is not None:
        graph = model.dynamics
        print(
            f"\nM, C, G: one CasADi graph of {graph.chain.n} joints with "
            f"{graph.data.size1()} data inputs (not printed as formulae; see `verify dynamics`)"
        )
    for label, matrix in (("M", model.M), ("C", model.C), ("G", model.G)):
        if matrix is None:
            continue
        print()
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                index = f"{i + 1}" if matrix.cols == 1 else f"{i + 1}{j + 1}"
                print(f"{label}_{index} = {render(matrix[i, j])}")
    for note in model.notes:
        print(f"note: {note}")
    return 0


def _numbers(text: str | None, n: int, option: str) -> list[float]:
    if text is None:
        return [0.0] * n
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError("<command line>", option, f"expected {n} numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise InputError("<command line>", option, f"expected {n} finite numbers, got {text!r}")
    return values


def _cmd_dynamics(args: argparse.Namespace) -> int:
    import numpy as np

    from verify.model import load_model
    from verify.model.workspace import ModelData

    model = load_model(args.model)
    q = np.array(_numbers(args.q, model.n, "--q"))
    qd = np.array(_numbers(args.qd, model.n, "--qd"))
    data = ModelData(model)
    M, C, G = data.M(q), data.C(q, qd), data.G(q)
    result = {
        "model": model.name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "M": M.tolist(),
        "C": C.tolist(),
        "G": G.tolist(),
        "Cqd": (C @ qd).tolist(),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{model.name} at q = {q.tolist()}, qd = {qd.tolist()} (nominal parameters)")
    for label in ("M", "C"):
        print(f"{label} =")
        for row in result[label]:
            print("  " + "  ".join(f"{v: .12g}" for v in row))
    for label in ("G", "Cqd"):
        print(f"{label} = " + "  ".join(f"{v: .12g}" for v in result[label]))
    return 0


def _cmd_properties(args: argparse.Namespace) -> int:
    from verify.properties import check_properties
    from verify.resources import require

    model = _model(args.model)
    # the sampled checks hold the states and an n x n matrix per sample at once
    n = model.n
    require(
        32.0 * args.samples * (2 * n + n * n),
        "<command line>",
        "--samples",
        f"{args.samples} sampled states",
    )
    report = check_properties(model, samples=args.samples, seed=args.seed)
    # exit 1 when a property fails, as `check` does when a theorem fails
    code = 1 if any(r.holds is False for r in report.properties.values()) else 0
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
        return code
    rows = []
    for pid, result in report.properties.items():
        verdict = {True: "holds", False: "FAILS", None: "n/a"}[result.holds]
        how = "exact" if result.exact else "sampled"
        rows.append((pid, verdict, how, result.detail))
    print(f"{model.name}: {model.title}")
    print(_table(("property", "verdict", "how", "detail"), rows))
    return code


def _row(cells: Sequence[str], widths: Sequence[int]) -> str:
    padded = [str(c).ljust(w) for c, w in zip(cells, widths, strict=False)]
    return "  ".join([*padded, str(cells[-1])]).rstrip()


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Plain-text table; the last column is left unpadded so long text wraps freely."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header) - 1)]
    lines = [_row(row, widths) for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * len(header[-1]))
    return "\n".join(lines)


_TOL_HELP = "relative gap to which the constants are bounded (default 1e-3)"
_EXIT_CODES = "exit codes: 0 done, 2 bad input (one line on stderr; --debug for the traceback)"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="verify",
        description="Certify the convergence conditions of learning controllers for robots.",
        epilog="exit codes: 0 done (a check: every theorem holds), 1 a theorem fails or is "
        "undecided, a simulation diverges or a tuned case is not verified, 2 bad input; "
        "'verify COMMAND --help' states each command's",
    )
    from verify import __version__

    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    _quiet_option(parser, False)
    parser.add_argument("--version", action="version", version=f"verify {__version__}")
    _memory_option(parser, None)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("models", help="list the bundled models", epilog=_EXIT_CODES)
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("show", help="print a model's M, C, G", epilog=_EXIT_CODES)
    p.add_argument("model", help="bundled model name or path to a model file")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of ASCII art")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("theorems", help="list the theorem catalogue", epilog=_EXIT_CODES)
    p.add_argument("--json", action="store_true", help="print JSON (statements in LaTeX)")
    p.set_defaults(func=_cmd_theorems)

    p = sub.add_parser(
        "bounds",
        help="certified bounds of the dynamics constants",
        epilog="exit codes: 0 done, 2 bad input (one line on stderr; --debug for the traceback), "
        "also for --workers or --scheduler without Dask installed (pip install 'verify[dask]') "
        "or a scheduler that cannot be reached",
    )
    p.add_argument("target", metavar="MODEL_OR_CASE", help="bundled name or path")
    p.add_argument("--tol", type=float, default=1e-3, help=_TOL_HELP)
    p.add_argument("--only", help="comma-separated constant names")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="compute on a local Dask cluster of N worker processes (same numbers as serial)",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="compute on the Dask cluster of this scheduler, e.g. tcp://10.0.0.5:8786",
    )
    _work_options(p)
    _cache_option(p)
    p.set_defaults(func=_cmd_bounds)

    p = sub.add_parser(
        "check",
        help="check a case against its theorems",
        epilog="exit codes: 0 every theorem holds, 1 a theorem fails or is undecided, 2 bad input",
    )
    p.add_argument("case", help="bundled case name or path to a case file")
    p.add_argument("--tol", type=float, default=1e-3, help=_TOL_HELP)
    _work_options(p)
    _cache_option(p)
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser(
        "simulate",
        help="simulate a case's closed loop over the trials",
        epilog="exit codes: 0 every trial finished with a non-increasing Lyapunov-like "
        "sequence, 1 otherwise, 2 bad input",
    )
    p.add_argument("case", help="bundled case name or path to a case file")
    p.add_argument("--iterations", type=_positive_int, help="trials or periods to run")
    p.add_argument("--scheme", help="which of the case's theorems to simulate (default its first)")
    p.add_argument("--plots", metavar="DIR", help="write the figures (PNG and SVG) here")
    p.add_argument("--json", action="store_true", help="print JSON")
    _cache_option(p)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser(
        "tune",
        help="find gains the checker certifies (convex programs)",
        epilog="exit codes: 0 a tuned case was written and its re-check holds, 1 no verified "
        "gains (nothing written), 2 bad input",
    )
    p.add_argument("case", help="bundled case name or path to a case file")
    p.add_argument("--theorem", required=True, help="theorem id of the case to tune for")
    p.add_argument(
        "--objective",
        default="nearest",
        help="nearest (the smallest relative change to the case's gains), gains (smallest "
        "max eigenvalues), trace, torque or margin (default nearest)",
    )
    p.add_argument(
        "--margin",
        type=float,
        default=1e-3,
        help="how strictly each condition must hold (default 1e-3)",
    )
    p.add_argument(
        "--cap",
        action="append",
        metavar="NAME=VALUE",
        help="largest eigenvalue allowed for a gain (repeatable)",
    )
    p.add_argument("--tol", type=float, default=1e-3, help=_TOL_HELP)
    p.add_argument(
        "--free-lambda-p", action="store_true", help="also search lambda_p (Sadegh et al.'s laws)"
    )
    p.add_argument(
        "--out",
        metavar="FILE",
        help="tuned case file (default CASE-THEOREM-tuned.toml; never replaced without --force)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--json", action="store_true", help="print JSON")
    _cache_option(p)
    p.set_defaults(func=_cmd_tune)

    p = sub.add_parser(
        "region",
        help="map where a theorem's conditions hold over two gains",
        description="Colour a grid over two gains holds / fails / undecided from the certified "
        "constants, with each condition's boundary and the case's (and tuned) gains marked.",
        epilog=_EXIT_CODES,
    )
    p.add_argument("case", help="bundled case name or path to a case file")
    p.add_argument("--theorem", required=True, help="theorem id of the case to map")
    p.add_argument("--x", metavar="GAIN", help="gain on the x axis (default per theorem family)")
    p.add_argument("--y", metavar="GAIN", help="gain on the y axis (default per theorem family)")
    p.add_argument(
        "--range",
        metavar="XMIN,XMAX,YMIN,YMAX",
        help="the map's extent (default: around the case's gains and the conditions' switches)",
    )
    p.add_argument("--size", type=_positive_int, default=200, help="cells per axis (default 200)")
    p.add_argument("--tuned", metavar="FILE", help="a tuned case file whose gains are marked")
    p.add_argument(
        "--out",
        metavar="FILE",
        help="figure, .svg or .png (default CASE-THEOREM-region.svg; none with --json)",
    )
    p.add_argument("--tol", type=float, default=1e-3, help=_TOL_HELP)
    p.add_argument(
        "--max-cells",
        type=_positive_int,
        default=2500,
        help="most cells decided one by one for a condition on both gains (default 2500)",
    )
    p.add_argument("--json", action="store_true", help="print the grid as JSON")
    _cache_option(p)
    p.set_defaults(func=_cmd_region)

    p = sub.add_parser("report", help="write the HTML and PDF report of a case", epilog=_EXIT_CODES)
    p.add_argument("case", nargs="?", help="bundled case name or path to a case file")
    p.add_argument("--html", metavar="FILE", help="write the HTML here")
    p.add_argument("--pdf", metavar="FILE", help="write the PDF here")
    p.add_argument(
        "--simulate",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="include the simulation (default: when the case has [simulation])",
    )
    p.add_argument("--tune", metavar="THEOREM", help="also tune the gains for this theorem")
    p.add_argument(
        "--all",
        action="store_true",
        help="regenerate the reports of every bundled case under reports/",
    )
    p.add_argument(
        "--processes",
        type=_positive_int,
        metavar="N",
        help="with --all: worker processes (default: one per core this process may use)",
    )
    _cache_option(p)
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser(
        "dynamics", help="M, C, G and C qdot of a model at one state", epilog=_EXIT_CODES
    )
    p.add_argument("model", help="bundled model name or path to a model file")
    p.add_argument("--q", required=True, help="joint positions Q1,Q2,...")
    p.add_argument("--qd", help="joint velocities V1,V2,... (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_dynamics)

    p = sub.add_parser(
        "properties",
        help="check the structural properties of a model",
        epilog="exit codes: 0 no property fails, 1 a property fails, 2 bad input",
    )
    p.add_argument("model", help="bundled model name or path to a model file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--samples",
        type=_positive_int,
        default=2000,
        help="seeded random states for sampled quantities (default 2000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled states (default 0)")
    p.set_defaults(func=_cmd_properties)
    for p in sub.choices.values():
        # also accepted after the subcommand; SUPPRESS keeps a value given before it
        _memory_option(p, argparse.SUPPRESS)
        _quiet_option(p, argparse.SUPPRESS)
    return parser


def _quiet_option(parser: argparse.ArgumentParser, default) -> None:
    parser.add_argument(
        "--quiet",
        action="store_true",
        default=default,
        help="no progress on stderr (default: a bar on a terminal, else one line per stage)",
    )


def _work_options(p: argparse.ArgumentParser) -> None:
    """``--budget``, ``--json`` and ``--no-timings`` of the commands that bound constants."""
    from verify.bounds import DEFAULT_BUDGET, GRAPH_BUDGET

    p.add_argument(
        "--budget",
        type=_budget,
        default=None,
        help="boxes per constant for the branch and bound (default "
        f"{DEFAULT_BUDGET} for a closed-form model, {GRAPH_BUDGET} for a URDF one; a "
        "constant stopped by it is flagged 'budget (gap > tol)')",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="leave the seconds out of the JSON (the rest depends only on the inputs)",
    )


def _cache_option(p: argparse.ArgumentParser) -> None:
    """``--no-cache`` of the commands that bound constants."""
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="compute every constant, neither reading nor writing the constants cache "
        "(also VERIFY_NO_CACHE=1); within the command each is still computed once",
    )


def _memory_option(parser: argparse.ArgumentParser, default) -> None:
    parser.add_argument(
        "--max-memory",
        type=_size,
        default=default,
        metavar="SIZE",
        help="largest memory a run may plan to allocate, e.g. 2G (default: half the machine's)",
    )


def _size(text: str) -> int:
    try:
        return parse_bytes(text)
    except ArgumentError as exc:
        raise argparse.ArgumentTypeError(exc.reason) from None


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not positive")
    return value


PARAMETER_FLAGS = {
    "tol": "--tol",
    "budget": "--budget",
    "iterations": "--iterations",
    "scheme": "--scheme",
    "names": "--only",
    "nbytes": "--max-memory",
    # verify.region.region_map
    "x": "--x",
    "y": "--y",
    "ranges": "--range",
    "size": "--size",
    "max_cells": "--max-cells",
    "tuned": "--tuned",
    # verify.tune
    "objective": "--objective",
    "margin": "--margin",
    "caps": "--cap",
    "free_lambda_p": "--free-lambda-p",
}
"""The flag that sets each library parameter: the library names the parameter, this prints the
flag (an error about a parameter no flag sets is printed as the library states it)."""


def _as_typed(exc: InputError) -> InputError:
    """A library call's argument error as the command line states it: the flag, not the name."""
    if exc.file == ARGUMENTS and exc.field in PARAMETER_FLAGS:
        return InputError(COMMAND_LINE, PARAMETER_FLAGS[exc.field], exc.reason)
    return exc


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a check failed, 2 bad input)."""
    parser = _parser()
    args = parser.parse_args(argv)
    from verify.bounds import cached

    try:
        set_memory_limit(args.max_memory)
        cached.disable(getattr(args, "no_cache", False))
        # one memory per command: what it reports as computed, it computed
        with cached.session():
            code = args.func(args)
        # flushed here, so that a full disk or a closed pipe is reported, not lost at exit
        sys.stdout.flush()
        return code
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("verify: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        if args.debug:
            raise
        print(
            f"verify: error: out of memory (limit {format_bytes(memory_limit())}); "
            "a smaller input or a higher --max-memory may help",
            file=sys.stderr,
        )
        return 2
    except InputError as exc:
        if args.debug:
            raise
        print(f"verify: error: {_as_typed(exc)}", file=sys.stderr)
        return 2
    except VerifyError as exc:
        if args.debug:
            raise
        print(f"verify: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # the reader (e.g. `head`) went away; that is not an error of ours
        sys.stderr.close()
        return 0
    except OSError as exc:
        # a file the user named could not be read or written where no caller said so first
        if args.debug:
            raise
        # the one write no caller names a file for is standard output
        where = exc.filename or "<stdout>"
        print(f"verify: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        set_memory_limit(None)
        cached.disable(False)


if __name__ == "__main__":
    sys.exit(main())
