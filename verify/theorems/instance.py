"""A theorem on one case's certified constants, with the gains as parameters.

In the manner of a CVXPY problem whose parameters are set and which is then
solved, a :class:`TheoremInstance` fixes a theorem, a case and the values of
the certified constants, and leaves the gains free:
:meth:`TheoremInstance.evaluate` gives the verdict of every condition for
given gains, :meth:`TheoremInstance.violation` the margins.  It is the
checker's evaluation: the check stage, the advice, tune's oracle and the
region maps all call it (the region maps' vectorised lanes and exact forms
read the same expressions through the same traversal,
:mod:`verify.theorems.atoms`, and are compared with it).

For given gains the instance

1. reads them as the exact rationals the case writes (validating their form:
   a gain missing or of the wrong size is an :class:`verify.errors.InputError`),
2. derives the theorem's quantities in the order of their dependencies
   (:attr:`verify.theorems.core.Theorem.order`), only those the asked-for
   conditions need, and
3. evaluates both sides of each condition (:mod:`verify.theorems.symbolic`)
   and decides it without tolerance (:func:`verify.theorems.values.verdict_of`).

A float gain stands for the decimal it prints as (``repr``), which is what a
case file written from it says (:meth:`verify.case.Case.with_gains`).

Many evaluations on the same constants (the advice's threshold searches, a
few thousand per case) share a :class:`Memo`: each derived quantity and each
decided condition is kept under the exact key of what it reads
(:func:`verify.theorems.symbolic.reads_key`: every float by its bits, every
exact number as itself), so a second evaluation on the same inputs, by this
theorem or by another that states the same quantity (Sadegh's four laws share
Theorem 3.2's), returns the object the first computed instead of computing it
again, operation for operation the same.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Hashable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from verify.theorems.core import Condition, Quantities, Quantity, Theorem
from verify.theorems.symbolic import reads_key
from verify.theorems.values import Value, verdict_of

__all__ = ["Memo", "Outcome", "TheoremInstance"]

_T = TypeVar("_T")


@dataclass(frozen=True)
class Outcome:
    """One decided condition: both sides, the margin ``lhs - rhs`` and the verdict."""

    id: str
    lhs: Value
    rhs: Value
    margin: Value
    relation: str
    verdict: str
    tight: bool


class Memo:
    """Derived quantities and decided conditions kept by the exact key of what they read.

    The key of a quantity is the quantity itself (a frozen dataclass: its
    expression, or its function and declared inputs) with
    :func:`verify.theorems.symbolic.reads_key` of its reads; that of a
    condition likewise.  Equal keys mean the same operations on the same
    floats and exact numbers, so a hit is what recomputing would give.  An
    environment holding an unhashable input (a numpy matrix) is computed, not
    kept.  A memo lives as long as its user keeps it (the advice: one check).

    Attributes
    ----------
    hits, misses : int
        Lookups answered from the memo, and computed.
    """

    def __init__(self) -> None:
        self._store: dict[Hashable, Any] = {}
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._store)

    def keep(self, key: Callable[[], Hashable], compute: Callable[[], _T]) -> _T:
        """``compute()``, kept under ``key()``, which must hold everything it depends on
        (exact keys, :func:`verify.theorems.symbolic.exact_key`); computed every time
        where the key cannot be hashed."""
        try:
            k = key()
            found = self._store.get(k, self)
        except TypeError:  # an unhashable input
            return compute()
        if found is self:
            self.misses += 1
            found = self._store[k] = compute()
        else:
            self.hits += 1
        return found

    def _get(
        self, item: Hashable, reads: tuple[str, ...], env: Quantities, compute: Callable[[], _T]
    ) -> _T:
        return self.keep(lambda: (item, reads_key(env, reads)), compute)

    def quantity(self, quantity: Quantity, env: Quantities) -> Value:
        """``quantity.evaluate(env)``, kept by the exact key of what it reads."""
        return self._get(quantity, quantity.reads, env, lambda: quantity.evaluate(env))

    def outcome(self, condition: Condition, env: Quantities) -> Outcome:
        """The :class:`Outcome` of ``condition`` on ``env``, kept likewise."""
        return self._get(condition, condition.reads, env, lambda: _outcome(condition, env))


def _outcome(c: Condition, env: Quantities) -> Outcome:
    lhs, rhs = c.sides(env)
    verdict, margin, tight = verdict_of(lhs, rhs, c.relation)
    return Outcome(c.id, lhs, rhs, margin, c.relation, verdict, tight)


class TheoremInstance:
    """A theorem on a case's certified constants; the gains are its parameters.

    Parameters
    ----------
    theorem : Theorem
    case : verify.case.Case
    values : mapping of str to Value
        The certified constants (and trajectory values) as intervals, as
        :func:`verify.check.base_values` gives them.
    memo : Memo, optional
        Where derived quantities and outcomes are kept between evaluations
        (shared by instances on the same constants); default none kept.
    """

    def __init__(
        self,
        theorem: Theorem,
        case: Any,
        values: Mapping[str, Value],
        memo: Memo | None = None,
    ) -> None:
        self.theorem = theorem
        self.case = case
        self.values = dict(values)
        self.memo = memo
        self._count: int | None = None

    def size(self, size: str) -> int:
        """The matrix size of a gain of size ``"n"`` or ``"m"``.

        The count m may take a symbolic regressor to find (dcal): it is found
        once per instance, and only when a gain needs it.
        """
        if size == "n":
            return self.case.model.n
        if self._count is None:
            self._count = self.theorem.parameter_count(self.case)
        return self._count

    def _case(
        self, gains: Mapping[str, Any] | Any | None, names: Collection[str] | None = None
    ) -> Any:
        """The case whose gains are read: the instance's with ``gains`` replaced (only the
        gains ``names`` when given, the only ones then read: a search step reads one)."""
        if gains is None:
            return self.case
        if isinstance(gains, Mapping):
            floats = {k: np.asarray(v, dtype=float) for k, v in gains.items()}
            merged = {**self.case.gains, **floats}
            if names is not None:
                merged = {k: v for k, v in merged.items() if k in names}
            return self.case.with_gains(merged)
        return gains

    def read_gains(
        self,
        gains: Mapping[str, Any] | Any | None = None,
        *,
        names: Collection[str] | None = None,
        into: Quantities | None = None,
    ) -> Quantities:
        """The gains as exact Values (scalars) and exact matrices, put into ``into``.

        Parameters
        ----------
        gains : mapping of str to array, or Case, optional
            Replacements for the case's gains (floats, read as the decimals they
            print as), or a case whose gains to read; default the instance's case.
        names : collection of str, optional
            Only these gains are read (the others are ``into``'s).
        into : Quantities, optional
            Default: the instance's constants.

        Raises
        ------
        InputError
            For a gain missing or of the wrong size.
        """
        case = self._case(gains, names)
        q = Quantities(self.values) if into is None else into
        for spec in self.theorem.gains:
            if names is not None and spec.name not in names:
                continue
            if spec.size == "scalar":
                q[spec.name] = Value.of_exact(case.exact_scalar(spec.name, theorem=self.theorem.id))
            else:
                size = self.size(spec.size)
                q.matrices[spec.name] = case.exact_gain(spec.name, size, theorem=self.theorem.id)
        return q

    def environment(
        self,
        gains: Mapping[str, Any] | Any | None = None,
        *,
        values: Mapping[str, Value] | None = None,
        fixed: Mapping[str, Value] | None = None,
        wanted: Collection[str] | None = None,
        base: Quantities | None = None,
        read: Collection[str] | None = None,
    ) -> Quantities:
        """Gains, constants and derived quantities.

        Parameters
        ----------
        gains
            As for :meth:`read_gains`.
        values : mapping of str to Value, optional
            Constants replacing the instance's (e.g. one collapsed to its estimate).
        fixed : mapping of str to Value, optional
            Quantities taken as given rather than derived (those reading them are
            derived from the given values).
        wanted : collection of str, optional
            Derive only the quantities these names depend on (default: all).
        base : Quantities, optional
            An environment whose gains are kept (only ``read`` gains are read anew).
        read : collection of str, optional
            With ``base``: the gains read from ``gains``.
        """
        needed = None if wanted is None else self._closure(wanted)
        names = self.theorem.gain_names if base is None or read is None else tuple(read)
        if needed is not None:
            # a gain no wanted name depends on is not read (sizing dcal's Gamma derives the
            # regressor)
            names = tuple(n for n in names if n in needed)
        if base is not None:
            q = base.copy()
            for quantity in self.theorem.quantities:
                q.pop(quantity.id, None)
        else:
            q = Quantities(self.values)
        self.read_gains(gains, names=names, into=q)
        if values:
            q.update(values)
        for quantity in self.theorem.order:
            if fixed and quantity.id in fixed:
                q[quantity.id] = fixed[quantity.id]
            elif needed is None or quantity.id in needed:
                q[quantity.id] = (
                    quantity.evaluate(q) if self.memo is None else self.memo.quantity(quantity, q)
                )
        return q

    def _closure(self, names: Collection[str]) -> set[str]:
        ids = {q.id for q in self.theorem.quantities}
        out = set()
        for name in names:
            if name in ids:
                out |= {name, *self.theorem.dependencies(name)}
            else:
                out.add(name)
        return out

    def evaluate(
        self,
        gains: Mapping[str, Any] | Any | None = None,
        *,
        conditions: Collection[str] | None = None,
        env: Quantities | None = None,
        **options: Any,
    ) -> dict[str, Outcome]:
        """Verdict, sides and margin of each condition (the gains' requirements first).

        Parameters
        ----------
        gains
            As for :meth:`read_gains`.
        conditions : collection of str, optional
            Condition ids to evaluate (default: all); only the quantities they
            need are derived.
        env : Quantities, optional
            An environment already derived (:meth:`environment`).
        **options
            Passed to :meth:`environment`.
        """
        chosen = [
            c for c in self.theorem.all_conditions if conditions is None or c.id in conditions
        ]
        if env is None:
            wanted = None
            if conditions is not None:
                wanted = {n for c in chosen for n in c.reads}
            env = self.environment(gains, wanted=wanted, **options)
        if self.memo is None:
            return {c.id: _outcome(c, env) for c in chosen}
        return {c.id: self.memo.outcome(c, env) for c in chosen}

    def verdicts(self, gains: Mapping[str, Any] | Any | None = None, **options: Any) -> dict:
        """Verdict of each condition by id."""
        return {k: o.verdict for k, o in self.evaluate(gains, **options).items()}

    def violation(
        self, gains: Mapping[str, Any] | Any | None = None, **options: Any
    ) -> dict[str, Value]:
        """The margin ``lhs - rhs`` of each condition by id (negative: violated)."""
        return {k: o.margin for k, o in self.evaluate(gains, **options).items()}

    def holds(self, gains: Mapping[str, Any] | Any | None = None, **options: Any) -> bool:
        """True when every condition evaluated holds."""
        return all(o.verdict == "holds" for o in self.evaluate(gains, **options).values())
