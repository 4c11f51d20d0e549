"""The certified bound of one constant."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

__all__ = ["GAP_FLOOR", "Bound"]

GAP_FLOOR = 1e-290
"""Magnitude below which gaps are measured absolutely: the outward rounding of
operations near zero leaves noise of order 1e-307, which must not count as a
large relative gap for a constant that is zero."""


def _json_number(x: float) -> float | str:
    # JSON has no infinities; spell them out rather than emit non-standard tokens.
    if math.isfinite(x):
        return float(x)
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


@dataclass(frozen=True)
class Bound:
    """A certified enclosure of one constant.

    Attributes
    ----------
    name : str
        The constant (``"beta1"``, ``"k_c"``, ...).
    estimate : float
        Best value found by sampling, local optimisation and the centres
        of branch and bound (not certified).
    lower, upper : float
        Certified: ``lower <= true value <= upper``, floating-point
        rounding included.
    witness : dict of str to float
        The point attaining ``estimate``: joint positions and parameters by
        symbol name (only those the constant depends on) and, for suprema
        over unit vectors, the vector's components ``"u[1]"``, ... (or
        ``"v[i]"``).
    method : str
        How the bounds were obtained.
    seconds : float
        Wall-clock time spent.
    stopped_by : {"tolerance", "budget"}
        Whether the relative gap reached the tolerance or time ran out.
    """

    name: str
    estimate: float
    lower: float
    upper: float
    witness: Mapping[str, float] = field(default_factory=dict)
    method: str = ""
    seconds: float = 0.0
    stopped_by: Literal["tolerance", "budget"] = "tolerance"

    def __post_init__(self) -> None:
        if not self.lower <= self.upper:
            raise ValueError(f"{self.name}: lower {self.lower} > upper {self.upper}")

    @property
    def gap(self) -> float:
        """Relative width ``(upper - lower) / max(|upper|, GAP_FLOOR)``."""
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            return math.inf
        return (self.upper - self.lower) / max(abs(self.upper), GAP_FLOOR)

    def to_json(self) -> dict:
        """A plain, JSON-serialisable dict (infinities as the strings ``"inf"``/``"-inf"``)."""
        return {
            "name": self.name,
            "estimate": _json_number(self.estimate),
            "lower": _json_number(self.lower),
            "upper": _json_number(self.upper),
            "gap": _json_number(self.gap),
            "witness": {k: _json_number(v) for k, v in self.witness.items()},
            "method": self.method,
            "seconds": float(self.seconds),
            "stopped_by": self.stopped_by,
        }
