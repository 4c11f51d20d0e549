"""The articulated-body pivot recursion: exact at points, sound over boxes, Pinocchio as referee.

Pinocchio's ``crba`` (with the overlay's armatures, tests/bounds/test_scale_referee.py)
gives M at sampled states; the reverse LDL^T factorisation of ``M - beta I``
(Cholesky of the matrix with rows and columns reversed) gives the pivots the
recursion must enclose, and that of ``t I - M``, negated, the pivots of ``M -
t I`` that prove ``lambda_max(M) < t``.  Random physical chains (hypothesis) check the same
against the chain's own float M.  Allowance: the referee's own rounding, relative
1e-9 of the largest pivot (entries of M up to 10 kg m^2, a few hundred
operations).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.bounds import Envelope, compute_constants
from verify.bounds import interval as ia
from verify.bounds.inertia import ArticulatedChain
from verify.model.chain import Body, ChainDynamics, ChainJoint, ChainModel, rpy_matrix

from .test_scale_referee import Dynamics, _referee

ROUNDING = 1e-9
ROBOTS = ("ur5", "panda", "puma560-6")


def _reverse_pivots(matrices: np.ndarray) -> np.ndarray:
    """Pivots of the reverse LDL^T of each matrix, tip (last joint) first."""
    flipped = matrices[..., ::-1, ::-1]
    return np.linalg.cholesky(flipped).diagonal(axis1=-2, axis2=-1) ** 2


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request, bundled):
    model = bundled(request.param)
    chain = ArticulatedChain.from_chain(model.dynamics.chain)
    assert chain is not None
    return model, chain, Dynamics(_referee(model))


def _box(model) -> tuple[np.ndarray, np.ndarray]:
    joints = model.dynamics.chain.joints
    return np.array([j.lower for j in joints]), np.array([j.upper for j in joints])


def test_pivots_at_points_are_pinocchios(robot):
    model, chain, ref = robot
    lo, hi = _box(model)
    rng = np.random.default_rng(1)
    q = lo + rng.random((20, model.n)) * (hi - lo)
    beta = 0.5 * np.array([np.linalg.eigvalsh(ref.M(x))[0] for x in q])
    expected = _reverse_pivots(
        np.array([ref.M(x) for x in q]) - beta[:, None, None] * np.eye(model.n)
    )
    found = chain.pivots(q, q, beta)
    for step, (low, high) in enumerate(found):
        slack = ROUNDING * expected.max(axis=1)
        assert np.all(low - slack <= expected[:, step]), step
        assert np.all(expected[:, step] <= high + slack), step
        assert np.all(high - low <= 1e-9 * np.abs(expected[:, step]) + 1e-12)


def test_boxes_contain_pinocchio_states(robot):
    """1,000 Pinocchio states in 50 boxes: inside the pivot intervals, lambda_min above beta."""
    model, chain, ref = robot
    lo, hi = _box(model)
    rng = np.random.default_rng(2)
    centre = lo + rng.random((50, model.n)) * (hi - lo)
    half = rng.uniform(0.0, 0.2, (50, model.n))
    box_lo, box_hi = np.maximum(centre - half, lo), np.minimum(centre + half, hi)
    lam_c = np.array([np.linalg.eigvalsh(ref.M(x))[0] for x in centre])
    beta = 0.8 * lam_c
    pivots = chain.pivots(box_lo, box_hi, beta)
    proved = chain.proves(box_lo, box_hi, beta)
    for k in range(50):
        states = box_lo[k] + rng.random((20, model.n)) * (box_hi[k] - box_lo[k])
        matrices = np.array([ref.M(x) for x in states])
        lowest = np.linalg.eigvalsh(matrices)[:, 0]
        if proved[k]:
            assert lowest.min() >= beta[k] * (1.0 - ROUNDING), k
        if lowest.min() > beta[k]:
            expected = _reverse_pivots(matrices - beta[k] * np.eye(model.n))
            for step, (low, high) in enumerate(pivots):
                if np.isfinite(low[k]) and np.isfinite(high[k]):
                    slack = ROUNDING * expected.max()
                    assert low[k] - slack <= expected[:, step].min(), (k, step)
                    assert expected[:, step].max() <= high[k] + slack, (k, step)


def test_dropping_the_wrist_alone_proves_wide_ur5_boxes(bundled):
    """Half-width 0.3 rad: neither the plain nor the fully dropping recursion proves
    half the centre's lambda_min, dropping only the last two joints does."""
    model = bundled("ur5")
    chain = ArticulatedChain.from_chain(model.dynamics.chain)
    lo, hi = _box(model)
    centre = lo + np.random.default_rng(0).random((3, model.n))[1] * (hi - lo)
    beta = np.array([0.5 * np.linalg.eigvalsh(Dynamics(_referee(model)).M(centre))[0]])
    box_lo, box_hi = centre[None] - 0.3, centre[None] + 0.3

    def proved(depth: int) -> bool:
        return all(p[0][0] > 0.0 for p in chain.pivots(box_lo, box_hi, beta, depth))

    assert not proved(0) and not proved(model.n - 1) and proved(2)
    assert chain.proves(box_lo, box_hi, beta)[0]


