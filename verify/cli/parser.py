"""The argument parser: global options, then each subcommand, named, described and given its
exit codes here, its arguments added by the module that runs it."""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

from verify.cli import certify, describe, gains, runs
from verify.cli.options import EXIT_CODES, exit_codes, memory_option, quiet_option


@dataclass(frozen=True)
class Subcommand:
    """A subcommand as ``verify --help`` lists it, and the module's function adding its arguments.

    Attributes
    ----------
    name, help : str
        Its name, and its line in ``verify --help``.
    add : callable
        Adds its arguments (after ``first``) and the function that runs it: the module's own.
    first : str or None
        ``"case"`` or ``"model"``: its first argument, a bundled name or a file of that kind;
        None when ``add`` adds its first argument itself, or there is none.
    epilog : str
        Its exit codes.
    description : str or None
        The paragraph of its ``--help``, where it says more than ``help``.
    """

    name: str
    help: str
    add: Callable[[argparse.ArgumentParser], None]
    first: str | None = None
    epilog: str = EXIT_CODES
    description: str | None = None

    def add_to(self, sub: argparse._SubParsersAction) -> None:
        """Add this subcommand to the subparsers ``sub``."""
        p = sub.add_parser(
            self.name, help=self.help, description=self.description, epilog=self.epilog
        )
        if self.first is not None:
            p.add_argument(
                self.first, help=f"bundled {self.first} name or path to a {self.first} file"
            )
        self.add(p)


COMMANDS = (
    Subcommand("models", "list the bundled models", describe.add_models),
    Subcommand("show", "print a model's M, C, G", describe.add_show, first="model"),
    Subcommand("theorems", "list the theorem catalogue", describe.add_theorems),
    Subcommand(
        "bounds",
        "certified bounds of the dynamics constants",
        certify.add_bounds,
        epilog=f"{EXIT_CODES}, also for --workers or --scheduler without Dask installed "
        "(pip install 'verify[dask]') or a scheduler that cannot be reached",
    ),
    Subcommand(
        "check",
        "check a case against its theorems",
        certify.add_check,
        first="case",
        epilog=exit_codes("every theorem holds", "a theorem fails or is undecided"),
    ),
    Subcommand(
        "simulate",
        "simulate a case's closed loop over the trials",
        runs.add_simulate,
        first="case",
        epilog=exit_codes(
            "every trial finished inside the certified envelope with a Lyapunov-like sequence "
            "resolved as non-increasing",
            "otherwise (it rises or is not resolved)",
        ),
    ),
    Subcommand(
        "tune",
        "find gains the checker certifies (convex programs)",
        gains.add_tune,
        first="case",
        epilog=exit_codes(
            "a tuned case was written and its re-check holds", "no verified gains (nothing written)"
        ),
    ),
    Subcommand(
        "region",
        "map where a theorem's conditions hold over two gains",
        gains.add_region,
        first="case",
        description="Colour a grid over two gains holds / fails / undecided from the certified "
        "constants, with each condition's boundary and the case's (and tuned) gains marked.",
    ),
    Subcommand("report", "write the HTML and PDF report of a case", runs.add_report),
    Subcommand(
        "dynamics",
        "M, C, G and C qdot of a model at one state",
        describe.add_dynamics,
        first="model",
    ),
    Subcommand(
        "properties",
        "check the structural properties of a model",
        describe.add_properties,
        first="model",
        epilog=exit_codes("no property fails", "a property fails"),
    ),
)
"""The subcommands, in the order ``verify --help`` lists them."""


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
    for command in COMMANDS:
        command.add_to(sub)
    for p in sub.choices.values():
        # also accepted after the subcommand; SUPPRESS keeps a value given before it
        memory_option(p, argparse.SUPPRESS)
        quiet_option(p, argparse.SUPPRESS)
    return parser
