"""The argument parser: global options, then each subcommand as its module adds it."""

from __future__ import annotations

import argparse
import re
from typing import NoReturn

from verify.cli import certify, describe, gains, runs
from verify.cli.options import exit_codes, memory_option, quiet_option

COMMANDS = (
    describe.add_models,
    describe.add_show,
    describe.add_theorems,
    certify.add_bounds,
    certify.add_check,
    runs.add_simulate,
    gains.add_tune,
    gains.add_region,
    runs.add_report,
    describe.add_dynamics,
    describe.add_properties,
)
"""Who adds each subcommand, in the order ``verify --help`` lists them."""


class _Parser(argparse.ArgumentParser):
    """Argparse whose usage errors are one line, in the format of every other bad input
    (``verify: error: <command line>: --budget: must be ...``), not a usage block; the
    subcommands' parsers are of this class too (``add_subparsers`` takes the parent's)."""

    def error(self, message: str) -> NoReturn:
        named = re.fullmatch(r"argument ([^:]+): (.*)", message, re.DOTALL)
        text = f"{named[1].split('/')[0]}: {named[2]}" if named else message
        self.exit(2, f"verify: error: <command line>: {text}\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``verify`` and its subcommands (built anew for each run of :func:`main`)."""
    parser = _Parser(
        prog="verify",
        description="Certify the convergence conditions of learning controllers for robots.",
        epilog=exit_codes(
            "done (a check: every theorem holds)",
            "a theorem fails or is undecided, a simulation diverges or a tuned case is not "
            "verified",
        )
        + "; 'verify COMMAND --help' gives each command's own.",
    )
    from verify import __version__

    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    quiet_option(parser, False)
    parser.add_argument("--version", action="version", version=f"verify {__version__}")
    memory_option(parser, None)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in COMMANDS:
        add(sub)
    for p in sub.choices.values():
        # also accepted after the subcommand; SUPPRESS keeps a value given before it
        memory_option(p, argparse.SUPPRESS)
        quiet_option(p, argparse.SUPPRESS)
    return parser
