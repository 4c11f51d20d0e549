"""The registry of constants: one declaration per constant, which every stage reads.

Every constant a theorem may name is declared once here, and nothing else
makes it computable: both engines of the model constants
(:func:`verify.bounds.compute_constants` on sympy tapes,
:mod:`verify.bounds.graph_problems` on CasADi graphs), the checker's case
constants (:func:`verify.check.case_constants`), the theorems' constant
families (:attr:`verify.theorems.Theorem.constants`), the audit of reported
constants and the simulation's constants (:mod:`verify.simulate.constants`)
look a constant up here.  A declaration says

* ``kind``: ``"upper"`` when the theorems use it as an upper bound of a
  supremum (a valid reported value is at least the true one), ``"lower"``
  when they use it as a lower bound of an infimum (beta1, the inertia's
  least eigenvalue; the infima of the repetitive signal);
* ``scope``: ``"model"`` for a constant of the robot over the envelope,
  ``"case"`` for one that also depends on the case's trajectory,
  disturbance or gains;
* ``computed``: how it is bounded, in a line;
* ``latex``: its symbol in the derived formulas;
* ``formulations``: engine -> ``"module:function"`` of the function that
  formulates it, resolved when it is first computed (:func:`formulation`),
  so that this table imports neither engine.  The engines are ``"tape"``
  (the sympy closed forms of a model, compiled to interval tapes),
  ``"graph"`` (a model's CasADi graph: a URDF chain, or any model's closed
  forms converted) and ``"any"`` (one formulation for every model, on the
  case's own expressions: the trajectory, the disturbance).  A model
  constant's function takes the engine's prepared model
  (``verify.bounds.constants._Prepared``, resp.
  :class:`verify.bounds.graph_problems.GraphSetup`) and returns its
  :class:`~verify.bounds.problem.Problem`; a case constant's takes
  :class:`verify.bounds.case_scope.CaseInputs` and returns its bounds and
  statements (a :data:`verify.bounds.cached.Payload`);
* ``pieces``: for a family (``w_r``), the names of the per-joint constants
  it stands for, ``{i}`` the joint's number from 1, each with its kind;
* ``aliases``: the same constant's names in a paper's notation (Tayebi's
  ``k_g`` of (P4), ``||G(q)|| < k_g``, is the supremum ``l_g`` itself);
* ``always``: computed for every case whether asked for or not (the
  trajectory's suprema, which the checker reports beside every verdict);
* ``gain``: the gain its formulation needs (``dw_d`` samples the hold of
  period ``dt``): without it the constant is not among a case's defaults,
  and asking for it is an input error.

The order of the declarations is the order the constants are computed and
reported in (:data:`verify.bounds.CONSTANT_NAMES` is the model scope's).
"""

from __future__ import annotations

import fnmatch
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = [
    "CONSTANTS",
    "ENGINES",
    "Constant",
    "case_constant_names",
    "constant",
    "engine_of",
    "family_of",
    "formulation",
    "kind_of",
    "latex_symbols",
    "names",
]

Kind = Literal["upper", "lower"]
Engine = Literal["tape", "graph"]

ENGINES: tuple[Engine, ...] = ("tape", "graph")
"""The engines a formulation is written for; ``"any"`` stands for both."""


