"""DKF specifics: Riccati convergence, Butterworth poles, covariance health."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from phantom_ctrl.observers import DisturbanceKalmanFilter

H = 1e-3


def _run(sim, obs, dist, steps, coupling=0.0):
    q0, amp = np.zeros((1, sim.N)), np.full((1, sim.N), 0.2)
    return sim.simulate(
        obs, sim.Plant(inertia_coupling=coupling), q0, amp * np.pi, dist, steps, amp
    )


@pytest.fixture(scope="module")
def free_run(sim):
    """400 periods of free motion: one plant run, watched by each filter below."""
    q0, amp = np.zeros((1, sim.N)), np.full((1, sim.N), 0.2)
    return sim.run_plant(sim.Plant(), q0, amp * np.pi, sim.zero, 400, amp)


@pytest.mark.parametrize("omega", [96.0, 150.0])
def test_steady_state_is_a_butterworth_pair_at_omega(omega, sim, free_run):
    obs = DisturbanceKalmanFilter(sim.N, omega=omega, r=4e-6)
    sim.observe(obs, free_run)
    P = obs.covariance[0]
    m, r = sim.M0, 4e-6
    F = np.array([[1.0, H / m], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    Q = np.diag([0.0, omega**4 * H**2 * m**2 * r])
    P_pred = solve_discrete_are(F.T, C.T, Q, np.array([[r]]))
    K = P_pred @ C.T / (P_pred[0, 0] + r)
    for i in range(sim.N):  # decoupled joints (M̂ diagonal): compare each 2×2 block
        block = P[np.ix_([i, i + sim.N], [i, i + sim.N])]
        np.testing.assert_allclose(block, (np.eye(2) - K @ C) @ P_pred, rtol=1e-6)
    s = np.log(np.linalg.eigvals((np.eye(2) - K @ C) @ F).astype(complex)) / H
    np.testing.assert_allclose(np.abs(s), omega, rtol=0.03)
    np.testing.assert_allclose(np.abs(s.real), np.abs(s.imag), rtol=0.05)  # 45°: Butterworth


def test_step_overshoot_is_the_butterworth_few_percent(sim):
    d = np.array([0.02, -0.01, 0.015])
    t, est = _run(sim, DisturbanceKalmanFilter(sim.N), lambda s: d * (s >= 0.3), 500)
    y = est[t > 0.3, 0] / d
    assert 0.02 < np.max(y) - 1 < 0.07
    np.testing.assert_allclose(y[-1], 1.0, rtol=1e-4)


def test_covariance_stays_symmetric_positive_semidefinite(sim):
    obs = DisturbanceKalmanFilter(sim.N, r=1e-14, q_p=1e-12)
    _run(sim, obs, sim.zero, 300, coupling=0.4)
    P = obs.covariance
    np.testing.assert_array_equal(P, np.swapaxes(P, -1, -2))
    assert np.min(np.linalg.eigvalsh(P)) >= -1e-12 * np.max(np.abs(P))
    with pytest.raises(ValueError):
        P[0, 0, 0] = 1.0
