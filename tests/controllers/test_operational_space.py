"""The operational-space controller: decoupled unit-mass task dynamics, on any robot, compiled."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.null_space import NullSpacePosture
from phantom_ctrl.controllers.operational_space import OperationalSpaceController
from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.model.terms import State
from phantom_ctrl.sim.run import simulate


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _task_acceleration(robot, q, v, tau):
    """ẍ = J q̈ + J̇ q̇ of the true robot under τ (B, 3) [m/s²]."""
    terms = robot.terms(q, v)
    qdd = np.linalg.solve(terms.M, (tau - terms.Cv - terms.g)[..., None])[..., 0]
    return np.einsum("bij,bj->bi", terms.J, qdd) + terms.Jdot_v, terms


def test_the_task_obeys_the_commanded_unit_mass_dynamics_with_the_null_space_term(panda):
    """On the true model (λ = 0): ẍ = ẍ_d + K_d ė + K_p e exactly, whatever the posture and
    the posture term (the dynamically consistent projector causes no task acceleration)."""
    rng = np.random.default_rng(3)
    B, n = 3, panda.nv
    q = home_posture(panda) + rng.uniform(-0.4, 0.4, (B, n))
    v = rng.normal(0, 0.5, (B, n))
    Kp, Kd = np.diag([400.0, 250.0, 100.0]), np.diag([40.0, 30.0, 20.0])  # [1/s²], [1/s]
    ns = NullSpacePosture(damping=5.0, stiffness=50.0, singular_damping=0.0)
    ctrl = OperationalSpaceController(Kp, Kd, singular_damping=0.0, null_space=ns)
    ctrl.reset(State(0.0, home_posture(panda)[None].repeat(B, 0), np.zeros((B, n))))
    terms = panda.terms(q, v)
    ref = TaskReference(terms.x + rng.normal(0, 0.01, (B, 3)), rng.normal(0, 0.1, (B, 3)),
                        rng.normal(0, 1.0, (B, 3)))
    tau = ctrl.compute(State(0.0, q, v), ref, terms)
    xdd, _ = _task_acceleration(panda, q, v, tau)
    wanted = (ref.xddot + (ref.xdot - terms.xdot) @ Kd.T + (ref.x - terms.x) @ Kp.T)
    np.testing.assert_allclose(xdd, wanted, rtol=1e-8, atol=1e-8 * np.abs(wanted).max())
    # the posture term acts: without it the torque differs (but not the task acceleration)
    bare = OperationalSpaceController(Kp, Kd, singular_damping=0.0)
    tau_bare = bare.compute(State(0.0, q, v), ref, terms)
    assert np.abs(tau - tau_bare).max() > 1e-3
    np.testing.assert_allclose(_task_acceleration(panda, q, v, tau_bare)[0], wanted, rtol=1e-8,
                               atol=1e-8 * np.abs(wanted).max())


def test_near_a_singularity_the_damped_task_inertia_stays_bounded():
    """PHANToM with the forearm along the upper arm's line (q3 − q2 = π/2: σ_min(J) = 0):
    Λ = (J M⁻¹ Jᵀ)⁻¹ blows up; the damped one (λ = 1e-2 m) keeps τ bounded."""
    robot = load_robot("phantom")
    q = np.array([[0.0, 0.0, np.pi / 2]])
    v = np.zeros_like(q)
    terms = robot.terms(q, v)
    U, sigma, _ = np.linalg.svd(terms.J[0])
    assert sigma.min() < 1e-9
    # a reference 1 cm along the direction the arm cannot move in (along its line)
    ref = TaskReference(terms.x + 0.01 * U[:, -1], np.zeros((1, 3)), np.zeros((1, 3)))
    state = State(0.0, q, v)
    damped = OperationalSpaceController(100.0, singular_damping=1e-2)
    tau = damped.compute(state, ref, terms) - terms.Cv - terms.g
    assert np.all(np.isfinite(tau)) and np.abs(tau).max() < 1.0  # [N·m]
    near = State(0.0, q + [0.0, 0.0, 1e-3], v)  # 1 mrad away, exact Λ: orders of magnitude more
    terms_near = robot.terms(near.q, v)
    exact = OperationalSpaceController(100.0).compute(near, ref, terms_near)
    assert np.abs(exact - terms_near.Cv - terms_near.g).max() > 100 * np.abs(tau).max()


@pytest.mark.parametrize("robot", ["phantom", "panda"])
def test_the_shipped_configs_track_the_figure_eight_within_a_millimetre(robot):
    log = simulate(f"configs/operational_space_{robot}.yaml")  # 10 s: two figure-eights
    assert log.metadata["engine"] == "compiled"
    e = log["x"][:, 0] - log["x_des"][:, 0]
    rms = np.sqrt(np.mean(np.sum(e**2, axis=1)))
    print(f"\n{robot}: RMS tracking error {1e3 * rms:.3f} mm")
    assert rms < 1e-3  # [m]
    derived = log.metadata["derived"]  # ω_n = 20 rad/s: K_p = ω_n², K_d = 2ζω_n
    np.testing.assert_allclose(np.diag(derived["controller.stiffness"]), 400.0)
    np.testing.assert_allclose(np.diag(derived["controller.damping"]), 40.0)
    assert ("controller.null_space.stiffness" in derived) == (robot == "panda")


def test_compiled_loop_and_numpy_engine_agree():
    cfg = {"sim": {"duration": 0.3}, "estimate": {"model_error": 0.2, "mass_matrix": None},
           "controller": {"type": "operational_space"}, "observers": ["ndob"],
           "disturbances": [{"type": "fourier_force", "scale": 0.5}]}
    a = simulate(dict(cfg, sim=dict(cfg["sim"], engine="compiled")))
    b = simulate(dict(cfg, sim=dict(cfg["sim"], engine="numpy")))
    assert (a.metadata["engine"], b.metadata["engine"]) == ("compiled", "numpy")
    for name in ("q", "v", "tau_cmd", "tau_hat_ndob", "tau_dist"):
        scale = np.abs(b[name]).max()
        assert np.abs(a[name] - b[name]).max() <= 1e-9 * scale, name


def test_bad_sections_and_unstable_gains_are_named():
    with pytest.raises(ConfigError, match="stiffness must be > 0"):
        simulate({"controller": {"type": "operational_space", "stiffness": -1.0}})
    with pytest.raises(ConfigError, match="operational_space"):  # listed among the types
        simulate({"controller": {"type": "operational_spac"}})
    with pytest.raises(GainError, match="unstable at sim.dt = 0.001 s.*ω = 3000 rad/s"):
        simulate({"sim": {"duration": 0.1}, "estimate": {"mass_matrix": None},
                  "controller": {"type": "operational_space", "natural_frequency": 3000}})
