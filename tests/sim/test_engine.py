"""The batched loop: ground truth, determinism, batching, integrators, divergence."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from phantom_ctrl.errors import DivergenceError
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.trajectories import ExcitingTrajectory


def test_tau_ext_is_exactly_zero_without_external_sources(simh):
    log = simh.run(simh.figure_eight, "sim.duration=1")
    assert np.all(log["tau_ext"] == 0.0)
    assert np.all(log["F_ext"] == 0.0) and np.all(log["F_contact"] == 0.0)
    assert np.abs(log["tau_int"]).max() > 0  # friction and model error are internal


def test_tau_dist_reproduces_the_estimate_model_equation(simh, phantom):
    """τ_dist = M̂ q̈ + Ŝ q̇ + ĝ − τ, with q̈ = (v_{k+1} − v_k)/dt exact for semi-implicit Euler."""
    log = simh.run(simh.figure_eight, "sim.duration=1", "sim.log_every=1", "sim.substeps=1")
    dt, q, v = 1e-3, log["q"][:, 0], log["v"][:, 0]
    qdd = (v[1:] - v[:-1]) / dt
    terms = phantom.terms(q[:-1], v[:-1])
    est = EstimateModel.scaled(3, 0.1, 1e-3)  # the config's estimate: e = 0.1, M̂ = 1e-3·I
    lhs = qdd @ est.M_hat.T + 0.9 * (terms.Cv + terms.g) - log["tau_cmd"][:-1, 0]
    tau_dist = log["tau_dist"][:-1, 0]
    scale = np.abs(tau_dist).max()
    assert scale > 1e-3
    np.testing.assert_allclose(lhs, tau_dist, rtol=0, atol=1e-9 * scale)


def test_tau_dist_is_external_plus_internal_with_contact_and_forces(simh):
    fix = simh.fixture[:-1] + ", {type: fourier_force}, {type: payload, mass: 0.022}]"
    log = simh.run(simh.figure_eight, "sim.duration=3", fix)
    assert np.abs(log["F_contact"]).max() > 0.1  # the run does touch the obstacle
    np.testing.assert_allclose(
        log["tau_dist"], log["tau_ext"] + log["tau_int"], rtol=0, atol=1e-15
    )
    # the external torque is Jᵀ F_ext of the logged task force
    from phantom_ctrl.model.loading import load_phantom

    J = load_phantom().jacobian(log["q"][:, 0])
    np.testing.assert_allclose(
        np.einsum("kji,kj->ki", J, log["F_ext"][:, 0]), log["tau_ext"][:, 0], atol=1e-12
    )


def test_same_config_and_seed_give_bit_identical_logs(simh):
    over = ("sim.duration=1", simh.fixture[:-1] + ", {type: fourier_force}]")
    a, b = simh.run(simh.figure_eight, *over), simh.run(simh.figure_eight, *over)
    assert a.signals.keys() == b.signals.keys()
    for name in a.signals:
        assert np.array_equal(a[name], b[name]), name


def test_batch_equals_runs_one_by_one(simh):
    built = simh.built(simh.exciting, "sim.duration=1.5", "trajectory.n_runs=3")
    sim, traj = built.simulation, built.simulation.trajectory
    batch = sim.run(built.q0, built.v0)
    a, b = traj.coefficients
    assert batch.n_runs == 3
    for r in range(3):
        one = ExcitingTrajectory(traj.q_center[r], a[r : r + 1], b[r : r + 1],
                                 traj.base_frequency, traj.duration)
        single = dataclasses.replace(sim, trajectory=one).run(built.q0[r], built.v0[r])
        for name in batch.signals:
            np.testing.assert_allclose(single[name][:, 0], batch[name][:, r],
                                       rtol=1e-12, atol=1e-12, err_msg=name)


def test_halving_the_substep_changes_the_logged_states_by_under_one_percent(simh, capsys):
    logs = {s: simh.run(simh.figure_eight, "sim.duration=5", f"sim.substeps={s}")
            for s in (2, 4)}
    changes = {k: simh.rel_change(logs[2][k], logs[4][k]) for k in ("q", "v", "x", "xdot")}
    with capsys.disabled():
        print("\nsubsteps 2 → 4, max change / signal range:",
              ", ".join(f"{k} {c:.2%}" for k, c in changes.items()))
    assert max(changes.values()) < 0.01


def test_with_smooth_friction_every_joint_converges_in_the_substep(simh):
    over = ("sim.duration=5", "friction.smooth_velocity=0.001")
    a, b = (simh.run(simh.figure_eight, *over, f"sim.substeps={s}") for s in (1, 2))
    for k in ("q", "v"):
        for i in range(3):
            assert simh.rel_change(a[k][..., i], b[k][..., i]) < 0.01, (k, i)


def test_rk4_agrees_with_semi_implicit_euler_at_small_steps(simh):
    over = ("sim.duration=2", "friction.enabled=false", "sim.log_every=1")
    rk4 = simh.run(simh.figure_eight, *over, "sim.integrator=rk4")
    rk4_fine = simh.run(simh.figure_eight, *over, "sim.integrator=rk4", "sim.substeps=4")
    euler_fine = simh.run(simh.figure_eight, *over, "sim.substeps=32")
    euler = simh.run(simh.figure_eight, *over)
    for k in ("q", "v"):
        assert simh.rel_change(rk4_fine[k], euler_fine[k]) < 1e-3, k
        # RK4 is the more accurate of the two at the same step
        err_rk4 = np.abs(rk4[k] - rk4_fine[k]).max()
        err_euler = np.abs(euler[k] - rk4_fine[k]).max()
        assert err_rk4 < 0.1 * err_euler, k


@pytest.mark.parametrize(
    "override",
    ["disturbances=[{type: joint_torque, torque: [0, 50, 0]}]",
     "disturbances=[{type: joint_torque, torque: [50, 50, 50]}]"],
)
def test_a_diverging_run_raises_with_the_simulated_time(simh, override):
    with pytest.raises(DivergenceError) as info:
        simh.run(simh.figure_eight, "sim.duration=2", override)
    assert 0.0 < info.value.t <= 2.0
    assert f"t = {info.value.t:.3f} s" in str(info.value)
