"""Declarative theorems: identifier, source, gains, quantities, assumptions, conditions.

A :class:`Theorem` is meant to be read next to the paper, line by line, the
way a CVXPY problem is read as an objective plus constraints: it lists the
gains the law takes (and what the law requires of them), the derived
quantities the paper defines and the conditions ``lhs >= rhs`` (or ``>``),
each side a sympy expression over named symbols (:mod:`verify.theorems.symbolic`),
with the paper's LaTeX statement and equation numbers, and the assumptions.
Nothing here knows how the constants are computed; a
:class:`verify.theorems.instance.TheoremInstance` evaluates a theorem on a
case's certified constants, and is the one place that does.

What follows from the expressions rather than being written beside them:

* the dependencies of a quantity and of a condition (:meth:`Theorem.needs`):
  the free symbols, closed through the quantities they name;
* the order in which the quantities are derived (:attr:`Theorem.order`): a
  topological sort of their dependency graph, not their order in the tuple
  (a cycle is refused when the theorem is declared);
* the constants the theorem needs from the bounds stage
  (:attr:`Theorem.constants`): the symbols that are neither gains nor
  quantities, plus those the assumptions read;
* the line "with the numbers" (:meth:`Condition.numbers`).

What the law requires of its gains (positive, positive definite) is part of
the theorem too: :attr:`Theorem.all_conditions` puts one condition per
requirement of a :class:`GainSpec` before the paper's own, so a gain of the
right shape that is not positive definite *fails* with its margin, like any
other condition, rather than being refused as input.

The values the expressions are evaluated on are :class:`Value` intervals
(:mod:`verify.theorems.values`: exact numbers where known, verdicts without
tolerance).

Readings
--------
Where the paper's printed formula and the toolkit's re-derivation of it
differ, the quantity is declared once with both (:class:`Reading`,
``Quantity(readings={"printed": ..., "derived": ...})``), each with its
expression, its LaTeX and why it reads so.  A theorem is evaluated under one
reading at a time (:meth:`Theorem.under`); the printed one is the reading of
record (:data:`PRINTED`), since a verifier of a published theorem may not
quietly be weaker than the paper; the check evaluates the others too and
shows both wherever the verdicts differ.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import sympy as sp

from verify.bounds.registry import family_of
from verify.bounds.registry import latex_symbols as constant_symbols
from verify.defaults import PRINTED, READINGS
from verify.theorems import symbolic as sy
from verify.theorems.values import UNDEFINED, Value, Verdict

__all__ = [
    "PRINTED",
    "READINGS",
    "UNDEFINED",
    "Assumption",
    "AssumptionOutcome",
    "Condition",
    "GainSpec",
    "Quantities",
    "Quantity",
    "Reading",
    "Theorem",
    "Value",
]


class Quantities(sy.NamedAccess, dict):
    """Name -> Value map the expressions are evaluated on; attribute access for readability.

    The gains also travel as exact matrices (``m(name)``), for the conditions
    on their eigenvalues.
    """

    def __init__(self, values: Mapping[str, Value] = (), matrices=None) -> None:
        super().__init__(values)
        self.matrices: dict[str, Any] = dict(matrices or {})

    def m(self, name: str) -> Any:
        """A gain as a matrix."""
        return self.matrices[name]

    def __contains__(self, name: object) -> bool:
        return dict.__contains__(self, name) or name in self.matrices

    def copy(self) -> Quantities:
        """A shallow copy (values and matrices)."""
        return Quantities(self, self.matrices)


@dataclass(frozen=True)
class GainSpec:
    """A gain of a control law.

    Attributes
    ----------
    name : str
        Key in the case's ``[gains]`` table.
    size : {"scalar", "n", "m"}
        A scalar, an n x n matrix (n joints) or an m x m matrix (m learned
        parameters, given by the theorem's ``parameter_count``).
    requirement : {"pd", "positive", "psd", None}
        What the law itself requires; each becomes a condition of the theorem
        (:attr:`Theorem.all_conditions`).
    description : str
    latex : str
    source : str
        Where the law states the requirement.
    feedback : {"position", "velocity", None}
        Whether the law multiplies the position or the velocity error by the
        gain (a PD gain), for the torque the gains ask for.
    held : str
        Why tuning keeps the case's value of the gain (empty: the tuner may
        choose it): the conditions depend on it other than convexly, e.g. the
        gain enters the constants' formulas nonlinearly.
    identity : str
        Where the law takes the matrix gain as a scalar times the identity
        (empty: any matrix of its size).  The theorem checks that form as a
        hypothesis; tuning chooses such a gain as one scalar.
    """

    name: str
    size: Literal["scalar", "n", "m"]
    requirement: Literal["pd", "positive", "psd"] | None
    description: str
    latex: str = ""
    source: str = ""
    feedback: Literal["position", "velocity"] | None = None
    held: str = ""
    identity: str = ""

    @property
    def symbol(self) -> sp.Basic:
        """The gain's symbol in the expressions (a matrix symbol for a matrix gain)."""
        return sy.scalar(self.name) if self.size == "scalar" else sy.matrix(self.name)

    def condition(self, law: str) -> Condition | None:
        """The requirement as a condition (None without one)."""
        if self.requirement is None:
            return None
        tex = self.latex or self.name
        source = self.source or f"law {law}"
        strict = self.requirement != "psd"
        rel = ">" if strict else r"\ge"
        if self.size == "scalar":
            suffix = "nonnegative" if self.requirement == "psd" else "positive"
            lhs, latex = self.symbol, rf"{tex} {rel} 0"
        else:
            suffix = self.requirement
            lhs, latex = sy.definiteness(self.symbol), rf"{tex} = {tex}^T {rel} 0"
        return Condition(
            f"{self.name}_{suffix}", latex, source, lhs, sp.Integer(0), ">" if strict else ">="
        )


