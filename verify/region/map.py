r"""Certified gain-region maps: where over two gains a theorem's conditions hold.

A stage after the verdicts (:mod:`verify.check`): from constants certified
once for a case, :func:`region_map` colours a grid over two gains (the
others kept at the case's values, or tied by the law) holds / fails /
undecided, per condition and for all of them together.  The report and the
``verify region`` command draw it (:func:`plot_region`); :meth:`RegionMap.to_json`
is the grid a notebook can plot.

What a cell means
-----------------
A cell is the grid point at its centre: exact rationals (six significant
digits) for the two axis gains, the case's exact gains elsewhere.  Its
verdict for a condition is the checker's own (:class:`verify.theorems.TheoremInstance`):
exact where the condition is exact,
interval-decided where a certified constant enters.  The map covers the
theorem's conditions (the gains' requirements and the paper's), each with a
grid of its own; the assumptions do not depend on the gains, so they are
decided once (:attr:`RegionMap.assumptions`) and folded into the verdict of
every cell: where one fails every cell fails, where one is undecided no cell
holds.

The marked points
-----------------
The case's gains (and tuned gains, if given) are decided as ``verify check``
decides them, by the checker (:func:`verify.check.evaluate_case`) at their
own exact values, never read off the cell they fall in (a cell is its
centre, and a map over tied gains imposes the ties).  A point whose gains are
no cell of the map (they break a tie the map imposes, or differ from the
case's in a gain the map keeps) is marked off the map, with the reason
(:attr:`Mark.off_map`).

Axes
----
An axis gain written as a scalar in the case (``K_v = 27``, i.e. 27 I) is
the axis value itself; one written as a list or matrix is scaled, gain =
value x (the case's gain), so the case sits at 1.  Default axes: the
theorem's ``axes`` (else its first two gains): DO-ILC sigma and k_v
(K_v = k_v I), Tayebi K_P and K_D, Sadegh et al. F_v and sigma_n.  The
law's ties (:attr:`verify.theorems.Theorem.ties`, DO-ILC's K_p = sigma K_v
and eta = mu K_v, mu read from the case's eta[1,1] / K_v[1,1]) are imposed at
every cell when the axes are the gains they tie, so every cell is a
controller of the law; :attr:`RegionMap.ties` names them.

Evaluation (the fast path)
--------------------------
The checker's exact evaluation costs milliseconds per point (sympy), so a
200 x 200 map evaluated cell by cell takes minutes.  The map is the same
evaluation, organised from the conditions' own expressions; nothing here
knows a theorem or a condition by its id.

1. *Profile.*  The names each condition depends on (its expressions' free
   symbols through the quantities, :meth:`verify.theorems.Theorem.needs`)
   say which axes it depends on.  Quantities that depend on no axis gain are
   derived once, at the case's point.
2. *Exact forms.*  A condition whose margin reads only gains and exact values
   (the gains' requirements, DO-ILC's tied conditions, Tayebi's definiteness)
   gets an exact scalar form over the two axis symbols (:class:`ExactForm`): the
   gains at a cell substituted (a diagonal matrix by its entries, a multiple
   of the identity by one entry, which needs no size: dcal's Gamma = 1 is
   1 I whatever m is), the quantities that move inlined, the declared matrix
   functions written out (lambda_min(a I) = a, multiple_gap(A, B, f) =
   -max|a_i - f b_i| / max|a_i|).  sympy's evaluation cancels what the law's
   ties make equal (K_p - sigma K_v = 0); each division and square root met
   is kept as the form's domain, so a cancelled 0 / max|K_p| still counts as
   undefined where K_p = 0.  The form is evaluated on the whole grid at once
   in outward-rounded interval arithmetic (:mod:`verify.bounds.interval`);
   since it is exact, a decided cell is the checker's exact decision.  The
   points it leaves open (on a boundary) are decided exactly from the form
   at the rational point, or by the checker where the form is not rational
   there or its domain not met.  The forms are compared with the checker at
   the four corners of every map (a disagreement is a bug and raises).
3. *The checker's arithmetic along an axis.*  A condition reading a
   certified interval is decided as the checker decides it, bit for bit:
   along the coordinates of its axis (:class:`verify.region.lanes.AxisLanes`) the same expression
   trees are followed with :class:`Value`'s own rules, exact steps with the
   Values point by point and interval steps, the same outward-rounded
   primitive on the same floats, for all points at once; declared matrix
   functions and the declared numeric quantities (Sadegh et al.'s splits,
   HRCL's suprema) are evaluated point by point on each point's environment
   (N evaluations on an axis of N coordinates, not N^2): those functions
   branch on their inputs' ends, so they cannot run on all points at once,
   and they are most of an HRCL map's time.
4. *Both axes, no exact form.*  The checker cell by cell, refused past
   ``max_cells`` cells (exit 2; the user can raise it).  None of the bundled
   theorems needs it.

Default ranges are [0, 2 c] around the case's coordinate c, widened so that
the switch of each one-axis condition is inside: the condition is probed at
c 2^k (k = -8 .. 12) and the range extended to 1.25 times the first probe
past a switch; when the theorem couples the axes (a two-axis condition) the
other axis is widened by the same factor.  A range widened so far that c
would sit within 4 % of its width from 0 starts below 0 instead, so that the
case's marker is drawn whole inside the axes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from verify import bounds as bnd
from verify.case import Case
from verify.check import TheoremResult, base_values, evaluate_case
from verify.errors import ArgumentError
from verify.region.codes import CODE, FAILS, HOLDS, UNDECIDED, WORD
from verify.region.decide import GridDecider, Plan, PointChecker, axes_of, switch_extent
from verify.region.ties import GainLaw, default_axes
from verify.theorems import PRINTED, READINGS, Condition, get_theorem

__all__ = ["Axis", "Mark", "RegionMap", "check_arguments", "region_map"]

_MAX_SIZE = 1000


@dataclass(frozen=True)
class Axis:
    """One axis of a map.

    Attributes
    ----------
    gain : str
        The gain of the case's ``[gains]`` table the axis sets.
    label : str
        Axis label (plain text).
    values : tuple of sympy.Rational
        Cell centres, increasing.
    lo, hi : float
        The range the cells cover.
    case_value : float
        The case's own coordinate.
    scaled : bool
        True when the gain is ``value x`` the case's gain (a list or matrix),
        False when it is the value itself (a scalar, times I for a matrix gain).
    """

    gain: str
    label: str
    values: tuple[sp.Rational, ...]
    lo: float
    hi: float
    case_value: float
    scaled: bool

    @property
    def floats(self) -> np.ndarray:
        """The cell centres as floats."""
        return np.array([float(v) for v in self.values])

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "gain": self.gain,
            "label": self.label,
            "values": self.floats.tolist(),
            "range": [self.lo, self.hi],
            "case_value": self.case_value,
            "scaled": self.scaled,
        }


@dataclass(frozen=True)
class Mark:
    """A marked point of a map: gains decided by the checker at their own values.

    Attributes
    ----------
    at : (float, float)
        Where the gains sit on the two axes.
    verdict : str
        The theorem's verdict at these gains, the checker's (assumptions and conditions,
        as ``verify check`` gives it).
    off_map : tuple of str
        Why these gains are no cell of the map (empty when they are one): a tie the map
        imposes that they break, a gain the map keeps that they change.
    """

    at: tuple[float, float]
    verdict: str
    off_map: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return {"at": list(self.at), "verdict": self.verdict, "off_map": list(self.off_map)}


@dataclass(frozen=True)
class RegionMap:
    """A certified map of one theorem's conditions over two gains.

    Attributes
    ----------
    case, theorem : str
    x, y : Axis
    verdict : numpy.ndarray
        ``(len(y.values), len(x.values))`` codes: :data:`HOLDS` (1),
        :data:`UNDECIDED` (0), :data:`FAILS` (-1); row j is ``y.values[j]``.  The
        theorem's verdict at each cell: its conditions and its assumptions.
    conditions : dict of str to numpy.ndarray
        The codes of each condition alone.
    depends : dict of str to tuple of str
        The axes (``"x"``, ``"y"``) each condition depends on.
    how : dict of str to str
        How each condition's grid was decided.
    exact_cells : int
        Points decided one by one: those an exact form's enclosure left open (decided
        exactly at the rational point, else by the checker), and the cells of two-axis
        conditions without an exact form (the checker's).
    assumptions : dict of str to str
        Verdicts of the theorem's assumptions (independent of the gains, folded into
        :attr:`verdict`).
    ties : tuple of str
        The law's ties the map imposes at every cell (gains tied to the axes).
    reading : str
        The reading of record the cells are decided under, for a theorem with readings
        (:attr:`verify.theorems.Theorem.readings`); empty for one without.
    marks : dict of str to Mark
        ``"case"`` and, if given, ``"tuned"``: the gains decided by the checker.
    seconds : float
        Time of the map (not of the constants).
    reasons : dict of str to str
        Why each assumption has its verdict (the checker's detail), for the notebook table.
    """

    case: str
    theorem: str
    x: Axis
    y: Axis
    verdict: np.ndarray
    conditions: dict[str, np.ndarray]
    depends: dict[str, tuple[str, ...]]
    how: dict[str, str]
    exact_cells: int
    assumptions: dict[str, str]
    ties: tuple[str, ...]
    reading: str = ""
    marks: dict[str, Mark] = field(default_factory=dict)
    seconds: float = 0.0
    reasons: dict[str, str] = field(default_factory=dict)

    def mark_text(self, name: str) -> str:
        """A marked point's verdict in words, and where it sits (e.g. "fails (the checker's
        verdict at these gains); off the map: breaks the tie K_p = sigma K_v")."""
        mark = self.marks[name]
        text = f"{mark.verdict} (the checker's verdict at these gains)"
        if mark.off_map:
            return f"{text}; off the map: {'; '.join(mark.off_map)}"
        x, y = mark.at
        if not (self.x.lo <= x <= self.x.hi and self.y.lo <= y <= self.y.hi):
            return f"{text}; outside the map's range"
        return f"{text}; its cell: {self.verdict_at(x, y)}"

    @property
    def conditions_verdict(self) -> np.ndarray:
        """The conditions together, without the assumptions (codes as :attr:`verdict`)."""
        return _all_of(self.conditions)

    def verdict_at(self, x: float, y: float, condition: str | None = None) -> str:
        """The verdict of the cell containing ``(x, y)`` (of one condition, or of all)."""
        i = int(np.argmin(np.abs(self.x.floats - x)))
        j = int(np.argmin(np.abs(self.y.floats - y)))
        grid = self.verdict if condition is None else self.conditions[condition]
        return WORD[int(grid[j, i])]

    def to_json(self) -> dict[str, Any]:
        """``{"case", "theorem", "x", "y", "verdict": rows of words, "conditions": {...}}``.

        ``verdict[j][i]`` is the cell at ``x.values[i]``, ``y.values[j]``.
        """

        def words(grid: np.ndarray) -> list[list[str]]:
            return [[WORD[int(c)] for c in row] for row in grid]

        return {
            "case": self.case,
            "theorem": self.theorem,
            "x": self.x.to_json(),
            "y": self.y.to_json(),
            "verdict": words(self.verdict),
            "conditions": {
                cid: {"verdict": words(g), "axes": list(self.depends[cid]), "how": self.how[cid]}
                for cid, g in self.conditions.items()
            },
            "assumptions": dict(self.assumptions),
            "reasons": dict(self.reasons),
            "ties": list(self.ties),
            "reading": self.reading,
            "marks": {k: v.to_json() for k, v in self.marks.items()},
            "exact_cells": self.exact_cells,
            "seconds": self.seconds,
        }

    def _repr_html_(self) -> str:
        """The map as a notebook shows it: the figure, then its verdicts and their reasons.

        The figure is a PNG (a notebook keeps it; an SVG of the cells and labels is three
        times larger), followed by tables: the marked gains with the checker's verdict, each
        condition's cells by verdict with how they were decided, and each assumption's
        verdict with its reason (an assumption holds, fails or is undecided in every cell).
        """
        import base64
        import io
        from html import escape

        from verify.region.plot import plot_region
        from verify.tables import html_table, number

        picture = io.BytesIO()
        plot_region(self).savefig(picture, format="png", dpi=72)
        encoded = base64.b64encode(picture.getvalue()).decode("ascii")

        def counts(grid: np.ndarray) -> list[str]:
            return [str(int((grid == code).sum())) for code in (HOLDS, UNDECIDED, FAILS)]

        x, y = self.x, self.y
        caption = (
            f"{self.theorem} on {self.case} over {x.label} in [{number(x.lo)}, {number(x.hi)}] "
            f"and {y.label} in [{number(y.lo)}, {number(y.hi)}], {len(x.values)} x "
            f"{len(y.values)} cells: the theorem holds in {counts(self.verdict)[0]}, is "
            f"undecided in {counts(self.verdict)[1]}, fails in {counts(self.verdict)[2]}"
        )
        marks = [
            (name, f"{number(m.at[0])}, {number(m.at[1])}", m.verdict, self.mark_text(name))
            for name, m in self.marks.items()
        ]
        conditions = [
            (cid, ", ".join(self.depends[cid]) or "neither", *counts(grid), self.how[cid])
            for cid, grid in self.conditions.items()
        ]
        assumptions = [
            (aid, verdict, self.reasons.get(aid, "")) for aid, verdict in self.assumptions.items()
        ]
        notes = []
        if self.ties:
            notes.append(f"ties of the law imposed at every cell: {'; '.join(self.ties)}")
        if self.reading:
            notes.append(f"reading of record: {self.reading}")
        parts = [
            f'<figure><img alt="{escape(caption)}" src="data:image/png;base64,{encoded}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>",
            html_table(("gains", "at (x, y)", "verdict", "where"), marks, caption="marked gains"),
            html_table(
                ("condition", "axes", "holds", "undecided", "fails", "how"),
                conditions,
                caption="cells of each condition",
            ),
        ]
        if assumptions:
            parts.append(
                html_table(
                    ("assumption", "verdict", "why"),
                    assumptions,
                    caption="assumptions (independent of the gains: the same in every cell)",
                )
            )
        parts += [f"<p>{escape(n)}</p>" for n in notes]
        return "".join(parts)


