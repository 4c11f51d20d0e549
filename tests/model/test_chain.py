"""Dynamics graphs of the bundled URDF robots against Pinocchio (the referee).

Tolerance: M, C and G are sums of a few hundred products of numbers of order
one, evaluated in double precision by two different algorithms (Jacobians here,
spatial recursions in Pinocchio), so each differs from the exact value by a few
hundred ulps of the largest term: well below the 1e-12 relative error asked.
C qdot is compared with Pinocchio's RNEA with gravity switched off (the
velocity-product term itself), and separately with the difference
rnea(q, v, 0) - rnea(q, 0, 0), whose own rounding error is of the order of
eps times the gravity torque it cancels: that comparison allows 1e-12 of the
result plus 64 eps of the two torques.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from verify.model.files import load_model, models_dir
from verify.model.workspace import ModelData, sample_states

ROBOTS = ["puma560.urdf", "ur5.urdf", "panda.urdf"]
STATES = 1000
EPS = np.finfo(float).eps


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    model = load_model(request.param)
    referee = pin.buildModelFromUrdf(str(models_dir() / request.param))
    q, qd = sample_states(model, STATES, seed=13)
    return model, referee, q, qd


def test_matches_pinocchio(robot):
    model, referee, q, qd = robot
    data = ModelData(model)
    M, C, G = data.M(q), data.C(q, qd), data.G(q)
    Cqd = np.einsum("kij,kj->ki", C, qd)
    pd = referee.createData()
    still = referee.copy()
    still.gravity.linear[:] = 0.0
    sd = still.createData()
    zero = np.zeros(model.n)
    worst = dict.fromkeys(("M", "C", "G", "Cqd", "Cqd_difference"), 0.0)
    for k in range(STATES):
        Mp = pin.crba(referee, pd, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        Cp = pin.computeCoriolisMatrix(referee, pd, q[k], qd[k])
        Gp = pin.computeGeneralizedGravity(referee, pd, q[k])
        worst["M"] = max(worst["M"], _relative(M[k], Mp))
        worst["C"] = max(worst["C"], _relative(C[k], Cp))
        worst["G"] = max(worst["G"], _relative(G[k], Gp))
        worst["Cqd"] = max(worst["Cqd"], _relative(Cqd[k], pin.rnea(still, sd, q[k], qd[k], zero)))
        moving = pin.rnea(referee, pd, q[k], qd[k], zero).copy()
        resting = pin.rnea(referee, pd, q[k], zero, zero).copy()
        reference = moving - resting
        allowed = 1e-12 * np.linalg.norm(reference) + 64 * EPS * (
            np.linalg.norm(moving) + np.linalg.norm(resting)
        )
        assert np.linalg.norm(Cqd[k] - reference) <= allowed
    assert max(worst.values()) <= 1e-12, worst


def test_inertia_positive_at_samples(robot):
    model, _, q, _ = robot
    assert np.linalg.eigvalsh(ModelData(model).M(q))[:, 0].min() > 0


def _pinocchio_from_links(model):
    """A Pinocchio model of a DH link model (``T_i = Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha)``)."""
    values = {sp.Symbol(k, real=True): v for k, v in ModelData(model).parameters.items()}

    def num(expr) -> float:
        return float(sp.sympify(expr).xreplace(values))

    robot = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for link in model.links:
        joint = robot.addJoint(parent, pin.JointModelRZ(), placement, f"j{parent + 1}")
        alpha = num(link.alpha)
        constant = pin.SE3(pin.utils.rotate("z", num(link.offset)), np.zeros(3)) * pin.SE3(
            pin.utils.rotate("x", alpha), np.array([num(link.a), 0.0, num(link.d)])
        )
        inertia = np.array(sp.Matrix(link.inertia).xreplace(values), dtype=float)
        com = np.array([num(c) for c in link.com])
        body = constant.act(pin.Inertia(num(link.mass), com, inertia))
        robot.appendBodyToJoint(joint, body, pin.SE3.Identity())
        parent, placement = joint, constant
    return robot


@pytest.mark.parametrize(
    ("name", "gravity"), [("planar2-links", (0, -9.81, 0)), ("scara2", (0, 0, -9.81))]
)
def test_link_models_match_pinocchio(name, gravity):
    """The closed forms of the bundled DH link models (sympy, exact) against Pinocchio."""
    model = load_model(name)
    referee = _pinocchio_from_links(model)
    referee.gravity.linear[:] = gravity
    data = referee.createData()
    ours = ModelData(model)
    q, qd = sample_states(model, STATES, seed=17)
    M, C, G = ours.M(q), ours.C(q, qd), ours.G(q)
    worst = dict.fromkeys(("M", "C", "G"), 0.0)
    for k in range(STATES):
        Mp = pin.crba(referee, data, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        worst["M"] = max(worst["M"], _relative(M[k], Mp))
        worst["C"] = max(
            worst["C"], _relative(C[k], pin.computeCoriolisMatrix(referee, data, q[k], qd[k]))
        )
        Gp = pin.computeGeneralizedGravity(referee, data, q[k])
        if np.linalg.norm(Gp) > 0:
            worst["G"] = max(worst["G"], _relative(G[k], Gp))
        else:
            assert np.all(G[k] == 0)
    assert max(worst.values()) <= 1e-12, worst


def test_inverse_dynamics_matches_rnea(robot):
    """The O(n) Newton-Euler pass of the graph: M qdd + C qd + G against Pinocchio's rnea."""
    import casadi as ca

    model, referee, q, qd = robot
    graph = model.dynamics
    qdd = ca.SX.sym("qdd", model.n)
    tau = ca.substitute(graph.inverse_dynamics(graph.qd, qdd), graph.data, ca.DM(graph.data_floats))
    function = ca.Function("tau", [graph.q, graph.qd, qdd], [tau])
    data = referee.createData()
    accelerations = np.random.default_rng(23).uniform(-5, 5, size=q.shape)
    for k in range(0, STATES, 10):
        ours = np.array(function(q[k], qd[k], accelerations[k])).ravel()
        theirs = pin.rnea(referee, data, q[k], qd[k], accelerations[k])
        assert _relative(ours, theirs) <= 1e-12


