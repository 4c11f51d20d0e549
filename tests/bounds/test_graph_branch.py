"""The branch and bound on CasADi graph tapes (verify.bounds.graph_problems).

Soundness: on puma560-3 the graph engine (its closed forms converted to a
CasADi graph) and the sympy engine bound the same suprema; both must reach
the tolerance, and each certified interval must contain the other engine's
estimate (a value of the objective at a point, hence a lower bound of the
supremum up to the float rounding of that one evaluation: a tape of some
hundred operations and LAPACK's eigenvalues, each off by at most a few
hundred ulps of the size of the matrix, taken as ``1e-12 beta2`` for the
eigenvalues of M and ``1e-12 |upper|`` otherwise).
"""

from __future__ import annotations

import json
import pickle
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.bounds import CONSTANT_NAMES, Envelope, compute_constants
from verify.bounds import interval as ia
from verify.bounds.branch import evaluate_batch
from verify.bounds.constants import graph_constants
from verify.bounds.executor import SerialExecutor
from verify.bounds.graph_problems import (
    GraphSetup,
    constant_problem,
    first_joint_free,
    one_period,
)
from verify.bounds.problem import solve
from verify.model.files import load_model


@pytest.fixture(scope="module")
def puma3():
    return load_model("puma560-3")


@pytest.fixture(scope="module")
def puma6():
    return load_model("puma560-6")


def test_graph_engine_agrees_with_sympy_engine(puma3):
    graph = graph_constants(puma3, None, CONSTANT_NAMES, 1e-3, 100_000)
    closed = compute_constants(puma3, None, CONSTANT_NAMES, tol=1e-3, budget=100_000)
    for name in CONSTANT_NAMES:
        a, b = graph[name], closed[name]
        assert a.stopped_by == b.stopped_by == "tolerance", name
        assert a.certified and b.certified, name
        assert a.lower <= b.upper and b.lower <= a.upper, name
        size = closed["beta2"].upper if name == "beta1" else abs(b.upper)
        slack = 1e-12 * size
        assert a.lower - slack <= b.estimate <= a.upper + slack, name
        assert b.lower - slack <= a.estimate <= b.upper + slack, name
        assert "graph tapes" in a.method


def test_budget_stop_is_flagged(puma6):
    bound = compute_constants(puma6, names=["beta2"], tol=1e-6, budget=300)["beta2"]
    assert bound.stopped_by == "budget"
    assert bound.certified and bound.gap > 1e-6
    assert bound.boxes >= 300


class _Reversed:
    """Runs the calls last to first, each on a pickled copy, and returns them in item order."""

    def map(self, fn, items):
        items = list(items)
        fn = pickle.loads(pickle.dumps(fn))
        done = {k: fn(pickle.loads(pickle.dumps(items[k]))) for k in reversed(range(len(items)))}
        return [done[k] for k in range(len(items))]


def _json(bounds):
    return json.dumps({k: b.to_json(timings=False) for k, b in bounds.items()}, sort_keys=True)


def test_same_json_whatever_the_executor(puma3):
    names = ["beta1", "l_m", "g_m"]
    first = graph_constants(puma3, None, names, 1e-4, 50_000)
    again = graph_constants(puma3, None, names, 1e-4, 50_000, executor=SerialExecutor())
    other = graph_constants(puma3, None, names, 1e-4, 50_000, executor=_Reversed())
    assert _json(first) == _json(again) == _json(other)
    assert all(b.boxes > 1024 for b in first.values())  # several batches per step were merged


def test_tasks_pickle_and_evaluate_alike(puma6):
    problem = constant_problem("l_g", GraphSetup(puma6))
    rng = np.random.default_rng(3)
    lo = rng.uniform(problem.lo, problem.hi, size=(40, len(problem.lo)))
    hi = np.minimum(lo + 0.05, problem.hi)
    here = evaluate_batch(problem.objective, (lo, hi))
    there = evaluate_batch(pickle.loads(pickle.dumps(problem.objective)), (lo, hi))
    assert np.array_equal(here.upper, there.upper) and np.array_equal(here.lower, there.lower)
    assert np.all(here.lower <= here.upper)


