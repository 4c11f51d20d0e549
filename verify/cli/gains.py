"""The subcommands about the gains: tune (certified gains) and region (the map of two)."""

from __future__ import annotations

import argparse
from pathlib import Path

from verify.cli.inputs import (
    checked_tolerance,
    constants_then,
    named_case,
    output_target,
    parse_caps,
    require_corner_memory,
    require_theorem_of,
)
from verify.cli.options import (
    TOL_HELP,
    force_option,
    json_option,
    positive_int,
    theorem_options,
)
from verify.cli.text import text_table
from verify.errors import InputError
from verify.jsontext import dumps


def _cmd_tune(args: argparse.Namespace) -> int:
    import tomllib

    from verify.tune import TuningOptions, check_destination, tune, write_case, write_gains

    case = named_case(args.case)
    target, replace = output_target(
        args.out, f"{case.name}-{args.theorem}-tuned.toml", "--out", args.force
    )
    gains_out = None
    if args.gains_out is not None:
        gains_out = output_target(args.gains_out, "", "--gains-out", args.force)[0]
    # the model path as the case file writes it (the loaded case holds it resolved)
    written_model = tomllib.loads(Path(case.path).read_text(encoding="utf-8"))["case"]["model"]
    check_destination(written_model, case.path, target)
    require_corner_memory(case.model, str(case.model.path))
    with constants_then(args, case, f"tune {args.theorem} ({args.objective})") as (_, constants):
        options = TuningOptions(
            objective=args.objective,
            margin=args.margin,
            caps=parse_caps(args.cap),
            tol=checked_tolerance(args.tol),
            free_lambda_p=args.free_lambda_p,
            reading=args.reading,
        )
        result = tune(case, args.theorem, options, constants=constants)
    written = write_case(result, target, force=replace) if result.verified else None
    if written and gains_out is not None:
        gains_out = write_gains(result, gains_out, force=args.force)
    if args.json:
        data = result.to_json()
        data["written"] = str(written) if written else None
        data["gains_written"] = str(gains_out) if written and gains_out else None
        print(dumps(data, indent=2, default=str))
    else:
        print(result.summary())
        if written:
            print(f"wrote {written} (re-checked: {args.theorem} holds)")
            if gains_out is not None:
                print(f"wrote {gains_out} (the tuned gains alone; verify check CASE --gains)")
        else:
            print(f"no case file written: {result.status}, not verified by a re-check")
    return 0 if result.verified else 1


def add_tune(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify tune CASE --theorem ID``."""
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
    p.add_argument("--tol", type=float, default=1e-3, help=TOL_HELP)
    p.add_argument(
        "--free-lambda-p", action="store_true", help="also search lambda_p (Sadegh et al.'s laws)"
    )
    p.add_argument(
        "--out",
        metavar="FILE",
        help="tuned case file (default reports/CASE-THEOREM-tuned.toml; never replaced "
        "without --force)",
    )
    p.add_argument(
        "--gains-out",
        metavar="FILE",
        help="also write the tuned gains alone, TOML (or JSON for .json), for --gains",
    )
    force_option(p)
    json_option(p)
    theorem_options(p)
    p.set_defaults(func=_cmd_tune)


def _cmd_region(args: argparse.Namespace) -> int:
    from verify.region import check_arguments, plot_region, region_map

    case = named_case(args.case)
    require_theorem_of(case, args.theorem, "--theorem")
    tuned = _tuned_gains(case, args.tuned) if args.tuned else None
    out, replace = None, False
    if args.out is not None or not args.json:
        if args.out is not None and Path(args.out).suffix not in (".svg", ".png"):
            raise InputError("<command line>", "--out", "the figure must be a .svg or .png file")
        out, replace = output_target(
            args.out, f"{case.name}-{args.theorem}-region.svg", "--out", args.force
        )
    # the grid the map is drawn on, checked before its constants are bounded
    grid = {
        "x": args.x,
        "y": args.y,
        "ranges": args.range,
        "size": args.size,
        "reading": args.reading,
    }
    check_arguments(case, args.theorem, **grid)
    stage = f"map {args.theorem} ({args.size} x {args.size} cells)"
    with constants_then(args, case, stage) as (progress, constants):
        region = region_map(
            case, args.theorem, constants, tuned=tuned, max_cells=args.max_cells, **grid
        )
        if out is not None:
            progress.stage(f"draw {out}")
            plot_region(region, out, replace=replace)
    if args.json:
        data = region.to_json()
        data["figure"] = None if out is None else str(out)
        print(dumps(data, indent=2))
        return 0
    x, y = region.x, region.y
    print(
        f"{case.name} / {region.theorem}: {x.gain} in [{x.lo:g}, {x.hi:g}], "
        f"{y.gain} in [{y.lo:g}, {y.hi:g}], {len(x.values)} x {len(y.values)} cells"
    )
    if region.reading:
        print(f"  reading of record: {region.reading} (every cell and the marked gains)")
    for tie in region.ties:
        print(f"  tie of the law the map imposes at every cell: {tie}")
    counts = {
        w: int((region.verdict == c).sum())
        for w, c in (("holds", 1), ("undecided", 0), ("fails", -1))
    }
    print("  cells: " + ", ".join(f"{n} {w}" for w, n in counts.items()))
    rows = [
        (cid, ",".join(region.depends[cid]) or "-", region.how[cid]) for cid in region.conditions
    ]
    print(text_table(("condition", "axes", "decided by"), rows))
    for name, mark in region.marks.items():
        print(f"  {name} gains at ({mark.at[0]:.6g}, {mark.at[1]:.6g}): {region.mark_text(name)}")
    failing = [f"{a} {v}" for a, v in region.assumptions.items() if v != "holds"]
    if failing:
        print(
            f"  assumptions (independent of the gains): {', '.join(failing)}, in the verdict "
            "of every cell"
        )
    print(f"  {region.seconds:.2f} s for the map; figure: {out}")
    return 0


def _tuned_gains(case, path: str):
    """``--tuned``: the gains of a tuned case file, or of a gain file (``tune --gains-out``)."""
    from verify.case import load_case, with_gains
    from verify.model.paths import existing_file, read_toml

    file = existing_file(path, "--tuned")
    if file.suffix.lower() != ".json" and "case" in read_toml(file):
        return load_case(file).gains
    return with_gains(case, file).gains


def add_region(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify region CASE --theorem ID``."""
    p.add_argument("--theorem", required=True, help="theorem id of the case to map")
    p.add_argument("--x", metavar="GAIN", help="gain on the x axis (default per theorem family)")
    p.add_argument("--y", metavar="GAIN", help="gain on the y axis (default per theorem family)")
    p.add_argument(
        "--range",
        metavar="XMIN,XMAX,YMIN,YMAX",
        help="the map's extent (default: around the case's gains and the conditions' switches)",
    )
    p.add_argument("--size", type=positive_int, default=200, help="cells per axis (default 200)")
    p.add_argument(
        "--tuned",
        metavar="FILE",
        help="a tuned case file, or a gain file (tune --gains-out), whose gains are marked",
    )
    p.add_argument(
        "--out",
        metavar="FILE",
        help="figure, .svg or .png (default reports/CASE-THEOREM-region.svg, none with --json; "
        "never replaced without --force)",
    )
    force_option(p)
    p.add_argument("--tol", type=float, default=1e-3, help=TOL_HELP)
    p.add_argument(
        "--max-cells",
        type=positive_int,
        default=2500,
        help="most cells decided one by one for a condition on both gains (default 2500)",
    )
    json_option(p, "print the grid as JSON")
    theorem_options(p)
    p.set_defaults(func=_cmd_region)
