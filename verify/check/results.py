"""The results of a check: one type per thing decided, each with its JSON form.

:class:`ConditionResult` (a condition's outcome with its statement, numbers
line, dependencies and note), :class:`AssumptionResult`,
:class:`TheoremResult` (a theorem's verdict, its conditions and assumptions,
its quantities), :class:`AuditResult` (a constant a paper reports, against
the certified one) and :class:`CheckReport` (everything
:func:`verify.check.check_case` established about a case).  A condition's
JSON gives ``lhs``, ``rhs`` and ``margin`` at the unfavourable end, the
intervals beside; the relative margin (the margin over the larger side)
orders the conditions by tightness.  Nothing here computes: the types only
hold and render.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from fnmatch import fnmatch
from typing import Any, ClassVar

from verify import bounds as bnd
from verify.case import Case
from verify.theorems import PRINTED, Outcome, Theorem, Value

__all__ = [
    "AssumptionResult",
    "AuditResult",
    "CheckReport",
    "ConditionResult",
    "TheoremResult",
]


@dataclass(frozen=True)
class ConditionResult(Outcome):
    """One evaluated condition: the instance's :class:`verify.theorems.Outcome` with the
    statement, the numbers line, the dependencies and a note."""

    latex: str
    numbers: str
    source: str
    note: str
    needs: tuple[str, ...] = ()
    readings: dict[str, str] = field(default_factory=dict)
    """The verdict under each reading of the theorem, where they differ (else empty)."""

    def to_json(self) -> dict[str, Any]:
        """JSON form; ``lhs``/``rhs``/``margin`` at the unfavourable end, intervals beside;
        ``readings`` (the verdict under each reading) where the readings differ."""
        data = {
            "id": self.id,
            "latex": self.latex,
            "numbers": self.numbers,
            "source": self.source,
            "lhs": self.lhs.lo,
            "rhs": self.rhs.hi,
            "margin": self.margin.lo,
            "relative_margin": _relative(self.margin.lo, self.lhs, self.rhs),
            "relation": self.relation,
            "verdict": self.verdict,
            "tight": self.tight,
            "note": self.note,
            "needs": list(self.needs),
            "intervals": {
                "lhs": self.lhs.to_json(),
                "rhs": self.rhs.to_json(),
                "margin": self.margin.to_json(),
            },
        }
        if self.readings:
            data["readings"] = dict(self.readings)
        return data


def _relative(margin: float, lhs: Value, rhs: Value) -> float:
    scale = max(abs(lhs.est), abs(rhs.est), 1e-300)
    return margin / scale


class _Record:
    """A result whose JSON form is its fields, in their order, but the ``unlisted`` ones."""

    unlisted: ClassVar[tuple[str, ...]] = ()

    def to_json(self) -> dict[str, Any]:
        """JSON form: the fields, but the ``unlisted`` ones."""
        return {k: v for k, v in dataclasses.asdict(self).items() if k not in self.unlisted}


@dataclass(frozen=True)
class AssumptionResult(_Record):
    """One decided assumption."""

    id: str
    latex: str
    source: str
    verdict: str
    detail: str


@dataclass(frozen=True)
class TheoremResult:
    """Verdict of one theorem on a case."""

    theorem: Theorem
    verdict: str
    assumptions: tuple[AssumptionResult, ...]
    conditions: tuple[ConditionResult, ...]
    quantities: dict[str, Value]
    readings: dict[str, str] = field(default_factory=dict)
    """The theorem's verdict under each reading, where they differ (else empty); its
    :attr:`verdict` is that of the reading of record, ``theorem.read_as``."""

    @property
    def id(self) -> str:
        """The theorem id."""
        return self.theorem.id

    @property
    def verdicts(self) -> dict[str, str]:
        """Verdict of each assumption and condition by id."""
        return {r.id: r.verdict for r in (*self.assumptions, *self.conditions)}

    def reading_text(self) -> str | None:
        """The reading of record and what the others give, in words (None: one reading).

        E.g. "reading of record: printed (undecided); the derived reading: holds (readings
        differ on split_exists)".
        """
        theorem = self.theorem
        if not theorem.readings:
            return None
        others = [r for r in theorem.readings if r != theorem.read_as]
        record = f"reading of record: {theorem.read_as}"
        if theorem.read_as != PRINTED:
            record += f" (--reading {theorem.read_as})"
        differ = [c.id for c in self.conditions if c.readings]
        if not self.readings:
            same = f"{record}; the {', '.join(others)} reading gives the same"
            if differ:
                return f"{same} theorem verdict, but differs on {', '.join(differ)}"
            return f"{same} verdicts"
        gives = ", ".join(f"the {r} reading: {self.readings[r]}" for r in others)
        return f"{record} ({self.verdict}); {gives} (readings differ on {', '.join(differ)})"

    def verdict_text(self) -> str:
        """The verdict, with the other readings' where they differ ("undecided (printed
        reading; derived reading: holds)")."""
        if not self.readings:
            return self.verdict
        others = [r for r in self.theorem.readings if r != self.theorem.read_as]
        gives = ", ".join(f"{r} reading: {self.readings[r]}" for r in others)
        return f"{self.verdict} ({self.theorem.read_as} reading; {gives})"

    def undefined(self) -> dict[str, str]:
        """The quantities with no value, each with why: its own reason (e.g. "no split
        exists"), or that of the first undefined quantity it reads, in definition order."""
        reasons: dict[str, str] = {}
        for quantity in self.theorem.quantities:
            value = self.quantities.get(quantity.id)
            if value is None or not math.isnan(value.est):
                continue
            if quantity.expr is not None:
                read = sorted(str(s) for s in quantity.expr.free_symbols)
            else:
                read = [n for n in reasons if any(fnmatch(n, p) for p in quantity.inputs)]
            inherited = next((reasons[n] for n in read if n in reasons), "")
            reasons[quantity.id] = quantity.undefined or inherited or "not defined at these numbers"
        return reasons

    @property
    def tightest(self) -> ConditionResult | None:
        """The condition with the smallest relative margin."""
        if not self.conditions:
            return None
        return min(self.conditions, key=lambda c: _relative(c.margin.lo, c.lhs, c.rhs))

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        t = self.theorem
        return {
            "id": t.id,
            "title": t.title,
            "paper": t.paper,
            "source": t.source,
            "law": t.law,
            "verdict": self.verdict,
            "conclusion": t.conclusion,
            "reading": list(t.reading),
            **(
                {
                    "reading_of_record": t.read_as,
                    "readings": {name: list(notes) for name, notes in t.readings.items()},
                    "verdicts_by_reading": dict(self.readings),
                }
                if t.readings
                else {}
            ),
            "assumptions": [a.to_json() for a in self.assumptions],
            "conditions": [c.to_json() for c in self.conditions],
            "quantities": {k: v.to_json() for k, v in self.quantities.items()},
        }

    def _repr_html_(self) -> str:
        """The verdict, each condition and each assumption with its reason, as a table.

        A condition's row shows the ends its margin is computed from, as the
        command line's table does: ``lhs.lo - rhs.hi``, rounded down.
        """
        from verify.tables import html_table, number

        header = ("condition", "lhs (low end)", "rel", "rhs (high end)", "margin", "verdict", "why")
        rows = [
            (
                c.id,
                number(c.lhs.lo),
                "=" if c.tight else c.relation,
                number(c.rhs.hi),
                "0 (exact)" if c.tight else number(c.margin.lo),
                c.verdict,
                c.note,
            )
            for c in self.conditions
        ]
        rows += [(a.id, "", "", "", "", a.verdict, a.detail) for a in self.assumptions]
        caption = f"{self.id}: {self.theorem.title}: {self.verdict}"
        return html_table(header, rows, caption=caption)