def _grid(lo: float, hi: float, size: int) -> tuple[sp.Rational, ...]:
    """Cell centres lo + (i + 1/2)(hi - lo)/size as exact six-digit decimals."""
    step = (hi - lo) / size
    return tuple(sp.Rational(f"{lo + (i + 0.5) * step:.6g}") for i in range(size))


def _parse_range(text: str | Sequence[float] | None) -> tuple[float, float, float, float] | None:
    if text is None:
        return None
    parts = text.split(",") if isinstance(text, str) else list(text)
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise ArgumentError("ranges", f"expected XMIN,XMAX,YMIN,YMAX, got {text}")
    if not (values[0] < values[1] and values[2] < values[3]):
        raise ArgumentError("ranges", "each minimum must be below its maximum")
    return values[0], values[1], values[2], values[3]


def _arguments(
    case: Case, theorem_id: str, x, y, ranges, size, reading: str
) -> tuple[GainLaw, Any]:
    if not (isinstance(size, int) and 2 <= size <= _MAX_SIZE):
        raise ArgumentError("size", f"must be an integer in [2, {_MAX_SIZE}]")
    if reading not in READINGS:
        raise ArgumentError("reading", f"expected one of {', '.join(READINGS)}, got {reading!r}")
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path), reading=reading)
    dx, dy = default_axes(theorem)
    return GainLaw(case, theorem, x or dx, y or dy), _parse_range(ranges)


