"""Impedance control on redundant arms: null-space projection, self-motion decay, singularities."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.impedance import ImpedanceController
from phantom_ctrl.controllers.null_space import NullSpacePosture, null_space_torque
from phantom_ctrl.errors import DivergenceError, GainError, ShapeError
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.model.terms import State
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

# UR5 with the elbow straight and the wrist folded back onto the arm: rank-2 position Jacobian
UR5_STRETCHED = np.array([0.0, -0.5, 0.0, -np.pi / 2, 0.0, 0.0])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def _states(robot, rng, B=6, spread=0.3):
    q = home_posture(robot) + rng.uniform(-spread, spread, (B, robot.nv))
    return q, rng.uniform(-0.5, 0.5, (B, robot.nv))


def test_home_postures_are_inside_the_limits_and_well_conditioned(panda, ur5):
    for robot in (panda, ur5):
        q = home_posture(robot)
        assert np.all((robot.q_lower < q) & (q < robot.q_upper))
        assert np.linalg.svd(robot.jacobian(q), compute_uv=False).min() > 0.25  # [m]


@pytest.mark.parametrize("projector", ["dynamic", "simple"])
def test_null_space_torque_produces_no_task_effect(panda, projector):
    """dynamic: J M⁻¹ τ_null = 0 (no ee acceleration); simple: J τ_null = 0 (no task force)."""
    rng = np.random.default_rng(0)
    q, v = _states(panda, rng)
    terms = panda.terms(q, v)
    tau0 = rng.normal(0.0, 5.0, q.shape)
    tau_null = null_space_torque(tau0, terms.J, terms.M, projector, singular_damping=0.0)
    if projector == "dynamic":
        qdd = np.linalg.solve(terms.M, tau_null[..., None])[..., 0]
        effect = np.einsum("bij,bj->bi", terms.J, qdd)
    else:
        effect = np.einsum("bij,bj->bi", terms.J, tau_null)
    assert np.abs(effect).max() < 1e-9 * np.abs(tau0).max()
    # a projector: applying it twice changes nothing, and it removes a 3-dim subspace only
    again = null_space_torque(tau_null, terms.J, terms.M, projector, 0.0)
    np.testing.assert_allclose(again, tau_null, atol=1e-9)
    assert np.linalg.norm(tau_null) > 0.1 * np.linalg.norm(tau0)


def test_null_space_term_leaves_the_task_acceleration_unchanged(panda):
    """With the dynamically consistent projector the ee acceleration is Eq. (3)'s, exactly."""
    rng = np.random.default_rng(1)
    q, v = _states(panda, rng)
    terms = panda.terms(q, v)
    ref = TaskReference(terms.x + rng.normal(0, 0.01, (6, 3)), rng.normal(0, 0.1, (6, 3)),
                        rng.normal(0, 1.0, (6, 3)))
    plain = ImpedanceController(300.0, 50.0, singular_damping=0.0)
    null = NullSpacePosture(damping=5.0, stiffness=20.0, q_home=home_posture(panda),
                            singular_damping=0.0)
    with_null = ImpedanceController(300.0, 50.0, singular_damping=0.0, null_space=null)
    state = State(0.0, q, v)
    with_null.reset(state)
    tau_a, tau_b = plain.compute(state, ref, terms), with_null.compute(state, ref, terms)
    assert np.abs(tau_b - tau_a).max() > 0.1  # the term is active [N·m]
    xdd = [np.einsum("bij,bj->bi", terms.J, panda.forward_dynamics(q, v, t))
           for t in (tau_a, tau_b)]
    np.testing.assert_allclose(xdd[1], xdd[0], atol=1e-8)
    # and the impedance closed loop of Eq. (2) holds: ẍ − ẍ_d = M_x⁻¹ F
    F = (ref.x - terms.x) @ plain.K.T + (ref.xdot - terms.xdot) @ plain.D.T
    Mx_inv = terms.J @ np.linalg.solve(terms.M, terms.J.transpose(0, 2, 1))
    np.testing.assert_allclose(xdd[1] + terms.Jdot_v - ref.xddot,
                               np.einsum("bij,bj->bi", Mx_inv, F), atol=1e-7)