@dataclass(frozen=True)
class AuditResult(_Record):
    """Whether a constant reported by a paper is a valid bound of the right kind."""

    name: str
    reported: float
    kind: str
    verdict: str
    detail: str

    # the name keys the audit in CheckReport.to_json
    unlisted = ("name",)


@dataclass(frozen=True)
class CheckReport:
    """Everything :func:`check_case` established about a case."""

    case: Case
    theorems: tuple[TheoremResult, ...]
    constants: dict[str, bnd.Bound]
    audit: tuple[AuditResult, ...]
    assumptions_made: tuple[str, ...]
    seconds: float
    tol: float
    envelope: Any = field(repr=False, default=None)
    budget: int = bnd.DEFAULT_BUDGET

    @property
    def holds(self) -> bool:
        """True when every theorem holds."""
        return all(t.verdict == "holds" for t in self.theorems)

    @property
    def verdict(self) -> str:
        """Every theorem holds: "holds"; one fails: "fails"; else "undecided"."""
        verdicts = {t.verdict for t in self.theorems}
        if verdicts == {"holds"}:
            return "holds"
        return "fails" if "fails" in verdicts else "undecided"

    def to_json(self, timings: bool = True) -> dict[str, Any]:
        """``{"case", "model", "theorems": [...], "constants": {...}, ...}``.

        Without ``timings`` the seconds are left out, so that the dict depends
        only on the inputs and the budget (byte-identical under any load).
        """
        data = {
            "case": self.case.name,
            "model": self.case.model.name,
            "gains_file": (
                None
                if self.case.gains_file is None
                else dict(zip(("path", "sha256"), self.case.gains_file, strict=True))
            ),
            "theorems": [t.to_json() for t in self.theorems],
            "constants": {k: v.to_json(timings) for k, v in self.constants.items()},
            "audit": {a.name: a.to_json() for a in self.audit},
            "assumptions_made": list(self.assumptions_made),
            "tol": self.tol,
            "budget": self.budget,
        }
        if timings:
            data["seconds"] = self.seconds
        return data

    def _repr_html_(self) -> str:
        """The verdict, each theorem's table (:meth:`TheoremResult._repr_html_`), then the
        constants (notebooks)."""
        import html

        from verify.tables import CONSTANTS_HEADER, constants_rows, html_table

        parts = [f"<p><b>{html.escape(self.case.name)}</b>: {self.verdict}</p>"]
        parts += [t._repr_html_() for t in self.theorems]
        parts.append(
            html_table(CONSTANTS_HEADER, constants_rows(self.constants), caption="constants")
        )
        return "".join(parts)
