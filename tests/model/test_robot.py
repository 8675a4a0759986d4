"""Properties of RobotModel: dynamics identities, finite differences, batching, validation."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import FrameNotFound, GainError, ModelError, ShapeError
from phantom_ctrl.model import RobotModel, load_phantom, load_robot

EPS = 1e-6
N_CONFIGS = 20


@pytest.fixture(scope="module", params=["phantom", "ur5", "panda"])
def robot(request) -> RobotModel:
    return load_phantom() if request.param == "phantom" else load_robot(request.param)


@pytest.fixture(scope="module")
def phantom() -> RobotModel:
    return load_phantom()


def random_states(robot: RobotModel, count: int = N_CONFIGS, seed: int = 3):
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.q_lower, -np.pi)
    hi = np.minimum(robot.q_upper, np.pi)
    Q = rng.uniform(lo, hi, (count, robot.nv))
    V = rng.uniform(-2.0, 2.0, (count, robot.nv))
    return Q, V


def up_axis(robot: RobotModel) -> np.ndarray:
    """The vertical direction in the robot's task frame."""
    return np.array([0.0, 1.0, 0.0]) if robot.task_frame == "device" else np.array([0, 0, 1.0])


def test_mass_matrix_symmetric_positive_definite(robot):
    Q, _ = random_states(robot)
    M = robot.mass_matrix(Q)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0


def test_mdot_minus_2c_is_skew_symmetric(robot):
    for q, v in zip(*random_states(robot, 8), strict=True):
        Mdot = (robot.mass_matrix(q + EPS * v) - robot.mass_matrix(q - EPS * v)) / (2 * EPS)
        S = Mdot - 2 * robot.coriolis_matrix(q, v)
        scale = np.abs(Mdot).max() + np.abs(robot.mass_matrix(q)).max()
        np.testing.assert_allclose(S + S.T, 0.0, atol=1e-7 * scale)


def test_coriolis_matrix_reproduces_cv(robot):
    Q, V = random_states(robot)
    t = robot.terms(Q, V, coriolis_matrix=True)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", t.C, V), t.Cv, atol=1e-12)
    np.testing.assert_allclose(t.Cv + t.g, robot.nonlinear_effects(Q, V), atol=1e-12)


def test_jacobian_matches_finite_differences_of_fk(robot):
    for q in random_states(robot, 8)[0]:
        J = robot.jacobian(q)
        for i in range(robot.nv):
            dq = np.zeros(robot.nv)
            dq[i] = EPS
            column = (robot.fk(q + dq) - robot.fk(q - dq)) / (2 * EPS)
            np.testing.assert_allclose(J[:, i], column, atol=1e-8)


