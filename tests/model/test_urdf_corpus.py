"""Published URDF files as robots ship them (tests/data/urdf, see its README), one by one.

Each file is either accepted and matched against Pinocchio's fixed-base model
of the same file at seeded random states (M, C, G and C qdot, relative error
at most 1e-12), or refused in one line naming the element and the overlay key
that fixes it; with that overlay it loads and matches Pinocchio's reduced
model (``buildReducedModel``) with the same joints locked at the same values.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from verify.errors import InputError
from verify.model.files import load_model
from verify.model.workspace import ModelData, sample_states

CORPUS = Path(__file__).parents[1] / "data" / "urdf"
STATES = 200
TOLERANCE = 1e-12

ACCEPTED = [
    "ur3_robot",
    "ur5_robot",
    "ur10_robot",
    "kinova",
    "xarm7",
    "z1",
    "so100",
    "so101",
    "kuka_iiwa",
    "double_pendulum_continuous",
    "finger_edu",
]

# file: (the field refused, the overlay key the line names)
REFUSED = {
    "panda": ("link[panda_hand]", "lock = { panda_finger_joint1 = 0, panda_finger_joint2 = 0 }"),
    "pybullet_panda": (
        "link[panda_hand]",
        "lock = { panda_finger_joint1 = 0, panda_finger_joint2 = 0 }",
    ),
    "talos_left_arm": (
        "joint[gripper_left_inner_double_joint].mimic",
        "lock = { gripper_left_joint = 0 }",
    ),
    "xarm6_robot": ("link[link2].inertial.inertia", 'repair_inertia = "nearest"'),
    "double_pendulum": ("joint[joint1].limit", "[joints.joint1] lower = ..., upper = ..."),
    "baxter": ("link[torso]", "lock = { head_pan = 0, left_s0 = 0,"),
    "go1": ("link[trunk]", "lock = { FL_hip_joint = 0,"),
    "solo12": ("link[base_link]", "lock = { FR_HAA = 0,"),
}

# file: (the overlay's lines, the joints it locks with their values)
OVERLAYS = {
    "panda": (
        "lock = { panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }",
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    ),
    "pybullet_panda": (
        "lock = { panda_finger_joint1 = 0.01, panda_finger_joint2 = 0.03 }",
        {"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.03},
    ),
    "talos_left_arm": ("lock = { gripper_left_joint = 0 }", {"gripper_left_joint": 0.0}),
    "double_pendulum": (
        "[joints.joint1]\nlower = -3.14\nupper = 3.14\n"
        "[joints.joint2]\nlower = -3.14\nupper = 3.14",
        {},
    ),
}


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _agreement(model, referee: pin.Model) -> dict[str, float]:
    """Worst relative differences of M, C, G and C qdot from Pinocchio's at seeded states."""
    names = [j.name for j in model.dynamics.chain.joints]
    assert sorted(names) == sorted(referee.names[1:])
    q, qd = sample_states(model, STATES, seed=26)
    data = ModelData(model)
    M, C, G = data.M(q), data.C(q, qd), data.G(q)
    Cqd = np.einsum("kij,kj->ki", C, qd)
    pd = referee.createData()
    still = referee.copy()
    still.gravity.linear[:] = 0.0
    sd = still.createData()
    # our joint k is Pinocchio's velocity index order[k]; a continuous joint is (cos, sin)
    order = [referee.joints[referee.getJointId(n)].idx_v for n in names]
    worst = dict.fromkeys(("M", "C", "G", "Cqd"), 0.0)
    for k in range(STATES):
        qp = np.zeros(referee.nq)
        vp = np.zeros(referee.nv)
        for i, name in enumerate(names):
            joint = referee.joints[referee.getJointId(name)]
            if joint.nq == 2:
                qp[joint.idx_q : joint.idx_q + 2] = np.cos(q[k, i]), np.sin(q[k, i])
            else:
                qp[joint.idx_q] = q[k, i]
            vp[joint.idx_v] = qd[k, i]
        Mp = pin.crba(referee, pd, qp)
        Mp = (np.triu(Mp) + np.triu(Mp, 1).T)[np.ix_(order, order)]
        Cp = pin.computeCoriolisMatrix(referee, pd, qp, vp)[np.ix_(order, order)]
        Gp = pin.computeGeneralizedGravity(referee, pd, qp)[order]
        Cqdp = pin.rnea(still, sd, qp, vp, np.zeros(referee.nv))[order]
        worst["M"] = max(worst["M"], _relative(M[k], Mp))
        worst["C"] = max(worst["C"], _relative(C[k], Cp))
        worst["G"] = max(worst["G"], _relative(G[k], Gp))
        worst["Cqd"] = max(worst["Cqd"], _relative(Cqd[k], Cqdp))
    return worst


def _reduced(path: Path, locked: dict[str, float]) -> pin.Model:
    full = pin.buildModelFromUrdf(str(path))
    if not locked:
        return full
    reference = pin.neutral(full)
    ids = []
    for name, value in locked.items():
        jid = full.getJointId(name)
        reference[full.joints[jid].idx_q] = value
        ids.append(jid)
    return pin.buildReducedModel(full, ids, reference)


