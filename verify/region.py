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
theorem's conditions (the gains' requirements and the paper's); the
assumptions do not depend on the gains, and their verdicts are given beside
the map (:attr:`RegionMap.assumptions`), not folded into its colours.

Axes
----
An axis gain written as a scalar in the case (``K_v = 27``, i.e. 27 I) is
the axis value itself; one written as a list or matrix is scaled, gain =
value x (the case's gain), so the case sits at 1.  Default axes: the
theorem's ``axes`` (else its first two gains): DO-ILC sigma and k_v
(K_v = k_v I), Tayebi K_P and K_D, Sadegh et al. F_v and sigma_n.  The
law's ties (:attr:`verify.theorems.Theorem.ties`, DO-ILC's K_p = sigma K_v
and eta = mu K_v at the case's mu) hold at every cell when the axes are the
gains they tie, so every cell is a controller of the law.

Evaluation (the fast path)
--------------------------
The checker's exact evaluation costs milliseconds per point (sympy), so a
200 x 200 map evaluated cell by cell takes minutes.  The map is the same
evaluation, organised:

1. *Profile.*  The names each condition depends on (its expressions' free
   symbols through the quantities, :meth:`verify.theorems.Theorem.needs`)
   say which axes it depends on.  Quantities that depend on no axis gain are
   derived once, at the case's point.
2. *One axis or none.*  A condition depending on gains of one axis only is
   evaluated by the checker once per grid coordinate of that axis (N
   evaluations, not N^2) and broadcast; one reading neither, once.  Only the
   quantities the condition needs are derived, and only the axis gains it
   depends on are read anew.
3. *Both axes.*  Where the law's structure gives the margin in closed form
   (:data:`_FAST`, DO-ILC's tied conditions: each derivation beside it), the
   margin is evaluated on the whole grid in outward-rounded interval
   arithmetic (:mod:`verify.bounds.interval`); cells whose margin interval
   contains zero are decided exactly by the checker, one by one.  The closed
   forms are compared with the checker at the four corners of every map (a
   disagreement is a bug and raises).  A two-axis condition without a closed
   form is evaluated by the checker cell by cell, refused past
   ``max_cells`` cells (exit 2; the user can raise it).

Default ranges are [0, 2 c] around the case's coordinate c, widened so that
the switch of each one-axis condition is inside: the condition is probed at
c 2^k (k = -8 .. 12) and the range extended to 1.25 times the first probe
past a switch; when the theorem couples the axes (a two-axis condition) the
other axis is widened by the same factor.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from verify import bounds as bnd
from verify.atomic import SHARED, atomic_write
from verify.bounds import interval as ia
from verify.case import Case
from verify.check import base_values
from verify.errors import InputError
from verify.theorems import Condition, Theorem, TheoremInstance, Value, get_theorem
from verify.theorems.evidence import Evidence

__all__ = [
    "FAILS",
    "HOLDS",
    "UNDECIDED",
    "Axis",
    "RegionMap",
    "case_at",
    "default_axes",
    "plot_region",
    "region_map",
]

HOLDS, UNDECIDED, FAILS = 1, 0, -1
_CODE = {"holds": HOLDS, "undecided": UNDECIDED, "fails": FAILS}
_WORD = {v: k for k, v in _CODE.items()}
_MAX_SIZE = 1000
_PROBES = range(-8, 13)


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
class RegionMap:
    """A certified map of one theorem's conditions over two gains.

    Attributes
    ----------
    case, theorem : str
    x, y : Axis
    verdict : numpy.ndarray
        ``(len(y.values), len(x.values))`` codes: :data:`HOLDS` (1),
        :data:`UNDECIDED` (0), :data:`FAILS` (-1); row j is ``y.values[j]``.
    conditions : dict of str to numpy.ndarray
        The same codes per condition.
    depends : dict of str to tuple of str
        The axes (``"x"``, ``"y"``) each condition depends on.
    how : dict of str to str
        How each condition's grid was decided.
    exact_cells : int
        Cells decided one by one by the checker (straddling closed forms, or
        two-axis conditions without one).
    assumptions : dict of str to str
        Verdicts of the theorem's assumptions (independent of the gains).
    ties : tuple of str
        Gains tied to the axes by the law.
    marks : dict of str to (float, float)
        ``"case"`` and, if given, ``"tuned"`` coordinates.
    seconds : float
        Time of the map (not of the constants).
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
    marks: dict[str, tuple[float, float]] = field(default_factory=dict)
    seconds: float = 0.0

    def verdict_at(self, x: float, y: float, condition: str | None = None) -> str:
        """The verdict of the cell containing ``(x, y)`` (of one condition, or of all)."""
        i = int(np.argmin(np.abs(self.x.floats - x)))
        j = int(np.argmin(np.abs(self.y.floats - y)))
        grid = self.verdict if condition is None else self.conditions[condition]
        return _WORD[int(grid[j, i])]

    def to_json(self) -> dict[str, Any]:
        """``{"case", "theorem", "x", "y", "verdict": rows of words, "conditions": {...}}``.

        ``verdict[j][i]`` is the cell at ``x.values[i]``, ``y.values[j]``.
        """

        def words(grid: np.ndarray) -> list[list[str]]:
            return [[_WORD[int(c)] for c in row] for row in grid]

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
            "ties": list(self.ties),
            "marks": {k: list(v) for k, v in self.marks.items()},
            "exact_cells": self.exact_cells,
            "seconds": self.seconds,
        }


# -- axes and the law -------------------------------------------------------------------


def default_axes(theorem: Theorem) -> tuple[str, str]:
    """The two gains a map of the theorem spans by default (its ``axes``, else its first two)."""
    return theorem.axes or theorem.gain_names[:2]


def _exact_table(case: Case) -> dict[str, np.ndarray]:
    """Every gain of the case as an object array of exact rationals."""
    table = {}
    for name, floats in case.gains.items():
        if name in case.exact_gains:
            table[name] = case.exact_gains[name]
        else:
            table[name] = np.vectorize(
                lambda x: sp.Rational(*float(x).as_integer_ratio()), otypes=[object]
            )(floats)
    return table


def _times(value: sp.Rational, array: np.ndarray) -> np.ndarray:
    out = np.empty(array.shape, dtype=object)
    out[...] = [value * a for a in array.ravel()] if array.ndim else value * array[()]
    return out


def _scalar(value: sp.Rational) -> np.ndarray:
    out = np.empty((), dtype=object)
    out[()] = value
    return out


class _Law:
    """The gains at a grid point: the axes' gains, the ties, the case's other gains."""

    def __init__(self, case: Case, theorem: Theorem, xg: str, yg: str) -> None:
        names = {s.name for s in theorem.gains}
        for flag, g in (("--x", xg), ("--y", yg)):
            if g not in names:
                raise InputError(
                    "<command line>",
                    flag,
                    f"{g!r} is not a gain of {theorem.id} ({', '.join(sorted(names))})",
                )
            if g not in case.gains:
                raise InputError(str(case.path), f"gains.{g}", f"missing ({theorem.id} needs it)")
        if xg == yg:
            raise InputError("<command line>", "--y", "the two axes must be different gains")
        self.case, self.theorem = case, theorem
        self.xg, self.yg = xg, yg
        self.base = _exact_table(case)
        self.deps: dict[str, set[str]] = {xg: {"x"}, yg: {"y"}}
        self.ties: list[str] = []
        # the law's ties (Theorem.ties) hold at every cell when the axes are the gains they
        # tie: gain = factor base, a factor the theorem leaves unnamed kept at the case's ratio
        self.tied: list[tuple[str, str | None, str, sp.Expr | None]] = []
        self.mu = None
        axes = {xg, yg}
        if theorem.ties and all({b, f or b} <= axes for _, f, b in theorem.ties):
            n = case.model.n
            for gain, factor, base in theorem.ties:
                ratio = None
                if factor is None:
                    written = case.exact_gain(gain, n, theorem=theorem.id)
                    ratio = written[0, 0] / case.exact_gain(base, n, theorem=theorem.id)[0, 0]
                    self.mu = ratio
                    self.ties.append(f"{gain} = mu {base}, mu = {ratio}")
                else:
                    self.ties.append(f"{gain} = {factor} {base}")
                self.deps[gain] = self.deps[base] | (self.deps[factor] if factor else set())
                self.tied.append((gain, factor, base, ratio))

    def scaled(self, gain: str) -> bool:
        return self.base[gain].ndim > 0

    def case_coordinate(self, gain: str) -> sp.Rational:
        return sp.Integer(1) if self.scaled(gain) else self.base[gain][()]

    def gain_at(self, gain: str, value: sp.Rational) -> np.ndarray:
        return _times(value, self.base[gain]) if self.scaled(gain) else _scalar(value)

    def gains_at(self, x: sp.Rational, y: sp.Rational) -> dict[str, np.ndarray]:
        table = dict(self.base)
        table[self.xg] = self.gain_at(self.xg, x)
        table[self.yg] = self.gain_at(self.yg, y)
        for gain, factor, base, ratio in self.tied:
            table[gain] = _times(table[factor][()] if factor else ratio, table[base])
        return table

    def case_at(self, x: sp.Rational, y: sp.Rational) -> Case:
        exact = self.gains_at(x, y)
        floats = {k: v.astype(float) for k, v in exact.items()}
        return dataclasses.replace(self.case, gains=floats, exact_gains=exact)


def case_at(case: Case, theorem_id: str, x: str, y: str, xv: Any, yv: Any) -> Case:
    """The case with gains ``x`` and ``y`` set to the axis values ``xv``, ``yv`` (exact).

    As a map's cell: the law's ties applied (DO-ILC's K_p = sigma K_v, eta = mu K_v when the
    axes are sigma and K_v), a scaled axis multiplying the case's gain.
    """
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    return _Law(case, theorem, x, y).case_at(sp.Rational(xv), sp.Rational(yv))


# -- evaluation ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plan:
    """The axis-set gains a group of conditions reads (the others are the case's)."""

    moving: frozenset[str]


class _Evaluator:
    """The checker's evaluation (:class:`TheoremInstance`) at the points of a grid.

    A quantity depending on no axis-set gain (:meth:`Theorem.dependencies`) is
    the same at every point: it is derived once, at the case's point, and
    taken as given at the others.
    """

    def __init__(self, law: _Law, values: dict[str, Value]) -> None:
        self.law, self.values = law, values
        self.theorem = law.theorem
        self.instance = TheoremInstance(self.theorem, law.case, values)
        self.evaluations = 0
        moving = set(law.deps)
        self.base = self.instance.environment()
        self.static = {
            q.id: self.base[q.id]
            for q in self.theorem.quantities
            if not set(self.theorem.dependencies(q.id)) & moving
        }

    def reduced(self, needs: set[str]) -> _Plan:
        """The plan of a group of conditions that depend on ``needs``."""
        return _Plan(frozenset(needs & set(self.law.deps)))

    def at(
        self, x: sp.Rational, y: sp.Rational, conditions: Sequence[Condition], plan: _Plan
    ) -> dict[str, tuple[str, tuple[str, ...]]]:
        """Verdict and needs of each condition at one point (only the plan's gains read anew)."""
        self.evaluations += 1
        outcomes = self.instance.evaluate(
            self.law.case_at(x, y),
            conditions={c.id for c in conditions},
            base=self.base,
            read=plan.moving,
            fixed=self.static,
        )
        return {c.id: (outcomes[c.id].verdict, self.theorem.needs(c.id)) for c in conditions}


def _axes_of(law: _Law, needs: Sequence[str]) -> set[str]:
    return set().union(*(law.deps.get(n, set()) for n in needs))


# Closed forms of the margins of two-axis conditions, where the law's ties give them: each
# maps (sigma, k_v) enclosures (and the law) to an enclosure of lhs - rhs, or None when the
# case's gains are not in the form the derivation assumes.


def _doilc_applies(law: _Law) -> bool:
    # the derivations take K_v = k_v I: the case writes K_v as a scalar
    return law.mu is not None and not law.scaled("K_v")


def _fast_kp_pd(law: _Law, s, kv):
    # K_p = sigma k_v I is diagonal and symmetric: definiteness(K_p) = lambda_min = sigma k_v
    return ia.mul(s, kv)


def _fast_kv_sigma_eta(law: _Law, s, kv):
    # lambda_min(k_v I - sigma I) = k_v - sigma; lambda_max(mu k_v I) / 2 = mu k_v / 2
    half_mu = ia.const(Fraction(int(law.mu.p), int(law.mu.q)) / 2)
    return ia.sub(ia.sub(kv, s), ia.mul(half_mu, kv))


def _fast_kp_sigma_kv(law: _Law, s, kv):
    # K_p = sigma K_v exactly by the tie: -max|K_p - sigma K_v| / max|K_p| = 0 wherever
    # K_p != 0 (sigma k_v certainly nonzero), undefined (unbounded) elsewhere
    prod = ia.mul(s, kv)
    nonzero = (prod[0] > 0) | (prod[1] < 0)
    zero = np.zeros(np.broadcast(prod[0], prod[1]).shape)
    return np.where(nonzero, zero, -math.inf), np.where(nonzero, zero, math.inf)


_FAST: dict[str, tuple[Callable[[_Law], bool], Callable]] = {
    "K_p_pd": (_doilc_applies, _fast_kp_pd),
    "kv_sigma_eta": (_doilc_applies, _fast_kv_sigma_eta),
    "kp_sigma_kv": (_doilc_applies, _fast_kp_sigma_kv),
}


def _classify(margin: tuple[np.ndarray, np.ndarray], relation: str) -> np.ndarray:
    """Codes from a margin enclosure as :func:`verdict_of` decides an interval margin."""
    lo, hi = margin
    finite_lo, finite_hi = np.isfinite(lo), np.isfinite(hi)
    holds = finite_lo & ((lo >= 0) if relation == ">=" else (lo > 0))
    fails = finite_hi & ((hi < 0) if relation == ">=" else (hi <= 0))
    return np.where(holds, HOLDS, np.where(fails, FAILS, UNDECIDED)).astype(np.int8)


def _oriented(pair: tuple[np.ndarray, np.ndarray], axis: str) -> tuple[np.ndarray, np.ndarray]:
    """An axis enclosure shaped to broadcast over the grid (rows are y, columns x)."""
    if axis == "x":
        return pair[0][None, :], pair[1][None, :]
    return pair[0][:, None], pair[1][:, None]


def _enclose(values: Sequence[sp.Rational]) -> tuple[np.ndarray, np.ndarray]:
    x = np.array([float(v) for v in values])
    return ia.down(x), ia.up(x)


# -- ranges ------------------------------------------------------------------------------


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
        raise InputError("<command line>", "--range", f"expected XMIN,XMAX,YMIN,YMAX, got {text}")
    if not (values[0] < values[1] and values[2] < values[3]):
        raise InputError("<command line>", "--range", "each minimum must be below its maximum")
    return values[0], values[1], values[2], values[3]


def _switch_extent(
    ev: _Evaluator, axis: str, conditions: list[Condition], plan: _Plan, c: float
) -> float:
    """Upper end of the default range of one axis: 2c, or past the conditions' switch points."""
    law = ev.law
    hi = 2 * c
    if not conditions:
        return hi
    previous = None
    for k in _PROBES:
        v = sp.Rational(f"{c * 2.0**k:.6g}")
        x, y = (
            (v, law.case_coordinate(law.yg))
            if axis == "x"
            else (
                law.case_coordinate(law.xg),
                v,
            )
        )
        verdicts = {cid: v for cid, (v, _) in ev.at(x, y, conditions, plan).items()}
        if previous is not None and verdicts != previous and float(v) > hi / 1.25:
            hi = max(hi, 1.25 * float(v))
        previous = verdicts
    return hi


# -- the map -------------------------------------------------------------------------------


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
        Most cells decided one by one for two-axis conditions without a closed form.

    Returns
    -------
    RegionMap

    Raises
    ------
    InputError
        Unknown axis gains, a bad range or size, or more one-by-one cells than ``max_cells``.
    """
    start = time.perf_counter()
    if not (isinstance(size, int) and 2 <= size <= _MAX_SIZE):
        raise InputError("<command line>", "--size", f"must be an integer in [2, {_MAX_SIZE}]")
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    dx, dy = default_axes(theorem)
    law = _Law(case, theorem, x or dx, y or dy)
    values = base_values(dict(constants), case)
    ev = _Evaluator(law, values)
    conditions = list(ev.theorem.all_conditions)
    cx, cy = law.case_coordinate(law.xg), law.case_coordinate(law.yg)

    # 1. profile: what each condition reads at the case's point
    profile = ev.at(cx, cy, conditions, _Plan(frozenset(law.deps)))
    depends = {c.id: _axes_of(law, profile[c.id][1]) for c in conditions}
    needs = {c.id: set(profile[c.id][1]) for c in conditions}

    # ranges
    given = _parse_range(ranges)
    if given is None:
        one = {a: [c for c in conditions if depends[c.id] == {a}] for a in ("x", "y")}
        red = {a: ev.reduced(set().union(*(needs[c.id] for c in one[a]))) for a in one}
        base = {"x": float(cx), "y": float(cy)}
        his = {a: _switch_extent(ev, a, one[a], red[a], base[a]) for a in ("x", "y")}
        if any(d == {"x", "y"} for d in depends.values()):
            factor = max(his[a] / (2 * base[a]) for a in his)
            his = {a: max(his[a], factor * 2 * base[a]) for a in his}
        given = (0.0, his["x"], 0.0, his["y"])
    xs, ys = _grid(given[0], given[1], size), _grid(given[2], given[3], size)

    grids: dict[str, np.ndarray] = {}
    how: dict[str, str] = {}
    exact_cells = 0

    # 2. conditions on one axis or none: the checker per coordinate, broadcast
    for axis in ("x", "y", None):
        group = [c for c in conditions if (depends[c.id] == {axis} if axis else not depends[c.id])]
        if not group:
            continue
        red = ev.reduced(set().union(*(needs[c.id] for c in group)))
        coords = (xs if axis == "x" else ys) if axis else (cx,)
        codes = {c.id: np.zeros(len(coords), dtype=np.int8) for c in group}
        for k, v in enumerate(coords):
            point = (v, cy) if axis in ("x", None) else (cx, v)
            for cid, (verdict, _) in ev.at(*point, group, red).items():
                codes[cid][k] = _CODE[verdict]
        for c in group:
            line = codes[c.id]
            if axis == "x":
                grids[c.id] = np.broadcast_to(line[None, :], (size, size)).copy()
            elif axis == "y":
                grids[c.id] = np.broadcast_to(line[:, None], (size, size)).copy()
            else:
                grids[c.id] = np.full((size, size), line[0], dtype=np.int8)
            how[c.id] = (
                f"checker once per {axis} coordinate" if axis else "checker once (no axis gain)"
            )
    pending = [c for c in conditions if depends[c.id] == {"x", "y"}]

    # 3. conditions on both axes: closed form in interval arithmetic, the checker where it
    # straddles zero; else the checker cell by cell
    sx, sy = _enclose(xs), _enclose(ys)
    for c in pending:
        fast = _FAST.get(c.id)
        red = ev.reduced(needs[c.id])
        if fast is not None and fast[0](law):
            grid_s = _oriented(sx if law.xg == "sigma" else sy, "x" if law.xg == "sigma" else "y")
            grid_kv = _oriented(sy if law.xg == "sigma" else sx, "y" if law.xg == "sigma" else "x")
            codes = _classify(fast[1](law, grid_s, grid_kv), c.relation)
            codes = np.broadcast_to(codes, (size, size)).copy()
            _agree_at_corners(ev, c, codes, xs, ys, red)
            straddle = np.argwhere(codes == UNDECIDED)
            for j, i in straddle:
                codes[j, i] = _CODE[ev.at(xs[i], ys[j], [c], red)[c.id][0]]
            exact_cells += len(straddle)
            grids[c.id] = codes
            how[c.id] = (
                f"closed form in interval arithmetic; {len(straddle)} straddling cells decided "
                "by the checker"
            )
            continue
        if size * size > max_cells:
            raise InputError(
                "<arguments>",
                "--max-cells",
                f"condition {c.id} depends on both {law.xg} and {law.yg} and has no closed form "
                f"here: {size * size} cells one by one exceed the limit {max_cells} (a smaller "
                "--size, or raise --max-cells)",
            )
        codes = np.zeros((size, size), dtype=np.int8)
        for j, yv in enumerate(ys):
            for i, xv in enumerate(xs):
                codes[j, i] = _CODE[ev.at(xv, yv, [c], red)[c.id][0]]
        exact_cells += size * size
        grids[c.id] = codes
        how[c.id] = "checker cell by cell"

    ordered = {c.id: grids[c.id] for c in conditions}
    stack = np.stack(list(ordered.values()))
    verdict = np.where(
        (stack == HOLDS).all(axis=0), HOLDS, np.where((stack == FAILS).any(axis=0), FAILS, 0)
    ).astype(np.int8)
    evidence = Evidence(case, values)
    assumptions = {a.id: a.evaluate(evidence).verdict for a in theorem.assumptions}
    marks = {"case": (float(cx), float(cy))}
    if tuned is not None:
        missing = [g for g in (law.xg, law.yg) if g not in tuned]
        if missing:
            raise InputError("<arguments>", "--tuned", f"the tuned gains lack {', '.join(missing)}")
        marks["tuned"] = (_coordinate(law, law.xg, tuned), _coordinate(law, law.yg, tuned))
    return RegionMap(
        case=case.name,
        theorem=theorem.id,
        x=_axis(law, law.xg, xs, given[0], given[1]),
        y=_axis(law, law.yg, ys, given[2], given[3]),
        verdict=verdict,
        conditions=ordered,
        depends={k: tuple(sorted(v)) for k, v in depends.items()},
        how=how,
        exact_cells=exact_cells,
        assumptions=assumptions,
        ties=tuple(law.ties),
        marks=marks,
        seconds=time.perf_counter() - start,
    )


def _agree_at_corners(ev: _Evaluator, c: Condition, codes: np.ndarray, xs, ys, plan: _Plan) -> None:
    """The closed form and the checker agree at the corners (where the form decides)."""
    last = len(xs) - 1
    for j, i in ((0, 0), (0, last), (last, 0), (last, last)):
        if codes[j, i] == UNDECIDED:
            continue
        checker = _CODE[ev.at(xs[i], ys[j], [c], plan)[c.id][0]]
        if checker != codes[j, i]:
            raise RuntimeError(
                f"region: the closed form of {c.id} gives {_WORD[int(codes[j, i])]} at "
                f"({xs[i]}, {ys[j]}), the checker {_WORD[checker]}"
            )


def _axis(law: _Law, gain: str, values, lo: float, hi: float) -> Axis:
    scaled = law.scaled(gain)
    matrix = next(s.size != "scalar" for s in law.theorem.gains if s.name == gain)
    if scaled:
        label = f"{gain} / {gain} of the case"
    elif matrix:
        label = f"{gain} (times I)"
    else:
        label = gain
    return Axis(gain, label, tuple(values), lo, hi, float(law.case_coordinate(gain)), scaled)


def _coordinate(law: _Law, gain: str, gains: Mapping[str, np.ndarray]) -> float:
    """Where a gain table sits on an axis (largest eigenvalue over the case's, when scaled)."""
    value = np.asarray(gains[gain], dtype=float)

    def top(a: np.ndarray) -> float:
        if a.ndim == 0:
            return float(a)
        return float(np.max(a) if a.ndim == 1 else np.max(np.linalg.eigvalsh((a + a.T) / 2)))

    if not law.scaled(gain):
        return top(value)
    return top(value) / top(np.asarray(law.case.gains[gain], dtype=float))


# -- the figure ------------------------------------------------------------------------------

_COLOURS = {HOLDS: "#b8e0b0", UNDECIDED: "#f5d58a", FAILS: "#f2b5b0"}
_LINES = ("#1b5e20", "#0d47a1", "#6a1b9a", "#b71c1c", "#e65100", "#004d40", "#37474f")


def _cell_patches(region: RegionMap):
    """A PatchCollection of the map's cells: rectangles of equal runs, equal rows stacked."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    x, y = region.x, region.y
    nx, ny = len(x.values), len(y.values)
    dx, dy = (x.hi - x.lo) / nx, (y.hi - y.lo) / ny

    def runs(row: np.ndarray) -> list[tuple[int, int, int]]:
        edges = np.flatnonzero(np.diff(row)) + 1
        starts, ends = np.r_[0, edges], np.r_[edges, len(row)]
        return [(int(a), int(b), int(row[a])) for a, b in zip(starts, ends, strict=True)]

    patches, colours = [], []
    j = 0
    while j < ny:
        k = j + 1
        while k < ny and np.array_equal(region.verdict[k], region.verdict[j]):
            k += 1
        for a, b, code in runs(region.verdict[j]):
            patches.append(Rectangle((x.lo + a * dx, y.lo + j * dy), (b - a) * dx, (k - j) * dy))
            colours.append(_COLOURS[code])
        j = k
    return PatchCollection(patches, facecolors=colours, edgecolors=colours, linewidths=0.3)


def plot_region(region: RegionMap, path: str | Path | None = None, *, dpi: int = 120):
    """Draw a map: cells coloured by verdict, each condition's boundary labelled, marks.

    Parameters
    ----------
    region : RegionMap
    path : str or Path, optional
        ``.svg`` or ``.png``; without it the matplotlib Figure is returned unsaved.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    figure = Figure(figsize=(7.0, 5.2), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    x, y = region.x, region.y
    # the cells as rectangles (runs of equal cells merged), vector shapes without an embedded
    # image, so the report's inline SVG fetches and embeds nothing
    ax.add_collection(_cell_patches(region))
    handles = [
        Patch(color=_COLOURS[HOLDS], label="all conditions hold"),
        Patch(color=_COLOURS[UNDECIDED], label="undecided"),
        Patch(color=_COLOURS[FAILS], label="a condition fails"),
    ]
    xx, yy = np.meshgrid(x.floats, y.floats)
    constant = []
    for k, (cid, grid) in enumerate(region.conditions.items()):
        mask = (grid == HOLDS).astype(float)
        if mask.min() == mask.max():
            constant.append(f"{cid} {'holds' if mask[0, 0] else 'does not hold'}")
            continue
        colour = _LINES[k % len(_LINES)]
        lines = ax.contour(xx, yy, mask, levels=[0.5], colors=[colour], linewidths=1.4)
        ax.clabel(lines, fmt={0.5: cid}, fontsize=7, inline=True)
        handles.append(Line2D([], [], color=colour, label=f"boundary of {cid}"))
    for name, marker in (("case", "X"), ("tuned", "*")):
        if name in region.marks:
            mx, my = region.marks[name]
            ax.plot([mx], [my], marker=marker, color="black", markersize=10, linestyle="none")
            handles.append(
                Line2D(
                    [], [], marker=marker, color="black", linestyle="none", label=f"{name} gains"
                )
            )
    ax.set_xlim(x.lo, x.hi)
    ax.set_ylim(y.lo, y.hi)
    ax.set_xlabel(x.label)
    ax.set_ylabel(y.label)
    title = f"{region.theorem} on {region.case}"
    if region.ties:
        title += f" ({'; '.join(region.ties)})"
    ax.set_title(title, fontsize=9)
    failing = [a for a, v in region.assumptions.items() if v != "holds"]
    notes = []
    if failing:
        notes.append(f"assumptions not holding (independent of the gains): {', '.join(failing)}")
    if constant:
        notes.append("over the whole map: " + "; ".join(constant))
    if notes:
        figure.supxlabel("\n".join(notes), fontsize=6.5, x=0.01, ha="left")
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.85)
    if path is not None:
        target = Path(path)
        if target.suffix not in (".svg", ".png"):
            raise InputError("<command line>", "--out", "the figure must be a .svg or .png file")
        metadata = {"Date": None} if target.suffix == ".svg" else None
        atomic_write(
            target,
            lambda stream: figure.savefig(
                stream, format=target.suffix[1:], dpi=dpi, metadata=metadata
            ),
            mode=SHARED,
            field="--out",
        )
    return figure