def test_full_jacobian_linear_rows_and_angular_rows(robot):
    q = random_states(robot, 1)[0][0]
    full = robot.jacobian(q, full=True)
    assert full.shape == (6, robot.nv)
    np.testing.assert_allclose(full[:3], robot.jacobian(q), atol=1e-15)
    if robot.task_frame is None:  # world axes: angular part is Pinocchio's
        import pinocchio as pin

        m = robot.pin_model
        fid = m.getFrameId(robot.ee_frame)
        ref = pin.computeFrameJacobian(m, m.createData(), q, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(full, ref, atol=1e-14)


def test_jacobian_dot_matches_finite_differences(robot):
    for q, v in zip(*random_states(robot, 8), strict=True):
        fd = (robot.jacobian(q + EPS * v) - robot.jacobian(q - EPS * v)) / (2 * EPS)
        np.testing.assert_allclose(robot.jacobian_dot(q, v), fd, atol=1e-7)


def test_terms_kinematics_consistent(robot):
    Q, V = random_states(robot)
    t = robot.terms(Q, V)
    Jdot = robot.jacobian_dot(Q, V)
    np.testing.assert_allclose(t.Jdot_v, np.einsum("bij,bj->bi", Jdot, V), atol=1e-10)
    np.testing.assert_allclose(t.xdot, np.einsum("bij,bj->bi", t.J, V), atol=1e-14)
    # xdot is the time derivative of x along v
    fd = (robot.fk(Q + EPS * V) - robot.fk(Q - EPS * V)) / (2 * EPS)
    np.testing.assert_allclose(t.xdot, fd, atol=1e-8)


def test_inverse_of_forward_dynamics_is_identity(robot):
    Q, V = random_states(robot)
    rng = np.random.default_rng(11)
    tau = rng.uniform(-0.3, 0.3, Q.shape)
    a = robot.forward_dynamics(Q, V, tau)
    np.testing.assert_allclose(robot.inverse_dynamics(Q, V, a), tau, atol=1e-10)
    t = robot.terms(Q, V)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", t.M, a) + t.Cv + t.g, tau, atol=1e-10)


def test_batched_terms_equal_single_calls(robot):
    Q, V = random_states(robot, 5)
    t = robot.terms(Q, V)
    assert t.batch == 5 and t.nv == robot.nv
    for b in range(5):
        q, v = Q[b], V[b]
        single = robot.terms(q, v)
        assert single.M.shape == (1, robot.nv, robot.nv)
        np.testing.assert_allclose(t.M[b], robot.mass_matrix(q), atol=1e-15)
        np.testing.assert_allclose(t.g[b], robot.gravity(q), atol=1e-14)
        np.testing.assert_allclose(t.Cv[b] + t.g[b], robot.nonlinear_effects(q, v), atol=1e-13)
        np.testing.assert_allclose(t.J[b], robot.jacobian(q), atol=1e-15)
        np.testing.assert_allclose(t.x[b], robot.fk(q), atol=1e-15)
        np.testing.assert_allclose(single.x[0], t.x[b], atol=1e-15)


def test_terms_are_read_only_copies(robot):
    Q, V = random_states(robot, 2)
    t = robot.terms(Q, V, coriolis_matrix=True)
    for name in ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot", "C"):
        arr = getattr(t, name)
        with pytest.raises(ValueError):
            arr[...] = 0.0
    before = t.M.copy()
    robot.terms(Q + 0.5, V)  # a later call must not change an earlier bundle
    np.testing.assert_array_equal(t.M, before)
    for arr in (robot.G, robot.q_lower, robot.q_upper, robot.v_max, robot.effort_limit):
        with pytest.raises(ValueError):
            arr[...] = 0.0


def test_point_mass_adds_jtj_and_weight(robot):
    m = 0.022
    heavy = robot.with_point_mass(m)
    for q in random_states(robot, 5)[0]:
        J = robot.jacobian(q)
        np.testing.assert_allclose(
            heavy.mass_matrix(q), robot.mass_matrix(q) + m * J.T @ J, atol=1e-15
        )
        expected_g = robot.gravity(q) + J.T @ (m * 9.81 * up_axis(robot))
        np.testing.assert_allclose(heavy.gravity(q), expected_g, atol=1e-13)
    assert robot.with_point_mass(0.0).gravity(q) == pytest.approx(robot.gravity(q), abs=1e-15)


def test_point_mass_validation(robot):
    with pytest.raises(GainError):
        robot.with_point_mass(-1.0)
    with pytest.raises(ShapeError):
        robot.with_point_mass(0.1, offset=(0.0, 1.0))
    with pytest.raises(FrameNotFound):
        robot.with_point_mass(0.1, frame="nowhere")


def test_scaled_inertias(robot):
    k = 1.7
    assert len(robot.body_names) == robot.pin_model.njoints - 1
    scaled = robot.with_scaled_inertias([k] * len(robot.body_names))
    q, v = (x[0] for x in random_states(robot, 1))
    np.testing.assert_allclose(scaled.gravity(q), k * robot.gravity(q), atol=1e-14)
    G, arm = robot.G, np.diag(robot.pin_model.armature)
    A = G.T @ arm @ G  # armature is a joint property and is not scaled
    np.testing.assert_allclose(
        scaled.mass_matrix(q) - A, k * (robot.mass_matrix(q) - A), atol=1e-14
    )
    np.testing.assert_allclose(scaled.fk(q), robot.fk(q), atol=1e-15)
    with pytest.raises(GainError):
        robot.with_scaled_inertias([0.0] * len(robot.body_names))
    with pytest.raises(ShapeError):
        robot.with_scaled_inertias([1.0])


def test_phantom_body_names(phantom):
    assert set(phantom.body_names) == {"turret", "upper_arm_be", "a_forearm", "drive_df", "link_c"}


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda r: r.mass_matrix(np.zeros(4)), "q must have shape"),
        (lambda r: r.gravity(np.zeros((2, 3, 3))), "q must have shape"),
        (lambda r: r.fk([0.0, np.nan, 0.0]), "q contains NaN"),
        (lambda r: r.terms(np.zeros(3), [0.0, np.inf, 0.0]), "v contains NaN"),
        (lambda r: r.terms(np.zeros((2, 3)), np.zeros(3)), "v must have the shape of q"),
        (lambda r: r.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(2)), "tau"),
        (lambda r: r.inverse_dynamics(np.zeros(3), np.zeros(3), np.zeros((2, 3))), "a must"),
        (lambda r: r.jacobian_dot(np.zeros(3), np.zeros(5)), "v must"),
    ],
)
def test_bad_input_raises_shape_error(phantom, call, match):
    with pytest.raises(ShapeError, match=match):
        call(phantom)


def test_constructor_validation(phantom):
    model = phantom.pin_model
    with pytest.raises(ModelError, match="G must be"):
        RobotModel(model, np.eye(3), "ee")
    with pytest.raises(ModelError, match="full column rank"):
        RobotModel(model, np.ones((5, 2)), "ee")
    with pytest.raises(FrameNotFound):
        RobotModel(model, phantom.G, "ee", task_frame="nope")
    with pytest.raises(ModelError, match="fixed to the world"):
        RobotModel(model, phantom.G, "ee", task_frame="a_forearm")
