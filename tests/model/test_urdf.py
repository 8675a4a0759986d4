"""The PHANToM URDF: loads in both parsers, is physically consistent, agrees with yourdfpy."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from phantom_ctrl.model import load_phantom
from phantom_ctrl.model.coupling import parse_coupling
from phantom_ctrl.model.loading import PHANTOM_URDF

TREE_JOINTS = ("yaw", "shoulder", "elbow", "drive3", "parallel")


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(PHANTOM_URDF), load_meshes=False)


@pytest.fixture(scope="module")
def phantom():
    return load_phantom()


def test_both_parsers_accept_the_coupling_element(urdf):
    model = pin.buildModelFromUrdf(str(PHANTOM_URDF))
    assert sorted(model.names[1:]) == sorted(TREE_JOINTS)
    assert tuple(urdf.actuated_joint_names) == TREE_JOINTS
    root = ET.parse(PHANTOM_URDF).getroot()
    assert root.find("phantom_ctrl_coupling") is not None


def test_links_are_physically_consistent(urdf):
    with_inertia = {n: link for n, link in urdf.link_map.items() if link.inertial is not None}
    assert set(with_inertia) == {"turret", "upper_arm_be", "a_forearm", "drive_df", "link_c"}
    for name, link in with_inertia.items():
        inertia = link.inertial.inertia
        eig = np.linalg.eigvalsh(inertia)
        assert link.inertial.mass > 0, name
        assert np.allclose(inertia, inertia.T) and eig.min() > 0, name
        a, b, c = eig
        assert a + b >= c and a + c >= b and b + c >= a, f"{name} breaks the triangle inequality"


def test_armature_is_what_the_element_declares(phantom):
    spec = parse_coupling(PHANTOM_URDF)
    assert spec.armature == {"shoulder": 4.5e-5, "drive3": 2.4e-5}
    model = phantom.pin_model
    for name in TREE_JOINTS:
        expected = spec.armature.get(name, 0.0)
        assert model.armature[model.joints[model.getJointId(name)].idx_v] == expected
    # the removed iyy exceeds the triangle-inequality excess of §3 (4.39e-5, 2.35e-5)
    assert spec.armature["shoulder"] >= 4.39e-5 and spec.armature["drive3"] >= 2.35e-5


def test_coupling_rows_placed_by_name(phantom):
    spec = parse_coupling(PHANTOM_URDF)
    model = phantom.pin_model
    for name, row in spec.rows.items():
        idx = model.joints[model.getJointId(name)].idx_v
        np.testing.assert_array_equal(phantom.G[idx], row)


def test_device_frame_axes(phantom):
    model = phantom.pin_model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    R = data.oMf[model.getFrameId("device")].rotation
    # columns: x = base Y (user's right), y = base Z (up), z = base X (toward the user)
    np.testing.assert_allclose(R, np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0.0]]), atol=1e-15)


def test_yourdfpy_forward_kinematics_matches_pinocchio(urdf, phantom):
    model = phantom.pin_model
    data = model.createData()
    fid = model.getFrameId("ee")
    rng = np.random.default_rng(5)
    for theta in rng.uniform(phantom.q_lower, phantom.q_upper, (20, 3)):
        q_tree = phantom.G @ theta
        cfg = {n: q_tree[model.joints[model.getJointId(n)].idx_v] for n in TREE_JOINTS}
        urdf.update_cfg(cfg)
        p_yourdfpy = urdf.get_transform("ee", "base_link")[:3, 3]
        pin.framesForwardKinematics(model, data, q_tree)
        np.testing.assert_allclose(p_yourdfpy, data.oMf[fid].translation, atol=1e-12)
        # and in the device frame: x = base Y, y = base Z, z = base X
        np.testing.assert_allclose(phantom.fk(theta), p_yourdfpy[[1, 2, 0]], atol=1e-12)


def test_limits_follow_the_coupling(urdf):
    limits = {n: (j.limit.lower, j.limit.upper) for n, j in urdf.joint_map.items() if j.limit}
    assert limits["elbow"] == (-0.93, 0.95)
    assert limits["parallel"] == (-0.95, 0.93)  # θ2 − θ3 is minus the elbow angle
    assert limits["drive3"] == (-0.4, 2.92)
    efforts = {n: urdf.joint_map[n].limit.effort for n in TREE_JOINTS}
    assert efforts == {"yaw": 0.38, "shoulder": 0.32, "elbow": 0.0, "drive3": 0.32, "parallel": 0.0}


def test_every_link_has_a_visual(urdf):
    for name, link in urdf.link_map.items():
        assert link.visuals, f"link {name} has no visual"


def test_a_urdf_without_ranges_is_unlimited(tmp_path):
    """lower = upper = 0 and zero effort/velocity (an omitted <limit>) mean "no limit", so a
    robot that states no range neither "diverges" at 1 rad nor saturates to zero torque."""
    from phantom_ctrl.model.loading import load_robot

    link = ('<inertial><mass value="1"/><origin xyz="0 0 -0.5"/><inertia ixx="0.01" '
            'iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>')
    limit = '<limit lower="0" upper="0" effort="0" velocity="0"/>'
    urdf = (f'<robot name="dp"><link name="base"/>'
            f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
            f'<axis xyz="0 1 0"/>{limit}</joint><link name="l1">{link}</link>'
            f'<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
            f'<origin xyz="0 0 -1"/><axis xyz="0 1 0"/>{limit}</joint><link name="l2">{link}'
            f'</link><joint name="tip" type="fixed"><parent link="l2"/><child link="ee"/>'
            f'<origin xyz="0 0 -1"/></joint><link name="ee"/></robot>')
    (tmp_path / "dp.urdf").write_text(urdf)
    robot = load_robot(tmp_path / "dp.urdf", ee_frame="ee")
    assert np.all(robot.q_lower == -np.inf) and np.all(robot.q_upper == np.inf)
    assert np.all(robot.effort_limit == np.inf) and np.all(robot.v_max == np.inf)