def test_every_dropping_depth_proves_only_the_truth(robot):
    """Each depth's positive pivots put lambda_min above beta at 20 states of the box.

    The boxes are wide (half-width up to 0.4 rad), where the depths prove
    different boxes, and beta is 0.6 of the centre's lambda_min.
    """
    model, chain, ref = robot
    lo, hi = _box(model)
    rng = np.random.default_rng(3)
    centre = lo + rng.random((50, model.n)) * (hi - lo)
    half = rng.uniform(0.0, 0.4, (50, model.n))
    box_lo, box_hi = np.maximum(centre - half, lo), np.minimum(centre + half, hi)
    beta = 0.6 * np.array([np.linalg.eigvalsh(ref.M(x))[0] for x in centre])
    proved = np.array(
        [
            np.all([p[0] > 0.0 for p in chain.pivots(box_lo, box_hi, beta, depth)], axis=0)
            for depth in range(model.n)
        ]
    )
    assert np.array_equal(chain.proves(box_lo, box_hi, beta), proved.any(axis=0))
    for depth in range(model.n):  # one depth alone: its own verdict, and its failures named
        tried = np.zeros((50, model.n), dtype=bool)
        tried[:, depth] = True
        alone, failed = chain.attempt(box_lo, box_hi, beta, tried)
        assert np.array_equal(alone, proved[depth])
        assert np.array_equal(failed, ~alone[:, None] & tried)
    for k in np.flatnonzero(proved.any(axis=0)):
        states = box_lo[k] + rng.random((20, model.n)) * (box_hi[k] - box_lo[k])
        lowest = np.linalg.eigvalsh(np.array([ref.M(x) for x in states]))[:, 0]
        assert lowest.min() >= beta[k] * (1.0 - ROUNDING), k


_QUARTER = [0, sp.pi / 2, sp.pi, -sp.pi / 2]


@st.composite
def physical_chains(draw) -> ChainModel:
    """Serial chains of random physical bodies: coordinate axes, quarter-turn origins."""
    n = draw(st.integers(2, 5))
    joints = []
    rational = st.integers(-40, 40).map(lambda k: sp.Rational(k, 100))
    for i in range(n):
        rpy = [draw(st.sampled_from(_QUARTER)) for _ in range(3)]
        translation = tuple(draw(rational) for _ in range(3))
        k = draw(st.integers(0, 2))
        sign = draw(st.sampled_from([1, -1]))
        axis = tuple(sp.Integer(sign if j == k else 0) for j in range(3))
        mass = sp.Rational(draw(st.integers(1, 500)), 100)
        com = [draw(rational) for _ in range(3)]
        principal = [sp.Rational(draw(st.integers(1, 300)), 10_000) for _ in range(3)]
        body = Body.from_com(f"b{i}", mass, com, sp.diag(*principal), rpy_matrix(rpy))
        armature = sp.Rational(draw(st.integers(0, 3)), 100)
        joints.append(
            ChainJoint(
                f"j{i}",
                "revolute",
                rpy_matrix(rpy),
                translation,
                axis,
                body,
                -3.0,
                3.0,
                armature,
            )
        )
    return ChainModel(tuple(joints), (sp.Integer(0), sp.Integer(0), sp.Rational(-981, 100)))


