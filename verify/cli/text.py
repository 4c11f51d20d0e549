"""Plain-text output: tables, the constants table and the check's report."""

from __future__ import annotations

from collections.abc import Sequence


def table_row(cells: Sequence[str], widths: Sequence[int]) -> str:
    padded = [str(c).ljust(w) for c, w in zip(cells, widths, strict=False)]
    return "  ".join([*padded, str(cells[-1])]).rstrip()


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Plain-text table; the last column is left unpadded so long text wraps freely."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header) - 1)]
    lines = [table_row(row, widths) for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * len(header[-1]))
    return "\n".join(lines)


def _stop_flag(b) -> str:
    """The ``stopped by`` cell: anything but "tolerance" is flagged as short of the gap."""
    if b.stopped_by == "tolerance":
        return "tolerance"
    if b.reason:
        return f"{b.stopped_by} (NOT FINITE)"
    return f"{b.stopped_by} (gap > tol)"


def constants_table(constants) -> str:
    from verify.check import number_text

    rows = []
    notes = [f"{name}: {b.reason}" for name, b in constants.items() if b.reason]
    for name, b in constants.items():
        witness = ", ".join(f"{k}={v:.4g}" for k, v in b.witness.items())
        rows.append(
            (
                name,
                number_text(b.lower),
                number_text(b.estimate),
                number_text(b.upper),
                f"{b.gap:.1e}",
                "-" if b.source == "cache" else f"{b.seconds:.2f}",  # not spent by this run
                b.source,
                str(b.boxes),
                _stop_flag(b),
                witness,
            )
        )
    table = text_table(
        (
            "constant",
            "lower",
            "estimate",
            "upper",
            "gap",
            "s",
            "source",
            "boxes",
            "stopped by",
            "witness",
        ),
        rows,
    )
    return "\n".join([table, *(f"  ! {n}" for n in notes)])


CONDITION_HEADER = (
    "condition",
    "lhs (low end)",
    "rel",
    "rhs (high end)",
    "margin (low end)",
    "margin interval",
    "verdict",
    "note",
)


def condition_rows(result) -> list[tuple[str, ...]]:
    """The check table's rows of one theorem: the numbers the margin is computed from.

    The margin's unfavourable (low) end is ``lhs.lo - rhs.hi`` rounded down, so those
    two ends are printed beside it; an exact margin says so, an equality decided exactly
    reads ``=`` and ``0 (exact)``, and an interval margin shows its interval.
    """
    from verify.check import number_text

    rows = []
    for c in result.conditions:
        relation = "=" if c.tight else c.relation
        if c.tight:
            margin, interval = "0 (exact)", ""
        elif c.margin.is_exact:
            margin, interval = f"{number_text(c.margin.lo)} (exact)", ""
        else:
            margin = number_text(c.margin.lo)
            interval = f"[{number_text(c.margin.lo)}, {number_text(c.margin.hi)}]"
        note = c.note
        if c.readings:
            both = ", ".join(f"{name}: {v}" for name, v in c.readings.items())
            note = f"{both} (readings differ)" + (f"; {note}" if note else "")
        rows.append(
            (
                c.id,
                number_text(c.lhs.lo),
                relation,
                number_text(c.rhs.hi),
                margin,
                interval,
                c.verdict,
                note,
            )
        )
    return rows


def check_text(report) -> str:
    from verify.check import number_text

    case = report.case
    out = [f"{case.name}: {case.title}", f"model: {case.model.name}"]
    if case.gains_file is not None:
        path, digest = case.gains_file
        out.append(f"gains: from {path} (SHA-256 {digest}), in place of the case's own")
    for t in report.theorems:
        out.append("")
        out.append(f"== {t.id}: {t.theorem.title} -> {t.verdict.upper()}")
        out.append(f"   {t.theorem.paper}; {t.theorem.source}")
        line = t.reading_text()
        if line:
            out.append(f"   {line}")
        rows = [(a.id, a.verdict, a.detail) for a in t.assumptions]
        out.append(text_table(("assumption", "verdict", "detail"), rows))
        out.append(text_table(CONDITION_HEADER, condition_rows(t)))
        if t.quantities:
            undefined = t.undefined()
            text = ", ".join(
                f"{k} = {number_text(v.est)}" for k, v in t.quantities.items() if k not in undefined
            )
            out.append(f"   quantities: {text}")
            for reason in dict.fromkeys(undefined.values()):
                names = ", ".join(k for k, r in undefined.items() if r == reason)
                out.append(f"   n/a: {names}: {reason}")
    if report.audit:
        out.append("")
        out.append("reported constants (audit):")
        rows = [(a.name, f"{a.reported:g}", a.kind, a.verdict, a.detail) for a in report.audit]
        out.append(text_table(("constant", "reported", "kind", "verdict", "detail"), rows))
    out.append("")
    out.append("certified constants:")
    out.append(constants_table(report.constants))
    out.append("")
    out.append("assumptions made about the case:")
    out.extend(f"  - {a}" for a in report.assumptions_made)
    verdicts = ", ".join(f"{t.id}: {t.verdict_text()}" for t in report.theorems)
    out.append("")
    out.append(f"verdict: {verdicts} ({report.seconds:.1f} s, tol {report.tol:g})")
    return "\n".join(out)
