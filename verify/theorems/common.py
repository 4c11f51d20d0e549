"""Assumptions the three papers share, declared once.

Each paper states the inertia bounds and the skew-symmetry of Mdot - 2C in
its own words and numbering; the decision is the same, so the declaration
is too, and each theorem module only sets the paper's equation number
(:func:`stated`).
"""

from __future__ import annotations

import dataclasses

from verify.theorems.core import Assumption

__all__ = ["INERTIA_BOUNDS", "SKEW_SYMMETRY", "stated"]

INERTIA_BOUNDS = Assumption(
    "P1",
    r"M(q) = M(q)^T,\ 0 < \beta_1 I \le M(q) \le \beta_2 I",
    "",
    lambda ev: ev.inertia_bounded(),
    "the inertia matrix is symmetric with certified eigenvalue bounds on the envelope",
    constants=("beta1", "beta2"),
)

SKEW_SYMMETRY = Assumption(
    "P2",
    r"\dot M - 2C \text{ skew-symmetric}",
    "",
    lambda ev: ev.exact_property("skew_symmetric", "Mdot - 2C skew-symmetric"),
    "decided exactly on the model's M and C",
)


def stated(assumption: Assumption, source: str) -> Assumption:
    """The shared assumption with the equation number a paper gives it."""
    return dataclasses.replace(assumption, source=source)