@dataclass(frozen=True)
class Reading:
    """One reading of a quantity the paper prints: its expression and LaTeX under it.

    Attributes
    ----------
    expr : sympy expression
    latex : str
    note : str
        What the reading is and where it comes from (for a derived one: the derivation's
        place).
    """

    expr: sp.Expr
    latex: str
    note: str


@dataclass(frozen=True)
class Quantity:
    """A quantity the paper defines from gains and constants, e.g. psi.

    Either ``expr``, a sympy expression over named symbols, or a declared
    numeric ``function`` of the :class:`verify.theorems.symbolic.Inputs` named
    by ``inputs`` (names or ``fnmatch`` patterns), for what cannot be an
    expression, or ``readings``: the expression under each reading of the
    paper (:data:`READINGS`, the printed one among them), of which ``read_as``
    names the one evaluated (``expr`` and ``latex`` are then set from it).

    Attributes
    ----------
    id : str
    latex : str
        The definition as the paper writes it.
    source : str
    expr : sympy expression, optional
    function : callable, optional
    inputs : tuple of str
    description : str
    symbol : str
        LaTeX of the quantity's own symbol in the derived formulas (default: sympy's).
    readings : mapping of str to Reading
        The quantity under each reading (empty: it has one).
    read_as : str
        The reading evaluated, one of ``readings`` (:data:`PRINTED` by default).
    undefined : str
        What it means that the quantity has no value (a construction the numbers
        do not admit, as "no split exists"); a quantity without one that reads
        an undefined quantity is undefined for that one's reason.
    """

    id: str
    latex: str
    source: str
    expr: sp.Expr | None = None
    function: Callable[[sy.Inputs], Value] | None = None
    inputs: tuple[str, ...] = ()
    description: str = ""
    symbol: str = ""
    # not part of the key (equality, hash, the memo's): the expression read is
    readings: Mapping[str, Reading] = field(default_factory=dict, compare=False)
    read_as: str = PRINTED
    undefined: str = ""

    def __post_init__(self) -> None:
        if self.readings:
            unknown = set(self.readings) - set(READINGS)
            if PRINTED not in self.readings or unknown or self.read_as not in self.readings:
                raise ValueError(
                    f"quantity {self.id}: readings must include {PRINTED!r}, be among "
                    f"{READINGS} and include read_as"
                )
            if self.function is not None:
                raise ValueError(f"quantity {self.id}: give readings or a function")
            chosen = self.readings[self.read_as]
            object.__setattr__(self, "expr", chosen.expr)
            object.__setattr__(self, "latex", chosen.latex)
        if (self.expr is None) == (self.function is None):
            raise ValueError(f"quantity {self.id}: give either an expression or a function")

    def under(self, reading: str) -> Quantity:
        """The quantity under ``reading`` (itself when it has one reading only)."""
        if not self.readings:
            return self
        return dataclasses.replace(self, read_as=reading)

    @functools.cached_property
    def reads(self) -> tuple[str, ...]:
        """The names (or patterns) the quantity is computed from."""
        return sy.names(self.expr) if self.expr is not None else self.inputs

    def evaluate(self, env: Quantities) -> Value:
        """The quantity's Value on ``env`` (unbounded where it is undefined)."""
        if self.expr is not None:
            return sy.guarded(lambda: sy.evaluate(self.expr, env))
        return sy.guarded(lambda: Value.of(self.function(sy.Inputs(env, self.inputs))))


