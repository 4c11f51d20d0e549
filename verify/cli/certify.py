"""The subcommands that certify: bounds (the constants) and check (the theorems)."""

from __future__ import annotations

import argparse

from verify.cli.inputs import (
    checked_tolerance,
    named_case,
    named_model_or_case,
    require_corner_memory,
    show_progress,
)
from verify.cli.options import (
    TOL_HELP,
    cache_option,
    gains_option,
    positive_int,
    theorem_options,
    work_options,
)
from verify.cli.text import check_text, constants_table
from verify.errors import InputError
from verify.jsontext import dumps


def _cmd_bounds(args: argparse.Namespace) -> int:
    from verify import bounds as bnd
    from verify.check import CASE_CONSTANTS, case_constants

    model, case = named_model_or_case(args.target)
    require_corner_memory(model, str(model.path))
    tol = checked_tolerance(args.tol)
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
    with (
        show_progress(args) as progress,
        bnd.open_executor(args.workers, args.scheduler) as executor,
    ):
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
        print(dumps(data, indent=2))
        return 0
    print(f"{model.name}: {model.title}" + (f" (envelope of case {case.name})" if case else ""))
    print(constants_table(constants))
    return 0


def add_bounds(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify bounds MODEL_OR_CASE``."""
    p.add_argument("target", metavar="MODEL_OR_CASE", help="bundled name or path")
    p.add_argument("--tol", type=float, default=1e-3, help=TOL_HELP)
    p.add_argument("--only", help="comma-separated constant names")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="compute on a local Dask cluster of N worker processes (same numbers as serial)",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="compute on the Dask cluster of this scheduler, e.g. tcp://10.0.0.5:8786",
    )
    work_options(p)
    cache_option(p)
    p.set_defaults(func=_cmd_bounds)


def _cmd_check(args: argparse.Namespace) -> int:
    from verify.check import check_case

    case = named_case(args.case, args.gains)
    require_corner_memory(case.model, str(case.model.path))
    with show_progress(args) as progress:
        report = check_case(
            case,
            tol=checked_tolerance(args.tol),
            budget=args.budget,
            progress=progress,
            reading=args.reading,
        )
    if args.json:
        print(dumps(report.to_json(timings=not args.no_timings), indent=2))
    else:
        print(check_text(report))
    return 0 if report.holds else 1


def add_check(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify check CASE``."""
    p.add_argument("--tol", type=float, default=1e-3, help=TOL_HELP)
    gains_option(p)
    work_options(p)
    theorem_options(p)
    p.set_defaults(func=_cmd_check)
