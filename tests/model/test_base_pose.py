"""robot.base: the root link fixed at the origin, or a planar/floating base locked at a pose."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from pydantic import ValidationError

from phantom_ctrl.model.base_pose import BaseCfg
from phantom_ctrl.model.loading import load_robot

pytestmark = pytest.mark.filterwarnings("ignore::phantom_ctrl.errors.ModelWarning")


@pytest.fixture(scope="module")
def fixed(mobile_manipulator_urdf, urdfs):
    return load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS)


def test_a_planar_base_moves_the_task_space_and_not_the_joint_dynamics(
        mobile_manipulator_urdf, urdfs, fixed):
    pose = [1.5, -0.4, 0.7]  # [m, m, rad]
    robot = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS,
                       base={"type": "planar", "pose": pose})
    q = np.random.default_rng(0).uniform(0.1, 0.6, (4, 8))
    c, s = np.cos(pose[2]), np.sin(pose[2])
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(robot.fk(q), fixed.fk(q) @ R.T + [1.5, -0.4, 0], atol=1e-12)
    np.testing.assert_allclose(robot.jacobian(q), R @ fixed.jacobian(q), atol=1e-12)
    np.testing.assert_allclose(robot.gravity(q), fixed.gravity(q), atol=1e-10)
    np.testing.assert_allclose(robot.mass_matrix(q), fixed.mass_matrix(q), atol=1e-12)


def test_a_tilted_floating_base_is_gravity_turned_the_other_way(mobile_manipulator_urdf, urdfs,
                                                                fixed):
    pose = [0.0, 0.0, 0.2, 0.1, -0.15, 0.3]  # [m], roll, pitch, yaw [rad]
    robot = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS,
                       base=BaseCfg(type="floating", pose=pose))
    R = pin.rpy.rpyToMatrix(*pose[3:])
    turned = pin.Model(fixed.pin_model)
    turned.gravity = pin.Motion(R.T @ fixed.pin_model.gravity.linear, np.zeros(3))
    data = turned.createData()
    q = np.full(8, 0.3)
    qc = pin.neutral(turned)
    qc[:7] = q[:7]
    qc[7:9] = np.cos(q[7]), np.sin(q[7])  # the continuous wrist roll
    np.testing.assert_allclose(robot.gravity(q), pin.computeGeneralizedGravity(turned, data, qc),
                               atol=1e-10)


def test_a_robot_loaded_by_name_stands_where_its_base_is():
    pose = [0.3, -0.2, 0.8, 0.0, 0.2, 1.0]  # on a tilted stand [m, rad]
    placed, fixed = load_robot("ur5", base={"type": "floating", "pose": pose}), load_robot("ur5")
    R = pin.rpy.rpyToMatrix(*pose[3:])
    q = np.random.default_rng(1).uniform(-1, 1, (3, 6))
    np.testing.assert_allclose(placed.fk(q), fixed.fk(q) @ R.T + pose[:3], atol=1e-12)


def test_the_base_section_validates_its_pose():
    assert BaseCfg.model_validate("planar").placement().isIdentity()
    assert BaseCfg().type == "fixed"
    with pytest.raises(ValidationError, match="no pose"):
        BaseCfg(type="fixed", pose=[0.0, 0.0, 0.0])
    with pytest.raises(ValidationError, match="6 values"):
        BaseCfg(type="floating", pose=[0.0, 0.0, 0.0])
    with pytest.raises(ValidationError):
        BaseCfg(type="planar", pose=[0.0, float("nan"), 0.0])
