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

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.bounds import CONSTANT_NAMES, compute_constants
from verify.bounds.branch import evaluate_batch
from verify.bounds.constants import graph_constants
from verify.bounds.executor import SerialExecutor
from verify.bounds.graph_problems import GraphSetup, constant_problem, first_joint_free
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
    # dM/dq1 = 0 leaves a unit vector of 5 components: 4 angles and 5 joints
    assert len(constant_problem("l_m", setup).variables) == 9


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
    graph = trajectory.graph_repetitive_signal_bounds(
        case.model, case.trajectory, envelope, 1e-3, 10_000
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
    graph = trajectory.graph_discretisation_error(*args, budget=10_000)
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
