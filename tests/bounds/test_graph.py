"""Interval tapes from the dynamics graph of URDF models, against Pinocchio.

Soundness, not agreement to a tolerance: every value Pinocchio computes at a
point of a box must lie inside the tape's enclosure over that box, up to
Pinocchio's own rounding (a few hundred ulps of the entry's terms, taken as
1e-12 of the largest entry; the enclosures themselves have no tolerance).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from verify.bounds.graph import graph_tapes
from verify.model.files import load_model, models_dir
from verify.model.workspace import ModelData, sample_states


@pytest.fixture(scope="module", params=["puma560.urdf", "panda.urdf"])
def robot(request):
    model = load_model(request.param)
    return model, graph_tapes(model), pin.buildModelFromUrdf(str(models_dir() / request.param))


def _inside(lo, hi, values, slack):
    return bool(np.all(lo - slack <= values) and np.all(values <= hi + slack))


def test_enclosures_contain_pinocchio(robot):
    model, tapes, referee = robot
    data = referee.createData()
    n = model.n
    q, _ = sample_states(model, 64, seed=7)
    rng = np.random.default_rng(8)
    radius = rng.uniform(0.0, 0.1, size=q.shape)
    lo, hi = q - radius, q + radius
    rows, cols = np.triu_indices(n)
    M = tapes.M.enclose(lo, hi, order=2).value
    G = tapes.G.enclose(lo, hi).value
    dG = tapes.dG.enclose(lo, hi).value
    for k in range(len(q)):
        for _ in range(4):
            x = rng.uniform(lo[k], hi[k])
            Mp = pin.crba(referee, data, x)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            slack = 1e-12 * np.abs(Mp).max()
            assert _inside(M[0][k], M[1][k], Mp[rows, cols], slack)
            Gp = pin.computeGeneralizedGravity(referee, data, x)
            assert _inside(G[0][k], G[1][k], Gp, 1e-12 * np.abs(Gp).max())
            dGp = pin.computeGeneralizedGravityDerivatives(referee, data, x)
            assert _inside(dG[0][k], dG[1][k], dGp.T.ravel(), 1e-12 * np.abs(dGp).max())


def test_velocity_coefficients_rebuild_C(robot):
    model, tapes, _ = robot
    q, qd = sample_states(model, 50, seed=9)
    n = model.n
    parts = np.stack([t.floats(q) for t in tapes.C], axis=-1)
    rebuilt = np.einsum("kaj,kj->ka", parts, qd).reshape(-1, n, n).swapaxes(1, 2)
    assert np.allclose(rebuilt, ModelData(model).C(q, qd), rtol=1e-13, atol=1e-13)


def test_constants_bracket_pinocchio(robot):
    """Every bracket of a short branch and bound holds Pinocchio's values at seeded points."""
    from verify.bounds import compute_constants

    model, _, referee = robot
    names = ["beta1", "beta2", "l_g", "g_m", "k_c"]
    bounds = compute_constants(model, names=names, budget=1)
    assert all(
        b.stopped_by == "budget" and b.lower <= b.estimate <= b.upper for b in bounds.values()
    )
    data = referee.createData()
    q, qd = sample_states(model, 300, seed=21)
    for k in range(len(q)):
        Mp = pin.crba(referee, data, q[k])
        eig = np.linalg.eigvalsh(np.triu(Mp) + np.triu(Mp, 1).T)
        assert bounds["beta1"].lower <= eig[0] and eig[-1] <= bounds["beta2"].upper
        G = pin.computeGeneralizedGravity(referee, data, q[k])
        assert np.linalg.norm(G) <= bounds["l_g"].upper
        dG = pin.computeGeneralizedGravityDerivatives(referee, data, q[k])
        assert np.linalg.norm(dG, 2) <= bounds["g_m"].upper
        v = qd[k] / np.linalg.norm(qd[k])
        C = pin.computeCoriolisMatrix(referee, data, q[k], v)
        assert np.linalg.norm(C, 2) <= bounds["k_c"].upper


@pytest.mark.parametrize("name", ["ur5.urdf", "puma560.urdf"])
def test_wide_boxes_enclose_M_close_to_its_spread(name):
    """Over boxes of half-width 0.8 rad the tape of M contains Pinocchio's M and stays sharp.

    Measured on these seeded boxes (widest enclosure over the widest sampled
    spread of an entry): the body-frame graph 2.2-5.6 (UR5) and 1.7-3.1
    (PUMA) with double angles, 3.2-10.1 and 4.0-8.6 without, the
    base-coordinate graph it replaced 442-1200 and 109-252.  The bound 12
    fails the latter by far, so it guards the recursion's form.
    """
    model = load_model(name)
    tape = graph_tapes(model).M
    referee = pin.buildModelFromUrdf(str(models_dir() / name))
    data = referee.createData()
    q, _ = sample_states(model, 3, seed=31)
    rows, cols = np.triu_indices(model.n)
    rng = np.random.default_rng(32)
    for centre in q:
        lo, hi = centre - 0.8, centre + 0.8
        enclosure = tape.enclose(lo[None], hi[None]).value
        samples = rng.uniform(lo, hi, size=(400, model.n))
        values = np.empty((len(samples), len(rows)))
        for k, x in enumerate(samples):
            Mp = pin.crba(referee, data, x)
            values[k] = (np.triu(Mp) + np.triu(Mp, 1).T)[rows, cols]
        slack = 1e-12 * np.abs(values).max()
        assert _inside(enclosure[0][0], enclosure[1][0], values, slack)
        spread = (values.max(axis=0) - values.min(axis=0)).max()
        assert (enclosure[1][0] - enclosure[0][0]).max() <= 12.0 * spread
