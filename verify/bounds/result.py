"""The certified bound of one constant: its bracket, a :class:`~verify.bounds.value.Value`,
with the record of the computation that certified it.

The bracket is the same interval type the theorem conditions compute with
(:mod:`verify.bounds.value`), so a bound's ``value`` goes into the conditions
as it is.  ``lower``, ``upper`` and ``estimate`` read it; the JSON (reports,
``verify bounds --json``, the constants cache) keeps writing those three
numbers, and :meth:`Bound.from_json` rebuilds the same ``Value`` from them
bit for bit: a certified constant's value is an interval of floats with no
exact number (``known`` is None), which three JSON floats hold exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

from verify.bounds.value import Value
from verify.jsontext import number as json_number

__all__ = ["GAP_FLOOR", "HOPELESS_BOXES", "STOP_REASONS", "Bound"]

GAP_FLOOR = 1e-290
"""Magnitude below which gaps are measured absolutely: the outward rounding of
operations near zero leaves noise of order 1e-307, which must not count as a
large relative gap for a constant that is zero."""


def _number_from_json(x: object) -> float:
    # The inverse of verify.jsontext.number: JSON floats are written with repr, which round-trips.
    if isinstance(x, str):
        if x not in ("nan", "inf", "-inf"):
            raise ValueError(f"not a number: {x!r}")
        return float(x)
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise TypeError(f"not a number: {x!r}")
    return float(x)


StopReason = Literal["tolerance", "budget", "resolution", "formula"]

STOP_REASONS: dict[str, str] = {
    "tolerance": "the relative gap reached the tolerance",
    "budget": "the work budget (boxes) ran out before the gap reached the tolerance",
    "resolution": "no box could be split further (floating-point resolution)",
    "formula": "a one-shot certified formula, not refined towards the tolerance",
}
"""What each ``Bound.stopped_by`` value means; only ``"tolerance"`` says the gap was reached."""


HOPELESS_BOXES = 10**9
"""Boxes beyond which an extrapolated budget is reported as not closing the gap: about a
day of the fastest constants (above 10,000 boxes/s) and years of the URDF arms' slowest."""


def _bracket_gap(lower: float, upper: float) -> float:
    # Bound.gap of a bracket of the history
    if not (math.isfinite(lower) and math.isfinite(upper)):
        return math.inf
    return (upper - lower) / max(abs(upper), GAP_FLOOR)


def _budget_refinement(bound: Bound, tol: float) -> str:
    """:meth:`Bound.refinement` of a bound stopped by its budget."""
    stopped = f"stopped by its budget after {bound.boxes:,} boxes"
    if len(bound.history) < 2:
        return f"{stopped}, with no history of its gap to measure the rate of narrowing by"
    b1, lo1, hi1 = bound.history[-1]
    # the point about half as many boxes before the last, or the first
    b0, lo0, hi0 = next(
        (p for p in reversed(bound.history[:-1]) if 2 * p[0] <= b1), bound.history[0]
    )
    g0, g1 = _bracket_gap(lo0, hi0), _bracket_gap(lo1, hi1)
    moved = (
        f"from {b0:,} to {b1:,} boxes its bracket went from [{lo0:.6g}, {hi0:.6g}] to "
        f"[{lo1:.6g}, {hi1:.6g}]"
    )
    if not math.isfinite(g1):
        return f"{stopped}; {moved}, still not finite: a larger --budget is not known to close it"
    if not g1 < g0:
        return (
            f"{stopped}; {moved}, its relative gap not narrowing ({g0:.3g} -> {g1:.3g}): a "
            "larger --budget will not close it at the observed rate"
        )
    if not math.isfinite(g0):
        return f"{stopped}; {moved} (gap {g1:.3g}): too few points to measure a rate"
    # gap ~ boxes^-rate between the two points
    rate = math.log(g0 / g1) / math.log(b1 / b0)
    needed = b1 * (g1 / tol) ** (1.0 / rate) if g1 > tol else b1
    measured = f"{stopped}; {moved}, its relative gap {g0:.3g} -> {g1:.3g}"
    if needed > HOPELESS_BOXES:
        return (
            f"{measured}: at that rate the gap would reach {tol:g} only after about "
            f"{needed:.2g} boxes, so a larger --budget will not close it at the observed rate"
        )
    # two significant digits, upward (the rounding of the rate's own arithmetic aside)
    unit = 10 ** max(0, math.floor(math.log10(needed)) - 1)
    suggested = math.ceil(round(needed / unit, 6)) * unit
    per_box = bound.seconds / bound.boxes if bound.boxes and bound.source == "computed" else 0.0
    timing = f", about {suggested * per_box:.3g} s at this run's rate" if per_box else ""
    return (
        f"{measured}: at that rate the gap would reach {tol:g} after about {suggested:,} boxes "
        f"(--budget {suggested}{timing}; an extrapolation, not a promise)"
    )