def test_first_joint_is_dropped(puma6):
    """q1 enters neither M nor G of the PUMA (vertical first axis); the panda's likewise."""
    assert first_joint_free(puma6.dynamics.chain) == (True, True)
    setup = GraphSetup(puma6)
    for name in ("beta1", "g_m", "l_g", "l_m"):
        variables = [str(v) for v in constant_problem(name, setup).variables]
        assert puma6.q[0].name not in variables, name
    # dM/dq1 = 0, and dM/dq6 = 0 (the last body is symmetric about its axis, so the
    # body-frame graph's M does not read q6; tests/model/test_chain.py), leave a unit
    # vector of 4 components: 3 angles and 4 joints
    assert len(constant_problem("l_m", setup).variables) == 7


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.floats(-3.0, 3.0),
)
def test_first_joint_invariance_holds_numerically(puma6, q, q1):
    """M and G at q and at q with another q1 agree to their rounding (the mechanics claim)."""
    f = puma6.dynamics.numeric()
    q = np.array(q)
    moved = q.copy()
    moved[0] = q1
    M0, M1 = np.array(f["M"](q)), np.array(f["M"](moved))
    G0, G1 = np.array(f["G"](q)).ravel(), np.array(f["G"](moved)).ravel()
    # a few hundred roundings of terms of size |M|, |G|
    assert np.abs(M0 - M1).max() <= 1e-12 * max(1.0, np.abs(M0).max())
    assert np.abs(G0 - G1).max() <= 1e-12 * max(1.0, np.abs(G0).max())


def test_graph_problem_solved_with_explicit_executor(puma3):
    problem = constant_problem("beta2", GraphSetup(puma3))
    bound = solve(problem, tol=1e-3, executor=_Reversed())
    assert bound.stopped_by == "tolerance"


def test_armature_floor_certifies_beta1(puma6):
    from verify.bounds.graph_problems import armature_floor

    floor = armature_floor(puma6.dynamics.chain)
    assert floor == pytest.approx(0.170706291657, rel=1e-12) and floor <= 0.170706291657
    assert armature_floor(load_model("panda.urdf").dynamics.chain) == 0.0  # no rotors given
    bound = compute_constants(puma6, names=["beta1"], budget=300)["beta1"]
    # the floor caps the branch and bound; the pivots of M - beta I lift the lower end above it
    assert floor < bound.lower <= bound.estimate <= bound.upper
    assert "articulated-body pivots" in bound.method and "min armature" in bound.method


def test_graph_repetitive_signal_agrees_with_sympy():
    from verify.bounds import trajectory
    from verify.case import load_case
    from verify.check import envelope_of

    case = load_case("bouakrif-puma560")
    envelope, _ = envelope_of(case, 1e-3, 10_000)
    graph = trajectory.repetitive_signal_bounds(
        case.model, case.trajectory, envelope, 1e-3, 10_000, graph=True
    )
    closed = trajectory.repetitive_signal_bounds(
        case.model, case.trajectory, envelope, 1e-3, 10_000
    )
    assert graph.keys() == closed.keys()
    for name, a in graph.items():
        b = closed[name]
        slack = 1e-12 * max(abs(b.upper), 1.0)
        assert a.certified and a.stopped_by == "tolerance", name
        assert a.lower <= b.upper and b.lower <= a.upper, name
        assert a.lower - slack <= b.estimate <= a.upper + slack, name


_X, _Y = sp.symbols("x y", real=True)
_LEAVES = st.sampled_from([_X, _Y, sp.pi, sp.Rational(7, 10), sp.Rational(-13, 3), sp.Integer(2)])
_EXPRS = st.recursive(
    _LEAVES,
    lambda inner: st.one_of(
        st.tuples(inner, inner).map(lambda ab: ab[0] + ab[1]),
        st.tuples(inner, inner).map(lambda ab: ab[0] * ab[1]),
        st.tuples(inner, st.integers(2, 3)).map(lambda ab: ab[0] ** ab[1]),
        inner.map(sp.sin),
        inner.map(sp.cos),
    ),
    max_leaves=8,
)