@settings(max_examples=25, deadline=None)
@given(physical_chains(), st.integers(0, 2**31 - 1))
def test_random_physical_chains(model, seed):
    """Exact at points; the proved lambda_min bound of a box is below every sampled one."""
    chain = ArticulatedChain.from_chain(model)
    assert chain is not None
    dynamics = ChainDynamics(model)
    rng = np.random.default_rng(seed)
    n = model.n
    q = rng.uniform(-3.0, 3.0, (8, n))
    matrices = dynamics.evaluate("M", q)
    lowest = np.linalg.eigvalsh(matrices)[:, 0]
    assert np.all(lowest > 0.0)
    beta = 0.5 * lowest
    expected = _reverse_pivots(matrices - beta[:, None, None] * np.eye(n))
    for step, (low, high) in enumerate(chain.pivots(q, q, beta)):
        slack = ROUNDING * expected.max(axis=1)
        assert np.all(low - slack <= expected[:, step])
        assert np.all(expected[:, step] <= high + slack)
    # over boxes: a proved beta is below lambda_min at every sampled state of the box
    half = rng.uniform(0.0, 0.5, (8, n))
    proved = chain.proves(q - half, q + half, 0.9 * lowest)
    for k in np.flatnonzero(proved):
        states = q[k] + rng.uniform(-1.0, 1.0, (50, n)) * half[k]
        inside = np.linalg.eigvalsh(dynamics.evaluate("M", states))[:, 0]
        assert inside.min() >= 0.9 * lowest[k] * (1.0 - ROUNDING)
    # beta = 0 on every box: M is positive definite (both recursions' pivots at points)
    assert np.all(chain.proves(q, q, np.zeros(8)))


def test_interval_primitives_stay_sound_at_the_tip():
    """The tip's rank-one update x shift / (x + shift) is enclosed from both ends."""
    x = (np.array([0.5]), np.array([0.6]))
    shift = (np.array([-0.3]), np.array([-0.3]))
    exact = [xv * -0.3 / (xv - 0.3) for xv in np.linspace(0.5, 0.6, 11)]
    low = ia.div(ia.mul((x[0], x[0]), shift), ia.add((x[0], x[0]), shift))[0]
    high = ia.div(ia.mul((x[1], x[1]), shift), ia.add((x[1], x[1]), shift))[1]
    assert low[0] <= min(exact) and max(exact) <= high[0]


def _largest(matrices: np.ndarray) -> np.ndarray:
    return np.linalg.eigvalsh(matrices)[..., -1]


def test_pivots_above_at_points_are_pinocchios(robot):
    """``M - t I`` for t just above and well above lambda_max: every pivot enclosed, negative."""
    model, chain, ref = robot
    lo, hi = _box(model)
    rng = np.random.default_rng(4)
    q = lo + rng.random((20, model.n)) * (hi - lo)
    matrices = np.array([ref.M(x) for x in q])
    for factor in (1.001, 2.0):
        t = factor * _largest(matrices)
        expected = -_reverse_pivots(t[:, None, None] * np.eye(model.n) - matrices)
        found = chain.pivots_above(q, q, t)
        for step, (low, high) in enumerate(found):
            slack = ROUNDING * np.abs(expected).max(axis=1)
            assert np.all(low - slack <= expected[:, step]), step
            assert np.all(expected[:, step] <= high + slack), step
            # at t = 1.001 lambda_max the last pivots are small differences of terms of size t,
            # divided by one another: rounding of t's size, amplified (5e-9 t seen on the UR5)
            assert np.all(high - low <= 1e-7 * t)
        assert np.all(chain.proves_above(q, q, t))
    # just below lambda_max the matrix t I - M is indefinite: nothing may be proved
    assert not chain.proves_above(q, q, 0.999 * _largest(matrices)).any()


