"""Options and argument types shared by several subcommands, and their exit codes."""

from __future__ import annotations

import argparse

from verify.errors import ArgumentError
from verify.resources import parse_bytes

TOL_HELP = "relative gap to which the constants are bounded (default 1e-3)"
EXIT_CODES = "exit codes: 0 done, 2 bad input (one line on stderr; --debug for the traceback)"


def exit_codes(holds: str, fails: str) -> str:
    """The epilog of a command whose exit code 1 means something: what 0 and 1 say, then 2."""
    return f"exit codes: 0 {holds}, 1 {fails}, 2 bad input"


def quiet_option(parser: argparse.ArgumentParser, default) -> None:
    parser.add_argument(
        "--quiet",
        action="store_true",
        default=default,
        help="no progress on stderr (default: a bar on a terminal, else one line per stage)",
    )


def work_options(p: argparse.ArgumentParser) -> None:
    """``--budget``, ``--json`` and ``--no-timings`` of the commands that bound constants."""
    from verify.defaults import DEFAULT_BUDGET, GRAPH_BUDGET

    p.add_argument(
        "--budget",
        type=_budget,
        default=None,
        help="boxes per constant for the branch and bound (default "
        f"{DEFAULT_BUDGET} for a closed-form model, {GRAPH_BUDGET} for a URDF one; a "
        "constant stopped by it is flagged 'budget (gap > tol)')",
    )
    json_option(p)
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="leave the seconds out of the JSON (the rest depends only on the inputs)",
    )


def json_option(p: argparse.ArgumentParser, help: str = "print JSON") -> None:
    """``--json``: the result as JSON in place of the text."""
    p.add_argument("--json", action="store_true", help=help)


def force_option(parser: argparse.ArgumentParser) -> None:
    """``--force``: replace the files the options name (:func:`verify.cli.inputs.output_target`)."""
    parser.add_argument(
        "--force", action="store_true", help="replace an existing file named by an option"
    )


def gains_option(p: argparse.ArgumentParser) -> None:
    """``--gains FILE``: the gains of a gain file in place of the case's own."""
    p.add_argument(
        "--gains",
        metavar="FILE",
        help="a TOML or JSON file of gains only, in the case's names and shapes, used in "
        "place of the case's [gains] (named with its SHA-256 in the output)",
    )


def theorem_options(p: argparse.ArgumentParser) -> None:
    """``--reading`` and ``--no-cache`` of the commands that decide a theorem on certified
    constants (check, tune, region, report) and of simulate (the quantities its law takes from
    the check)."""
    from verify.defaults import PRINTED, READINGS

    p.add_argument(
        "--reading",
        choices=READINGS,
        default=PRINTED,
        help="the reading of record of a formula the toolkit re-derives (Sadegh et al.'s "
        "Q12 of (3.21)): printed, as the paper prints it (default), or derived, the "
        "toolkit's weaker re-derivation; the other is shown wherever the verdicts differ",
    )
    cache_option(p)


def cache_option(p: argparse.ArgumentParser) -> None:
    """``--no-cache`` of the commands that bound constants."""
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="compute every constant, neither reading nor writing the constants cache "
        "(also VERIFY_NO_CACHE=1); within the command each is still computed once",
    )


def memory_option(parser: argparse.ArgumentParser, default) -> None:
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


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not positive")
    return value


def _budget(text: str) -> int:
    """``--budget``: a positive number of boxes per constant."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive whole number of boxes, got {text!r}")
    return value
