"""What the subcommands read: models and cases by name or path, option values, progress."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

from verify.errors import InputError


def require_theorem_of(case, theorem_id: str | None, option: str) -> None:
    """Refuse an ``option`` naming a theorem the case does not list (None names none)."""
    if theorem_id is not None and theorem_id not in case.theorems:
        raise InputError(
            "<command line>",
            option,
            f"{theorem_id!r} is not a theorem of {case.name} ({', '.join(case.theorems)})",
        )


def output_target(given: str | None, default: str, option: str, force: bool) -> tuple[Path, bool]:
    """Where a command writes, and whether it may replace a file there; checked before the work.

    One policy for every command: a file the user names (``option``) is
    never replaced without ``--force``; what no option names goes to
    ``reports/`` (:data:`verify.atomic.OUTPUT_FOLDER`), the toolkit's own
    folder, where it is regenerated.  Missing folders are created.
    """
    from verify.atomic import OUTPUT_FOLDER, check_writable

    replace = force or given is None
    target = Path(given) if given is not None else OUTPUT_FOLDER / default
    return check_writable(target, field=option, parents=True, replace=replace), replace


def show_progress(args: argparse.Namespace):
    """The command's progress on stderr (:mod:`verify.progress`), silent with ``--quiet``."""
    from verify.progress import Progress

    return Progress(quiet=getattr(args, "quiet", False))


@contextmanager
def constants_then(args: argparse.Namespace, case, stage: str):
    """The progress (:func:`show_progress`) of a command that works on one theorem's gains
    (tune, region): the certified constants the theorem ``args.theorem`` of the case uses,
    bounded first with their bars (the command reuses them), then its ``stage``; yields the
    progress and the constants."""
    from verify.check import case_constants
    from verify.theorems import get_theorem

    with show_progress(args) as progress:
        theorem = get_theorem(args.theorem, base_law=case.base_law, file=str(case.path))
        constants = case_constants(
            case, set(theorem.constants), tol=checked_tolerance(args.tol), progress=progress
        )[0]
        progress.stage(stage)
        yield progress, constants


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


def named_model(name: str):
    from verify.model import load_model
    from verify.model.files import resolve_path

    path = resolve_path(name)
    _note_shadowed(name, path)
    return load_model(path)


def named_case(name: str, gains: str | None = None):
    """The case a command names, with the gains of the gain file ``gains`` (``--gains``)
    when given, its theorems and gains validated before any work.

    ``-`` (standard input) is refused: a case is read with its folder, against
    which the model path it names resolves.
    """
    from verify.case import load_case, resolve_case, with_gains
    from verify.check import validate_case

    if name == "-":
        raise InputError(
            "<command line>",
            "CASE",
            "a case is not read from standard input: it names its model by a path relative "
            "to its own folder; write it to a file and name that",
        )
    path = resolve_case(name)
    _note_shadowed(name, path)
    case = load_case(path)
    if gains is not None:
        case = with_gains(case, gains)
    validate_case(case)
    return case


def named_model_or_case(name: str):
    """A case when ``name`` is one, else a model; returns (model, case or None)."""
    from verify.case import bundled_cases
    from verify.model.files import read_toml, resolve_path, spelled_as_path

    if not spelled_as_path(name) and name in bundled_cases():
        case = named_case(name)
        return case.model, case
    path = resolve_path(name)
    _note_shadowed(name, path)
    if path.suffix.lower() != ".urdf" and "case" in read_toml(path):
        case = named_case(str(path))
        return case.model, case
    return named_model(str(path)), None


def require_corner_memory(model, file: str) -> None:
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


def checked_tolerance(text: float) -> float:
    if not (text > 0 and text < 1):
        raise InputError("<command line>", "--tol", f"must be in (0, 1), got {text}")
    return text


def parse_caps(items: Sequence[str] | None) -> dict[str, float] | None:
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


def parse_numbers(text: str | None, n: int, option: str) -> list[float]:
    if text is None:
        return [0.0] * n
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError("<command line>", option, f"expected {n} numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise InputError("<command line>", option, f"expected {n} finite numbers, got {text!r}")
    return values