def test_ceiling_boxes_contain_pinocchio_states(robot):
    """1,000 Pinocchio states in 50 boxes: lambda_max below every proved t, pivots inside.

    Half-widths up to 0.4 rad, t from 1.01 to 1.5 times the centre's lambda_max.
    """
    model, chain, ref = robot
    lo, hi = _box(model)
    rng = np.random.default_rng(5)
    centre = lo + rng.random((50, model.n)) * (hi - lo)
    half = rng.uniform(0.0, 0.4, (50, model.n))
    box_lo, box_hi = np.maximum(centre - half, lo), np.minimum(centre + half, hi)
    t = rng.uniform(1.01, 1.5, 50) * _largest(np.array([ref.M(x) for x in centre]))
    pivots = chain.pivots_above(box_lo, box_hi, t)
    proved = chain.proves_above(box_lo, box_hi, t)
    assert proved.any() and not proved.all()  # the boxes test both outcomes
    for k in range(50):
        states = box_lo[k] + rng.random((20, model.n)) * (box_hi[k] - box_lo[k])
        matrices = np.array([ref.M(x) for x in states])
        largest = _largest(matrices)
        if proved[k]:
            assert largest.max() <= t[k] * (1.0 + ROUNDING), k
        if largest.max() < t[k]:
            expected = -_reverse_pivots(t[k] * np.eye(model.n) - matrices)
            for step, (low, high) in enumerate(pivots):
                if np.isfinite(low[k]) and np.isfinite(high[k]):
                    slack = ROUNDING * np.abs(expected).max()
                    assert low[k] - slack <= expected[:, step].min(), (k, step)
                    assert expected[:, step].max() <= high[k] + slack, (k, step)


def test_certified_beta2_contains_pinocchio_samples(robot):
    """The engine's beta2 (small budget) is above lambda_max at 1,000 states of the envelope.

    The states are drawn from the joint limits themselves, not from the 2 pi
    window the search is cut to, so the periodicity it relies on is tested
    too; the witness attains the certified lower end.
    """
    model, _, ref = robot
    envelope = Envelope.from_model(model)
    bound = compute_constants(model, envelope, ["beta2"], budget=256)["beta2"]
    assert bound.certified and "articulated-body pivots of M - t I" in bound.method
    box = np.array([envelope.joints[j.name] for j in model.joints])
    rng = np.random.default_rng(6)
    states = box[:, 0] + rng.random((1000, model.n)) * (box[:, 1] - box[:, 0])
    largest = _largest(np.array([ref.M(x) for x in states]))
    assert largest.max() <= bound.upper * (1.0 + ROUNDING)
    witness = np.array([bound.witness.get(str(q), 0.0) for q in model.q])
    at_witness = _largest(ref.M(witness))
    assert bound.lower * (1.0 - ROUNDING) <= at_witness


@settings(max_examples=25, deadline=None)
@given(physical_chains(), st.integers(0, 2**31 - 1))
def test_random_chains_above_lambda_max(model, seed):
    """Exact at points above lambda_max; a box's proved t is above every sampled lambda_max."""
    chain = ArticulatedChain.from_chain(model)
    dynamics = ChainDynamics(model)
    rng = np.random.default_rng(seed)
    n = model.n
    q = rng.uniform(-3.0, 3.0, (8, n))
    matrices = dynamics.evaluate("M", q)
    t = 1.5 * _largest(matrices)
    expected = -_reverse_pivots(t[:, None, None] * np.eye(n) - matrices)
    for step, (low, high) in enumerate(chain.pivots_above(q, q, t)):
        slack = ROUNDING * np.abs(expected).max(axis=1)
        assert np.all(low - slack <= expected[:, step])
        assert np.all(expected[:, step] <= high + slack)
    half = rng.uniform(0.0, 0.5, (8, n))
    level = 1.05 * _largest(matrices)
    proved = chain.proves_above(q - half, q + half, level)
    for k in np.flatnonzero(proved):
        states = q[k] + rng.uniform(-1.0, 1.0, (50, n)) * half[k]
        inside = _largest(dynamics.evaluate("M", states))
        assert inside.max() <= level[k] * (1.0 + ROUNDING)