@dataclass(frozen=True)
class Condition:
    """A condition ``lhs >= rhs`` (or ``lhs > rhs``) of a theorem.

    Both sides are evaluated as intervals (:meth:`sides`) and their margin
    ``lhs - rhs`` decides it without a tolerance
    (:func:`verify.theorems.values.verdict_of`): it holds when the margin's lower
    end is at least zero (above zero for ``>``), fails when its upper end is below
    (at most zero for ``>``), and is undecided otherwise.

    Attributes
    ----------
    id : str
    latex : str
        The statement as in the paper.
    source : str
        Equation numbers.
    lhs, rhs : sympy expressions
        Over named symbols (:mod:`verify.theorems.symbolic`).
    relation : {">=", ">"}
    """

    id: str
    latex: str
    source: str
    lhs: sp.Expr
    rhs: sp.Expr
    relation: Literal[">=", ">"] = ">="

    @functools.cached_property
    def reads(self) -> tuple[str, ...]:
        """The names both sides read directly."""
        return sy.names(self.lhs, self.rhs)

    def sides(self, env: Quantities) -> tuple[Value, Value]:
        """(lhs, rhs) on ``env``, each unbounded where it is undefined."""
        return (
            sy.guarded(lambda: sy.evaluate(self.lhs, env)),
            sy.guarded(lambda: sy.evaluate(self.rhs, env)),
        )

    def numbers(
        self,
        env: Quantities,
        symbols: Mapping[str, str] | None = None,
        quantities: Collection[str] = (),
    ) -> str:
        """The condition with the values' estimates written in.

        A side that is one of the derived ``quantities`` or one declared
        function (an eigenvalue) is written with its name: ``\\alpha = 1.29``.
        """

        def side(expr: sp.Expr) -> str:
            text = sy.numbers(expr, env, symbols)
            named = isinstance(expr, sy.Declared) or (
                isinstance(expr, sp.Symbol) and expr.name in quantities
            )
            return f"{sy.latex(expr, symbols)} = {text}" if named else text

        rel = ">" if self.relation == ">" else r"\ge"
        return f"{side(self.lhs)} {rel} {side(self.rhs)}"


@dataclass(frozen=True)
class AssumptionOutcome:
    """Verdict of an assumption with its reason."""

    verdict: Verdict
    detail: str


@dataclass(frozen=True)
class Assumption:
    """An assumption of a theorem, decided from the case and the evidence.

    ``constants`` names the certified constants the decision reads.
    """

    id: str
    latex: str
    source: str
    evaluate: Callable[[Any], AssumptionOutcome]
    description: str = ""
    constants: tuple[str, ...] = ()


_TRAJECTORY = ("T", "sup_qd", "sup_qdd")
"""Names the check stage provides besides the bounds' constants: the horizon and the
desired trajectory's bounds (always computed)."""

TORQUE_ENVELOPE = ("e_max", "edot_max")
"""The error envelope's names in a theorem's torque expression (tuning provides them)."""


