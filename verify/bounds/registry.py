"""The registry of constants: for each, its kind, its scope and how it is computed.

Every constant a theorem may name is declared once here:

* ``kind``: ``"upper"`` when the theorems use it as an upper bound of a
  supremum (a valid reported value is at least the true one), ``"lower"``
  when they use it as a lower bound of an infimum (beta1, the inertia's
  least eigenvalue; the infima of the repetitive signal);
* ``scope``: ``"model"`` for a constant of the robot over the envelope
  (:func:`verify.bounds.compute_constants`), ``"case"`` for one that also
  depends on the case's trajectory, disturbance or gains
  (:func:`verify.check.case_constants`);
* ``computed``: how it is bounded, in a line;
* ``latex``: its symbol in the derived formulas.

A constant family (``w_r``) stands for the per-joint constants its
``members`` patterns name (``w_r_max_1``, ``w_r_min_1``, ...).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from typing import Literal

__all__ = ["CONSTANTS", "Constant", "case_constant_names", "constant", "kind_of", "latex_symbols"]


@dataclass(frozen=True)
class Constant:
    """One constant of the bounds stage (see the module docstring)."""

    name: str
    kind: Literal["upper", "lower"]
    scope: Literal["model", "case"]
    computed: str
    latex: str = ""
    members: tuple[tuple[str, Literal["upper", "lower"]], ...] = ()


CONSTANTS: dict[str, Constant] = {
    c.name: c
    for c in (
        Constant(
            "beta1", "lower", "model", "inf of lambda_min(M(q)) by branch and bound", r"\beta_1"
        ),
        Constant(
            "beta2", "upper", "model", "sup of lambda_max(M(q)) by branch and bound", r"\beta_2"
        ),
        Constant("l_m", "upper", "model", "Lipschitz constant of M: sup |dM/dq| (spectral)", "l_m"),
        Constant("g_m", "upper", "model", "Lipschitz constant of G: sup |dG/dq| (spectral)", "g_m"),
        Constant("g_m_paper", "upper", "model", "the paper's formula n sup |dG_i/dq_j|", "g_m"),
        Constant("k_c", "upper", "model", "sup over q and unit v of |C(q, v)|", "k_c"),
        Constant("l_g", "upper", "model", "sup |G(q)| on the envelope", "l_g"),
        Constant("sup_qd", "upper", "case", "sup over [0, T] of |qdot_d(t)|", "V"),
        Constant("sup_qdd", "upper", "case", "sup over [0, T] of |qddot_d(t)|", "A"),
        Constant("l_d", "upper", "case", "sup of the disturbance's norm over the envelope", "l_d"),
        Constant("l_c", "upper", "case", "Lipschitz constant of C(., v) per unit v", "l_c"),
        Constant(
            "w_r",
            "upper",
            "case",
            "componentwise sup and inf of the repetitive signal w_r(t) over [0, T]",
            "w_r",
            members=(("w_r_max_*", "upper"), ("w_r_min_*", "lower")),
        ),
        Constant(
            "dw_d",
            "upper",
            "case",
            "sup of the discretisation error of the learned signal (needs the gain dt)",
            r"\overline{\Delta w_d}",
        ),
    )
}


def constant(name: str) -> Constant:
    """The registered constant (or family) a name belongs to (KeyError if none)."""
    if name in CONSTANTS:
        return CONSTANTS[name]
    for c in CONSTANTS.values():
        if any(fnmatch.fnmatchcase(name, pattern) for pattern, _ in c.members):
            return c
    raise KeyError(name)


def kind_of(name: str) -> Literal["upper", "lower"]:
    """Whether a constant is an upper or a lower bound (members of a family by their own)."""
    found = constant(name)
    for pattern, kind in found.members:
        if fnmatch.fnmatchcase(name, pattern):
            return kind
    return found.kind


def case_constant_names() -> tuple[str, ...]:
    """The constants of a case beyond the model's (scope ``"case"``)."""
    return tuple(c.name for c in CONSTANTS.values() if c.scope == "case")


def latex_symbols() -> dict[str, str]:
    """LaTeX of every registered constant's symbol."""
    return {c.name: c.latex for c in CONSTANTS.values() if c.latex}
