import numpy as np
import pytest

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.trajectories import JointSetPoint, SetPoint, Trajectory


def test_task_setpoint_is_constant_at_rest():
    sp = SetPoint([0.1, 0.2, 0.3], n_runs=4)
    ref = sp.sample(np.linspace(0.0, 1.0, 7))
    assert isinstance(sp, Trajectory) and ref.space == "task"
    assert ref.pos.shape == (7, 4, 3)
    np.testing.assert_array_equal(ref.pos, np.broadcast_to([0.1, 0.2, 0.3], (7, 4, 3)))
    assert not ref.vel.any() and not ref.acc.any()


def test_joint_setpoint_per_run():
    q = np.array([[0.0, 0.1], [0.2, 0.3], [0.4, 0.5]])
    sp = JointSetPoint(q)
    ref = sp.sample(np.array([0.0, 2.0]))
    assert ref.space == "joint" and ref.pos.shape == (2, 3, 2)
    np.testing.assert_array_equal(ref.pos[1], q)
    np.testing.assert_array_equal(sp.start, q)
    assert not ref.vel.any() and not ref.acc.any()


def test_target_is_read_only_copy():
    x = np.array([0.1, 0.2, 0.3])
    sp = SetPoint(x)
    x[0] = 9.0
    assert sp.target[0, 0] == 0.1
    with pytest.raises(ValueError):
        sp.target[0, 0] = 1.0


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((2, 2, 3)), [np.inf, 0, 0]])
def test_bad_shapes_raise(bad):
    with pytest.raises(ShapeError):
        SetPoint(bad)


def test_joint_setpoint_bad_shape_raises():
    with pytest.raises(ShapeError):
        JointSetPoint(np.zeros((1, 2, 3)))
    with pytest.raises(ShapeError):
        JointSetPoint(np.zeros((2, 3)), n_runs=3)
