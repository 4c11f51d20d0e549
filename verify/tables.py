"""HTML tables of result objects, for notebooks (``_repr_html_``).

Jupyter shows an object by its ``_repr_html_`` when it has one.  The result
objects of several stages have one (:class:`verify.bounds.Bound`,
:class:`verify.check.CheckReport`, :class:`verify.simulate.SimulationResult`),
all drawn with :func:`html_table` here, a module that depends on nothing of
verify's, so that no early stage imports the report package (whose Jinja2
templates and equations are the documents', not the notebook's).  Every
cell is escaped; numbers are printed as the command line prints them (six
significant digits, never "-0", infinities spelled).
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["constants_rows", "html_table", "number"]

CONSTANTS_HEADER = ("constant", "lower", "estimate", "upper", "gap", "stopped by", "source")


def number(x: float | None, digits: int = 6) -> str:
    """``digits`` significant digits, ``-`` for None, infinities and NaN spelled, never "-0"."""
    if x is None:
        return "-"
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x + 0.0:.{digits}g}"  # + 0.0 turns -0.0 into 0.0


def html_table(
    header: Sequence[str],
    rows: Iterable[Sequence[Any]],
    *,
    caption: str | None = None,
    note: str | None = None,
) -> str:
    """An HTML table; every cell and the caption escaped.

    Parameters
    ----------
    header : sequence of str
    rows : iterable of sequences
        Cells, converted with ``str``.
    caption : str, optional
        Shown above the table.
    note : str, optional
        A last row spanning the table (e.g. "12 rows left out").

    Returns
    -------
    str
    """
    parts = ["<table>"]
    if caption:
        parts.append(f"<caption>{html.escape(caption)}</caption>")
    parts.append("<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header))
    parts.append("</tr></thead><tbody>")
    for row in rows:
        parts.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>")
    if note:
        parts.append(f'<tr><td colspan="{len(header)}">{html.escape(note)}</td></tr>')
    parts.append("</tbody></table>")
    return "".join(parts)


def constants_rows(bounds: Mapping[str, Any]) -> list[tuple[str, ...]]:
    """Rows of :data:`CONSTANTS_HEADER` for certified bounds by name (``Bound`` objects)."""
    return [
        (
            name,
            number(b.lower),
            number(b.estimate),
            number(b.upper),
            f"{b.gap:.1e}",
            b.stopped_by,
            b.source,
        )
        for name, b in bounds.items()
    ]