@dataclass(frozen=True)
class Bound:
    """A certified enclosure of one constant.

    Attributes
    ----------
    name : str
        The constant (``"beta1"``, ``"k_c"``, ...).
    value : Value
        The certified bracket ``value.lo <= true value <= value.hi``,
        floating-point rounding included, with ``value.est`` the best value
        found by sampling, local optimisation and the centres of branch and
        bound (not certified).  No exact number (``value.known`` is None).
    witness : dict of str to float
        The point attaining ``estimate``: joint positions and parameters by
        symbol name (only those the constant depends on) and, for suprema
        over unit vectors, the vector's components ``"u[1]"``, ... (or
        ``"v[i]"``).
    method : str
        How the bounds were obtained.
    seconds : float
        Wall-clock time spent: the only field that depends on the machine and
        its load (left out of ``to_json(timings=False)``).
    stopped_by : {"tolerance", "budget", "resolution", "formula"}
        Why the bracket is as wide as it is (:data:`STOP_REASONS`): only
        ``"tolerance"`` means the requested relative gap was reached.
    boxes : int
        Boxes bounded by branch and bound (the work the budget counts).
    reason : str
        Empty for a finite bracket; otherwise why no finite value is
        certified (an expression undefined or unbounded on part of the
        envelope, say where).
    source : {"computed", "cache"}
        Whether this run computed the bound or read it from the constants
        cache (:mod:`verify.bounds.cached`); like ``seconds`` a fact about the
        run, left out of ``to_json(timings=False)``.
    history : tuple of (int, float, float)
        ``(boxes, lower, upper)`` of a branch and bound: the certified bracket
        after its starting grid, at every doubling of the boxes and at the end
        (:attr:`verify.bounds.branch.Maximum.history`); empty for a formula.
        The evidence of :meth:`refinement`.
    """

    name: str
    value: Value
    witness: Mapping[str, float] = field(default_factory=dict)
    method: str = ""
    seconds: float = 0.0
    stopped_by: StopReason = "tolerance"
    boxes: int = 0
    reason: str = ""
    source: Literal["computed", "cache"] = "computed"
    history: tuple[tuple[int, float, float], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.value, Value):
            raise TypeError(f"{self.name}: the bracket is a Value, not {type(self.value).__name__}")
        if self.value.known is not None:
            # an exact number has no JSON form the cache could restore exactly
            raise ValueError(f"{self.name}: a certified bound's value carries no exact number")
        if not self.lower <= self.upper:
            raise ValueError(f"{self.name}: lower {self.lower} > upper {self.upper}")
        if self.stopped_by not in STOP_REASONS:
            raise ValueError(f"{self.name}: unknown stopped_by {self.stopped_by!r}")
        if self.source not in ("computed", "cache"):
            raise ValueError(f"{self.name}: unknown source {self.source!r}")

    @property
    def lower(self) -> float:
        """Certified lower end of the bracket (``value.lo``)."""
        return self.value.lo

    @property
    def upper(self) -> float:
        """Certified upper end of the bracket (``value.hi``)."""
        return self.value.hi

    @property
    def estimate(self) -> float:
        """Best value found, not certified (``value.est``)."""
        return self.value.est

    @property
    def certified(self) -> bool:
        """Whether both ends are finite (an infinite end certifies nothing)."""
        return math.isfinite(self.lower) and math.isfinite(self.upper)

    @property
    def gap(self) -> float:
        """Relative width ``(upper - lower) / max(|upper|, GAP_FLOOR)``."""
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            return math.inf
        return (self.upper - self.lower) / max(abs(self.upper), GAP_FLOOR)

    def to_json(self, timings: bool = True) -> dict:
        """A plain, JSON-serialisable dict (infinities as the strings ``"inf"``/``"-inf"``).

        Parameters
        ----------
        timings : bool
            Include ``seconds``; without it the dict depends only on the inputs
            (the same on every machine and under any load).
        """
        data = {
            "name": self.name,
            "estimate": json_number(self.estimate),
            "lower": json_number(self.lower),
            "upper": json_number(self.upper),
            "gap": json_number(self.gap),
            "witness": {k: json_number(v) for k, v in self.witness.items()},
            "method": self.method,
            "stopped_by": self.stopped_by,
            "boxes": int(self.boxes),
            "reason": self.reason,
            "history": [[int(b), json_number(lo), json_number(hi)] for b, lo, hi in self.history],
        }
        if timings:
            data["seconds"] = float(self.seconds)
            data["source"] = self.source
        return data

    def _repr_html_(self) -> str:
        """The bound as a one-row table, for notebooks (:mod:`verify.tables`)."""
        from verify.tables import CONSTANTS_HEADER, constants_rows, html_table

        note = self.reason or None
        return html_table(CONSTANTS_HEADER, constants_rows({self.name: self}), note=note)

    @classmethod
    def from_json(cls, data: Mapping[str, object]) -> Bound:
        """The Bound of ``to_json(timings=True)``, every field exactly (``gap`` is derived).

        Raises
        ------
        KeyError, TypeError, ValueError
            For a dict that ``to_json`` did not produce.
        """
        witness = data["witness"]
        if not isinstance(witness, Mapping):
            raise TypeError("witness is not a mapping")
        return cls(
            name=str(data["name"]),
            value=Value(
                _number_from_json(data["lower"]),
                _number_from_json(data["upper"]),
                _number_from_json(data["estimate"]),
            ),
            witness={str(k): _number_from_json(v) for k, v in witness.items()},
            method=str(data["method"]),
            seconds=_number_from_json(data["seconds"]),
            stopped_by=data["stopped_by"],
            boxes=int(data["boxes"]),
            reason=str(data["reason"]),
            source=data.get("source", "computed"),
            history=tuple(
                (int(b), _number_from_json(lo), _number_from_json(hi))
                for b, lo, hi in data.get("history", ())
            ),
        )

    def refinement(self, tol: float) -> str:
        """What narrows this bracket, measured, never promised.

        Parameters
        ----------
        tol : float
            The relative gap the bound was asked for.

        Returns
        -------
        str
            For a bound stopped by its budget, the measured movement of its bracket
            over the last doubling of the boxes (from :attr:`history`) and the boxes
            at which the gap would reach ``tol`` if it kept narrowing at that rate,
            with the time at this run's rate; or that a larger ``--budget`` will not
            close it at the observed rate (a gap that did not narrow, or one that
            would need more than :data:`HOPELESS_BOXES`).  For the other stops,
            what does or does not narrow it.
        """
        if self.stopped_by == "tolerance":
            return f"its bracket reached the relative gap {tol:g}: a smaller --tol narrows it"
        if self.stopped_by == "resolution":
            return (
                "no box can be split further (floating-point resolution): neither --tol nor "
                "--budget narrows it"
            )
        if self.stopped_by == "formula":
            return "a one-shot certified formula: neither --tol nor --budget narrows it"
        return _budget_refinement(self, tol)
