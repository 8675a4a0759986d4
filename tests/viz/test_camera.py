"""The replay's camera: the whole arm and the obstacle in view, for any robot and run length."""

import numpy as np
import pytest

import phantom_ctrl
from phantom_ctrl.disturbances import HalfSpace
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.viz.camera import FOV_DEG
from phantom_ctrl.viz.meshcat import Panel, frame_panels
from phantom_ctrl.viz.run_signals import run_signals
from phantom_ctrl.viz.scene import obstacle_corners


def _log(robot, duration_s, rate=100.0):
    """A free motion about the home posture, x from the kinematics (no simulation)."""
    t = np.arange(0.0, duration_s, 1.0 / rate)
    q0 = home_posture(robot)
    q = q0 + 0.15 * np.sin(2 * np.pi * 0.2 * t)[:, None] * np.linspace(1.0, 0.3, q0.size)
    x = robot.fk(q)
    return RunLog(t, {"q": q[:, None, :], "x": x[:, None, :], "x_des": x[:, None, :]})


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    robot = phantom_ctrl.load_robot(request.param)
    x0 = robot.fk(home_posture(robot)[None])[0]
    wall = HalfSpace(x0 + [0.0, 0.05, 0.0], [0.0, -1.0, 0.0])  # 50 mm beside the start
    return robot, wall


def _in_view(view, points, margin=0.98):
    """Whether every point (N, 3) projects inside the view (aspect 1) at its depth."""
    d = view.direction
    up = np.array([0.0, 0.0, 1.0]) - d[2] * d
    up /= np.linalg.norm(up)
    right = np.cross(up, d)
    eye = view.target + view.distance * d
    rel = points - eye
    depth = -(rel @ d)
    assert (depth > 0).all()  # in front of the camera
    half = np.tan(np.radians(FOV_DEG) / 2) * depth * margin
    return bool((np.abs(rel @ right) <= half).all() and (np.abs(rel @ up) <= half).all())


@pytest.mark.parametrize("duration_s", [0.3, 3.0])
def test_whole_arm_and_obstacle_are_in_view(arm, duration_s):
    robot, wall = arm
    log = _log(robot, duration_s)
    view = frame_panels([Panel("", log, robot, wall)])
    sig = run_signals(log, robot, 0, 1)
    assert view.frame == "arm"
    assert _in_view(view, sig.arm)  # every joint over the run
    assert _in_view(view, obstacle_corners([wall.region()], robot.task_pose, view.anchor,
                                           view.extent))
    assert _in_view(view, sig.x)
    # the arm is not a speck either: its joints span a good part of the view
    span = np.ptp(sig.arm, axis=0).max()
    assert span > 0.3 * view.view_height


def test_direction_does_not_depend_on_the_run_length_or_the_paths_shape(arm):
    """The camera is chosen on the arm's start posture and the obstacle, not on the path (a
    3 s run of a figure-eight is not the plane of the whole eight)."""
    robot, wall = arm
    short, long = (frame_panels([Panel("", _log(robot, d), robot, wall)]) for d in (0.3, 3.0))
    np.testing.assert_allclose(short.direction, long.direction, atol=1e-12)
    # the wall's boundary is seen edge-on (the contact force across the view), from its
    # free side; the camera looks from above
    n = np.array([0.0, -1.0, 0.0])
    assert 0.0 <= short.direction @ n < 0.75
    assert short.direction[2] > 0.3


def test_motion_framing_looks_across_a_clear_plane_else_as_the_arm_framing():
    robot = phantom_ctrl.load_phantom()
    t = np.linspace(0, 5, 200)
    eight = np.stack([0.01 * np.sin(2 * t), 0.02 * np.sin(t), 0 * t], 1)  # the x-y plane
    line = np.stack([0.02 * t, 0 * t, 0 * t], 1)  # no plane
    q = np.zeros((t.size, 1, 3))
    views = [frame_panels([Panel("", RunLog(t, {"q": q, "x": p[:, None]}), robot)],
                          frame="motion") for p in (eight, line)]
    normal = robot.task_pose[0][:, 2]  # the task x-y plane's normal, in the world
    assert abs(views[0].direction @ normal) > 0.8  # across the eight's plane
    arm = frame_panels([Panel("", RunLog(t, {"q": q, "x": line[:, None]}), robot)])
    np.testing.assert_allclose(views[1].direction, arm.direction, atol=1e-12)
    assert views[0].extent == pytest.approx(0.04, rel=0.01)  # sizes from the motion