@dataclass(frozen=True)
class Theorem:
    """One theorem of the catalogue.

    Attributes
    ----------
    id : str
    title : str
    paper : str
    source : str
        Where in the paper the theorem is stated.
    law : str
        The control law and its equation numbers.
    gains : tuple of GainSpec
    quantities : tuple of Quantity
        Derived quantities (derived in the order of their dependencies, :attr:`order`).
    assumptions : tuple of Assumption
    conditions : tuple of Condition
        The paper's conditions (the gains' requirements come first in
        :attr:`all_conditions`).
    conclusion : str
        What the theorem then guarantees (LaTeX).
    parameter_count : callable or None
        Size m of the "m" gains, from the case (e.g. the columns of Psi + 1).
    reading : tuple of str
        How ambiguous or misprinted passages of the paper were read.
    scheme : str or None
        The simulation scheme of the law (a name the simulate stage resolves).
    alignment : str or None
        Where the paper lets the law run under the alignment condition instead
        of resetting (each trial starts where the previous one ended), e.g.
        ``"Theorem 4"``; None for a law whose trials start as the case says.
        The simulate stage reads it, so no stage tests a theorem id for it.
    symbols : mapping of str to str
        LaTeX of symbols in derived formulas (gains and quantities give their own).
    axes : (str, str) or None
        The two gains a region map spans by default (else the first two gains).
    ties : tuple of (gain, factor, base)
        Gains the law sets from others, ``gain = factor base`` (``factor`` a
        scalar gain, or None for a ratio the case fixes), which a map over
        ``factor`` and ``base`` keeps at every cell, and tuning substitutes.
    torque : sympy expression or None
        A bound on the law's feedback torque over the error envelope ``|e| <=
        e_max``, ``|edot| <= edot_max`` (symbols ``e_max``, ``edot_max``), for
        the torque objective of tuning; None: the sum over the gains declared
        as ``feedback`` of lambda_max(gain) times the error it multiplies.
    read_as : str
        The reading its quantities are evaluated under (:meth:`under`).
    """

    id: str
    title: str
    paper: str
    source: str
    law: str
    gains: tuple[GainSpec, ...]
    quantities: tuple[Quantity, ...]
    assumptions: tuple[Assumption, ...]
    conditions: tuple[Condition, ...]
    conclusion: str
    parameter_count: Callable[[Any], int] | None = None
    reading: tuple[str, ...] = field(default=())
    scheme: str | None = None
    alignment: str | None = None
    symbols: Mapping[str, str] = field(default_factory=dict)
    axes: tuple[str, str] | None = None
    ties: tuple[tuple[str, str | None, str], ...] = ()
    torque: sp.Expr | None = None
    read_as: str = PRINTED

    def __post_init__(self) -> None:
        self._order()  # refuse a cycle when the theorem is declared

    @functools.cached_property
    def readings(self) -> dict[str, tuple[str, ...]]:
        """The readings its quantities declare (in :data:`READINGS` order), each with the
        notes of the quantities it changes, ``"Q12: ..."``; empty when it has one reading."""
        found: dict[str, list[str]] = {}
        for q in self.quantities:
            for name, reading in q.readings.items():
                found.setdefault(name, []).append(f"{q.id}: {reading.note}")
        return {name: tuple(found[name]) for name in READINGS if name in found}

    def under(self, reading: str) -> Theorem:
        """The theorem with every quantity that has readings evaluated under ``reading``.

        A theorem with one reading is returned as it is.

        Raises
        ------
        ValueError
            For a reading not among :data:`READINGS`.
        """
        if reading not in READINGS:
            raise ValueError(f"unknown reading {reading!r} (known: {', '.join(READINGS)})")
        if not self.readings or reading == self.read_as:
            return self
        return dataclasses.replace(
            self, quantities=tuple(q.under(reading) for q in self.quantities), read_as=reading
        )

    # The derived structure below is computed once per theorem (a frozen dataclass: the
    # caches live in the instance's __dict__, and dataclasses.replace starts afresh).

    @functools.cached_property
    def all_conditions(self) -> tuple[Condition, ...]:
        """The gains' requirements (one condition each), then the paper's conditions."""
        required = (spec.condition(self.law) for spec in self.gains)
        return (*(c for c in required if c is not None), *self.conditions)

    def condition(self, condition_id: str) -> Condition:
        """The condition with this id (KeyError if there is none)."""
        for c in self.all_conditions:
            if c.id == condition_id:
                return c
        raise KeyError(condition_id)

    @functools.cached_property
    def gain_names(self) -> tuple[str, ...]:
        """The gains' names."""
        return tuple(g.name for g in self.gains)

    @functools.cached_property
    def _reads(self) -> dict[str, tuple[str, ...]]:
        """What each quantity reads, its patterns (``w_r_max_*``) expanded to quantities."""
        ids = [q.id for q in self.quantities]
        graph = {}
        for quantity in self.quantities:
            out = []
            for name in quantity.reads:
                matched = [i for i in ids if fnmatch.fnmatchcase(i, name)]
                out.extend(matched if matched and name not in ids else [name])
            graph[quantity.id] = tuple(out)
        return graph

    def _order(self) -> tuple[Quantity, ...]:
        by_id = {q.id: q for q in self.quantities}
        done: dict[str, Quantity] = {}
        visiting: set[str] = set()

        def visit(q: Quantity) -> None:
            if q.id in done:
                return
            if q.id in visiting:
                raise ValueError(f"theorem {self.id}: quantity {q.id} depends on itself")
            visiting.add(q.id)
            for name in self._reads[q.id]:
                if name in by_id:
                    visit(by_id[name])
            visiting.discard(q.id)
            done[q.id] = q

        for q in self.quantities:
            visit(q)
        return tuple(done.values())

    @functools.cached_property
    def order(self) -> tuple[Quantity, ...]:
        """The quantities in an order in which each comes after those it reads."""
        return self._order()

    def _closure(self, names: tuple[str, ...]) -> tuple[str, ...]:
        order: dict[str, None] = {}
        stack = list(reversed(names))
        while stack:
            name = stack.pop()
            if name in order:
                continue
            order[name] = None
            stack.extend(reversed(self._reads.get(name, ())))
        return tuple(order)

    @functools.cached_property
    def _needs(self) -> dict[str, tuple[str, ...]]:
        return {c.id: self._closure(c.reads) for c in self.all_conditions}

    def needs(self, condition_id: str) -> tuple[str, ...]:
        """Every name a condition depends on: what it reads, then, through the quantities
        among them, every gain, constant and quantity those read (first appearance)."""
        return self._needs[condition_id]

    @functools.cached_property
    def _dependencies(self) -> dict[str, tuple[str, ...]]:
        return {q.id: self._closure(self._reads[q.id]) for q in self.quantities}

    def dependencies(self, quantity_id: str) -> tuple[str, ...]:
        """Every name a quantity depends on, through the quantities it reads."""
        return self._dependencies[quantity_id]

    @property
    def constants(self) -> tuple[str, ...]:
        """Names of the constants the theorem needs from the bounds stage (sorted).

        The names the expressions read that are neither gains, quantities nor
        trajectory values, plus those the assumptions and the torque bound read
        (tuning's torque objective takes beta2 for DO-ILC); a piece's name or
        pattern such as ``w_r_max_*`` stands for the family that
        :mod:`verify.bounds.registry` declares it a piece of (``w_r``).
        """
        own = set(self.gain_names) | {q.id for q in self.quantities} | set(_TRAJECTORY)
        found = {c for a in self.assumptions for c in a.constants}
        torque = () if self.torque is None else (str(s) for s in self.torque.free_symbols)
        for name in (
            *(n for item in (*self.quantities, *self.all_conditions) for n in item.reads),
            *torque,
        ):
            if name not in own and name not in TORQUE_ENVELOPE:
                found.add(family_of(name))
        return tuple(sorted(found))

    @property
    def latex_symbols(self) -> dict[str, str]:
        """LaTeX of every symbol the derived formulas show."""
        table = constant_symbols() | {g.name: g.latex for g in self.gains if g.latex}
        table |= {q.id: q.symbol for q in self.quantities if q.symbol}
        return table | dict(self.symbols)
