"""The verdict codes of a map's cells, and the code of an interval margin.

A cell's verdict is stored as a small integer (:data:`HOLDS` 1,
:data:`UNDECIDED` 0, :data:`FAILS` -1) so that a grid is an ``int8`` array;
:func:`classify` decides a vectorised margin enclosure exactly as
:func:`verify.theorems.values.verdict_of` decides one interval margin (an
infinite or NaN end certifies nothing).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CODE", "FAILS", "HOLDS", "UNDECIDED", "WORD", "classify"]

HOLDS, UNDECIDED, FAILS = 1, 0, -1
CODE = {"holds": HOLDS, "undecided": UNDECIDED, "fails": FAILS}
WORD = {v: k for k, v in CODE.items()}


def classify(margin: tuple[np.ndarray, np.ndarray], relation: str) -> np.ndarray:
    """Codes from a margin enclosure as :func:`verdict_of` decides an interval margin."""
    lo, hi = margin
    finite_lo, finite_hi = np.isfinite(lo), np.isfinite(hi)
    holds = finite_lo & ((lo >= 0) if relation == ">=" else (lo > 0))
    fails = finite_hi & ((hi < 0) if relation == ">=" else (hi <= 0))
    return np.where(holds, HOLDS, np.where(fails, FAILS, UNDECIDED)).astype(np.int8)
