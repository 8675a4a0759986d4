"""Choosing the joints of a manufacturer's URDF: actuated, locked, mimics following leaders.

The property behind each test: the reduced model is the full model (every joint, Pinocchio
from the same file) at the locked values, seen through the actuated coordinates,
M_red(θ) = Sᵀ M_full(q(θ)) S and g_red = Sᵀ g_full with S the map from θ̇ to the full q̇.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.model.selection import Mimic, parse_mimics

VIRTUAL = ("hand_index_virtual_joint", 0.8, 0.1)  # mimics hand_index_joint: 0.8 q + 0.1 rad
# the arm_1_link CAD inertia is projected here (its warning is test_inertia's)
pytestmark = pytest.mark.filterwarnings("ignore::phantom_ctrl.errors.ModelWarning")


@pytest.fixture(scope="module")
def full(mobile_manipulator_urdf):
    """Every joint of the file, arm_1_link's inertia projected as ``inertia: project`` does."""
    model = pin.buildModelFromUrdf(mobile_manipulator_urdf)
    projected = load_robot(mobile_manipulator_urdf, inertia="project").pin_model
    j = model.getJointId("arm_1_joint")
    model.inertias[j] = projected.inertias[projected.getJointId("arm_1_joint")]
    return model


def _set(model, q, name, value):
    jm = model.joints[model.getJointId(name)]
    if jm.nq == 2:
        q[jm.idx_q:jm.idx_q + 2] = np.cos(value), np.sin(value)
    else:
        q[jm.idx_q] = value


def _full_state(full, robot, theta, values):
    """The full configuration at θ and the locked values, and S (nv_full, n)."""
    q, S = pin.neutral(full), np.zeros((full.nv, robot.nv))
    for name, value in values.items():
        _set(full, q, name, value)
    for i, name in enumerate(robot.actuated_names):
        _set(full, q, name, theta[i])
        S[full.joints[full.getJointId(name)].idx_v, i] = 1.0
    if "hand_index_joint" in robot.actuated_names:
        i = robot.actuated_names.index("hand_index_joint")
        _set(full, q, VIRTUAL[0], VIRTUAL[1] * theta[i] + VIRTUAL[2])
        S[full.joints[full.getJointId(VIRTUAL[0])].idx_v, i] = VIRTUAL[1]
    return q, S


def _assert_same_dynamics(full, robot, values, rng):
    data = full.createData()
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    for theta in rng.uniform(lo, hi, (3, robot.nv)):
        q, S = _full_state(full, robot, theta, values)
        M = pin.crba(full, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(robot.mass_matrix(theta), S.T @ M @ S, atol=1e-12)
        g = pin.computeGeneralizedGravity(full, data, q)
        np.testing.assert_allclose(robot.gravity(theta), S.T @ g, atol=1e-10)
        pin.framesForwardKinematics(full, data, q)
        x = data.oMf[full.getFrameId(robot.ee_frame)].translation
        np.testing.assert_allclose(robot.fk(theta), x, atol=1e-12)


def test_the_torso_and_arm_of_a_mobile_manipulator_are_its_joints(mobile_manipulator_urdf,
                                                                  full, urdfs):
    robot = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS, inertia="project")
    assert robot.actuated_names == urdfs.ARM_JOINTS and robot.nv == 8
    assert robot.ee_frame == "hand_grasping_frame"  # the last frame fixed to arm_7_link
    np.testing.assert_array_equal(robot.G, np.eye(8))  # tree order: torso, then the arm
    assert robot.q_upper[0] == 0.35 and np.isinf(robot.q_upper[-1])  # prismatic, continuous
    assert robot.effort_limit[0] == 2000.0  # the torso's drive [N]
    at_rest = {VIRTUAL[0]: VIRTUAL[2]}  # the hand locked at 0, its mimic at 0.8·0 + 0.1 rad
    _assert_same_dynamics(full, robot, at_rest, np.random.default_rng(0))


def test_locked_joints_keep_their_values_and_a_locked_leader_places_its_mimic(
        mobile_manipulator_urdf, full, urdfs):
    values = {"head_1_joint": 0.5, "wheel_left_joint": 2.0, "hand_index_joint": 0.6}
    robot = load_robot(mobile_manipulator_urdf, "hand_index_virtual_link",
                       joints=urdfs.ARM_JOINTS, locked=values, inertia="project")
    values = {**values, VIRTUAL[0]: VIRTUAL[1] * 0.6 + VIRTUAL[2]}
    _assert_same_dynamics(full, robot, values, np.random.default_rng(1))


