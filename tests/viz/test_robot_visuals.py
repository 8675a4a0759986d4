"""RobotVisuals: every URDF visual becomes a Meshcat object, posed like Pinocchio poses it."""

import numpy as np
import pinocchio as pin
import pytest

import phantom_ctrl
from phantom_ctrl.errors import ModelError
from phantom_ctrl.viz.recorder import SceneRecorder
from phantom_ctrl.viz.robot_visuals import RobotVisuals


@pytest.mark.parametrize("name", ["phantom", "ur5", "panda"])
def test_every_visual_is_drawn_and_posed_by_pinocchio(name):
    robot = phantom_ctrl.load_robot(name)
    visuals = RobotVisuals(robot)
    rec = SceneRecorder()
    visuals.draw(rec.visualizer())
    assert rec.object_paths == tuple(f"/meshcat/robot/{n}/shape" for n in visuals.names)
    model, data = robot.pin_model, robot.pin_model.createData()

    def joint_relative(theta):
        """Placements of the visuals relative to their joints, at θ."""
        q_tree = visuals.tree_configurations(theta[None, :])[0]
        placements = visuals.placements(q_tree)
        pin.forwardKinematics(model, data, q_tree)
        oMi = np.array([data.oMi[j].homogeneous for j in visuals.parent_joints()])
        return placements, np.linalg.inv(oMi) @ placements

    theta = np.random.default_rng(0).uniform(-0.3, 0.3, robot.nv)
    moved, rel_moved = joint_relative(theta)
    rest, rel_rest = joint_relative(np.zeros(robot.nv))
    assert moved.shape == (len(visuals.names), 4, 4)
    np.testing.assert_allclose(rel_moved, rel_rest, atol=1e-12)  # rigid on their joints
    assert not np.allclose(moved, rest)  # and the configuration moves them


def test_phantom_cylinders_get_the_y_to_z_quarter_turn():
    robot = phantom_ctrl.load_phantom()
    rec = SceneRecorder()
    visuals = RobotVisuals(robot)
    visuals.draw(rec.visualizer())
    i = visuals.names.index("turret_0")  # a URDF cylinder (axis z)
    T = np.asarray(rec.transform(f"/meshcat/robot/{visuals.names[i]}/shape")["matrix"])
    R = T.reshape(4, 4).T[:3, :3]
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=1e-12)


def test_robot_without_urdf_is_rejected():
    robot = phantom_ctrl.load_phantom()
    bare = phantom_ctrl.RobotModel(robot.pin_model, robot.G, "ee", "device")
    with pytest.raises(ModelError, match="no URDF"):
        RobotVisuals(bare)