def check_arguments(
    case: Case,
    theorem_id: str,
    *,
    x: str | None = None,
    y: str | None = None,
    ranges: str | Sequence[float] | None = None,
    size: int = 200,
    reading: str = PRINTED,
) -> None:
    """Refuse the arguments :func:`region_map` would refuse before any work is done (the
    constants), with the same :class:`ArgumentError`.

    Parameters
    ----------
    case, theorem_id, x, y, ranges, size, reading
        As for :func:`region_map`.
    """
    _arguments(case, theorem_id, x, y, ranges, size, reading)


def region_map(
    case: Case,
    theorem_id: str,
    constants: Mapping[str, bnd.Bound],
    *,
    x: str | None = None,
    y: str | None = None,
    ranges: str | Sequence[float] | None = None,
    size: int = 200,
    tuned: Mapping[str, np.ndarray] | None = None,
    max_cells: int = 2500,
    checked: TheoremResult | None = None,
    reading: str = PRINTED,
) -> RegionMap:
    """The certified region map of one theorem of a case over two gains.

    Parameters
    ----------
    case : Case
    theorem_id : str
        One of the case's theorems (``ailc-4`` over the case's base law).
    constants : mapping of str to verify.bounds.Bound
        Certified once for the case (:func:`verify.check.case_constants`), e.g.
        ``check_case(case).constants``.
    x, y : str, optional
        Axis gains (default :func:`default_axes`).
    ranges : "XMIN,XMAX,YMIN,YMAX" or four numbers, optional
        Default: see the module docstring.
    size : int
        Cells per axis (the map has size^2 cells), at most 1000.
    tuned : mapping of str to array, optional
        Tuned gains to mark (e.g. ``tune(...).gains``).
    max_cells : int
        Most cells the checker decides one by one for a two-axis condition without an
        exact form.
    checked : TheoremResult, optional
        The check's result of this theorem on the case, on these constants, when there
        is one: its assumptions' verdicts and its verdict of the case are taken from it;
        default: decided here (:func:`verify.check.evaluate_case`).
    reading : str
        The reading of record of the theorem (:data:`verify.theorems.READINGS`): every cell
        and marked point is decided under it (the printed one by default).

    Returns
    -------
    RegionMap

    Raises
    ------
    ArgumentError
        Unknown axis gains (``x``, ``y``), a bad ``ranges`` or ``size``, tuned gains
        without the axes (``tuned``), or more cells one by one than ``max_cells``.
    """
    start = time.perf_counter()
    law, given = _arguments(case, theorem_id, x, y, ranges, size, reading)
    theorem = law.theorem
    values = base_values(dict(constants), case)
    ev = PointChecker(law, values)
    layout = _Layout(ev)
    decider = GridDecider(ev, layout.conditions)
    cx, cy = law.case_coordinate(law.xg), law.case_coordinate(law.yg)
    if given is None:
        given = _default_ranges(layout, decider, float(cx), float(cy))
    xs, ys = _grid(given[0], given[1], size), _grid(given[2], given[3], size)
    decider.opened.clear()  # the probes of the ranges are not cells of the map
    grids, how = _decide(layout, decider, (xs, ys), (cx, cy), max_cells)
    formed = [
        c for c in layout.conditions if decider.forms[c.id] is not None and layout.depends[c.id]
    ]
    _agree_at_corners(ev, formed, grids, xs, ys)
    exact_cells = sum(decider.opened.values()) + sum(
        size * size for c in layout.group({"x", "y"}) if decider.forms[c.id] is None
    )
    ordered = {c.id: grids[c.id] for c in layout.conditions}
    if checked is None:
        checked = evaluate_case(case, dict(constants), [theorem])[0]
    elif checked.id != theorem.id or checked.theorem.read_as != theorem.read_as:
        raise ArgumentError(
            "checked",
            f"a result of {checked.id} ({checked.theorem.read_as} reading), not of "
            f"{theorem.id} ({theorem.read_as} reading)",
        )
    decided = {a.id: a.verdict for a in checked.assumptions}
    return RegionMap(
        case=case.name,
        theorem=theorem.id,
        x=_axis(law, law.xg, xs, given[0], given[1]),
        y=_axis(law, law.yg, ys, given[2], given[3]),
        verdict=_with_assumptions(_all_of(ordered), decided),
        conditions=ordered,
        depends={k: tuple(sorted(v)) for k, v in layout.depends.items()},
        how=how,
        exact_cells=exact_cells,
        assumptions=decided,
        ties=tuple(law.ties),
        reading=theorem.read_as if theorem.readings else "",
        marks=_marks(law, constants, checked.verdict, tuned),
        seconds=time.perf_counter() - start,
        reasons={a.id: a.detail for a in checked.assumptions},
    )


