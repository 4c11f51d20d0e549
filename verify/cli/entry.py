"""``verify``: parse the command line, run the subcommand, turn errors into exit codes."""

from __future__ import annotations

import argparse
import contextlib
import re
import sys
from collections.abc import Sequence

from verify import cache
from verify.cli.parser import build_parser
from verify.errors import ARGUMENTS, COMMAND_LINE, InputError, VerifyError
from verify.resources import format_bytes, memory_limit, set_memory_limit

PARAMETER_FLAGS = {
    "tol": "--tol",
    "budget": "--budget",
    "iterations": "--iterations",
    "scheme": "--scheme",
    "sign": "--sign",
    "reading": "--reading",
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


NUMBER_LISTS = ("--q", "--qd", "--range")
"""The options whose value is a comma-separated list of numbers."""

_NEGATIVE_LIST = re.compile(r"-[\d.][^\s]*,")


def attach_number_lists(argv: Sequence[str]) -> list[str]:
    """``--q -0.5,1.2`` as ``--q=-0.5,1.2``: argparse takes a value that starts with a minus.

    argparse reads ``-0.5`` as a negative number but ``-0.5,1.2`` as an unknown
    option, so a list whose first number is negative would need ``--q=-0.5,...``;
    a list given to one of :data:`NUMBER_LISTS` is attached to its option first.
    """
    out: list[str] = []
    items = list(argv)
    k = 0
    while k < len(items):
        item = items[k]
        following = items[k + 1] if k + 1 < len(items) else ""
        if item in NUMBER_LISTS and _NEGATIVE_LIST.match(following):
            out.append(f"{item}={following}")
            k += 2
            continue
        out.append(item)
        k += 1
    return out


def _session(args: argparse.Namespace) -> contextlib.AbstractContextManager:
    """The constants' session of one command (:func:`verify.bounds.cached.session`): one
    memory per command, so that what it reports as computed, it computed.  A command that
    bounds nothing (``bounds_nothing``, ``verify models``) has none and does not import the
    bounds engine, whose import alone takes sympy and CasADi (seconds)."""
    if getattr(args, "bounds_nothing", False):
        return contextlib.nullcontext()
    from verify.bounds import cached

    return cached.session()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a check failed, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(attach_number_lists(sys.argv[1:] if argv is None else argv))
    try:
        set_memory_limit(args.max_memory)
        cache.disable(getattr(args, "no_cache", False))
        with _session(args):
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
        cache.disable(False)
