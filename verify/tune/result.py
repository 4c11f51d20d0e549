"""What tune returns: the programs' solution, and the tuned case with its re-check."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from verify.check import CheckReport, number_text
from verify.tune.programs import SIGNIFICANT
from verify.tune.tomltext import format_value

__all__ = ["ConditionSummary", "Solution", "TuneResult", "nearest"]


def nearest(x: float) -> float:
    """``x`` rounded to ``SIGNIFICANT`` significant digits."""
    return float(f"{x:.{SIGNIFICANT}g}")


@dataclass(frozen=True)
class ConditionSummary:
    """What bound one condition met in the re-check (unfavourable ends)."""

    id: str
    verdict: str
    lhs: float
    rhs: float
    margin: float
    relation: str

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Solution:
    """Outcome of the programs alone, before any case is written or re-checked.

    Attributes
    ----------
    status : str
        Clarabel's status through cvxpy (``optimal``, ``infeasible``, ...), or
        ``oracle_failed`` when the checker's conditions could not be met under the caps, or
        ``undecided`` when the only conditions in the way read a quantity with no finite
        bracket (their removal restores feasibility, but they conflict with nothing).
    gains : dict of str to numpy.ndarray
        The whole ``[gains]`` table, the tuned entries replaced.
    tuned : tuple of str
    objective_value : float or None
    conflicts : tuple of str
        When infeasible: the conditions (or ``cap:NAME``) whose removal makes it feasible.
    notes : tuple of str
    seconds : float
    """

    status: str
    gains: dict[str, np.ndarray]
    tuned: tuple[str, ...]
    objective_value: float | None
    conflicts: tuple[str, ...]
    notes: tuple[str, ...]
    seconds: float

    @property
    def found(self) -> bool:
        """True when gains meeting the program (and the checker's conditions) were found."""
        return self.status in ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class TuneResult(Solution):
    """Tuned gains, the case file that carries them and its re-check.

    The programs' :class:`Solution` (its ``gains`` the whole ``[gains]`` table of the
    new case, its ``seconds`` the time of the programs and searches, not of the
    constants nor of the re-check) with the case it was found for and that case's
    re-check.  Where the programs found no gains there is no new case: ``text`` to
    ``failing_assumptions`` keep their defaults.

    Attributes
    ----------
    case, theorem, objective : str
    source : pathlib.Path
        The original case file (base of a relative model path).
    text : str or None
        TOML of the new case (the original with ``[gains]`` replaced).
    recheck : verify.check.CheckReport or None
    verified : bool
        True iff the re-check gives ``holds`` for the theorem.
    conditions : tuple of ConditionSummary
    failing_assumptions : tuple of (str, str, str)
        Assumptions the re-check does not find to hold: id, verdict ("fails"
        or "undecided") and the reason.  No gains can mend these: they do
        not depend on the gains.
    """

    case: str
    theorem: str
    objective: str
    source: Path
    text: str | None = None
    recheck: CheckReport | None = None
    verified: bool = False
    conditions: tuple[ConditionSummary, ...] = ()
    failing_assumptions: tuple[tuple[str, str, str], ...] = ()

    def to_json(self) -> dict[str, Any]:
        """JSON form (gains as nested lists, the re-check's theorem result in full)."""
        theorem = None
        if self.recheck is not None:
            theorem = next(t for t in self.recheck.theorems if t.id == self.theorem).to_json()
        return {
            "case": self.case,
            "theorem": self.theorem,
            "objective": self.objective,
            "status": self.status,
            "verified": self.verified,
            "gains": {k: np.asarray(v).tolist() for k, v in self.gains.items()},
            "tuned": list(self.tuned),
            "conditions": [c.to_json() for c in self.conditions],
            "failing_assumptions": [
                {"id": a, "verdict": v, "detail": d} for a, v, d in self.failing_assumptions
            ],
            "conflicts": list(self.conflicts),
            "notes": list(self.notes),
            "objective_value": self.objective_value,
            "seconds": self.seconds,
            "recheck": theorem,
            "case_text": self.text,
        }

    def summary(self) -> str:
        """Plain-text report for the command line."""
        word = "verified" if self.verified else "NOT verified"
        lines = [f"{self.case} / {self.theorem} ({self.objective}): {self.status}, {word}"]
        for name in self.tuned:
            lines.append(f"  {name} = {format_value(np.vectorize(nearest)(self.gains[name]))}")
        for c in self.conditions:
            lines.append(
                f"  [{c.verdict}] {c.id}: {number_text(c.lhs)} {c.relation} {number_text(c.rhs)} "
                f"(margin {number_text(c.margin)})"
            )
        for aid, verdict, detail in self.failing_assumptions:
            if verdict == "fails":
                lines.append(f"  assumption {aid} fails (no gains can mend it): {detail}")
            else:
                lines.append(
                    f"  assumption {aid} is {verdict} (it does not depend on the gains, so tuning "
                    f"cannot decide it; it is not known to fail): {detail}"
                )
        if self.recheck is not None:
            line = next(t for t in self.recheck.theorems if t.id == self.theorem).reading_text()
            if line:
                lines.append(f"  re-check: {line}")
        if self.conflicts:
            lines.append(f"  conflicting conditions: {', '.join(self.conflicts)}")
        lines.extend(f"  note: {n}" for n in self.notes)
        lines.append(f"  {self.seconds:.3f} s")
        return "\n".join(lines)
