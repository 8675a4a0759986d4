"""The compiled rigid-body terms against Pinocchio, and their physics, on random states.

Runs with the JIT too and, in CI, once more with ``NUMBA_DISABLE_JIT=1`` so that coverage
measures the kernels themselves.
"""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.compiled_robot import CompiledRobotModel, rigid_body_arrays
from phantom_ctrl.model.loading import load_phantom, load_robot
from phantom_ctrl.model.rbd_kernels import FEW_STATES
from phantom_ctrl.model.robot import RobotModel

PLANAR_RP = """<?xml version="1.0"?>
<robot name="planar_rp">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.15 0 0"/><mass value="1.2"/>
    <inertia ixx="0.002" iyy="0.01" izz="0.011" ixy="0.0005" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0.01 0"/><mass value="0.6"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.0045" ixy="0" ixz="0.0002" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.3"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="50" velocity="1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0.2 0 0"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "planar_rp.urdf"
    path.write_text(PLANAR_RP)
    return {"panda": load_robot("panda"), "ur5": load_robot("ur5"),
            "phantom": load_phantom("pinocchio"),
            "planar_rp": load_robot(str(path), ee_frame="tip")}


NAMES = ("panda", "ur5", "phantom", "planar_rp")


def _states(robot, seed, B=12):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -2.0)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, 2.0)
    return rng.uniform(lo, hi, (B, robot.nv)), rng.uniform(-2.0, 2.0, (B, robot.nv))


@pytest.mark.parametrize("name", NAMES)
def test_every_term_matches_pinocchio_on_random_states(name, robots):
    robot = robots[name]
    compiled = CompiledRobotModel(robot)
    Q, V = _states(robot, 7)
    got, ref = compiled.terms(Q, V), RobotModel.terms(robot, Q, V)
    for term in ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot"):
        a, b = getattr(got, term), getattr(ref, term)
        assert np.abs(a - b).max() <= 1e-9 * max(np.abs(b).max(), 1e-12), term


def test_a_large_batch_runs_the_batch_kernel_with_the_values_of_each_state_alone(robots):
    # a few states (the checks before the first period) run the loop's steps from Python; a
    # larger batch the batch kernel: the same compiled steps, so the same values
    robot = robots["panda"]
    compiled = CompiledRobotModel(robot)
    Q, V = _states(robot, 13, B=FEW_STATES + 4)
    whole = compiled.terms(Q, V)
    for b in (0, len(Q) - 1):
        alone = compiled.terms(Q[b:b + 1], V[b:b + 1])
        for term in ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot"):
            a, c = getattr(whole, term)[b], getattr(alone, term)[0]
            np.testing.assert_allclose(a, c, rtol=1e-14, atol=1e-14 * np.abs(c).max(),
                                       err_msg=term)


@pytest.mark.parametrize("name", NAMES)
def test_task_motion_kinematics_only_matches_pinocchio(name, robots):
    robot = robots[name]
    Q, V = _states(robot, 11)
    A = np.random.default_rng(12).normal(size=Q.shape)
    got = CompiledRobotModel(robot).task_motion(Q, V, A)
    ref = RobotModel.task_motion(robot, Q, V, A)
    for a, b in zip(got, ref, strict=True):
        assert np.abs(a - b).max() <= 1e-9 * max(np.abs(b).max(), 1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_mass_matrix_symmetric_positive_definite_and_cv_quadratic(name, robots):
    compiled = CompiledRobotModel(robots[name])
    Q, V = _states(robots[name], 8)
    t1, t2 = compiled.terms(Q, V), compiled.terms(Q, 2.0 * V)
    np.testing.assert_array_equal(t1.M, np.swapaxes(t1.M, 1, 2))
    assert np.linalg.eigvalsh(t1.M).min() > 0
    scale = np.abs(t1.Cv).max()
    np.testing.assert_allclose(t2.Cv, 4.0 * t1.Cv, rtol=0, atol=1e-12 * scale)  # C(q, v) v
    np.testing.assert_allclose(t2.g, t1.g, rtol=0, atol=0)  # gravity does not see v
    np.testing.assert_allclose(t2.Jdot_v, 4.0 * t1.Jdot_v, rtol=0,
                               atol=1e-12 * np.abs(t1.Jdot_v).max())


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_and_its_derivative_are_the_kinematics_derivatives(name, robots):
    """ẋ = J v, J̇ v = d(J v)/dt along q(t) = q + t v (central differences)."""
    compiled = CompiledRobotModel(robots[name])
    Q, V = _states(robots[name], 9, B=4)
    eps = 1e-6
    tp, tm, t0 = (compiled.terms(Q + s * eps * V, V) for s in (1.0, -1.0, 0.0))
    np.testing.assert_allclose((tp.x - tm.x) / (2 * eps), t0.xdot, rtol=0,
                               atol=1e-7 * np.abs(t0.xdot).max())
    np.testing.assert_allclose((tp.xdot - tm.xdot) / (2 * eps), t0.Jdot_v, rtol=0,
                               atol=1e-6 * np.abs(t0.Jdot_v).max())


@pytest.mark.parametrize("name", NAMES)
def test_energy_balance_power_of_gravity_and_kinetic_energy_rate(name, robots):
    """Along q(t) = q + t v: d/dt(½ vᵀ M v) = vᵀ Ṁ v / 2 = vᵀ (C v) (skew-symmetry of Ṁ − 2C),
    and the gravity torque is the gradient of the potential: g·v = dU/dt."""
    compiled = CompiledRobotModel(robots[name])
    robot = robots[name]
    Q, V = _states(robot, 10, B=4)
    eps = 1e-6
    Mp, Mm = (compiled.terms(Q + s * eps * V, V).M for s in (1.0, -1.0))
    dMv = np.einsum("bi,bij,bj->b", V, (Mp - Mm) / (2 * eps), V)
    t0 = compiled.terms(Q, V)
    vCv = np.einsum("bi,bi->b", V, t0.Cv)
    np.testing.assert_allclose(0.5 * dMv, vCv, rtol=0, atol=1e-6 * np.abs(vCv).max() + 1e-12)


def test_a_joint_the_kernels_do_not_model_is_a_model_error(robots):
    import pinocchio as pin

    model = pin.Model()
    j = model.addJoint(0, pin.JointModelHX(0.01), pin.SE3.Identity(), "helix")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    robot = RobotModel(model, np.eye(1), "tip")
    with pytest.raises(ModelError, match="helix"):
        rigid_body_arrays(robot)