def _overlay(tmp_path: Path, name: str, lines: str) -> Path:
    overlay = tmp_path / f"{name}.toml"
    overlay.write_text(
        f'{lines}\n\n[model]\nform = "urdf"\nfile = "{CORPUS / f"{name}.urdf"}"\n'
        if lines.startswith("lock") or lines.startswith("repair")
        else f'[model]\nform = "urdf"\nfile = "{CORPUS / f"{name}.urdf"}"\n\n{lines}\n'
    )
    return overlay


def test_corpus_is_the_nineteen_files():
    files = {p.stem for p in CORPUS.glob("*.urdf")}
    assert files == set(ACCEPTED) | set(REFUSED)
    assert len(files) == 19


@pytest.mark.parametrize("name", ACCEPTED)
def test_accepted_as_shipped_and_matches_pinocchio(name):
    path = CORPUS / f"{name}.urdf"
    model = load_model(path)
    worst = _agreement(model, pin.buildModelFromUrdf(str(path)))
    assert max(worst.values()) <= TOLERANCE, worst


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_as_shipped_naming_the_overlay_key(name):
    field, key = REFUSED[name]
    with pytest.raises(InputError) as info:
        load_model(CORPUS / f"{name}.urdf")
    assert info.value.field == field
    assert key in str(info.value)
    assert "\n" not in str(info.value) and not info.value.reason.endswith("...")  # not cut


@pytest.mark.parametrize("name", sorted(OVERLAYS))
def test_with_the_overlay_matches_pinocchio_reduced(tmp_path, name):
    lines, locked = OVERLAYS[name]
    model = load_model(_overlay(tmp_path, name, lines))
    worst = _agreement(model, _reduced(CORPUS / f"{name}.urdf", locked))
    assert max(worst.values()) <= TOLERANCE, worst
    for joint in locked:
        assert any(note.startswith(f"joint {joint} locked at") for note in model.notes)


@pytest.mark.parametrize("name", ["baxter", "go1", "solo12", "panda", "talos_left_arm"])
def test_the_lock_the_refusal_names_fixes_it(tmp_path, name):
    """The refusal's own example, pasted into an overlay, loads (a tree becomes one limb)."""
    with pytest.raises(InputError) as info:
        load_model(CORPUS / f"{name}.urdf")
    lock = "lock = {" + info.value.reason.split("lock = {", 1)[1]
    pairs = lock.removeprefix("lock = {").removesuffix("}").split(",")
    locked = {k.strip(): float(v) for k, v in (p.split("=") for p in pairs)}
    model = load_model(_overlay(tmp_path, name, lock))
    worst = _agreement(model, _reduced(CORPUS / f"{name}.urdf", locked))
    assert max(worst.values()) <= TOLERANCE, worst


def test_xarm6_repaired_inertias_are_the_nearest_and_changed_inputs(tmp_path):
    """The repair raises the two smaller moments by half the deficit, axes kept (link2, link3)."""
    path = CORPUS / "xarm6_robot.urdf"
    model = load_model(_overlay(tmp_path, "xarm6_robot", 'repair_inertia = "nearest"'))
    changes = [n for n in model.notes if n.startswith("changed input: ")]
    assert [c.split(":")[2].strip() for c in changes] == ["link link2", "link link3"]
    referee = pin.buildModelFromUrdf(str(path))
    for k in (1, 2):  # joint2 carries link2, joint3 link3
        jid = referee.getJointId(f"joint{k + 1}")
        before = np.linalg.eigh(referee.inertias[jid].inertia)
        body = model.dynamics.chain.joints[k].body
        m = float(body.mass)
        h = np.array([float(v) for v in body.first_moment])
        com = np.array(body.inertia, dtype=float) - (h @ h * np.eye(3) - np.outer(h, h)) / m
        after = np.linalg.eigh(com)
        a, b, c = before.eigenvalues
        deficit = c - a - b
        assert deficit > 0
        assert np.allclose(after.eigenvalues, [a + deficit / 2, b + deficit / 2, c], rtol=1e-9)
        assert np.allclose(np.abs(after.eigenvectors.T @ before.eigenvectors), np.eye(3), atol=1e-9)
        referee.inertias[jid] = pin.Inertia(m, h / m, com)
    # every other link as in the file: Pinocchio with the two tensors replaced agrees
    worst = _agreement(model, referee)
    assert max(worst.values()) <= TOLERANCE, worst


def test_refusal_is_one_line_exit_2(capsys):
    from verify.cli import main

    assert main(["show", str(CORPUS / "panda.urdf")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lock = { panda_finger_joint1 = 0" in err


def test_show_reports_the_changed_input(tmp_path, capsys):
    from verify.cli import main

    overlay = _overlay(tmp_path, "xarm6_robot", 'repair_inertia = "nearest"')
    assert main(["show", str(overlay)]) == 0
    out = capsys.readouterr().out
    assert 'note: changed input: repair_inertia = "nearest": link link2: principal moments' in out
