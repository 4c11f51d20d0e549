"""How the report writes numbers, intervals, gains and figures into the page."""

from __future__ import annotations

import numpy as np
from markupsafe import Markup

from verify.report.svg import inline_svg
from verify.tables import number

__all__ = ["figure_markup", "gain_text", "interval", "num"]

num = number
"""A number as the report prints it, as the notebook tables do."""


def interval(lo: float, hi: float) -> str:
    """``[lo, hi]``, or one number when the ends agree to the digits printed."""
    low, high = num(lo), num(hi)
    return low if low == high else f"[{low}, {high}]"


def gain_text(value) -> str:
    """A gain as a number, or the list of its entries (the diagonal of a diagonal matrix)."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return num(float(array))
    if array.ndim == 2 and np.count_nonzero(array - np.diag(np.diag(array))) == 0:
        array = np.diag(array)
    return "[" + ", ".join(gain_text(v) for v in array) + "]"


def figure_markup(document: str, prefix: str, label: str) -> Markup:
    """A figure's SVG document as a picture of the page (:func:`inline_svg`, class ``figure``)."""
    svg = inline_svg(document, prefix, label=label)
    return Markup(svg.replace("<svg ", '<svg class="figure" ', 1))
