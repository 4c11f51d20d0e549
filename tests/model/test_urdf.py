"""Reading URDF files and overlays: hostile XML, refusals, overlays against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from verify.cli import main
from verify.errors import InputError
from verify.model.files import load_model, models_dir
from verify.model.workspace import ModelData, sample_states

LINK = """<link name="{name}"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="{mass}"/>
<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial></link>"""
JOINT = """<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
<origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"""


def _link(name, mass=1.0, ixx=0.1, iyy=0.1, izz=0.1):
    return LINK.format(name=name, mass=mass, ixx=ixx, iyy=iyy, izz=izz)


def _joint(name, parent, child, kind="revolute"):
    return JOINT.format(name=name, parent=parent, child=child, kind=kind)


def _write(tmp_path, body: str, name: str = "robot.urdf"):
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="r">{body}</robot>\n')
    return path


def _two_link(**second) -> str:
    return (
        '<link name="base"/>'
        + _joint("j1", "base", "a")
        + _link("a")
        + _joint("j2", "a", "b")
        + _link("b", **second)
    )


def test_billion_laughs_and_external_entity_exit_2(tmp_path, capsys):
    entities = '<!ENTITY a "aaaaaaaaaa">' + "".join(
        f'<!ENTITY {c} "{("&" + p + ";") * 10}">'
        for p, c in zip("abcdefgh", "bcdefghi", strict=False)
    )
    laughs = tmp_path / "laughs.urdf"
    laughs.write_text(f'<?xml version="1.0"?><!DOCTYPE r [{entities}]><robot name="&i;"/>')
    secret = tmp_path / "secret.txt"
    secret.write_text("secret")
    external = tmp_path / "external.urdf"
    external.write_text(
        f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file://{secret}">]>'
        '<robot name="&x;"/>'
    )
    for path in (laughs, external):
        assert main(["show", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "DOCTYPE" in err and "secret" not in err


@pytest.mark.parametrize(
    ("second", "reason"),
    [
        ({"mass": -1.0}, "mass -1.0 is not positive"),
        ({"ixx": -0.1}, "not positive semidefinite"),
        ({"ixx": 0.01, "iyy": 0.01, "izz": 0.1}, "triangle inequality"),
    ],
)
def test_non_physical_inertia_refused(tmp_path, second, reason):
    path = _write(tmp_path, _two_link(**second))
    with pytest.raises(InputError, match=reason) as info:
        load_model(path)
    assert info.value.field.startswith("link[b]")


def test_tabulated_puma_link3_is_non_physical():
    with pytest.raises(InputError, match="triangle") as info:
        load_model(models_dir() / "refused" / "puma560-akb.urdf")
    assert info.value.field == "link[link3].inertial.inertia"


def test_non_serial_tree_refused(tmp_path):
    body = _two_link() + _joint("j3", "a", "c") + _link("c")
    with pytest.raises(InputError, match="moving side branches beside the chain") as info:
        load_model(_write(tmp_path, body))
    assert info.value.field == "link[a]"
    assert "lock = { j2 = 0, j3 = 0 }" in str(info.value)


def test_missing_inertial_of_moving_link_refused(tmp_path):
    body = '<link name="base"/>' + _joint("j1", "base", "a") + '<link name="a"/>'
    with pytest.raises(InputError, match="missing") as info:
        load_model(_write(tmp_path, body))
    assert info.value.field == "link[a].inertial"


def test_unsupported_joint_refused(tmp_path):
    body = _two_link().replace('name="j2" type="revolute"', 'name="j2" type="floating"')
    with pytest.raises(InputError, match="'floating' joints are not supported"):
        load_model(_write(tmp_path, body))


def test_fixed_links_lumped_continuous_and_prismatic(tmp_path):
    """A chain with fixed, continuous and prismatic joints agrees with Pinocchio's reading."""
    body = (
        '<link name="base"/>'
        + _joint("j1", "base", "a", "continuous")
        + _link("a")
        + _joint("f", "a", "lump", "fixed")
        + _link("lump", mass=0.5, ixx=0.02, iyy=0.03, izz=0.04)
        + _joint("j2", "lump", "b", "prismatic")
        + _link("b", mass=2.0)
    )
    path = _write(tmp_path, body)
    model = load_model(path)
    assert [j.kind for j in model.joints] == ["revolute", "prismatic"]
    assert (model.joints[0].lower, model.joints[0].upper) == (-np.pi, np.pi)
    assert any("lumped" in note for note in model.notes)
    referee = pin.buildModelFromUrdf(str(path))
    data = referee.createData()
    q, _qd = sample_states(model, 50, seed=3)
    ours = ModelData(model)
    for k in range(50):
        # Pinocchio parametrises a continuous joint by (cos, sin)
        qp = np.array([np.cos(q[k, 0]), np.sin(q[k, 0]), q[k, 1]])
        Mp = pin.crba(referee, data, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.allclose(ours.M(q[k]), Mp, rtol=1e-12, atol=1e-14)
        assert np.allclose(ours.G(q[k]), pin.computeGeneralizedGravity(referee, data, qp), 1e-12)


def test_overlay_payload_scale_armature_ranges(tmp_path):
    overlay = tmp_path / "ur5-payload.toml"
    overlay.write_text(
        f"""[model]
form = "urdf"
file = "{models_dir() / "ur5.urdf"}"
name = "ur5-payload"

[joints.joint3]
lower = -2.0
upper = 2.0
armature = 0.25

[payload]
link = "tool"
mass = [0, 5]
nominal = 2
com = [0, 0, 0.05]

[links.link2]
mass = [0.9, 1.1]
"""
    )
    model = load_model(overlay)
    names = [p.name for p in model.parameters]
    assert names == ["s_link2", "m_payload"]
    assert (model.joints[2].lower, model.joints[2].upper) == (-2.0, 2.0)
    # the same robot in Pinocchio: payload 2 kg at the tool frame's (0, 0, 0.05), armature
    referee = pin.buildModelFromUrdf(str(models_dir() / "ur5.urdf"))
    tool = referee.frames[referee.getFrameId("tool")]
    payload = pin.Inertia(2.0, np.array([0.0, 0.0, 0.05]), np.zeros((3, 3)))
    referee.inertias[tool.parentJoint] += tool.placement.act(payload)
    referee.armature[2] = 0.25
    data = referee.createData()
    ours = ModelData(model)
    q, _qd = sample_states(model, 100, seed=5)
    for k in range(100):
        Mp = pin.crba(referee, data, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.linalg.norm(ours.M(q[k]) - Mp) <= 1e-12 * np.linalg.norm(Mp)
        Gp = pin.computeGeneralizedGravity(referee, data, q[k])
        assert np.linalg.norm(ours.G(q[k]) - Gp) <= 1e-12 * np.linalg.norm(Gp)
    heavier = ModelData(model, {"s_link2": 1.1, "m_payload": 5.0})
    assert np.linalg.norm(heavier.G(q[0])) > np.linalg.norm(ours.G(q[0]))


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('[model]\nform = "urdf"\nfile = "ur5.urdf"\n[joints.nope]\nlower = 0\n', "joints.nope"),
        ('[model]\nform = "urdf"\nfile = "ur5.urdf"\n[payload]\nlink = "x"\nmass = 1\n', "links.x"),
        (
            '[model]\nform = "urdf"\nfile = "ur5.urdf"\n[payload]\nlink = "tool"\nmass = [2, 1]\n',
            "payload.mass",
        ),
    ],
)
def test_overlay_errors_name_the_field(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_model(path)
    assert info.value.field == field


def test_dynamics_command_json(capsys):
    import json

    assert (
        main(
            [
                "dynamics",
                "ur5.urdf",
                "--q",
                "0.1,0.2,0.3,0.4,0.5,0.6",
                "--qd",
                "1,0,0,0,0,1",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"model", "q", "qd", "M", "C", "G", "Cqd"}
    C, qd = np.array(out["C"]), np.array(out["qd"])
    assert np.allclose(C @ qd, out["Cqd"], rtol=0, atol=1e-15)
    assert main(["dynamics", "ur5.urdf", "--q", "1,2"]) == 2


def test_bounds_of_urdf_model_stopped_by_budget_say_so(capsys):
    """A branch and bound on the graph tapes cut short by its budget is flagged, not hidden."""
    import json

    assert main(["bounds", "ur5.urdf", "--json", "--budget", "1", "--only", "beta2,l_g"]) == 0
    constants = json.loads(capsys.readouterr().out)["constants"]
    assert set(constants) == {"beta2", "l_g"}
    for c in constants.values():
        assert c["stopped_by"] == "budget" and "graph tapes" in c["method"]
        assert c["gap"] > 1e-3 and c["boxes"] >= 1
        assert c["lower"] <= c["estimate"] <= c["upper"] < float("inf")


def test_tayebi_on_the_panda_decides(shared_cache):
    from verify.case import load_case
    from verify.check import check_case

    # no rotor inertias in panda.urdf, yet the articulated-body pivots certify a positive
    # beta1 (verify.bounds.inertia) and M > 0 holds by structure: P1 holds at any budget;
    # at one box, the constants the report layout and check table tests certify too
    with shared_cache():
        report = check_case(load_case("tayebi-thm2-panda"), budget=1)
    assert [t.verdict for t in report.theorems] == ["holds"]
    (p1,) = [a for a in report.theorems[0].assumptions if a.id == "P1"]
    assert p1.verdict == "holds" and "by structure" in p1.detail


def test_properties_of_urdf_models_hold_by_construction():
    from verify.properties import PROPERTY_IDS, check_properties

    report = check_properties(load_model("puma560-6"), samples=200)
    assert set(report.properties) == set(PROPERTY_IDS)
    for pid, result in report.properties.items():
        assert result.holds is True
        sampled = pid == "inertia_positive_definite_sampled"
        assert sampled or result.detail.startswith("holds by construction")


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('<mass value="1.0"/>', '<mass value="nan"/>', "link[a].inertial"),
        ('xyz="0 0 0.3"', 'xyz="0 0 inf"', "joint[j1]"),
        ('xyz="0 0 0.3"', 'xyz="0 0 abc"', "xml"),
        ('<parent link="a"/>', '<parent link="nowhere"/>', "joint[j2]"),
        ('<limit lower="-1" upper="1" effort="1" velocity="1"/>', "", "joint[j1].limit"),
    ],
)
def test_malformed_urdf_one_line_exit_2(tmp_path, capsys, old, new, field):
    path = _write(tmp_path, _two_link().replace(old, new, 1))
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f": {field}: " in err


def test_massless_frames_point_masses_and_rods_are_lumped(tmp_path):
    """Frames of mass 0 (root, tool), a point mass fixed to a link and a thin rod all load."""
    rod = _link("b", mass=1.0, ixx=0.1, iyy=0.1, izz=0.0)  # a rod along z: PSD, triangle holds
    body = (
        _link("base", mass=0.0, ixx=0.0, iyy=0.0, izz=0.0)
        + _joint("j1", "base", "a")
        + _link("a")
        + _joint("sensor_joint", "a", "sensor", "fixed")
        + _link("sensor", mass=0.1, ixx=0.0, iyy=0.0, izz=0.0)
        + _joint("frame_joint", "a", "frame", "fixed")
        + _link("frame", mass=0.0, ixx=0.0, iyy=0.0, izz=0.0)
        + _joint("j2", "a", "b")
        + rod
        + _joint("tool_joint", "b", "tool", "fixed")
        + '<link name="tool"/>'
    )
    path = _write(tmp_path, body)
    model = load_model(path)
    assert "link base is fixed to the base: it does not enter M, C, G" in model.notes
    assert "link sensor lumped into a (fixed joint)" in model.notes
    referee = pin.buildModelFromUrdf(str(path))
    data = referee.createData()
    q, _qd = sample_states(model, 20, seed=4)
    for k in range(20):
        Mp = pin.crba(referee, data, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.linalg.norm(ModelData(model).M(q[k]) - Mp) <= 1e-12 * np.linalg.norm(Mp)


def test_massless_moving_link_refused(tmp_path):
    path = _write(tmp_path, _two_link(mass=0.0, ixx=0.0, iyy=0.0, izz=0.0))
    with pytest.raises(InputError, match=r"mass 0\.0 of link b is not positive") as info:
        load_model(path)
    assert info.value.field == "link[b].inertial.mass"


def test_lumped_body_checked_not_its_parts(tmp_path):
    """A link violating the triangle inequality is fine once lumped with a physical one."""
    body = _two_link(ixx=0.01, iyy=0.01, izz=0.015) + _joint("f", "b", "c", "fixed")
    body += _link("c", mass=1.0, ixx=0.1, iyy=0.1, izz=0.1)
    load_model(_write(tmp_path, body))


def test_triangle_violation_names_the_repair_and_the_repair_is_a_changed_input(tmp_path):
    path = _write(tmp_path, _two_link(ixx=0.01, iyy=0.01, izz=0.1))
    with pytest.raises(InputError, match='repair_inertia = "nearest"') as info:
        load_model(path)
    assert "principal moments 0.01, 0.01, 0.1 kg m^2 (a + b - c = -0.08)" in str(info.value)
    overlay = tmp_path / "repaired.toml"
    overlay.write_text(f'repair_inertia = "nearest"\n[model]\nform = "urdf"\nfile = "{path}"\n')
    model = load_model(overlay)
    (change,) = [n for n in model.notes if n.startswith("changed input: ")]
    assert "0.01, 0.01, 0.1 raised to 0.05, 0.05, 0.1" in change
    overlay.write_text(f'repair_inertia = "scale"\n[model]\nform = "urdf"\nfile = "{path}"\n')
    with pytest.raises(InputError) as info:
        load_model(overlay)
    assert info.value.field == "repair_inertia"


def test_mimic_joint_refused_with_the_lock(tmp_path):
    mimic = '<mimic joint="j1" multiplier="2" offset="0.1"/></joint>'
    second = _joint("j2", "a", "b").replace("</joint>", mimic)
    path = _write(tmp_path, _two_link().replace(_joint("j2", "a", "b"), second))
    with pytest.raises(InputError, match=r"mimics j1 \(q = 2 q_j1 \+ 0.1\)") as info:
        load_model(path)
    assert info.value.field == "joint[j2].mimic"
    assert "lock = { j1 = 0, j2 = 0 }" in str(info.value)


@pytest.mark.parametrize(
    ("lock", "field", "reason"),
    [
        ("lock = { nope = 0 }", "lock.nope", "no such joint"),
        ("lock = { j2 = 2 }", "lock.j2", "outside the joint's range"),
        ('lock = { j2 = "x" }', "lock.j2", None),
    ],
)
def test_lock_errors_name_the_key(tmp_path, lock, field, reason):
    path = _write(tmp_path, _two_link())
    overlay = tmp_path / "locked.toml"
    overlay.write_text(f'{lock}\n[model]\nform = "urdf"\nfile = "{path}"\n')
    with pytest.raises(InputError, match=reason) as info:
        load_model(overlay)
    assert info.value.field == field


def test_locked_revolute_joint_matches_pinocchio_reduced(tmp_path):
    """A revolute joint locked at a nonzero angle: its cosine and sine are exact data."""
    body = _two_link() + _joint("j3", "b", "c") + _link("c", mass=0.5, ixx=0.02)
    path = _write(tmp_path, body)
    overlay = tmp_path / "locked.toml"
    overlay.write_text(f'lock = {{ j2 = 0.7 }}\n[model]\nform = "urdf"\nfile = "{path}"\n')
    model = load_model(overlay)
    assert [j.name for j in model.joints] == ["j1", "j3"]
    full = pin.buildModelFromUrdf(str(path))
    reference = pin.neutral(full)
    reference[1] = 0.7
    referee = pin.buildReducedModel(full, [full.getJointId("j2")], reference)
    data = referee.createData()
    q, _qd = sample_states(model, 20, seed=6)
    for k in range(20):
        Mp = pin.crba(referee, data, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.linalg.norm(ModelData(model).M(q[k]) - Mp) <= 1e-12 * np.linalg.norm(Mp)
        Gp = pin.computeGeneralizedGravity(referee, data, q[k])
        assert np.linalg.norm(ModelData(model).G(q[k]) - Gp) <= 1e-12 * np.linalg.norm(Gp)


def test_revolute_range_zero_names_the_overlay_key(tmp_path):
    path = _write(tmp_path, _two_link().replace('lower="-1" upper="1"', 'lower="0" upper="0"'))
    with pytest.raises(InputError, match=r"give the range as \[joints.j1\] lower") as info:
        load_model(path)
    assert info.value.field == "joint[j1].limit"
    overlay = tmp_path / "ranged.toml"
    overlay.write_text(
        f'[model]\nform = "urdf"\nfile = "{path}"\n'
        "[joints.j1]\nlower = -2\nupper = 2\n[joints.j2]\nlower = -1.5\nupper = 1.5\n"
    )
    model = load_model(overlay)
    assert [(j.lower, j.upper) for j in model.joints] == [(-2.0, 2.0), (-1.5, 1.5)]
