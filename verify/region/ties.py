"""The gains at a map's points: the two axis gains, the law's ties, the case's others.

An axis gain written as a scalar in the case (``K_v = 27``, i.e. 27 I) is
the axis value itself; one written as a list or matrix is scaled, gain =
value x (the case's gain), so the case sits at 1.  The law's ties
(:attr:`verify.theorems.Theorem.ties`, DO-ILC's K_p = sigma K_v and eta = mu
K_v at the case's mu) hold at every point when the axes are the gains they
tie, so every point is a controller of the law.  Every gain is an exact
rational (:class:`GainLaw` keeps the case's as written).

The ties are imposed by the map, not read from the case: a case whose own
gains break them (K_p != sigma K_v, or an eta that is no multiple of K_v,
whose mu is then read from eta's first entry) is not a point of the map,
and :meth:`GainLaw.broken_ties` names the ties it breaks.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import sympy as sp

from verify.case import Case
from verify.errors import ArgumentError, InputError
from verify.theorems import Theorem, get_theorem

__all__ = ["GainLaw", "case_at", "default_axes"]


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


class GainLaw:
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
                    self.ties.append(
                        f"{gain} = mu {base}, mu = {ratio} (the case's {gain}[1,1] / {base}[1,1])"
                    )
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

    def coordinates(self, point: Case) -> tuple[sp.Rational, sp.Rational]:
        """Where the gains of ``point`` sit on the two axes (the first nonzero entry's ratio
        to the case's, for a scaled axis)."""
        table = _exact_table(point)

        def coordinate(gain: str) -> sp.Rational:
            value = table[gain]
            if not self.scaled(gain):
                return _full(value, 1)[0, 0]
            written = _full(self.base[gain], 1)
            value = _full(value, written.rows)
            k = next((k for k in range(len(written)) if written[k] != 0), None)
            return sp.Integer(0) if k is None else value[k] / written[k]

        return coordinate(self.xg), coordinate(self.yg)

    def off_map(self, point: Case) -> list[str]:
        """Why the gains of ``point`` are no point of the map (empty: they are one).

        They are compared exactly with the gains the map gives at their own
        coordinates (:meth:`coordinates`): a tied gain that differs breaks its
        tie, an axis gain that differs is no multiple of the case's, any other
        gain is not the case's.
        """
        table = _exact_table(point)
        at = self.gains_at(*self.coordinates(point))
        tied = dict(zip((t[0] for t in self.tied), self.ties, strict=True))
        reasons = []
        for gain in self.base:
            if gain in table and _same(table[gain], at[gain]):
                continue
            if gain in tied:
                reasons.append(f"breaks the tie {tied[gain]}")
            elif gain in (self.xg, self.yg):
                reasons.append(f"{gain} is no multiple of the case's {gain}")
            else:
                reasons.append(f"{gain} is not the case's {gain}")
        return reasons


def _full(value: np.ndarray, size: int) -> sp.Matrix:
    """A gain as a matrix: a scalar a as a I (``size`` x ``size``), a list as its diagonal."""
    if value.ndim == 0:
        return value[()] * sp.eye(size)
    if value.ndim == 1:
        return sp.diag(*value.tolist())
    return sp.Matrix(value.tolist())


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two gains are the same matrix, exactly (a scalar standing for a multiple of I)."""
    size = max((1, *a.shape, *b.shape))
    return _full(a, size) == _full(b, size)


def case_at(case: Case, theorem_id: str, x: str, y: str, xv: Any, yv: Any) -> Case:
    """The case with gains ``x`` and ``y`` set to the axis values ``xv``, ``yv`` (exact).

    As a map's cell: the law's ties applied (DO-ILC's K_p = sigma K_v, eta = mu K_v when the
    axes are sigma and K_v), a scaled axis multiplying the case's gain.
    """
    theorem = get_theorem(theorem_id, base_law=case.base_law, file=str(case.path))
    return GainLaw(case, theorem, x, y).case_at(sp.Rational(xv), sp.Rational(yv))
