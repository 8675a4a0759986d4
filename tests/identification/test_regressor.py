import numpy as np
import pytest

from identification import FrictionTerms, Regressor
from identification.base import random_states
from phantom_ctrl.errors import ConfigError, ShapeError


@pytest.mark.parametrize("robot_name", ["phantom", "ur5"])
@pytest.mark.parametrize("armature", ["identify", "known"])
def test_regressor_times_reference_is_inverse_dynamics(robot_name, armature, request):
    robot = request.getfixturevalue(robot_name)
    reg = Regressor(robot, FrictionTerms(offset=True), inertial="full", armature=armature)
    q, v, a = random_states(reg, 40, seed=3)
    tau = np.einsum("knp,p->kn", reg.matrix(q, v, a), reg.reference)
    tau += reg.known_torque(q, v, a)
    np.testing.assert_allclose(tau, robot.inverse_dynamics(q, v, a), atol=1e-13)


def test_friction_columns_reproduce_the_friction_law(phantom, phantom_friction):
    reg = Regressor(phantom, FrictionTerms(smooth_velocity=0.01), inertial="nonzero")
    q, v, a = random_states(reg, 30, seed=4)
    pi = np.array(reg.reference)
    names = list(reg.names)
    for i, c in enumerate(phantom.actuated_names):
        pi[names.index(f"viscous.{c}")] = phantom_friction.Fv[i]
        pi[names.index(f"coulomb.{c}")] = phantom_friction.Fc[i]
    tau = np.einsum("knp,p->kn", reg.matrix(q, v, a), pi)
    expected = phantom.inverse_dynamics(q, v, a) + phantom_friction.torque(v)
    np.testing.assert_allclose(tau, expected, atol=1e-13)


def test_phantom_armature_columns_sit_on_unit_rows(phantom_reg):
    arm = [n for n in phantom_reg.names if n.startswith("armature.")]
    assert sorted(arm) == ["armature.drive3", "armature.shoulder"]
    assert phantom_reg.n_inertial == 24 + 2  # nonzero inertial parameters + 2 armatures
    assert len(phantom_reg.units) == phantom_reg.n_params


def test_bad_options_and_shapes_raise(phantom):
    with pytest.raises(ConfigError):
        Regressor(phantom, inertial="some")
    with pytest.raises(ConfigError):
        FrictionTerms(smooth_velocity=-1.0)
    reg = Regressor(phantom)
    with pytest.raises(ShapeError):
        reg.matrix(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((3, 3)))
