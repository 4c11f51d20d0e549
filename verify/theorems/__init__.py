"""Stage 4: the theorem catalogue, declarative objects to read next to the papers.

``values`` the verdicts without tolerance over :class:`Value` (certified
interval, exact number where known: the type of :mod:`verify.bounds.value`
that a certified constant's ``Bound`` holds); ``symbolic`` the
expressions over named symbols that state quantities and conditions, and
their evaluation; ``core`` the declarations (:class:`Theorem`,
:class:`Condition`, :class:`Assumption`, :class:`Quantity`,
:class:`GainSpec`); ``instance`` the :class:`TheoremInstance` that evaluates
a theorem on a case with the gains as parameters (the one place a condition
is evaluated); ``common`` the assumptions the papers share; ``evidence`` the
shared decisions of assumptions; ``bouakrif``, ``tayebi`` and ``sadegh`` the
nine theorems of the three papers.

The registry here is the only list of theorem ids: :func:`register` adds a
theorem (a module of its own, or a test), :data:`THEOREM_IDS` and
:func:`theorem_ids` list them, and a law run over another (Tayebi's
Theorem 4 over ailc-1 .. ailc-3) is registered as a variant with the ids it
may run over.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from verify.errors import InputError
from verify.theorems.bouakrif import DOILC
from verify.theorems.core import (
    PRINTED,
    READINGS,
    Assumption,
    AssumptionOutcome,
    Condition,
    GainSpec,
    Quantities,
    Quantity,
    Theorem,
    Value,
)
from verify.theorems.instance import Outcome, TheoremInstance
from verify.theorems.sadegh import DCAL, DCCL, HRCL, RCL
from verify.theorems.tayebi import AILC1, AILC2, AILC3, alignment_variant
from verify.theorems.values import verdict_of

__all__ = [
    "PRINTED",
    "READINGS",
    "THEOREM_IDS",
    "Assumption",
    "AssumptionOutcome",
    "Condition",
    "GainSpec",
    "Outcome",
    "Quantities",
    "Quantity",
    "Theorem",
    "TheoremInstance",
    "Value",
    "catalogue",
    "get_theorem",
    "register",
    "theorem_ids",
    "verdict_of",
]


@dataclass(frozen=True)
class _Entry:
    """A registered theorem, or a variant built over one of ``bases``."""

    id: str
    theorem: Theorem | None = None
    variant: Callable[[Theorem], Theorem] | None = None
    bases: tuple[str, ...] = ()
    default_base: str | None = None


_REGISTRY: dict[str, _Entry] = {}


def register(
    theorem: Theorem | None = None,
    *,
    variant: tuple[str, Callable[[Theorem], Theorem], tuple[str, ...], str] | None = None,
    replace: bool = False,
) -> None:
    """Add a theorem to the catalogue (or, with ``variant``, a law run over others).

    Parameters
    ----------
    theorem : Theorem, optional
    variant : (id, build, bases, default_base), optional
        ``build(base)`` gives the theorem over a base theorem, whose id a case
        names as ``base_law`` (one of ``bases``); ``default_base`` is shown in
        the catalogue.
    replace : bool
        Allow an id already registered to be replaced.

    Raises
    ------
    ValueError
        For an id already registered (without ``replace``).
    """
    if theorem is not None:
        entry = _Entry(theorem.id, theorem=theorem)
    elif variant is not None:
        vid, build, bases, default = variant
        entry = _Entry(vid, variant=build, bases=tuple(bases), default_base=default)
    else:
        raise ValueError("register a theorem or a variant")
    if entry.id in _REGISTRY and not replace:
        raise ValueError(f"theorem id {entry.id!r} is already registered")
    _REGISTRY[entry.id] = entry


def theorem_ids() -> tuple[str, ...]:
    """Every registered theorem id, in the order of registration."""
    return tuple(_REGISTRY)


for _theorem in (DOILC, AILC1, AILC2, AILC3):
    register(_theorem)
register(variant=("ailc-4", alignment_variant, ("ailc-1", "ailc-2", "ailc-3"), "ailc-2"))
for _theorem in (DCCL, DCAL, RCL, HRCL):
    register(_theorem)

THEOREM_IDS = theorem_ids()
"""The bundled theorems' ids (:func:`theorem_ids` includes any registered later)."""


def get_theorem(
    theorem_id: str,
    *,
    base_law: str | None = None,
    file: str = "<arguments>",
    reading: str = PRINTED,
) -> Theorem:
    """The catalogue entry of a theorem.

    Parameters
    ----------
    theorem_id : str
        A registered id (:func:`theorem_ids`).
    base_law : str, optional
        For a variant (``ailc-4``): the law it runs over (``ailc-1`` .. ``ailc-3``).
    file : str
        Reported in the error for an unknown id.
    reading : str
        The reading its quantities are evaluated under (:meth:`Theorem.under`): the
        printed one, of record, by default.
    """
    return _entry(theorem_id, base_law, file).under(reading)


def _entry(theorem_id: str, base_law: str | None, file: str) -> Theorem:
    entry = _REGISTRY.get(theorem_id)
    if entry is None:
        raise InputError(
            file,
            "case.theorems",
            f"unknown theorem id {theorem_id!r} (known: {', '.join(theorem_ids())})",
        )
    if entry.theorem is not None:
        return entry.theorem
    if base_law not in entry.bases:
        raise InputError(
            file, "case.base_law", f"{theorem_id} needs base_law = {' or '.join(entry.bases)}"
        )
    return entry.variant(_entry(base_law, None, file))


def catalogue() -> list[Theorem]:
    """Every theorem, a variant shown over its default base (ailc-4 over ailc-2)."""
    return [get_theorem(i, base_law=_REGISTRY[i].default_base) for i in theorem_ids()]