def _hold(null_damping: float, panda, duration=3.0):
    """Panda holding its home ee position, started with a pure self-motion velocity."""
    cfg = parse_config({
        "robot": {"name": "panda"},
        "sim": {"duration": duration, "log_every": 50},
        "estimate": {"model_error": 0.0, "mass_matrix": None},
        "friction": {"enabled": False},
        "controller": {"stiffness": 300.0, "damping": 50.0,
                       "null_space": {"damping": null_damping}},
        "observers": [],
        "compensation": {"source": "none"},
        "trajectory": {"type": "setpoint"},
    })
    built = build(cfg, robot=panda)
    q0 = built.q0[0]
    J = panda.jacobian(q0)
    r = np.random.default_rng(2).normal(size=panda.nv)
    v0 = r - np.linalg.pinv(J) @ (J @ r)  # in the null space of J: ẋ(0) = 0
    v0 *= 0.3 / np.linalg.norm(v0)  # [rad/s]
    return built.simulation.run(built.q0, v0[None])


def test_null_space_damping_makes_self_motion_decay_while_the_task_holds(panda):
    damped, free = _hold(10.0, panda), _hold(0.0, panda)
    speed = lambda log: np.linalg.norm(log["v"][:, 0], axis=1)  # noqa: E731
    assert speed(damped)[-1] < 0.01 * speed(damped)[0]
    assert speed(free)[-1] > 0.3 * speed(free)[0]  # without it the self-motion persists
    for log in (damped, free):  # the task-space impedance holds the set point either way
        err = np.linalg.norm(log["x"][:, 0] - log["x_des"][:, 0], axis=1)
        assert err.max() < 2e-3  # [m]


def test_near_a_singularity_the_torque_stays_finite(ur5):
    q = UR5_STRETCHED + np.array([0.0, 0.0, 1e-7, 0.0, 0.0, 0.0])
    assert np.linalg.svd(ur5.jacobian(UR5_STRETCHED), compute_uv=False).min() < 1e-10
    state = State(0.0, np.stack([UR5_STRETCHED, q]), np.ones((2, 6)))
    terms = ur5.terms(state.q, state.v)
    ref = TaskReference(terms.x + 0.01, np.zeros((2, 3)), np.ones((2, 3)))
    null = NullSpacePosture(damping=5.0, stiffness=10.0, q_home=home_posture(ur5))
    ctrl = ImpedanceController(500.0, 100.0, null_space=null)  # default λ = 1e-2 m
    ctrl.reset(state)
    tau = ctrl.compute(state, ref, terms)
    assert np.all(np.isfinite(tau))
    # bounded by ‖M‖·‖ẍ‖/(2λ) + gravity + ‖J‖‖F‖ + null: nowhere near a blow-up
    assert np.abs(tau).max() < 1e3


def test_an_undamped_singular_solve_raises_instead_of_returning_nan(ur5):
    terms = ur5.terms(UR5_STRETCHED, np.zeros(6))
    ref = TaskReference(terms.x, np.zeros((1, 3)), np.ones((1, 3)))
    ctrl = ImpedanceController(500.0, 100.0, singular_damping=0.0)
    J_singular = terms.J.copy()
    J_singular[:, 2] = J_singular[:, 1]  # exactly rank-deficient J Jᵀ
    from dataclasses import replace

    with pytest.raises(DivergenceError, match="singular_damping"):
        ctrl.compute(State(0.25, UR5_STRETCHED[None], np.zeros((1, 6))), ref,
                     replace(terms, J=J_singular))


def test_null_space_config_is_validated(panda):
    base = {"robot": {"name": "panda"}, "friction": {"enabled": False},
            "estimate": {"mass_matrix": None}, "sim": {"duration": 0.01}}
    bad_size = dict(base, controller={"null_space": {"damping": [1.0, 2.0]}})
    with pytest.raises(ShapeError, match="controller.null_space"):
        build(parse_config(bad_size), robot=panda)
    with pytest.raises(GainError):
        NullSpacePosture(damping=-1.0)
    with pytest.raises(GainError):
        NullSpacePosture(projector="nope")
