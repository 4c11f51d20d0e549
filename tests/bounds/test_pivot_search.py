"""The branch-and-bound objectives of beta1 and beta2 on the pivots: sound on every box.

Pinocchio's ``crba`` (tests/bounds/test_scale_referee.py) gives M at states
sampled in each box the objectives bound; allowance as in
tests/bounds/test_inertia.py (the referee's own rounding).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.bounds import graph_problems

from .test_inertia import ROBOTS, ROUNDING, _box
from .test_scale_referee import Dynamics, _referee


@pytest.fixture(scope="module", params=ROBOTS)
def objectives(request, bundled):
    """The engine's beta1 and beta2 objectives of a bundled arm, and its Pinocchio referee."""
    model = bundled(request.param)
    setup = graph_problems.GraphSetup(model)
    problems = [graph_problems.constant_problem(name, setup) for name in ("beta1", "beta2")]
    kinds = [type(p.objective).__name__ for p in problems]
    assert kinds == ["PivotObjective", "CeilingObjective"]
    return model, problems, Dynamics(_referee(model))


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.5))
def test_box_bounds_hold_at_sampled_states(objectives, seed, width):
    """Every box's proved beta is below lambda_min at 25 states of the box, its t above lambda_max.

    Eight boxes of the objectives' own search (their variables, within the
    problem's box) at random, up to ``width`` of the box in every variable
    (a batch costs little more than one box);
    the joints the objectives do not read are drawn at random too (M does
    not depend on them).  The centre's value lies between the two bounds,
    and at the centre alone (a point box) the bound is within 1 % of it.
    """
    model, (beta1, beta2), ref = objectives
    rng = np.random.default_rng(seed)
    lo, hi = _box(model)
    for problem, smallest in ((beta1, True), (beta2, False)):
        span = problem.hi - problem.lo
        centre = problem.lo + rng.random((8, span.size)) * span
        half = 0.5 * width * rng.random((8, span.size)) * span
        box_lo = np.maximum(centre - half, problem.lo)
        box_hi = np.minimum(centre + half, problem.hi)
        found = problem.objective.bounds(box_lo, box_hi)
        assert np.all(found.lower <= found.value) and np.all(found.value <= found.upper)
        point = problem.objective.bounds(centre, centre)
        assert np.all(point.upper <= point.value + 0.01 * np.abs(point.value))
        for k in range(8):
            states = lo + rng.random((25, model.n)) * (hi - lo)
            inner = box_lo[k] + rng.random((25, span.size)) * (box_hi[k] - box_lo[k])
            states[:, problem.objective.joints] = inner
            eigenvalues = np.linalg.eigvalsh(np.array([ref.M(x) for x in states]))
            if smallest:  # the objective is -lambda_min: its upper bound is -beta
                assert eigenvalues[:, 0].min() >= -found.upper[k] * (1.0 - ROUNDING), k
            else:
                assert eigenvalues[:, -1].max() <= found.upper[k] * (1.0 + ROUNDING), k
