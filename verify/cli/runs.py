"""The subcommands that run the closed loop: simulate, and report (check, simulation and
tuning written as HTML and PDF)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from verify.cli.inputs import (
    named_case,
    output_target,
    require_corner_memory,
    require_theorem_of,
    show_progress,
)
from verify.cli.options import (
    force_option,
    gains_option,
    json_option,
    positive_int,
    theorem_options,
)
from verify.cli.text import table_row
from verify.errors import InputError


def _cmd_simulate(args: argparse.Namespace) -> int:
    from verify.atomic import check_folder
    from verify.simulate import plot, simulate
    from verify.simulate.verdict import NON_INCREASING
    from verify.theorems import PRINTED

    case = named_case(args.case, args.gains)
    if args.plots:
        check_folder(args.plots, field="--plots", parents=True)
    require_theorem_of(case, args.scheme, "--scheme")
    with show_progress(args) as progress:
        running = f"simulate {args.scheme or case.theorems[0]}"
        progress.stage(running)
        result = simulate(
            case,
            args.iterations,
            progress=progress.trials,
            scheme=args.scheme,
            sign=args.sign,
            reading=args.reading,
            stage=lambda what: progress.stage(f"{running}: {what}"),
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
        if args.reading != PRINTED:
            print(f"reading of record: {args.reading} (the check's split the law takes)")
        law = result.settings.get("sign_law")
        if law is not None:
            print(f"sign law: {law['law']}; confirms {law['promise']}")
            print(f"sign integrated: {law['resolution']}")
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
        print(table_row(header, widths))
        print("  ".join("-" * w for w in widths) + "  " + "-" * len(header[3]))
        for t in result.trials:
            cells = (
                str(t.k),
                " ".join(f"{e:<9.3g}" for e in t.error_sup).rstrip(),
                " ".join(f"{e:<9.3g}" for e in t.velocity_error_sup).rstrip(),
                f"{t.lyapunov:.6g}",
            )
            print(table_row(cells, widths))
        print(
            f"Lyapunov-like sequence: {result.verdict} (resolution {result.resolution:.3g}, "
            f"largest rise {result.max_increase:.3g}): {result.verdict_reason}"
        )
        if result.envelope_exit is not None:
            print(f"envelope: {result.envelope_exit.describe()}")
        integ = result.integrator
        if integ.get("resolved_by"):
            fixed = integ["fixed_step"]
            print(f"fixed-step run: {fixed['verdict']}: {fixed['reason']}")
            print(f"resolving run: {integ['resolved_by']}")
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
    return 0 if result.verdict == NON_INCREASING else 1


def add_simulate(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify simulate CASE``."""
    p.add_argument("--iterations", type=positive_int, help="trials or periods to run")
    p.add_argument("--scheme", help="which of the case's theorems to simulate (default its first)")
    p.add_argument(
        "--sign",
        metavar="LAW",
        help="Tayebi's sign terms: sgn (the theorems' own, elementwise; the default unless "
        "the case's simulation.sign says otherwise), remark7-vector or remark7-elementwise "
        "(Remark 7's saturation of width simulation.eps, whose promise is a neighbourhood)",
    )
    p.add_argument("--plots", metavar="DIR", help="write the figures (PNG and SVG) here")
    json_option(p)
    gains_option(p)
    theorem_options(p)
    p.set_defaults(func=_cmd_simulate)


def _cmd_report(args: argparse.Namespace) -> int:
    from verify.report import (
        build_report,
        report_paths,
        write_bundled_reports,
        write_html,
        write_pdf,
    )
    from verify.theorems import PRINTED

    command = " ".join(["verify", *sys.argv[1:]]) if sys.argv else "verify report"
    if args.all:
        per_case = (args.case, args.html, args.pdf, args.tune, args.force, args.gains)
        if any(per_case) or args.reading != PRINTED:
            raise InputError(
                "<command line>",
                "--all",
                "takes none of CASE, --html, --pdf, --tune, --force, --gains, --reading",
            )
        with show_progress(args) as progress:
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
    case = named_case(args.case, args.gains)
    html, pdf = report_paths(case.name, args.html, args.pdf)
    named = args.html is not None or args.pdf is not None
    for path, option in ((html, "--html"), (pdf, "--pdf")):
        if path is not None:  # a default path is reports/, regenerated; a named one is the user's
            output_target(str(path) if named else None, path.name, option, args.force)
    replace = args.force or not named
    require_corner_memory(case.model, str(case.model.path))
    require_theorem_of(case, args.tune, "--tune")
    with show_progress(args) as progress:
        report = build_report(
            case,
            simulate=args.simulate,
            tune=args.tune,
            command=command,
            progress=progress,
            printing=pdf is not None,
            reading=args.reading,
        )
        written = []
        for path, write, what in ((html, write_html, "write"), (pdf, write_pdf, "print")):
            if path is not None:
                progress.stage(f"{case.name}: {what} {path}")
                written.append(write(report, path, replace=replace))
    for path in written:
        print(f"wrote {path}")
    verdicts = ", ".join(f"{t.id}: {t.verdict_text()}" for t in report.check.theorems)
    print(f"{case.name}: {verdicts} ({report.seconds:.1f} s)")
    return 0


def add_report(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify report CASE`` and ``verify report --all``."""
    p.add_argument("case", nargs="?", help="bundled case name or path to a case file")
    p.add_argument(
        "--html", metavar="FILE", help="write the HTML here (never replaced without --force)"
    )
    p.add_argument(
        "--pdf", metavar="FILE", help="write the PDF here (never replaced without --force)"
    )
    force_option(p)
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
        type=positive_int,
        metavar="N",
        help="with --all: worker processes (default: one per core this process may use)",
    )
    gains_option(p)
    theorem_options(p)
    p.set_defaults(func=_cmd_report)
