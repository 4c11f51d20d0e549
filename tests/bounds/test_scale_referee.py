"""Soundness at scale: certified constants of the six-joint PUMA and the Panda against Pinocchio.

The referee knows nothing of the toolkit's dynamics: it builds the robot with
Pinocchio from the same URDF file, adds the overlay's motor inertias itself
(the overlay's ``[joints.NAME] armature`` is the rotor inertia reflected to
the joint, added to ``M_ii``; Pinocchio's ``Model.armature`` is the same
quantity, read here from the TOML with ``tomllib``), and takes

* ``M`` from ``crba``, ``G`` from ``computeGeneralizedGravity``,
  ``dG/dq`` from ``computeGeneralizedGravityDerivatives``;
* ``dM/dq_j`` from ``computeRNEADerivatives`` of the gravity-free model at
  zero velocity and acceleration ``e_k``: ``rnea(q, 0, e_k) = M(q) e_k``,
  so its ``dtau/dq`` is column ``k`` of every ``dM/dq_j``;
* ``C(q, v)`` from ``computeCoriolisMatrix`` (the Christoffel form, the
  toolkit's ``C``; see tests/model/test_chain.py).

Before any estimate, the referee's M and G are compared with the toolkit's
at seeded points (1e-9 relative): a referee of a different robot (say one
without the armatures) would prove nothing.

Each constant is then estimated over the model's envelope by seeded uniform
sampling and L-BFGS-B from the best samples (scipy.optimize), unit vectors
parametrised by their unnormalised coordinates in [-1, 1]^n, like
tests/bounds/test_referee.py.  A sampled value is attained, so an estimate of
a supremum is a lower bound of it (of an infimum, an upper bound), and the
certified upper end (for ``beta1`` the lower end) must not be passed.  The
near end is asserted too: the local searches also start from the bound's
witness when it has one, so there the assertion checks with Pinocchio that
the witness attains what the toolkit says it does.

Allowance: the referee's own rounding, a few thousand operations on terms of
order 10 (entries of M up to 6 kg m^2, G up to 50 N m), then a backward-stable
eigenvalue or singular value routine: below 1e4 eps 10 = 2e-11 absolute.
``ROUNDING = 1e-9`` of ``max(|estimate|, 1)`` covers it with room.

The bounds are computed with the smallest box budget: certified intervals
contain the constants at any budget, and the suite stays within its minutes.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

from verify.bounds import Envelope, compute_constants
from verify.model.files import models_dir
from verify.model.workspace import ModelData, sample_states

NAMES = ("beta1", "beta2", "l_m", "g_m", "l_g", "k_c")
ROUNDING = 1e-9
SAMPLES = 150
STARTS = 2
STEPS = 40
BUDGET = 256  # the smallest: certified at any budget, and the suite stays short


def _referee(model) -> pin.Model:
    """Pinocchio's model of a verify URDF model, the overlay's armatures added."""
    path = model.path
    armature: dict[str, float] = {}
    if path.suffix == ".toml":
        overlay = tomllib.loads(path.read_text())
        urdf = path.parent / overlay["model"]["file"]
        for joint, table in overlay.get("joints", {}).items():
            assert set(table) <= {"armature"}, "the referee reproduces armatures only"
            armature[joint] = float(table["armature"])
    else:
        urdf = path
    if not urdf.is_file():
        urdf = models_dir() / urdf.name
    referee = pin.buildModelFromUrdf(str(urdf))
    for joint, value in armature.items():
        referee.armature[referee.joints[referee.getJointId(joint)].idx_v] = value
    return referee


class Dynamics:
    """M, dM/dq, C, G, dG/dq of a Pinocchio model (the referee of the conftest's objectives)."""

    def __init__(self, referee: pin.Model) -> None:
        self.model = referee
        self.data = referee.createData()
        self.still = referee.copy()
        self.still.gravity.linear[:] = 0.0
        self.still_data = self.still.createData()
        self.n = referee.nv

    def M(self, q):
        upper = pin.crba(self.model, self.data, q)
        return np.triu(upper) + np.triu(upper, 1).T

    def dM(self, q):
        """``dM[j]`` is ``dM/dq_j``."""
        n, zero = self.n, np.zeros(self.n)
        out = np.zeros((n, n, n))
        for k in range(n):
            dtau_dq = pin.computeRNEADerivatives(
                self.still, self.still_data, q, zero, np.eye(n)[k]
            )[0]
            out[:, :, k] = dtau_dq.T  # out[j, :, k] = d(M e_k)/dq_j
        return out

    def C(self, q, v):
        return pin.computeCoriolisMatrix(self.model, self.data, q, v).copy()

    def G(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def dG(self, q):
        return pin.computeGeneralizedGravityDerivatives(self.model, self.data, q).copy()


def _witness_start(bound, model, box, dim: int) -> np.ndarray | None:
    """The bound's witness as a search vector, or None when it has no unit vector it needs.

    A witness names only the joints the constant depends on; the others take the
    middle of their range (any value gives the same objective).
    """
    label = "v" if bound.name == "k_c" else "u"
    units = [f"{label}[{i + 1}]" for i in range(dim - model.n)]
    if not bound.witness or not all(k in bound.witness for k in units):
        return None
    joints = [bound.witness.get(str(q), float(np.mean(box[i]))) for i, q in enumerate(model.q)]
    return np.array(joints + [bound.witness[k] for k in units])


def _estimate(sign, f, lo, hi, seed, extra):
    """Best value of sign * f: seeded samples, then L-BFGS-B from the best and from ``extra``."""
    rng = np.random.default_rng(seed)
    points = lo + rng.random((SAMPLES, len(lo))) * (hi - lo)
    values = np.array([sign * f(x) for x in points])
    best = float(values.max())
    starts = list(points[np.argsort(-values)[:STARTS]]) + [np.clip(x, lo, hi) for x in extra]
    for x0 in starts:
        result = minimize(
            lambda x: -sign * f(x),
            x0,
            method="L-BFGS-B",
            bounds=list(zip(lo, hi, strict=True)),
            options={"maxiter": STEPS},
        )
        best = max(best, -float(result.fun), sign * f(x0))
    return sign * best


@pytest.fixture(scope="module", params=["puma560-6", "panda"])
def robot(request, bundled):
    model = bundled(request.param)
    return model, Dynamics(_referee(model))


def test_referee_is_the_same_robot(robot):
    model, ref = robot
    ours = ModelData(model)
    q, _ = sample_states(model, 20, seed=3)
    for k in range(len(q)):
        M = ref.M(q[k])
        assert np.linalg.norm(ours.M(q[k]) - M) <= 1e-9 * np.linalg.norm(M)
        G = ref.G(q[k])
        assert np.linalg.norm(ours.G(q[k]) - G) <= 1e-9 * np.linalg.norm(G)


def test_certified_constants_contain_the_pinocchio_estimates(robot, constant_objectives):
    model, ref = robot
    envelope = Envelope.from_model(model)
    box = np.array([envelope.joints[j.name] for j in model.joints])
    bounds = compute_constants(model, envelope, NAMES, tol=1e-2, budget=BUDGET)
    found = {}
    for seed, (name, (sign, f, dim)) in enumerate(constant_objectives(ref).items()):
        b = bounds[name]
        lo = np.concatenate([box[:, 0], -np.ones(dim - model.n)])
        hi = np.concatenate([box[:, 1], np.ones(dim - model.n)])
        start = _witness_start(b, model, box, dim)
        estimate = _estimate(sign, f, lo, hi, seed, [] if start is None else [start])
        found[name] = (b.lower, estimate, b.upper)
        slack = ROUNDING * max(abs(estimate), 1.0)
        assert b.certified, name
        assert b.lower - slack <= estimate <= b.upper + slack, (name, found[name])
    # shown with -s: the referee's estimates against the certified intervals
    print(model.name, {k: [f"{x:.6g}" for x in v] for k, v in found.items()})
