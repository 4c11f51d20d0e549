"""The tuned case file: the case's text with its ``[gains]`` replaced, re-checked, written.

:func:`tune` is the stage's entry: the programs (:func:`verify.tune.optimise.optimise`),
then the new case file's text (:func:`case_text`: everything but the ``[gains]`` table
verbatim), then its re-check by :func:`verify.check.check_case`, which has the final word.
:func:`write_case` writes only a verified case, never over an existing file unless asked.
"""

from __future__ import annotations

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
from verify.theorems import PRINTED
from verify.tune.optimise import optimise, tuning_constants
from verify.tune.result import ConditionSummary, TuneResult
from verify.tune.tomltext import replace_table

__all__ = ["case_text", "check_destination", "tune", "write_case"]


def case_text(case: Case, gains: Mapping[str, np.ndarray], comment: str = "") -> str:
    """The case file's text with its ``[gains]`` table replaced, everything else verbatim."""
    return replace_table(case.path.read_text(encoding="utf-8"), "gains", gains, comment)


def tune(
    case: Case,
    theorem_id: str,
    *,
    objective: str = "nearest",
    margin: float = 1e-3,
    caps: Mapping[str, float] | None = None,
    tol: float = 1e-3,
    constants: Mapping[str, bnd.Bound] | None = None,
    errors: tuple[float, float] | None = None,
    free_lambda_p: bool = False,
    reading: str = PRINTED,
) -> TuneResult:
    """Gains for one theorem that the checker certifies, with the case file that carries them.

    Parameters
    ----------
    case : Case
    theorem_id : str
    objective : {"nearest", "gains", "trace", "torque", "margin"}
        See the module docstring.
    margin : float
        Positive; relative on scalar conditions, absolute on eigenvalue conditions.
    caps : mapping of str to float, optional
        Gain name -> largest allowed lambda_max (required by ``"margin"``).
    tol : float
        Relative gap of the certified constants (also of the re-check).
    constants : mapping of str to Bound, optional
        Precomputed :func:`tuning_constants` (computed here when not given).
    errors : (float, float), optional
        Error envelope of the torque objective.
    free_lambda_p : bool
        Sadegh laws: search lambda_p too instead of keeping the case's.
    reading : str
        The reading of record (:data:`verify.theorems.READINGS`) of the program and of the
        re-check: the printed one by default.

    Returns
    -------
    TuneResult
        ``verified`` is True iff :func:`verify.check.check_case` on the new case
        file gives ``holds`` for the theorem.
    """
    if constants is None:
        constants = tuning_constants(case, theorem_id, tol=tol)
    sol = optimise(
        case,
        theorem_id,
        constants,
        objective=objective,
        margin=margin,
        caps=caps,
        errors=errors,
        tol=tol,
        free_lambda_p=free_lambda_p,
        reading=reading,
    )
    text, report, conditions, failing = None, None, (), ()
    verified = False
    if sol.found:
        comment = (
            f"tuned by verify tune for {theorem_id} (objective {objective}, margin {margin:g}"
            + (f", --reading {reading}" if reading != PRINTED else "")
            + f"); tuned: {', '.join(sol.tuned)}"
        )
        text = case_text(case, sol.gains, comment)
        # decimals read exactly, as load_case reads the written file
        tuned_case = case_from_data(tomllib.loads(text, parse_float=Decimal), case.path)
        report = check_case(tuned_case, tol=tol, theorems=[theorem_id], reading=reading)
        result = report.theorems[0]
        verified = result.verdict == "holds"
        conditions = tuple(
            ConditionSummary(c.id, c.verdict, c.lhs.lo, c.rhs.hi, c.margin.lo, c.relation)
            for c in result.conditions
        )
        failing = tuple((a.id, a.detail) for a in result.assumptions if a.verdict != "holds")
    return TuneResult(
        case=case.name,
        theorem=theorem_id,
        objective=objective,
        status=sol.status,
        gains=sol.gains,
        tuned=sol.tuned,
        text=text,
        recheck=report,
        verified=verified,
        conditions=conditions,
        failing_assumptions=failing,
        conflicts=sol.conflicts,
        notes=sol.notes,
        objective_value=sol.objective_value,
        seconds=sol.seconds,
        source=case.path,
    )


def check_destination(model: str, source: str | os.PathLike[str], target: Path) -> None:
    """Refuse a tuned case's destination from which its model would not resolve.

    A case naming its model by a relative path (``model = "x.toml"`` or a path
    with a folder) must sit beside the case it was tuned from; the CLI calls
    this before any work, :func:`write_case` again before writing.

    Raises
    ------
    InputError
        If ``model`` is relative and ``target`` is not in ``source``'s folder.
    """
    relative = model.endswith(".toml") or "/" in model
    if relative and Path(target).resolve().parent != Path(source).resolve().parent:
        raise InputError(
            str(target),
            "--out",
            f"the case names its model by the relative path {model!r}; write the tuned case "
            f"next to {source} so that it still resolves",
        )


def write_case(result: TuneResult, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write the tuned case atomically (mode 0644); refuse a case the re-check did not verify.

    An existing file is never replaced unless ``force``: the new file is linked
    into place, which fails if the name exists, so no check-then-write race can
    overwrite one either.

    Raises
    ------
    ArgumentError
        If the result is not verified (a ValueError too).
    InputError
        If the case names its model by a relative path that would not
        resolve from the new file's folder, or the target cannot be written
        (a directory, a missing or unwritable folder); nothing is written.
    FileExistsError
        If ``path`` exists and ``force`` is not set.
    """
    if not result.verified or result.text is None:
        raise ArgumentError(
            "result",
            f"refusing to write the tuned {result.case} case: the re-check did not verify "
            f"{result.theorem} (status {result.status})",
        )
    target = check_writable(path, field="--out")
    check_destination(tomllib.loads(result.text)["case"]["model"], result.source, target)
    return atomic_write(
        target, result.text.encode("utf-8"), mode=SHARED, field="--out", replace=force
    )