def test_each_entry_of_M_reads_only_the_joints_beyond_it(robot):
    """The body-frame recursion: ``M_ij`` reads ``q_k`` only for ``k > min(i, j)``.

    Moving joints up to ``min(i, j)`` moves both joints' axes and everything
    beyond them rigidly, so the true ``M_ij`` does not depend on them; the graph
    must not read them either (a base-coordinate graph reads every joint in
    every entry, which the interval tapes pay for by wrapping).
    """
    import casadi as ca

    model = robot[0]
    graph, n = model.dynamics, model.n
    for i in range(n):
        for j in range(i + 1):
            read = [k for k in range(n) if ca.depends_on(graph.M[i, j], graph.q[k])]
            assert all(k > j for k in read), (i, j, read)


@pytest.mark.parametrize("name", ["ur5.urdf", "puma560.urdf"])
def test_a_body_symmetric_about_its_axis_leaves_M_free_of_its_joint(name):
    """The UR5's and the PUMA's last bodies are symmetric about joint 6.

    (Equal inertias across the axis, centre on it.)  Their double-angle
    rotation then reads no ``q6`` in the graph, and the referee agrees that
    turning joint 6 leaves M unchanged.
    """
    import casadi as ca

    model = load_model(name)
    graph, last = model.dynamics, model.n - 1
    assert not ca.depends_on(graph.M, graph.q[last])
    assert ca.depends_on(graph.M, graph.q[last - 1])
    referee = pin.buildModelFromUrdf(str(models_dir() / name))
    data = referee.createData()
    q, _ = sample_states(model, 20, seed=41)
    for x in q:
        turned = x.copy()
        turned[last] += 1.0
        a = pin.crba(referee, data, x).copy()
        b = pin.crba(referee, data, turned).copy()
        assert np.allclose(a, b, rtol=0, atol=1e-12 * np.abs(a).max())