class _Layout:
    """A theorem's conditions grouped by the axes they depend on, with their plans."""

    def __init__(self, ev: PointChecker) -> None:
        self.ev = ev
        self.conditions = list(ev.theorem.all_conditions)
        self.needs = {c.id: set(ev.theorem.needs(c.id)) for c in self.conditions}
        self.depends = {c.id: axes_of(ev.law, self.needs[c.id]) for c in self.conditions}

    def group(self, axes: set[str]) -> list[Condition]:
        """The conditions that depend on exactly ``axes``."""
        return [c for c in self.conditions if self.depends[c.id] == axes]

    def plan(self, group: list[Condition]) -> Plan:
        """The gains a group of conditions reads anew at each point."""
        return self.ev.reduced(set().union(*(self.needs[c.id] for c in group)))


def _default_ranges(
    layout: _Layout, decider: GridDecider, cx: float, cy: float
) -> tuple[float, float, float, float]:
    """[0, 2c] on each axis, widened past the one-axis conditions' switches (module docstring)."""
    base = {"x": cx, "y": cy}
    his = {
        a: switch_extent(decider, a, layout.group({a}), layout.plan(layout.group({a})), base[a])
        for a in ("x", "y")
    }
    if any(d == {"x", "y"} for d in layout.depends.values()):
        factor = max(his[a] / (2 * base[a]) for a in his)
        his = {a: max(his[a], factor * 2 * base[a]) for a in his}
    los = {a: _low_end(base[a], his[a]) for a in his}
    return (los["x"], his["x"], los["y"], his["y"])


