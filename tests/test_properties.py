"""Property checks on the bundled robots, with their real outcomes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from verify.properties import PROPERTY_IDS, check_properties, regressor, regressor_span

# The outcome of every exact check on every bundled model, as the toolkit
# finds it.  PUMA 560 (Bouakrif et al., appendix) fails four of them: the
# printed entries are rounded and partly inconsistent (c11 carries 2.76 s2 c2
# where c21 carries 2.67, c32 multiplies qd3, and g3 has a -0.25 c23 term
# with no counterpart in g2, so G is not a gradient).
EXPECTED = {
    "puma560-3": {
        "inertia_symmetric": True,
        "inertia_positive_definite_sampled": True,
        "inertia_positive_by_structure": None,  # a closed form has no bodies to decide it on
        "skew_symmetric": False,
        "christoffel_consistent": False,
        "gravity_is_gradient": False,
        "coriolis_symmetric": False,
        "linear_parametrization": None,
    },
    **{
        name: dict.fromkeys(PROPERTY_IDS, True) | {"inertia_positive_by_structure": None}
        for name in ("planar2", "planar2-links", "scara2")
    },
}


@pytest.fixture(scope="module")
def reports(bundled):
    return {name: check_properties(bundled(name), samples=500) for name in EXPECTED}


@pytest.mark.parametrize("name", sorted(EXPECTED))
@pytest.mark.parametrize("pid", PROPERTY_IDS)
def test_property_outcome(reports, name, pid):
    result = reports[name].properties[pid]
    assert result.holds is EXPECTED[name][pid], result.detail
    if pid != "inertia_positive_definite_sampled":
        assert result.exact
    if result.holds is False:
        assert result.residual and result.max_residual > 0 and result.witness


def test_puma_gravity_residual_is_the_unmatched_term(reports):
    result = reports["puma560-3"].properties["gravity_is_gradient"]
    # dg3/dq2 - dg2/dq3 = 0.25 sin(q2 + q3): its largest value is 0.25
    assert result.max_residual == pytest.approx(0.25, abs=2e-3)
    assert result.max_residual <= 0.25


def test_puma_christoffel_variant_restores_skew_symmetry(bundled):
    variant = bundled("puma560-3").christoffel_variant()
    report = check_properties(variant, ["skew_symmetric", "christoffel_consistent"], samples=50)
    assert all(r.holds for r in report.properties.values())


def test_sampled_inertia_eigenvalues_planar2(reports):
    data = reports["planar2"].properties["inertia_positive_definite_sampled"].data
    # M = [[0.575 + 0.25 c, 0.1625 + 0.125 c], [., 0.1625]] with c = cos q2
    c = np.linspace(-1.0, 1.0, 20001)
    m11, m12, m22 = 0.575 + 0.25 * c, 0.1625 + 0.125 * c, 0.1625
    lowest = (m11 + m22) / 2 - np.sqrt(((m11 - m22) / 2) ** 2 + m12**2)
    # a sampled minimum can only overestimate the infimum
    assert lowest.min() - 1e-12 <= data["min_eigenvalue"] <= lowest.min() + 1e-3


def test_regressor_reproduces_dynamics(bundled):
    model = bundled("planar2")
    reg = regressor(model)
    assert reg is not None and reg.Y.shape == (2, 5)
    assert not (reg.Y.free_symbols & set(model.parameter_symbols))


def tayebi_psi(model):
    q1, q2 = model.q
    qd1, qd2 = model.qd
    phi11 = qd2 * sp.sin(q2)
    phi21 = -qd1 * sp.sin(q2)
    return sp.Matrix(
        [
            [phi11, phi11 - phi21, sp.cos(q1), sp.cos(q1 + q2)],
            [phi21, 0, 0, sp.cos(q1 + q2)],
        ]
    )


def test_tayebi_psi_spans_gravity_and_coriolis(bundled):
    model = bundled("planar2")
    result = regressor_span(model, tayebi_psi(model))
    assert result.holds and result.exact
    # zeta = (-m2 l1 lc2 qdot_d1, -m2 l1 lc2 qdot_d2, (m1 lc1 + m2 l1) g, m2 lc2 g)
    assert "g*lc2*m2" in result.data["zeta"][3].replace(" ", "")


def test_truncated_psi_does_not_span(bundled):
    model = bundled("planar2")
    result = regressor_span(model, tayebi_psi(model)[:, :3])
    assert result.holds is False and result.exact


# -- issue 10, section 4: a sampled agreement is never a proof -----------------------

BUMP = sp.Rational(3, 10) * sp.exp(-10000 * sp.Symbol("q2", real=True) ** 2)


def _bumped(model):
    """The model with M21 = M12 + 0.3 exp(-10^4 q2^2): not symmetric, at q2 = 0 by 0.3."""
    import dataclasses

    M = sp.Matrix(model.M)
    M[1, 0] = M[0, 1] + BUMP
    return dataclasses.replace(model, M=sp.ImmutableMatrix(M))


def test_narrow_asymmetry_is_refuted_with_a_certified_witness(bundled):
    result = check_properties(_bumped(bundled("planar2")), ["inertia_symmetric"])
    symmetric = result.properties["inertia_symmetric"]
    assert symmetric.holds is False and symmetric.exact
    assert "q2 = 0" in symmetric.detail


def test_p1_fails_on_a_narrow_asymmetry():
    import dataclasses

    from verify.case import load_case
    from verify.theorems.core import Value
    from verify.theorems.evidence import Evidence

    case = load_case("tayebi-thm2")
    bumped = dataclasses.replace(case, model=_bumped(case.model))
    constants = {"beta1": Value(0.05, 0.06, 0.055), "beta2": Value(0.9, 1.0, 0.95)}
    outcome = Evidence(bumped, constants).inertia_bounded()
    assert outcome.verdict == "fails" and "not symmetric" in outcome.detail


def test_undecided_symmetry_leaves_p1_undecided():
    """An asymmetry no rule can enclose (erf) is neither proved nor refuted: P1 stays open."""
    import dataclasses

    from verify.case import load_case
    from verify.theorems.core import Value
    from verify.theorems.evidence import Evidence

    case = load_case("tayebi-thm2")
    q2 = case.model.q[1]
    M = sp.Matrix(case.model.M)
    M[1, 0] = M[0, 1] + sp.erf(q2 + 1) - sp.erf(1)
    model = dataclasses.replace(case.model, M=sp.ImmutableMatrix(M))
    symmetric = check_properties(model, ["inertia_symmetric"]).properties["inertia_symmetric"]
    assert symmetric.holds is None and not symmetric.exact and "not decided" in symmetric.detail
    constants = {"beta1": Value(0.05, 0.06, 0.055), "beta2": Value(0.9, 1.0, 0.95)}
    outcome = Evidence(dataclasses.replace(case, model=model), constants).inertia_bounded()
    assert outcome.verdict == "undecided" and "not decided" in outcome.detail


def test_the_loader_refuses_the_narrow_asymmetry(tmp_path):
    from verify.errors import InputError
    from verify.model import load_model

    text = (Path(__file__).parents[1] / "models" / "planar2.toml").read_text()
    start = text.index("M = [")
    end = text.index("C = [")
    entries = (
        'M = { 11 = "m1*lc1**2 + m2*(l1**2 + lc2**2 + 2*l1*lc2*cos(q2)) + I1 + I2", '
        '12 = "0.1", 21 = "0.1 + 0.3*exp(-10000*q2**2)", 22 = "m2*lc2**2 + I2" }\n'
    )
    path = tmp_path / "bump.toml"
    path.write_text(text[:start] + entries + text[end:])
    with pytest.raises(InputError, match="conflicting duplicate entries"):
        load_model(path)


def test_a_model_without_parameters_has_the_one_column_regressor(bundled):
    """puma560-3 declares no parameters: Y is M a + C v + G itself and theta = (1,) (sympy's
    Poly in no generators took the joints for generators and the regressor raised)."""
    model = bundled("puma560-3")
    assert not model.parameter_symbols
    reg = regressor(model)
    assert reg is not None and reg.Y.shape == (3, 1) and reg.theta == (sp.Integer(1),)
    tau = model.M * sp.Matrix(reg.a) + model.C * sp.Matrix(reg.v) + model.G
    assert (reg.Y * sp.Matrix(reg.theta) - tau).is_zero_matrix


@pytest.mark.parametrize("name", ["ur5", "panda", "puma560-6"])
def test_urdf_arms_are_positive_definite_by_structure(bundled, name):
    result = check_properties(bundled(name), ["inertia_positive_by_structure"], samples=10)
    found = result.properties["inertia_positive_by_structure"]
    assert found.holds is True and found.exact
    assert found.detail.startswith("holds by construction")


def test_structure_does_not_decide_an_unphysical_body(bundled):
    import dataclasses

    from verify.model.chain import ChainDynamics

    model = bundled("ur5")
    chain = model.dynamics.chain
    joint = chain.joints[2]
    # inertia about the centre of mass with a negative principal moment
    body = dataclasses.replace(joint.body, inertia=sp.ImmutableMatrix(-sp.eye(3)))
    joints = (*chain.joints[:2], dataclasses.replace(joint, body=body), *chain.joints[3:])
    broken = dataclasses.replace(chain, joints=joints)
    variant = dataclasses.replace(model, dynamics=ChainDynamics(broken))
    result = check_properties(variant, ["inertia_positive_by_structure"], samples=10)
    found = result.properties["inertia_positive_by_structure"]
    assert found.holds is None and not found.exact
