"""The constants registry: its declarations are what makes a constant computable, and complete."""

from __future__ import annotations

import sys
import types

import pytest

from verify.bounds import compute_constants, graph_problems, registry
from verify.bounds.problem import expression_problem
from verify.case import bundled_cases, load_case
from verify.check import case_constants
from verify.errors import ArgumentError
from verify.simulate.constants import w_r_names
from verify.theorems import get_theorem


@pytest.mark.parametrize("name", list(registry.CONSTANTS))
def test_every_declared_constant_has_both_formulations_or_one_for_every_model(name) -> None:
    declared = registry.CONSTANTS[name]
    assert set(declared.formulations) in ({"tape", "graph"}, {"any"}), declared.formulations
    for engine in registry.ENGINES:
        assert callable(registry.formulation(name, engine))
    if declared.scope == "model":
        # the two engines of a model constant are different formulations of it
        assert registry.formulation(name, "tape") is not registry.formulation(name, "graph")


def test_the_scopes_are_the_engines_lists() -> None:
    from verify.bounds import CONSTANT_NAMES
    from verify.check import CASE_CONSTANTS

    assert CONSTANT_NAMES == registry.names("model")
    assert CASE_CONSTANTS == registry.names("case")
    assert set(CONSTANT_NAMES) | set(CASE_CONSTANTS) == set(registry.CONSTANTS)


def test_pieces_aliases_and_kinds() -> None:
    assert registry.kind_of("w_r_min_3") == "lower" and registry.kind_of("w_r_max_3") == "upper"
    assert registry.family_of("w_r_max_2") == "w_r" and registry.family_of("w_r_min_*") == "w_r"
    assert registry.family_of("sigma") == "sigma"  # not a piece: itself
    assert registry.kind_of("beta1") == "lower"
    assert registry.constant("k_g").name == "l_g"  # Tayebi's name of sup |G|
    assert w_r_names(2) == ("w_r_min_1", "w_r_max_1", "w_r_min_2", "w_r_max_2")
    with pytest.raises(KeyError):
        registry.constant("no_such_constant")


def test_every_constant_a_bundled_theorem_needs_is_declared() -> None:
    for case_name in bundled_cases():
        case = load_case(case_name)
        for theorem_id in case.theorems:
            for name in get_theorem(theorem_id, base_law=case.base_law).constants:
                assert name in registry.CONSTANTS, (case_name, theorem_id, name)


def test_a_constant_the_registry_does_not_declare_cannot_be_computed(planar, monkeypatch) -> None:
    model = planar()
    assert set(compute_constants(model, names=["l_g"])) == {"l_g"}
    monkeypatch.delitem(registry.CONSTANTS, "l_g")
    with pytest.raises(ArgumentError, match="unknown constant"):
        compute_constants(model, names=["l_g"])
    assert "l_g" not in compute_constants(model, names=None)
    setup = graph_problems.GraphSetup(model)
    with pytest.raises(ValueError, match="unknown constant"):
        graph_problems.constant_problem("l_g", setup)


def test_a_declaration_is_what_makes_a_constant_computable(planar, monkeypatch) -> None:
    probe = types.ModuleType("registry_probe")
    probe.trace_m = lambda p: expression_problem(p.M.trace(), p.box, name="trace_m")
    monkeypatch.setitem(sys.modules, "registry_probe", probe)
    model = planar()
    with pytest.raises(ArgumentError):
        compute_constants(model, names=["trace_m"])
    declared = registry.Constant(
        "trace_m", "upper", "model", "sup of trace M", "", {"tape": "registry_probe:trace_m"}
    )
    monkeypatch.setitem(registry.CONSTANTS, "trace_m", declared)
    found = compute_constants(model, names=["trace_m"])["trace_m"]
    # trace M = m1 lc1^2 + m2 (l1^2 + 2 lc2^2 + 2 l1 lc2 cos q2) + I1 + 2 I2, largest at q2 = 0
    assert found.lower <= 1 / 16 + 1 / 4 + 1 / 8 + 1 / 4 + 3 / 10 <= found.upper


def test_the_case_constants_are_the_declared_ones(monkeypatch) -> None:
    case = load_case("tayebi-thm1")
    found, _, _ = case_constants(case, {"l_d"})
    assert set(found) == {"sup_qd", "sup_qdd", "l_d"}  # sup_qd, sup_qdd are always computed
    monkeypatch.delitem(registry.CONSTANTS, "l_d")
    found, _, _ = case_constants(case, {"l_d"})
    assert set(found) == {"sup_qd", "sup_qdd"}
