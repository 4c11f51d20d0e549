"""The tuned case file: the case's text with its ``[gains]`` replaced, re-checked, written.

:func:`tune` is the stage's entry: the programs (:func:`verify.tune.optimise.optimise`),
then the new case file's text (:func:`case_text`: everything but the ``[gains]`` table
verbatim), then its re-check by :func:`verify.check.check_case`, which has the final word.
:func:`write_case` writes only a verified case, never over an existing file unless asked.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
from collections.abc import Mapping
from decimal import Decimal
from pathlib import Path

import numpy as np

from verify import bounds as bnd
from verify.atomic import SHARED, atomic_write, check_writable
from verify.case import Case, case_from_data
from verify.check import check_case
from verify.errors import ArgumentError, InputError
from verify.jsontext import dumps
from verify.model.paths import resolve_beside
from verify.theorems import PRINTED
from verify.tune.optimise import TuningOptions, optimise, tuning_constants
from verify.tune.result import ConditionSummary, TuneResult
from verify.tune.tomltext import gains_text, replace_table

__all__ = ["case_text", "check_destination", "tune", "write_case", "write_gains"]


def case_text(case: Case, gains: Mapping[str, np.ndarray], comment: str = "") -> str:
    """The case file's text with its ``[gains]`` table replaced, everything else verbatim."""
    return replace_table(case.path.read_text(encoding="utf-8"), "gains", gains, comment)


def tune(
    case: Case,
    theorem_id: str,
    options: TuningOptions | None = None,
    *,
    constants: Mapping[str, bnd.Bound] | None = None,
) -> TuneResult:
    """Gains for one theorem that the checker certifies, with the case file that carries them.

    Parameters
    ----------
    case : Case
    theorem_id : str
    options : TuningOptions, optional
        The objective and its settings (default ``TuningOptions()``); its ``tol`` and
        ``reading`` are also those of the re-check.
    constants : mapping of str to Bound, optional
        Precomputed :func:`tuning_constants` (computed here when not given).

    Returns
    -------
    TuneResult
        ``verified`` is True iff :func:`verify.check.check_case` on the new case
        file gives ``holds`` for the theorem.
    """
    options = options or TuningOptions()
    objective, tol, reading = options.objective, options.tol, options.reading
    if constants is None:
        constants = tuning_constants(case, theorem_id, tol=tol)
    sol = optimise(case, theorem_id, constants, options)
    # the programs' solution whole; the re-check of its case, if any, is added below
    result = TuneResult(
        case=case.name,
        theorem=theorem_id,
        objective=objective,
        source=case.path,
        **{field.name: getattr(sol, field.name) for field in dataclasses.fields(sol)},
    )
    if not sol.found:
        return result
    comment = (
        f"tuned by verify tune for {theorem_id} (objective {objective}, margin {options.margin:g}"
        + (f", --reading {reading}" if reading != PRINTED else "")
        + f"); tuned: {', '.join(sol.tuned)}"
    )
    text = case_text(case, sol.gains, comment)
    # decimals read exactly, as load_case reads the written file
    tuned_case = case_from_data(tomllib.loads(text, parse_float=Decimal), case.path)
    report = check_case(tuned_case, tol=tol, theorems=[theorem_id], reading=reading)
    checked = report.theorems[0]
    return dataclasses.replace(
        result,
        text=text,
        recheck=report,
        verified=checked.verdict == "holds",
        conditions=tuple(
            ConditionSummary(c.id, c.verdict, c.lhs.lo, c.rhs.hi, c.margin.lo, c.relation)
            for c in checked.conditions
        ),
        failing_assumptions=tuple(
            (a.id, a.verdict, a.detail) for a in checked.assumptions if a.verdict != "holds"
        ),
    )


def check_destination(model: str, source: str | os.PathLike[str], target: Path) -> None:
    """Refuse a tuned case's destination from which its model would resolve to another file.

    A case's model is looked for beside the case, then as a bundled model
    (:func:`verify.model.paths.resolve_beside`); a tuned case written in
    another folder must find the same file from there.  The CLI calls this
    before any work, :func:`write_case` again before writing.

    Raises
    ------
    InputError
        If ``model`` resolves from ``target``'s folder to no file or to
        another one than from ``source``'s.
    """
    here = resolve_beside(model, Path(source).resolve().parent).resolve()
    try:
        there = resolve_beside(model, Path(target).resolve().parent).resolve()
    except InputError:
        there = None
    if there != here:
        raise InputError(
            str(target),
            "--out",
            f"the case names its model by the relative path {model!r}; write the tuned case "
            f"next to {source} so that it still resolves",
        )


def write_gains(result: TuneResult, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write the tuned gains alone as a gain file (:func:`verify.case.with_gains` reads it):
    JSON for a ``.json`` path, else TOML; the numbers those of the tuned case file, exactly.

    Raises as :func:`write_case` does.
    """
    if not result.verified or result.text is None:
        raise ArgumentError(
            "result",
            f"refusing to write the tuned {result.case} gains: the re-check did not verify "
            f"{result.theorem} (status {result.status})",
        )
    values = tomllib.loads(result.text)["gains"]
    if Path(path).suffix.lower() == ".json":
        text = dumps(values, indent=2) + "\n"
    else:
        comment = f"gains of {result.case} tuned by verify tune for {result.theorem}"
        text = gains_text(values, comment)
    return atomic_write(
        path, text.encode("utf-8"), mode=SHARED, field="--gains-out", parents=True, replace=force
    )


def write_case(result: TuneResult, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write the tuned case atomically (mode 0644); refuse a case the re-check did not verify.

    An existing file is never replaced unless ``force``: the new file is linked
    into place, which fails if the name exists, so no check-then-write race can
    overwrite one either.  Missing folders are created.

    Raises
    ------
    ArgumentError
        If the result is not verified (a ValueError too).
    InputError
        If the case names its model by a relative path that would not
        resolve from the new file's folder, or the target cannot be written
        (a directory, an unwritable folder, an existing file without
        ``force``); nothing is written.
    """
    if not result.verified or result.text is None:
        raise ArgumentError(
            "result",
            f"refusing to write the tuned {result.case} case: the re-check did not verify "
            f"{result.theorem} (status {result.status})",
        )
    target = check_writable(path, field="--out", parents=True, replace=force)
    check_destination(tomllib.loads(result.text)["case"]["model"], result.source, target)
    return atomic_write(
        target,
        result.text.encode("utf-8"),
        mode=SHARED,
        field="--out",
        parents=True,
        replace=force,
    )
