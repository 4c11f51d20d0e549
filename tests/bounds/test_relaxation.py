"""The relaxation over q alone that caps l_m and k_c (verify.bounds.graph_problems).

``||sum_j u_j A_j||_2 <= sqrt(lambda_max(sum_j A_j^T A_j))`` for every unit ``u``:
the stacked matrix ``[A_1 x, ..., A_k x]`` has spectral norm at most its Frobenius
norm.  Both sides are computed here in floats (LAPACK), each within a relative
``O(n eps)`` = 1e-14 of its exact value for these sizes, hence the 1e-12.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from verify.bounds import compute_constants
from verify.bounds.branch import maximize, maximize_capped
from verify.bounds.graph_problems import GraphSetup, constant_problem
from verify.bounds.problem import as_relaxation
from verify.model import load_model

# entries whose squares do not underflow (the float Gram matrix would lose them)
ENTRIES = st.one_of(st.just(0.0), st.floats(1e-100, 100), st.floats(-100, -1e-100))


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 6).flatmap(
        lambda n: st.tuples(
            st.integers(2, 6).flatmap(lambda k: arrays(np.float64, (k, n, n), elements=ENTRIES)),
            st.integers(0, 2**32 - 1),
            st.booleans(),
        )
    )
)
def test_relaxation_bounds_every_unit_combination(drawn):
    matrices, seed, symmetric = drawn
    if symmetric:
        matrices = matrices + np.swapaxes(matrices, 1, 2)
    gram = np.einsum("kij,kil->jl", matrices, matrices)
    cap = np.sqrt(max(np.linalg.eigvalsh(gram)[-1], 0.0))
    u = np.random.default_rng(seed).standard_normal((64, matrices.shape[0]))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    norms = np.linalg.norm(np.einsum("sk,kij->sij", u, matrices), ord=2, axis=(1, 2))
    assert (norms <= cap * (1 + 1e-12) + 1e-300).all()


def test_puma_l_m_and_k_c_are_capped_by_the_relaxation():
    """The certified l_m, k_c of the six-joint PUMA name their cap and contain sampled norms."""
    bounds = compute_constants(load_model("puma560-6"), None, ["l_m", "k_c"], budget=64)
    for bound in bounds.values():
        assert "capped by sqrt(lambda_max(sum_j A_j^T A_j))" in bound.method
        assert 0.0 < bound.lower <= bound.estimate <= bound.upper < float("inf")


def test_the_boxes_go_to_the_relaxation_while_its_cap_binds():
    """On the six-joint PUMA's l_m the cap binds (the unit-vector problem's own bound is
    far above it), so the relaxation takes the boxes past its half of the budget, and the
    certified upper end is below the relaxation's on that half alone."""
    budget = 2048
    problem = constant_problem("l_m", GraphSetup(load_model("puma560-6")))
    relaxation = as_relaxation(problem, 1e-3)
    calls = []
    m, r = maximize_capped(
        problem.objective,
        problem.lo,
        problem.hi,
        relaxation,
        tol=problem.tolerance(1e-3),
        budget=budget,
        progress=lambda fraction, gap: calls.append((fraction, gap)),
        search=problem.search,
        cap=problem.cap,
    )
    half = maximize(
        relaxation.objective,
        relaxation.lo,
        relaxation.hi,
        tol=relaxation.tol,
        budget=budget // 2,
        search=relaxation.search,
        cap=relaxation.cap,
    )
    assert r.boxes > budget // 2 and m.boxes + r.boxes >= budget
    assert m.upper <= relaxation.to_cap(r.upper) < relaxation.to_cap(half.upper)
    assert m.history[-1][0] == m.boxes + r.boxes
    # the progress counts the boxes of both: the budget is spent when the search stops
    assert len(calls) >= 2 and calls[-1][0] == 1.0