@settings(max_examples=60, deadline=None)
@given(_EXPRS, st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_converted_expressions_enclose_their_values(expr, x, y):
    """sympy -> SX -> tape: the point enclosure holds the exact value (40 digits)."""
    import casadi as ca

    from verify.bounds.compile import Tape
    from verify.bounds.graph_problems import enclosure, sympy_to_casadi

    sx, sy = ca.SX.sym("x"), ca.SX.sym("y")
    (out,), data, values = sympy_to_casadi([expr], {_X: sx, _Y: sy})
    function = ca.Function("f", [ca.vertcat(sx, sy), data], [out])
    tape = Tape.from_casadi(function, [_X, _Y], [enclosure(v) for v in values])
    point = np.array([[x, y]])
    lo, hi = tape.enclose(point, point).value
    exact = float(sp.N(expr.xreplace({_X: sp.Float(x, 60), _Y: sp.Float(y, 60)}), 40))
    assert lo[0, 0] <= exact <= hi[0, 0]


def test_graph_discretisation_error_agrees_with_sympy():
    from verify.bounds import trajectory
    from verify.case import load_case
    from verify.check import envelope_of

    case = load_case("bouakrif-puma560")
    envelope, _ = envelope_of(case, 1e-3, 10_000)
    args = (case.model, case.trajectory, envelope, 0.01, 1e-3)
    graph = trajectory.discretisation_error(*args, budget=10_000, graph=True)
    closed = trajectory.discretisation_error(*args, budget=10_000)
    assert graph.certified and closed.certified
    assert 0.0 < graph.lower <= graph.upper and 0.0 < closed.lower <= closed.upper
    assert graph.lower <= closed.upper and closed.lower <= graph.upper


@pytest.mark.parametrize("budget", [1, 8])
def test_the_starting_grid_never_exceeds_a_small_budget(budget):
    # k_c of the Panda searches 12 variables (6 joints, 6 unit-vector components): the uniform
    # grid would be 2**12 = 4096 boxes, so a budget below it halves only the widest variables
    setup = GraphSetup(load_model("panda"))
    problem = constant_problem("k_c", setup)
    bound = solve(problem, tol=1e-3, budget=budget)
    assert bound.stopped_by == "budget"
    assert bound.boxes == budget
    assert bound.lower <= bound.estimate <= bound.upper


def test_the_brackets_do_not_depend_on_the_batch_size(puma6, monkeypatch):
    # each box's bounds depend on that box alone, so an executor may choose its batch size
    import verify.bounds.branch as branch

    def bracket():
        bounds = compute_constants(puma6, names=["l_g", "beta1"], budget=1500)
        return json.dumps({k: b.to_json(False) for k, b in bounds.items()}, sort_keys=True)

    whole = bracket()
    monkeypatch.setattr(branch, "BATCH_BOXES", 100)
    assert bracket() == whole


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-20.0, 20.0), st.floats(0.0, 30.0), st.booleans()),
        min_size=1,
        max_size=8,
    )
)
def test_one_period_cuts_only_periodic_ranges_wider_than_a_period(ranges):
    """A cut range holds a whole period (exactly, against pi's upper float), never more than
    its rounding; a range not periodic or not wider than 2 pi is left as it is."""
    lo = np.array([a for a, _, _ in ranges])
    hi = lo + np.array([w for _, w, _ in ranges])
    periodic = np.array([p for _, _, p in ranges], dtype=bool)
    cut = one_period(lo, hi, periodic)
    period = 2 * Fraction(ia.PI_HI)  # above 2 pi
    for k in range(len(lo)):
        if periodic[k] and Fraction(hi[k]) - Fraction(lo[k]) > period + Fraction(1, 10**9):
            assert period <= Fraction(cut[k]) - Fraction(lo[k]) <= period + Fraction(1, 10**9)
            assert cut[k] < hi[k]
        elif not periodic[k]:
            assert cut[k] == hi[k]
        else:
            assert cut[k] == hi[k] or Fraction(cut[k]) - Fraction(lo[k]) >= period


def _wide_joints(model) -> set[str]:
    envelope = Envelope.from_model(model)
    return {
        str(q)
        for q, joint in zip(model.q, model.joints, strict=True)
        if envelope.joints[joint.name][1] - envelope.joints[joint.name][0] > 2 * np.pi
    }


