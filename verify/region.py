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
evaluation, organised from the conditions' own expressions; nothing here
knows a theorem or a condition by its id.

1. *Profile.*  The names each condition depends on (its expressions' free
   symbols through the quantities, :meth:`verify.theorems.Theorem.needs`)
   say which axes it depends on.  Quantities that depend on no axis gain are
   derived once, at the case's point.
2. *Exact forms.*  A condition whose margin reads only gains and exact values
   (the gains' requirements, DO-ILC's tied conditions, Tayebi's definiteness)
   gets an exact scalar form over the two axis symbols (:class:`_Form`): the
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
   along the coordinates of its axis (:class:`_Lanes`) the same expression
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
from verify.errors import ArgumentError, InputError
from verify.theorems import Condition, Theorem, TheoremInstance, Value, get_theorem
from verify.theorems import symbolic as sy
from verify.theorems.evidence import Evidence
from verify.theorems.values import verdict_of

__all__ = [
    "FAILS",
    "HOLDS",
    "UNDECIDED",
    "Axis",
    "RegionMap",
    "case_at",
    "check_arguments",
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
        Points decided one by one: those an exact form's enclosure left open (decided
        exactly at the rational point, else by the checker), and the cells of two-axis
        conditions without an exact form (the checker's).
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
    if array.ndim:
        # a view of the fresh (contiguous) array, so a matrix is filled entry by entry
        out.reshape(-1)[:] = [value * a for a in array.ravel()]
    else:
        out[()] = value * array[()]
    return out


def _scalar(value: sp.Rational) -> np.ndarray:
    out = np.empty((), dtype=object)
    out[()] = value
    return out


class _Law:
    """The gains at a grid point: the axes' gains, the ties, the case's other gains."""

    def __init__(self, case: Case, theorem: Theorem, xg: str, yg: str) -> None:
        names = {s.name for s in theorem.gains}
        for parameter, g in (("x", xg), ("y", yg)):
            if g not in names:
                raise ArgumentError(
                    parameter, f"{g!r} is not a gain of {theorem.id} ({', '.join(sorted(names))})"
                )
            if g not in case.gains:
                raise InputError(str(case.path), f"gains.{g}", f"missing ({theorem.id} needs it)")
        if xg == yg:
            raise ArgumentError("y", "the two axes must be different gains")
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
        # a gain of size m written as a scalar is a multiple of the identity of any size:
        # the exact forms need no m, and finding it may take a symbolic regressor (dcal),
        # so it is read only when a condition the checker decides needs it
        self.unsized = {
            s.name
            for s in self.theorem.gains
            if s.size == "m" and law.base[s.name].ndim == 0 and s.name not in moving
        }
        wanted = {n for c in self.theorem.all_conditions for n in c.reads} - self.unsized
        self.base = self.instance.environment(wanted=wanted)
        self.static = {
            q.id: self.base[q.id]
            for q in self.theorem.quantities
            if q.id in self.base and not set(self.theorem.dependencies(q.id)) & moving
        }

    def reduced(self, needs: set[str]) -> _Plan:
        """The plan of a group of conditions that depend on ``needs``."""
        return _Plan(frozenset(needs & set(self.law.deps)))

    def at(
        self, x: sp.Rational, y: sp.Rational, conditions: Sequence[Condition], plan: _Plan
    ) -> dict[str, str]:
        """The checker's verdict of each condition at one point (only the plan's gains read
        anew)."""
        self.evaluations += 1
        wanted = {c.id for c in conditions}
        needs = set().union(*(self.theorem.needs(c) for c in wanted))
        base = self.base
        if needs & self.unsized:
            base = self.instance.environment(wanted=needs)
        outcomes = self.instance.evaluate(
            self.law.case_at(x, y),
            conditions=wanted,
            base=base,
            read=plan.moving,
            fixed=self.static,
        )
        return {c.id: outcomes[c.id].verdict for c in conditions}

    def form(self, c: Condition) -> _Form | None:
        """The exact form of a condition, or None where the checker decides it."""
        try:
            form = _Form(self.law, self.base, set(self.law.deps), c)
            # a form with atoms the interval evaluation lacks (an eigenvalue that is a
            # general algebraic number) is refused here, not on the grid
            form.codes({"x": (sp.Integer(1),), "y": (sp.Integer(1),)}, (1, 1))
        except _NoForm:
            return None
        return form


def _axes_of(law: _Law, needs: Sequence[str]) -> set[str]:
    return set().union(*(law.deps.get(n, set()) for n in needs))


# -- the exact form ----------------------------------------------------------------------
#
# A condition whose margin reads only gains and exact values has an exact scalar form over
# the axes: the gains substituted (diagonal matrices by their entries, a multiple of the
# identity by one entry), the quantities that move with the axes inlined, the declared
# matrix functions of diagonal matrices written out (lambda_min(a I) = a, ...).  sympy's
# own evaluation cancels what the law's ties make equal (K_p - sigma K_v = 0), and the
# divisions and square roots met on the way are kept as the form's domain, so that a
# cancelled quotient (0 / max|K_p|) still counts as undefined where its denominator is 0.

_AX = {"x": sp.Symbol("x_axis", real=True), "y": sp.Symbol("y_axis", real=True)}


def _quotient(factors: Sequence[sp.Basic]) -> tuple[list[sp.Basic], list[sp.Basic]]:
    """A product's factors split into the numerator's and the divisors (negative powers)."""
    den = [a for a in factors if a.is_Pow and a.exp.is_negative]
    return [a for a in factors if a not in den], den


class _NoForm(Exception):
    """No exact scalar form here (an interval, a numeric function, a non-diagonal matrix)."""


@dataclass(frozen=True)
class _Diagonal:
    """A diagonal matrix by its entries; a single entry is that multiple of the identity
    of any size (so a gain written as a scalar needs no size)."""

    entries: tuple[sp.Expr, ...]

    def combine(self, other: _Diagonal, op: Callable[[sp.Expr, sp.Expr], sp.Expr]) -> _Diagonal:
        a, b = self.entries, other.entries
        if len(a) != len(b) and 1 not in (len(a), len(b)):
            raise _NoForm("diagonal matrices of different sizes")
        size = max(len(a), len(b))
        a, b = (a * size if len(a) == 1 else a), (b * size if len(b) == 1 else b)
        return _Diagonal(tuple(op(p, q) for p, q in zip(a, b, strict=True)))

    def times(self, factor: sp.Expr) -> _Diagonal:
        return _Diagonal(tuple(factor * e for e in self.entries))


def _diagonal_of(value: np.ndarray) -> sp.Expr | _Diagonal:
    """A case's exact gain (scalar, diagonal list or matrix) as a form."""
    if value.ndim == 0:
        return value[()]
    if value.ndim == 1:
        return _Diagonal(tuple(value.tolist()))
    n = value.shape[0]
    if any(value[i, j] != 0 for i in range(n) for j in range(n) if i != j):
        raise _NoForm("a matrix gain that is not diagonal")
    return _Diagonal(tuple(value[i, i] for i in range(n)))


class _Form:
    """The exact scalar form of a condition's margin over the axis symbols, and its domain.

    ``margin`` is lhs - rhs with the gains at a cell written over ``_AX``;
    ``domain`` holds ``(expression, kind)`` pairs, kind ``"nonzero"`` (a
    denominator) or ``"nonnegative"`` (under a square root): where one is not
    certainly met the checker's evaluation is undefined or its own, and the
    cell is decided by the checker.
    """

    def __init__(self, law: _Law, env: Mapping[str, Value], moving: set[str], c: Condition):
        self.law, self.env, self.moving = law, env, moving
        self.theorem = law.theorem
        self.quantities = {q.id: q for q in self.theorem.quantities}
        self.domain: list[tuple[sp.Expr, str]] = []
        self._memo: dict[str, sp.Expr] = {}
        self.relation = c.relation
        self.margin = self.scalar(c.lhs) - self.scalar(c.rhs)
        self.symbols = {a: s for a, s in _AX.items() if s in self.margin.free_symbols} | {
            a: s for a, s in _AX.items() for e, _ in self.domain if s in e.free_symbols
        }

    # -- building

    def gain(self, name: str) -> sp.Expr | _Diagonal:
        law = self.law
        for axis, gain in (("x", law.xg), ("y", law.yg)):
            if name == gain:
                if law.scaled(name):
                    form = _diagonal_of(law.base[name])
                    return form.times(_AX[axis]) if isinstance(form, _Diagonal) else _AX[axis]
                spec = next(s for s in self.theorem.gains if s.name == name)
                return _AX[axis] if spec.size == "scalar" else _Diagonal((_AX[axis],))
        for gain, factor, base, ratio in law.tied:
            if name == gain:
                scale = self.gain(factor) if factor else ratio
                form = self.gain(base)
                if isinstance(scale, _Diagonal):
                    raise _NoForm("a tie by a matrix")
                return form.times(scale) if isinstance(form, _Diagonal) else scale * form
        form = _diagonal_of(law.base[name])
        spec = next(s for s in self.theorem.gains if s.name == name)
        if spec.size != "scalar" and not isinstance(form, _Diagonal):
            return _Diagonal((form,))
        return form

    def value(self, name: str) -> sp.Expr:
        """A name that is not a gain: an inlined quantity that moves, or an exact value."""
        if name in self._memo:
            return self._memo[name]
        quantity = self.quantities.get(name)
        if quantity is not None and set(self.theorem.dependencies(name)) & self.moving:
            if quantity.expr is None:
                raise _NoForm(f"{name} is a numeric function of an axis gain")
            result = self.scalar(quantity.expr)
        else:
            known = self.env[name].known if name in self.env else None
            if known is None:
                raise _NoForm(f"{name} is known only as an interval")
            result = known
        self._memo[name] = result
        return result

    def matrix(self, expr: sp.Basic) -> _Diagonal:
        if isinstance(expr, sp.MatrixSymbol):
            form = self.gain(expr.name)
            if not isinstance(form, _Diagonal):
                raise _NoForm("a scalar gain used as a matrix")
            return form
        if isinstance(expr, sp.Identity):
            return _Diagonal((sp.Integer(1),))
        if isinstance(expr, sp.MatAdd):
            total = self.matrix(expr.args[0])
            for a in expr.args[1:]:
                total = total.combine(self.matrix(a), lambda p, q: p + q)
            return total
        if isinstance(expr, sp.MatMul):
            coefficient, product = sp.Integer(1), None
            for a in expr.args:
                if not a.is_Matrix:
                    coefficient = coefficient * self.scalar(a)
                    continue
                m = self.matrix(a)
                product = m if product is None else product.combine(m, lambda p, q: p * q)
            if product is None:
                raise _NoForm("a matrix product without a matrix")
            return product.times(coefficient)
        raise _NoForm(f"unsupported matrix expression {expr}")

    def divide(self, a: sp.Expr, b: sp.Expr) -> sp.Expr:
        self.domain.append((b, "nonzero"))
        return a / b

    def gap(self, a: _Diagonal, b: _Diagonal, f: sp.Expr) -> sp.Expr:
        # -max|A - f B| / max|A| over the entries; a diagonal's other entries are zeros,
        # which neither maximum can exceed
        gaps = a.combine(b.times(f), lambda p, q: p - q).entries
        largest = sp.Max(*(sp.Abs(e) for e in a.entries))
        return -self.divide(sp.Max(*(sp.Abs(e) for e in gaps)), largest)

    def function(self, expr: sp.Function) -> sp.Expr:
        if isinstance(expr, sy.lambda_min | sy.definiteness):
            # a diagonal matrix is symmetric: definiteness is its smallest eigenvalue
            return sp.Min(*self.matrix(expr.args[0]).entries)
        if isinstance(expr, sy.lambda_max):
            return sp.Max(*self.matrix(expr.args[0]).entries)
        if isinstance(expr, sy.multiple_gap):
            a, b = (self.matrix(x) for x in expr.args[:2])
            return self.gap(a, b, self.scalar(expr.args[2]))
        if isinstance(expr, sy.proportional_gap):
            a, b = (self.matrix(x) for x in expr.args)
            return self.gap(a, b, self.divide(a.entries[0], b.entries[0]))
        if isinstance(expr, sy.integer_ratio):
            num, den = (self.scalar(x) for x in expr.args)
            if (num.free_symbols | den.free_symbols) or den == 0:
                raise _NoForm("an integer ratio over an axis")
            ratio = num / den
            return ratio if ratio.is_integer else sp.Integer(-1)
        raise _NoForm(f"no form for {expr.func}")

    def scalar(self, expr: sp.Basic) -> sp.Expr:
        if isinstance(expr, sp.Symbol):
            if expr.name in self.theorem.gain_names:
                form = self.gain(expr.name)
                if isinstance(form, _Diagonal):
                    raise _NoForm("a matrix gain used as a scalar")
                return form
            return self.value(expr.name)
        if expr.is_Number:
            return sp.Rational(float(expr)) if isinstance(expr, sp.Float) else expr
        if isinstance(expr, sp.Add):
            return sp.Add(*(self.scalar(a) for a in expr.args))
        if isinstance(expr, sp.Mul):
            num, den = _quotient(expr.args)
            value = sp.Mul(*(self.scalar(a) for a in num))
            for d in den:
                value = self.divide(value, self.scalar(sp.Pow(d.base, -d.exp, evaluate=False)))
            return value
        if isinstance(expr, sp.Pow):
            exponent = expr.exp
            if exponent.is_negative:
                return self.divide(sp.Integer(1), self.scalar(sp.Pow(expr.base, -exponent)))
            base = self.scalar(expr.base)
            if exponent.is_Integer:
                return base**exponent
            if exponent == sp.Rational(1, 2):
                self.domain.append((base, "nonnegative"))
                return sp.sqrt(base)
            raise _NoForm(f"unsupported power {exponent}")
        if isinstance(expr, sp.Max | sp.Min):
            return expr.func(*(self.scalar(a) for a in expr.args))
        if isinstance(expr, sp.Function):
            return self.function(expr)
        raise _NoForm(f"unsupported expression {expr}")

    # -- deciding

    def codes(self, points: Mapping[str, Sequence[sp.Rational]], shape: tuple[int, int]):
        """Verdict codes on a grid (``shape`` rows y, columns x), and the points the
        enclosure left open, each decided exactly (or by ``None``: the checker's)."""
        enclosures = {a: _oriented(_enclose(points[a]), a) for a in self.symbols}
        with np.errstate(all="ignore"):
            margin = ia.sanitize(_interval(self.margin, enclosures))
            codes = _classify(margin, self.relation)
            for expr, kind in self.domain:
                lo, hi = ia.sanitize(_interval(expr, enclosures))
                met = ((lo > 0) | (hi < 0)) if kind == "nonzero" else (lo >= 0)
                codes = np.where(met, codes, UNDECIDED).astype(np.int8)
        codes = np.broadcast_to(codes, shape).copy()
        return codes

    def exact_at(self, x: sp.Rational, y: sp.Rational) -> int | None:
        """The exact code at one point, or None where the checker must decide."""
        at = {_AX["x"]: x, _AX["y"]: y}
        for expr, kind in self.domain:
            value = expr.xreplace(at)
            if not value.is_Rational or (value == 0 if kind == "nonzero" else value < 0):
                return None
        value = self.margin.xreplace(at)
        if not value.is_Rational:
            return None
        met = value >= 0 if self.relation == ">=" else value > 0
        return HOLDS if met else FAILS


# -- the checker's arithmetic along an axis ------------------------------------------------
#
# A condition that reads an interval (a certified constant) is decided by the checker's own
# arithmetic, and the map must reproduce its decision bit for bit.  Along the coordinates of
# one axis the arithmetic of :class:`Value` is followed node by node of the same expression
# trees (:func:`verify.theorems.symbolic.evaluate`): where both operands may be exact, with
# the Values themselves, point by point; where one is an interval at every point, Value's
# interval branch is the same outward-rounded primitive on the same two floats, so it is
# applied to all the points at once.  Declared matrix functions and the declared numeric
# quantities are evaluated point by point on the point's own environment.


@dataclass(frozen=True)
class _Spread:
    """A Value that is an interval (never exact) at every point: its ends and estimates."""

    lo: np.ndarray
    hi: np.ndarray
    est: np.ndarray

    def at(self, k: int) -> Value:
        return Value(float(self.lo[k]), float(self.hi[k]), float(self.est[k]))


_Node = Value | list | _Spread
"""One value along the points: the same Value at all, one Value per point, or a spread."""


def _interval_everywhere(node: _Node) -> bool:
    """Never exact at any point: Value's arithmetic with it is its interval branch."""
    return isinstance(node, _Spread) or (isinstance(node, Value) and node.known is None)


def _ends(node: _Node, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(node, _Spread):
        return node.lo, node.hi, node.est
    values = node if isinstance(node, list) else [node] * count
    return (
        np.array([v.lo for v in values]),
        np.array([v.hi for v in values]),
        np.array([v.est for v in values]),
    )


class _Lanes:
    """Conditions decided by the checker's arithmetic at points along one axis."""

    def __init__(self, ev: _Evaluator, points: Sequence[tuple[sp.Rational, sp.Rational]]):
        self.ev, self.theorem = ev, ev.theorem
        self.points = list(points)
        self.count = len(self.points)
        self.moving = set(ev.law.deps)
        # the names whose value moves with the axes: the axis-set gains and the quantities
        # depending on them
        self.moves = self.moving | {
            q.id
            for q in self.theorem.quantities
            if set(self.theorem.dependencies(q.id)) & self.moving
        }
        self.nodes: dict[str, _Node] = {}
        self._envs: list[Any] | None = None
        self._gains = [ev.law.gains_at(x, y) for x, y in self.points]
        self._scalars: dict[str, list[Value]] = {}
        self._moving_expr: dict[sp.Basic, bool] = {}

    # -- the points' own environments (for what is evaluated point by point)

    def _matrix(self, name: str, k: int) -> sp.ImmutableMatrix:
        spec = next(s for s in self.theorem.gains if s.name == name)
        value = self._gains[k][name]
        size = self.ev.instance.size(spec.size)
        if value.ndim == 0:
            return sp.ImmutableMatrix(value[()] * sp.eye(size))
        if value.ndim == 1:
            return sp.ImmutableMatrix(sp.diag(*value))
        return sp.ImmutableMatrix(value.tolist())

    def envs(self) -> list[Any]:
        if self._envs is None:
            self._envs = []
            for k in range(self.count):
                env = self.ev.base.copy()
                for spec in self.theorem.gains:
                    if spec.name not in self.moving:
                        continue
                    if spec.size == "scalar":
                        env[spec.name] = Value.of_exact(self._gains[k][spec.name][()])
                    else:
                        env.matrices[spec.name] = self._matrix(spec.name, k)
                for name, node in self.nodes.items():
                    env[name] = self._value_at(node, k)
                self._envs.append(env)
        return self._envs

    def _value_at(self, node: _Node, k: int) -> Value:
        if isinstance(node, Value):
            return node
        return node[k] if isinstance(node, list) else node.at(k)

    def _store(self, name: str, node: _Node) -> None:
        self.nodes[name] = node
        if self._envs is not None:
            for k, env in enumerate(self._envs):
                env[name] = self._value_at(node, k)

    # -- arithmetic

    def _moves(self, expr: sp.Basic) -> bool:
        return any(n in self.moving or n in self.nodes for n in sy.names(expr))

    def _each(self, a: _Node, b: _Node, op: Callable[[Value, Value], Value]) -> _Node:
        if isinstance(a, Value) and isinstance(b, Value):
            return op(a, b)
        left = a if isinstance(a, list) else [a] * self.count
        right = b if isinstance(b, list) else [b] * self.count
        return [op(p, q) for p, q in zip(left, right, strict=True)]

    def _binary(self, a: _Node, b: _Node, kind: str) -> _Node:
        ops = {
            "add": (lambda p, q: p + q, ia.add, np.add),
            "sub": (lambda p, q: p - q, ia.sub, np.subtract),
            "mul": (lambda p, q: p * q, ia.mul, np.multiply),
        }
        if kind == "div":
            return self._divide(a, b)
        value_op, interval_op, est_op = ops[kind]
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, value_op)
        # one operand is an interval at every point: Value's interval branch
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(interval_op((alo, ahi), (blo, bhi)))
            est = est_op(aest, best)
        return _Spread(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _divide(self, a: _Node, b: _Node) -> _Node:
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, lambda p, q: p / q)
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        values = b if isinstance(b, list) else [b] * self.count
        zero = np.array(
            [isinstance(v, Value) and v.known is not None and v.known == 0 for v in values]
        )
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.div((alo, ahi), (blo, bhi)))
            est = np.where(
                best != 0, aest / np.where(best != 0, best, 1.0), np.copysign(np.inf, aest)
            )
        lo, hi = np.where(zero, -np.inf, lo), np.where(zero, np.inf, hi)
        return _Spread(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _power(self, a: _Node, k: int) -> _Node:
        if not isinstance(a, _Spread):
            return self._each(a, Value.exact(0), lambda p, _: p**k)
        if k == 0:
            return Value.exact(1)
        if k < 0:
            return self._divide(Value.exact(1), self._power(a, -k))
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.pow_int((a.lo, a.hi), k))
            est = np.power(a.est, k)
        return _Spread(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _sqrt(self, a: _Node) -> _Node:
        if not isinstance(a, _Spread):
            return self._each(a, Value.exact(0), lambda p, _: p.sqrt())
        with np.errstate(all="ignore"):
            lo, hi = ia.sanitize(ia.sqrt((np.maximum(a.lo, 0.0), a.hi)))
            est = np.sqrt(np.maximum(a.est, 0))
        return _Spread(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), est)

    def _pick(self, a: _Node, b: _Node, larger: bool) -> _Node:
        if not _interval_everywhere(a) and not _interval_everywhere(b):
            return self._each(a, b, lambda p, q: p.maximum(q) if larger else p.minimum(q))
        alo, ahi, aest = _ends(a, self.count)
        blo, bhi, best = _ends(b, self.count)
        pick = np.maximum if larger else np.minimum
        est = np.where(np.isnan(aest) | np.isnan(best), np.nan, pick(aest, best))
        return _Spread(pick(alo, blo), pick(ahi, bhi), est)

    def _negate(self, a: _Node) -> _Node:
        if not isinstance(a, _Spread):
            return self._each(a, Value.exact(0), lambda p, _: -p)
        return _Spread(-a.hi + 0.0, -a.lo + 0.0, -a.est + 0.0)

    def evaluate(self, expr: sp.Basic) -> _Node:
        """:func:`verify.theorems.symbolic.evaluate` along the points (same tree, same order)."""
        if not self._moves(expr):
            return sy.evaluate(expr, self.ev.base)
        if isinstance(expr, sp.Symbol):
            if expr.name in self.nodes:
                return self.nodes[expr.name]
            if expr.name not in self._scalars:
                # a scalar gain set by the axis, read as the checker reads it
                self._scalars[expr.name] = [Value.of_exact(g[expr.name][()]) for g in self._gains]
            return self._scalars[expr.name]
        if isinstance(expr, sp.Add):
            total = self.evaluate(expr.args[0])
            for a in expr.args[1:]:
                total = self._binary(total, self.evaluate(a), "add")
            return total
        if isinstance(expr, sp.Mul):
            # as symbolic.evaluate: -x an exact negation, the divisors one by one
            negate = sum(1 for a in expr.args if a == sp.S.NegativeOne) % 2 == 1
            num, den = _quotient([a for a in expr.args if a != sp.S.NegativeOne])
            value = self.evaluate(num[0]) if num else Value.exact(1)
            for a in num[1:]:
                value = self._binary(value, self.evaluate(a), "mul")
            for d in den:
                base, k = self.evaluate(d.base), -d.exp
                if k.is_Integer:
                    for _ in range(int(k)):
                        value = self._divide(value, base)
                else:
                    value = self._divide(value, self._exponent(base, k))
            return self._negate(value) if negate else value
        if isinstance(expr, sp.Pow):
            return self._exponent(self.evaluate(expr.base), expr.exp)
        if isinstance(expr, sp.Max | sp.Min):
            values = [self.evaluate(a) for a in expr.args]
            best = values[0]
            for v in values[1:]:
                best = self._pick(best, v, isinstance(expr, sp.Max))
            return best
        if isinstance(expr, sp.Function):
            # a declared matrix function: the checker's, at each point
            return [sy.evaluate(expr, env) for env in self.envs()]
        raise ValueError(f"unsupported expression {expr}")

    def _exponent(self, base: _Node, exponent: sp.Rational) -> _Node:
        if exponent.is_Integer:
            return self._power(base, int(exponent))
        if exponent == sp.Rational(1, 2):
            return self._sqrt(base)
        if exponent == sp.Rational(-1, 2):
            return self._divide(Value.exact(1), self._sqrt(base))
        raise ValueError(f"unsupported power {exponent}")

    def guarded(self, expr: sp.Basic) -> _Node:
        """:func:`verify.theorems.symbolic.guarded` evaluation: where the arithmetic along
        the points raises, the expression is evaluated point by point, each guarded."""
        try:
            return self.evaluate(expr)
        except (ValueError, ZeroDivisionError, ArithmeticError, TypeError):
            return [sy.guarded(lambda env=env: sy.evaluate(expr, env)) for env in self.envs()]

    # -- quantities and conditions

    def derive(self, needs: set[str]) -> None:
        """The quantities the names depend on that move with the axis, in their order."""
        for quantity in self.theorem.order:
            if quantity.id not in needs or quantity.id in self.nodes:
                continue
            if quantity.id in self.ev.static:
                continue
            if quantity.expr is not None:
                node = self.guarded(quantity.expr)
            else:
                node = [quantity.evaluate(env) for env in self.envs()]
            self._store(quantity.id, node)

    def codes(self, c: Condition) -> np.ndarray:
        """The checker's verdict codes of a condition at the points."""
        self.derive(set(self.theorem.needs(c.id)))
        lhs, rhs = self.guarded(c.lhs), self.guarded(c.rhs)
        if not isinstance(lhs, _Spread) and not isinstance(rhs, _Spread):
            left = lhs if isinstance(lhs, list) else [lhs] * self.count
            right = rhs if isinstance(rhs, list) else [rhs] * self.count
            return np.array(
                [_CODE[verdict_of(p, q, c.relation)[0]] for p, q in zip(left, right, strict=True)],
                dtype=np.int8,
            )
        margin = self._binary(lhs, rhs, "sub")
        return _classify((margin.lo, margin.hi), c.relation)


def _interval(expr: sp.Expr, leaves: Mapping[str, ia.Interval]) -> ia.Interval:
    """Outward-rounded enclosure of an exact form, vectorised over the axis enclosures."""
    if isinstance(expr, sp.Symbol):
        return leaves[next(a for a, s in _AX.items() if s == expr)]
    if expr.is_Rational:
        return ia.const(Fraction(int(expr.p), int(expr.q)))
    args = [a for a in expr.args]
    if isinstance(expr, sp.Add):
        total = _interval(args[0], leaves)
        for a in args[1:]:
            total = ia.add(total, _interval(a, leaves))
        return total
    if isinstance(expr, sp.Mul):
        num, den = _quotient(args)
        value = _interval(num[0], leaves) if num else ia.const(1)
        for a in num[1:]:
            value = ia.mul(value, _interval(a, leaves))
        for d in den:
            value = ia.div(value, _interval(sp.Pow(d.base, -d.exp), leaves))
        return value
    if isinstance(expr, sp.Pow):
        base, k = _interval(expr.base, leaves), expr.exp
        if k.is_Integer:
            if k > 0:
                return ia.pow_int(base, int(k))
            return ia.div(ia.const(1), ia.pow_int(base, int(-k)))
        if k == sp.Rational(1, 2):
            return ia.sqrt(base)
        if k == sp.Rational(-1, 2):
            return ia.div(ia.const(1), ia.sqrt(base))
    if isinstance(expr, sp.Abs):
        return ia.abs_(_interval(args[0], leaves))
    if isinstance(expr, sp.Max | sp.Min):
        pick = np.maximum if isinstance(expr, sp.Max) else np.minimum
        parts = [_interval(a, leaves) for a in args]
        lo, hi = parts[0]
        for p in parts[1:]:
            lo, hi = pick(lo, p[0]), pick(hi, p[1])
        return lo, hi
    raise _NoForm(f"no interval evaluation of {expr}")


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
        raise ArgumentError("ranges", f"expected XMIN,XMAX,YMIN,YMAX, got {text}")
    if not (values[0] < values[1] and values[2] < values[3]):
        raise ArgumentError("ranges", "each minimum must be below its maximum")
    return values[0], values[1], values[2], values[3]


class _Decider:
    """Verdict codes of conditions on grids: the exact forms vectorised, the checker else.

    A form's enclosure decides every point it certainly can (the form is exact, so it
    agrees with the checker's exact decision there); the points it leaves open are
    decided exactly from the form at the rational point, or, where the form is not
    rational or its domain is not met there, by the checker.
    """

    def __init__(self, ev: _Evaluator, conditions: Sequence[Condition]) -> None:
        self.ev = ev
        self.forms = {c.id: ev.form(c) for c in conditions}
        self.opened: dict[str, int] = {}
        """Points of each condition the enclosure left open (decided one by one)."""

    def codes(
        self,
        conditions: Sequence[Condition],
        xs: Sequence[sp.Rational],
        ys: Sequence[sp.Rational],
        plan: _Plan,
    ) -> dict[str, np.ndarray]:
        """Codes ``(len(ys), len(xs))`` of each condition at the points (xs[i], ys[j])."""
        out: dict[str, np.ndarray] = {}
        shape = (len(ys), len(xs))
        checked = []
        for c in conditions:
            form = self.forms[c.id]
            if form is None:
                checked.append(c)
                continue
            grid = form.codes({"x": xs, "y": ys}, shape)
            open_points = np.argwhere(grid == UNDECIDED)
            for j, i in open_points:
                code = form.exact_at(xs[i], ys[j])
                if code is None:
                    code = _CODE[self.ev.at(xs[i], ys[j], [c], plan)[c.id]]
                grid[j, i] = code
            self.opened[c.id] = self.opened.get(c.id, 0) + len(open_points)
            out[c.id] = grid
        if checked and min(shape) == 1:
            # along one axis (or at one point): the checker's arithmetic, vectorised
            lanes = _Lanes(self.ev, [(xv, yv) for yv in ys for xv in xs])
            out |= {c.id: lanes.codes(c).reshape(shape) for c in checked}
        elif checked:
            grids = {c.id: np.zeros(shape, dtype=np.int8) for c in checked}
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    for cid, verdict in self.ev.at(xv, yv, checked, plan).items():
                        grids[cid][j, i] = _CODE[verdict]
            out |= grids
        return out


def _switch_extent(
    decider: _Decider, axis: str, conditions: list[Condition], plan: _Plan, c: float
) -> float:
    """Upper end of the default range of one axis: 2c, or past the conditions' switch points."""
    law = decider.ev.law
    hi = 2 * c
    if not conditions:
        return hi
    probes = [sp.Rational(f"{c * 2.0**k:.6g}") for k in _PROBES]
    if axis == "x":
        grids = decider.codes(conditions, probes, (law.case_coordinate(law.yg),), plan)
    else:
        grids = {
            cid: g.T
            for cid, g in decider.codes(
                conditions, (law.case_coordinate(law.xg),), probes, plan
            ).items()
        }
    previous = None
    for k, v in enumerate(probes):
        verdicts = {cid: int(g[0, k]) for cid, g in grids.items()}
        if previous is not None and verdicts != previous and float(v) > hi / 1.25:
            hi = max(hi, 1.25 * float(v))
        previous = verdicts
    return hi


# -- the map -------------------------------------------------------------------------------


def _arguments(case: Case, theorem_id: str, x, y, ranges, size) -> tuple[_Law, Any]:
    if not (isinstance(size, int) and 2 <= size <= _MAX_SIZE):
        raise ArgumentError("size", f"must be an integer in [2, {_MAX_SIZE}]")
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    dx, dy = default_axes(theorem)
    return _Law(case, theorem, x or dx, y or dy), _parse_range(ranges)


def check_arguments(
    case: Case,
    theorem_id: str,
    *,
    x: str | None = None,
    y: str | None = None,
    ranges: str | Sequence[float] | None = None,
    size: int = 200,
) -> None:
    """Refuse the arguments :func:`region_map` would refuse before any work is done (the
    constants), with the same :class:`ArgumentError`.

    Parameters
    ----------
    case, theorem_id, x, y, ranges, size
        As for :func:`region_map`.
    """
    _arguments(case, theorem_id, x, y, ranges, size)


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
    assumptions: Mapping[str, str] | None = None,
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
    assumptions : mapping of str to str, optional
        The verdicts of the theorem's assumptions when they are already decided on these
        constants (a check's); default: decided here.  They do not depend on the gains.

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
    law, given = _arguments(case, theorem_id, x, y, ranges, size)
    theorem = law.theorem
    values = base_values(dict(constants), case)
    ev = _Evaluator(law, values)
    conditions = list(ev.theorem.all_conditions)
    cx, cy = law.case_coordinate(law.xg), law.case_coordinate(law.yg)
    needs = {c.id: set(theorem.needs(c.id)) for c in conditions}
    depends = {c.id: _axes_of(law, needs[c.id]) for c in conditions}
    decider = _Decider(ev, conditions)

    def group(axes: set[str]) -> list[Condition]:
        return [c for c in conditions if depends[c.id] == axes]

    def plan(group: list[Condition]) -> _Plan:
        return ev.reduced(set().union(*(needs[c.id] for c in group)))

    # ranges
    if given is None:
        base = {"x": float(cx), "y": float(cy)}
        his = {
            a: _switch_extent(decider, a, group({a}), plan(group({a})), base[a]) for a in ("x", "y")
        }
        if any(d == {"x", "y"} for d in depends.values()):
            factor = max(his[a] / (2 * base[a]) for a in his)
            his = {a: max(his[a], factor * 2 * base[a]) for a in his}
        given = (0.0, his["x"], 0.0, his["y"])
    xs, ys = _grid(given[0], given[1], size), _grid(given[2], given[3], size)
    decider.opened.clear()  # the probes of the ranges are not cells of the map

    # each group on the coordinates it depends on, broadcast over the map
    grids: dict[str, np.ndarray] = {}
    how: dict[str, str] = {}
    points = {"x": (xs, (cy,)), "y": ((cx,), ys), "": ((cx,), (cy,)), "xy": (xs, ys)}
    for key, axes in (("x", {"x"}), ("y", {"y"}), ("", set()), ("xy", {"x", "y"})):
        members = group(axes)
        if not members:
            continue
        unformed = [c for c in members if decider.forms[c.id] is None]
        if key == "xy" and unformed and size * size > max_cells:
            raise ArgumentError(
                "max_cells",
                f"condition {unformed[0].id} depends on both {law.xg} and {law.yg} and has "
                f"no exact form here: {size * size} cells one by one exceed the limit "
                f"{max_cells} (a smaller size, or raise max_cells)",
            )
        found = decider.codes(members, *points[key], plan(members))
        for c in members:
            grids[c.id] = np.broadcast_to(found[c.id], (size, size)).copy()
            if decider.forms[c.id] is not None:
                how[c.id] = "exact form in interval arithmetic"
            elif key == "xy":
                how[c.id] = "checker cell by cell"
            elif key:
                how[c.id] = f"checker's arithmetic along the {key} coordinates"
            else:
                how[c.id] = "checker's arithmetic once (no axis gain)"
        for c in members:
            if decider.opened.get(c.id):
                how[c.id] += (
                    f"; {decider.opened[c.id]} points it leaves open decided exactly one by one"
                )
    formed = [c for c in conditions if decider.forms[c.id] is not None and depends[c.id]]
    _agree_at_corners(ev, formed, grids, xs, ys)
    exact_cells = sum(decider.opened.values()) + sum(
        size * size for c in group({"x", "y"}) if decider.forms[c.id] is None
    )

    ordered = {c.id: grids[c.id] for c in conditions}
    stack = np.stack(list(ordered.values()))
    verdict = np.where(
        (stack == HOLDS).all(axis=0), HOLDS, np.where((stack == FAILS).any(axis=0), FAILS, 0)
    ).astype(np.int8)
    if assumptions is None:
        evidence = Evidence(case, values)
        assumptions = {a.id: a.evaluate(evidence).verdict for a in theorem.assumptions}
    else:
        missing = [a.id for a in theorem.assumptions if a.id not in assumptions]
        if missing:
            raise ArgumentError("assumptions", f"no verdict of {', '.join(missing)}")
        assumptions = {a.id: assumptions[a.id] for a in theorem.assumptions}
    marks = {"case": (float(cx), float(cy))}
    if tuned is not None:
        missing = [g for g in (law.xg, law.yg) if g not in tuned]
        if missing:
            raise ArgumentError("tuned", f"the tuned gains lack {', '.join(missing)}")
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


def _agree_at_corners(
    ev: _Evaluator, formed: Sequence[Condition], grids: Mapping[str, np.ndarray], xs, ys
) -> None:
    """The exact forms and the checker agree at the map's corners (a disagreement is a bug).

    A condition reading a gain the map left unsized (an m x m gain written as a scalar)
    is not compared: the checker would need m, which may take a symbolic regressor.
    """
    chosen = [c for c in formed if not set(ev.theorem.needs(c.id)) & ev.unsized]
    if not chosen:
        return
    plan = _Plan(frozenset(ev.law.deps))
    last = len(xs) - 1
    for j, i in ((0, 0), (0, last), (last, 0), (last, last)):
        for cid, verdict in ev.at(xs[i], ys[j], chosen, plan).items():
            if _CODE[verdict] != grids[cid][j, i]:
                raise RuntimeError(
                    f"region: the exact form of {cid} gives {_WORD[int(grids[cid][j, i])]} "
                    f"at ({xs[i]}, {ys[j]}), the checker {verdict}"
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
            raise ArgumentError("path", "the figure must be a .svg or .png file")
        metadata = {"Date": None} if target.suffix == ".svg" else None
        atomic_write(
            target,
            lambda stream: figure.savefig(
                stream, format=target.suffix[1:], dpi=dpi, metadata=metadata
            ),
            mode=SHARED,
            field="path",
        )
    return figure