_MARGIN = 0.04
"""Least share of an axis's default range between the case's coordinate and its low end."""


def _low_end(c: float, hi: float) -> float:
    """0, or below it when the case's coordinate c would sit within :data:`_MARGIN` of the
    range's width from 0: a range widened to a far switch (HRCL's F_v: 40 on [0, 51200])
    put the case's marker on the axis, half of it cut off.  The cells below 0 are decided
    as every other cell is."""
    if c >= _MARGIN * hi:
        return 0.0
    lo = (c - _MARGIN * hi) / (1 - _MARGIN)
    step = 10.0 ** (math.floor(math.log10(-lo)) - 1)
    return float(f"{math.floor(lo / step) * step:.2g}")  # two digits, rounded down


_GROUPS = (("x", {"x"}), ("y", {"y"}), ("", set()), ("xy", {"x", "y"}))
"""The groups of conditions by the axes they depend on, in the order they are decided."""


def _decide(
    layout: _Layout, decider: GridDecider, grid: tuple, case: tuple, max_cells: int
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Each group decided on the coordinates it depends on, broadcast over the map, and how."""
    (xs, ys), (cx, cy) = grid, case
    size = len(xs)
    grids: dict[str, np.ndarray] = {}
    how: dict[str, str] = {}
    points = {"x": (xs, (cy,)), "y": ((cx,), ys), "": ((cx,), (cy,)), "xy": (xs, ys)}
    for key, axes in _GROUPS:
        members = layout.group(axes)
        if not members:
            continue
        unformed = [c for c in members if decider.forms[c.id] is None]
        if key == "xy" and unformed and size * size > max_cells:
            law = layout.ev.law
            raise ArgumentError(
                "max_cells",
                f"condition {unformed[0].id} depends on both {law.xg} and {law.yg} and has "
                f"no exact form here: {size * size} cells one by one exceed the limit "
                f"{max_cells} (a smaller size, or raise max_cells)",
            )
        found = decider.codes(members, *points[key], layout.plan(members))
        for c in members:
            grids[c.id] = np.broadcast_to(found[c.id], (size, size)).copy()
            how[c.id] = _how(decider.forms[c.id] is not None, key)
        for c in members:
            if decider.opened.get(c.id):
                how[c.id] += (
                    f"; {decider.opened[c.id]} points it leaves open decided exactly one by one"
                )
    return grids, how


def _how(formed: bool, key: str) -> str:
    """How a condition of a group was decided."""
    if formed:
        return "exact form in interval arithmetic"
    if key == "xy":
        return "checker cell by cell"
    if key:
        return f"checker's arithmetic along the {key} coordinates"
    return "checker's arithmetic once (no axis gain)"


def _all_of(grids: Mapping[str, np.ndarray]) -> np.ndarray:
    """All conditions together: holds where every one holds, fails where one fails."""
    stack = np.stack(list(grids.values()))
    return np.where(
        (stack == HOLDS).all(axis=0), HOLDS, np.where((stack == FAILS).any(axis=0), FAILS, 0)
    ).astype(np.int8)


def _with_assumptions(verdict: np.ndarray, assumptions: Mapping[str, str]) -> np.ndarray:
    """The conditions' verdict with the assumptions: every cell fails where one fails, and
    none holds where one is undecided."""
    found = set(assumptions.values())
    if "fails" in found:
        return np.full_like(verdict, FAILS)
    if "undecided" in found:
        return np.minimum(verdict, UNDECIDED).astype(np.int8)
    return verdict


def _marks(
    law: GainLaw,
    constants: Mapping[str, bnd.Bound],
    verdict: str,
    tuned: Mapping[str, np.ndarray] | None,
) -> dict[str, Mark]:
    """The case's gains and, if given, the tuned ones: where they sit, the checker's verdict,
    and whether they are a cell of the map."""
    case = law.case
    points = {"case": (case, verdict)}
    if tuned is not None:
        missing = [g for g in (law.xg, law.yg) if g not in tuned]
        if missing:
            raise ArgumentError("tuned", f"the tuned gains lack {', '.join(missing)}")
        point = case.with_gains({**case.gains, **tuned})
        points["tuned"] = (point, evaluate_case(point, dict(constants), [law.theorem])[0].verdict)
    marks = {}
    for name, (point, decided) in points.items():
        x, y = law.coordinates(point)
        marks[name] = Mark((float(x), float(y)), decided, tuple(law.off_map(point)))
    return marks


def _agree_at_corners(
    ev: PointChecker, formed: Sequence[Condition], grids: Mapping[str, np.ndarray], xs, ys
) -> None:
    """The exact forms and the checker agree at the map's corners (a disagreement is a bug).

    A condition reading a gain the map left unsized (an m x m gain written as a scalar)
    is not compared: the checker would need m, which may take a symbolic regressor.
    """
    chosen = [c for c in formed if not set(ev.theorem.needs(c.id)) & ev.unsized]
    if not chosen:
        return
    plan = Plan(frozenset(ev.law.deps))
    last = len(xs) - 1
    for j, i in ((0, 0), (0, last), (last, 0), (last, last)):
        for cid, verdict in ev.at(xs[i], ys[j], chosen, plan).items():
            if CODE[verdict] != grids[cid][j, i]:
                raise RuntimeError(
                    f"region: the exact form of {cid} gives {WORD[int(grids[cid][j, i])]} "
                    f"at ({xs[i]}, {ys[j]}), the checker {verdict}"
                )


def _axis(law: GainLaw, gain: str, values, lo: float, hi: float) -> Axis:
    scaled = law.scaled(gain)
    matrix = next(s.size != "scalar" for s in law.theorem.gains if s.name == gain)
    if scaled:
        label = f"{gain} / {gain} of the case"
    elif matrix:
        label = f"{gain} (times I)"
    else:
        label = gain
    return Axis(gain, label, tuple(values), lo, hi, float(law.case_coordinate(gain)), scaled)