@pytest.mark.parametrize("robot", ["ur5", "puma560-6"])
def test_every_constant_is_searched_over_one_period(robot, bundled):
    """Every constant's (and relaxation's) box has a period of each joint wider than 2 pi
    (UR5: all but the elbow's +-pi; the PUMA's joints 4 and 6); other variables keep their range."""
    model = bundled(robot)
    envelope = Envelope.from_model(model)
    ranges = {str(q): envelope.joints[j.name] for q, j in zip(model.q, model.joints, strict=True)}
    wide = _wide_joints(model)
    assert len(wide) == (5 if robot == "ur5" else 2)
    setup = GraphSetup(model)
    for name in ("beta1", "beta2", "l_m", "k_c", "g_m", "g_m_paper", "l_g"):
        problem = constant_problem(name, setup)
        for box in (problem, problem.relaxation):
            if box is None:
                continue
            for v, a, b in zip(box.variables, box.lo, box.hi, strict=True):
                if str(v) in wide:
                    assert a == ranges[str(v)][0] and 2 * np.pi < b - a < 2 * np.pi + 1e-12
                elif str(v) in ranges:
                    assert (a, b) == tuple(ranges[str(v)]), (name, v)
                else:  # a unit vector's angle: its own range, never cut
                    assert a == 0.0 and b in (ia.PI_HI, 2.0 * ia.PI_HI), (name, v)
        assert {str(v) for v in problem.variables} & wide, name  # the cut is in effect


_SLIDE = """<robot name="slide">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="turn" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 1 0"/><limit lower="-5" upper="5" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
    <axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="1" velocity="1"/></joint>
</robot>
"""


def test_a_prismatic_joint_is_never_cut(tmp_path):
    """A slide on a horizontal pivot: M and G read the slide's position itself (not a sine),
    so its range of 10 stays whole while the pivot's range of 10 is cut to one period."""
    path = tmp_path / "slide.urdf"
    path.write_text(_SLIDE)
    model = load_model(path)
    setup = GraphSetup(model)
    turn, slide = (str(q) for q in model.q)
    for name, joints in (("l_g", {turn, slide}), ("g_m", {turn, slide}), ("beta2", {slide})):
        problem = constant_problem(name, setup)
        box = {
            str(v): (a, b)
            for v, a, b in zip(problem.variables, problem.lo, problem.hi, strict=True)
        }
        assert joints <= set(box), name
        assert box[slide] == (-5.0, 5.0), name
        if turn in box:
            assert box[turn][0] == -5.0 and 2 * np.pi < box[turn][1] + 5.0 < 2 * np.pi + 1e-12


@pytest.mark.parametrize("robot", ["ur5", "puma560-6"])
def test_cut_constants_contain_pinocchio_over_the_whole_ranges(robot, bundled):
    """Every constant, searched over one period at a small budget, holds Pinocchio's values at
    1,000 states drawn from the full joint ranges (unit vectors at random): the periodicity
    the cut relies on is tested, not assumed.  Allowance: the referee's rounding, 1e-9."""
    from .test_scale_referee import Dynamics, _referee

    model = bundled(robot)
    ref = Dynamics(_referee(model))
    envelope = Envelope.from_model(model)
    names = ["beta1", "beta2", "l_m", "k_c", "g_m", "g_m_paper", "l_g"]
    bounds = compute_constants(model, envelope, names, budget=64)
    box = np.array([envelope.joints[j.name] for j in model.joints])
    assert _wide_joints(model)
    rng = np.random.default_rng(27)
    n = model.n
    q = box[:, 0] + rng.random((1000, n)) * (box[:, 1] - box[:, 0])
    units = rng.normal(size=(1000, 2, n))
    units /= np.linalg.norm(units, axis=2, keepdims=True)
    found = {name: [] for name in names}
    for x, (u, v) in zip(q, units, strict=True):
        eig = np.linalg.eigvalsh(ref.M(x))
        found["beta1"].append(-eig[0])  # beta1 is an infimum: compared negated
        found["beta2"].append(eig[-1])
        found["l_m"].append(np.linalg.norm(np.einsum("j,jab->ab", u, ref.dM(x)), 2))
        found["k_c"].append(np.linalg.norm(ref.C(x, v), 2))
        dG = ref.dG(x)
        found["g_m"].append(np.linalg.norm(dG, 2))
        found["g_m_paper"].append(n * np.abs(dG).max())
        found["l_g"].append(np.linalg.norm(ref.G(x)))
    for name in names:
        bound, values = bounds[name], np.array(found[name])
        assert bound.certified, name
        slack = 1e-9 * max(np.abs(values).max(), 1.0)
        if name == "beta1":
            assert -values.max() >= bound.lower - slack, name
        else:
            assert values.max() <= bound.upper + slack, name