@dataclass(frozen=True)
class Constant:
    """One constant of the bounds stage, as the module docstring describes each field.

    Attributes
    ----------
    name, kind, scope, computed, latex : str
    formulations : mapping of str to str
        Engine (``"tape"``, ``"graph"``, or ``"any"`` for both) to the
        ``"module:function"`` that formulates the constant on it.
    pieces : tuple of (str, str)
        Name templates (``"w_r_max_{i}"``) of a family's pieces, with their kinds.
    aliases : tuple of str
    always : bool
    gain : str
    """

    name: str
    kind: Kind
    scope: Literal["model", "case"]
    computed: str
    latex: str
    formulations: Mapping[str, str]
    pieces: tuple[tuple[str, Kind], ...] = ()
    aliases: tuple[str, ...] = ()
    always: bool = False
    gain: str = ""
    _patterns: tuple[tuple[str, Kind], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        patterns = tuple((p.replace("{i}", "*"), k) for p, k in self.pieces)
        object.__setattr__(self, "_patterns", patterns)

    def piece_kind(self, name: str) -> Kind | None:
        """The kind of the piece ``name`` names, None when it names none."""
        for pattern, kind in self._patterns:
            if fnmatch.fnmatchcase(name, pattern):
                return kind
        return None

    def piece_names(self, n: int) -> tuple[str, ...]:
        """The names of the pieces of an n-joint case, joint by joint in declared order."""
        return tuple(p.format(i=i) for i in range(1, n + 1) for p, _ in self.pieces)


def _model(name: str, kind: Kind, computed: str, latex: str, **more: Any) -> Constant:
    module = {"tape": "verify.bounds.constants", "graph": "verify.bounds.graph_problems"}
    formulations = {engine: f"{module[engine]}:_{name}" for engine in ENGINES}
    return Constant(name, kind, "model", computed, latex, formulations, **more)


def _case(name: str, kind: Kind, computed: str, latex: str, engines: str, **more: Any) -> Constant:
    module = "verify.bounds.case_scope"
    if engines == "any":
        formulations = {"any": f"{module}:{name}"}
    else:
        formulations = {engine: f"{module}:{name}_{engine}" for engine in ENGINES}
    return Constant(name, kind, "case", computed, latex, formulations, **more)


CONSTANTS: dict[str, Constant] = {
    c.name: c
    for c in (
        _model("beta1", "lower", "inf of lambda_min(M(q)) by branch and bound", r"\beta_1"),
        _model("beta2", "upper", "sup of lambda_max(M(q)) by branch and bound", r"\beta_2"),
        _model("l_m", "upper", "Lipschitz constant of M: sup |dM/dq| (spectral)", "l_m"),
        _model("g_m", "upper", "Lipschitz constant of G: sup |dG/dq| (spectral)", "g_m"),
        _model("g_m_paper", "upper", "the paper's formula n sup |dG_i/dq_j|", "g_m"),
        _model("l_g", "upper", "sup |G(q)| on the envelope", "l_g", aliases=("k_g",)),
        _model("k_c", "upper", "sup over q and unit v of |C(q, v)|", "k_c"),
        _case("sup_qd", "upper", "sup over [0, T] of |qdot_d(t)|", "V", "any", always=True),
        _case("sup_qdd", "upper", "sup over [0, T] of |qddot_d(t)|", "A", "any", always=True),
        _case("l_d", "upper", "sup of the disturbance's norm over the envelope", "l_d", "any"),
        _case("l_c", "upper", "Lipschitz constant of C(., v) per unit v", "l_c", "each"),
        _case(
            "w_r",
            "upper",
            "componentwise sup and inf of the repetitive signal w_r(t) over [0, T]",
            "w_r",
            "each",
            pieces=(("w_r_min_{i}", "lower"), ("w_r_max_{i}", "upper")),
        ),
        _case(
            "dw_d",
            "upper",
            "sup of the discretisation error of the learned signal (needs the gain dt)",
            r"\overline{\Delta w_d}",
            "each",
            gain="dt",
        ),
    )
}


def names(scope: Literal["model", "case"]) -> tuple[str, ...]:
    """The declared constants of a scope, in declaration order."""
    return tuple(c.name for c in CONSTANTS.values() if c.scope == scope)


def constant(name: str) -> Constant:
    """The declared constant a name, an alias or a piece's name belongs to (KeyError if none)."""
    if name in CONSTANTS:
        return CONSTANTS[name]
    for c in CONSTANTS.values():
        if name in c.aliases or c.piece_kind(name) is not None:
            return c
    raise KeyError(name)


def family_of(name: str) -> str:
    """The constant a piece's name stands for (``w_r_max_2`` -> ``w_r``); else ``name``."""
    for c in CONSTANTS.values():
        if c.piece_kind(name) is not None:
            return c.name
    return name


def kind_of(name: str) -> Kind:
    """Whether a constant is an upper or a lower bound (a family's pieces by their own)."""
    found = constant(name)
    return found.piece_kind(name) or found.kind


def engine_of(model: Any) -> Engine:
    """The engine a model's constants are computed on: its CasADi graph when it has one."""
    return "graph" if model.dynamics is not None else "tape"


def formulation(name: str, engine: Engine) -> Callable[..., Any]:
    """The function that formulates a declared constant on an engine.

    Raises
    ------
    KeyError
        For a name no declaration has, or an engine its declaration has no
        formulation for.
    """
    found = CONSTANTS[name].formulations
    reference = found[engine] if engine in found else found["any"]
    module, _, function = reference.partition(":")
    return getattr(importlib.import_module(module), function)


def case_constant_names() -> tuple[str, ...]:
    """The constants of a case beyond the model's (scope ``"case"``)."""
    return names("case")


def latex_symbols() -> dict[str, str]:
    """LaTeX of every registered constant's symbol."""
    return {c.name: c.latex for c in CONSTANTS.values() if c.latex}
