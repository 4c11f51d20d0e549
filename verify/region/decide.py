"""Deciding conditions on grids: the exact forms vectorised, the checker's arithmetic else.

:class:`PointChecker` is the checker's evaluation
(:class:`verify.theorems.TheoremInstance`) at single points of a map, its
quantities that depend on no axis gain derived once.  :class:`GridDecider`
chooses, per condition, how a grid of points is decided: by the condition's
exact form (:mod:`verify.region.forms`) in interval arithmetic, the points
it leaves open decided exactly or by the checker; along one axis by the
checker's own arithmetic vectorised (:mod:`verify.region.lanes`); else cell
by cell by the checker.  :func:`switch_extent` probes a condition along an
axis for the default range.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from verify.region.codes import CODE, UNDECIDED
from verify.region.forms import ExactForm
from verify.region.intervals import NoForm
from verify.region.lanes import AxisLanes
from verify.region.ties import GainLaw
from verify.theorems import Condition, TheoremInstance, Value

__all__ = ["GridDecider", "Plan", "PointChecker", "axes_of", "switch_extent"]

PROBES = range(-8, 13)
"""The probes of a one-axis condition for the default range: c 2^k."""


@dataclass(frozen=True)
class Plan:
    """The axis-set gains a group of conditions reads (the others are the case's)."""

    moving: frozenset[str]


class PointChecker:
    """The checker's evaluation (:class:`TheoremInstance`) at the points of a grid.

    A quantity depending on no axis-set gain (:meth:`Theorem.dependencies`) is
    the same at every point: it is derived once, at the case's point, and
    taken as given at the others.
    """

    def __init__(self, law: GainLaw, values: dict[str, Value]) -> None:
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

    def reduced(self, needs: set[str]) -> Plan:
        """The plan of a group of conditions that depend on ``needs``."""
        return Plan(frozenset(needs & set(self.law.deps)))

    def at(
        self, x: sp.Rational, y: sp.Rational, conditions: Sequence[Condition], plan: Plan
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

    def form(self, c: Condition) -> ExactForm | None:
        """The exact form of a condition, or None where the checker decides it."""
        try:
            form = ExactForm(self.law, self.base, set(self.law.deps), c)
            # a form with atoms the interval evaluation lacks (an eigenvalue that is a
            # general algebraic number) is refused here, not on the grid
            form.codes({"x": (sp.Integer(1),), "y": (sp.Integer(1),)}, (1, 1))
        except NoForm:
            return None
        return form


def axes_of(law: GainLaw, needs: Sequence[str]) -> set[str]:
    return set().union(*(law.deps.get(n, set()) for n in needs))


class GridDecider:
    """Verdict codes of conditions on grids: the exact forms vectorised, the checker else.

    A form's enclosure decides every point it certainly can (the form is exact, so it
    agrees with the checker's exact decision there); the points it leaves open are
    decided exactly from the form at the rational point, or, where the form is not
    rational or its domain is not met there, by the checker.
    """

    def __init__(self, ev: PointChecker, conditions: Sequence[Condition]) -> None:
        self.ev = ev
        self.forms = {c.id: ev.form(c) for c in conditions}
        self.opened: dict[str, int] = {}
        """Points of each condition the enclosure left open (decided one by one)."""

    def codes(
        self,
        conditions: Sequence[Condition],
        xs: Sequence[sp.Rational],
        ys: Sequence[sp.Rational],
        plan: Plan,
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
                    code = CODE[self.ev.at(xs[i], ys[j], [c], plan)[c.id]]
                grid[j, i] = code
            self.opened[c.id] = self.opened.get(c.id, 0) + len(open_points)
            out[c.id] = grid
        if checked and min(shape) == 1:
            # along one axis (or at one point): the checker's arithmetic, vectorised
            lanes = AxisLanes(self.ev, [(xv, yv) for yv in ys for xv in xs])
            out |= {c.id: lanes.codes(c).reshape(shape) for c in checked}
        elif checked:
            grids = {c.id: np.zeros(shape, dtype=np.int8) for c in checked}
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    for cid, verdict in self.ev.at(xv, yv, checked, plan).items():
                        grids[cid][j, i] = CODE[verdict]
            out |= grids
        return out


def switch_extent(
    decider: GridDecider, axis: str, conditions: list[Condition], plan: Plan, c: float
) -> float:
    """Upper end of the default range of one axis: 2c, or past the conditions' switch points."""
    law = decider.ev.law
    hi = 2 * c
    if not conditions:
        return hi
    probes = [sp.Rational(f"{c * 2.0**k:.6g}") for k in PROBES]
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