def test_a_mimic_of_an_actuated_leader_moves_with_it(mobile_manipulator_urdf, full, urdfs):
    joints = (*urdfs.ARM_JOINTS, "hand_index_joint")
    robot = load_robot(mobile_manipulator_urdf, joints=joints, inertia="project")
    assert robot.nv == 9 and robot.G.shape == (10, 9)
    assert robot.ee_frame == "hand_index_virtual_link"  # now the deepest joint's
    row = robot.G[robot.pin_model.joints[robot.pin_model.getJointId(VIRTUAL[0])].idx_v]
    np.testing.assert_array_equal(row, np.eye(9)[8] * VIRTUAL[1])
    _assert_same_dynamics(full, robot, {}, np.random.default_rng(2))


def test_without_joints_every_joint_but_the_mimics_is_actuated(mobile_manipulator_urdf, full):
    robot = load_robot(mobile_manipulator_urdf, inertia="project",
                       locked={"wheel_left_joint": 0.0})
    movable = [full.names[j] for j in range(1, full.njoints)]
    assert list(robot.actuated_names) == [n for n in movable
                                          if n not in (VIRTUAL[0], "wheel_left_joint")]
    assert robot.pin_model.nv == robot.nv + 1  # the mimic follows its leader


def test_joints_in_another_order_permute_the_coordinates(mobile_manipulator_urdf, urdfs):
    tree = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS, inertia="project")
    order = urdfs.ARM_JOINTS[::-1]
    turned = load_robot(mobile_manipulator_urdf, joints=order, inertia="project")
    assert turned.actuated_names == order
    theta = np.linspace(0.1, 0.3, 8)
    np.testing.assert_allclose(turned.gravity(theta[::-1]), tree.gravity(theta)[::-1],
                               atol=1e-12)


def test_the_mimics_of_a_urdf_resolve_to_their_first_leader(tmp_path, urdfs):
    parts = [urdfs.link("a"), urdfs.link("b"), urdfs.link("c"), urdfs.link("d"),
             urdfs.joint("j1", "revolute", "a", "b", limit=(-1, 1)),
             urdfs.joint("j2", "revolute", "b", "c", limit=(-1, 1), mimic=("j1", 2.0, 0.1)),
             urdfs.joint("j3", "revolute", "c", "d", limit=(-1, 1), mimic=("j2", -0.5, 0.2))]
    path = tmp_path / "chain.urdf"
    path.write_text(urdfs.robot("chain", parts))
    # q3 = -0.5 (2 q1 + 0.1) + 0.2 = -q1 + 0.15
    mimics = parse_mimics(path)
    assert mimics["j2"] == Mimic("j1", 2.0, 0.1) and set(mimics) == {"j2", "j3"}
    assert (mimics["j3"].leader, mimics["j3"].multiplier) == ("j1", -1.0)
    assert mimics["j3"].offset == pytest.approx(0.15, abs=1e-15)
    cycle = urdfs.robot("cycle", parts[:4] + [
        urdfs.joint("j1", "revolute", "a", "b", limit=(-1, 1), mimic=("j2", 1.0, 0.0)),
        parts[5]])
    path.write_text(cycle)
    with pytest.raises(Exception, match="cycle"):
        parse_mimics(path)


def test_a_planar_joint_of_the_urdf_is_locked_and_cannot_be_chosen(tmp_path, urdfs):
    parts = [urdfs.link("odom"), urdfs.link("base", urdfs.box(10.0, (0.5, 0.5, 0.2))),
             urdfs.link("arm", urdfs.box(1.0, (0.3, 0.05, 0.05), (0.15, 0, 0))),
             urdfs.link("tip"),
             urdfs.joint("odom_joint", "planar", "odom", "base"),
             urdfs.joint("arm_joint", "revolute", "base", "arm", (0, 0, 0.3), (0, 1, 0),
                         limit=(-2, 2)),
             urdfs.joint("tip_joint", "fixed", "arm", "tip", (0.3, 0, 0))]
    path = tmp_path / "rover.urdf"
    path.write_text(urdfs.robot("rover", parts))
    robot = load_robot(path)
    assert robot.actuated_names == ("arm_joint",) and robot.ee_frame == "tip"
    with pytest.raises(ConfigError, match="odom_joint.*not a 1-dof"):
        load_robot(path, joints=["odom_joint"])


def test_a_robot_loaded_by_name_takes_joints_too():
    arm = [f"panda_joint{i}" for i in range(1, 8)]
    default = load_robot("panda")
    assert list(default.actuated_names) == arm  # the fingers locked, as before
    hand = load_robot("panda", joints=[*arm, "panda_finger_joint1"])
    assert hand.nv == 8 and hand.pin_model.nv == 9  # finger 2 mimics finger 1 in the URDF
    np.testing.assert_array_equal(hand.G[:, 7], np.eye(9)[7] + np.eye(9)[8])
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    np.testing.assert_allclose(hand.gravity(np.append(q, 0.0))[:7], default.gravity(q),
                               atol=1e-12)
